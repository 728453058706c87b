//! The particles' numbers in structure-of-arrays form: one dense `f64` slice per quantity, so
//! that the tick's loop over particles is a straight run of arithmetic the compiler vectorises.
//!
//! Each tick: every tracker writes its [`Aim`] into the aim lanes (a copy, or a few comparisons
//! for a cached plan waypoint); [`Lanes::steer`] computes every `a_R`, its alignment with the
//! input, its average and the average's alignment in one pass, and marks the particles whose
//! tracker must advance; those (and the ones whose aim is not a point) are recomputed by the
//! reference tracker ([`PlanTracker::assistive_action`]) in [`Lanes::recompute`]. Undefined
//! alignments are NaN lanes, masked where they are used, not `Option`s.
//!
//! Architecture Invariant: a particle's result does not depend on which path computed it,
//! beyond rounding: the loop's `a_R` is `steer_through`'s to the bit, and its alignment is taken
//! from the way to the target (the speed limit scales `a_R`, its direction stays).

use nalgebra::Vector3;

use crate::geometry::Twist;
use crate::input::Gripper;
use crate::observation::InputDirection;
use crate::plan::{Aim, FrameCheck, PlanTracker, SteerAim, TrackerConfig};
use crate::state::{ObjectState, PerceivedState};

mod kernels;
use kernels::{SteerConstants, evidence_kernel, marks_kernel, steer_kernel};

/// Vectors shorter than this have no direction (as [`InputDirection::cosine`] judges).
const MIN_NORM_M: f64 = 1e-12;

/// Three lanes, one per axis.
#[derive(Debug, Clone, Default)]
pub(crate) struct Xyz {
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) z: Vec<f64>,
}

impl Xyz {
    fn resize(&mut self, n: usize) {
        for v in [&mut self.x, &mut self.y, &mut self.z] {
            v.clear();
            v.resize(n, 0.0);
        }
    }

    #[inline]
    fn get(&self, k: usize) -> Vector3<f64> {
        Vector3::new(self.x[k], self.y[k], self.z[k])
    }

    #[inline]
    fn set(&mut self, k: usize, v: &Vector3<f64>) {
        self.x[k] = v.x;
        self.y[k] = v.y;
        self.z[k] = v.z;
    }
}

/// What the input says this tick, for scoring: its direction, or none.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Scoring<'a> {
    /// The human is idle: alignments keep the values of the last active tick.
    Idle,
    /// The human is active but their smoothed input has no direction: alignments undefined.
    Undirected,
    /// Score against this direction.
    Toward(&'a InputDirection),
}

/// What a particle's aim lanes hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
enum AimKind {
    /// Nothing yet (a new goal set).
    #[default]
    Unset,
    Straight,
    Waypoint,
    Zero,
    Slow,
}

/// Every particle's lanes. Sized when the goal set changes; a tick writes them in place.
#[derive(Debug, Clone, Default)]
pub(crate) struct Lanes {
    target_m: Xyz,
    beyond_m: Vec<f64>,
    tolerance_m2: Vec<f64>,
    may_advance: Vec<bool>,
    back_m: Xyz,
    next_m: Xyz,
    next_gap_m2: Vec<f64>,
    /// The aim is not a point: the reference tracker computes this particle.
    slow: Vec<bool>,
    kind: Vec<AimKind>,
    /// The loop found the tracker must advance (or the aim is slow): recompute.
    recompute: Vec<bool>,
    /// `a_R`, linear (m/s) and angular (rad/s).
    pub(crate) a_linear: Xyz,
    pub(crate) a_angular: Xyz,
    /// The last `a_R` held the hand in place ([`PlanTracker::holds_position`]).
    pub(crate) holds: Vec<bool>,
    /// `a_R` averaged (`observation.average_assistance`), this tick's and last tick's.
    pub(crate) mean_linear: Xyz,
    pub(crate) mean_angular: Xyz,
    mean_linear_before: Xyz,
    mean_angular_before: Xyz,
    /// Alignment of the smoothed input with `a_R` (NaN: undefined).
    pub(crate) cos: Vec<f64>,
    /// Alignment of the smoothed input with the averaged `a_R` (NaN: undefined).
    pub(crate) evidence_cos: Vec<f64>,
    /// For a particle on the straight line: where its object was among the scene's objects
    /// last tick, and its goal's object id's [`crate::ObjectId::token`] (the goal keeps that
    /// id alive, so an object with this token is the goal's).
    object_slot: Vec<usize>,
    object_token: Vec<usize>,
    /// For a particle following a waypoint: what its aim was computed from, and whether that
    /// is known (no advance since, no new plan).
    frames: Vec<[FrameCheck; 2]>,
    checked: Vec<bool>,
    /// The gripper at the last [`Lanes::gather`].
    gripper_before: Option<Gripper>,
    /// Scratch: the particles [`Lanes::gather`] asks their trackers about this tick.
    stale: Vec<bool>,
    /// Scratch: the squared distance to the target.
    d2: Vec<f64>,
    /// Scratch: the input's direction dotted with the averaged `a_R`, and the average's
    /// squared size (in the alignment's sub-space).
    dot: Vec<f64>,
    m2: Vec<f64>,
    /// How many particles follow a waypoint or are slow (the others cannot hold or advance).
    following: usize,
    /// Some angular average, this tick's or last tick's, may not be zero. Until one is set,
    /// none is, and the loop leaves those lanes alone: only the reference tracker gives an
    /// angular action, and only [`Lanes::set_mean`] writes an average outside the loop.
    turning: bool,
}

impl Lanes {
    /// Lanes for `n` particles: no action, no average, alignments undefined.
    pub(crate) fn new(n: usize) -> Self {
        let mut lanes = Self::default();
        for xyz in [
            &mut lanes.target_m,
            &mut lanes.back_m,
            &mut lanes.next_m,
            &mut lanes.a_linear,
            &mut lanes.a_angular,
            &mut lanes.mean_linear,
            &mut lanes.mean_angular,
            &mut lanes.mean_linear_before,
            &mut lanes.mean_angular_before,
        ] {
            xyz.resize(n);
        }
        for v in [
            &mut lanes.beyond_m,
            &mut lanes.tolerance_m2,
            &mut lanes.next_gap_m2,
            &mut lanes.d2,
            &mut lanes.dot,
            &mut lanes.m2,
        ] {
            v.resize(n, 0.0);
        }
        lanes.kind.resize(n, AimKind::Unset);
        for v in [&mut lanes.object_slot, &mut lanes.object_token] {
            v.resize(n, usize::MAX);
        }
        lanes.frames.resize(n, [FrameCheck::WORLD; 2]);
        for v in [&mut lanes.cos, &mut lanes.evidence_cos] {
            v.resize(n, f64::NAN);
        }
        for v in [
            &mut lanes.may_advance,
            &mut lanes.slow,
            &mut lanes.recompute,
            &mut lanes.holds,
            &mut lanes.checked,
            &mut lanes.stale,
        ] {
            v.resize(n, false);
        }
        lanes
    }

    /// The number of particles.
    pub(crate) fn len(&self) -> usize {
        self.cos.len()
    }

    /// Particle `k`'s `a_R`.
    pub(crate) fn a_r(&self, k: usize) -> Twist {
        Twist {
            linear_m_per_s: self.a_linear.get(k),
            angular_rad_per_s: self.a_angular.get(k),
        }
    }

    /// Particle `k`'s averaged `a_R`.
    pub(crate) fn mean(&self, k: usize) -> Twist {
        Twist {
            linear_m_per_s: self.mean_linear.get(k),
            angular_rad_per_s: self.mean_angular.get(k),
        }
    }

    /// Sets particle `k`'s averaged `a_R` (a goal that persists into a new set keeps it).
    pub(crate) fn set_mean(&mut self, k: usize, mean: &Twist) {
        self.turning |= mean.angular_rad_per_s != Vector3::zeros();
        self.mean_linear.set(k, &mean.linear_m_per_s);
        self.mean_angular.set(k, &mean.angular_rad_per_s);
    }

    /// Every particle's aim for `state` ([`PlanTracker::aim`]). Touching neither its tracker
    /// nor its goal, a particle on the straight line last tick whose object is where it was
    /// among the scene's objects only copies where that object is now, and one that followed a
    /// waypoint keeps its aim when its frames' objects and the gripper are as they were.
    /// Allocates nothing.
    ///
    /// A tracker on the straight line has no plan, and one whose aim was checked has not
    /// advanced since: a particle's plan changes only through [`Lanes::forget_aim`] or with new
    /// lanes (a new goal set), and it advances only in [`Lanes::recompute`].
    pub(crate) fn gather(
        &mut self,
        trackers: &mut [PlanTracker],
        goals: &[crate::Goal],
        state: &PerceivedState,
        cfg: &TrackerConfig,
    ) {
        let gripper = state.robot.gripper;
        let gripper_same = self.gripper_before == Some(gripper);
        self.gripper_before = Some(gripper);
        let n = self.len().min(trackers.len()).min(goals.len());
        if self.gather_fast(&state.objects, gripper_same, n) == 0 {
            return;
        }
        let ee_m = state.robot.world_from_ee.position_m;
        for k in 0..n {
            if !self.stale[k] {
                continue;
            }
            let (tracker, goal) = (&mut trackers[k], &goals[k]);
            let known = self.kind[k] == AimKind::Waypoint;
            let aim = tracker.aim(state, goal.destination(), cfg, known);
            if matches!(aim, Aim::Straight(_)) {
                self.object_slot[k] = tracker.goal_object_slot().unwrap_or(usize::MAX);
                self.object_token[k] = goal.destination().token();
            }
            self.set_aim(k, &aim, &ee_m);
            let checks = (self.kind[k] == AimKind::Waypoint)
                .then(|| tracker.frame_checks())
                .flatten();
            if let Some(checks) = checks {
                self.frames[k] = checks;
            }
            self.checked[k] = checks.is_some();
        }
    }

    /// The aims that need no tracker: a straight-line particle's target is where its object is
    /// now, when that object is still where it was among `objects`; a waypoint particle's aim
    /// holds while it was checked, its frames hold and the gripper is the same. The others are
    /// marked stale; returns how many.
    fn gather_fast(&mut self, objects: &[ObjectState], gripper_same: bool, n: usize) -> usize {
        let (kinds, slots, tokens) = (
            &self.kind[..n],
            &self.object_slot[..n],
            &self.object_token[..n],
        );
        let (frames, checked) = (&self.frames[..n], &self.checked[..n]);
        let (tx, ty, tz) = (
            &mut self.target_m.x[..n],
            &mut self.target_m.y[..n],
            &mut self.target_m.z[..n],
        );
        let stale = &mut self.stale[..n];
        let mut count = 0;
        for k in 0..n {
            let kind = kinds[k];
            let fresh = if kind == AimKind::Straight {
                let found = objects.get(slots[k]).filter(|o| o.id.token() == tokens[k]);
                if let Some(o) = found {
                    let at = &o.world_from_object.position_m;
                    (tx[k], ty[k], tz[k]) = (at.x, at.y, at.z);
                }
                found.is_some()
            } else {
                let [here, next] = &frames[k];
                (kind == AimKind::Waypoint) & checked[k] & gripper_same
                    && here.holds(objects)
                    && next.holds(objects)
            };
            stale[k] = !fresh;
            count += usize::from(!fresh);
        }
        count
    }

    /// Particle `k`'s plan changed: its next aim is the tracker's, not the last one's.
    pub(crate) fn forget_aim(&mut self, k: usize) {
        if k < self.len() {
            self.set_kind(k, AimKind::Unset);
            self.checked[k] = false;
        }
    }

    /// Writes particle `k`'s aim, only what differs from the aim of the same kind it had last
    /// tick. `ee_m` stands in as the target of an action that is zero or computed elsewhere
    /// (the loop then steers by a zero error).
    #[inline]
    pub(crate) fn set_aim(&mut self, k: usize, aim: &Aim, ee_m: &Vector3<f64>) {
        let (kind, target_m) = match aim {
            Aim::Straight(target_m) => (AimKind::Straight, target_m),
            Aim::Waypoint(aim) => {
                self.write_aim(k, aim, false);
                self.set_kind(k, AimKind::Waypoint);
                return;
            }
            Aim::Unchanged if self.kind[k] == AimKind::Waypoint => return,
            Aim::Zero => (AimKind::Zero, ee_m),
            // `Unchanged` goes only to lanes that hold the aim; should they not, the reference
            // computes it.
            Aim::Slow | Aim::Unchanged => (AimKind::Slow, ee_m),
        };
        if self.kind[k] == kind {
            self.target_m.set(k, target_m);
        } else {
            self.write_aim(k, &SteerAim::straight(*target_m), kind == AimKind::Slow);
            self.set_kind(k, kind);
        }
    }

    /// Records what particle `k`'s aim lanes hold; one that follows no waypoint any more
    /// neither holds nor advances, and only the reference tracker gives an angular action
    /// (the loop writes the linear part alone).
    fn set_kind(&mut self, k: usize, kind: AimKind) {
        self.a_angular.set(k, &Vector3::zeros());
        let follows = |kind| matches!(kind, AimKind::Waypoint | AimKind::Slow);
        match (follows(self.kind[k]), follows(kind)) {
            (false, true) => self.following += 1,
            (true, false) => {
                self.following -= 1;
                self.holds[k] = false;
                self.recompute[k] = false;
            }
            _ => {}
        }
        self.kind[k] = kind;
    }

    /// Writes all of particle `k`'s aim.
    fn write_aim(&mut self, k: usize, steer: &SteerAim, slow: bool) {
        self.target_m.set(k, &steer.target_m);
        self.beyond_m[k] = steer.beyond_m;
        self.tolerance_m2[k] = steer.tolerance_m2;
        self.may_advance[k] = steer.may_advance;
        self.back_m.set(k, &steer.back_m);
        self.next_m.set(k, &steer.next_m);
        self.next_gap_m2[k] = steer.next_gap_m2;
        self.slow[k] = slow;
    }

    /// Keeps this tick's averages as the ones the next tick starts from.
    fn keep_means(&mut self) {
        std::mem::swap(&mut self.mean_linear, &mut self.mean_linear_before);
        std::mem::swap(&mut self.mean_angular, &mut self.mean_angular_before);
    }
}

/// The numbers [`Lanes::steer`] needs besides the lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SteerInput<'a> {
    pub(crate) ee_m: Vector3<f64>,
    pub(crate) tracker: &'a TrackerConfig,
    /// The share of the way the average moves toward this tick's `a_R`
    /// ([`crate::ObservationConfig::assistance_step`]).
    pub(crate) step: f64,
    pub(crate) scoring: Scoring<'a>,
}

impl Lanes {
    /// Every particle's `a_R`, averaged `a_R` and (when scoring) both alignments, from the
    /// aims set this tick; particles whose tracker must advance, or whose aim is slow, are
    /// marked for [`Lanes::recompute`]. Says whether some `a_R` was not finite (it is then
    /// zero). Allocates nothing.
    pub(crate) fn steer(&mut self, input: &SteerInput<'_>) -> bool {
        self.keep_means();
        let d = match input.scoring {
            Scoring::Toward(d) => Some(d),
            Scoring::Idle | Scoring::Undirected => None,
        };
        let none = InputDirection::NONE;
        let dir = d.unwrap_or(&none);
        let k = SteerConstants {
            ee_m: (input.ee_m.x, input.ee_m.y, input.ee_m.z),
            gain_per_s: input.tracker.gain_per_s,
            max_speed_m_per_s: input.tracker.max_speed_m_per_s,
            step: input.step,
            unit: dir.linear_unit(),
            angular_unit: dir.angular_unit(),
            angular_scale_m: dir.angular_scale_m(),
        };
        let kernel = match (d, self.turning) {
            (Some(d), true) if d.angular_scale_m() > 0.0 => steer_kernel::<true, true, true>,
            (Some(d), false) if d.angular_scale_m() > 0.0 => steer_kernel::<true, true, false>,
            (Some(_), true) => steer_kernel::<true, false, true>,
            (Some(_), false) => steer_kernel::<true, false, false>,
            (None, true) => steer_kernel::<false, false, true>,
            (None, false) => steer_kernel::<false, false, false>,
        };
        let n = self.len();
        let broken = kernel(
            &k,
            [
                &self.target_m.x[..n],
                &self.target_m.y[..n],
                &self.target_m.z[..n],
                &self.beyond_m[..n],
                &self.tolerance_m2[..n],
                &self.mean_linear_before.x[..n],
                &self.mean_linear_before.y[..n],
                &self.mean_linear_before.z[..n],
                &self.mean_angular_before.x[..n],
                &self.mean_angular_before.y[..n],
                &self.mean_angular_before.z[..n],
            ],
            &mut self.a_linear.x[..n],
            &mut self.a_linear.y[..n],
            &mut self.a_linear.z[..n],
            &mut self.d2[..n],
            &mut self.cos[..n],
            &mut self.mean_linear.x[..n],
            &mut self.mean_linear.y[..n],
            &mut self.mean_linear.z[..n],
            &mut self.mean_angular.x[..n],
            &mut self.mean_angular.y[..n],
            &mut self.mean_angular.z[..n],
            &mut self.dot[..n],
            &mut self.m2[..n],
        );
        if d.is_some() {
            evidence_kernel(&self.dot[..n], &self.m2[..n], &mut self.evidence_cos[..n]);
        }
        self.advance_marks(input.ee_m);
        if matches!(input.scoring, Scoring::Undirected) {
            self.cos.fill(f64::NAN);
            self.evidence_cos.fill(f64::NAN);
        }
        broken > 0
    }

    /// The tracker's tests for every particle that follows a waypoint: the hand within the
    /// waypoint's tolerance (it holds position), and reached or passed — nearer the next
    /// waypoint than this one is, and not behind it — where the gripper lets it advance: then
    /// it is to be recomputed. The others neither hold nor advance ([`Lanes::set_aim`] cleared
    /// them).
    fn advance_marks(&mut self, ee_m: Vector3<f64>) {
        if self.following == 0 {
            return;
        }
        let n = self.len();
        marks_kernel(
            ee_m,
            [
                &self.target_m.x[..n],
                &self.target_m.y[..n],
                &self.target_m.z[..n],
                &self.back_m.x[..n],
                &self.back_m.y[..n],
                &self.back_m.z[..n],
                &self.next_m.x[..n],
                &self.next_m.y[..n],
                &self.next_m.z[..n],
                &self.d2[..n],
                &self.tolerance_m2[..n],
                &self.next_gap_m2[..n],
            ],
            [&self.may_advance[..n], &self.slow[..n]],
            &mut self.holds[..n],
            &mut self.recompute[..n],
        );
    }
}

impl Lanes {
    /// Recomputes, with the reference tracker, every particle [`Lanes::steer`] marked: its
    /// tracker advances past the waypoints reached or passed, and its `a_R`, average and
    /// alignments are computed as [`Lanes::steer`] would for its new aim (or for an aim that
    /// is not a point). `trackers` and `goals` are the particles'. Says whether some `a_R` was
    /// not finite (it is then zero). Allocates nothing.
    pub(crate) fn recompute(
        &mut self,
        trackers: &mut [PlanTracker],
        goals: &[crate::Goal],
        state: &PerceivedState,
        input: &SteerInput<'_>,
    ) -> bool {
        let mut not_finite = false;
        if self.following == 0 || !self.recompute.contains(&true) {
            return not_finite;
        }
        for (k, (tracker, goal)) in trackers.iter_mut().zip(goals).enumerate() {
            if !self.recompute.get(k).copied().unwrap_or(false) {
                continue;
            }
            // The tracker may advance: its aim is to be asked for again.
            self.checked[k] = false;
            let mut a_r = tracker.assistive_action(state, goal.destination(), input.tracker);
            // One test for six numbers: NaN and ±∞ survive into the sum of squares.
            let size = a_r.linear_m_per_s.norm_squared() + a_r.angular_rad_per_s.norm_squared();
            if !size.is_finite() {
                a_r = Twist::ZERO;
                not_finite = true;
            }
            self.a_linear.set(k, &a_r.linear_m_per_s);
            self.a_angular.set(k, &a_r.angular_rad_per_s);
            self.holds[k] = tracker.holds_position();
            let evidence = if self.holds[k] {
                Twist {
                    linear_m_per_s: Vector3::zeros(),
                    ..a_r
                }
            } else {
                a_r
            };
            let before = Twist {
                linear_m_per_s: self.mean_linear_before.get(k),
                angular_rad_per_s: self.mean_angular_before.get(k),
            };
            let mean = if input.step >= 1.0 || before == Twist::ZERO {
                evidence
            } else {
                before
                    .scaled(1.0 - input.step)
                    .plus(&evidence.scaled(input.step))
            };
            self.set_mean(k, &mean);
            match input.scoring {
                Scoring::Toward(d) => {
                    self.cos[k] = d.cosine(&a_r).unwrap_or(f64::NAN);
                    self.evidence_cos[k] = d.cosine(&mean).unwrap_or(f64::NAN);
                }
                Scoring::Undirected => {
                    self.cos[k] = f64::NAN;
                    self.evidence_cos[k] = f64::NAN;
                }
                Scoring::Idle => {}
            }
        }
        not_finite
    }
}

#[cfg(test)]
mod tests;
