//! Asking ahead: while the person is on a goal, the transition model is also asked which goals
//! may follow it — with the facts as they will be once it is done and the goal counted as
//! completed — so that the next goal set is there the moment the goal is done, rather than a
//! transition's latency later. Not in the paper, whose transition model is asked about the
//! state as it is.

use std::time::Duration;

use goalfilter_core::{Belief, Goal, HistoryEvent};
use goalfilter_llm::{TransitionJobs, TransitionRequest};

use super::{Session, watch};

/// A goal set proposed for after a goal.
struct Ready {
    goal: Goal,
    prior: Belief,
    /// The scene's discrete state the proposal assumed ([`watch::signature`]).
    signature: String,
}

/// The second lane of transitions and what it has asked and answered.
pub(super) struct Anticipation {
    jobs: Box<dyn TransitionJobs>,
    /// The goal whose aftermath is being proposed for, and the state it assumes.
    asked: Option<(Goal, String)>,
    /// The goal set for after a goal, once answered.
    ready: Option<Ready>,
    /// The asked or answered goal was done: its set goes in once the scene is as assumed
    /// (a hand on a handle lets go first), unless a transition of the state as it is comes
    /// first.
    done: bool,
    /// The MAP goal, and since when it has been.
    map_since: Option<(Goal, Duration)>,
}

impl Anticipation {
    pub(super) fn new(jobs: Box<dyn TransitionJobs>) -> Self {
        Self {
            jobs,
            asked: None,
            ready: None,
            done: false,
            map_since: None,
        }
    }

    /// A transition of the state as it is went in: what was asked ahead is out of date once
    /// its goal is done.
    pub(super) fn superseded(&mut self) {
        if self.done {
            self.ready = None;
            self.asked = None;
            self.done = false;
        }
    }
}

impl<W: crate::workcell::Workcell> Session<W> {
    /// Takes this lane's answer; installs a done goal's aftermath once the scene is as it
    /// assumed; and asks about the MAP goal's aftermath when it has been the MAP goal above
    /// `anticipate_weight` for `anticipate_after` and nothing is asked for it.
    pub(super) fn anticipation_step(&mut self, now: Duration) {
        let Some(mut a) = self.anticipation.take() else {
            return;
        };
        if let Some(answer) = a.jobs.poll(now)
            && let Some((goal, signature)) = a.asked.take()
            // A transition that yielded nothing (a failed backend) leaves nothing to put in.
            && !answer.outcome.set.prior.is_empty()
        {
            let set = &answer.outcome.set;
            a.ready = Some(Ready {
                goal,
                prior: set.prior.clone().with_outside(1.0 - set.coverage),
                signature,
            });
        }
        if a.done
            && let Some(ready) = &a.ready
            && watch::signature(&self.scene_facts()) == ready.signature
        {
            let prior = ready.prior.clone();
            a.ready = None;
            a.done = false;
            self.stats.anticipations.1 += 1;
            self.install(&prior, now);
        }
        let map = self.controller.map().and_then(|(i, w)| {
            let goal = self.controller.belief().goals().get(i.0)?;
            let open = self.marks.get(i.0).is_none_or(|m| !m.done && !m.rejected);
            (open && w >= self.cfg.anticipate_weight).then(|| goal.clone())
        });
        match (&map, &a.map_since) {
            (Some(g), Some((h, _))) if g == h => {}
            (Some(g), _) => a.map_since = Some((g.clone(), now)),
            (None, _) => a.map_since = None,
        }
        let due = a.map_since.as_ref().and_then(|(g, since)| {
            let asked = a.asked.as_ref().map(|(g, _)| g);
            let ready = a.ready.as_ref().map(|r| &r.goal);
            (now.saturating_sub(*since) >= self.cfg.anticipate_after
                && !a.done
                && asked != Some(g)
                && ready != Some(g))
            .then(|| g.clone())
        });
        if let Some(goal) = due.filter(|_| !a.jobs.busy())
            && let Some(after) = self.scene_facts().after(&goal)
        {
            let mut history = self.history.clone();
            history.push(HistoryEvent::Completed {
                goal: goal.clone(),
                t: now,
            });
            let signature = watch::signature(&after);
            let request = TransitionRequest {
                description: format!(
                    "{}The person is finishing {goal}: the goals asked for are those that may \
                     follow once it is done.\n",
                    self.description()
                ),
                facts: after,
                history,
                current: self.controller.belief().clone(),
                none_aligned: false,
                now,
                seed: self.cfg.seed ^ 0xA5A5_0000 ^ self.stats.anticipations.0,
                coverage: self.cfg.core.coverage.clone(),
            };
            if a.jobs.request(request).is_ok() {
                self.stats.anticipations.0 += 1;
                a.ready = None;
                a.asked = Some((goal, signature));
            }
        }
        self.anticipation = Some(a);
    }

    /// `goal` was just completed: if its aftermath was asked for, that goal set goes in as
    /// soon as the scene is as it assumed.
    pub(super) fn anticipated_done(&mut self, goal: &Goal) {
        let kinds = &self.kinds;
        let Some(a) = self.anticipation.as_mut() else {
            return;
        };
        let asked = a.asked.as_ref().map(|(g, _)| g);
        let ready = a.ready.as_ref().map(|r| &r.goal);
        if asked
            .into_iter()
            .chain(ready)
            .any(|g| kinds.same_goal(g, goal))
        {
            a.done = true;
        } else {
            a.ready = None;
        }
    }
}
