//! `goalfilter bench …`: measurements that print figures (JSON with `--json`).

use std::time::{Duration, Instant};

use anyhow::{Context, Result, ensure};
use clap::{Args, Subcommand};
use goalfilter_core::alloc_counter::allocations_on_this_thread;
use goalfilter_core::workload::Workload;
use goalfilter_core::{
    Alignment, Config, Goal, Gripper, PerceivedState, RobotCommand, SceneSource, Twist,
};
use goalfilter_sim::{SimConfig, World, evaluate};
use serde::Serialize;

#[derive(Debug, Subcommand)]
pub(crate) enum BenchCommand {
    /// Time the core's control tick and count its allocations.
    ///
    /// The tick (smoothing, every particle's assistive action, the weight update, arbitration,
    /// blending) runs on a synthetic workload: N goals on a ring, half with three-waypoint plans,
    /// a simulated human who moves, pauses and pulls away. Reports per-tick percentiles and
    /// allocations per tick (which must be 0).
    Tick(TickArgs),
    /// Time the simulator: a session in a built-in scene with a straight-line scripted operator.
    ///
    /// The operator visits every graspable object in turn in straight lines, grasps it, carries
    /// it to the home pose and lets go; every step also perceives the scene and evaluates a goal,
    /// as a session does. Reports simulated seconds per wall second (`real_time_factor`).
    Sim(SimArgs),
}

#[derive(Debug, Args)]
pub(crate) struct SimArgs {
    /// A scene file, or the name of a built-in scene.
    #[arg(long, default_value = "kitchen")]
    scene: String,
    /// Simulated length of the session, seconds.
    #[arg(long, default_value_t = 90.0)]
    seconds: f64,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct SimReport {
    bench: &'static str,
    scene: String,
    simulated_s: f64,
    steps: u64,
    wall_s: f64,
    real_time_factor: f64,
    step_mean_ns: f64,
    grasps: u32,
}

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

pub(crate) fn run(cmd: &BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Tick(args) => {
            let report = bench_tick(args)?;
            if args.json {
                println!("{}", serde_json::to_string(&report)?);
            } else {
                print_table(&report);
            }
            Ok(())
        }
        BenchCommand::Sim(args) => {
            let report = bench_sim(args)?;
            if args.json {
                println!("{}", serde_json::to_string(&report)?);
            } else {
                println!(
                    "simulator, scene {:?}: {:.0} s simulated in {:.4} s",
                    report.scene, report.simulated_s, report.wall_s
                );
                println!(
                    "  real-time factor {:.0}×, {:.0} ns per step, {} grasps",
                    report.real_time_factor, report.step_mean_ns, report.grasps
                );
            }
            Ok(())
        }
    }
}

fn bench_sim(args: &SimArgs) -> Result<SimReport> {
    ensure!(
        args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 86_400.0,
        "--seconds must be between 0 and 86400, got {}",
        args.seconds
    );
    let scene = crate::scene_cmd::load_scene(&args.scene)?;
    let mut world = World::new(scene, SimConfig::default());
    let step_s = world.config().step.as_secs_f64();
    let steps =
        Duration::from_secs_f64(args.seconds).as_nanos() / world.config().step.as_nanos().max(1);
    let steps = u64::try_from(steps).unwrap_or(u64::MAX);
    let targets: Vec<usize> = (0..world.scene().objects.len())
        .filter(|&i| world.scene().objects[i].affordances.graspable)
        .collect();
    ensure!(
        !targets.is_empty(),
        "scene {:?} has nothing graspable to script",
        world.scene().name
    );
    let home = world.scene().home.position_m;
    let goals: Vec<Goal> = targets
        .iter()
        .map(|&i| Goal::new("pick", world.scene().objects[i].id.as_str()))
        .collect();
    let mut perceived = PerceivedState::default();
    let (mut leg, mut carrying, mut grasps) = (0usize, false, 0u32);
    let start = Instant::now();
    for _ in 0..steps {
        let target = targets[leg % targets.len()];
        let goal_m = if carrying {
            home
        } else {
            world.objects()[target].world_from_object.position_m
        };
        let error = goal_m - world.world_from_ee().position_m;
        let arrived = error.norm() < 0.005;
        let v = error * 4.0;
        let v = if v.norm() > 0.2 {
            v * (0.2 / v.norm())
        } else {
            v
        };
        let gripper = match (carrying, arrived) {
            (false, true) => {
                carrying = true;
                grasps += 1;
                Gripper::Closed
            }
            (true, true) => {
                carrying = false;
                leg += 1;
                Gripper::Open
            }
            (c, false) => {
                if c {
                    Gripper::Closed
                } else {
                    Gripper::Open
                }
            }
        };
        world.step(&RobotCommand {
            twist: Twist::linear(v.x, v.y, v.z),
            gripper,
        });
        world.perceive(&mut perceived);
        std::hint::black_box(evaluate(&world, &goals[leg % goals.len()]));
    }
    let wall_s = start.elapsed().as_secs_f64();
    let simulated_s = steps as f64 * step_s;
    Ok(SimReport {
        bench: "sim",
        scene: world.scene().name.clone(),
        simulated_s,
        steps,
        wall_s,
        real_time_factor: simulated_s / wall_s.max(1e-9),
        step_mean_ns: wall_s * 1e9 / steps.max(1) as f64,
        grasps,
    })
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
