//! `goalfilter bench sim`: simulated seconds per wall second.

use std::time::{Duration, Instant};

use anyhow::{Result, ensure};
use clap::Args;
use goalfilter_core::{Goal, Gripper, PerceivedState, RobotCommand, SceneSource, Twist};
use goalfilter_sim::{SimConfig, World, evaluate};
use serde::Serialize;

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

pub(crate) fn run(args: &SimArgs) -> Result<()> {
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
        world.perceive(std::time::Duration::ZERO, &mut perceived);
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
