//! Plans and the plan tracker: turning a goal's plan into the assistive action `a_R`.
//!
//! A skill (generated code, outside the tick) yields a [`Plan`]: waypoints, each in the world or in
//! an object's frame. The [`PlanTracker`] follows it with speed-limited proportional control,
//! re-anchoring object-frame waypoints to the object's current pose every tick, so a plan still
//! fits when the object has moved. A goal without a plan gets the paper's fallback: a straight
//! line toward its object.

use nalgebra::{UnitQuaternion, Vector3};

use crate::error::{Error, Result};
use crate::geometry::{Pose, Twist, clamp_norm};
use crate::goal::ObjectId;
use crate::input::Gripper;
use crate::state::PerceivedState;

mod aim;
pub(crate) use aim::{Aim, FrameCheck, SteerAim};

/// The frame a waypoint is written in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Frame {
    /// The world frame.
    World,
    /// The frame of an object, which moves with it.
    Object(ObjectId),
}

/// One waypoint of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// The frame `position_m` and `orientation` are given in.
    pub frame: Frame,
    /// Where the end effector should be, metres, in `frame`.
    pub position_m: Vector3<f64>,
    /// How it should be turned, in `frame`; `None` when orientation does not matter.
    pub orientation: Option<UnitQuaternion<f64>>,
    /// The gripper state the plan expects here; the human presses the button, the tracker waits
    /// at the waypoint until the gripper matches.
    pub gripper: Option<Gripper>,
    /// Distance within which the waypoint counts as reached, metres.
    pub tolerance_m: f64,
    /// Rotation within which it counts as reached, radians (when `orientation` is set).
    pub tolerance_rad: f64,
    /// Half-extents, metres, in `frame`, of a box about `position_m` any point of which will do
    /// (somewhere on a table, not its middle); zero, the default, is the point itself. The
    /// tracker aims at the point of the box nearest the hand, as the cost to a goal with many
    /// targets is the cost to the nearest (Dragan & Srinivasa 2013, §4; Javdani et al. 2015).
    pub extent_m: Vector3<f64>,
}

impl Waypoint {
    /// Where in the world the waypoint asks a hand at `ee_m` to be, its frame standing at
    /// `world_from_frame`: its position, or with an [`extent_m`](Self::extent_m) the point of
    /// its box nearest the hand. Allocates nothing.
    #[inline]
    pub fn nearest_m(&self, world_from_frame: &Pose, ee_m: &Vector3<f64>) -> Vector3<f64> {
        if self.is_point() {
            world_from_frame.transform_point_m(&self.position_m)
        } else {
            let in_frame_m = world_from_frame.inverse().transform_point_m(ee_m);
            world_from_frame.transform_point_m(&self.nearest_in_frame_m(&in_frame_m))
        }
    }

    /// True without an extent: the waypoint is its position.
    #[inline]
    fn is_point(&self) -> bool {
        self.extent_m == Vector3::zeros()
    }

    /// The point of the box nearest `in_frame_m`, both in the waypoint's frame. Kept out of
    /// line: most waypoints are points, and the tick's loop stays small.
    #[inline(never)]
    fn nearest_in_frame_m(&self, in_frame_m: &Vector3<f64>) -> Vector3<f64> {
        let (p, e) = (&self.position_m, &self.extent_m);
        Vector3::new(
            in_frame_m.x.clamp(p.x - e.x, p.x + e.x),
            in_frame_m.y.clamp(p.y - e.y, p.y + e.y),
            in_frame_m.z.clamp(p.z - e.z, p.z + e.z),
        )
    }

    /// A position-only waypoint in the world frame with a 1 cm tolerance.
    pub fn world(x_m: f64, y_m: f64, z_m: f64) -> Self {
        Self {
            frame: Frame::World,
            position_m: Vector3::new(x_m, y_m, z_m),
            orientation: None,
            gripper: None,
            tolerance_m: 0.01,
            tolerance_rad: 0.1,
            extent_m: Vector3::zeros(),
        }
    }
}

/// An ordered list of waypoints; never empty, every number finite, tolerances positive.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    waypoints: Vec<Waypoint>,
}

impl Plan {
    /// Checks and wraps waypoints.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the first bad waypoint and field.
    pub fn new(waypoints: Vec<Waypoint>) -> Result<Self> {
        let bad = |i: usize, reason: &str| Error::Invalid {
            what: "plan",
            reason: format!("waypoint {i}: {reason}"),
        };
        if waypoints.is_empty() {
            return Err(Error::Invalid {
                what: "plan",
                reason: "no waypoints".to_owned(),
            });
        }
        for (i, w) in waypoints.iter().enumerate() {
            if !w.position_m.iter().all(|v| v.is_finite()) {
                return Err(bad(i, "position_m is not finite"));
            }
            if w.orientation
                .is_some_and(|q| !q.coords.iter().all(|v| v.is_finite()))
            {
                return Err(bad(i, "orientation is not finite"));
            }
            if !(w.tolerance_m.is_finite() && w.tolerance_m > 0.0) {
                return Err(bad(i, "tolerance_m must be a positive distance"));
            }
            if !(w.tolerance_rad.is_finite() && w.tolerance_rad > 0.0) {
                return Err(bad(i, "tolerance_rad must be a positive angle"));
            }
            if !w.extent_m.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return Err(bad(i, "extent_m must be finite and not negative"));
            }
        }
        Ok(Self { waypoints })
    }

    /// The waypoints in order.
    pub fn waypoints(&self) -> &[Waypoint] {
        &self.waypoints
    }
}

/// Gains and limits of the tracker. Our values (the paper gives none); assistance is blended at
/// α = 0.1, so its speed only needs to be of the order of the human's.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerConfig {
    /// Proportional gain on position error, 1/s. Default 4 /s: full speed beyond 3.75 cm, and
    /// from there to within 5 mm in half a second (2 /s took twice as long, a second of
    /// creeping before every grasp).
    pub gain_per_s: f64,
    /// Largest linear speed of `a_R`, m/s. Default 0.15 m/s.
    pub max_speed_m_per_s: f64,
    /// Proportional gain on rotation error, 1/s. Default 2 /s.
    pub angular_gain_per_s: f64,
    /// Largest angular speed of `a_R`, rad/s. Default 0.5 rad/s.
    pub max_angular_speed_rad_per_s: f64,
    /// A waypoint also counts as passed when the end effector is nearer the following waypoint
    /// than the waypoint itself is, is not behind it as seen from the waypoint before (so the
    /// strokes of a back-and-forth motion are not cut), and the gripper is as expected: the
    /// human, who drives at 1 − α = 0.9, took a shortcut, and the assistance should carry on
    /// from where the hand is instead of pulling it back. Default on; off follows every
    /// waypoint to its tolerance.
    pub skip_passed: bool,
    /// Through a waypoint where the plan does not stop — one that is not its last and whose
    /// gripper is already as the plan expects — the speed follows the distance left to the
    /// waypoint after it as well, so the hand slows down where the plan turns into its next
    /// waypoint or stops, not at every via-point (corner blending, as industrial controllers
    /// "blend" through via-points rather than stop at each). Default on; off, the tracker
    /// slows to each waypoint as to a stop.
    pub blend_through: bool,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self {
            gain_per_s: 4.0,
            max_speed_m_per_s: 0.15,
            angular_gain_per_s: 2.0,
            max_angular_speed_rad_per_s: 0.5,
            skip_passed: true,
            blend_through: true,
        }
    }
}

impl TrackerConfig {
    /// Checks that every gain and limit is a positive finite number.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("tracker.gain_per_s", self.gain_per_s),
            ("tracker.max_speed_m_per_s", self.max_speed_m_per_s),
            ("tracker.angular_gain_per_s", self.angular_gain_per_s),
            (
                "tracker.max_angular_speed_rad_per_s",
                self.max_angular_speed_rad_per_s,
            ),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Config {
                    field,
                    value: v.to_string(),
                    expected: "a positive finite number",
                });
            }
        }
        Ok(())
    }

    /// Speed-limited proportional control from `world_from_ee` toward a world position and,
    /// optionally, orientation.
    #[allow(clippy::inline_always)] // Measured: inlined into the tick, ~4 % fewer instructions.
    #[inline(always)]
    pub fn steer(
        &self,
        world_from_ee: &Pose,
        target_m: &Vector3<f64>,
        target_orientation: Option<&UnitQuaternion<f64>>,
    ) -> Twist {
        self.steer_through(world_from_ee, target_m, target_orientation, 0.0)
    }

    /// [`TrackerConfig::steer`], with the speed of a hand that has `beyond_m` more to go after
    /// `target_m` without stopping: toward the target, as fast as the distance to the target
    /// plus `beyond_m` allows.
    #[allow(clippy::inline_always)] // Measured: inlined into the tick, ~4 % fewer instructions.
    #[inline(always)]
    pub fn steer_through(
        &self,
        world_from_ee: &Pose,
        target_m: &Vector3<f64>,
        target_orientation: Option<&UnitQuaternion<f64>>,
        beyond_m: f64,
    ) -> Twist {
        let error = target_m - world_from_ee.position_m;
        let distance_m = error.norm();
        let speed = (self.gain_per_s * (distance_m + beyond_m)).min(self.max_speed_m_per_s);
        // At the target, no direction; a NaN goes on through (the tick turns it into a fault).
        let linear = if distance_m <= 1e-12 {
            Vector3::zeros()
        } else {
            error * (speed / distance_m)
        };
        let angular = target_orientation.map_or_else(Vector3::zeros, |q| {
            let error = (q * world_from_ee.orientation.inverse()).scaled_axis();
            clamp_norm(
                error * self.angular_gain_per_s,
                self.max_angular_speed_rad_per_s,
            )
        });
        Twist {
            linear_m_per_s: linear,
            angular_rad_per_s: angular,
        }
    }
}

/// Follows one particle's plan; holds the index of the current waypoint and object-lookup caches.
#[derive(Debug, Clone, Default)]
pub struct PlanTracker {
    plan: Option<Plan>,
    current: usize,
    frame_cache: Option<usize>,
    next_frame_cache: Option<usize>,
    goal_object_cache: Option<usize>,
    anchor_frame_cache: Option<usize>,
    /// Where the last waypoint passed was, in the world, when it was passed.
    previous_m: Option<Vector3<f64>>,
    /// The last action steered toward a waypoint the hand is already at, within its position
    /// tolerance, while its orientation or gripper is still to come.
    holds_position: bool,
    /// The last [`Aim`] of a plan's waypoint, with what it was computed from.
    aim_cache: Option<aim::AimCache>,
}

/// Where `wp` asks the hand at `ee_m` to be in the world now ([`Waypoint::nearest_m`]), or
/// `None` when its frame's object is not perceived.
#[inline]
fn resolve(
    wp: &Waypoint,
    state: &PerceivedState,
    cache: &mut Option<usize>,
    ee_m: &Vector3<f64>,
) -> Option<(Vector3<f64>, Option<UnitQuaternion<f64>>)> {
    match &wp.frame {
        Frame::World if wp.is_point() => Some((wp.position_m, wp.orientation)),
        Frame::World => Some((wp.nearest_in_frame_m(ee_m), wp.orientation)),
        Frame::Object(id) => state.find_object(id, cache).map(|object| {
            let world_from_object = &object.world_from_object;
            (
                wp.nearest_m(world_from_object, ee_m),
                wp.orientation.map(|q| world_from_object.orientation * q),
            )
        }),
    }
}

impl PlanTracker {
    /// A tracker with no plan: it gives the straight-line action.
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts following `plan` from its first waypoint (`None`: straight line).
    pub fn set_plan(&mut self, plan: Option<Plan>) {
        self.plan = plan;
        self.current = 0;
        self.frame_cache = None;
        self.next_frame_cache = None;
        self.previous_m = None;
        self.aim_cache = None;
    }

    /// The plan being followed.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// Index of the waypoint being approached (equal to the plan's length once it is finished).
    pub fn current_waypoint(&self) -> usize {
        self.current
    }

    /// True when the last [`PlanTracker::assistive_action`] steered toward a waypoint the hand
    /// is already at, within its position tolerance, while its orientation or gripper is still
    /// to come (the tilt of a pour, a grasp): the linear part of that action only keeps the
    /// hand in place, and its direction is the few millimetres the hand happens to be off.
    pub fn holds_position(&self) -> bool {
        self.holds_position
    }

    /// True when a plan was followed to its end.
    pub fn is_finished(&self) -> bool {
        self.plan
            .as_ref()
            .is_some_and(|p| self.current >= p.waypoints.len())
    }

    /// This tick's assistive action for a goal done at `goal_object` ([`crate::Goal::destination`]:
    /// its target when it has one, else its object).
    ///
    /// Advances past every waypoint already reached (position within tolerance, orientation within
    /// tolerance when given, gripper as expected) or passed (see
    /// [`TrackerConfig::skip_passed`]), then steers toward the next one. A finished
    /// plan gives zero; a waypoint whose frame object is not perceived, or no plan at all, gives
    /// the straight line toward `goal_object`; an object not perceived at all gives zero.
    /// Allocates nothing.
    #[allow(clippy::inline_always)] // Measured: inlined into the tick, ~4 % fewer instructions.
    #[inline(always)]
    pub fn assistive_action(
        &mut self,
        state: &PerceivedState,
        goal_object: &ObjectId,
        cfg: &TrackerConfig,
    ) -> Twist {
        let ee = &state.robot.world_from_ee;
        self.holds_position = false;
        if let Some(plan) = &self.plan {
            while let Some(wp) = plan.waypoints.get(self.current) {
                let Some((target_m, target_q)) =
                    resolve(wp, state, &mut self.frame_cache, &ee.position_m)
                else {
                    break;
                };
                let gripper_ok = wp.gripper.is_none_or(|g| g == state.robot.gripper);
                let position_ok =
                    (target_m - ee.position_m).norm_squared() <= wp.tolerance_m * wp.tolerance_m;
                let orientation_ok =
                    target_q.is_none_or(|q| q.angle_to(&ee.orientation) <= wp.tolerance_rad);
                let reached = position_ok && orientation_ok;
                let passed = gripper_ok
                    && !reached
                    && cfg.skip_passed
                    && self
                        .previous_m
                        .is_none_or(|p| (ee.position_m - target_m).dot(&(target_m - p)) >= 0.0)
                    && plan.waypoints.get(self.current + 1).is_some_and(|next| {
                        resolve(next, state, &mut self.next_frame_cache, &ee.position_m)
                            .is_some_and(|(n, _)| {
                                (n - ee.position_m).norm_squared() < (n - target_m).norm_squared()
                            })
                    });
                if gripper_ok && (reached || passed) {
                    self.current += 1;
                    self.previous_m = Some(target_m);
                    self.frame_cache = self.next_frame_cache.take();
                    continue;
                }
                self.holds_position = position_ok;
                // A via-point: slow down for what comes after it, not for it.
                let beyond_m = if cfg.blend_through && gripper_ok {
                    plan.waypoints
                        .get(self.current + 1)
                        .and_then(|next| {
                            resolve(next, state, &mut self.next_frame_cache, &target_m)
                        })
                        .map_or(0.0, |(n, _)| (n - target_m).norm())
                } else {
                    0.0
                };
                return cfg.steer_through(ee, &target_m, target_q.as_ref(), beyond_m);
            }
            if self.current >= plan.waypoints.len() {
                return Twist::ZERO;
            }
        }
        match state.find_object(goal_object, &mut self.goal_object_cache) {
            Some(object) => cfg.steer(ee, &object.world_from_object.position_m, None),
            None => Twist::ZERO,
        }
    }
}

impl PlanTracker {
    /// Where the goal next needs the hand, in the world: the plan's next waypoint that changes
    /// the gripper (the grasp, the release), else its last; `goal_object` (where the goal is
    /// done, [`crate::Goal::destination`]) without a plan or when that waypoint's frame is not
    /// perceived. `None` once the plan is finished or when nothing is perceived. What the
    /// progress likelihood measures progress toward
    /// ([`ObservationConfig::progress_per_m`](crate::observation::ObservationConfig)).
    /// Allocates nothing.
    pub fn anchor_m(
        &mut self,
        state: &PerceivedState,
        goal_object: &ObjectId,
    ) -> Option<Vector3<f64>> {
        if let Some(plan) = &self.plan {
            let rest = plan.waypoints.get(self.current..)?;
            let gripper = state.robot.gripper;
            let anchor = rest
                .iter()
                .find(|w| w.gripper.is_some_and(|g| g != gripper))
                .or(rest.last())?;
            if let Some((at, _)) = resolve(
                anchor,
                state,
                &mut self.anchor_frame_cache,
                &state.robot.world_from_ee.position_m,
            ) {
                return Some(at);
            }
        }
        state
            .find_object(goal_object, &mut self.goal_object_cache)
            .map(|o| o.world_from_object.position_m)
    }

    /// How far the hand at `ee_m` is from where the goal needs it to rest: the plan's next
    /// grasp or release while one lies ahead (the hand stops to close or open the gripper);
    /// the nearest waypoint left when none does (work along a way: the strokes of a wipe, a
    /// push); `goal_object` without a plan, once the plan is finished, or when those
    /// waypoints' frames are not perceived; `None` when that is not perceived either. With
    /// `from_above` (a goal that puts what the hand holds onto, into or over `goal_object`: a
    /// place, a stack, a pour) a hand above `goal_object` is as far from it as it is aside: the
    /// held thing is between them, so without a plan such a goal's hand never rests at the
    /// object's middle (a block stacked on another, out of distribution, was recognised at
    /// rest only by a skill borrowed from another goal). What the rest evidence judges
    /// ([`ObservationConfig::rest_evidence_per_s`](crate::observation::ObservationConfig)).
    /// Allocates nothing.
    pub fn rest_distance_m(
        &mut self,
        state: &PerceivedState,
        goal_object: &ObjectId,
        ee_m: &Vector3<f64>,
        from_above: bool,
    ) -> Option<f64> {
        if let Some(plan) = &self.plan {
            let rest = plan.waypoints.get(self.current..)?;
            let gripper = state.robot.gripper;
            let cache = &mut self.anchor_frame_cache;
            let distance = |w: &Waypoint, cache: &mut Option<usize>| {
                resolve(w, state, cache, ee_m).map(|(at, _)| (at - ee_m).norm())
            };
            let near = match rest
                .iter()
                .find(|w| w.gripper.is_some_and(|g| g != gripper))
            {
                Some(grip) => distance(grip, cache),
                None => rest
                    .iter()
                    .filter_map(|w| distance(w, cache))
                    .reduce(f64::min),
            };
            if near.is_some() {
                return near;
            }
        }
        state
            .find_object(goal_object, &mut self.goal_object_cache)
            .map(|o| {
                let off = o.world_from_object.position_m - ee_m;
                if from_above && off.z <= 0.0 {
                    off.xy().norm()
                } else {
                    off.norm()
                }
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::ObjectState;

    fn state_with(object_at: Vector3<f64>) -> PerceivedState {
        PerceivedState {
            objects: vec![ObjectState::at(
                ObjectId::new("box"),
                Pose {
                    position_m: object_at,
                    ..Pose::IDENTITY
                },
            )],
            ..PerceivedState::default()
        }
    }

    /// Integrates `a_R` for a point end effector at 100 Hz for `ticks` ticks or until the plan is
    /// finished; returns the ticks taken.
    fn drive(tracker: &mut PlanTracker, state: &mut PerceivedState, ticks: usize) -> usize {
        let cfg = TrackerConfig::default();
        let goal = ObjectId::new("box");
        for tick in 0..ticks {
            if tracker.is_finished() {
                return tick;
            }
            let a_r = tracker.assistive_action(state, &goal, &cfg);
            assert!(a_r.linear_m_per_s.norm() <= cfg.max_speed_m_per_s + 1e-12);
            state.robot.world_from_ee.position_m += a_r.linear_m_per_s * 0.01;
        }
        ticks
    }

    #[test]
    fn reaches_a_three_waypoint_plan_with_an_object_frame_and_a_grasp() {
        let mut state = state_with(Vector3::new(0.5, 0.0, 0.0));
        let in_box_frame = |x, y, z| Waypoint {
            frame: Frame::Object(ObjectId::new("box")),
            ..Waypoint::world(x, y, z)
        };
        let above = in_box_frame(0.0, 0.0, 0.1);
        let grasp = Waypoint {
            gripper: Some(Gripper::Closed),
            ..in_box_frame(0.0, 0.0, 0.0)
        };
        let lift = Waypoint::world(0.5, 0.0, 0.3);
        let mut tracker = PlanTracker::new();
        tracker.set_plan(Some(Plan::new(vec![above, grasp, lift]).unwrap()));
        // Ten seconds: it reaches the grasp point and waits there for the human's button.
        assert_eq!(drive(&mut tracker, &mut state, 1000), 1000);
        assert_eq!(tracker.current_waypoint(), 1);
        let ee = state.robot.world_from_ee.position_m;
        assert!((ee - Vector3::new(0.5, 0.0, 0.0)).norm() <= 0.01, "{ee:?}");
        state.robot.gripper = Gripper::Closed;
        let ticks = drive(&mut tracker, &mut state, 2000);
        assert!(ticks < 2000, "plan not finished");
        let ee = state.robot.world_from_ee.position_m;
        assert!((ee - Vector3::new(0.5, 0.0, 0.3)).norm() <= 0.01, "{ee:?}");
        let cfg = TrackerConfig::default();
        assert_eq!(
            tracker.assistive_action(&state, &ObjectId::new("box"), &cfg),
            Twist::ZERO
        );
    }

    #[test]
    fn it_slows_where_the_plan_stops_not_at_every_via_point() {
        // Two via-points 6 cm apart on the way to a grasp 15 cm on: 2 cm short of the first,
        // a tracker that blends through goes at full speed; one that does not slows to 8 cm/s.
        let state = state_with(Vector3::new(0.5, 0.0, 0.0));
        let grasp = Waypoint {
            gripper: Some(Gripper::Closed),
            ..Waypoint::world(0.25, 0.0, 0.0)
        };
        let plan = Plan::new(vec![
            Waypoint::world(0.04, 0.0, 0.0),
            Waypoint::world(0.10, 0.0, 0.0),
            grasp.clone(),
        ])
        .unwrap();
        let speeds = [true, false].map(|blend_through| {
            let cfg = TrackerConfig {
                blend_through,
                ..TrackerConfig::default()
            };
            let mut state = state.clone();
            state.robot.world_from_ee.position_m = Vector3::new(0.02, 0.0, 0.0);
            let mut tracker = PlanTracker::new();
            tracker.set_plan(Some(plan.clone()));
            let a = tracker.assistive_action(&state, &ObjectId::new("box"), &cfg);
            assert!(a.linear_m_per_s.x > 0.0, "{a:?}");
            a.linear_m_per_s.norm()
        });
        assert!((speeds[0] - 0.15).abs() < 1e-12, "{speeds:?}");
        assert!((speeds[1] - 0.08).abs() < 1e-12, "{speeds:?}");
        // Where the gripper must change it stops, blending or not: 1.5 cm short of the grasp.
        let mut state = state;
        state.robot.world_from_ee.position_m = Vector3::new(0.235, 0.0, 0.0);
        let mut tracker = PlanTracker::new();
        tracker.set_plan(Some(
            Plan::new(vec![grasp, Waypoint::world(0.25, 0.0, 0.3)]).unwrap(),
        ));
        let a = tracker.assistive_action(&state, &ObjectId::new("box"), &TrackerConfig::default());
        assert!((a.linear_m_per_s.norm() - 0.06).abs() < 1e-12, "{a:?}");
        // And a line of ten via-points 2 cm apart takes a third less time blended through than
        // stopped at (measured: 1.46 s against 2.60 s).
        let line: Vec<Waypoint> = (1..=10)
            .map(|k| Waypoint::world(0.02 * f64::from(k), 0.0, 0.0))
            .collect();
        let ticks = [true, false].map(|blend_through| {
            let mut state = state_with(Vector3::new(0.5, 0.0, 0.0));
            let mut tracker = PlanTracker::new();
            tracker.set_plan(Some(Plan::new(line.clone()).unwrap()));
            let cfg = TrackerConfig {
                blend_through,
                ..TrackerConfig::default()
            };
            (0..1000)
                .find(|_| {
                    let a = tracker.assistive_action(&state, &ObjectId::new("box"), &cfg);
                    state.robot.world_from_ee.position_m += a.linear_m_per_s * 0.01;
                    tracker.is_finished()
                })
                .unwrap_or(1000)
        });
        assert!(3 * ticks[0] < 2 * ticks[1], "{ticks:?}");
    }

    #[test]
    fn object_frame_waypoints_follow_the_object() {
        let mut state = state_with(Vector3::new(0.5, 0.0, 0.0));
        let wp = Waypoint {
            frame: Frame::Object(ObjectId::new("box")),
            ..Waypoint::world(0.0, 0.0, 0.1)
        };
        let mut tracker = PlanTracker::new();
        tracker.set_plan(Some(Plan::new(vec![wp]).unwrap()));
        let cfg = TrackerConfig::default();
        let goal = ObjectId::new("box");
        let before = tracker.assistive_action(&state, &goal, &cfg);
        assert!(before.linear_m_per_s.x > 0.0);
        state.objects[0].world_from_object.position_m = Vector3::new(-0.5, 0.0, 0.0);
        let after = tracker.assistive_action(&state, &goal, &cfg);
        assert!(after.linear_m_per_s.x < 0.0, "{after:?}");
    }

    #[test]
    fn without_a_plan_it_heads_straight_for_the_object() {
        let state = state_with(Vector3::new(0.0, 0.3, 0.4));
        let mut tracker = PlanTracker::new();
        let a = tracker.assistive_action(&state, &ObjectId::new("box"), &TrackerConfig::default());
        let direction = a.linear_m_per_s.normalize();
        assert!((direction - Vector3::new(0.0, 0.6, 0.8)).norm() < 1e-12);
        assert!((a.linear_m_per_s.norm() - 0.15).abs() < 1e-12);
        let missing =
            tracker.assistive_action(&state, &ObjectId::new("ghost"), &TrackerConfig::default());
        assert_eq!(missing, Twist::ZERO);
    }

    #[test]
    fn a_waypoint_the_hand_went_past_is_skipped_unless_the_gripper_must_change_there() {
        // Above the box (0.5, 0, 0.1), then down onto it, then a lift. The human came in from
        // the side and is 3 cm from the box: nearer the grasp point than "above" is (10 cm).
        let mut state = state_with(Vector3::new(0.5, 0.0, 0.0));
        state.robot.world_from_ee.position_m = Vector3::new(0.47, 0.0, 0.0);
        let plan = Plan::new(vec![
            Waypoint::world(0.5, 0.0, 0.1),
            Waypoint {
                gripper: Some(Gripper::Closed),
                ..Waypoint::world(0.5, 0.0, 0.0)
            },
            Waypoint::world(0.5, 0.0, 0.3),
        ])
        .unwrap();
        let goal = ObjectId::new("box");
        let cfg = TrackerConfig::default();
        let mut tracker = PlanTracker::new();
        tracker.set_plan(Some(plan.clone()));
        let a = tracker.assistive_action(&state, &goal, &cfg);
        assert_eq!(tracker.current_waypoint(), 1);
        assert!(
            a.linear_m_per_s.x > 0.0 && a.linear_m_per_s.z.abs() < 1e-12,
            "{a:?}"
        );
        // The grasp point is not skipped on the way up while the gripper is still open, though
        // the hand is nearer the lift point than the grasp point is.
        state.robot.world_from_ee.position_m = Vector3::new(0.5, 0.0, 0.2);
        let a = tracker.assistive_action(&state, &goal, &cfg);
        assert_eq!(tracker.current_waypoint(), 1);
        assert!(a.linear_m_per_s.z < 0.0, "{a:?}");
        // Back and forth (a wipe): at the end of the first stroke, the second stroke's start is
        // ahead, not passed, though the hand is nearer the stroke after it.
        let (a, b) = (
            Waypoint::world(0.0, 0.0, 0.0),
            Waypoint::world(0.1, 0.0, 0.0),
        );
        let strokes = Plan::new(vec![a.clone(), b.clone(), a, b]).unwrap();
        let mut wiper = PlanTracker::new();
        wiper.set_plan(Some(strokes));
        state.robot.world_from_ee.position_m = Vector3::zeros();
        wiper.assistive_action(&state, &goal, &cfg);
        state.robot.world_from_ee.position_m = Vector3::new(0.1, 0.0, 0.0);
        let back = wiper.assistive_action(&state, &goal, &cfg);
        assert_eq!(wiper.current_waypoint(), 2);
        assert!(back.linear_m_per_s.x < 0.0, "{back:?}");
        // Off: every waypoint to its tolerance, so back up to "above" first.
        let strict = TrackerConfig {
            skip_passed: false,
            ..cfg
        };
        state.robot.world_from_ee.position_m = Vector3::new(0.47, 0.0, 0.0);
        tracker.set_plan(Some(plan));
        let a = tracker.assistive_action(&state, &goal, &strict);
        assert_eq!(tracker.current_waypoint(), 0);
        assert!(a.linear_m_per_s.z > 0.0, "{a:?}");
    }

    #[test]
    fn plans_with_bad_numbers_are_refused() {
        let mut wp = Waypoint::world(0.0, 0.0, 0.0);
        wp.tolerance_m = 0.0;
        let msg = Plan::new(vec![Waypoint::world(0.0, 0.0, 0.0), wp])
            .unwrap_err()
            .to_string();
        assert!(msg.contains("waypoint 1: tolerance_m"), "{msg}");
        let msg = Plan::new(vec![Waypoint::world(f64::NAN, 0.0, 0.0)])
            .unwrap_err()
            .to_string();
        assert!(msg.contains("waypoint 0: position_m"), "{msg}");
    }

    #[test]
    fn where_a_goal_needs_the_hand_to_rest_is_its_next_grip_else_its_nearest_waypoint() {
        let state = state_with(Vector3::new(1.0, 0.0, 0.0));
        let box_id = ObjectId::new("box");
        let here = Vector3::zeros();
        // No plan: the goal's object, a metre away.
        let mut straight = PlanTracker::new();
        let d = straight
            .rest_distance_m(&state, &box_id, &here, false)
            .unwrap();
        assert!((d - 1.0).abs() < 1e-12, "{d}");
        // Putting something onto it: 20 cm above its middle is at it; 20 cm below is not.
        let above = Vector3::new(1.0, 0.01, 0.2);
        let d = straight
            .rest_distance_m(&state, &box_id, &above, true)
            .unwrap();
        assert!((d - 0.01).abs() < 1e-12, "{d}");
        let below = Vector3::new(1.0, 0.01, -0.2);
        let d = straight
            .rest_distance_m(&state, &box_id, &below, true)
            .unwrap();
        assert!(
            (d - (0.2f64.powi(2) + 0.01f64.powi(2)).sqrt()).abs() < 1e-12,
            "{d}"
        );
        // A grasp ahead: its waypoint, past the nearer via-point.
        let grasp = Waypoint {
            gripper: Some(Gripper::Closed),
            ..Waypoint::world(0.0, 0.5, 0.0)
        };
        let mut pick = PlanTracker::new();
        pick.set_plan(Some(
            Plan::new(vec![Waypoint::world(0.0, 0.1, 0.0), grasp]).unwrap(),
        ));
        let d = pick.rest_distance_m(&state, &box_id, &here, false).unwrap();
        assert!((d - 0.5).abs() < 1e-12, "{d}");
        // No grip ahead (the strokes of a wipe): the nearest waypoint left.
        let mut wipe = PlanTracker::new();
        wipe.set_plan(Some(
            Plan::new(vec![
                Waypoint::world(0.3, 0.0, 0.0),
                Waypoint::world(0.02, 0.0, 0.0),
                Waypoint::world(0.3, 0.0, 0.0),
            ])
            .unwrap(),
        ));
        let d = wipe.rest_distance_m(&state, &box_id, &here, false).unwrap();
        assert!((d - 0.02).abs() < 1e-12, "{d}");
    }
}
