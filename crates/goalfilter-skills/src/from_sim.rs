//! The simulator's world as a skill sees it. A real robot's backend builds the same
//! [`SkillScene`] from its own object models and perception.

use goalfilter_sim::TraceStep;
use goalfilter_sim::World;

use crate::api::{SkillJoint, SkillObject, SkillScene};
use crate::demonstration::EpisodeSample;

impl SkillScene {
    /// The world's current state: every object's pose, size, affordances and joint (handle at
    /// the joint's current value), the end effector, the gripper and the object it holds (a door's handle is not held).
    pub fn from_world(world: &World) -> Self {
        let objects = world
            .scene()
            .objects
            .iter()
            .zip(world.objects())
            .map(|(o, r)| SkillObject {
                id: o.id.clone(),
                world_from_object: r.world_from_object,
                size_m: o.size_m,
                affordances: o.affordances,
                joint: o.joint.as_ref().map(|j| SkillJoint {
                    kind: j.kind,
                    axis: j.axis.into_inner(),
                    origin_m: j.origin_m,
                    lower: j.lower,
                    upper: j.upper,
                    value: r.joint_value,
                    handle_m: j.handle_at(r.joint_value),
                }),
            })
            .collect();
        Self {
            objects,
            world_from_ee: world.world_from_ee(),
            gripper: world.gripper(),
            held: match world.held() {
                goalfilter_sim::Held::Object { index, .. } => {
                    Some(world.scene().objects[index].id.clone())
                }
                _ => None,
            },
        }
    }

    /// The object with this id.
    pub fn object(&self, id: &goalfilter_core::ObjectId) -> Option<&SkillObject> {
        self.objects.iter().find(|o| &o.id == id)
    }
}

impl From<&TraceStep> for EpisodeSample {
    /// One step of the simulator's scripted operator, traced on the goal's anchor object.
    fn from(s: &TraceStep) -> Self {
        Self {
            t: s.t,
            world_from_ee: s.world_from_ee,
            gripper: s.gripper,
            human: s.twist,
            world_from_anchor: s.world_from_object,
        }
    }
}
