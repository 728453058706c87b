//! `goalfilter eval`: the paper's user study in simulation, its shards, and `eval merge`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use goalfilter_eval::{
    Shard, StudyConfig, StudyInfo, SummaryRow, builtin_scenes, load_scenes, merge, run_study,
    sweep, trial_count, write_report, write_run,
};
use goalfilter_session::Condition;
use indicatif::{ProgressBar, ProgressStyle};

/// `goalfilter eval`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub(crate) struct EvalArgs {
    #[command(subcommand)]
    command: Option<EvalCommand>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Debug, clap::Subcommand)]
enum EvalCommand {
    /// Combine the output directories of `eval --shard I/N` runs into the report of the whole
    /// study (the same as one run with the same settings).
    Merge(MergeArgs),
}

#[derive(Debug, clap::Args)]
struct MergeArgs {
    /// The shards' output directories.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Where to write the combined results.
    #[arg(long)]
    out: PathBuf,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, clap::Args)]
struct RunArgs {
    /// Where to write trials.csv, summary.json, statistics.json, report.md and the plots.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as JSON on stdout (a list: condition × scene × repetition).
    #[arg(long)]
    json: bool,
    /// Run the protocol on the scenes of this directory (NAME.toml, each with its
    /// NAME.scenario.toml; a scene whose file marks it out of distribution gets the empty library and the
    /// repetitions) instead of the built-in ones.
    #[arg(long)]
    scenes: Option<PathBuf>,
    /// Simulated participants.
    #[arg(long, default_value_t = 12)]
    participants: usize,
    /// The study's seed: the same seed gives the same trials.csv, sharded or not.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Conditions, comma-separated, or `all` (the default six and the ablations ours-static-set,
    /// ours-fixed-n, ours-no-cap, ours-no-correction, ours-no-persistence, ours-no-feasibility,
    /// ours-closed-world, ours-replace, ours-unaveraged, ours-unfitted, ours-no-anticipation,
    /// ours-no-rest, ours-no-keep, ours-argmax; and ours-progress, ours-progress-only: evidence
    /// from progress, with and without the cosine; and oracle-plus: told the goal, with
    /// ours-plus' arbitration).
    #[arg(long, default_value = "teleop,static,casper,oracle,ours,ours-plus")]
    conditions: String,
    /// Repetitions of an out-of-distribution scene.
    #[arg(long, default_value_t = 3)]
    repetitions: usize,
    /// Run only the I-th of N disjoint slices (e.g. 3/8, for job arrays); combine the
    /// directories with `goalfilter eval merge`.
    #[arg(long)]
    shard: Option<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// A configuration file (as `goalfilter config default` prints) whose session, algorithm
    /// and safety sections every condition starts from.
    #[arg(long)]
    config: Option<PathBuf>,
    /// How long the transition model takes to answer, in virtual time, seconds (default 2, our
    /// assumption of an LLM's latency).
    #[arg(long, default_value_t = 2.0)]
    transition_latency_s: f64,
    /// Run the study once per value of one participant parameter, everyone given that value
    /// (`PARAM=V1,V2,…`, e.g. `reliance=0,0.25,0.5,0.75,1`): each run in `OUT/PARAM=V/`, and
    /// each condition's control-time saving against teleop over the values in `OUT/sweep.md`,
    /// `sweep.json` and `sweep.svg`/`.png`. Parameters: `reliance`, `speed_m_per_s`, `noise`,
    /// `reaction_s`, `pause_rate_per_s`, `one_axis_share`, `fine_trust_rate_per_s`,
    /// `patience_s`, `switch_rate_per_s`, `switch_for_s`, `offer_rate_per_s`, `trust_cos`,
    /// `trust_loss`; and the session's `told_after_s` (how late `oracle` and `oracle-plus` are
    /// told each goal: how fast inference must be).
    #[arg(long)]
    sweep: Option<String>,
}

fn conditions(text: &str) -> Result<Vec<Condition>> {
    if text == "all" {
        return Ok(Condition::ALL.to_vec());
    }
    text.split(',')
        .map(|name| {
            Condition::from_name(name.trim()).with_context(|| {
                format!(
                    "--conditions: unknown condition {name:?}; expected a comma-separated list \
                     of {} (or all)",
                    Condition::ALL.map(Condition::name).join(", ")
                )
            })
        })
        .collect()
}

/// The command line as typed, with the program called `goalfilter`.
fn command_line() -> String {
    let quote = |a: String| {
        if a.is_empty() || a.contains(|c: char| c.is_whitespace() || c == '"' || c == '\'') {
            format!("'{}'", a.replace('\'', r"'\''"))
        } else {
            a
        }
    };
    std::iter::once("goalfilter".to_owned())
        .chain(std::env::args().skip(1).map(quote))
        .collect::<Vec<_>>()
        .join(" ")
}

pub(crate) fn run(args: &EvalArgs) -> Result<()> {
    match &args.command {
        Some(EvalCommand::Merge(m)) => run_merge(m),
        None => run_study_cmd(&args.run),
    }
}

fn run_study_cmd(args: &RunArgs) -> Result<()> {
    let Some(out) = &args.out else {
        bail!("eval: --out DIR is required (where the results go)");
    };
    let cfg = StudyConfig {
        participants: args.participants,
        seed: args.seed,
        conditions: conditions(&args.conditions)?,
        ood_repetitions: args.repetitions,
        session: crate::config::load_or_default(args.config.as_deref())?.session_config(),
        transition_latency: std::time::Duration::try_from_secs_f64(args.transition_latency_s)
            .ok()
            .filter(|l| *l <= std::time::Duration::from_mins(1))
            .with_context(|| {
                format!(
                    "--transition-latency-s {}: expected 0 to 60 seconds",
                    args.transition_latency_s
                )
            })?,
        ..StudyConfig::default()
    };
    cfg.validate()?;
    let shard = args.shard.as_deref().map_or(Ok(Shard::ALL), Shard::parse)?;
    let scenes = match &args.scenes {
        Some(dir) => load_scenes(dir, cfg.ood_repetitions)?,
        None => builtin_scenes(cfg.ood_repetitions)?,
    };
    if let Some(text) = &args.sweep {
        if shard.count > 1 {
            bail!("eval: --sweep runs whole studies; it does not combine with --shard");
        }
        let (param, values) = sweep::parse(text)?;
        let mut points = Vec::new();
        for value in values {
            let mut at = cfg.clone();
            sweep::set(&mut at, &param, value);
            let dir = out.join(format!("{param}={value}"));
            eprintln!("goalfilter eval: {param} = {value}");
            let rows = study(args, &at, &scenes, shard, &dir)?;
            points.extend(sweep::points(value, &rows, &names(&at)));
        }
        sweep::write(out, &param, &points)?;
        print!("{}", sweep::table(&param, &points));
        println!("\nThe sweep: {}", out.join("sweep.md").display());
        return Ok(());
    }
    study(args, &cfg, &scenes, shard, out)?;
    Ok(())
}

fn names(cfg: &StudyConfig) -> Vec<String> {
    cfg.conditions.iter().map(|c| c.name().to_owned()).collect()
}

/// One study into `out`, with a progress bar; prints the summary (or, sharded, where it went).
fn study(
    args: &RunArgs,
    cfg: &StudyConfig,
    scenes: &[goalfilter_eval::StudyScene],
    shard: Shard,
    out: &Path,
) -> Result<Vec<goalfilter_eval::TrialRow>> {
    let total = trial_count(cfg, scenes, shard);
    let bar = ProgressBar::new(total as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} trials, {eta} left")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    let started = Instant::now();
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(jobs) = args.jobs {
        pool = pool.num_threads(jobs);
    }
    let pool = pool.build().context("eval: starting the worker threads")?;
    let result = pool.install(|| run_study(cfg, scenes, shard, &|n| bar.inc(n as u64)))?;
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    let info = StudyInfo::of(cfg, scenes, shard, command_line());
    write_run(out, &info, &result.rows, &result.belief)?;
    if shard.count > 1 {
        eprintln!(
            "goalfilter eval: shard {shard}: {} trials in {elapsed:.1} s on {} threads, written \
             to {}; combine the shards with `goalfilter eval merge DIR... --out DIR`",
            result.rows.len(),
            pool.current_num_threads(),
            out.display()
        );
        return Ok(result.rows);
    }
    let summary = write_report(out, &info, &result.rows, &result.belief)?;
    eprintln!(
        "goalfilter eval: {} trials in {elapsed:.1} s on {} threads",
        result.rows.len(),
        pool.current_num_threads()
    );
    if args.sweep.is_none() {
        finish(out, &summary, args.json)?;
    }
    Ok(result.rows)
}

fn run_merge(args: &MergeArgs) -> Result<()> {
    let (mut info, rows, belief) = merge(&args.dirs)?;
    info.command = command_line();
    write_run(&args.out, &info, &rows, &belief)?;
    let summary = write_report(&args.out, &info, &rows, &belief)?;
    finish(&args.out, &summary, args.json)
}

fn finish(out: &Path, summary: &[SummaryRow], json: bool) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string(summary)?);
        return Ok(());
    }
    println!(
        "{:<10} {:>3} {:<18} {:>6} {:>9} {:>9} {:>8} {:>8}",
        "scene", "rep", "condition", "succ", "total s", "control", "acc", "ratio"
    );
    for r in summary {
        let opt = |v: Option<f64>| v.map_or_else(|| "–".to_owned(), |v| format!("{v:.2}"));
        println!(
            "{:<10} {:>3} {:<18} {:>5.0}% {:>9.1} {:>9.1} {:>8} {:>8}",
            r.scene,
            r.repetition,
            r.condition,
            100.0 * r.success_rate,
            r.total_time_s,
            r.control_time_s,
            opt(r.goal_accuracy),
            opt(r.assist_inference_ratio)
        );
    }
    println!("\nThe report: {}", out.join("report.md").display());
    Ok(())
}
