//! `goalfilter demo`: one shared-autonomy session on the simulator, with the simulated operator
//! working through the scene's tasks, live (a status line at 10 Hz) or `--fast` in virtual time,
//! ending with the study's summary.

use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use goalfilter_core::{Goal, Participant, Unknown};
use goalfilter_session::{
    Condition, InlineSkills, SessionConfig, SkillJobs, Summary, ThreadedSkills, session, skill_work,
};

use crate::config::FileConfig;
pub(crate) use crate::demo_transitions::{TransitionSpec, with_lane};
use crate::keyboard::RawTerminal;
use crate::record::Header;
use crate::runtime::{Pace, Status, run_on_control_thread};
use goalfilter_sim::{
    OperatorConfig, Scenario, Scene, SimulatedOperator, World, builtin_scenario, parse_scenario,
};
use goalfilter_skills::{SkillLibrary, load_starter_skills};

/// Which transition model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum DemoProposer {
    /// The built-in offline proposer.
    Builtin,
    /// An OpenAI-compatible server at --llm-url.
    Llm,
}

// Doc comments here are --help text, shown verbatim: no Markdown backticks.
#[allow(clippy::doc_markdown)]
#[derive(Debug, Clone, Args)]
pub(crate) struct DemoArgs {
    /// A scene file (with its NAME.scenario.toml beside it), or the name of a built-in scene.
    #[arg(long, default_value = "kitchen")]
    pub(crate) scene: String,
    /// Who drives: simulated (the simulated operator doing the scenario's tasks), keyboard (you,
    /// in this terminal), gamepad (you, with a pad; needs the gamepad feature), ros2-joy
    /// (sensor_msgs/msg/Joy on /joy, with --robot ros2), or `udp[:ADDR]`
    /// (another program sends one JSON object per datagram to ADDR, default 127.0.0.1:9870:
    /// {"linear_m_per_s": [x, y, z], "gripper": "open"}, optionally "angular_rad_per_s", "seq"
    /// and "quit": true; {"quit": true} alone ends the session).
    #[arg(long, default_value = "simulated")]
    pub(crate) user: String,
    /// The condition: ours (the paper's method), teleop (no assistance), a baseline of the study
    /// (static, casper, oracle), or an ablation of ours: ours-static-set, ours-fixed-n,
    /// ours-no-cap, ours-no-correction, ours-no-persistence, ours-no-feasibility,
    /// ours-closed-world, ours-replace, ours-unaveraged, ours-unfitted, ours-no-anticipation,
    /// ours-no-rest, ours-no-keep, ours-argmax; or ours-progress (evidence from progress as
    /// well), ours-progress-only; or
    /// ours-plus (an arbitration of our own: more help the
    /// surer it is and the more the human agrees, carrying on along the plan when let go, and
    /// saying what it would carry on), and oracle-plus (told the goal, with ours-plus'
    /// arbitration).
    #[arg(long, default_value = "ours")]
    pub(crate) condition: String,
    /// Which transition model.
    #[arg(long, value_enum, default_value_t = DemoProposer::Builtin)]
    pub(crate) proposer: DemoProposer,
    /// Base URL of the OpenAI-compatible server, up to and including /v1 (--proposer llm).
    /// Default: the config's llm.base_url.
    #[arg(long)]
    pub(crate) llm_url: Option<String>,
    /// Model name the server knows (--proposer llm). Default: the config's llm.model.
    #[arg(long)]
    pub(crate) model: Option<String>,
    /// An existing skill library (goalfilter skills init makes one). Default: a fresh one with
    /// the starter skills, or empty for an out-of-distribution scene, in a temporary file named
    /// at the start and removed at the end.
    #[arg(long)]
    pub(crate) library: Option<PathBuf>,
    /// How many of the scenario's tasks the operator does (0: all). With --robot ros2 the person
    /// is given them, when the scene has a scenario, and they are judged on what the arm
    /// perceives: the run ends when they are done.
    #[arg(long, default_value_t = 1)]
    pub(crate) tasks: usize,
    /// Time limit, seconds. Default: the config's runtime.seconds (90, as the paper's trials).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) seconds: Option<f64>,
    /// Control rate, Hz. Default: the config's runtime.rate_hz (100).
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) rate_hz: Option<f64>,
    /// Virtual time, as fast as it computes (transitions then take a simulated 2 s).
    #[arg(long)]
    pub(crate) fast: bool,
    /// Seed of the operator's noise and of the transitions.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Print the summary as one JSON object (and no status line).
    #[arg(long)]
    pub(crate) json: bool,
    /// A configuration file (goalfilter config default prints one); flags given win over it.
    #[arg(long)]
    pub(crate) config: Option<PathBuf>,
    /// Record the session to this file (JSON Lines) for goalfilter replay.
    #[arg(long)]
    pub(crate) record: Option<PathBuf>,
    /// Afterwards, compare: this many simulated operators (from --seed on) do the same tasks
    /// with the condition and with assistance off, in virtual time (0: no comparison; only for
    /// the simulated operator and the built-in proposer).
    #[arg(long, default_value_t = 8)]
    pub(crate) compare: u64,
    /// Serve a live dashboard at this address (default 127.0.0.1:8080, loopback only) and
    /// print its URL; the page is read-only. When the session is over the page replays it, and
    /// the dashboard serves until Ctrl-C.
    #[arg(long, num_args = 0..=1, default_missing_value = crate::dashboard::DEFAULT_ADDR, value_name = "ADDR")]
    pub(crate) dashboard: Option<std::net::SocketAddr>,
    /// The arm: sim (the built-in simulator) or ros2 (a ROS 2 arm over Zenoh or DDS: MoveIt Servo
    /// twists and a gripper action out, the end effector and the objects from /tf in, the
    /// scene file for what the objects are; `goalfilter sim-node` is one to try). Default: the
    /// config's runtime.robot (sim).
    #[arg(long)]
    pub(crate) robot: Option<String>,
    /// With --robot ros2: the Zenoh router to connect to, tcp/HOST:PORT. Default: the config's
    /// ros2.zenoh (tcp/127.0.0.1:7447, where rmw_zenohd listens); the config's ros2 section
    /// names the topics, frames and joystick axes.
    #[arg(long)]
    pub(crate) zenoh: Option<String>,
    /// With --robot ros2: the wire, zenoh (ROS 2's Zenoh middleware) or dds (its default DDS ones;
    /// the config's ros2.dds section says on which interfaces and which service mapping).
    /// Default: the config's ros2.transport (zenoh).
    #[arg(long)]
    pub(crate) transport: Option<String>,
    /// See the objects through a camera instead of reading them from the simulator: this
    /// camera file (a ROS camera calibration in YAML with the camera's pose added). The
    /// simulator draws what the camera would see of the scene's markers, and the session gets
    /// the objects the detector and tracker find, each with the time it was seen. With --robot
    /// ros2 the frames come from the config's ros2 image topic, and the objects found go out
    /// on the tf topic for the bridge, as a marker detector's would.
    #[arg(long, value_name = "CAMERA_FILE")]
    pub(crate) perception: Option<PathBuf>,
    /// With --perception on the simulator: frames a second.
    #[arg(long, default_value_t = 15.0)]
    pub(crate) camera_fps: f64,
}

/// Where a scene file's scenario is: `NAME.scenario.toml` beside `NAME.toml`.
pub(crate) fn scenario_beside(scene_file: &Path) -> Result<PathBuf> {
    let stem = scene_file
        .file_stem()
        .and_then(|s| s.to_str())
        .context("the scene file has no name")?;
    Ok(scene_file.with_file_name(format!("{stem}.scenario.toml")))
}

/// The scenario of a built-in scene, or the one beside a scene file.
pub(crate) fn scenario_for(scene_arg: &str, scene: &goalfilter_sim::Scene) -> Result<Scenario> {
    let path = Path::new(scene_arg);
    if !path.exists() {
        return Ok(builtin_scenario(scene_arg)?);
    }
    let beside = scenario_beside(path)?;
    let text = std::fs::read_to_string(&beside).with_context(|| {
        format!(
            "the simulated operator needs the scene's tasks: cannot read {}",
            beside.display()
        )
    })?;
    Ok(parse_scenario(&beside.display().to_string(), &text, scene)?)
}

pub(crate) fn library_for(
    chosen: Option<&Path>,
    out_of_distribution: bool,
) -> Result<(SkillLibrary, String)> {
    if let Some(path) = chosen {
        let lib = crate::library_cmd::open_existing(path)?;
        return Ok((lib, path.display().to_string()));
    }
    let path = std::env::temp_dir().join(format!("goalfilter-demo-{}.sqlite", std::process::id()));
    let _ = std::fs::remove_file(&path);
    let mut lib = SkillLibrary::open(&path)?;
    if !out_of_distribution {
        load_starter_skills(&mut lib, crate::library_cmd::now_unix_ms())?;
    }
    Ok((lib, path.display().to_string()))
}

fn status(r: &Status) -> String {
    let map = r
        .map
        .as_ref()
        .map_or("-".to_owned(), |(g, w)| format!("{g} {w:.2}"));
    let offer = r.offer.as_ref().map_or(String::new(), |g| {
        format!("  let go: I carry on toward {g}")
    });
    format!(
        "t {:>5.1} s  MAP {map:<28}  α {:.1}  goals {:>2}  {}  done {}{offer}",
        r.now.as_secs_f64(),
        r.alpha,
        r.goal_set_size,
        if r.inferring {
            "inferring"
        } else {
            "         "
        },
        r.done,
    )
}

/// The condition, the rate (Hz) and the time limit (s), after checking the arguments that are
/// not checked by their types; `file` gives what the flags do not.
pub(crate) fn check(args: &DemoArgs, file: &FileConfig) -> Result<(Condition, f64, f64)> {
    let user = args.user.as_str();
    let udp = is_udp(user);
    match user {
        _ if udp && args.fast => bail!("--user udp: a person drives in real time: drop --fast"),
        _ if udp => {
            udp_address(user)?;
        }
        "keyboard" | "gamepad" if args.fast => {
            bail!(
                "--user {}: a person drives in real time: drop --fast",
                args.user
            )
        }
        "keyboard" if args.json => bail!("--user keyboard shows the status line: drop --json"),
        "gamepad" if !cfg!(feature = "gamepad") => bail!(
            "--user gamepad: this goalfilter was built without gamepads; build it with \
             `cargo build --release -p goalfilter --features gamepad` (on Linux that needs \
             libudev-dev and pkg-config)"
        ),
        "simulated" if args.robot() == "ros2" => bail!(
            "--user simulated: the simulated operator drives the built-in simulator; with \
             --robot ros2 use ros2-joy, keyboard, gamepad or udp"
        ),
        "ros2-joy" if args.robot() != "ros2" => {
            bail!("--user ros2-joy reads the joystick over ROS 2: add --robot ros2")
        }
        "ros2-joy" if args.fast => {
            bail!("--user ros2-joy: a person drives in real time: drop --fast")
        }
        "simulated" | "keyboard" | "gamepad" | "ros2-joy" => {}
        other => bail!(
            "--user {other:?}: expected simulated, keyboard, gamepad, ros2-joy, udp or udp:ADDR"
        ),
    }
    match args.robot() {
        "ros2" if args.record.is_some() => {
            bail!("--robot ros2: recording a session on a ROS 2 arm is not supported yet")
        }
        "sim" | "ros2" => {}
        other => bail!("--robot {other:?}: expected sim or ros2"),
    }
    if args.dashboard.is_some() && args.fast {
        bail!("--dashboard shows a live session: drop --fast");
    }
    let condition = Condition::from_name(&args.condition).with_context(|| {
        format!(
            "--condition {:?}: expected one of {}",
            args.condition,
            Condition::ALL.map(Condition::name).join(", ")
        )
    })?;
    let rate_hz = args.rate_hz.unwrap_or(file.runtime.rate_hz);
    if !(rate_hz.is_finite() && (1.0..=10_000.0).contains(&rate_hz)) {
        bail!("--rate-hz {rate_hz}: expected 1 to 10000");
    }
    let seconds = args.seconds.unwrap_or(file.runtime.seconds);
    if !(seconds.is_finite() && seconds > 0.0) {
        bail!("--seconds {seconds}: expected a positive number");
    }
    Ok((condition, rate_hz, seconds))
}

impl DemoArgs {
    /// The arm, `--robot` or else `sim` (`run` fills it in from the config first).
    pub(crate) fn robot(&self) -> &str {
        self.robot.as_deref().unwrap_or("sim")
    }
}

pub(crate) fn run(args: &DemoArgs) -> Result<()> {
    // The arm: the flag, or else the config's.
    let resolved;
    let args = if args.robot.is_none() {
        let file = crate::config::load_or_default(args.config.as_deref())?;
        resolved = DemoArgs {
            robot: Some(file.runtime.robot),
            ..args.clone()
        };
        &resolved
    } else {
        args
    };
    let outcome = if args.robot() == "ros2" {
        crate::demo_ros2::execute(args)?
    } else if args.perception.is_some() {
        if args.zenoh.is_some() || args.transport.is_some() {
            bail!("--zenoh and --transport are for --robot ros2 (the arm here is the simulator)");
        }
        crate::demo_perception::execute(args)?
    } else {
        if args.zenoh.is_some() || args.transport.is_some() {
            bail!("--zenoh and --transport are for --robot ros2 (the arm here is the simulator)");
        }
        execute(args)?
    };
    print_summary(args, &outcome)?;
    if let Some(dashboard) = &outcome.dashboard {
        eprintln!(
            "dashboard: the session is over; {} replays it (Ctrl-C to quit)",
            dashboard.url
        );
        // Ctrl-C sets the flag (a second one ends the process at once).
        let flag = &outcome.interrupt;
        flag.store(false, std::sync::atomic::Ordering::Relaxed);
        while !flag.load(std::sync::atomic::Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(100));
        }
    }
    Ok(())
}

/// What a run of the demo gave.
pub(crate) struct Outcome {
    /// The condition run.
    pub condition: Condition,
    /// The study's figures.
    pub summary: Summary,
    /// The control thread ran under `SCHED_FIFO`.
    pub real_time_priority: bool,
    /// The comparison with assistance off, when asked for.
    pub baseline: Option<crate::baseline::Baseline>,
    /// The dashboard, still serving (the session as a timeline, now that it is over).
    pub dashboard: Option<crate::dashboard::Dashboard>,
    /// Set by Ctrl-C or SIGTERM.
    pub interrupt: std::sync::Arc<std::sync::atomic::AtomicBool>,
    /// Where the transitions' latency came from.
    pub latency: crate::summary_text::Latency,
}

/// The goals of the scenario's first `tasks` tasks (0: all).
///
/// # Errors
/// When the scenario has fewer than `tasks` tasks.
pub(crate) fn goals_of(scenario: &Scenario, tasks: usize) -> Result<Vec<Goal>> {
    if tasks > scenario.tasks.len() {
        bail!(
            "--tasks {tasks}: the {} scenario has {} (0 does them all)",
            scenario.scene,
            crate::summary_text::plural(
                u64::try_from(scenario.tasks.len()).unwrap_or(u64::MAX),
                "task"
            )
        );
    }
    let take = if tasks == 0 { usize::MAX } else { tasks };
    Ok(scenario
        .tasks
        .iter()
        .take(take)
        .flat_map(|t| t.goals.iter().cloned())
        .collect())
}

/// Waits for the logger to write the last entry, and says how many there were.
fn finish_recording(
    log: crate::record::Log,
    logger: std::thread::JoinHandle<Result<u64>>,
    path: Option<&Path>,
    say: bool,
) -> Result<()> {
    drop(log);
    let written = logger
        .join()
        .map_err(|_| anyhow::anyhow!("the logger panicked"))??;
    if say {
        let path = path.unwrap_or(Path::new(""));
        eprintln!("recorded {written} entries to {}", path.display());
    }
    Ok(())
}

/// What the comparison needs of the run: its scene, goals, settings and transition latency.
type CompareSpec = (Scene, Vec<Goal>, SessionConfig, Duration);

/// The comparison with assistance off, after the run.
fn compare_after(
    args: &DemoArgs,
    (scene, goals, cfg, latency): CompareSpec,
    condition: Condition,
    pace: &Pace,
    say: bool,
) -> Result<crate::baseline::Baseline> {
    if say {
        eprintln!(
            "comparing: {} simulated operators with and without assistance, in virtual time …",
            args.compare
        );
    }
    let trial = crate::baseline::Trial {
        scene: &scene,
        goals: &goals,
        cfg: &cfg,
        period: pace.period,
        limit: pace.limit,
        latency,
    };
    crate::baseline::compare(&trial, condition, args.seed, args.compare)
}

/// The header of a session log.
fn header(
    args: &DemoArgs,
    file: &FileConfig,
    scene: String,
    condition: Condition,
    cfg: &SessionConfig,
    (rate_hz, seconds): (f64, f64),
) -> Result<Header> {
    Ok(Header {
        format: crate::record::LOG_FORMAT.to_owned(),
        version: crate::record::LOG_VERSION,
        scene,
        scene_toml: crate::scene_cmd::scene_text(&args.scene)?,
        config_toml: toml::to_string(file)?,
        condition: condition.name().to_owned(),
        user: args.user.clone(),
        seed: args.seed,
        rate_hz,
        seconds,
        epoch_unix_ms: cfg.epoch_unix_ms,
    })
}

/// `--user udp` or `--user udp:ADDR`.
pub(crate) fn is_udp(user: &str) -> bool {
    user == "udp" || user.starts_with("udp:")
}

/// The address of `--user udp[:ADDR]`.
pub(crate) fn udp_address(user: &str) -> Result<std::net::SocketAddr> {
    let text = user
        .strip_prefix("udp:")
        .unwrap_or(crate::udp_input::DEFAULT_ADDR);
    text.parse().map_err(|_| {
        anyhow::anyhow!("--user {user}: expected udp or udp:ADDR with ADDR like 127.0.0.1:9870")
    })
}

/// The line that says what is about to run.
pub(crate) fn banner(
    args: &DemoArgs,
    scene: &str,
    condition: Condition,
    goals: usize,
    library: &str,
) {
    let who = if args.user == "keyboard" {
        "you at the keyboard (w/s x, a/d y, r/f z, space gripper, q or Esc to stop)".to_owned()
    } else if is_udp(&args.user) {
        format!(
            "a sender at {} (one JSON datagram per sample: linear_m_per_s, gripper, optional \
             angular_rad_per_s, seq and quit)",
            udp_address(&args.user).map_or_else(|_| args.user.clone(), |a| format!("udp://{a}"))
        )
    } else if args.user == "gamepad" {
        "you at the gamepad (left stick x/y, right stick z and yaw, triggers roll, A gripper, \
         Start to stop)"
            .to_owned()
    } else {
        format!(
            "{} for the simulated operator",
            crate::summary_text::plural(u64::try_from(goals).unwrap_or(u64::MAX), "goal")
        )
    };
    let time = if args.fast {
        "virtual time"
    } else {
        "real time"
    };
    // Carriage return and line feed: the terminal may be raw already.
    eprint!(
        "goalfilter demo: scene {scene}, condition {}, {who}, {time}; skill library \
         {library}\r\n",
        condition.name()
    );
}

/// Removes the temporary library (no `--library` was given), saying so when skills learnt in
/// it go with it.
pub(crate) fn tidy_temporary_library(path: &str, skills_learnt: u64, say: bool) {
    for suffix in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{path}{suffix}"));
    }
    if skills_learnt > 0 && say {
        eprintln!(
            "{} learnt in the temporary library went with it; --library FILE keeps them",
            crate::summary_text::plural(skills_learnt, "skill version")
        );
    }
}

/// Who drives: the keyboard (with the raw terminal's guard, to be kept until the end) or the
/// simulated operator doing `goals`.
pub(crate) fn device_for(
    args: &DemoArgs,
    goals: &[Goal],
) -> Result<(Box<dyn Participant<World> + Send>, Option<RawTerminal>)> {
    if args.user == "keyboard" {
        let (keyboard, terminal) = crate::keyboard::open()?;
        return Ok((Box::new(Unknown(keyboard)), Some(terminal)));
    }
    if is_udp(&args.user) {
        return Ok((
            Box::new(Unknown(crate::udp_input::UdpInput::open(udp_address(
                &args.user,
            )?)?)),
            None,
        ));
    }
    #[cfg(feature = "gamepad")]
    if args.user == "gamepad" {
        return Ok((Box::new(Unknown(crate::gamepad::open()?)), None));
    }
    let operator = SimulatedOperator::new(
        goals.to_vec(),
        OperatorConfig {
            seed: args.seed,
            ..OperatorConfig::default()
        },
    );
    Ok((Box::new(operator), None))
}

/// Runs the session on the control thread, printing the status line (live, on a terminal) and
/// each first failure once.
pub(crate) fn run_watched<W: goalfilter_session::Workcell + 'static>(
    make: impl FnOnce() -> Result<crate::runtime::Parts<W>> + Send + 'static,
    pace: Pace,
    publisher: Option<crate::dashboard::Publisher>,
    live: bool,
) -> Result<(goalfilter_session::Summary, bool)> {
    // The status line rewrites itself with a carriage return: only on a terminal (in a log it
    // would be 12 KB of repeated lines per 15 s).
    let status_line = live && pace.real_time && std::io::stderr().is_terminal();
    let (summary, real_time_priority) = run_on_control_thread(make, pace, publisher, |s| {
        if let Some(notice) = &s.notice {
            // Carriage return and line feed: the terminal may be raw.
            eprint!("{}{notice}\r\n", if status_line { "\r\n" } else { "" });
        }
        if status_line {
            eprint!("\r{}", status(s));
            let _ = std::io::stderr().flush();
        }
    })?;
    if status_line {
        eprintln!();
    }
    if summary.ended == goalfilter_session::Ending::Interrupted && live {
        eprintln!(
            "interrupted at {:.1} s: the arm was halted and the session ended cleanly",
            summary.total_time_s
        );
    }
    Ok((summary, real_time_priority))
}

/// The live dashboard `--dashboard` asks for, serving already, and what feeds it.
pub(crate) fn dashboard_for(
    args: &DemoArgs,
    pace: &Pace,
) -> Result<(
    Option<crate::dashboard::Dashboard>,
    Option<crate::dashboard::Publisher>,
)> {
    Ok(match args.dashboard {
        Some(addr) => {
            let (dashboard, publisher) =
                crate::dashboard::start(addr, crate::dashboard::SNAPSHOT_EVERY, pace.period)?;
            eprintln!("dashboard: {}", dashboard.url);
            (Some(dashboard), Some(publisher))
        }
        None => (None, None),
    })
}

/// Runs the session the arguments describe (printing the status line unless `--json`).
pub(crate) fn execute(args: &DemoArgs) -> Result<Outcome> {
    let file = crate::config::load_or_default(args.config.as_deref())?;
    let (condition, rate_hz, seconds) = check(args, &file)?;
    let scene = crate::scene_cmd::load_scene(&args.scene)?;
    let scenario = scenario_for(&args.scene, &scene)?;
    let goals = goals_of(&scenario, args.tasks)?;
    // The terminal stays raw until the run is over (the guard is dropped at the end).
    let (device, _terminal) = device_for(args, &goals)?;
    let chosen_library = args.library.clone().or_else(|| {
        (!file.runtime.library.as_os_str().is_empty()).then(|| file.runtime.library.clone())
    });
    let spec = TransitionSpec::of(args, &file)?;
    let latency = if args.fast {
        crate::summary_text::Latency::Simulated(spec.latency.as_secs_f64())
    } else {
        crate::summary_text::Latency::Measured
    };
    let (library, library_path) =
        library_for(chosen_library.as_deref(), scene.out_of_distribution)?;
    let cfg = SessionConfig {
        seed: args.seed,
        epoch_unix_ms: crate::library_cmd::now_unix_ms(),
        ..file.session_config()
    };
    let scene_name = scene.name.clone();
    if !args.json {
        banner(args, &scene_name, condition, goals.len(), &library_path);
    }
    let fast = args.fast;
    let compare = (args.compare > 0
        && args.user == "simulated"
        && args.proposer == DemoProposer::Builtin
        && condition != Condition::Teleop)
        .then(|| (scene.clone(), goals.clone(), cfg.clone(), spec.latency));
    let recording = match &args.record {
        Some(path) => Some(crate::record::start(
            path,
            header(args, &file, scene_name, condition, &cfg, (rate_hz, seconds))?,
        )?),
        None => None,
    };
    let log = recording.as_ref().map(|(log, _)| log.clone());
    let make = move || -> Result<crate::runtime::Parts> {
        let (transitions, ahead) = spec.lanes(cfg.anticipate && log.is_none())?;
        let skills: Box<dyn SkillJobs> = if fast {
            Box::new(InlineSkills::new(skill_work(library)?))
        } else {
            Box::new(ThreadedSkills::new(move || skill_work(library))?)
        };
        let (transitions, skills, device) = match &log {
            Some(log) => crate::record::recorded(log, transitions, skills, device),
            None => (transitions, skills, device as Box<dyn Participant<World>>),
        };
        let session = with_lane(session(scene, condition, cfg, transitions, skills)?, ahead);
        Ok((session, device, log, None))
    };
    let interrupt = crate::runtime::interrupt_flag()?;
    let pace = Pace::demo(rate_hz, seconds, !fast, &interrupt);
    let live = !args.json;
    let (dashboard, publisher) = dashboard_for(args, &pace)?;
    let (summary, real_time_priority) = run_watched(make, pace.clone(), publisher, live)?;
    if let Some((log, logger)) = recording {
        finish_recording(log, logger, args.record.as_deref(), live)?;
    }
    if chosen_library.is_none() {
        tidy_temporary_library(&library_path, summary.skills_learnt, live);
    } else if summary.skills_learnt > 0 && live {
        eprintln!(
            "{} learnt, kept in {library_path}",
            crate::summary_text::plural(summary.skills_learnt, "skill version")
        );
    }
    let baseline = match compare {
        Some(c) if summary.ended != goalfilter_session::Ending::Interrupted => {
            Some(compare_after(args, c, condition, &pace, live)?)
        }
        _ => None,
    };
    Ok(Outcome {
        condition,
        summary,
        real_time_priority,
        baseline,
        dashboard,
        interrupt,
        latency,
    })
}

pub(crate) fn print_summary(args: &DemoArgs, outcome: &Outcome) -> Result<()> {
    let s = &outcome.summary;
    if args.json {
        let mut j = serde_json::to_value(s)?;
        j["scene"] = serde_json::json!(args.scene);
        j["condition"] = serde_json::json!(outcome.condition.name());
        j["seed"] = serde_json::json!(args.seed);
        j["real_time_priority"] = serde_json::json!(outcome.real_time_priority);
        j["transition_latency"] = serde_json::json!(outcome.latency.kind());
        if let crate::summary_text::Latency::Simulated(l) = outcome.latency {
            j["virtual_transition_latency_s"] = serde_json::json!(l);
        }
        if let Some(b) = &outcome.baseline {
            j["baseline"] = serde_json::to_value(b)?;
        }
        println!("{j}");
        return Ok(());
    }
    for line in crate::summary_text::lines(s, outcome.latency) {
        println!("{line}");
    }
    println!(
        "step cost p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {} deadline misses in {} steps{}",
        s.tick_p50_us,
        s.tick_p99_us,
        s.tick_max_us,
        s.deadline_misses,
        s.steps,
        if args.fast {
            " (virtual time)"
        } else if outcome.real_time_priority {
            " (control thread under SCHED_FIFO)"
        } else {
            " (normal scheduling: SCHED_FIFO needs CAP_SYS_NICE)"
        }
    );
    if let Some(b) = &outcome.baseline {
        let n = b.seeds.1 - b.seeds.0 + 1;
        println!(
            "{n} simulated operators (seeds {}–{}), virtual time: human control {:.1} s with \
             assistance vs {:.1} s without ({:+.0} %), total {:.1} s vs {:.1} s, success {}/{n} \
             vs {}/{n}",
            b.seeds.0,
            b.seeds.1,
            b.with.control_time_s,
            b.without.control_time_s,
            -b.control_time_saved * 100.0,
            b.with.total_time_s,
            b.without.total_time_s,
            b.with.successes,
            b.without.successes,
        );
    }
    Ok(())
}
