//! What the controller perceives each tick: the robot and the objects, as a robot could sense them.

use std::time::Duration;

use nalgebra::Vector3;

use crate::facts::{Affordances, JointKind, ObjectKind, Shape};
use crate::geometry::Pose;
use crate::goal::ObjectId;
use crate::input::Gripper;

/// The robot's proprioceptive state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotState {
    /// End-effector pose in the world.
    pub world_from_ee: Pose,
    /// Gripper state as measured.
    pub gripper: Gripper,
}

/// A perceived joint: its model (from the scene file) and the value it is at; positions and
/// the axis in the object's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// Hinge or slide.
    pub kind: JointKind,
    /// Axis (positive values open).
    pub axis: Vector3<f64>,
    /// A point on the hinge line, metres.
    pub origin_m: Vector3<f64>,
    /// Closed limit (rad or m).
    pub lower: f64,
    /// Open limit (rad or m).
    pub upper: f64,
    /// Current value (rad or m).
    pub value: f64,
    /// Where the handle is now, metres.
    pub handle_m: Vector3<f64>,
}

/// One perceived object: where it is, and what the scene's model says it is.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectState {
    /// Its id, as goals name it.
    pub id: ObjectId,
    /// Its pose in the world (for articulated objects, the body, not the moving part).
    pub world_from_object: Pose,
    /// Rigid, fixture or articulated.
    pub kind: ObjectKind,
    /// Box or upright cylinder.
    pub shape: Shape,
    /// Its extents (x, y, z), metres; a cylinder's diameter is `x`.
    pub size_m: Vector3<f64>,
    /// What can be done with it.
    pub affordances: Affordances,
    /// Its joint, for articulated objects.
    pub joint: Option<JointState>,
    /// When it was seen, on the session's clock.
    pub seen_at: Duration,
}

impl ObjectState {
    /// A rigid object of no size and no affordances at `world_from_object`: what the tick needs
    /// of an object (where it is), for tests and workloads.
    pub fn at(id: ObjectId, world_from_object: Pose) -> Self {
        Self {
            id,
            world_from_object,
            kind: ObjectKind::Rigid,
            shape: Shape::Box,
            size_m: Vector3::zeros(),
            affordances: Affordances::default(),
            joint: None,
            seen_at: Duration::ZERO,
        }
    }
}

/// Everything one tick reads. Callers keep one value and update it in place, so ticks do not
/// allocate; objects may be added, removed or reordered between ticks (lookups are by id, cached).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PerceivedState {
    /// The robot.
    pub robot: RobotState,
    /// When the robot's state was measured, on the session's clock.
    pub robot_seen_at: Duration,
    /// The objects in the scene.
    pub objects: Vec<ObjectState>,
    /// The object in the gripper, if any (a door's handle is not held).
    pub held: Option<ObjectId>,
    /// The articulated object whose handle the gripper holds, if any.
    pub handle_held: Option<ObjectId>,
}

impl PerceivedState {
    /// Finds an object by id, trying the cached index first and refreshing it on a miss; O(1)
    /// while the scene's order is stable.
    #[inline]
    pub fn find_object(&self, id: &ObjectId, cache: &mut Option<usize>) -> Option<&ObjectState> {
        if let Some(o) = cache
            .and_then(|i| self.objects.get(i))
            .filter(|o| &o.id == id)
        {
            return Some(o);
        }
        let i = self.objects.iter().position(|o| &o.id == id);
        *cache = i;
        i.and_then(|i| self.objects.get(i))
    }
}
