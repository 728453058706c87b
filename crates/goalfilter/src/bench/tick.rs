//! `goalfilter bench tick`: the control tick's latency and allocations at several goal-set
//! sizes, with and without skill plans, against the numpy baseline in the same run.

use std::time::{Duration, Instant};

use anyhow::{Context, Result, ensure};
use clap::Args;
use goalfilter_core::alloc_counter::allocations_on_this_thread;
use goalfilter_core::workload::Workload;
use goalfilter_core::{Alignment, Config};
use serde::Serialize;

mod numpy;

/// Untimed ticks before each block, on both sides: a core that waited for the other side's
/// block runs slower for a while (a virtual machine's, here, by half), and the block should
/// time the tick, not the wake-up.
const SETTLE: Duration = Duration::from_millis(20);

#[derive(Debug, Args)]
pub(crate) struct TickArgs {
    /// Numbers of particles (goals) in the belief, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [4, 32, 256])]
    particles: Vec<usize>,
    /// Ticks to time per run, after warm-up.
    #[arg(long, default_value_t = 100_000)]
    ticks: usize,
    /// Blocks each run is timed in, the runs of a size (with and without plans, numpy's) taking
    /// turns block by block, so that a machine that changes speed changes it for all of them.
    #[arg(long, default_value_t = 10)]
    rounds: usize,
    /// Ticks to run before timing (fills the smoothing window, settles caches).
    #[arg(long, default_value_t = 2_000)]
    warmup: usize,
    /// Control rate the workload's timestamps assume, Hz.
    #[arg(long, default_value_t = 1000.0)]
    rate_hz: f64,
    /// Only the straight-line action (no plans), the work the numpy baseline does; without
    /// it, every size runs both ways.
    #[arg(long)]
    no_plans: bool,
    /// Ticks the numpy baseline times per size, after the same warm-up (0: leave it out).
    #[arg(long, default_value_t = 20_000)]
    numpy_ticks: usize,
    /// The Python with numpy that runs the baseline.
    #[arg(long, default_value = "python3")]
    python: String,
    /// The baseline's script; by default the one in the bench folder here, else the source tree's.
    #[arg(long)]
    numpy_script: Option<std::path::PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// One timed run: one size, with or without plans.
#[derive(Debug, Serialize)]
struct TickRun {
    particles: usize,
    plans: bool,
    p50_ns: u64,
    p90_ns: u64,
    p99_ns: u64,
    max_ns: u64,
    mean_ns: f64,
    /// The median per particle: flat when the cost is linear in N.
    p50_ns_per_particle: f64,
    allocs_per_tick: f64,
    ticks_aligned: usize,
    ticks_none_aligned: usize,
    ticks_assisted: usize,
    /// Each block's p50, in the order the blocks ran.
    block_p50_ns: Vec<u64>,
}

/// Per size: the numpy baseline's and the plans' cost against the straight-line tick's.
#[derive(Debug, Serialize)]
struct Ratio {
    particles: usize,
    /// numpy's p50 over the straight-line tick's (the aim: ≥ 100).
    numpy_over_straight_p50: Option<f64>,
    /// The tick with plans over the straight-line tick, p50 (the aim: ≤ 1.5).
    plans_over_straight_p50: Option<f64>,
    /// The same two ratios taken block by block — each block's p50 over the straight-line
    /// block's of the same round, which ran within milliseconds of it — and their median: on a
    /// machine whose speed drifts, the ratio of two pooled medians mixes moods, this does not.
    numpy_over_straight_paired: Option<f64>,
    plans_over_straight_paired: Option<f64>,
}

#[derive(Debug, Serialize)]
struct TickReport {
    bench: &'static str,
    ticks: usize,
    warmup: usize,
    rounds: usize,
    rate_hz: f64,
    /// Median cost of the two clock reads around each tick, included in every sample.
    timer_overhead_ns: u64,
    runs: Vec<TickRun>,
    numpy: numpy::NumpyReport,
    ratios: Vec<Ratio>,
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
        !args.particles.is_empty() && args.particles.iter().all(|&n| n >= 1),
        "--particles must list sizes of at least 1, got {:?}",
        args.particles
    );
    ensure!(
        args.ticks >= 1,
        "--ticks must be at least 1, got {}",
        args.ticks
    );
    ensure!(
        (1..=args.ticks).contains(&args.rounds),
        "--rounds must be between 1 and --ticks ({}), got {}",
        args.ticks,
        args.rounds
    );
    ensure!(
        args.rate_hz.is_finite() && (1.0..=100_000.0).contains(&args.rate_hz),
        "--rate-hz must be between 1 and 100000, got {}",
        args.rate_hz
    );
    let dt = Duration::from_secs_f64(1.0 / args.rate_hz);
    let mut numpy = numpy::NumpyReport::new(args, dt);
    let mut runs = Vec::new();
    for &n in &args.particles {
        let mut straight = Stream::new(n, false, dt, args)?;
        let mut planned = if args.no_plans {
            None
        } else {
            Some(Stream::new(n, true, dt, args)?)
        };
        let mut baseline = numpy.start(args, n);
        // Blocks in turn, so that all three meet the same moods of a shared machine.
        for round in 0..args.rounds {
            let share =
                |total: usize| total / args.rounds + usize::from(round < total % args.rounds);
            straight.block(share(args.ticks));
            if let Some(p) = planned.as_mut() {
                p.block(share(args.ticks));
            }
            if let Some(b) = baseline.as_mut() {
                numpy.block(b, share(args.numpy_ticks));
            }
        }
        if let Some(b) = baseline {
            numpy.finish(b, n)?;
        }
        runs.push(straight.report());
        runs.extend(planned.map(Stream::report));
    }
    let mut buffer = vec![0; args.ticks.min(100_000)];
    let timer_overhead_ns = timer_overhead_ns(&mut buffer);
    let ratios = args
        .particles
        .iter()
        .map(|&n| {
            let p50 = |plans: bool| {
                runs.iter()
                    .find(|r| r.particles == n && r.plans == plans)
                    .map(|r| r.p50_ns as f64)
            };
            let blocks = |plans: bool| {
                runs.iter()
                    .find(|r| r.particles == n && r.plans == plans)
                    .map(|r| r.block_p50_ns.as_slice())
            };
            Ratio {
                particles: n,
                numpy_over_straight_p50: numpy.p50_ns(n).zip(p50(false)).map(|(a, b)| a / b),
                plans_over_straight_p50: p50(true).zip(p50(false)).map(|(a, b)| a / b),
                numpy_over_straight_paired: paired(numpy.block_p50_ns(n), blocks(false)),
                plans_over_straight_paired: paired(blocks(true), blocks(false)),
            }
        })
        .collect();
    Ok(TickReport {
        bench: "tick",
        ticks: args.ticks,
        warmup: args.warmup,
        rounds: args.rounds,
        rate_hz: args.rate_hz,
        timer_overhead_ns,
        runs,
        numpy,
        ratios,
    })
}

/// One workload timed in blocks: its samples and counts so far.
struct Stream {
    workload: Workload,
    particles: usize,
    plans: bool,
    samples_ns: Vec<u64>,
    allocations: u64,
    aligned: usize,
    none_aligned: usize,
    assisted: usize,
    block_p50_ns: Vec<u64>,
}

impl Stream {
    /// The workload with `n` goals (with plans or not), warmed up.
    fn new(n: usize, plans: bool, dt: Duration, args: &TickArgs) -> Result<Self> {
        let mut workload =
            Workload::ring(n, dt, Config::default()).context("building the synthetic workload")?;
        if !plans {
            workload = workload.without_plans();
        }
        for _ in 0..args.warmup {
            workload.step();
        }
        Ok(Self {
            workload,
            particles: n,
            plans,
            samples_ns: Vec::with_capacity(args.ticks),
            allocations: 0,
            aligned: 0,
            none_aligned: 0,
            assisted: 0,
            block_p50_ns: Vec::with_capacity(args.rounds),
        })
    }

    /// Times `ticks` more ticks, after [`SETTLE`] of untimed ones.
    fn block(&mut self, ticks: usize) {
        let w = &mut self.workload;
        let settle = Instant::now();
        while settle.elapsed() < SETTLE {
            w.step();
        }
        let start = self.samples_ns.len();
        let before = allocations_on_this_thread();
        for _ in 0..ticks {
            let input = w.input();
            let start = Instant::now();
            let command = w.controller.tick(std::hint::black_box(&input), &w.state);
            let elapsed = start.elapsed();
            self.samples_ns
                .push(u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX));
            match command.alignment {
                Alignment::Aligned => self.aligned += 1,
                Alignment::NoneAligned => self.none_aligned += 1,
                Alignment::Unknown => {}
            }
            self.assisted += usize::from(command.assisted.is_some());
            w.advance(&command);
        }
        self.allocations += allocations_on_this_thread() - before;
        self.block_p50_ns.push(block_p50(&self.samples_ns, start));
    }

    fn report(mut self) -> TickRun {
        let samples = &mut self.samples_ns;
        let ticks = samples.len().max(1);
        let mean_ns = samples.iter().map(|&v| v as f64).sum::<f64>() / ticks as f64;
        samples.sort_unstable();
        let pct = |per_mille| percentile(samples, per_mille);
        TickRun {
            particles: self.particles,
            plans: self.plans,
            p50_ns: pct(500),
            p90_ns: pct(900),
            p99_ns: pct(990),
            max_ns: pct(1000),
            mean_ns,
            p50_ns_per_particle: pct(500) as f64 / self.particles as f64,
            allocs_per_tick: self.allocations as f64 / ticks as f64,
            ticks_aligned: self.aligned,
            ticks_none_aligned: self.none_aligned,
            ticks_assisted: self.assisted,
            block_p50_ns: self.block_p50_ns,
        }
    }
}

/// The median over rounds of `over[r] / under[r]`; `None` when either is missing or they
/// differ in length.
fn paired(over: Option<&[u64]>, under: Option<&[u64]>) -> Option<f64> {
    let (over, under) = (over?, under?);
    if over.len() != under.len() || over.is_empty() {
        return None;
    }
    let mut ratios: Vec<f64> = over
        .iter()
        .zip(under)
        .map(|(&a, &b)| a as f64 / b.max(1) as f64)
        .collect();
    ratios.sort_unstable_by(f64::total_cmp);
    let mid = ratios.len() / 2;
    Some(if ratios.len() % 2 == 1 {
        ratios[mid]
    } else {
        f64::midpoint(ratios[mid - 1], ratios[mid])
    })
}

/// The p50 of the samples from `start` on (this block's).
fn block_p50(samples: &[u64], start: usize) -> u64 {
    let mut block = samples.get(start..).unwrap_or_default().to_vec();
    block.sort_unstable();
    percentile(&block, 500)
}

/// The nearest-rank percentile, in thousandths, of `sorted` (0 when empty).
fn percentile(sorted: &[u64], per_mille: usize) -> u64 {
    sorted
        .get(sorted.len().saturating_sub(1) * per_mille / 1000)
        .copied()
        .unwrap_or(0)
}

/// The median time of two back-to-back clock reads, measured into `buffer` (reused storage).
fn timer_overhead_ns(buffer: &mut [u64]) -> u64 {
    for slot in buffer.iter_mut() {
        let start = Instant::now();
        let elapsed = std::hint::black_box(start).elapsed();
        *slot = u64::try_from(elapsed.as_nanos()).unwrap_or(u64::MAX);
    }
    buffer.sort_unstable();
    buffer.get(buffer.len() / 2).copied().unwrap_or(0)
}

fn print_table(r: &TickReport) {
    println!(
        "the tick, {} ticks at {} Hz in {} blocks taking turns, after {} of warm-up (timer overhead {} ns, included)",
        r.ticks, r.rate_hz, r.rounds, r.warmup, r.timer_overhead_ns
    );
    println!("      N  plans     p50 ns   p99 ns   max ns  ns/particle  allocs/tick");
    for run in &r.runs {
        println!(
            "  {:>5}  {:<5} {:>9} {:>8} {:>8} {:>12.1} {:>12}",
            run.particles,
            if run.plans { "half" } else { "none" },
            run.p50_ns,
            run.p99_ns,
            run.max_ns,
            run.p50_ns_per_particle,
            run.allocs_per_tick
        );
    }
    numpy::print_table(&r.numpy);
    for ratio in &r.ratios {
        let show = |v: Option<f64>| v.map_or_else(|| "–".to_owned(), |v| format!("{v:.2}"));
        println!(
            "  N = {:>3}: numpy p50 / straight-line p50 = {}; with plans / straight-line = {}",
            ratio.particles,
            show(ratio.numpy_over_straight_p50),
            show(ratio.plans_over_straight_p50)
        );
        println!(
            "           block by block, the median: numpy / straight-line = {}; with plans / straight-line = {}",
            show(ratio.numpy_over_straight_paired),
            show(ratio.plans_over_straight_paired)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(particles: Vec<usize>) -> TickArgs {
        TickArgs {
            particles,
            ticks: 5_000,
            rounds: 3,
            warmup: 1_000,
            rate_hz: 1000.0,
            no_plans: false,
            numpy_ticks: 0,
            python: "python3".to_owned(),
            numpy_script: None,
            json: true,
        }
    }

    #[test]
    fn the_report_is_ordered_and_counts_no_allocations() {
        let r = bench_tick(&args(vec![2, 8])).unwrap();
        assert_eq!(r.runs.len(), 4);
        for run in &r.runs {
            assert!(run.p50_ns <= run.p90_ns && run.p90_ns <= run.p99_ns);
            assert!(run.p99_ns <= run.max_ns);
            assert_eq!(run.allocs_per_tick, 0.0);
            assert_eq!(run.ticks_aligned + run.ticks_none_aligned, 5_000);
        }
        assert_eq!(r.ratios.len(), 2);
        assert!(r.ratios.iter().all(|q| q.plans_over_straight_p50.is_some()));
        assert!(
            r.ratios
                .iter()
                .all(|q| q.plans_over_straight_paired.is_some())
        );
        assert!(r.runs.iter().all(|run| run.block_p50_ns.len() == 3));
        assert!(r.ratios.iter().all(|q| q.numpy_over_straight_p50.is_none()));
        let json: serde_json::Value = serde_json::to_value(&r).unwrap();
        for key in ["p50_ns", "p99_ns", "max_ns", "allocs_per_tick", "plans"] {
            assert!(json["runs"][0].get(key).is_some(), "missing {key}");
        }
        assert!(json["numpy"].get("skipped").is_some(), "{json}");
    }

    #[test]
    fn paired_ratios_take_the_median_round() {
        // The machine halves its speed in round 2 (each round's ratio is still 2), and round 4 is
        // an outlier the median ignores.
        let over = [200, 400, 200, 2000];
        let under = [100, 200, 100, 100];
        assert_eq!(paired(Some(&over), Some(&under)), Some(2.0));
        assert_eq!(paired(Some(&over[..3]), Some(&under[..3])), Some(2.0));
        assert_eq!(paired(Some(&over[..2]), Some(&under)), None);
        assert_eq!(paired(None, Some(&under)), None);
        assert_eq!(block_p50(&[9, 9, 3, 1, 2], 2), 2);
    }

    #[test]
    fn bad_arguments_are_named() {
        let msg = bench_tick(&args(vec![0])).unwrap_err().to_string();
        assert!(msg.contains("--particles"), "{msg}");
        let msg = bench_tick(&TickArgs {
            rate_hz: f64::NAN,
            ..args(vec![4])
        })
        .unwrap_err()
        .to_string();
        assert!(msg.contains("--rate-hz"), "{msg}");
    }
}
