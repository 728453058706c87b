//! Transitions as jobs: requested with a context, answered later, never inside the tick.
//!
//! [`ThreadedTransitions`] runs the proposer on a worker thread of its own (real time): `request`
//! hands the context over a bounded channel and returns at once; `poll` picks up a finished
//! answer without waiting. [`VirtualTransitions`] (simulation, evaluation) computes the answer at
//! once but releases it only when the virtual clock has advanced by a simulated latency, so
//! "time until assistance" in virtual time includes the model's thinking. Both keep at most one
//! job in flight: a request while busy is refused, and the caller keeps its goal set.

use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, sync_channel};
use std::time::{Duration, Instant};

use goalfilter_core::facts::SceneFacts;
use goalfilter_core::{
    Belief, CoverageConfig, GoalProposer, History, ProposalContext, TransitionOutcome,
    run_transition,
};

use crate::canon::SceneCanonicaliser;

/// Everything a transition is conditioned on, owned so it can travel to a worker.
#[derive(Debug, Clone)]
pub struct TransitionRequest {
    /// The state description.
    pub description: String,
    /// The structured facts.
    pub facts: SceneFacts,
    /// The history.
    pub history: History,
    /// The current belief.
    pub current: Belief,
    /// "None aligned" feedback.
    pub none_aligned: bool,
    /// The session's time when the request was made.
    pub now: Duration,
    /// Seed of the transition.
    pub seed: u64,
    /// How the proposals are sampled and when to stop: the asking session's (so a condition
    /// that changes it, such as a fixed number of samples, is what the job runs).
    pub coverage: CoverageConfig,
}

/// A finished transition.
#[derive(Debug, Clone)]
pub struct TransitionAnswer {
    /// Which request this answers (they are numbered from 1).
    pub id: u64,
    /// The outcome.
    pub outcome: TransitionOutcome,
    /// How long it took: wall time (threaded) or the simulated latency (virtual).
    pub latency: Duration,
    /// LLM calls the backend had made in total when it finished.
    pub calls: usize,
}

/// Why a request was not taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refused {
    /// A transition is still running.
    Busy,
    /// The worker is gone (its proposer panicked).
    Stopped,
}

/// Where transitions run: in real time on a worker, or in virtual time.
pub trait TransitionJobs {
    /// Starts a transition; returns its id, or why not.
    ///
    /// # Errors
    /// [`Refused::Busy`] while a transition runs; [`Refused::Stopped`] if the worker died.
    fn request(&mut self, request: TransitionRequest) -> Result<u64, Refused>;

    /// A finished answer, if one is ready at `now`. Never blocks.
    fn poll(&mut self, now: Duration) -> Option<TransitionAnswer>;

    /// True while a transition is running.
    fn busy(&self) -> bool;
}

fn run(proposer: &mut dyn GoalProposer, request: &TransitionRequest) -> TransitionOutcome {
    let context = ProposalContext {
        description: &request.description,
        facts: &request.facts,
        history: &request.history,
        current: &request.current,
        none_aligned: request.none_aligned,
        now: request.now,
        seed: request.seed,
    };
    run_transition(
        proposer,
        &context,
        &request.coverage,
        &SceneCanonicaliser::new(&request.facts),
    )
}

/// Transitions on a worker thread.
#[derive(Debug)]
pub struct ThreadedTransitions {
    /// Dropping it ends the worker once its current transition is over (it is not waited for:
    /// an LLM may take until its deadline).
    requests: Option<SyncSender<(u64, TransitionRequest)>>,
    answers: Receiver<TransitionAnswer>,
    next_id: u64,
    in_flight: Option<u64>,
}

impl ThreadedTransitions {
    /// Starts the worker that owns `proposer`.
    pub fn new(mut proposer: Box<dyn GoalProposer + Send>) -> Self {
        let (request_tx, request_rx) = sync_channel::<(u64, TransitionRequest)>(1);
        let (answer_tx, answer_rx) = sync_channel::<TransitionAnswer>(1);
        let spawned = std::thread::Builder::new()
            .name("goalfilter-transitions".to_owned())
            .spawn(move || {
                while let Ok((id, request)) = request_rx.recv() {
                    let start = Instant::now();
                    let outcome = run(proposer.as_mut(), &request);
                    let answer = TransitionAnswer {
                        id,
                        outcome,
                        latency: start.elapsed(),
                        calls: proposer.calls(),
                    };
                    if answer_tx.send(answer).is_err() {
                        break;
                    }
                }
            })
            .is_ok();
        Self {
            // Without a worker the receiver is gone and every request is refused as stopped.
            requests: spawned.then_some(request_tx),
            answers: answer_rx,
            next_id: 1,
            in_flight: None,
        }
    }
}

impl TransitionJobs for ThreadedTransitions {
    fn request(&mut self, request: TransitionRequest) -> Result<u64, Refused> {
        if self.in_flight.is_some() {
            return Err(Refused::Busy);
        }
        let id = self.next_id;
        let sender = self.requests.as_ref().ok_or(Refused::Stopped)?;
        sender
            .try_send((id, request))
            .map_err(|_| Refused::Stopped)?;
        self.next_id += 1;
        self.in_flight = Some(id);
        Ok(id)
    }

    fn poll(&mut self, _now: Duration) -> Option<TransitionAnswer> {
        match self.answers.try_recv() {
            Ok(answer) => {
                self.in_flight = None;
                Some(answer)
            }
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                self.in_flight = None;
                None
            }
        }
    }

    fn busy(&self) -> bool {
        self.in_flight.is_some()
    }
}

/// Transitions in virtual time: computed at once, released after `latency` of virtual time.
pub struct VirtualTransitions {
    proposer: Box<dyn GoalProposer>,
    /// Simulated latency of one transition. Our assumption, 2 s, is not a measurement of any
    /// particular model: time `goalfilter propose --proposer llm` against your server and set it.
    pub latency: Duration,
    next_id: u64,
    pending: Option<(Duration, TransitionAnswer)>,
}

impl std::fmt::Debug for VirtualTransitions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VirtualTransitions")
            .field("proposer", &self.proposer.name())
            .field("latency", &self.latency)
            .field("next_id", &self.next_id)
            .finish_non_exhaustive()
    }
}

impl VirtualTransitions {
    /// Transitions of `proposer`, each released `latency` after it was requested.
    pub fn new(proposer: Box<dyn GoalProposer>, latency: Duration) -> Self {
        Self {
            proposer,
            latency,
            next_id: 1,
            pending: None,
        }
    }
}

impl TransitionJobs for VirtualTransitions {
    fn request(&mut self, request: TransitionRequest) -> Result<u64, Refused> {
        if self.pending.is_some() {
            return Err(Refused::Busy);
        }
        let id = self.next_id;
        self.next_id += 1;
        let outcome = run(self.proposer.as_mut(), &request);
        let answer = TransitionAnswer {
            id,
            outcome,
            latency: self.latency,
            calls: self.proposer.calls(),
        };
        self.pending = Some((request.now + self.latency, answer));
        Ok(id)
    }

    fn poll(&mut self, now: Duration) -> Option<TransitionAnswer> {
        match &self.pending {
            Some((ready_at, _)) if now >= *ready_at => self.pending.take().map(|(_, a)| a),
            _ => None,
        }
    }

    fn busy(&self) -> bool {
        self.pending.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BuiltinProposer;
    use goalfilter_core::facts::{Affordances, JointKind, ObjectFacts, ObjectKind};
    use goalfilter_core::{Goal, ObjectId};

    fn request(now: Duration) -> TransitionRequest {
        TransitionRequest {
            description: "There is an oven.".to_owned(),
            facts: SceneFacts {
                objects: vec![ObjectFacts {
                    id: ObjectId::new("oven"),
                    label: "oven".to_owned(),
                    aliases: vec![],
                    kind: ObjectKind::Articulated,
                    affordances: Affordances {
                        container: true,
                        ..Affordances::default()
                    },
                    joint: Some((JointKind::Revolute, 0.0)),
                    relation: None,
                }],
                held: None,
            },
            history: History::default(),
            current: Belief::default(),
            none_aligned: false,
            now,
            seed: 4,
            coverage: CoverageConfig::default(),
        }
    }

    #[test]
    fn a_virtual_answer_arrives_after_its_latency_and_one_job_runs_at_a_time() {
        let mut jobs =
            VirtualTransitions::new(Box::new(BuiltinProposer::default()), Duration::from_secs(2));
        let t0 = Duration::from_secs(10);
        assert_eq!(jobs.request(request(t0)), Ok(1));
        assert_eq!(jobs.request(request(t0)), Err(Refused::Busy));
        assert!(jobs.poll(t0 + Duration::from_millis(1999)).is_none());
        let answer = jobs.poll(t0 + Duration::from_secs(2)).expect("ready");
        assert_eq!((answer.id, answer.latency), (1, Duration::from_secs(2)));
        assert!(
            answer
                .outcome
                .set
                .prior
                .position(&Goal::new("open", "oven"))
                .is_some()
        );
        assert!(!jobs.busy());
        assert_eq!(jobs.request(request(t0)), Ok(2));
    }

    #[test]
    fn a_threaded_job_answers_without_blocking_the_caller() {
        let mut jobs = ThreadedTransitions::new(Box::new(BuiltinProposer::default()));
        let id = jobs.request(request(Duration::ZERO)).unwrap();
        assert!(jobs.busy());
        assert_eq!(jobs.request(request(Duration::ZERO)), Err(Refused::Busy));
        let start = Instant::now();
        let answer = loop {
            if let Some(a) = jobs.poll(Duration::ZERO) {
                break a;
            }
            assert!(start.elapsed() < Duration::from_secs(5), "no answer");
            std::thread::sleep(Duration::from_millis(1));
        };
        assert_eq!(answer.id, id);
        assert!(!jobs.busy());
        assert!(answer.outcome.error.is_none());
    }
}
