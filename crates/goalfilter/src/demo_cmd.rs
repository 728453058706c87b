//! `goalfilter demo`: one shared-autonomy session on the simulator, with the simulated operator
//! working through the scene's tasks, live (a status line at 10 Hz) or `--fast` in virtual time,
//! ending with the study's summary.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use goalfilter_core::Goal;
use goalfilter_llm::{
    BuiltinProposer, LlmConfig, LlmProposer, ThreadedTransitions, TransitionJobs,
    VirtualTransitions,
};
use goalfilter_session::{
    Condition, OperatorConfig, Pacer, SessionConfig, SimulatedOperator, StepReport, Summary,
    session,
};
use goalfilter_sim::{Scenario, builtin_scenario, parse_scenario};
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
#[derive(Debug, Args)]
pub(crate) struct DemoArgs {
    /// A scene file (with its NAME.scenario.toml beside it), or the name of a built-in scene.
    #[arg(long, default_value = "kitchen")]
    scene: String,
    /// Who drives: only the simulated operator so far.
    #[arg(long, default_value = "simulated")]
    user: String,
    /// The condition: ours (the paper's method) or teleop (no assistance).
    #[arg(long, default_value = "ours")]
    condition: String,
    /// Which transition model.
    #[arg(long, value_enum, default_value_t = DemoProposer::Builtin)]
    proposer: DemoProposer,
    /// Base URL of the OpenAI-compatible server, up to and including /v1 (--proposer llm).
    #[arg(long, default_value = "http://127.0.0.1:8080/v1")]
    llm_url: String,
    /// Model name the server knows (--proposer llm).
    #[arg(long, default_value = "default")]
    model: String,
    /// An existing skill library (goalfilter skills init makes one). Default: a fresh one with
    /// the starter skills, or empty for an out-of-distribution scene, in a temporary file named
    /// at the start and removed at the end unless skills were learnt.
    #[arg(long)]
    library: Option<PathBuf>,
    /// How many of the scenario's tasks the operator does (0: all).
    #[arg(long, default_value_t = 1)]
    tasks: usize,
    /// Time limit, seconds (the paper's trials: 90 s).
    #[arg(long, default_value_t = 90.0)]
    seconds: f64,
    /// Control rate, Hz.
    #[arg(long, default_value_t = 100.0)]
    rate_hz: f64,
    /// Virtual time, as fast as it computes (transitions then take a simulated 2 s).
    #[arg(long)]
    fast: bool,
    /// Seed of the operator's noise and of the transitions.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print the summary as one JSON object (and no status line).
    #[arg(long)]
    json: bool,
}

/// Real time on `Instant`: waits for each step's deadline (or, virtual, never waits).
struct InstantPacer {
    start: Instant,
    real_time: bool,
}

impl Pacer for InstantPacer {
    fn elapsed(&mut self) -> Duration {
        self.start.elapsed()
    }

    fn wait_until(&mut self, session_time: Duration) -> bool {
        if !self.real_time {
            return true;
        }
        let now = self.start.elapsed();
        if now > session_time + Duration::from_millis(1) {
            return false;
        }
        if let Some(left) = session_time.checked_sub(now) {
            std::thread::sleep(left);
        }
        true
    }
}

fn scenario_for(scene_arg: &str, scene: &goalfilter_sim::Scene) -> Result<Scenario> {
    let path = Path::new(scene_arg);
    if !path.exists() {
        return Ok(builtin_scenario(scene_arg)?);
    }
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .context("the scene file has no name")?;
    let beside = path.with_file_name(format!("{stem}.scenario.toml"));
    let text = std::fs::read_to_string(&beside).with_context(|| {
        format!(
            "the simulated operator needs the scene's tasks: cannot read {}",
            beside.display()
        )
    })?;
    Ok(parse_scenario(&beside.display().to_string(), &text, scene)?)
}

fn library_for(args: &DemoArgs, out_of_distribution: bool) -> Result<(SkillLibrary, String)> {
    if let Some(path) = &args.library {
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

fn transitions(args: &DemoArgs, cfg: &SessionConfig) -> Result<Box<dyn TransitionJobs>> {
    let coverage = cfg.core.coverage.clone();
    let llm = || {
        LlmProposer::new(LlmConfig {
            base_url: args.llm_url.clone(),
            model: args.model.clone(),
            ..LlmConfig::default()
        })
    };
    Ok(match (args.proposer, args.fast) {
        (DemoProposer::Builtin, true) => Box::new(VirtualTransitions::new(
            Box::new(BuiltinProposer::default()),
            coverage,
            Duration::from_secs(2),
        )),
        (DemoProposer::Builtin, false) => Box::new(ThreadedTransitions::new(
            Box::new(BuiltinProposer::default()),
            coverage,
        )),
        (DemoProposer::Llm, true) => Box::new(VirtualTransitions::new(
            Box::new(llm()?),
            coverage,
            Duration::from_secs(2),
        )),
        (DemoProposer::Llm, false) => {
            Box::new(ThreadedTransitions::new(Box::new(llm()?), coverage))
        }
    })
}

fn status(now: Duration, r: &StepReport, done: usize) -> String {
    let map = r
        .map
        .as_ref()
        .map_or("-".to_owned(), |(g, w)| format!("{g} {w:.2}"));
    format!(
        "t {:>5.1} s  MAP {map:<28}  α {:.1}  goals {:>2}  {}  done {done}",
        now.as_secs_f64(),
        r.alpha,
        r.goal_set_size,
        if r.inferring {
            "inferring"
        } else {
            "         "
        },
    )
}

/// The condition, after checking the arguments that are not checked by their types.
fn check(args: &DemoArgs) -> Result<Condition> {
    if args.user != "simulated" {
        bail!(
            "--user {:?}: only the simulated operator exists so far (keyboard and gamepad come \
             with the runtime)",
            args.user
        );
    }
    let condition = Condition::from_name(&args.condition).with_context(|| {
        format!(
            "--condition {:?}: expected one of {}",
            args.condition,
            Condition::ALL.map(Condition::name).join(", ")
        )
    })?;
    if !(args.rate_hz.is_finite() && (1.0..=10_000.0).contains(&args.rate_hz)) {
        bail!("--rate-hz {}: expected 1 to 10000", args.rate_hz);
    }
    if !(args.seconds.is_finite() && args.seconds > 0.0) {
        bail!("--seconds {}: expected a positive number", args.seconds);
    }
    Ok(condition)
}

pub(crate) fn run(args: &DemoArgs) -> Result<()> {
    let condition = check(args)?;
    let scene = crate::scene_cmd::load_scene(&args.scene)?;
    let scenario = scenario_for(&args.scene, &scene)?;
    let take = if args.tasks == 0 {
        usize::MAX
    } else {
        args.tasks
    };
    let goals: Vec<Goal> = scenario
        .tasks
        .iter()
        .take(take)
        .flat_map(|t| t.goals.iter().cloned())
        .collect();
    let (library, library_path) = library_for(args, scene.out_of_distribution)?;
    let cfg = SessionConfig {
        seed: args.seed,
        epoch_unix_ms: crate::library_cmd::now_unix_ms(),
        ..SessionConfig::default()
    };
    let jobs = transitions(args, &cfg)?;
    let scene_name = scene.name.clone();
    let mut session = session(scene, condition, cfg, library, jobs)?;
    let mut operator = SimulatedOperator::new(
        goals.clone(),
        OperatorConfig {
            seed: args.seed,
            ..OperatorConfig::default()
        },
    );
    if !args.json {
        eprintln!(
            "goalfilter demo: scene {scene_name}, condition {}, {} goals for the simulated \
             operator, {}; skill library {library_path}",
            condition.name(),
            goals.len(),
            if args.fast {
                "virtual time"
            } else {
                "real time"
            }
        );
    }
    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    let limit = Duration::from_secs_f64(args.seconds);
    let mut pacer = InstantPacer {
        start: Instant::now(),
        real_time: !args.fast,
    };
    let mut last_status = None::<Duration>;
    let (live, fast) = (!args.json, args.fast);
    let mut done = 0;
    let summary = goalfilter_session::run(
        &mut session,
        &mut operator,
        period,
        limit,
        &mut pacer,
        &mut |now, report| {
            done += report.completed.len();
            let due =
                last_status.is_none_or(|t| now.saturating_sub(t) >= Duration::from_millis(100));
            if live && !fast && due {
                last_status = Some(now);
                eprint!("\r{}", status(now, report, done));
                let _ = std::io::stderr().flush();
            }
        },
    )?;
    if live && !fast {
        eprintln!();
    }
    drop(session);
    if args.library.is_none() {
        if summary.skills_learnt == 0 {
            for suffix in ["", "-wal", "-shm"] {
                let _ = std::fs::remove_file(format!("{library_path}{suffix}"));
            }
        } else if !args.json {
            eprintln!("the skills learnt are kept in {library_path}");
        }
    }
    print_summary(args, condition, &summary)
}

fn print_summary(args: &DemoArgs, condition: Condition, s: &Summary) -> Result<()> {
    if args.json {
        let mut j = serde_json::to_value(s)?;
        j["scene"] = serde_json::json!(args.scene);
        j["condition"] = serde_json::json!(condition.name());
        j["seed"] = serde_json::json!(args.seed);
        println!("{j}");
        return Ok(());
    }
    let pct = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{:.0} %", v * 100.0));
    println!(
        "{} — {} goals completed in {:.1} s; the human was in control {:.1} s, assistance was \
         blended in for {:.1} s",
        if s.success { "success" } else { "not finished" },
        s.goals_completed,
        s.total_time_s,
        s.control_time_s,
        s.assisted_time_s
    );
    println!(
        "goal prediction {} of the assisted-or-inferring time; assistance/inference {}; {} \
         transitions, {} goals rejected, {} skills learnt",
        pct(s.goal_accuracy),
        s.assist_inference_ratio
            .map_or("-".to_owned(), |r| format!("{r:.2}")),
        s.transitions,
        s.goals_rejected,
        s.skills_learnt
    );
    println!(
        "step cost p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {} deadline misses in {} steps",
        s.tick_p50_us, s.tick_p99_us, s.tick_max_us, s.deadline_misses, s.steps
    );
    Ok(())
}
