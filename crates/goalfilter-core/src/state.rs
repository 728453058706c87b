//! What the controller perceives each tick: the robot and the objects, as a robot could sense them.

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

/// One perceived object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectState {
    /// Its id, as goals name it.
    pub id: ObjectId,
    /// Its pose in the world (for articulated objects, the body, not the moving part).
    pub world_from_object: Pose,
}

/// Everything one tick reads. Callers keep one value and update it in place, so ticks do not
/// allocate; objects may be added, removed or reordered between ticks (lookups are by id, cached).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PerceivedState {
    /// The robot.
    pub robot: RobotState,
    /// The objects in the scene.
    pub objects: Vec<ObjectState>,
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
