//! `goalfilter skills learn`: one demonstration → one new skill version, end to end. The
//! simulator's scripted operator carries the goal out (standing in for a person's teleoperation
//! until the runtime records real episodes), a recorder compresses the episode into waypoints in
//! the goal object's frame, a skill writer turns them into a script — refining the skill the
//! library would have used, if it has one — and the script is dry-run before it is saved.

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use goalfilter_core::Goal;
use goalfilter_core::compress::CompressionConfig;
use goalfilter_llm::LlmConfig;
use goalfilter_sim::{ScriptedOperator, SimConfig, Truth, World, evaluate};
use goalfilter_skills::LlmSkillWriter;
use goalfilter_skills::{
    Budget, DemonstrationWriter, DemonstrationWriterConfig, Recorder, SkillRunner, SkillWriter,
    WriteRequest, anchor_of, learn, object_kinds,
};
use serde_json::json;

use crate::library_cmd::{LibraryArgs, now_unix_ms, open_or_create, path_of};

/// Which skill writer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum WriterKind {
    /// Synthesise the script from the waypoints (offline).
    Demonstration,
    /// Ask an OpenAI-compatible server at --llm-url.
    Llm,
}

// Doc comments here are --help text, shown verbatim: no Markdown backticks.
#[allow(clippy::doc_markdown)]
#[derive(Debug, Args)]
pub(crate) struct LearnArgs {
    /// A scene file, or the name of a built-in scene.
    #[arg(long)]
    scene: String,
    /// The goal to demonstrate, e.g. 'push(toy_car)'.
    #[arg(long)]
    goal: String,
    /// Goals carried out first (comma-separated), so the demonstration starts from their state,
    /// e.g. 'pick(cup)' before 'place(cup, hook)'.
    #[arg(long, default_value = "")]
    after: String,
    /// Which skill writer.
    #[arg(long, value_enum, default_value_t = WriterKind::Demonstration)]
    writer: WriterKind,
    /// Base URL of the OpenAI-compatible server, up to and including /v1 (--writer llm).
    #[arg(long, default_value = "http://127.0.0.1:8080/v1")]
    llm_url: String,
    /// Model name the server knows (--writer llm).
    #[arg(long, default_value = "default")]
    model: String,
    #[command(flatten)]
    args: LibraryArgs,
}

pub(crate) fn run(a: &LearnArgs) -> Result<()> {
    let goal: Goal = a.goal.parse().context("--goal")?;
    let mut op = ScriptedOperator::new(World::new(
        crate::scene_cmd::load_scene(&a.scene)?,
        SimConfig::default(),
    ));
    for before in a.after.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let before: Goal = before.parse().context("--after")?;
        op.carry_out(&before)
            .with_context(|| format!("--after {before}: carrying it out in the simulator"))?;
    }
    let start = goalfilter_session::from_sim::skill_scene(&op.world);
    let index = op
        .world
        .scene()
        .index_of(anchor_of(&goal))
        .with_context(|| {
            format!(
                "--goal: no object {} in the scene {} (it has {})",
                anchor_of(&goal),
                a.scene,
                op.world.scene().object_ids()
            )
        })?;
    let object = start
        .object(&goal.object)
        .with_context(|| format!("--goal: no object {} in the scene {}", goal.object, a.scene))?;
    let kinds = object_kinds(object);
    op.start_trace(index);
    op.achieve(&goal)?;
    anyhow::ensure!(
        evaluate(&op.world, &goal) == Truth::Holds,
        "the demonstration did not achieve {goal}"
    );
    let mut recorder = Recorder::new(goal.clone(), 4096);
    recorder.extend(
        op.take_trace()
            .iter()
            .map(goalfilter_session::from_sim::episode_sample),
    );
    let demonstration = recorder.finish(&CompressionConfig::default())?;
    let path = path_of(&a.args);
    let mut library = open_or_create(&path)?;
    let previous = library.retrieve(&goal, &kinds)?;
    let mut writer: Box<dyn SkillWriter> = match a.writer {
        WriterKind::Demonstration => Box::new(DemonstrationWriter::new(
            DemonstrationWriterConfig::default(),
        )?),
        WriterKind::Llm => Box::new(LlmSkillWriter::new(LlmConfig {
            base_url: a.llm_url.clone(),
            model: a.model.clone(),
            ..LlmSkillWriter::default_config()
        })?),
    };
    let runner = SkillRunner::new(Budget::default())?;
    let request = WriteRequest {
        goal: &goal,
        demonstration: &demonstration,
        previous: previous.as_ref().map(|p| goalfilter_skills::Previous {
            label: &p.key.label,
            version: p.version.version,
            source: &p.version.source,
        }),
        scene: &start,
    };
    let version = learn(
        &mut library,
        writer.as_mut(),
        &runner,
        &request,
        kinds[0],
        now_unix_ms(),
    )?;
    let label = goal.to_string();
    let head = library
        .head(&label)?
        .context("the new version is not in the library")?;
    if a.args.json {
        println!(
            "{}",
            json!({
                "library": path.display().to_string(),
                "label": label,
                "version": version,
                "provenance": head.provenance.as_str(),
                "refined_from": previous.as_ref().map(|p| format!("{} v{}", p.key.label, p.version.version)),
                "demonstration_waypoints": demonstration.waypoints.len(),
                "note": head.note,
                "source": head.source,
            })
        );
    } else {
        println!(
            "{}: {label} v{version} ({}) — {}",
            path.display(),
            head.provenance,
            head.note
        );
        println!("{}", head.source.trim_end());
    }
    Ok(())
}
