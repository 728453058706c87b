//! One shared-autonomy session in a workcell (the simulator's, by default): the controller (core), transition jobs, skill
//! jobs (plans and learning), the history, the episode buffer and the safety layer, stepped with
//! the time as an argument. The step itself runs no skill and writes nothing: it asks, and takes
//! the answers when they come.

use std::time::Duration;

use goalfilter_core::judge::{GoalJudge, Truth};
use goalfilter_core::{
    Controller, Goal, History, HumanInput, MergePolicy, PerceivedState, Robot, RobotCommand,
    StopReason, Twist,
};
use goalfilter_llm::{TransitionJobs, TransitionRequest};
use goalfilter_sim::{World, describe_of, facts_of};
use goalfilter_skills::SkillScene;

use crate::error::SessionError;
use crate::safety::{Freshness, SafeRobot};
use crate::skill_jobs::{PlanRequest, SkillAnswer, SkillJobs};
use crate::workcell::Workcell;

mod anticipate;
mod config;
mod episode;
mod truth;
mod watch;

pub use config::{GoalSource, SessionConfig, Turns};
use episode::Episode;

/// What one step did.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// The command sent to the robot (after blending and safety).
    pub sent: RobotCommand,
    /// The blending coefficient.
    pub alpha: f64,
    /// The MAP goal and its weight.
    pub map: Option<(Goal, f64)>,
    /// Goals in the set.
    pub goal_set_size: usize,
    /// A transition is in flight.
    pub inferring: bool,
    /// The human's input this step was not idle.
    pub human_active: bool,
    /// The human's input this step (the newest sample; zero before the first).
    pub human: Twist,
    /// Goals completed this step.
    pub completed: Vec<Goal>,
    /// With [`SessionConfig::announce`]: the goal the arm would carry on toward alone if the
    /// human let go now.
    pub offer: Option<Goal>,
}

/// Counts over a session.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SessionStats {
    /// Steps taken.
    pub steps: u64,
    /// Steps with non-idle human input.
    pub control_steps: u64,
    /// Steps with assistance blended in.
    pub assisted_steps: u64,
    /// Steps with a transition in flight.
    pub inferring_steps: u64,
    /// Transitions requested and answered.
    pub transitions: (u64, u64),
    /// Goals completed, with when.
    pub completed: Vec<(Goal, Duration)>,
    /// Goals rejected.
    pub rejected: u64,
    /// Plans the human corrected (worked against while their goal was confident).
    pub corrections: u64,
    /// Skill versions learnt, and writer refusals.
    pub learnt: (u64, u64),
    /// Skills that failed while planning (the goal then got the straight line).
    pub skill_failures: u64,
    /// The first skill failure's message (skill, version, goal and why).
    pub first_skill_failure: Option<String>,
    /// Transitions answered with a backend failure (the goal set stayed as it was, or took
    /// what came before the failure).
    pub transitions_failed: u64,
    /// The first failed transition's message.
    pub first_transition_failure: Option<String>,
    /// The answered transitions' latencies added up (wall time for threaded jobs, the
    /// simulated latency in virtual time).
    pub transition_latency_total: Duration,
    /// Skill jobs the worker's queue had no room for.
    pub skill_jobs_refused: u64,
    /// Times the scene's discrete state changed (each asked for a new goal set).
    pub scene_changes: u64,
    /// Transitions asked ahead for a goal's aftermath, and those whose goal set went in when
    /// the goal was done.
    pub anticipations: (u64, u64),
    /// How the last answered transition went.
    pub last_transition: TransitionStats,
    /// Commands the workcell could not deliver (a link that is down), and why the first failed.
    pub command_failures: u64,
    /// Why the first undelivered command failed.
    pub first_command_failure: Option<String>,
}

/// How one answered transition reached its goal set: the paper's parallel samples and
/// Good–Turing stop, in numbers (and as the dashboard's JSON).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct TransitionStats {
    /// Wall time (threaded jobs) or the simulated latency (virtual).
    #[serde(rename = "latency_s", with = "goalfilter_core::serde_secs")]
    pub latency: Duration,
    /// Batches of samples asked of the backend.
    pub batches: usize,
    /// Proposals that counted (n of the coverage estimate).
    pub counted: usize,
    /// Proposals refused (unparseable, or naming no object of the scene).
    pub refused: usize,
    /// Semantic bins, those seen once included.
    pub bins: usize,
    /// Goals kept: bins seen more than once.
    pub goals: usize,
    /// Good–Turing coverage `1 − f₁/n` when processing stopped.
    pub coverage: f64,
    /// Why processing stopped (`None`, sent as `null`, when the backend failed first).
    pub stop: Option<StopReason>,
}

impl TransitionStats {
    /// The figures of `answer`.
    fn of(answer: &goalfilter_llm::TransitionAnswer) -> Self {
        let o = &answer.outcome;
        Self {
            latency: answer.latency,
            batches: o.batches,
            counted: o.set.counted,
            refused: o.set.refusals.len(),
            bins: o.set.bins.len(),
            goals: o.set.prior.len(),
            coverage: o.set.coverage,
            stop: o.error.is_none().then_some(o.set.stop),
        }
    }
}

/// What the session has noted about one goal of the current set.
#[derive(Debug, Clone, Copy, Default)]
struct GoalMarks {
    /// Held when the set arrived, or completed since.
    done: bool,
    /// Its weight has been above the confident weight.
    confident: bool,
    /// Rejected already.
    rejected: bool,
}

/// A session acting in the workcell `W` (by default the simulator's world).
pub struct Session<W: Workcell = World> {
    /// Its settings.
    pub cfg: SessionConfig,
    robot: SafeRobot<W>,
    controller: Controller,
    transitions: Box<dyn TransitionJobs>,
    anticipation: Option<anticipate::Anticipation>,
    /// Judges goals on what is perceived, as a real robot's session would.
    judge: GoalJudge,
    /// The goal the person was last said to pursue ([`Session::tell`]), and since when.
    told_since: Option<(goalfilter_core::Goal, Duration)>,
    skills: Box<dyn SkillJobs>,
    history: History,
    perceived: PerceivedState,
    episode: Option<Episode>,
    /// Per goal of the current set, in its order.
    marks: Vec<GoalMarks>,
    /// The scene's discrete state when it was last looked at, and when.
    scene_signature: (String, Option<Duration>),
    /// The scene's discrete state when the controller was last told which goals are possible.
    possible_signature: String,
    /// Goals rejected, or whose plan the human corrected, since the last completion.
    corrected_in_episode: Vec<Goal>,
    last_step: Option<Duration>,
    last_input: Option<HumanInput>,
    last_request: Option<Duration>,
    /// The last step blended assistance in.
    assisting: bool,
    trigger: bool,
    none_aligned_since: Option<Duration>,
    none_aligned_reported: bool,
    against_since: Option<Duration>,
    /// The scene's facts when the session started, for what never changes in them (kinds and
    /// affordances), with what is held as of the last scene check: which wordings name one goal
    /// ([`Session::predicts`]; `wipe(s)` with a wiper in hand is wiping with it).
    kinds: goalfilter_core::facts::SceneFacts,
    /// Counts so far.
    pub stats: SessionStats,
}

impl<W: Workcell> std::fmt::Debug for Session<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("goals", &self.controller.belief().goals())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl<W: Workcell> Session<W> {
    /// A session acting in `world` (its scene's workspace becomes the safety layer's).
    ///
    /// # Errors
    /// [`SessionError::Config`] for a core configuration out of range.
    pub fn new(
        world: W,
        mut cfg: SessionConfig,
        transitions: Box<dyn TransitionJobs>,
        skills: Box<dyn SkillJobs>,
    ) -> Result<Self, SessionError> {
        let controller =
            Controller::new(cfg.core.clone()).map_err(|e| SessionError::Config(e.to_string()))?;
        cfg.safety.validate()?;
        cfg.safety.workspace_min_m = world.scene().workspace.min_m;
        cfg.safety.workspace_max_m = world.scene().workspace.max_m;
        let mut judge = GoalJudge::new(world.judge_config());
        let mut perceived = PerceivedState::default();
        world.perceive(Duration::ZERO, &mut perceived);
        judge.observe(&perceived, Duration::ZERO);
        let kinds = facts_of(world.scene(), &perceived, |i| judge.support(i));
        let robot = SafeRobot::new(world, cfg.safety);
        Ok(Self {
            cfg,
            robot,
            controller,
            transitions,
            anticipation: None,
            judge,
            told_since: None,
            skills,
            history: History::default(),
            perceived,
            episode: None,
            marks: Vec::new(),
            scene_signature: (String::new(), None),
            possible_signature: String::new(),
            corrected_in_episode: Vec::new(),
            last_step: None,
            last_input: None,
            last_request: None,
            assisting: false,
            trigger: true,
            none_aligned_since: None,
            none_aligned_reported: false,
            against_since: None,
            kinds,
            stats: SessionStats::default(),
        })
    }

    /// The session with a second lane of transitions for asking ahead
    /// ([`SessionConfig::anticipate`]).
    #[must_use]
    pub fn with_anticipation(mut self, jobs: Box<dyn TransitionJobs>) -> Self {
        self.anticipation = Some(anticipate::Anticipation::new(jobs));
        self
    }

    /// Whether the person may start: the session needs no goal set from the transition model
    /// (teleop, a told or fixed set), or its first transition has been answered (with a set or
    /// an error), or it does not wait for one ([`SessionConfig::first_set_wait`] 0).
    pub fn ready(&self) -> bool {
        self.cfg.first_set_wait.is_zero()
            || !self.cfg.transitions
            || self.cfg.goals != GoalSource::Proposed
            || self.stats.transitions.1 > 0
    }

    /// The MAP goal's plan from the waypoint it heads for on, each waypoint at its point
    /// nearest the hand, in the world frame, into `out` (cleared first; empty without a MAP
    /// goal with a plan).
    pub fn map_plan_m(&self, out: &mut Vec<nalgebra::Vector3<f64>>) {
        out.clear();
        let map = self.controller.map().map(|(i, _)| i);
        let Some(tracker) = map.and_then(|i| self.controller.tracker(i)) else {
            return;
        };
        let Some(plan) = tracker.plan() else {
            return;
        };
        let seen = &self.perceived;
        let ee_m = seen.robot.world_from_ee.position_m;
        out.extend(
            plan.waypoints()
                .iter()
                .skip(tracker.current_waypoint())
                .filter_map(|w| {
                    let world_from_frame = match &w.frame {
                        goalfilter_core::Frame::World => goalfilter_core::Pose::IDENTITY,
                        goalfilter_core::Frame::Object(id) => {
                            seen.objects.iter().find(|o| &o.id == id)?.world_from_object
                        }
                    };
                    Some(w.nearest_m(&world_from_frame, &ee_m))
                }),
        );
    }

    /// What it perceived at its last step: the workcell as the session sees it, each part with
    /// when it was seen.
    pub fn perceived(&self) -> &PerceivedState {
        &self.perceived
    }

    /// The workcell it acts in.
    pub fn workcell(&self) -> &W {
        &self.robot.inner
    }

    /// The workcell it acts in, to change it from outside the session (tests, a harness that
    /// moves what the robot does not). The safety layer stays between the session's commands
    /// and it.
    pub fn workcell_mut(&mut self) -> &mut W {
        &mut self.robot.inner
    }

    /// What the transition model may know of the scene, from what is perceived: the scene's
    /// model, the perceived state and what the judge has seen each object put down on or in.
    fn scene_facts(&self) -> goalfilter_core::facts::SceneFacts {
        facts_of(self.robot.inner.scene(), &self.perceived, |i| {
            self.judge.support(i)
        })
    }

    /// The scene's description for the transition model, from what is perceived.
    fn description(&self) -> String {
        let cfg = self.judge.config();
        describe_of(
            self.robot.inner.scene(),
            &self.perceived,
            |i| self.judge.support(i),
            (cfg.open_fraction, cfg.closed_fraction),
        )
    }

    /// The controller (belief, trackers).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The history the transition model sees.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Takes the skill answers that have arrived (the step does this too) and says how many
    /// jobs are still out: at the end of a run, to wait for the last lesson.
    ///
    /// # Errors
    /// [`SessionError::Skills`] when the library failed.
    pub fn settle(&mut self) -> Result<usize, SessionError> {
        let now = self.last_step.unwrap_or_default();
        self.skills_step(now)?;
        Ok(self.skills.pending())
    }

    fn at_unix_ms(&self, now: Duration) -> i64 {
        self.cfg.epoch_unix_ms + i64::try_from(now.as_millis()).unwrap_or(i64::MAX)
    }

    /// Asks for plans for every goal of the set against the world as it is.
    fn replan(&mut self, now: Duration) {
        let request = PlanRequest {
            goals: self.controller.belief().goals().to_vec(),
            scene: SkillScene::from_perceived(&self.perceived),
            at_unix_ms: self.at_unix_ms(now),
        };
        if self.skills.plan(request).is_err() {
            self.stats.skill_jobs_refused += 1;
        }
    }

    /// Takes every skill answer that has arrived.
    fn skills_step(&mut self, now: Duration) -> Result<(), SessionError> {
        while let Some(answer) = self.skills.poll(now) {
            match answer {
                SkillAnswer::Plans {
                    plans,
                    failures,
                    first_failure,
                } => {
                    self.stats.skill_failures += failures;
                    if self.stats.first_skill_failure.is_none() {
                        self.stats.first_skill_failure = first_failure;
                    }
                    for (goal, plan) in plans {
                        // A goal no longer in the set is refused; its plan is not needed.
                        let _ = self.controller.set_plan(&goal, plan);
                    }
                }
                SkillAnswer::Learnt { outcome, .. } => match outcome {
                    Ok(Some(_)) => self.stats.learnt.0 += 1,
                    Ok(None) => {}
                    Err(_) => self.stats.learnt.1 += 1,
                },
                SkillAnswer::LibraryFailed(e) => return Err(SessionError::Skills(e)),
            }
        }
        Ok(())
    }

    /// Installs `prior` as the goal set — the controller merges it once, by the configured
    /// policy — and asks for plans. An empty `prior` (a transition that yielded nothing) changes
    /// nothing.
    fn install(&mut self, prior: &goalfilter_core::Belief, now: Duration) {
        if prior.is_empty() {
            return;
        }
        let kept = self.kept_with(prior);
        let prior = kept.as_ref().unwrap_or(prior);
        self.controller.set_goal_set(prior);
        self.marks = self
            .controller
            .belief()
            .goals()
            .iter()
            .map(|g| GoalMarks {
                done: self.judge.evaluate(&self.perceived, g) == Truth::Holds,
                ..GoalMarks::default()
            })
            .collect();
        let facts = self.scene_facts();
        let signature = watch::signature(&facts);
        let _ = self.refresh_possible(&facts, signature);
        self.replan(now);
    }

    /// `prior` with the goals of the current set it lacks that are to stay
    /// ([`SessionConfig::keep_weight`]), at prior weight 0 (the merge gives them their carried
    /// share); `None` when there are none.
    fn kept_with(&self, prior: &goalfilter_core::Belief) -> Option<goalfilter_core::Belief> {
        if !matches!(self.cfg.core.merge, MergePolicy::CarryOver { .. }) {
            return None;
        }
        let c = &self.controller;
        let kept: Vec<(Goal, f64)> = (c.belief().iter().enumerate())
            .filter(|&(i, (goal, w))| {
                w > self.cfg.keep_weight
                    && prior.position(goal).is_none()
                    && c.possible().get(i).copied().unwrap_or(true)
                    && self.marks.get(i).is_none_or(|m| !m.rejected && !m.done)
            })
            .map(|(_, (goal, _))| (goal.clone(), 0.0))
            .collect();
        if kept.is_empty() {
            return None;
        }
        let goals = prior.iter().map(|(g, w)| (g.clone(), w)).chain(kept);
        goalfilter_core::Belief::from_weights(goals)
            .ok()
            .map(|b| b.with_outside(prior.outside()))
    }

    /// Tells the controller which goals can still be pursued: those `facts` (the scene now,
    /// whose discrete state is `signature`) allow
    /// ([`SceneFacts::feasible`](goalfilter_core::facts::SceneFacts::feasible)), less those done
    /// that are [over](goalfilter_core::facts::SceneFacts::over_when_done) (a pick whose
    /// object is lifted: the person has moved on).
    ///
    /// First, under proposed goals, each goal takes the one form the scene now gives it
    /// ([`SceneFacts::canonical`]: `wipe(s)` proposed for an empty hand is `wipe(w, s)` once
    /// the wiper `w` is in hand), so two wordings of one goal do not split its weight; returns
    /// whether any goal was renamed (its plan is then to be asked for again).
    fn refresh_possible(
        &mut self,
        facts: &goalfilter_core::facts::SceneFacts,
        signature: String,
    ) -> bool {
        use goalfilter_core::facts::SceneFacts;
        // A set told or fixed is not made of proposals in their one form: left as it is.
        let renamed = (self.cfg.goals == GoalSource::Proposed)
            .then(|| self.controller.rename_goals(|g| facts.canonical(g)))
            .flatten();
        if let Some(from) = &renamed {
            self.marks = from
                .iter()
                .map(|&i| self.marks.get(i).copied().unwrap_or_default())
                .collect();
        }
        let over: Vec<goalfilter_core::Goal> = (self.controller.belief().goals().iter())
            .zip(&self.marks)
            .filter(|(g, m)| m.done && SceneFacts::over_when_done(g))
            .map(|(g, _)| g.clone())
            .collect();
        self.controller
            .set_possible(|g| facts.feasible(g) && !over.contains(g));
        self.possible_signature = signature;
        self.kinds.held.clone_from(&facts.held);
        renamed.is_some()
    }

    fn transitions_step(&mut self, now: Duration) {
        if let GoalSource::Fixed(set) = &self.cfg.goals {
            if self.controller.belief().is_empty() {
                let set = set.clone();
                self.install(&set, now);
            }
            return;
        }
        if !self.cfg.transitions || self.cfg.goals == GoalSource::Told {
            return;
        }
        if let Some(answer) = self.transitions.poll(now) {
            self.stats.transitions.1 += 1;
            self.stats.last_transition = TransitionStats::of(&answer);
            self.stats.transition_latency_total += answer.latency;
            if let Some(e) = &answer.outcome.error {
                self.stats.transitions_failed += 1;
                if self.stats.first_transition_failure.is_none() {
                    self.stats.first_transition_failure = Some(e.to_string());
                }
            }
            let set = &answer.outcome.set;
            // What the proposals have not covered is a goal outside the set (with
            // `open_world`; the controller closes it otherwise).
            let prior = set.prior.clone().with_outside(1.0 - set.coverage);
            self.install(&prior, now);
            if let Some(a) = self.anticipation.as_mut() {
                a.superseded();
            }
        }
        if self.cfg.anticipate && self.cfg.repropose && self.cfg.goals == GoalSource::Proposed {
            self.anticipation_step(now);
        }
        let periodic = self.cfg.turns == Turns::Together || !self.assisting;
        let due = periodic
            && self
                .last_request
                .is_none_or(|t| now.saturating_sub(t) >= self.cfg.transition_period);
        let again = self.cfg.repropose || self.last_request.is_none();
        if again && (self.trigger || due) && !self.transitions.busy() {
            let facts = self.scene_facts();
            let signature = watch::signature(&facts);
            let request = TransitionRequest {
                description: self.description(),
                facts,
                history: self.history.clone(),
                current: self.controller.belief().clone(),
                none_aligned: self.none_aligned_reported,
                now,
                seed: self.cfg.seed ^ self.stats.transitions.0,
                coverage: self.cfg.core.coverage.clone(),
            };
            if self.transitions.request(request).is_ok() {
                self.stats.transitions.0 += 1;
                self.last_request = Some(now);
                self.trigger = false;
                self.none_aligned_reported = false;
                // The model has seen the scene as it is now: a change is counted from here.
                self.scene_signature = (signature, Some(now));
            }
        }
    }

    /// Stops the arm with exactly zero twist (the run is over, or was interrupted); a stop the
    /// workcell could not deliver is counted as a failed command.
    pub fn halt(&mut self) {
        if let Err(e) = self.robot.halt() {
            self.command_failed(&e);
        }
    }

    /// Counts a command the workcell could not deliver, keeping the first reason.
    fn command_failed(&mut self, e: &goalfilter_core::Error) {
        self.stats.command_failures += 1;
        if self.stats.first_command_failure.is_none() {
            self.stats.first_command_failure = Some(e.to_string());
        }
    }

    /// One step at time `now` with the human's newest sample, if one arrived.
    ///
    /// # Errors
    /// [`SessionError::Skills`] when the skill library itself fails (a failing skill is not an
    /// error: its goal gets the straight-line fallback).
    pub fn step(
        &mut self,
        now: Duration,
        input: Option<HumanInput>,
    ) -> Result<StepReport, SessionError> {
        let dt = self
            .last_step
            .map_or(Duration::ZERO, |t| now.saturating_sub(t));
        self.last_step = Some(now);
        self.transitions_step(now);
        self.skills_step(now)?;
        if let Some(i) = input {
            self.last_input = Some(i);
        }
        let mut human = self.last_input.unwrap_or(HumanInput {
            t: now,
            twist: Twist::ZERO,
            gripper: self.perceived.robot.gripper,
        });
        // A device that has gone quiet is a human who is not driving: past the safety layer's
        // stop age the held sample is idle for the filter and for control time (the stamp
        // stays, so the safety layer still sees how old the input is and stops the arm).
        let fresh = now.saturating_sub(human.t) <= self.cfg.safety.input_stop_after;
        if !fresh {
            human.twist = Twist::ZERO;
        }
        self.controller
            .suspend_assistance(self.cfg.turns == Turns::OneAtATime && self.transitions.busy());
        let command = self.controller.tick(&human, &self.perceived);
        self.assisting = command.alpha > 0.0;
        self.robot.freshness = Freshness {
            input_age: now.saturating_sub(human.t),
            // As old as the workcell says its measurement of the robot is.
            state_age: now.saturating_sub(self.perceived.robot_seen_at),
        };
        let sent = self.robot.command(
            &RobotCommand {
                twist: command.twist,
                gripper: command.gripper,
            },
            dt,
        );
        if let Err(e) = sent {
            self.command_failed(&e);
        }
        // What the next step's tick reads, and what goals are judged on from here: the
        // workcell as it is `dt` on.
        self.robot.inner.perceive(now + dt, &mut self.perceived);
        self.judge.observe(&self.perceived, dt);
        let active = !self.cfg.core.observation.is_idle(&human.twist);
        self.record(now, &human);
        self.watch_alignment(now, command.alignment, active);
        let map = self.controller.map().and_then(|(i, w)| {
            self.controller
                .belief()
                .goals()
                .get(i.0)
                .map(|g| (g.clone(), w))
        });
        self.watch_override(now, map.as_ref(), active);
        self.watch_collapse(now, active);
        self.watch_scene(now);
        let completed = self.completions(now);
        let s = &mut self.stats;
        s.steps += 1;
        s.control_steps += u64::from(active);
        s.assisted_steps += u64::from(command.alpha > 0.0);
        s.inferring_steps += u64::from(self.transitions.busy());
        Ok(StepReport {
            sent: self.robot.sent,
            alpha: command.alpha,
            map,
            goal_set_size: self.controller.belief().len(),
            inferring: self.transitions.busy(),
            human_active: active,
            human: human.twist,
            completed,
            offer: self
                .cfg
                .announce
                .then(|| self.controller.carries_on())
                .flatten()
                .and_then(|k| self.controller.belief().goals().get(k.0).cloned()),
        })
    }
}

impl Session<World> {
    /// The simulator's world it acts in.
    pub fn world(&self) -> &World {
        &self.robot.inner
    }
}
