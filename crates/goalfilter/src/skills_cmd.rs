//! `goalfilter skills …`: `try` runs a script in the sandbox against a scene and prints the plan
//! it yields, or the error; `api` prints the primitive API scripts call; the library commands (`init`, `list`, `show`, `history`, `export`,
//! `import`, `rm`) are in `library_cmd`, and `learn` in `learn_cmd`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Subcommand;
use goalfilter_core::{Frame, Goal, Gripper, Plan};
use goalfilter_sim::{SimConfig, World};
use goalfilter_skills::{Budget, SkillRunner};

use crate::library_cmd::LibraryCommand;
use serde_json::json;

// Doc comments here are --help text, shown verbatim: no Markdown backticks.
#[allow(clippy::doc_markdown)]
#[derive(Debug, Subcommand)]
pub(crate) enum SkillsCommand {
    /// Run a skill script in the sandbox against a scene and print the plan it yields.
    ///
    /// Exits with status 2 and the script's error when it does not compile, fails, runs over its
    /// budget or builds no plan — the way to test a skill you wrote.
    Try {
        /// The script (Luau), e.g. skills/open_hinged.luau.
        script: PathBuf,
        /// A scene file, or the name of a built-in scene.
        #[arg(long)]
        scene: String,
        /// The goal the script is run for, e.g. 'open(oven)'.
        #[arg(long)]
        goal: String,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Demonstrate a goal in a scene (the simulator's scripted operator) and turn the recorded
    /// episode into a new skill version: written from the waypoints (or by an LLM), refining the
    /// skill the library would have used, dry-run before it is saved.
    Learn(crate::learn_cmd::LearnArgs),
    /// Print the primitive API a skill script can call (the text the LLM skill writer is given).
    Api,
    #[command(flatten)]
    Library(LibraryCommand),
}

fn frame_name(frame: &Frame) -> String {
    match frame {
        Frame::World => "world".to_owned(),
        Frame::Object(id) => id.to_string(),
    }
}

fn plan_json(plan: &Plan) -> serde_json::Value {
    let waypoints: Vec<serde_json::Value> = plan
        .waypoints()
        .iter()
        .map(|w| {
            let p = w.position_m;
            json!({
                "frame": frame_name(&w.frame),
                "position_m": [p.x, p.y, p.z],
                "orientation_rpy": w.orientation.map(|q| { let (r, p, y) = q.euler_angles(); [r, p, y] }),
                "gripper": w.gripper.map(|g| match g { Gripper::Open => "open", Gripper::Closed => "closed" }),
                "tolerance_m": w.tolerance_m,
            })
        })
        .collect();
    json!({ "waypoints": waypoints })
}

pub(crate) fn run(cmd: &SkillsCommand) -> Result<()> {
    match cmd {
        SkillsCommand::Try {
            script,
            scene,
            goal,
            json,
        } => {
            let source = std::fs::read_to_string(script)
                .with_context(|| format!("cannot read {}", script.display()))?;
            let goal: Goal = goal.parse().with_context(|| "--goal")?;
            let world = World::new(crate::scene_cmd::load_scene(scene)?, SimConfig::default());
            for id in std::iter::once(&goal.object).chain(goal.target.as_ref()) {
                anyhow::ensure!(
                    world.scene().index_of(id).is_some(),
                    "--goal {goal}: no object {:?} in {scene}; it has {}",
                    id.as_str(),
                    world.scene().object_ids()
                );
            }
            let runner = SkillRunner::new(Budget::default())?;
            let name = script.display().to_string();
            let plan = runner.plan(
                &name,
                &source,
                &goal,
                &goalfilter_session::from_sim::skill_scene(&world),
            )?;
            let report = plan_json(&plan);
            if *json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!(
                    "{name} for {goal} in {:?}: {} waypoints",
                    world.scene().name,
                    plan.waypoints().len()
                );
                for (i, w) in plan.waypoints().iter().enumerate() {
                    let frame = frame_name(&w.frame);
                    let p = w.position_m;
                    let gripper = match w.gripper {
                        Some(Gripper::Closed) => "expects the gripper closed",
                        Some(Gripper::Open) => "expects the gripper open",
                        None => "",
                    };
                    println!(
                        "  {i:>2}  {frame:<12} ({:>7.3}, {:>7.3}, {:>7.3}) m  {gripper}",
                        p.x, p.y, p.z
                    );
                }
            }
            Ok(())
        }
        SkillsCommand::Learn(args) => crate::learn_cmd::run(args),
        SkillsCommand::Api => {
            println!("{}", goalfilter_skills::API_REFERENCE);
            Ok(())
        }
        SkillsCommand::Library(cmd) => crate::library_cmd::run(cmd),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn try_reports_a_broken_script_as_an_error() {
        let dir =
            std::env::temp_dir().join(format!("goalfilter-skills-try-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("broken.luau");
        std::fs::write(&path, "move_to('fridge', 0, 0, 0)").unwrap();
        let cmd = SkillsCommand::Try {
            script: path,
            scene: "kitchen".to_owned(),
            goal: "open(oven)".to_owned(),
            json: true,
        };
        let e = format!("{:#}", run(&cmd).unwrap_err());
        assert!(
            e.contains("broken.luau") && e.contains("no object \"fridge\""),
            "{e}"
        );
    }
}
