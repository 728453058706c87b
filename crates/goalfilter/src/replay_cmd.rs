//! `goalfilter replay FILE`: re-runs a recorded session in virtual time — the same scene,
//! configuration and condition, the recorded human input, and every transition and skill answer
//! handed to the session at the step it took it the first time — and checks that the commands
//! sent to the robot are the recorded ones, bit for bit. Real-time and virtual recordings replay
//! alike: a session's step times are multiples of its period either way.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::Args;
use goalfilter_core::transition::{ProposedGoalSet, StopReason};
use goalfilter_core::{
    Belief, DeviceView, Goal, GroundTruth, HumanInput, InputDevice, Plan, TransitionOutcome, Twist,
    Waypoint,
};
use goalfilter_llm::{Refused, TransitionAnswer, TransitionJobs, TransitionRequest};
use goalfilter_session::{
    Condition, LearnRequest, PlanRequest, SkillAnswer, SkillJobs, SkillRefused, Summary, session,
};
use goalfilter_sim::parse_scene;
use serde::Serialize;

use crate::config::FileConfig;
use crate::record::{Entry, Header, LOG_FORMAT, LOG_VERSION, TwistRecord, ns};
use crate::runtime::InstantPacer;

#[derive(Debug, Args)]
pub(crate) struct ReplayArgs {
    /// A log written by goalfilter demo --record.
    file: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Afterwards, serve the replayed session on a dashboard at this address (default
    /// 127.0.0.1:8080, loopback only) with play, pause and a time slider, until interrupted.
    #[arg(long, num_args = 0..=1, default_missing_value = crate::dashboard::DEFAULT_ADDR, value_name = "ADDR")]
    dashboard: Option<std::net::SocketAddr>,
}

/// A recorded step's input.
struct RecordedInput {
    t_ns: u64,
    input: Option<HumanInput>,
    true_goal: Option<Goal>,
}

/// Everything after the header, sorted by kind.
#[derive(Default)]
struct Recording {
    inputs: VecDeque<RecordedInput>,
    transitions: VecDeque<(u64, TransitionAnswer)>,
    skills: VecDeque<(u64, SkillAnswer)>,
    commands: Vec<(u64, TwistRecord, goalfilter_core::Gripper)>,
    end: Option<(Option<bool>, Option<usize>, u64)>,
}

fn goal(text: &str, at: &str) -> Result<Goal> {
    text.parse()
        .map_err(|e| anyhow::anyhow!("{at}: goal {text:?}: {e}"))
}

/// The belief a recorded prior describes.
fn belief(prior: &[(String, f64)], at: &str) -> Result<Belief> {
    let goals = prior
        .iter()
        .map(|(g, w)| Ok((goal(g, at)?, *w)))
        .collect::<Result<Vec<_>>>()?;
    if goals.is_empty() {
        return Ok(Belief::default());
    }
    Belief::from_weights(goals).map_err(|e| anyhow::anyhow!("{at}: {e}"))
}

/// A transition answer as the log keeps it: the goal set, its prior and coverage (not the raw
/// proposals).
fn replayed_answer(
    id: u64,
    prior: Belief,
    coverage: f64,
    counted: usize,
    latency_ns: u64,
) -> TransitionAnswer {
    TransitionAnswer {
        id,
        outcome: TransitionOutcome {
            set: ProposedGoalSet {
                prior,
                bins: Vec::new(),
                coverage,
                counted,
                refusals: Vec::new(),
                stop: StopReason::Exhausted,
            },
            proposals: Vec::new(),
            batches: 0,
            error: None,
        },
        latency: Duration::from_nanos(latency_ns),
        calls: 0,
    }
}

impl Recording {
    /// Files one entry of the log, read at `at` (the file and line).
    fn push(&mut self, entry: Entry, at: &str) -> Result<()> {
        match entry {
            Entry::Header(_) => bail!("{at}: a second header"),
            Entry::Input {
                t_ns,
                twist,
                input_t_ns,
                gripper,
                true_goal,
            } => {
                let input = match (twist, input_t_ns, gripper) {
                    (Some(twist), Some(t), Some(gripper)) => Some(HumanInput {
                        t: Duration::from_nanos(t),
                        twist: twist.into(),
                        gripper,
                    }),
                    (None, None, None) => None,
                    _ => bail!("{at}: an input needs twist, input_t_ns and gripper together"),
                };
                let true_goal = true_goal.map(|g| goal(&g, at)).transpose()?;
                self.inputs.push_back(RecordedInput {
                    t_ns,
                    input,
                    true_goal,
                });
            }
            Entry::Transition {
                t_ns,
                id,
                prior,
                coverage,
                counted,
                latency_ns,
                error,
            } => {
                let prior = belief(&prior, at)?;
                let mut answer = replayed_answer(id, prior, coverage, counted, latency_ns);
                answer.outcome.error = error.map(goalfilter_core::Error::Recorded);
                self.transitions.push_back((t_ns, answer));
            }
            Entry::Plans {
                t_ns,
                plans,
                failures,
                first_failure,
            } => {
                let mut out = Vec::with_capacity(plans.len());
                for (g, p) in plans {
                    let plan = p
                        .map(|w| Plan::new(w.iter().map(Waypoint::from).collect()))
                        .transpose()
                        .map_err(|e| anyhow::anyhow!("{at}: {e}"))?;
                    out.push((goal(&g, at)?, plan));
                }
                self.skills.push_back((
                    t_ns,
                    SkillAnswer::Plans {
                        plans: out,
                        failures,
                        first_failure,
                    },
                ));
            }
            Entry::Learnt {
                t_ns,
                goal: g,
                version,
                error,
            } => {
                let outcome = error.map_or(Ok(version), Err);
                let goal = goal(&g, at)?;
                self.skills
                    .push_back((t_ns, SkillAnswer::Learnt { goal, outcome }));
            }
            Entry::LibraryFailed { t_ns, error } => {
                let e = goalfilter_skills::SkillError::Library {
                    path: "(as recorded)".to_owned(),
                    message: error,
                };
                self.skills.push_back((t_ns, SkillAnswer::LibraryFailed(e)));
            }
            Entry::Command {
                t_ns,
                twist,
                gripper,
            } => self.commands.push((t_ns, twist, gripper)),
            Entry::End {
                success,
                goals_done,
                dropped,
            } => self.end = Some((success, goals_done, dropped)),
        }
        Ok(())
    }
}

/// The header and the entries of a session log. A log cut short — by a crash, a `kill -9` or a
/// full disk: no end entry, perhaps half a last line — gives what it holds and a note saying
/// where it stops; a broken line before the last is an error.
fn read(file: &str, text: &str) -> Result<(Header, Recording, Option<String>)> {
    let mut lines = text.lines().enumerate();
    let (_, first) = lines.next().with_context(|| format!("{file}: empty"))?;
    let Entry::Header(header) = serde_json::from_str::<Entry>(first)
        .with_context(|| format!("{file}:1: not a goalfilter session log"))?
    else {
        bail!("{file}:1: expected the header");
    };
    if header.format != LOG_FORMAT || header.version != LOG_VERSION {
        bail!(
            "{file}:1: format {:?} version {}: expected {LOG_FORMAT:?} version {LOG_VERSION}",
            header.format,
            header.version
        );
    }
    let mut r = Recording::default();
    let mut lines = lines.peekable();
    let mut cut = None;
    let mut last_line = 1;
    while let Some((i, line)) = lines.next() {
        let at = format!("{file}:{}", i + 1);
        match serde_json::from_str::<Entry>(line) {
            Ok(entry) => r.push(entry, &at)?,
            Err(e) if lines.peek().is_none() => {
                cut = Some(format!(
                    "{at}: the last line is cut off ({e}); the replay stops before it"
                ));
                break;
            }
            Err(e) => return Err(anyhow::Error::new(e).context(at)),
        }
        last_line = i + 1;
    }
    match r.end {
        None => {
            let note = cut.unwrap_or_else(|| {
                format!("{file}:{last_line}: the record ends there without its end entry")
            });
            Ok((
                header,
                r,
                Some(format!(
                    "{note} (the session was cut short, e.g. by a crash): replaying what it holds"
                )),
            ))
        }
        Some((_, _, dropped)) if dropped > 0 => bail!(
            "{file}: {dropped} entries were dropped while recording (the logger fell behind); \
             it cannot be replayed exactly"
        ),
        Some(_) => Ok((header, r, None)),
    }
}

/// The recorded human.
struct ReplayDevice {
    inputs: VecDeque<RecordedInput>,
    current: Option<Goal>,
    end: (Option<bool>, Option<usize>),
    out_of_step: u64,
}

impl<W: ?Sized> InputDevice<W> for ReplayDevice {
    fn name(&self) -> &'static str {
        "replay"
    }

    fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput> {
        let next = self.inputs.pop_front()?;
        self.out_of_step += u64::from(next.t_ns != ns(view.now));
        self.current = next.true_goal;
        next.input
    }

    fn finished(&self) -> bool {
        self.inputs.is_empty()
    }
}

impl GroundTruth for ReplayDevice {
    fn succeeded(&self) -> Option<bool> {
        self.end.0
    }

    fn goals_done(&self) -> Option<usize> {
        self.end.1
    }

    fn true_goal(&self) -> Option<&Goal> {
        self.current.as_ref()
    }
}

/// The recorded transition answers, each released at the step it was taken.
struct ReplayTransitions {
    answers: VecDeque<(u64, TransitionAnswer)>,
    in_flight: bool,
}

impl TransitionJobs for ReplayTransitions {
    fn request(&mut self, _request: TransitionRequest) -> Result<u64, Refused> {
        if self.in_flight {
            return Err(Refused::Busy);
        }
        self.in_flight = true;
        Ok(self.answers.front().map_or(0, |(_, a)| a.id))
    }

    fn poll(&mut self, now: Duration) -> Option<TransitionAnswer> {
        if self.answers.front().is_some_and(|(t, _)| *t <= ns(now)) {
            self.in_flight = false;
            return self.answers.pop_front().map(|(_, a)| a);
        }
        None
    }

    fn busy(&self) -> bool {
        self.in_flight
    }
}

/// The recorded skill answers, each released at the step it was taken.
struct ReplaySkills {
    answers: VecDeque<(u64, SkillAnswer)>,
    pending: usize,
}

impl SkillJobs for ReplaySkills {
    fn plan(&mut self, _request: PlanRequest) -> Result<(), SkillRefused> {
        self.pending += 1;
        Ok(())
    }

    fn learn(&mut self, _request: LearnRequest) -> Result<(), SkillRefused> {
        self.pending += 1;
        Ok(())
    }

    fn poll(&mut self, now: Duration) -> Option<SkillAnswer> {
        if self.answers.front().is_some_and(|(t, _)| *t <= ns(now)) {
            self.pending = self.pending.saturating_sub(1);
            return self.answers.pop_front().map(|(_, a)| a);
        }
        None
    }

    fn pending(&self) -> usize {
        // Recorded answers still to come keep the end of the run waiting for them.
        self.pending.min(self.answers.len())
    }
}

#[derive(Debug, Serialize)]
struct ReplayReport {
    #[serde(flatten)]
    summary: Summary,
    scene: String,
    condition: String,
    commands_recorded: usize,
    commands_replayed: usize,
    commands_identical: usize,
    largest_difference_m_per_s: f64,
    inputs_out_of_step: u64,
}

/// Commands identical bit for bit (same step, same twist, same gripper), and the largest
/// difference in linear velocity.
fn compare(
    recorded: &[(u64, TwistRecord, goalfilter_core::Gripper)],
    replayed: &[(u64, Twist, goalfilter_core::Gripper)],
) -> (usize, f64) {
    let mut identical = 0;
    let mut largest = 0.0_f64;
    for ((t, rec, g), (u, twist, h)) in recorded.iter().zip(replayed) {
        let rec = Twist::from(*rec);
        identical += usize::from(t == u && g == h && rec == *twist);
        largest = largest.max((rec.linear_m_per_s - twist.linear_m_per_s).norm());
    }
    (identical, largest)
}

fn print_report(shown: &str, report: &ReplayReport, as_json: bool) -> Result<()> {
    if as_json {
        println!("{}", serde_json::to_string(report)?);
        return Ok(());
    }
    let s = &report.summary;
    println!(
        "replayed {shown}: scene {}, condition {}; {} of {} recorded commands reproduced \
         exactly ({} replayed, largest difference {:.3e} m/s)",
        report.scene,
        report.condition,
        report.commands_identical,
        report.commands_recorded,
        report.commands_replayed,
        report.largest_difference_m_per_s
    );
    for line in crate::summary_text::lines(s, crate::summary_text::Latency::Recorded) {
        println!("{line}");
    }
    Ok(())
}

/// The scene, condition and session settings the record's header gives.
fn setting(
    shown: &str,
    header: &Header,
) -> Result<(
    goalfilter_sim::Scene,
    Condition,
    goalfilter_session::SessionConfig,
)> {
    let scene = parse_scene(&format!("{shown} (its scene)"), &header.scene_toml)?;
    let file = FileConfig::parse(&format!("{shown} (its config)"), &header.config_toml)?;
    let condition = Condition::from_name(&header.condition)
        .with_context(|| format!("{shown}: unknown condition {:?}", header.condition))?;
    let cfg = goalfilter_session::SessionConfig {
        seed: header.seed,
        epoch_unix_ms: header.epoch_unix_ms,
        ..file.session_config()
    };
    Ok((scene, condition, cfg))
}

pub(crate) fn run(args: &ReplayArgs) -> Result<()> {
    let shown = args.file.display().to_string();
    let text =
        std::fs::read_to_string(&args.file).with_context(|| format!("cannot read {shown}"))?;
    let (header, recording, cut) = read(&shown, &text)?;
    if let Some(note) = &cut {
        eprintln!("{note}");
    }
    let (scene, condition, cfg) = setting(&shown, &header)?;
    let Recording {
        inputs,
        transitions,
        skills,
        commands,
        end,
    } = recording;
    let (success, goals_done, _) = end.unwrap_or_default();
    let mut device = ReplayDevice {
        inputs,
        current: None,
        end: (success, goals_done),
        out_of_step: 0,
    };
    let mut session = session(
        scene,
        condition,
        cfg,
        Box::new(ReplayTransitions {
            answers: transitions,
            in_flight: false,
        }),
        Box::new(ReplaySkills {
            answers: skills,
            pending: 0,
        }),
    )?;
    let period = Duration::from_secs_f64(1.0 / header.rate_hz);
    let limit = Duration::from_secs_f64(header.seconds);
    let mut replayed: Vec<(u64, Twist, goalfilter_core::Gripper)> =
        Vec::with_capacity(commands.len());
    let mut timeline: Vec<crate::dashboard::Snapshot> = Vec::new();
    let mut sampler = crate::dashboard::Sampler::new(crate::dashboard::SNAPSHOT_EVERY, period);
    let summary = goalfilter_session::run(
        &mut session,
        &mut device,
        period,
        limit,
        &mut InstantPacer::new(period, false),
        &mut |timing, report, session| {
            let now = timing.now;
            replayed.push((ns(now), report.sent.twist, report.sent.gripper));
            if args.dashboard.is_some()
                && let Some(ticks) = sampler.due(&timing)
            {
                let period_s = period.as_secs_f64();
                let mut snapshot =
                    crate::dashboard::Snapshot::of(now, report, session, period_s, ticks);
                snapshot.inference = timing.inference.into();
                timeline.push(snapshot);
            }
        },
    )?;
    if cut.is_some() {
        // The replay may run a step past the record's last command (its input was written,
        // its command not): compare what the record holds.
        replayed.truncate(commands.len());
    }
    let (identical, largest) = compare(&commands, &replayed);
    let report = ReplayReport {
        summary,
        scene: header.scene,
        condition: header.condition,
        commands_recorded: commands.len(),
        commands_replayed: replayed.len(),
        commands_identical: identical,
        largest_difference_m_per_s: largest,
        inputs_out_of_step: device.out_of_step,
    };
    print_report(&shown, &report, args.json)?;
    if report.commands_identical != report.commands_recorded
        || report.commands_replayed != report.commands_recorded
    {
        bail!(
            "the replay diverged: {} of {} commands identical",
            report.commands_identical,
            report.commands_recorded
        );
    }
    match args.dashboard {
        Some(addr) => serve(addr, &timeline),
        None => Ok(()),
    }
}

/// Serves the replay's timeline on the dashboard until the process is stopped.
fn serve(addr: std::net::SocketAddr, timeline: &[crate::dashboard::Snapshot]) -> Result<()> {
    let dashboard = crate::dashboard::serve_timeline(addr, timeline)?;
    eprintln!(
        "dashboard: {} ({} moments of the replay; Ctrl-C to quit)",
        dashboard.url,
        timeline.len()
    );
    loop {
        std::thread::park();
    }
}
