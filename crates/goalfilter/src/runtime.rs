//! The real-time runtime: the session on a dedicated control thread, paced by the monotonic
//! clock, with transitions and skill jobs on worker threads of their own behind bounded
//! channels, and the status handed to the main thread (which prints) over a bounded channel
//! that drops a status rather than wait. The control thread prints nothing, takes no lock, and
//! never waits for anything but its next deadline.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{RecvTimeoutError, TrySendError, sync_channel};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use goalfilter_core::{Goal, Participant};
use goalfilter_session::{Pacer, Session, StepReport, StepTiming, Summary, Workcell};
use goalfilter_sim::World;

use crate::record::{Entry, Log, ns};

/// Real time on `Instant` (or, virtual, never waiting).
pub(crate) struct InstantPacer {
    start: Instant,
    period: Duration,
    real_time: bool,
    lingered: Duration,
    interrupt: Option<Arc<AtomicBool>>,
}

impl InstantPacer {
    /// A pacer for steps every `period`, starting now; `real_time: false` never waits.
    pub(crate) fn new(period: Duration, real_time: bool) -> Self {
        Self {
            start: Instant::now(),
            period,
            real_time,
            lingered: Duration::ZERO,
            interrupt: None,
        }
    }

    /// The same, ending the run early once `flag` is set (by a signal).
    pub(crate) fn interruptible(mut self, flag: Option<Arc<AtomicBool>>) -> Self {
        self.interrupt = flag;
        self
    }
}

/// A flag that SIGINT (Ctrl-C) and SIGTERM set, so a live session ends cleanly: the control
/// thread sees it before its next step, halts the arm, the record gets its end entry and the
/// summary is printed. A second signal while the flag is set ends the process at once.
///
/// # Errors
/// When the handlers cannot be installed.
pub(crate) fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(signal, 130, Arc::clone(&flag))
            .context("cannot install the Ctrl-C handler")?;
        signal_hook::flag::register(signal, Arc::clone(&flag))
            .context("cannot install the Ctrl-C handler")?;
    }
    Ok(flag)
}

/// How long a run waits at its end for a skill still being learnt.
const LINGER: Duration = Duration::from_secs(10);

impl Pacer for InstantPacer {
    fn elapsed(&mut self) -> Duration {
        self.start.elapsed()
    }

    /// A step is late (a deadline miss) when it starts after the next step was due.
    fn wait_until(&mut self, session_time: Duration) -> bool {
        if !self.real_time {
            return true;
        }
        let now = self.start.elapsed();
        if now > session_time + self.period {
            return false;
        }
        if let Some(left) = session_time.checked_sub(now) {
            std::thread::sleep(left);
        }
        true
    }

    fn interrupted(&mut self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    fn linger(&mut self) -> bool {
        // Also after an interrupt: a skill being learnt is finished and saved (a second Ctrl-C
        // ends the process at once; the library's writes are transactions).
        if self.lingered >= LINGER {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
        self.lingered += Duration::from_millis(5);
        true
    }
}

/// What the control thread tells the main thread, at most every `status_every`.
#[derive(Debug, Clone)]
pub(crate) struct Status {
    /// Session time.
    pub now: Duration,
    /// The MAP goal and its weight.
    pub map: Option<(Goal, f64)>,
    /// The blending coefficient.
    pub alpha: f64,
    /// Goals in the set.
    pub goal_set_size: usize,
    /// A transition is in flight.
    pub inferring: bool,
    /// Goals completed so far (recognised by the session).
    pub done: usize,
    /// What the session says it would carry on toward if the human let go (`ours-plus`).
    pub offer: Option<Goal>,
    /// Said once, the first time it happens: the first failed transition or skill run and why.
    pub notice: Option<String>,
}

/// How a live run is paced.
#[derive(Debug, Clone)]
pub(crate) struct Pace {
    /// Between steps.
    pub period: Duration,
    /// The run ends after this much session time.
    pub limit: Duration,
    /// Real time (false: virtual time, as fast as it computes).
    pub real_time: bool,
    /// How often a status goes to the main thread.
    pub status_every: Duration,
    /// Set by Ctrl-C or SIGTERM: the run ends before its next step.
    pub interrupt: Option<Arc<AtomicBool>>,
}

impl Pace {
    /// A demo's pace: `rate_hz` steps a second for `seconds`, in real or virtual time, a status
    /// ten times a second, ended early by `interrupt`.
    pub(crate) fn demo(
        rate_hz: f64,
        seconds: f64,
        real_time: bool,
        interrupt: &Arc<AtomicBool>,
    ) -> Self {
        Self {
            period: Duration::from_secs_f64(1.0 / rate_hz),
            limit: Duration::from_secs_f64(seconds),
            real_time,
            status_every: Duration::from_millis(100),
            interrupt: Some(Arc::clone(interrupt)),
        }
    }
}

/// Asks the OS to run the calling thread under `SCHED_FIFO` (priority 10), so that ordinary
/// threads — ours, the compiler, a browser — cannot preempt a step. Needs `CAP_SYS_NICE` (root,
/// or `setcap cap_sys_nice+ep` on the binary, or an rtprio limit); without it the thread keeps
/// the normal scheduler. True when it worked.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)] // One FFI call with a valid, initialised argument; no memory is shared.
fn real_time_priority() -> bool {
    let param = libc::sched_param { sched_priority: 10 };
    // SAFETY: `param` outlives the call; pid 0 names the calling thread.
    unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &raw const param) == 0 }
}

#[cfg(not(target_os = "linux"))]
fn real_time_priority() -> bool {
    false
}

/// What `make` builds on the control thread: the session, the device that drives it, and the
/// log that records the run, if any.
pub(crate) type Parts<W = World> = (Session<W>, Device<W>, Option<Log>, Option<Watch<W>>);

/// Something more that sees every step on the control thread (a ROS 2 arm's markers).
pub(crate) type Watch<W> = Box<dyn FnMut(&StepTiming, &StepReport, &Session<W>)>;

/// A person at the world `W` (by default the simulator's), with what the study knows of them.
pub(crate) type Device<W = World> = Box<dyn Participant<W>>;

/// Runs a session built by `make` on a dedicated control thread (under `SCHED_FIFO` when the
/// OS allows it, in real time); `on_status` runs on this thread with each status that arrives.
/// Returns the summary once the run is over, and whether the control thread had real-time
/// priority.
pub(crate) fn run_on_control_thread<W: Workcell + 'static>(
    make: impl FnOnce() -> Result<Parts<W>> + Send + 'static,
    pace: Pace,
    mut dashboard: Option<crate::dashboard::Publisher>,
    mut on_status: impl FnMut(&Status),
) -> Result<(Summary, bool)> {
    let (status_tx, status_rx) = sync_channel::<Status>(8);
    let control = std::thread::Builder::new()
        .name("goalfilter-control".to_owned())
        .spawn(move || -> Result<(Summary, bool)> {
            let (mut session, mut device, log, mut watch) = make()?;
            let fifo = pace.real_time && real_time_priority();
            let mut pacer = InstantPacer::new(pace.period, pace.real_time)
                .interruptible(pace.interrupt.clone());
            let mut last = None::<Duration>;
            let mut done = 0;
            // Which first failures the main thread has been told of (transition, skill).
            let mut told = (false, false);
            let summary = goalfilter_session::run(
                &mut session,
                device.as_mut(),
                pace.period,
                pace.limit,
                &mut pacer,
                &mut |timing: StepTiming, report: &StepReport, session: &Session<W>| {
                    let now = timing.now;
                    done += report.completed.len();
                    if let Some(w) = watch.as_mut() {
                        w(&timing, report, session);
                    }
                    if let Some(p) = dashboard.as_mut() {
                        let period_s = pace.period.as_secs_f64();
                        p.offer(&timing, |snapshot, ticks| {
                            snapshot.fill(now, report, session, period_s, ticks);
                            snapshot.inference = timing.inference.into();
                        });
                    }
                    if let Some(log) = &log {
                        log.send(Entry::Command {
                            t_ns: ns(now),
                            twist: report.sent.twist.into(),
                            gripper: report.sent.gripper,
                        });
                    }
                    if last.is_none_or(|t| now.saturating_sub(t) >= pace.status_every) {
                        last = Some(now);
                        let st = &session.stats;
                        // At most twice a session: the text is made only for the first failure.
                        let (notice, telling) =
                            match (&st.first_transition_failure, &st.first_skill_failure) {
                                (Some(why), _) if !told.0 => {
                                    (Some(format!("a transition failed: {why}")), (true, told.1))
                                }
                                (_, Some(why)) if !told.1 => {
                                    (Some(format!("a skill failed: {why}")), (told.0, true))
                                }
                                _ => (None, told),
                            };
                        let status = Status {
                            now,
                            map: report.map.clone(),
                            alpha: report.alpha,
                            goal_set_size: report.goal_set_size,
                            inferring: report.inferring,
                            done,
                            offer: report.offer.clone(),
                            notice,
                        };
                        // A full channel drops the status (the printer is behind, not us); a
                        // notice in it is offered again with the next one.
                        match status_tx.try_send(status) {
                            Ok(()) => told = telling,
                            Err(TrySendError::Full(_)) => {}
                            Err(TrySendError::Disconnected(_)) => last = Some(Duration::MAX),
                        }
                    }
                },
            )?;
            if let Some(log) = &log {
                log.end(device.succeeded(), device.goals_done());
            }
            Ok((summary, fifo))
        })
        .context("cannot start the control thread")?;
    loop {
        match status_rx.recv_timeout(Duration::from_millis(200)) {
            Ok(status) => on_status(&status),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
    }
    control
        .join()
        .map_err(|_| anyhow!("the control thread panicked"))?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_late_step_is_a_miss_and_an_early_one_waits() {
        let period = Duration::from_millis(10);
        let mut pacer = InstantPacer::new(period, true);
        let waited = Instant::now();
        assert!(pacer.wait_until(Duration::from_millis(20)));
        assert!(waited.elapsed() >= Duration::from_millis(20));
        std::thread::sleep(Duration::from_millis(30));
        // Now at ≥ 50 ms: the step due at 30 ms missed its deadline (40 ms).
        assert!(!pacer.wait_until(Duration::from_millis(30)));
        let mut virtual_time = InstantPacer::new(period, false);
        assert!(virtual_time.wait_until(Duration::from_hours(1)));
    }
}
