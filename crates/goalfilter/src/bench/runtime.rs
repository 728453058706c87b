//! `goalfilter bench runtime`: the whole session on the control thread in real time at a given
//! rate (1 kHz by default), reporting what a step costs and how many deadlines were missed.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde::Serialize;

use crate::demo_cmd::{DemoArgs, DemoProposer, execute};

#[derive(Debug, Args)]
pub(crate) struct RuntimeArgs {
    /// Control rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    rate_hz: f64,
    /// How long to run, seconds of real time.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// A scene file, or the name of a built-in scene (the simulated operator does all its
    /// tasks, with the paper's method and the built-in proposer).
    #[arg(long, default_value = "kitchen")]
    scene: String,
    /// An existing skill library (default: a temporary starter library).
    #[arg(long)]
    library: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct RuntimeReport {
    bench: &'static str,
    rate_hz: f64,
    seconds: f64,
    steps: u64,
    step_p50_us: f64,
    step_p99_us: f64,
    step_max_us: f64,
    deadline_misses: u64,
    miss_fraction: f64,
    real_time_priority: bool,
    device_poll_max_us: f64,
    goals_completed: usize,
    transitions: u64,
}

pub(crate) fn run(args: &RuntimeArgs) -> Result<()> {
    let demo = DemoArgs {
        scene: args.scene.clone(),
        user: "simulated".to_owned(),
        condition: "ours".to_owned(),
        proposer: DemoProposer::Builtin,
        llm_url: None,
        model: None,
        library: args.library.clone(),
        tasks: 0,
        seconds: Some(args.seconds),
        rate_hz: Some(args.rate_hz),
        fast: false,
        seed: 1,
        json: true,
        config: None,
        record: None,
        compare: 0,
        dashboard: None,
    };
    let outcome = execute(&demo)?;
    let s = outcome.summary;
    #[allow(clippy::cast_precision_loss)] // step counts are far below 2^52
    let report = RuntimeReport {
        bench: "runtime",
        rate_hz: args.rate_hz,
        seconds: args.seconds,
        steps: s.steps,
        step_p50_us: s.tick_p50_us,
        step_p99_us: s.tick_p99_us,
        step_max_us: s.tick_max_us,
        deadline_misses: s.deadline_misses,
        miss_fraction: s.deadline_misses as f64 / s.steps.max(1) as f64,
        real_time_priority: outcome.real_time_priority,
        device_poll_max_us: s.device_poll_max_us,
        goals_completed: s.goals_completed,
        transitions: s.transitions,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "{} steps at {} Hz: step p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {} deadline \
             misses ({:.3} %){}; device poll max {:.1} µs; {} goals completed, {} transitions",
            report.steps,
            report.rate_hz,
            report.step_p50_us,
            report.step_p99_us,
            report.step_max_us,
            report.deadline_misses,
            report.miss_fraction * 100.0,
            if report.real_time_priority {
                ", SCHED_FIFO"
            } else {
                ", normal scheduling"
            },
            report.device_poll_max_us,
            report.goals_completed,
            report.transitions
        );
    }
    Ok(())
}
