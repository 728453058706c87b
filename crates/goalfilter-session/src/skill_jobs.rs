//! Skills as jobs: plans for a goal set and learning from a finished episode, requested by the
//! session's step and answered later, so a Luau run or a write to the library never holds up a tick.
//!
//! [`SkillWork`] is the work itself (the planner with its library, and the writer).
//! [`ThreadedSkills`] does it on a worker thread of its own (real time): requests and answers
//! travel over bounded channels, a request that finds the queue full is refused and the session
//! carries on (straight-line assistance, or one lesson not learnt). [`InlineSkills`] (virtual
//! time, tests) does it at once and hands the answer to the next poll, so virtual runs stay
//! deterministic.

use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, TrySendError, sync_channel};
use std::time::Duration;

use goalfilter_core::compress::CompressionConfig;
use goalfilter_core::{Goal, Plan, Pose};
use goalfilter_skills::{
    EpisodeSample, Match, PlanOutcome, Provenance, Recorder, SkillError, SkillPlanner, SkillScene,
    SkillWriter, WriteRequest, object_kinds,
};

use crate::error::SessionError;

/// Plans wanted for `goals` against `scene`.
#[derive(Debug, Clone)]
pub struct PlanRequest {
    /// The goals (the set as it was when asked).
    pub goals: Vec<Goal>,
    /// The scene the skills read.
    pub scene: SkillScene,
    /// Wall-clock time for the run records, ms since the Unix epoch.
    pub at_unix_ms: i64,
}

/// A finished goal episode to learn from.
#[derive(Debug, Clone)]
pub struct LearnRequest {
    /// The goal the episode achieved.
    pub goal: Goal,
    /// What the recorder saw, every step.
    pub samples: Vec<EpisodeSample>,
    /// Every object's pose per sample, `poses[i * objects + k]`.
    pub poses: Vec<Pose>,
    /// Objects per sample in `poses`.
    pub objects: usize,
    /// Index of the goal's anchor object (the target of a two-place goal).
    pub anchor: usize,
    /// The scene when the episode began.
    pub start: SkillScene,
    /// The human rejected the goal's assistance during the episode: refine even when the
    /// library has a skill.
    pub corrected: bool,
    /// How to compress the episode.
    pub compression: CompressionConfig,
    /// Wall-clock time for the new version, ms since the Unix epoch.
    pub at_unix_ms: i64,
}

/// What came back.
#[derive(Debug)]
pub enum SkillAnswer {
    /// Plans, one per goal asked for (`None`: no skill, or it failed), and how many skills
    /// failed while planning.
    Plans {
        /// Goal and plan.
        plans: Vec<(Goal, Option<Plan>)>,
        /// Skills that failed (recorded against their versions).
        failures: u64,
        /// The first of those failures: skill, version, goal and why.
        first_failure: Option<String>,
    },
    /// An episode was learnt from (`Ok(Some(version))`), skipped because the library has a
    /// skill the human did not correct (`Ok(None)`), or refused (`Err`: too short, or the
    /// writer's script did not pass the dry run).
    Learnt {
        /// The goal.
        goal: Goal,
        /// What happened.
        outcome: Result<Option<u32>, String>,
    },
    /// The library itself failed (the disk, not a skill).
    LibraryFailed(SkillError),
}

/// The planner and the writer: what a skill job runs.
pub struct SkillWork {
    /// Retrieves and runs skills.
    pub planner: SkillPlanner,
    /// Writes skills from demonstrations.
    pub writer: Box<dyn SkillWriter>,
}

impl std::fmt::Debug for SkillWork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SkillWork")
            .field("planner", &self.planner)
            .finish_non_exhaustive()
    }
}

impl SkillWork {
    /// Plans every goal of the request.
    pub fn plan(&mut self, request: &PlanRequest) -> SkillAnswer {
        let mut plans = Vec::with_capacity(request.goals.len());
        let mut failures = 0;
        let mut first_failure = None;
        for goal in &request.goals {
            match self.planner.plan(goal, &request.scene, request.at_unix_ms) {
                Ok(PlanOutcome::Planned { plan, .. }) => plans.push((goal.clone(), Some(plan))),
                Ok(PlanOutcome::NoSkill | PlanOutcome::Declined { .. }) => {
                    plans.push((goal.clone(), None));
                }
                Ok(PlanOutcome::Failed {
                    label,
                    version,
                    error,
                }) => {
                    failures += 1;
                    first_failure
                        .get_or_insert_with(|| format!("{label} v{version} for {goal}: {error}"));
                    plans.push((goal.clone(), None));
                }
                Err(e) => return SkillAnswer::LibraryFailed(e),
            }
        }
        SkillAnswer::Plans {
            plans,
            failures,
            first_failure,
        }
    }

    /// Learns from an episode when the library had no skill for its goal, or only one learnt
    /// from another goal's demonstration (found by action and object kind), or the human
    /// corrected the one it had. A skill demonstrated on other objects fits this goal by
    /// chance: `place(cup, hook)`'s waypoints, in the hook's frame, sent a block being stacked
    /// to the middle of the block below, and the block's own demonstration was never learnt.
    /// The goal then gets its own skill written from its demonstration, as the paper writes a
    /// skill for a goal the library has none for; a generic skill (a starter or a language
    /// model's, written for the kind) is kept as it is.
    pub fn learn(&mut self, request: &LearnRequest) -> SkillAnswer {
        let goal = request.goal.clone();
        let mut by_kind = match request.start.object(&goal.object).map(object_kinds) {
            Some(kinds) => match self.planner.library.retrieve(&goal, &kinds) {
                Ok(found) => found,
                Err(e) => return SkillAnswer::LibraryFailed(e),
            },
            None => None,
        };
        let borrowed = by_kind.as_ref().is_some_and(|r| {
            r.matched == Match::Kind
                && matches!(
                    r.version.provenance,
                    Provenance::Demonstration | Provenance::Refined
                )
        });
        if borrowed {
            by_kind = None;
        } else if by_kind.is_some() && !request.corrected {
            return SkillAnswer::Learnt {
                goal,
                outcome: Ok(None),
            };
        }
        let n = request.objects.max(1);
        let mut recorder = Recorder::new(goal.clone(), request.samples.len());
        recorder.extend(request.samples.iter().enumerate().map(|(i, s)| {
            EpisodeSample {
                world_from_anchor: request
                    .poses
                    .get(i * n + request.anchor)
                    .copied()
                    .unwrap_or(s.world_from_anchor),
                ..*s
            }
        }));
        let demonstration = match recorder.finish(&request.compression) {
            Ok(d) => d,
            Err(e) => {
                return SkillAnswer::Learnt {
                    goal,
                    outcome: Err(e.to_string()),
                };
            }
        };
        let write = WriteRequest {
            goal: &goal,
            demonstration: &demonstration,
            previous: by_kind.as_ref().map(|r| goalfilter_skills::Previous {
                label: &r.key.label,
                version: r.version.version,
                source: &r.version.source,
            }),
            scene: &request.start,
        };
        let outcome = self
            .planner
            .learn(self.writer.as_mut(), &write, request.at_unix_ms)
            .map(Some)
            .map_err(|e| e.to_string());
        SkillAnswer::Learnt { goal, outcome }
    }

    fn run(&mut self, job: &Job) -> SkillAnswer {
        match job {
            Job::Plan(r) => self.plan(r),
            Job::Learn(r) => self.learn(r),
        }
    }
}

/// A job for the skill worker.
#[derive(Debug)]
enum Job {
    Plan(PlanRequest),
    Learn(Box<LearnRequest>),
}

/// Why a skill job was not taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkillRefused {
    /// The queue is full.
    Busy,
    /// The worker is gone.
    Stopped,
}

/// Where skill jobs run.
pub trait SkillJobs {
    /// Asks for plans.
    ///
    /// # Errors
    /// [`SkillRefused`] when the job cannot be queued; the session keeps going without it.
    fn plan(&mut self, request: PlanRequest) -> Result<(), SkillRefused>;

    /// Asks for an episode to be learnt from.
    ///
    /// # Errors
    /// As [`Self::plan`].
    fn learn(&mut self, request: LearnRequest) -> Result<(), SkillRefused>;

    /// The next answer finished by session time `now`, if any. Never blocks.
    fn poll(&mut self, now: Duration) -> Option<SkillAnswer>;

    /// Jobs asked for and not yet answered.
    fn pending(&self) -> usize;
}

/// Skill jobs done at once, answered at the next poll (virtual time, tests).
#[derive(Debug)]
pub struct InlineSkills {
    /// The work (public so tests can look into the library).
    pub work: SkillWork,
    answers: VecDeque<SkillAnswer>,
}

impl InlineSkills {
    /// Jobs done by `work`.
    pub fn new(work: SkillWork) -> Self {
        Self {
            work,
            answers: VecDeque::new(),
        }
    }
}

impl SkillJobs for InlineSkills {
    fn plan(&mut self, request: PlanRequest) -> Result<(), SkillRefused> {
        let answer = self.work.plan(&request);
        self.answers.push_back(answer);
        Ok(())
    }

    fn learn(&mut self, request: LearnRequest) -> Result<(), SkillRefused> {
        let answer = self.work.learn(&request);
        self.answers.push_back(answer);
        Ok(())
    }

    fn poll(&mut self, _now: Duration) -> Option<SkillAnswer> {
        self.answers.pop_front()
    }

    fn pending(&self) -> usize {
        self.answers.len()
    }
}

/// How many jobs may wait for the worker, and answers for the session.
const QUEUE: usize = 8;

/// Skill jobs on a worker thread (real time).
#[derive(Debug)]
pub struct ThreadedSkills {
    jobs: Option<SyncSender<Job>>,
    answers: Receiver<SkillAnswer>,
    pending: usize,
}

impl ThreadedSkills {
    /// Starts the worker; it builds its work with `make` on its own thread (the sandbox is
    /// created where it runs).
    ///
    /// # Errors
    /// [`SessionError::Config`] when the thread cannot be started or `make` fails.
    pub fn new(
        make: impl FnOnce() -> Result<SkillWork, SessionError> + Send + 'static,
    ) -> Result<Self, SessionError> {
        let (job_tx, job_rx) = sync_channel::<Job>(QUEUE);
        let (answer_tx, answer_rx) = sync_channel::<SkillAnswer>(QUEUE);
        let (ready_tx, ready_rx) = sync_channel::<Result<(), SessionError>>(1);
        std::thread::Builder::new()
            .name("goalfilter-skills".to_owned())
            .spawn(move || {
                let mut work = match make() {
                    Ok(w) => {
                        let _ = ready_tx.send(Ok(()));
                        w
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                while let Ok(job) = job_rx.recv() {
                    if answer_tx.send(work.run(&job)).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| SessionError::Config(format!("cannot start the skill worker: {e}")))?;
        ready_rx
            .recv()
            .map_err(|_| SessionError::Config("the skill worker died at start".to_owned()))??;
        Ok(Self {
            jobs: Some(job_tx),
            answers: answer_rx,
            pending: 0,
        })
    }

    fn send(&mut self, job: Job) -> Result<(), SkillRefused> {
        let jobs = self.jobs.as_ref().ok_or(SkillRefused::Stopped)?;
        match jobs.try_send(job) {
            Ok(()) => {
                self.pending += 1;
                Ok(())
            }
            Err(TrySendError::Full(_)) => Err(SkillRefused::Busy),
            Err(TrySendError::Disconnected(_)) => {
                self.jobs = None;
                Err(SkillRefused::Stopped)
            }
        }
    }
}

impl SkillJobs for ThreadedSkills {
    fn plan(&mut self, request: PlanRequest) -> Result<(), SkillRefused> {
        self.send(Job::Plan(request))
    }

    fn learn(&mut self, request: LearnRequest) -> Result<(), SkillRefused> {
        self.send(Job::Learn(Box::new(request)))
    }

    fn poll(&mut self, _now: Duration) -> Option<SkillAnswer> {
        match self.answers.try_recv() {
            Ok(a) => {
                self.pending = self.pending.saturating_sub(1);
                Some(a)
            }
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                self.pending = 0;
                None
            }
        }
    }

    fn pending(&self) -> usize {
        self.pending
    }
}
