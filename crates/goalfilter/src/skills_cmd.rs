//! `goalfilter skills …`: work with skill scripts. Today: `try`, which runs a script in the
//! sandbox against a scene and prints the plan it yields, or the error.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Subcommand;
use goalfilter_core::{Frame, Goal, Gripper, Plan};
use goalfilter_sim::{SimConfig, World};
use goalfilter_skills::{Budget, SkillJoint, SkillObject, SkillRunner, SkillScene};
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
}

/// What a skill sees of a simulated world.
pub(crate) fn skill_scene(world: &World) -> SkillScene {
    let objects = world
        .scene()
        .objects
        .iter()
        .zip(world.objects())
        .map(|(o, r)| SkillObject {
            id: o.id.clone(),
            world_from_object: r.world_from_object,
            size_m: o.size_m,
            affordances: o.affordances,
            joint: o.joint.as_ref().map(|j| SkillJoint {
                kind: j.kind,
                axis: j.axis.into_inner(),
                origin_m: j.origin_m,
                lower: j.lower,
                upper: j.upper,
                value: r.joint_value,
                handle_m: j.handle_at(r.joint_value),
            }),
        })
        .collect();
    SkillScene {
        objects,
        world_from_ee: world.world_from_ee(),
        gripper: world.gripper(),
    }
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
            let runner = SkillRunner::new(Budget::default())?;
            let name = script.display().to_string();
            let plan = runner.plan(&name, &source, &goal, &skill_scene(&world))?;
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
    }
}

#[cfg(test)]
mod tests {
    //! The starter skills against the simulator: each script, run in the sandbox on the current
    //! state, yields a plan that the core's tracker follows (the test playing the human only
    //! presses the gripper button where the plan expects it) until the goal's predicate holds.

    use super::*;
    use goalfilter_core::{
        PerceivedState, PlanTracker, Pose, RobotCommand, SceneSource, TrackerConfig,
    };
    use goalfilter_sim::{Truth, builtin_scene, evaluate};

    fn script(name: &str) -> String {
        let path = format!("{}/../../skills/{name}.luau", env!("CARGO_MANIFEST_DIR"));
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    /// Runs a starter skill to the end of its plan and returns whether the goal then holds.
    fn run_skill(world: &mut World, runner: &SkillRunner, skill: &str, goal: &str) -> Truth {
        let goal: Goal = goal.parse().unwrap();
        let plan = runner
            .plan(skill, &script(skill), &goal, &skill_scene(world))
            .unwrap_or_else(|e| panic!("{e}"));
        let mut tracker = PlanTracker::new();
        tracker.set_plan(Some(plan.clone()));
        let cfg = TrackerConfig::default();
        let mut perceived = PerceivedState::default();
        let mut gripper = world.gripper();
        for _ in 0..6_000 {
            world.perceive(&mut perceived);
            if tracker.is_finished() {
                break;
            }
            // The human presses the button when the arm is where the plan expects it.
            if let Some(w) = plan.waypoints().get(tracker.current_waypoint()) {
                let world_from_frame = match &w.frame {
                    Frame::World => Pose::IDENTITY,
                    Frame::Object(id) => {
                        perceived
                            .objects
                            .iter()
                            .find(|o| &o.id == id)
                            .unwrap()
                            .world_from_object
                    }
                };
                let at = (world_from_frame.transform_point_m(&w.position_m)
                    - perceived.robot.world_from_ee.position_m)
                    .norm();
                if let Some(expected) = w.gripper
                    && at <= w.tolerance_m
                {
                    gripper = expected;
                }
            }
            let a_r = tracker.assistive_action(&perceived, &goal.object, &cfg);
            world.step(&RobotCommand {
                twist: a_r,
                gripper,
            });
        }
        assert!(
            tracker.is_finished(),
            "{skill} for {goal}: stuck at waypoint {} of {}",
            tracker.current_waypoint(),
            plan.waypoints().len()
        );
        evaluate(world, &goal)
    }

    #[test]
    fn the_starter_skills_achieve_their_goals_in_the_simulator() {
        let runner = SkillRunner::new(Budget::default()).unwrap();
        let mut kitchen = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
        for (skill, goal) in [
            ("open_hinged", "open(oven)"),
            ("pick", "pick(bread)"),
            ("place", "place(bread, oven)"),
            ("close_hinged", "close(oven)"),
            ("open_hinged", "open(microwave)"),
            ("pick", "pick(mug)"),
            ("place", "place(mug, plate)"),
            ("close_hinged", "close(microwave)"),
            ("pick", "pick(sponge)"),
            ("wipe", "wipe(sponge, plate)"),
            ("place", "place(sponge, microwave)"),
            ("pick", "pick(coffee_pot)"),
            ("pour", "pour(coffee_pot, mug)"),
        ] {
            assert_eq!(
                run_skill(&mut kitchen, &runner, skill, goal),
                Truth::Holds,
                "kitchen: {skill} for {goal}"
            );
        }
        let mut storage = World::new(builtin_scene("storage").unwrap(), SimConfig::default());
        for (skill, goal) in [
            ("open_drawer", "open(drawer)"),
            ("pick", "pick(block_red)"),
            ("place", "place(block_red, drawer)"),
            ("close_drawer", "close(drawer)"),
            ("open_hinged", "open(cabinet)"),
            ("close_hinged", "close(cabinet)"),
        ] {
            assert_eq!(
                run_skill(&mut storage, &runner, skill, goal),
                Truth::Holds,
                "storage: {skill} for {goal}"
            );
        }
    }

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
