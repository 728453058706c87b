//! The tick: one [`Controller`] owns the belief, one plan tracker per particle and scratch
//! buffers sized when the goal set changes, so that a tick allocates nothing.
//!
//! Each tick: smooth the human's input over the window; compute every particle's `a_R` and its
//! average (which lags as the window does); if the human is active, score each `a_R` against
//! the smoothed input (the averaged one for the belief, the one of now for the gate), update
//! the weights and decide the no-match gate; arbitrate; blend with the raw input. Bad numbers
//! never panic: they give a zero command with a [`Fault`].

use std::time::Duration;

use crate::arbitration::{Arbitration, ArbitrationInput, Blend, Commitment, blend};
use crate::belief::{Belief, ParticleIndex};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::geometry::Twist;
use crate::goal::Goal;
use crate::input::{Gripper, HumanInput, InputWindow};
use crate::lanes::{Lanes, Scoring, SteerInput};
use crate::observation::{Alignment, InputDirection};
use crate::plan::{Plan, PlanTracker};
use crate::state::PerceivedState;

/// An alignment lane's value as an `Option` (NaN: undefined).
#[inline]
fn defined(c: f64) -> Option<f64> {
    (!c.is_nan()).then_some(c)
}

/// A problem with this tick's numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The human's twist held NaN or ±∞: the command is zero and the sample was discarded.
    HumanInputNotFinite,
    /// The end-effector pose held NaN or ±∞: the command is zero.
    RobotStateNotFinite,
    /// Some object's pose held NaN or ±∞: those particles gave no assistance this tick.
    ObjectStateNotFinite,
    /// The blended command came out non-finite (e.g. overflow): the command is zero.
    CommandNotFinite,
}

/// What one tick commands, with the reasons.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The blended end-effector velocity `α·a_R + (1−α)·a_H`.
    pub twist: Twist,
    /// The human's gripper command, never blended.
    pub gripper: Gripper,
    /// The blending coefficient used.
    pub alpha: f64,
    /// The particle whose action was blended in, if any.
    pub assisted: Option<ParticleIndex>,
    /// The no-match gate's state after this tick.
    pub alignment: Alignment,
    /// True when the weights were updated this tick (the human was active).
    pub belief_updated: bool,
    /// A problem with the numbers, if there was one.
    pub fault: Option<Fault>,
}

/// The shared-autonomy controller. Time and state are arguments; it reads no clock, does no I/O
/// and owns no randomness.
#[derive(Debug, Clone)]
pub struct Controller {
    cfg: Config,
    belief: Belief,
    trackers: Vec<PlanTracker>,
    window: InputWindow,
    /// Per particle, in structure-of-arrays form: `a_R`; `a_R` averaged as the input is
    /// (`observation.average_assistance`); the cosine between the smoothed input and the
    /// averaged `a_R`, which the belief's update counts; the cosine with the `a_R` of now,
    /// which the gate and the arbitration judge.
    lanes: Lanes,
    /// Per particle: the cosine between the smoothed input and the way to its anchor (the
    /// progress likelihood's, when `progress_per_m` > 0; NaN: undefined).
    anchor_cos: Vec<f64>,
    /// Per particle, for the rest evidence: 1 when the hand rests within the rest radius of
    /// where the goal needs it ([`PlanTracker::rest_distance_m`]), else 0 (NaN when that is
    /// not known).
    rest_at: Vec<f64>,
    /// The last tick blended assistance in (the arm may be moving on its own).
    assisted_last: bool,
    /// Per particle: can it be pursued from the state now (see [`Controller::set_possible`])?
    possible: Vec<bool>,
    /// How many particles cannot.
    impossible: usize,
    alignment: Alignment,
    committed: Commitment,
    /// Assistance held back (α = 0) by the caller, e.g. while a new goal set is inferred.
    suspended: bool,
    last_input_t: Option<Duration>,
    smoothed: Twist,
    /// The MAP goal held since the last tick (`observation.map_margin`).
    map_held: Option<ParticleIndex>,
    /// For the last `dt`: the average's step and the share of goal switching (two `exp`s a
    /// tick would otherwise pay; a fixed-rate loop has one `dt`).
    per_dt: Option<(Duration, f64, f64)>,
}

impl Controller {
    /// A controller with an empty goal set.
    ///
    /// # Errors
    /// [`Error::Config`] when a field of `cfg` is out of range.
    pub fn new(cfg: Config) -> Result<Self> {
        cfg.validate()?;
        let window = InputWindow::new(
            cfg.observation.smoothing_window,
            cfg.observation.window_capacity,
        );
        Ok(Self {
            cfg,
            belief: Belief::default(),
            trackers: Vec::new(),
            window,
            lanes: Lanes::default(),
            anchor_cos: Vec::new(),
            rest_at: Vec::new(),
            assisted_last: false,
            possible: Vec::new(),
            impossible: 0,
            alignment: Alignment::Unknown,
            committed: Commitment::Free,
            suspended: false,
            last_input_t: None,
            smoothed: Twist::ZERO,
            map_held: None,
            per_dt: None,
        })
    }

    /// The configuration in force.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The current belief.
    pub fn belief(&self) -> &Belief {
        &self.belief
    }

    /// The MAP goal and its weight: the heaviest goal, or the one held since the last tick while
    /// no other's weight exceeds its by the factor `1 + observation.map_margin`. The goal the
    /// arbitration helps toward, and the one to show and to judge.
    pub fn map(&self) -> Option<(ParticleIndex, f64)> {
        self.held_map(self.belief.map())
    }

    /// `heaviest` (the belief's argmax), or the held MAP goal while it is within the margin.
    fn held_map(&self, heaviest: Option<(ParticleIndex, f64)>) -> Option<(ParticleIndex, f64)> {
        let (top, w_top) = heaviest?;
        let ratio = 1.0 + self.cfg.observation.map_margin;
        match self
            .map_held
            .and_then(|h| Some((h, self.belief.weight(h)?)))
        {
            Some((held, w_held)) if held != top && w_top <= ratio * w_held => Some((held, w_held)),
            _ => Some((top, w_top)),
        }
    }

    /// The particle whose plan the arm would follow alone were the human to let go now: the
    /// one [`Arbitration::AgreeAndCarry`] saw them follow at their last input (`None` under
    /// every other rule).
    pub fn carries_on(&self) -> Option<ParticleIndex> {
        match (&self.cfg.arbitration, self.committed) {
            (Arbitration::AgreeAndCarry { .. }, Commitment::To(k)) => Some(k),
            _ => None,
        }
    }

    /// The last tick's `a_R` of a particle.
    pub fn assistive_action(&self, i: ParticleIndex) -> Option<Twist> {
        (i.0 < self.lanes.len()).then(|| self.lanes.a_r(i.0))
    }

    /// True when a particle's last `a_R` held the hand in place: it is at a waypoint, within
    /// its position tolerance, while its orientation or gripper is still to come
    /// ([`PlanTracker::holds_position`]).
    pub fn holds_position(&self, i: ParticleIndex) -> bool {
        self.lanes.holds.get(i.0).copied().unwrap_or(false)
    }

    /// A particle's alignment at the last active tick with the `a_R` of the moment (`None`:
    /// undefined): what the gate and the arbitration judge.
    pub fn cosine(&self, i: ParticleIndex) -> Option<f64> {
        self.lanes.cos.get(i.0).copied().and_then(defined)
    }

    /// A particle's alignment at the last active tick with the averaged `a_R`
    /// (`observation.average_assistance`; the `a_R` of the moment when it is off): what the
    /// belief's update counts.
    pub fn evidence_cosine(&self, i: ParticleIndex) -> Option<f64> {
        self.lanes.evidence_cos.get(i.0).copied().and_then(defined)
    }

    /// What arbitration sees of this tick: the selected particle and its weight, its alignment
    /// with the smoothed input, and the raw input's axis share and alignment with a planned
    /// goal's action (for input along one axis). Allocates nothing.
    fn arbitration_input(
        &self,
        selected: Option<(ParticleIndex, f64)>,
        raw: &Twist,
        active: bool,
    ) -> ArbitrationInput {
        let raw_m_per_s = raw.linear_m_per_s;
        let raw_speed = raw_m_per_s.norm();
        ArbitrationInput {
            selected: selected.map(|(i, _)| i),
            selected_weight: selected.map_or(0.0, |(_, w)| w),
            selected_cos: selected.and_then(|(i, _)| self.cosine(i)),
            human_active: active,
            input_axis_share: if active && raw_speed > 0.0 {
                raw_m_per_s.amax() / raw_speed
            } else {
                0.0
            },
            selected_planned_raw_cos: selected
                .filter(|(i, _)| self.trackers.get(i.0).is_some_and(|t| t.plan().is_some()))
                .and_then(|(i, _)| {
                    let a_r = self.assistive_action(i)?.linear_m_per_s;
                    let norms = raw_speed * a_r.norm();
                    (norms > 0.0 && norms.is_finite()).then(|| raw_m_per_s.dot(&a_r) / norms)
                }),
        }
    }

    /// The smoothed human input of the last tick.
    pub fn smoothed_input(&self) -> Twist {
        self.smoothed
    }

    /// The no-match gate's state.
    pub fn alignment(&self) -> Alignment {
        self.alignment
    }

    /// The plan tracker of a particle: its plan and the waypoint it is at. The tick computes
    /// most actions without calling [`PlanTracker::assistive_action`], so ask the controller,
    /// not the tracker, whether the last action held position ([`Controller::holds_position`]).
    pub fn tracker(&self, i: ParticleIndex) -> Option<&PlanTracker> {
        self.trackers.get(i.0)
    }

    /// Installs a new goal set by the configured merge policy (an empty `prior` keeps the current
    /// set). Goals that persist keep their plan and progress; new goals start without a plan.
    /// Allocates; call it outside the real-time path's tick.
    pub fn set_goal_set(&mut self, prior: &Belief) {
        if prior.is_empty() {
            return;
        }
        let mut merged = self.cfg.merge.merge(&self.belief, prior);
        if !self.cfg.observation.open_world {
            merged = merged.with_outside(0.0);
        }
        let trackers = merged
            .goals()
            .iter()
            .map(|goal| {
                self.belief
                    .position(goal)
                    .and_then(|i| self.trackers.get(i.0).cloned())
                    .unwrap_or_default()
            })
            .collect();
        // A goal that persists keeps its averaged assistance, as it keeps its tracker.
        let mut lanes = Lanes::new(merged.len());
        for (k, goal) in merged.goals().iter().enumerate() {
            if let Some(i) = self
                .belief
                .position(goal)
                .filter(|i| i.0 < self.lanes.len())
            {
                lanes.set_mean(k, &self.lanes.mean(i.0));
            }
        }
        self.lanes = lanes;
        self.trackers = trackers;
        self.anchor_cos = vec![f64::NAN; merged.len()];
        self.rest_at = vec![f64::NAN; merged.len()];
        self.possible = vec![true; merged.len()];
        self.impossible = 0;
        // A MAP goal that persists stays held.
        self.map_held = self
            .map_held
            .and_then(|h| self.belief.goal(h))
            .and_then(|goal| merged.position(goal));
        self.belief = merged;
        self.alignment = Alignment::Unknown;
        self.committed = Commitment::Free;
    }

    /// Renames each goal to `name(goal)` — the one form the state now gives it, e.g.
    /// [`SceneFacts::canonical`](crate::facts::SceneFacts::canonical): `wipe(s)` once a wiper
    /// is in hand is `wipe(w, s)` — so that two wordings of one goal stop splitting its weight
    /// and a later goal set in that form finds it. Goals that become one add their weights and
    /// keep the tracker (plan and progress) of the first of them already in that form, else of
    /// the first. Returns, per particle of the new set, the index it had before — `None` when
    /// no goal changed (nothing else does then). Allocates; call it outside the tick.
    pub fn rename_goals(&mut self, name: impl Fn(&Goal) -> Goal) -> Option<Vec<usize>> {
        let renamed: Vec<Goal> = self.belief.goals().iter().map(name).collect();
        if renamed.iter().eq(self.belief.goals()) {
            return None;
        }
        let mut goals: Vec<(Goal, f64)> = Vec::with_capacity(renamed.len());
        // Per new particle, the old one whose tracker it keeps; per old particle, its new one.
        let mut from: Vec<usize> = Vec::with_capacity(renamed.len());
        let mut to: Vec<usize> = Vec::with_capacity(renamed.len());
        for (i, goal) in renamed.into_iter().enumerate() {
            let w = self.belief.weights()[i];
            let unchanged = self.belief.goals()[i] == goal;
            if let Some(k) = goals.iter().position(|(g, _)| *g == goal) {
                goals[k].1 += w;
                if unchanged && self.belief.goals()[from[k]] != goals[k].0 {
                    from[k] = i;
                }
                to.push(k);
            } else {
                to.push(goals.len());
                goals.push((goal, w));
                from.push(i);
            }
        }
        let outside = self.belief.outside();
        let belief = Belief::from_weights(goals).ok()?.with_outside(outside);
        self.trackers = from.iter().map(|&i| self.trackers[i].clone()).collect();
        let mut lanes = Lanes::new(belief.len());
        for (k, &i) in from.iter().enumerate() {
            lanes.set_mean(k, &self.lanes.mean(i));
        }
        self.lanes = lanes;
        self.possible = from.iter().map(|&i| self.possible[i]).collect();
        self.impossible = self.possible.iter().filter(|p| !**p).count();
        self.anchor_cos = vec![f64::NAN; belief.len()];
        self.rest_at = vec![f64::NAN; belief.len()];
        self.map_held = self.map_held.map(|h| ParticleIndex(to[h.0]));
        if let Commitment::To(p) = self.committed {
            self.committed = Commitment::To(ParticleIndex(to[p.0]));
        }
        self.belief = belief;
        Some(from)
    }

    /// Per particle: can it be pursued from the state now, as last told by
    /// [`Controller::set_possible`] (all true until then).
    pub fn possible(&self) -> &[bool] {
        &self.possible
    }

    /// Says which goals can be pursued from the state now (`possible(goal)`, e.g.
    /// [`crate::facts::SceneFacts::feasible`]); the others get no weight (the floor) until a
    /// later call allows them again, when
    /// [`ObservationConfig::feasibility`](crate::observation::ObservationConfig) is on. Call it
    /// when the goal set or the discrete state changes, outside the tick; allocates nothing.
    pub fn set_possible(&mut self, possible: impl Fn(&Goal) -> bool) {
        if !self.cfg.observation.feasibility {
            return;
        }
        for (p, goal) in self.possible.iter_mut().zip(self.belief.goals()) {
            *p = possible(goal);
        }
        self.impossible = self.possible.iter().filter(|p| !**p).count();
        let obs = &self.cfg.observation;
        self.belief.suppress(
            &self.possible,
            obs.weight_floor,
            obs.weight_cap,
            obs.open_world,
        );
    }

    /// Holds assistance back (α = 0, the human's input passes unchanged) while `suspended`;
    /// the belief keeps updating. A baseline that gives no help while it infers uses it.
    pub fn suspend_assistance(&mut self, suspended: bool) {
        self.suspended = suspended;
    }

    /// Gives a particle a plan (`None`: the straight line). Allocates nothing beyond the plan.
    ///
    /// # Errors
    /// [`Error::Invalid`] when `goal` is not in the current goal set.
    pub fn set_plan(&mut self, goal: &Goal, plan: Option<Plan>) -> Result<()> {
        let i = self.belief.position(goal).ok_or_else(|| Error::Invalid {
            what: "plan assignment",
            reason: format!("{goal} is not in the goal set"),
        })?;
        if let Some(t) = self.trackers.get_mut(i.0) {
            t.set_plan(plan);
            self.lanes.forget_aim(i.0);
        }
        Ok(())
    }

    /// The average's step ([`crate::ObservationConfig::assistance_step`]) and the share of goal
    /// switching for `dt`, computed again only when `dt` changes.
    fn per_dt(&mut self, dt: Duration) -> (f64, f64) {
        match self.per_dt {
            Some((at, step, share)) if at == dt => (step, share),
            _ => {
                let obs = &self.cfg.observation;
                let step = obs.assistance_step(dt);
                let share = -(-obs.switch_rate_per_s * dt.as_secs_f64()).exp_m1();
                self.per_dt = Some((dt, step, share));
                (step, share)
            }
        }
    }

    /// The weight update for `dt` of input: the likelihoods, the floor and the cap, then the
    /// goal-persistence step when a switching rate is set. Returns the MAP particle.
    fn update_belief(&mut self, dt: Duration) -> Option<(ParticleIndex, f64)> {
        let obs = &self.cfg.observation;
        let beta = obs.beta_per_s * dt.as_secs_f64();
        let mut map = self.belief.update(
            &self.lanes.evidence_cos,
            beta,
            obs.weight_floor,
            obs.weight_cap,
        );
        if obs.progress_per_m > 0.0 {
            // exp(k·|v|·dt·cos) toward each anchor: the distance gained, times k (the constant
            // the update adds to every exponent cancels in the normalisation).
            let per_step =
                obs.progress_per_m * self.smoothed.linear_m_per_s.norm() * dt.as_secs_f64();
            map = self
                .belief
                .update(&self.anchor_cos, per_step, obs.weight_floor, obs.weight_cap);
        }
        if obs.switch_rate_per_s > 0.0 {
            let (_, share) = self.per_dt(dt);
            map = self.belief.forget(share);
        }
        self.suppress_impossible(map)
    }

    /// Takes the goals that cannot be pursued now down to the floor (with `feasibility`) and
    /// returns the MAP particle then; `map` (the MAP particle before) when none is to be taken.
    fn suppress_impossible(
        &mut self,
        map: Option<(ParticleIndex, f64)>,
    ) -> Option<(ParticleIndex, f64)> {
        let obs = &self.cfg.observation;
        if obs.feasibility && self.impossible > 0 {
            self.belief.suppress(
                &self.possible,
                obs.weight_floor,
                obs.weight_cap,
                obs.open_world,
            )
        } else {
            map
        }
    }

    /// The rest evidence ([`ObservationConfig::rest_evidence_per_s`]): the goals that need the
    /// hand within the rest radius of where it rests gain against the others; the MAP particle
    /// afterwards. `None` when it does not apply: switched off, no goals, no goal near (a
    /// pause, which says nothing), or the arm was assisted last tick (a human who lets go to
    /// watch the arm carry on is not resting where their goal needs the hand).
    /// Allocates nothing.
    #[allow(clippy::option_option)] // Whether it applied, and the MAP particle (if any) then.
    fn rest_update(
        &mut self,
        state: &PerceivedState,
        dt: Duration,
    ) -> Option<Option<(ParticleIndex, f64)>> {
        let obs = &self.cfg.observation;
        if obs.rest_evidence_per_s <= 0.0 || self.assisted_last || self.belief.is_empty() {
            return None;
        }
        let (radius_m, per_s) = (obs.rest_radius_m, obs.rest_evidence_per_s);
        let (floor, cap) = (obs.weight_floor, obs.weight_cap);
        let ee_m = state.robot.world_from_ee.position_m;
        for ((at, tracker), goal) in self
            .rest_at
            .iter_mut()
            .zip(&mut self.trackers)
            .zip(self.belief.goals())
        {
            *at = tracker
                .rest_distance_m(state, goal.destination(), &ee_m, goal.target.is_some())
                .filter(|d| d.is_finite())
                .map_or(f64::NAN, |d| if d <= radius_m { 1.0 } else { 0.0 });
        }
        // Near no goal, the rest is a pause: every weight would be multiplied alike.
        if !self.rest_at.contains(&1.0) {
            return None;
        }
        let map = self
            .belief
            .update(&self.rest_at, per_s * dt.as_secs_f64(), floor, cap);
        Some(self.suppress_impossible(map))
    }

    /// The cosine between the smoothed input and the way from the hand to each particle's
    /// anchor (undefined when either is too short to have a direction), for the progress
    /// likelihood. Allocates nothing.
    fn anchor_cosines(&mut self, state: &PerceivedState) {
        let ee_m = state.robot.world_from_ee.position_m;
        let v = self.smoothed.linear_m_per_s;
        for ((c, tracker), goal) in self
            .anchor_cos
            .iter_mut()
            .zip(&mut self.trackers)
            .zip(self.belief.goals())
        {
            *c = tracker
                .anchor_m(state, goal.destination())
                .and_then(|at| {
                    let way = at - ee_m;
                    let size = way.norm() * v.norm();
                    (size > 1e-12 && size.is_finite())
                        .then(|| (way.dot(&v) / size).clamp(-1.0, 1.0))
                })
                .unwrap_or(f64::NAN);
        }
    }

    /// Every particle's `a_R` for `state`, its average over `dt` more of them and, when
    /// scoring, both alignments; a `Fault` when an object's state gave a number that is not
    /// finite (that `a_R` is then zero). Says whether some alignment with the `a_R` of now is
    /// ≥ 0. Allocates nothing.
    fn compute_assistive_actions(
        &mut self,
        state: &PerceivedState,
        dt: Duration,
        scoring: Scoring<'_>,
    ) -> (Option<Fault>, bool) {
        let ee_m = state.robot.world_from_ee.position_m;
        self.lanes.gather(
            &mut self.trackers,
            self.belief.goals(),
            state,
            &self.cfg.tracker,
        );
        let (step, _) = self.per_dt(dt);
        let input = SteerInput {
            ee_m,
            tracker: &self.cfg.tracker,
            step,
            scoring,
        };
        let fast = self.lanes.steer(&input);
        let slow = self
            .lanes
            .recompute(&mut self.trackers, self.belief.goals(), state, &input);
        let fault = (fast || slow).then_some(Fault::ObjectStateNotFinite);
        let any_aligned =
            matches!(scoring, Scoring::Toward(_)) && self.lanes.cos.iter().any(|&c| c >= 0.0);
        (fault, any_aligned)
    }

    /// One control step. Never allocates, never panics, never blocks.
    pub fn tick(&mut self, input: &HumanInput, state: &PerceivedState) -> Command {
        let zero = |fault, alignment| Command {
            twist: Twist::ZERO,
            gripper: input.gripper,
            alpha: 0.0,
            assisted: None,
            alignment,
            belief_updated: false,
            fault: Some(fault),
        };
        if !input.twist.is_finite() {
            return zero(Fault::HumanInputNotFinite, self.alignment);
        }
        let dt = match self.last_input_t {
            Some(last) => input.t.saturating_sub(last),
            None => Duration::ZERO,
        }
        .min(self.cfg.observation.max_update_dt);
        self.last_input_t = Some(input.t);
        self.smoothed = self.window.push(input.t, input.twist);
        if !state.robot.world_from_ee.is_finite() {
            return zero(Fault::RobotStateNotFinite, self.alignment);
        }

        let obs = &self.cfg.observation;
        let active = !obs.is_idle(&input.twist);
        let direction = InputDirection::new(&self.smoothed, obs.subspace);
        let scoring = match (&direction, active) {
            (_, false) => Scoring::Idle,
            (Some(d), true) => Scoring::Toward(d),
            (None, true) => Scoring::Undirected,
        };
        let (fault, any_aligned) = self.compute_assistive_actions(state, dt, scoring);
        if active {
            if self.cfg.observation.progress_per_m > 0.0 {
                self.anchor_cosines(state);
            }
            // Without goals nothing can be aligned, and that says nothing about a goal set.
            self.alignment = if self.belief.is_empty() {
                Alignment::Unknown
            } else if any_aligned {
                Alignment::Aligned
            } else {
                Alignment::NoneAligned
            };
        }
        // The cosine's update while the human drives and their smoothed input has a direction;
        // while they are idle, only the evidence from rest (when it applies).
        let drives = self.cfg.observation.drives_subspace(&input.twist);
        let mut updated = active && direction.is_some() && drives;
        let map = if updated {
            self.update_belief(dt)
        } else if active {
            self.belief.map()
        } else if let Some(map) = self.rest_update(state, dt) {
            updated = true;
            map
        } else {
            self.belief.map()
        };
        let map = self.held_map(map);
        self.map_held = map.map(|(i, _)| i);
        let selected = match self.alignment {
            Alignment::Aligned => map,
            Alignment::NoneAligned if !self.cfg.observation.no_match_gate => map,
            _ => None,
        };
        let arbitration_input = self.arbitration_input(selected, &input.twist, active);
        let cos = &self.lanes.cos;
        let Blend { assisted, alpha } = if self.suspended {
            Blend::default()
        } else {
            self.cfg
                .arbitration
                .decide(&arbitration_input, &mut self.committed, |k| {
                    cos.get(k.0).copied().and_then(defined)
                })
        };
        let twist = match assisted.and_then(|k| self.assistive_action(k)) {
            Some(a_r) => blend(alpha, &a_r, &input.twist),
            None => input.twist,
        };
        if !twist.is_finite() {
            return zero(Fault::CommandNotFinite, self.alignment);
        }
        self.assisted_last = assisted.is_some() && alpha > 0.0;
        Command {
            twist,
            gripper: input.gripper,
            alpha: if assisted.is_some() { alpha } else { 0.0 },
            assisted,
            alignment: self.alignment,
            belief_updated: updated,
            fault,
        }
    }
}
