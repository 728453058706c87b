//! `goalfilter bench skills`: what skills cost. Script → plan per starter skill (the first run,
//! which compiles, and warm runs from the bytecode cache), retrieval from a library, writing a
//! skill from a demonstration, and the per-tick cost of tracking N skill plans.

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use goalfilter_core::compress::CompressionConfig;
use goalfilter_core::{Goal, PerceivedState, PlanTracker, SceneSource, TrackerConfig};
use goalfilter_sim::{ScriptedOperator, SimConfig, World, builtin_scene};
use goalfilter_skills::{
    Budget, DemonstrationWriter, DemonstrationWriterConfig, Recorder, STARTER_SKILLS, SkillLibrary,
    SkillRunner, SkillScene, SkillWriter, WriteRequest, anchor_of, load_starter_skills,
    object_kinds,
};
use serde::Serialize;

#[derive(Debug, Args)]
pub(crate) struct SkillsArgs {
    /// Repetitions to take the median over.
    #[arg(long, default_value_t = 200)]
    repeats: usize,
    /// Ticks for the tracking measurement.
    #[arg(long, default_value_t = 20_000)]
    ticks: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct ScriptTiming {
    skill: &'static str,
    goal: &'static str,
    scene: &'static str,
    waypoints: usize,
    first_run_us: f64,
    warm_run_us: f64,
}

#[derive(Debug, Serialize)]
struct TrackingTiming {
    plans: usize,
    tick_ns_p50: f64,
    tick_ns_p99: f64,
    ns_per_plan: f64,
}

#[derive(Debug, Serialize)]
struct SkillsReport {
    bench: &'static str,
    scripts: Vec<ScriptTiming>,
    retrieve_us: f64,
    demonstration_to_skill_us: f64,
    tracking: Vec<TrackingTiming>,
}

/// A goal of the built-in scenes for each starter skill.
const CASES: &[(&str, &str, &str)] = &[
    ("open(hinged)", "open(oven)", "kitchen"),
    ("close(hinged)", "close(oven)", "kitchen"),
    ("open(sliding)", "open(drawer)", "storage"),
    ("close(sliding)", "close(drawer)", "storage"),
    ("pick(graspable)", "pick(bread)", "kitchen"),
    ("place(graspable)", "place(bread, plate)", "kitchen"),
    (
        "stack(graspable)",
        "stack(block_red, block_blue)",
        "storage",
    ),
    ("wipe(wiper)", "wipe(sponge, plate)", "kitchen"),
    ("pour(pourable)", "pour(coffee_pot, mug)", "kitchen"),
    ("press(button)", "press(light_switch)", "storage"),
];

fn us(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_unstable_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn time_us(repeats: usize, mut f: impl FnMut()) -> f64 {
    median(
        (0..repeats)
            .map(|_| {
                let start = Instant::now();
                f();
                us(start.elapsed())
            })
            .collect(),
    )
}

fn scene_of(name: &str) -> Result<SkillScene> {
    let world = World::new(builtin_scene(name)?, SimConfig::default());
    Ok(goalfilter_session::from_sim::skill_scene(&world))
}

fn scripts(repeats: usize) -> Result<Vec<ScriptTiming>> {
    let mut out = Vec::new();
    for &(label, goal, scene_name) in CASES {
        let skill = STARTER_SKILLS
            .iter()
            .find(|s| s.label == label)
            .with_context(|| format!("no starter skill {label}"))?;
        let goal_parsed: Goal = goal.parse()?;
        let scene = scene_of(scene_name)?;
        // A fresh runner: the first run compiles.
        let runner = SkillRunner::new(Budget::default())?;
        let start = Instant::now();
        let plan = runner.plan(label, skill.source, &goal_parsed, &scene)?;
        let first_run_us = us(start.elapsed());
        let warm_run_us = time_us(repeats, || {
            std::hint::black_box(runner.plan(label, skill.source, &goal_parsed, &scene).ok());
        });
        out.push(ScriptTiming {
            skill: label,
            goal,
            scene: scene_name,
            waypoints: plan.waypoints().len(),
            first_run_us,
            warm_run_us,
        });
    }
    Ok(out)
}

fn demonstration_to_skill(repeats: usize) -> Result<f64> {
    let goal: Goal = "open(oven)".parse()?;
    let world = World::new(builtin_scene("kitchen")?, SimConfig::default());
    let scene = goalfilter_session::from_sim::skill_scene(&world);
    let index = world
        .scene()
        .index_of(anchor_of(&goal))
        .context("no oven in the kitchen")?;
    let mut op = ScriptedOperator::new(world);
    op.start_trace(index);
    op.achieve(&goal)?;
    let trace = op.take_trace();
    let mut writer = DemonstrationWriter::new(DemonstrationWriterConfig::default())?;
    let mut failed = None;
    let t = time_us(repeats, || {
        let mut recorder = Recorder::new(goal.clone(), trace.len());
        recorder.extend(
            trace
                .iter()
                .map(goalfilter_session::from_sim::episode_sample),
        );
        let written = recorder
            .finish(&CompressionConfig::default())
            .and_then(|demo| {
                writer.write(&WriteRequest {
                    goal: &goal,
                    demonstration: &demo,
                    previous: None,
                    scene: &scene,
                })
            });
        if let Err(e) = written {
            failed = Some(e);
        }
    });
    match failed {
        Some(e) => Err(e.into()),
        None => Ok(t),
    }
}

fn tracking(ticks: usize) -> Result<Vec<TrackingTiming>> {
    let world = World::new(builtin_scene("kitchen")?, SimConfig::default());
    let scene = goalfilter_session::from_sim::skill_scene(&world);
    let runner = SkillRunner::new(Budget::default())?;
    let mut perceived = PerceivedState::default();
    world.perceive(std::time::Duration::ZERO, &mut perceived);
    // The kitchen's skill plans, repeated to N trackers.
    let mut plans = Vec::new();
    for &(label, goal, _) in CASES.iter().filter(|c| c.2 == "kitchen") {
        let skill = STARTER_SKILLS.iter().find(|s| s.label == label);
        let goal: Goal = goal.parse()?;
        if let Some(skill) = skill {
            plans.push((
                goal.clone(),
                runner.plan(label, skill.source, &goal, &scene)?,
            ));
        }
    }
    let cfg = TrackerConfig::default();
    let mut out = Vec::new();
    for n in [4usize, 16, 64] {
        let mut trackers: Vec<(Goal, PlanTracker)> = (0..n)
            .map(|i| {
                let (goal, plan) = &plans[i % plans.len()];
                let mut t = PlanTracker::new();
                t.set_plan(Some(plan.clone()));
                (goal.clone(), t)
            })
            .collect();
        let mut samples = Vec::with_capacity(ticks);
        for _ in 0..ticks {
            let start = Instant::now();
            for (goal, tracker) in &mut trackers {
                std::hint::black_box(tracker.assistive_action(&perceived, &goal.object, &cfg));
            }
            samples.push(start.elapsed().as_secs_f64() * 1e9);
        }
        samples.sort_unstable_by(f64::total_cmp);
        let p50 = samples[samples.len() / 2];
        out.push(TrackingTiming {
            plans: n,
            tick_ns_p50: p50,
            tick_ns_p99: samples[samples.len() * 99 / 100],
            ns_per_plan: p50 / n as f64,
        });
    }
    Ok(out)
}

pub(crate) fn run(args: &SkillsArgs) -> Result<()> {
    anyhow::ensure!(
        args.repeats >= 1 && args.ticks >= 100,
        "--repeats must be at least 1 and --ticks at least 100"
    );
    let mut library = SkillLibrary::in_memory()?;
    load_starter_skills(&mut library, 0)?;
    let kitchen = scene_of("kitchen")?;
    let goal: Goal = "open(microwave)".parse()?;
    let kinds = object_kinds(kitchen.object(&goal.object).context("no microwave")?);
    let retrieve_us = time_us(args.repeats, || {
        std::hint::black_box(library.retrieve(&goal, &kinds).ok());
    });
    let report = SkillsReport {
        bench: "skills",
        scripts: scripts(args.repeats)?,
        retrieve_us,
        demonstration_to_skill_us: demonstration_to_skill(args.repeats.min(50))?,
        tracking: tracking(args.ticks)?,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    println!(
        "script → plan (median of {} warm runs; the first run compiles):",
        args.repeats
    );
    for s in &report.scripts {
        println!(
            "  {:<17} {:<30} {:>3} waypoints  first {:>7.0} µs  warm {:>6.0} µs",
            s.skill, s.goal, s.waypoints, s.first_run_us, s.warm_run_us
        );
    }
    println!(
        "retrieval by kind (open(microwave) → open(hinged)): {:.0} µs",
        report.retrieve_us
    );
    println!(
        "demonstration of open(oven) → compressed → script: {:.0} µs",
        report.demonstration_to_skill_us
    );
    println!("tracking N skill plans in one tick:");
    for t in &report.tracking {
        println!(
            "  N = {:>3}: p50 {:>7.0} ns, p99 {:>7.0} ns, {:.0} ns per plan",
            t.plans, t.tick_ns_p50, t.tick_ns_p99, t.ns_per_plan
        );
    }
    Ok(())
}
