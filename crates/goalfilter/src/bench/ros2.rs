//! `goalfilter bench ros2`: the session on the ROS 2 bridge against the simulator as a ROS 2
//! robot, three parties on loopback in one process (the robot, as the Zenoh router on Zenoh;
//! goalfilter's control thread with a `Joy` device; and the bench's own node). On DDS
//! (`--transport dds`) they use 127.0.0.1 only, which carries no multicast, in a domain of
//! their own ([`DDS_DOMAIN`]). The bench pushes the stick
//! and lets it go, again and again, and times each push from the `Joy` message it published to
//! the first `TwistStamped` it hears that moves: what a person's thumb waits for. That includes
//! waiting for the control loop's next step, up to one period. It also reports the control
//! loop's step cost and deadline misses with the bridge on.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use clap::Args;
use goalfilter_core::Unknown;
use goalfilter_ros2::bridge::{BridgeConfig, Ros2Workcell};
use goalfilter_ros2::msgs::{Joy, TwistStamped};
use goalfilter_ros2::node::{DdsConfig, Node, NodeConfig, ServiceMapping, Transport, ZenohConfig};
use goalfilter_ros2::sim_node::{SimNode, SimNodeConfig};
use goalfilter_session::{Condition, SessionConfig, virtual_session_in};
use goalfilter_sim::{SimConfig, World};
use goalfilter_skills::SkillLibrary;
use serde::Serialize;

use crate::runtime::{Pace, run_on_control_thread};

#[derive(Debug, Args)]
pub(crate) struct Ros2Args {
    /// Control rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    rate_hz: f64,
    /// How long to run, seconds.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// The wire: zenoh or dds.
    #[arg(long, default_value = "zenoh")]
    transport: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

/// The DDS domain the bench's nodes meet in, away from domain 0's.
const DDS_DOMAIN: u32 = 231;

/// How the three parties reach each other.
#[derive(Debug, Clone)]
enum Wire {
    /// Through a Zenoh router at this endpoint (the robot is the router).
    Zenoh(String),
    /// DDS on loopback.
    Dds,
}

impl Wire {
    fn node(&self, name: &str, router: bool) -> Result<Node> {
        let cfg = match self {
            Self::Zenoh(endpoint) => NodeConfig::named(name, ZenohConfig::at(endpoint, router)),
            Self::Dds => NodeConfig {
                domain: DDS_DOMAIN,
                ..NodeConfig::named(name, loopback_dds())
            },
        };
        Node::open(cfg).with_context(|| format!("opening the {name} node"))
    }

    fn domain(&self) -> u32 {
        match self {
            Self::Zenoh(_) => 0,
            Self::Dds => DDS_DOMAIN,
        }
    }

    fn transport(&self) -> Transport {
        match self {
            Self::Zenoh(endpoint) => ZenohConfig::peer_of(endpoint).into(),
            Self::Dds => loopback_dds().into(),
        }
    }
}

fn loopback_dds() -> DdsConfig {
    DdsConfig::loopback(ServiceMapping::default())
}

#[derive(Debug, Serialize)]
struct Report {
    transport: String,
    rate_hz: f64,
    seconds: f64,
    /// Pushes timed.
    pushes: usize,
    /// `Joy` out → the first moving `TwistStamped` in, microseconds.
    p50_us: f64,
    p99_us: f64,
    max_us: f64,
    /// Pushes no moving twist answered within 0.5 s.
    unanswered: usize,
    deadline_misses: u64,
    steps: u64,
    tick_p50_us: f64,
    tick_p99_us: f64,
    command_failures: u64,
}

/// The simulator as a ROS 2 robot, stepped at its rate until `stop`.
fn robot(wire: &Wire, stop: Arc<AtomicBool>) -> Result<std::thread::JoinHandle<Result<()>>> {
    let mut sim = SimNode::new(
        World::new(
            goalfilter_sim::builtin_scene("kitchen")?,
            SimConfig::default(),
        ),
        wire.node("sim_node", true)?,
        SimNodeConfig::default(),
    )?;
    Ok(std::thread::spawn(move || -> Result<()> {
        let start = Instant::now();
        let mut k = 0u32;
        while !stop.load(Ordering::Relaxed) {
            sim.step(0)?;
            k += 1;
            if let Some(left) = (Duration::from_millis(10) * k).checked_sub(start.elapsed()) {
                std::thread::sleep(left);
            }
        }
        Ok(())
    }))
}

/// Pushes and releases the stick until `until`; each push's latency to the first moving twist.
fn thumb(wire: &Wire, until: Instant) -> Result<(Vec<Duration>, usize)> {
    let mut me = wire.node("bench", false)?;
    let twists = me.subscription::<TwistStamped>(&BridgeConfig::default().topics.twist, 1000)?;
    let mut joy = me.publisher::<Joy>(&BridgeConfig::default().topics.joy, 10)?;
    let stick = |up: f32| Joy {
        axes: vec![0.0, up, 1.0, 0.0, 0.0, 1.0],
        buttons: vec![0; 8],
        ..Joy::default()
    };
    let (mut latencies, mut unanswered) = (Vec::new(), 0);
    std::thread::sleep(Duration::from_secs(1));
    while Instant::now() < until {
        // Let go, and wait for the arm to stand still.
        let still = Instant::now();
        while still.elapsed() < Duration::from_millis(400) {
            joy.publish(&stick(0.0), 0)?;
            std::thread::sleep(Duration::from_millis(20));
        }
        while twists.take().is_some() {}
        let pushed = Instant::now();
        joy.publish(&stick(1.0), 0)?;
        let answered = loop {
            if let Some(t) = twists.take() {
                if t.linear.x > 0.0 {
                    break Some(pushed.elapsed());
                }
            } else if pushed.elapsed() > Duration::from_millis(500) {
                break None;
            } else {
                // A short sleep, not a spin: on a small machine a spinning thread takes the
                // core Zenoh's threads need to deliver the very twist it waits for.
                std::thread::sleep(Duration::from_micros(50));
            }
        };
        match answered {
            Some(d) => latencies.push(d),
            None => unanswered += 1,
        }
        // Keep pushing a moment, as a thumb does.
        for _ in 0..5 {
            joy.publish(&stick(1.0), 0)?;
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    Ok((latencies, unanswered))
}

fn percentile_us(sorted: &[Duration], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // q in [0, 1]
    let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i].as_secs_f64() * 1e6
}

pub(crate) fn run(args: &Ros2Args) -> Result<()> {
    let wire = match args.transport.as_str() {
        "zenoh" => Wire::Zenoh(goalfilter_ros2::node::free_loopback_endpoint()?),
        "dds" => Wire::Dds,
        other => anyhow::bail!("--transport {other}: expected zenoh or dds"),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let robot = robot(&wire, Arc::clone(&stop))?;
    let until = Instant::now() + Duration::from_secs_f64(args.seconds);
    let thumb_wire = wire.clone();
    let thumb = std::thread::spawn(move || thumb(&thumb_wire, until));
    let scene = goalfilter_sim::builtin_scene("kitchen")?;
    let device = crate::joy_input::open(
        wire.transport(),
        wire.domain(),
        &BridgeConfig::default().topics.joy,
        crate::joy_input::JoyMapping::default(),
    )?;
    let make = move || -> Result<crate::runtime::Parts<Ros2Workcell>> {
        let workcell = Ros2Workcell::new(
            scene,
            wire.node("goalfilter", false)?,
            BridgeConfig::default(),
        )?;
        let mut cfg = SessionConfig::default();
        cfg.safety.state_stop_after = Duration::from_millis(100);
        let session = virtual_session_in(
            workcell,
            Condition::Teleop,
            cfg,
            SkillLibrary::in_memory()?,
            Duration::ZERO,
        )?;
        Ok((session, Box::new(Unknown(device)), None, None))
    };
    let pace = Pace {
        period: Duration::from_secs_f64(1.0 / args.rate_hz),
        limit: Duration::from_secs_f64(args.seconds + 0.5),
        real_time: true,
        status_every: Duration::from_secs(1),
        interrupt: None,
    };
    let (summary, _) = run_on_control_thread(make, pace, None, |_| {})?;
    let (mut latencies, unanswered) = thumb
        .join()
        .map_err(|_| anyhow!("the bench's thumb panicked"))??;
    stop.store(true, Ordering::Relaxed);
    robot
        .join()
        .map_err(|_| anyhow!("the simulated robot panicked"))??;
    latencies.sort_unstable();
    let report = Report {
        transport: args.transport.clone(),
        rate_hz: args.rate_hz,
        seconds: args.seconds,
        pushes: latencies.len(),
        p50_us: percentile_us(&latencies, 0.5),
        p99_us: percentile_us(&latencies, 0.99),
        max_us: percentile_us(&latencies, 1.0),
        unanswered,
        deadline_misses: summary.deadline_misses,
        steps: summary.steps,
        tick_p50_us: summary.tick_p50_us,
        tick_p99_us: summary.tick_p99_us,
        command_failures: summary.command_failures,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "Joy → TwistStamped over loopback ({}) at {:.0} Hz: p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs over {} pushes ({} unanswered); step p50 {:.1} µs, p99 {:.1} µs; {} deadline misses in {} steps",
            report.transport,
            report.rate_hz,
            report.p50_us,
            report.p99_us,
            report.max_us,
            report.pushes,
            report.unanswered,
            report.tick_p50_us,
            report.tick_p99_us,
            report.deadline_misses,
            report.steps
        );
    }
    Ok(())
}
