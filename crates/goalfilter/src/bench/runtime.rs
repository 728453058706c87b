//! `goalfilter bench runtime`: the whole session on the control thread in real time at a given
//! rate (1 kHz by default), reporting what a step costs and how many deadlines were missed.
//! With `--dashboard`, the live dashboard runs too and a WebSocket client of our own reads it
//! as a browser would, so the figures say what the dashboard costs the control thread and
//! what rate reaches the page.

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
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
    /// Serve the live dashboard on a free loopback port and read it with a client.
    #[arg(long)]
    dashboard: bool,
}

/// What the bench's own client received from the dashboard.
#[derive(Debug, Default, Serialize)]
struct PageReport {
    /// Live snapshots received.
    snapshots: u64,
    /// Snapshots per second of wall time, from the first to the last.
    rate_hz: f64,
    /// The longest wait between two snapshots, milliseconds.
    gap_max_ms: f64,
    /// Snapshots in the timeline sent at the end.
    timeline: u64,
}

/// A free loopback port (bound, read and released: another process could take it before the
/// dashboard does, which a bench can live with).
fn free_port() -> Result<SocketAddr> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?)
}

/// Reads the dashboard at `addr` as a page would, from the first snapshot to the timeline.
fn read_page(addr: SocketAddr) -> Result<PageReport> {
    let started = Instant::now();
    let stream = loop {
        match TcpStream::connect(addr) {
            Ok(s) => break s,
            Err(_) if started.elapsed() < Duration::from_secs(20) => {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => return Err(e).context("the dashboard never listened"),
        }
    };
    let (mut ws, _) = tungstenite::client(format!("ws://{addr}/ws"), stream)
        .map_err(|e| anyhow!("cannot open the dashboard's socket: {e}"))?;
    let mut report = PageReport::default();
    let (mut first, mut last) = (None::<Instant>, None::<Instant>);
    loop {
        let message = ws
            .read()
            .map_err(|e| anyhow!("the dashboard's socket: {e}"))?;
        let tungstenite::Message::Text(text) = message else {
            continue;
        };
        let json: serde_json::Value = serde_json::from_str(text.as_str())?;
        if let Some(list) = json["timeline"].as_array() {
            report.timeline = list.len() as u64;
            break;
        }
        let now = Instant::now();
        if let Some(t) = last {
            report.gap_max_ms = report.gap_max_ms.max((now - t).as_secs_f64() * 1000.0);
        }
        first.get_or_insert(now);
        last = Some(now);
        report.snapshots += 1;
    }
    if let (Some(a), Some(b)) = (first, last)
        && report.snapshots > 1
    {
        #[allow(clippy::cast_precision_loss)] // a count of snapshots
        let rate = (report.snapshots - 1) as f64 / (b - a).as_secs_f64();
        report.rate_hz = rate;
    }
    Ok(report)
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
    /// What watching each step cost on the control thread (status, dashboard snapshot).
    watch_p99_us: f64,
    watch_max_us: f64,
    deadline_misses: u64,
    miss_fraction: f64,
    real_time_priority: bool,
    device_poll_max_us: f64,
    goals_completed: usize,
    transitions: u64,
    /// With `--dashboard`: what reached the page.
    #[serde(skip_serializing_if = "Option::is_none")]
    dashboard: Option<PageReport>,
}

pub(crate) fn run(args: &RuntimeArgs) -> Result<()> {
    let dashboard = if args.dashboard {
        Some(free_port()?)
    } else {
        None
    };
    let page = dashboard.map(|addr| std::thread::spawn(move || read_page(addr)));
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
        dashboard,
        robot: Some("sim".into()),
        zenoh: None,
        transport: None,
        perception: None,
        camera_fps: 15.0,
    };
    let outcome = execute(&demo)?;
    let page = match page {
        Some(reader) => Some(
            reader
                .join()
                .map_err(|_| anyhow!("the dashboard's reader panicked"))??,
        ),
        None => None,
    };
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
        watch_p99_us: s.watch_p99_us,
        watch_max_us: s.watch_max_us,
        deadline_misses: s.deadline_misses,
        miss_fraction: s.deadline_misses as f64 / s.steps.max(1) as f64,
        real_time_priority: outcome.real_time_priority,
        device_poll_max_us: s.device_poll_max_us,
        goals_completed: s.goals_completed,
        transitions: s.transitions,
        dashboard: page,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!(
            "{} steps at {} Hz: step p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; watching p99 \
             {:.1} µs, max {:.1} µs; {} deadline misses ({:.3} %){}; device poll max {:.1} µs; \
             {} goals completed, {} transitions",
            report.steps,
            report.rate_hz,
            report.step_p50_us,
            report.step_p99_us,
            report.step_max_us,
            report.watch_p99_us,
            report.watch_max_us,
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
        if let Some(p) = &report.dashboard {
            println!(
                "dashboard: {} snapshots at {:.1} Hz reached the page, the longest gap {:.0} ms; \
                 a timeline of {} at the end",
                p.snapshots, p.rate_hz, p.gap_max_ms, p.timeline
            );
        }
    }
    Ok(())
}
