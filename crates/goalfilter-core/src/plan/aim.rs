//! What the tick's loop over particles needs of one tracker: where its action points this tick,
//! and enough about the waypoint to tell, in that loop, whether the tracker must advance.
//!
//! [`PlanTracker::assistive_action`] is the reference: it resolves waypoints, advances past the
//! ones reached or passed and steers. It is also the slow path. [`PlanTracker::aim`] gives the
//! loop the numbers of the common case — the straight line, or a point waypoint without an
//! orientation whose next waypoint is a point too — cached until the waypoint, the gripper or
//! the pose of a frame's object changes (objects are seen at a camera's rate, the tick runs at
//! the arm's), so that a tick costs each planned particle a few comparisons. The loop steers
//! toward the aim exactly as `steer_through` does, and sends the particle to the slow path
//! whenever the reference would advance (or when the aim is not of the common case).

use nalgebra::Vector3;

use super::{Frame, PlanTracker, TrackerConfig, Waypoint, resolve};
use crate::geometry::Pose;
use crate::goal::ObjectId;
use crate::input::Gripper;
use crate::state::PerceivedState;

/// One particle's action this tick, as the loop over particles computes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Aim {
    /// The paper's straight line toward the goal's object, here.
    Straight(Vector3<f64>),
    /// Steer toward a plan's point waypoint, newly resolved.
    Waypoint(SteerAim),
    /// The same waypoint aim as this tracker gave last (its frames' objects did not move), to
    /// a caller that holds it.
    Unchanged,
    /// No action (a finished plan, or the goal's object is not perceived).
    Zero,
    /// Everything else (an orientation, a box, a frame not perceived, a waypoint to advance
    /// past): [`PlanTracker::assistive_action`] computes it.
    Slow,
}

/// The numbers of [`Aim::Waypoint`] (and of the straight line, which has no waypoint).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SteerAim {
    /// Where the action points, world, metres.
    pub(crate) target_m: Vector3<f64>,
    /// How far the hand goes on past the target without stopping (`steer_through`).
    pub(crate) beyond_m: f64,
    /// The waypoint's tolerance, squared, m²; negative for the straight line, which has none.
    pub(crate) tolerance_m2: f64,
    /// The gripper is as the waypoint expects: it may be advanced past once reached or passed.
    pub(crate) may_advance: bool,
    /// From the waypoint passed before to this one (zero when there is none), for the test
    /// that the hand is not behind the waypoint.
    pub(crate) back_m: Vector3<f64>,
    /// The next waypoint, world, metres.
    pub(crate) next_m: Vector3<f64>,
    /// `|next − target|²`, m²; negative when the waypoint cannot be skipped (switched off, the
    /// gripper is not as expected, or there is no next waypoint).
    pub(crate) next_gap_m2: f64,
}

impl SteerAim {
    /// The paper's straight line toward `target_m`: never reached, never skipped.
    pub(crate) fn straight(target_m: Vector3<f64>) -> Self {
        Self {
            target_m,
            beyond_m: 0.0,
            tolerance_m2: -1.0,
            may_advance: false,
            back_m: Vector3::zeros(),
            next_m: Vector3::zeros(),
            next_gap_m2: -1.0,
        }
    }
}

/// An [`Aim::Steer`] of a plan's waypoint and what it was computed from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct AimCache {
    current: usize,
    gripper: Gripper,
    /// The poses of the current and the next waypoint's frame objects (`None`: the world).
    frame_pose: Option<Pose>,
    next_pose: Option<Pose>,
    aim: SteerAim,
}

/// What one frame of a cached waypoint aim was: an object's pose, where that object was among
/// the scene's objects and its id's [`ObjectId::token`] (the plan keeps that id alive), or
/// the world ([`FrameCheck::WORLD`], which always holds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FrameCheck {
    slot: usize,
    token: usize,
    pose: Pose,
}

impl FrameCheck {
    /// The world frame, or no waypoint: nothing to check.
    pub(crate) const WORLD: Self = Self {
        slot: usize::MAX,
        token: 0,
        pose: Pose::IDENTITY,
    };

    /// Whether the frame is still where it was: the same object (by token) at the same slot,
    /// at the same pose. `false` says only that the tracker must look again.
    #[inline]
    pub(crate) fn holds(&self, objects: &[crate::state::ObjectState]) -> bool {
        self.token == 0
            || objects.get(self.slot).is_some_and(|o| {
                o.id.token() == self.token && same_pose(&o.world_from_object, &self.pose)
            })
    }

    /// The check for `wp`'s frame as `pose` (`None`: the world) says it was, found at `slot`.
    fn of(wp: &Waypoint, pose: Option<&Pose>, slot: Option<usize>) -> Option<Self> {
        match (&wp.frame, pose) {
            (Frame::World, None) => Some(Self::WORLD),
            (Frame::Object(id), Some(pose)) => Some(Self {
                slot: slot?,
                token: id.token(),
                pose: *pose,
            }),
            _ => None,
        }
    }
}

/// The pose of `wp`'s frame: `Some(None)` for the world, `None` when its object is not
/// perceived.
#[inline]
#[allow(clippy::option_option)] // The world, an object's pose, or not perceived.
fn frame_pose(
    wp: &Waypoint,
    state: &PerceivedState,
    cache: &mut Option<usize>,
) -> Option<Option<Pose>> {
    match &wp.frame {
        Frame::World => Some(None),
        Frame::Object(id) => state
            .find_object(id, cache)
            .map(|o| Some(o.world_from_object)),
    }
}

/// True when `wp`'s frame is where `cached` says (`None`: the world frame).
#[inline]
fn same_frame(
    wp: &Waypoint,
    state: &PerceivedState,
    cache: &mut Option<usize>,
    cached: Option<&Pose>,
) -> bool {
    match (&wp.frame, cached) {
        (Frame::World, None) => true,
        (Frame::Object(id), Some(pose)) => state
            .find_object(id, cache)
            .is_some_and(|o| same_pose(&o.world_from_object, pose)),
        _ => false,
    }
}

/// The same pose, number for number (NaN is never the same).
#[inline]
#[allow(clippy::needless_bitwise_bool)] // Seven tests, no jumps.
fn same_pose(a: &Pose, b: &Pose) -> bool {
    let (p, q) = (&a.position_m, &b.position_m);
    let (r, s) = (&a.orientation.coords, &b.orientation.coords);
    (p.x == q.x)
        & (p.y == q.y)
        & (p.z == q.z)
        & (r.x == s.x)
        & (r.y == s.y)
        & (r.z == s.z)
        & (r.w == s.w)
}

impl PlanTracker {
    /// Where in the scene's objects the goal's object was found last (a hint).
    #[inline]
    pub(crate) fn goal_object_slot(&self) -> Option<usize> {
        self.goal_object_cache
    }

    /// What the cached waypoint aim was computed from, its frame's and the next waypoint's
    /// frame's, for a caller that checks them itself: while both hold and the gripper and the
    /// current waypoint stay as they are, [`PlanTracker::aim`] gives [`Aim::Unchanged`].
    /// `None` when no aim is cached.
    pub(crate) fn frame_checks(&self) -> Option<[FrameCheck; 2]> {
        let c = self.aim_cache.as_ref()?;
        let waypoints = &self.plan.as_ref()?.waypoints;
        if c.current != self.current {
            return None;
        }
        let here = FrameCheck::of(
            waypoints.get(self.current)?,
            c.frame_pose.as_ref(),
            self.frame_cache,
        )?;
        let next = match waypoints.get(self.current + 1) {
            Some(n) => FrameCheck::of(n, c.next_pose.as_ref(), self.next_frame_cache)?,
            None => FrameCheck::WORLD,
        };
        // Consecutive waypoints in one object's frame (an approach, then the grasp) are one
        // check: the first holding, so does the second.
        let next = if next == here {
            FrameCheck::WORLD
        } else {
            next
        };
        Some([here, next])
    }

    /// This tick's [`Aim`] for a goal done at `goal_object`; `cfg` must be the one
    /// [`PlanTracker::assistive_action`] is given. With `known` (the caller holds the last
    /// waypoint aim this tracker gave), an aim that did not change is [`Aim::Unchanged`].
    /// Allocates nothing.
    #[inline]
    pub(crate) fn aim(
        &mut self,
        state: &PerceivedState,
        goal_object: &ObjectId,
        cfg: &TrackerConfig,
        known: bool,
    ) -> Aim {
        let Some(plan) = &self.plan else {
            return match state.find_object(goal_object, &mut self.goal_object_cache) {
                Some(o) => Aim::Straight(o.world_from_object.position_m),
                None => Aim::Zero,
            };
        };
        let Some(wp) = plan.waypoints.get(self.current) else {
            return Aim::Zero;
        };
        let next = plan.waypoints.get(self.current + 1);
        let gripper = state.robot.gripper;
        // The aim of this waypoint holds while the gripper and its frames' objects stay put.
        if let Some(c) = &self.aim_cache
            && c.current == self.current
            && c.gripper == gripper
            && same_frame(wp, state, &mut self.frame_cache, c.frame_pose.as_ref())
            && next.is_none_or(|n| {
                same_frame(n, state, &mut self.next_frame_cache, c.next_pose.as_ref())
            })
        {
            return if known {
                Aim::Unchanged
            } else {
                Aim::Waypoint(c.aim)
            };
        }
        if !wp.is_point() || wp.orientation.is_some() || next.is_some_and(|n| !n.is_point()) {
            return Aim::Slow;
        }
        let Some(frame) = frame_pose(wp, state, &mut self.frame_cache) else {
            return Aim::Slow;
        };
        let next_pose = match next {
            Some(n) => match frame_pose(n, state, &mut self.next_frame_cache) {
                Some(pose) => pose,
                None => return Aim::Slow,
            },
            None => None,
        };
        let ee_m = state.robot.world_from_ee.position_m;
        // Point waypoints whose frames are perceived: resolving cannot fail.
        let Some((target_m, _)) = resolve(wp, state, &mut self.frame_cache, &ee_m) else {
            return Aim::Slow;
        };
        let next_m = match next {
            Some(n) => match resolve(n, state, &mut self.next_frame_cache, &ee_m) {
                Some((at, _)) => Some(at),
                None => return Aim::Slow,
            },
            None => None,
        };
        let may_advance = wp.gripper.is_none_or(|g| g == gripper);
        let aim = SteerAim {
            target_m,
            beyond_m: match next_m {
                Some(n) if cfg.blend_through && may_advance => (n - target_m).norm(),
                _ => 0.0,
            },
            tolerance_m2: wp.tolerance_m * wp.tolerance_m,
            may_advance,
            back_m: self
                .previous_m
                .map_or_else(Vector3::zeros, |p| target_m - p),
            next_m: next_m.unwrap_or_else(Vector3::zeros),
            next_gap_m2: match next_m {
                Some(n) if cfg.skip_passed && may_advance => (n - target_m).norm_squared(),
                _ => -1.0,
            },
        };
        self.aim_cache = Some(AimCache {
            current: self.current,
            gripper,
            frame_pose: frame,
            next_pose,
            aim,
        });
        Aim::Waypoint(aim)
    }
}
