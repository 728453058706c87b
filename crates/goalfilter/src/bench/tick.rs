//! `goalfilter bench tick`: the control tick's latency and allocations.

use std::time::{Duration, Instant};

use anyhow::{Context, Result, ensure};
use clap::Args;
use goalfilter_core::alloc_counter::allocations_on_this_thread;
use goalfilter_core::workload::Workload;
use goalfilter_core::{Alignment, Config};
use serde::Serialize;

#[derive(Debug, Args)]
pub(crate) struct TickArgs {
    /// Number of particles (goals) in the belief.
    #[arg(long, default_value_t = 32)]
    particles: usize,
    /// Ticks to time, after warm-up.
    #[arg(long, default_value_t = 100_000)]
    ticks: usize,
    /// Ticks to run before timing (fills the smoothing window, settles caches).
    #[arg(long, default_value_t = 2_000)]
    warmup: usize,
    /// Control rate the workload's timestamps assume, Hz.
    #[arg(long, default_value_t = 1000.0)]
    rate_hz: f64,
    /// Give every goal the straight-line action (no plans), as the numpy baseline does.
    #[arg(long)]
    no_plans: bool,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct TickReport {
    bench: &'static str,
    particles: usize,
    ticks: usize,
    rate_hz: f64,
    plans: bool,
    p50_ns: u64,
    p90_ns: u64,
    p99_ns: u64,
    max_ns: u64,
    mean_ns: f64,
    allocs_per_tick: f64,
    /// Median cost of the two clock reads around each tick, included in every sample above.
    timer_overhead_ns: u64,
    ticks_aligned: usize,
    ticks_none_aligned: usize,
    ticks_assisted: usize,
}

pub(crate) fn run(args: &TickArgs) -> Result<()> {
    let report = bench_tick(args)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_table(&report);
    }
    Ok(())
}

fn bench_tick(args: &TickArgs) -> Result<TickReport> {
    ensure!(
        args.particles >= 1,
        "--particles must be at least 1, got {}",
        args.particles
    );
    ensure!(
        args.ticks >= 1,
        "--ticks must be at least 1, got {}",
        args.ticks
    );
    ensure!(
        args.rate_hz.is_finite() && (1.0..=100_000.0).contains(&args.rate_hz),
        "--rate-hz must be between 1 and 100000, got {}",
        args.rate_hz
    );
    let dt = Duration::from_secs_f64(1.0 / args.rate_hz);
    let mut w = Workload::ring(args.particles, dt, Config::default())
        .context("building the synthetic workload")?;
    if args.no_plans {
        w = w.without_plans();
    }
    for _ in 0..args.warmup {
        w.step();
    }
    let mut samples_ns: Vec<u64> = Vec::with_capacity(args.ticks);
    let (mut aligned, mut none_aligned, mut assisted) = (0, 0, 0);
    let allocations_before = allocations_on_this_thread();
    for _ in 0..args.ticks {
        let input = w.input();
        let start = Instant::now();
        let command = w.controller.tick(std::hint::black_box(&input), &w.state);
        let elapsed = start.elapsed();
        samples_ns.push(u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX));
        match command.alignment {
            Alignment::Aligned => aligned += 1,
            Alignment::NoneAligned => none_aligned += 1,
            Alignment::Unknown => {}
        }
        assisted += usize::from(command.assisted.is_some());
        w.advance(&command);
    }
    let allocations = allocations_on_this_thread() - allocations_before;
    let timer_overhead_ns = timer_overhead_ns(&mut samples_ns.clone());
    let mean_ns = samples_ns.iter().map(|&v| v as f64).sum::<f64>() / samples_ns.len() as f64;
    samples_ns.sort_unstable();
    // Nearest-rank percentile, in thousandths.
    let pct = |per_mille: usize| samples_ns[(samples_ns.len() - 1) * per_mille / 1000];
    Ok(TickReport {
        bench: "tick",
        particles: args.particles,
        ticks: args.ticks,
        rate_hz: args.rate_hz,
        plans: !args.no_plans,
        p50_ns: pct(500),
        p90_ns: pct(900),
        p99_ns: pct(990),
        max_ns: pct(1000),
        mean_ns,
        allocs_per_tick: allocations as f64 / args.ticks as f64,
        timer_overhead_ns,
        ticks_aligned: aligned,
        ticks_none_aligned: none_aligned,
        ticks_assisted: assisted,
    })
}

/// The median time of two back-to-back clock reads, measured into `buffer` (reused storage).
fn timer_overhead_ns(buffer: &mut [u64]) -> u64 {
    for slot in buffer.iter_mut() {
        let start = Instant::now();
        let elapsed = std::hint::black_box(start).elapsed();
        *slot = u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX);
    }
    buffer.sort_unstable();
    buffer[buffer.len() / 2]
}

fn print_table(r: &TickReport) {
    println!(
        "tick with {} particles ({}), {} ticks at {} Hz",
        r.particles,
        if r.plans {
            "half with plans"
        } else {
            "no plans"
        },
        r.ticks,
        r.rate_hz
    );
    println!("  p50  {:>9} ns", r.p50_ns);
    println!("  p90  {:>9} ns", r.p90_ns);
    println!("  p99  {:>9} ns", r.p99_ns);
    println!("  max  {:>9} ns", r.max_ns);
    println!("  mean {:>9.0} ns", r.mean_ns);
    println!("  allocations per tick: {}", r.allocs_per_tick);
    println!(
        "  timer overhead (included above): {} ns",
        r.timer_overhead_ns
    );
    println!(
        "  ticks aligned / none aligned / assisted: {} / {} / {}",
        r.ticks_aligned, r.ticks_none_aligned, r.ticks_assisted
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(particles: usize) -> TickArgs {
        TickArgs {
            particles,
            ticks: 5_000,
            warmup: 1_000,
            rate_hz: 1000.0,
            no_plans: false,
            json: true,
        }
    }

    #[test]
    fn the_report_is_ordered_and_counts_no_allocations() {
        let r = bench_tick(&args(8)).unwrap();
        assert!(r.p50_ns <= r.p90_ns && r.p90_ns <= r.p99_ns && r.p99_ns <= r.max_ns);
        assert_eq!(r.allocs_per_tick, 0.0);
        assert_eq!(r.ticks_aligned + r.ticks_none_aligned, r.ticks);
        let json: serde_json::Value = serde_json::to_value(&r).unwrap();
        for key in [
            "particles",
            "ticks",
            "p50_ns",
            "p99_ns",
            "max_ns",
            "allocs_per_tick",
        ] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
    }

    #[test]
    fn bad_arguments_are_named() {
        let msg = bench_tick(&args(0)).unwrap_err().to_string();
        assert!(msg.contains("--particles"), "{msg}");
        let msg = bench_tick(&TickArgs {
            rate_hz: f64::NAN,
            ..args(4)
        })
        .unwrap_err()
        .to_string();
        assert!(msg.contains("--rate-hz"), "{msg}");
    }
}
