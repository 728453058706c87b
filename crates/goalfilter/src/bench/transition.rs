//! `goalfilter bench transition`: the cost of binning, the coverage stop and a built-in
//! transition, none of which may slow a session down.

use std::time::{Duration, Instant};

use anyhow::Result;
use clap::Args;
use goalfilter_core::{
    Belief, CoverageConfig, CoverageSampler, GoalProposer, History, Proposal, ProposalContext,
    Stopping, run_transition,
};
use goalfilter_llm::{BuiltinProposer, SceneCanonicaliser};
use goalfilter_sim::{SimConfig, World, describe, facts};
use serde::Serialize;

#[derive(Debug, Args)]
pub(crate) struct TransitionArgs {
    /// A scene file, or the name of a built-in scene.
    #[arg(long, default_value = "kitchen")]
    scene: String,
    /// Repetitions to take the median over.
    #[arg(long, default_value_t = 200)]
    repeats: usize,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct TransitionReport {
    bench: &'static str,
    scene: String,
    proposals: usize,
    binning_coverage_1000_us: f64,
    builtin_transition_us: f64,
    builtin_transition_samples: usize,
    builtin_transition_goals: usize,
}

fn median_us(mut samples: Vec<Duration>) -> f64 {
    samples.sort_unstable();
    samples
        .get(samples.len() / 2)
        .map_or(0.0, |d| d.as_secs_f64() * 1e6)
}

pub(crate) fn run(args: &TransitionArgs) -> Result<()> {
    anyhow::ensure!(args.repeats >= 1, "--repeats must be at least 1");
    let world = World::new(
        crate::scene_cmd::load_scene(&args.scene)?,
        SimConfig::default(),
    );
    let facts = facts(&world);
    let description = describe(&world);
    let (history, current) = (History::default(), Belief::default());
    let context = |seed| ProposalContext {
        description: &description,
        facts: &facts,
        history: &history,
        current: &current,
        none_aligned: false,
        now: Duration::ZERO,
        seed,
    };
    let canonicaliser = SceneCanonicaliser::new(&facts);
    // 1,000 proposals as the built-in proposer words them (synonyms, labels, a tail of odd ones).
    let texts = BuiltinProposer::default().sample(&context(7), 1000, 0)?;
    let proposals: Vec<Proposal> = texts.into_iter().map(Proposal::parse).collect();
    let all = CoverageConfig {
        stopping: Stopping::Fixed {
            samples: proposals.len(),
        },
        max_samples: proposals.len(),
        ..CoverageConfig::default()
    };
    let binning: Vec<Duration> = (0..args.repeats)
        .map(|_| {
            let start = Instant::now();
            let mut sampler = CoverageSampler::new(all.clone());
            for p in &proposals {
                sampler.push(p, &canonicaliser);
            }
            std::hint::black_box(sampler.finish());
            start.elapsed()
        })
        .collect();
    let mut last = None;
    let transitions: Vec<Duration> = (0..args.repeats)
        .map(|k| {
            let start = Instant::now();
            let outcome = run_transition(
                &mut BuiltinProposer::default(),
                &context(k as u64),
                &CoverageConfig::default(),
                &SceneCanonicaliser::new(&facts),
            );
            let elapsed = start.elapsed();
            last = Some(outcome);
            elapsed
        })
        .collect();
    let last = last.map(|o| o.set);
    let report = TransitionReport {
        bench: "transition",
        scene: world.scene().name.clone(),
        proposals: proposals.len(),
        binning_coverage_1000_us: median_us(binning),
        builtin_transition_us: median_us(transitions),
        builtin_transition_samples: last.as_ref().map_or(0, |s| s.counted),
        builtin_transition_goals: last.as_ref().map_or(0, |s| s.prior.len()),
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!("transition machinery, scene {:?}", report.scene);
        println!(
            "  binning + coverage over {} proposals: {:.0} µs (median)",
            report.proposals, report.binning_coverage_1000_us
        );
        println!(
            "  one built-in transition (incl. building the canonicaliser): {:.0} µs (median); last: {} samples, {} goals",
            report.builtin_transition_us,
            report.builtin_transition_samples,
            report.builtin_transition_goals
        );
    }
    Ok(())
}
