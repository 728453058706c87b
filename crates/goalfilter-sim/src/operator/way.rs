//! How the simulated operator would do a goal on its own: the scripted operator's path in a
//! copy of the world, compressed into waypoints with how long it stays at each, and the attempt
//! that follows them.

use std::time::Duration;

use crate::{Held, ScriptedOperator, Travel, World};
use goalfilter_core::compress::{CompressionConfig, TrajectorySample, compress, compress_indices};
use goalfilter_core::{Goal, Gripper, Pose, Waypoint};

#[derive(Debug, Clone)]
pub(super) struct Attempt {
    pub(super) goal: Goal,
    pub(super) waypoints: Vec<(Waypoint, Duration)>,
    pub(super) next: usize,
    pub(super) started: Duration,
    /// Closest it has come to the next waypoint, and when it last came closer.
    pub(super) best: (f64, Duration),
    /// When it arrived at the next waypoint (it may have to stay a while).
    pub(super) arrived: Option<Duration>,
    /// It starts over from where the hand is whenever its way is done and the goal does not
    /// hold (a press that stopped short of the switch's travel, a grasp that missed): people try
    /// again until they give up. A detour's partial way does not.
    pub(super) restarts: bool,
}

impl Attempt {
    /// Moves past the waypoints it has reached (and stayed at as long as it would): within
    /// 1 cm, or as close as it gets when something holds the hand (a door's handle keeps it on
    /// the door's arc): no progress for a second of its own driving (the time it watches the
    /// arm does not count). `gripper` becomes what the waypoints passed
    /// set. Where the gripper changes, it first stops until it sees the hand at rest there
    /// (`at_rest`, with `grips_at_rest`): true while it waits for that.
    pub(super) fn advance(
        &mut self,
        ee: &Pose,
        now: Duration,
        gripper: &mut Gripper,
        at_rest: bool,
    ) -> bool {
        while let Some((w, dwell)) = self.waypoints.get(self.next) {
            let distance = (w.position_m - ee.position_m).norm();
            if distance < self.best.0 - 1e-3 {
                self.best = (distance, now);
            }
            let turned = w
                .orientation
                .is_none_or(|q| q.angle_to(&ee.orientation) < 0.1);
            let stuck = now.saturating_sub(self.best.1) > Duration::from_secs(1);
            if !((distance < 0.01 && turned) || stuck) {
                return false;
            }
            if w.gripper.is_some_and(|g| g != *gripper) && !at_rest && !stuck {
                return true;
            }
            if let Some(g) = w.gripper {
                *gripper = g;
            }
            let arrived = *self.arrived.get_or_insert(now);
            if now.saturating_sub(arrived) < *dwell {
                return false;
            }
            self.next += 1;
            self.best = (f64::INFINITY, now);
            self.arrived = None;
        }
        false
    }
}

/// Whether `goal` needs its object in hand while it is done.
pub(super) fn needs_in_hand(goal: &Goal) -> bool {
    matches!(goal.action.as_str(), "place" | "stack" | "pour")
}

/// Whether the hand holds `goal`'s object in `world`.
pub(super) fn holds_object(world: &World, goal: &Goal) -> bool {
    let index = world.scene().index_of(&goal.object);
    matches!(world.held(), Held::Object { index: i, .. } if Some(i) == index)
}

/// How the operator would do `goal` from `world`'s state: the scripted operator's path,
/// compressed, with how long it stayed at each waypoint (pouring is holding a tilt).
pub(super) fn own_way(
    world: &World,
    goal: &Goal,
    travel: Travel,
) -> Option<Vec<(Waypoint, Duration)>> {
    let mut op = ScriptedOperator::new(world.clone());
    op.travel = travel;
    op.start_trace(0);
    op.achieve(goal).ok()?;
    let trace: Vec<TrajectorySample> = op
        .take_trace()
        .iter()
        .map(|s| TrajectorySample {
            t: s.t,
            world_from_ee: s.world_from_ee,
            gripper: s.gripper,
        })
        .collect();
    let cfg = CompressionConfig::default();
    let kept = compress_indices(&trace, &cfg).ok()?;
    let waypoints = compress(&trace, &cfg).ok()?;
    let still = |a: usize, b: usize| {
        let (p, q) = (&trace[a].world_from_ee, &trace[b].world_from_ee);
        (p.position_m - q.position_m).norm() < 1e-3 && p.orientation.angle_to(&q.orientation) < 0.01
    };
    Some(
        waypoints
            .into_iter()
            .zip(kept)
            .map(|(w, i)| {
                let mut first = i;
                while first > 0 && still(first - 1, i) {
                    first -= 1;
                }
                let mut last = i;
                while last + 1 < trace.len() && still(last + 1, i) {
                    last += 1;
                }
                (w, trace[last].t.saturating_sub(trace[first].t))
            })
            .collect(),
    )
}

/// The index of the last waypoint that changes the gripper (waypoints also state it where
/// nothing changes: the first and the last).
pub(super) fn last_grip_change(waypoints: &[(Waypoint, Duration)]) -> Option<usize> {
    let mut state = None;
    let mut last = None;
    for (i, (w, _)) in waypoints.iter().enumerate() {
        if let Some(g) = w.gripper {
            if state.is_some_and(|s| s != g) {
                last = Some(i);
            }
            state = Some(g);
        }
    }
    last
}
