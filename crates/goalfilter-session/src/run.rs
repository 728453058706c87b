//! Running a session against an input device to the end, and the summary the paper's study
//! reports: success, total and human control time, goal-prediction accuracy,
//! assistance/inference ratio, and step-cost statistics.

use std::time::Duration;

use goalfilter_core::{DeviceView, Participant, Twist};
use serde::Serialize;

use crate::error::SessionError;
use crate::inference::{InferenceMeasures, InferenceSoFar, InferenceTally, Observation};
use crate::session::{Session, StepReport};
use crate::workcell::Workcell;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// The device says the person got every task done (a simulated operator).
    TasksDone,
    /// The device is finished but cannot judge the tasks (a person quit at the keyboard or
    /// over the network), or judged them not done.
    DeviceFinished,
    /// The time limit passed first.
    TimeLimit,
    /// The pacer was interrupted (Ctrl-C, SIGTERM).
    Interrupted,
}

impl Ending {
    fn of(interrupted: bool, success: bool, finished: bool) -> Self {
        if interrupted {
            Self::Interrupted
        } else if success {
            Self::TasksDone
        } else if finished {
            Self::DeviceFinished
        } else {
            Self::TimeLimit
        }
    }
}

/// The end of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Every task done within the time limit, as the device judges (a simulated operator);
    /// false when the device cannot tell (a person who quits is not counted a success).
    pub success: bool,
    /// How the run ended.
    pub ended: Ending,
    /// Until the device was finished (or the limit), seconds.
    pub total_time_s: f64,
    /// Steps with non-idle human input, in seconds.
    pub control_time_s: f64,
    /// The control time by what the person was doing (`null` when the device cannot tell).
    pub control_by_phase: Option<goalfilter_core::ControlByPhase>,
    /// Fraction of assisted-or-inferring time in which the MAP goal was the device's true goal
    /// (`null` when the device does not know its goal, or there was no such time).
    pub goal_accuracy: Option<f64>,
    /// The paper's assistance/inference ratio: assisted time over inferring time (`null`
    /// without inference). Inferring time depends on how long a transition takes, so the ratio
    /// compares only runs with like latencies (see `transition_latency_mean_s`).
    pub assist_inference_ratio: Option<f64>,
    /// Time with assistance blended in, seconds.
    pub assisted_time_s: f64,
    /// Time with a transition in flight, seconds.
    pub inferring_time_s: f64,
    /// Mean latency of the answered transitions, seconds: measured wall time in a live run,
    /// the simulated latency in virtual time (`null` without transitions).
    pub transition_latency_mean_s: Option<f64>,
    /// Recognition, confident-wrong time, MAP changes and calibration (`null`s when the device
    /// does not know the person's goal).
    #[serde(flatten)]
    pub inference: InferenceMeasures,
    /// Goals the person completed (as the device tells; otherwise those the session recognised).
    pub goals_completed: usize,
    /// Completions the session recognised: a goal of its set whose predicate turned true.
    pub goals_recognised: usize,
    /// Goals rejected (a confident goal lost its weight while the human drove).
    pub goals_rejected: u64,
    /// Plans corrected (the human worked against a confident goal's assistance).
    pub plans_corrected: u64,
    /// Transitions answered.
    pub transitions: u64,
    /// Transitions asked ahead for a goal's aftermath (`SessionConfig::anticipate`), on top of
    /// `transitions` (with an LLM, each is one more transition's calls).
    pub transitions_ahead: u64,
    /// Of those, the ones whose goal set went in when the goal was done.
    pub transitions_ahead_used: u64,
    /// Times the scene's discrete state changed and asked for a transition.
    pub scene_changes: u64,
    /// Skill versions learnt from the human's episodes.
    pub skills_learnt: u64,
    /// Skills that failed while planning (their goals got the straight line).
    pub skill_failures: u64,
    /// The first skill failure, with its reason (`null` without one).
    pub first_skill_failure: Option<String>,
    /// Transitions answered with a failure of the backend (an LLM server down, refusing or
    /// talking nonsense); the goal set then stayed as it was.
    pub transitions_failed: u64,
    /// The first failed transition's reason (`null` without one).
    pub first_transition_failure: Option<String>,
    /// Commands the workcell could not deliver (a robot's link that is down).
    pub command_failures: u64,
    /// The first undelivered command's reason (`null` without one).
    pub first_command_failure: Option<String>,
    /// Step cost (the session's step: transitions, tick, safety, bookkeeping), microseconds.
    pub tick_p50_us: f64,
    /// 99th percentile of the step cost.
    pub tick_p99_us: f64,
    /// Largest step cost.
    pub tick_max_us: f64,
    /// 99th percentile of what watching a step cost (`run`'s `on_step`: a status line, the
    /// log, a dashboard snapshot), microseconds. It runs on the control thread after the step.
    pub watch_p99_us: f64,
    /// Largest cost of watching a step.
    pub watch_max_us: f64,
    /// Steps that started after their deadline (real time only).
    pub deadline_misses: u64,
    /// Longest the device took to give its input, microseconds (a simulated operator plans its
    /// way at the start of each goal).
    pub device_poll_max_us: f64,
    /// Steps taken.
    pub steps: u64,
}

fn nanos(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

fn percentile_us(sorted_ns: &[u64], q: f64) -> f64 {
    if sorted_ns.is_empty() {
        return 0.0;
    }
    // Nearest rank: the smallest sample with at least a fraction q of the samples at or below it.
    let n = sorted_ns.len();
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // q in [0, 1], n small
    let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
    sorted_ns[rank - 1] as f64 / 1000.0
}

/// Time for a run: a monotonic clock that measures what steps cost, and a wait until a step is
/// due. The session crate reads no clock; the binary implements this on `Instant` (waiting in
/// real time, or not at all for `--fast`), tests use [`CountingClock`].
pub trait Pacer {
    /// A monotonic clock reading.
    fn elapsed(&mut self) -> Duration;

    /// Waits until the step at `session_time` (counted from the run's start) is due; false when
    /// it was already late (a deadline miss). Virtual time never waits and is never late.
    fn wait_until(&mut self, session_time: Duration) -> bool;

    /// After the last step: waits a little for background work (a skill being learnt); false
    /// once it has waited long enough. Virtual time does not wait (its jobs are done inline).
    fn linger(&mut self) -> bool {
        false
    }

    /// True once the run should stop before its time (Ctrl-C, SIGTERM): the session ends
    /// cleanly, the arm is halted and the summary is made. Virtual time is never interrupted.
    fn interrupted(&mut self) -> bool {
        false
    }
}

/// The fake: virtual time whose clock advances 1 µs per reading.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingClock {
    now: Duration,
}

impl Pacer for CountingClock {
    fn elapsed(&mut self) -> Duration {
        self.now += Duration::from_micros(1);
        self.now
    }

    fn wait_until(&mut self, _session_time: Duration) -> bool {
        true
    }
}

/// When a step ran and what it cost, as `run` hands it to whoever watches the steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepTiming {
    /// The step's session time.
    pub now: Duration,
    /// What the step cost on the pacer's clock.
    pub cost: Duration,
    /// Steps so far, this one included, that started after the next one was due.
    pub deadline_misses: u64,
    /// The inference measures so far (this step included).
    pub inference: InferenceSoFar,
}

/// Counts a step the human drove toward what the device says it was doing.
fn add_phase<W: ?Sized>(
    by_phase: &mut Option<goalfilter_core::ControlByPhase>,
    report: &StepReport,
    device: &dyn Participant<W>,
    period: Duration,
) {
    if report.human_active
        && let Some(phase) = device.control_phase()
    {
        by_phase
            .get_or_insert_with(Default::default)
            .add(phase, period.as_secs_f64());
    }
}

/// Room for every step's cost over a run of `limit` at `period`, allocated up front (at most a
/// million steps; more grow the buffer).
fn cost_buffer(limit: Duration, period: Duration) -> Vec<u64> {
    let steps = usize::try_from(limit.as_nanos() / period.as_nanos().max(1))
        .unwrap_or(0)
        .min(1 << 20);
    Vec::with_capacity(steps)
}

/// Steps `session` without the person until it is ready ([`Session::ready`]) or its
/// `first_set_wait` has passed; the session time at which the person starts, and whether the
/// pacer was interrupted first.
fn get_ready<W: Workcell>(
    session: &mut Session<W>,
    period: Duration,
    pacer: &mut dyn Pacer,
) -> Result<(Duration, bool), SessionError> {
    let mut now = Duration::ZERO;
    while !session.ready() && now < session.cfg.first_set_wait {
        if pacer.interrupted() {
            return Ok((now, true));
        }
        pacer.wait_until(now);
        session.step(now, None)?;
        now += period;
    }
    Ok((now, false))
}

/// Steps `session` every `period` until `device` is finished or `limit` passes. The device
/// looks at the session's workcell ([`Session::workcell`]: what a person at the arm sees). `pacer` says
/// when a step is due and measures what it cost; `on_step` sees every step and the session after
/// it (status line, log, a belief trace).
///
/// First the session gets ready ([`Session::ready`]): it steps without the person, who is not
/// yet asked for input, until its first goal set is in or
/// [`SessionConfig::first_set_wait`](crate::SessionConfig::first_set_wait) has passed. The
/// person starts then; the summary's times and `limit` count from there, while the steps keep
/// the session's own clock.
///
/// # Errors
/// As [`Session::step`].
pub fn run<W: Workcell>(
    session: &mut Session<W>,
    device: &mut dyn Participant<W>,
    period: Duration,
    limit: Duration,
    pacer: &mut dyn Pacer,
    on_step: &mut dyn FnMut(StepTiming, &StepReport, &Session<W>),
) -> Result<Summary, SessionError> {
    let (start, mut interrupted) = get_ready(session, period, pacer)?;
    let mut now = start;
    let mut arm = Twist::ZERO;
    let (mut costs_ns, mut watch_ns) = (cost_buffer(limit, period), cost_buffer(limit, period));
    let mut misses = 0u64;
    let mut poll_max = Duration::ZERO;
    let mut tally = InferenceTally::new(session.cfg.confident_weight);
    let mut by_phase: Option<goalfilter_core::ControlByPhase> = None;
    let mut offer: Option<goalfilter_core::Goal> = None;
    while !interrupted && now < start + limit && !device.finished() {
        if pacer.interrupted() {
            interrupted = true;
            break;
        }
        misses += u64::from(!pacer.wait_until(now));
        let polled = pacer.elapsed();
        let input = device.poll(&DeviceView {
            now,
            world: session.workcell(),
            arm_twist: arm,
            offer: offer.as_ref(),
        });
        let started = pacer.elapsed();
        poll_max = poll_max.max(started.saturating_sub(polled));
        session.tell(device.true_goal(), now);
        let report = session.step(now, input)?;
        let cost = pacer.elapsed().saturating_sub(started);
        costs_ns.push(nanos(cost));
        arm = report.sent.twist;
        offer.clone_from(&report.offer);
        add_phase(&mut by_phase, &report, device, period);
        tally.observe(&observation(
            (now, period),
            device.true_goal(),
            &report,
            session,
        ));
        let watched = pacer.elapsed();
        on_step(
            StepTiming {
                now,
                cost,
                deadline_misses: misses,
                inference: tally.so_far(),
            },
            &report,
            session,
        );
        watch_ns.push(nanos(pacer.elapsed().saturating_sub(watched)));
        now += period;
    }
    session.halt();
    while session.settle()? > 0 && pacer.linger() {}
    costs_ns.sort_unstable();
    watch_ns.sort_unstable();
    let s = &session.stats;
    let period_s = period.as_secs_f64();
    let success = device.succeeded() == Some(true) && !interrupted && now <= start + limit;
    let ended = Ending::of(interrupted, success, device.finished());
    let answered = s.transitions.1;
    Ok(Summary {
        success,
        ended,
        total_time_s: now.saturating_sub(start).as_secs_f64(),
        control_time_s: s.control_steps as f64 * period_s,
        control_by_phase: by_phase,
        goal_accuracy: tally.accuracy(),
        assist_inference_ratio: (s.inferring_steps > 0)
            .then(|| s.assisted_steps as f64 / s.inferring_steps as f64),
        assisted_time_s: s.assisted_steps as f64 * period_s,
        inferring_time_s: s.inferring_steps as f64 * period_s,
        transition_latency_mean_s: (answered > 0)
            .then(|| s.transition_latency_total.as_secs_f64() / answered as f64),
        inference: tally.measures(),
        goals_completed: device.goals_done().unwrap_or(s.completed.len()),
        goals_recognised: s.completed.len(),
        goals_rejected: s.rejected,
        plans_corrected: s.corrections,
        transitions: s.transitions.1,
        transitions_ahead: s.anticipations.0,
        transitions_ahead_used: s.anticipations.1,
        scene_changes: s.scene_changes,
        skills_learnt: s.learnt.0,
        skill_failures: s.skill_failures,
        first_skill_failure: s.first_skill_failure.clone(),
        transitions_failed: s.transitions_failed,
        first_transition_failure: s.first_transition_failure.clone(),
        command_failures: s.command_failures,
        first_command_failure: s.first_command_failure.clone(),
        tick_p50_us: percentile_us(&costs_ns, 0.5),
        tick_p99_us: percentile_us(&costs_ns, 0.99),
        tick_max_us: percentile_us(&costs_ns, 1.0),
        watch_p99_us: percentile_us(&watch_ns, 0.99),
        watch_max_us: percentile_us(&watch_ns, 1.0),
        deadline_misses: misses,
        device_poll_max_us: poll_max.as_secs_f64() * 1e6,
        steps: s.steps,
    })
}

/// What the step at `now` (lasting `period`) showed the inference measures.
fn observation<'a, W: Workcell>(
    (now, period): (Duration, Duration),
    truth: Option<&'a goalfilter_core::Goal>,
    report: &'a StepReport,
    session: &Session<W>,
) -> Observation<'a> {
    Observation {
        now,
        period,
        truth,
        map: report.map.as_ref().map(|(g, w)| (g, *w)),
        right: matches!((truth, &report.map), (Some(t), Some((m, _))) if session.predicts(t, m)),
        truth_weight: truth.and_then(|t| session.weight_of(t)),
        alpha: report.alpha,
        inferring: report.inferring,
        human_active: report.human_active,
    }
}

/// [`run`] in virtual time on the [`CountingClock`], with nothing watching the steps: what the
/// tests, the demo's comparison and the evaluation do.
///
/// # Errors
/// As [`Session::step`].
pub fn run_virtual<W: Workcell>(
    session: &mut Session<W>,
    device: &mut dyn Participant<W>,
    period: Duration,
    limit: Duration,
) -> Result<Summary, SessionError> {
    run(
        session,
        device,
        period,
        limit,
        &mut CountingClock::default(),
        &mut |_, _, _| {},
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let ns: Vec<u64> = (1..=100).map(|k| k * 1000).collect();
        assert_eq!(percentile_us(&ns, 0.5), 50.0);
        assert_eq!(percentile_us(&ns, 0.99), 99.0);
        assert_eq!(percentile_us(&ns, 1.0), 100.0);
        assert_eq!(percentile_us(&ns[..1], 0.99), 1.0);
        assert_eq!(percentile_us(&[], 0.5), 0.0);
    }
}
