//! The scene: what the robot perceives. Objects with poses, sizes, affordances and joints, the
//! robot's home pose and its workspace. Loaded from TOML (`scene_file`), validated once, then
//! read-only; the moving state lives in [`crate::world::World`].
//!
//! Frames: the world's z is up, the robot's base is at the origin, the table top is near z = 0.
//! An object's frame sits at the centre of its box (or cylinder), turned by its yaw; joint axes,
//! hinge origins and handles are given in that frame.

use std::time::Duration;

use nalgebra::{Unit, UnitQuaternion, Vector3};

pub use goalfilter_core::facts::{Affordances, JointKind, ObjectKind, Shape};
use goalfilter_core::{JointState, ObjectId, ObjectState, Pose};

/// A door's hinge or a drawer's slide, in its object's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Hinge or slide.
    pub kind: JointKind,
    /// Rotation axis (right-hand rule: positive values open) or slide direction.
    pub axis: Unit<Vector3<f64>>,
    /// A point on the hinge line (unused by slides), metres.
    pub origin_m: Vector3<f64>,
    /// Closed end of the range (rad or m).
    pub lower: f64,
    /// Open end of the range (rad or m).
    pub upper: f64,
    /// The value the scene starts with (rad or m).
    pub initial: f64,
    /// Where the handle is when the joint is at zero, metres.
    pub handle_m: Vector3<f64>,
}

impl Joint {
    /// The handle's position in the object's frame at joint value `value`.
    pub fn handle_at(&self, value: f64) -> Vector3<f64> {
        match self.kind {
            JointKind::Revolute => {
                let turn = UnitQuaternion::from_axis_angle(&self.axis, value);
                self.origin_m + turn * (self.handle_m - self.origin_m)
            }
            JointKind::Prismatic => self.handle_m + self.axis.into_inner() * value,
        }
    }

    /// Where the moving part (a door's panel, a drawer) is at `value`, relative to where it is at
    /// zero, in the object's frame: a marker on it at `object_from_marker` (given at zero) is at
    /// `part_pose(value).compose(&object_from_marker)`.
    pub fn part_pose(&self, value: f64) -> Pose {
        match self.kind {
            JointKind::Revolute => {
                let turn = UnitQuaternion::from_axis_angle(&self.axis, value);
                Pose {
                    position_m: self.origin_m - turn * self.origin_m,
                    orientation: turn,
                }
            }
            JointKind::Prismatic => Pose {
                position_m: self.axis.into_inner() * value,
                orientation: UnitQuaternion::identity(),
            },
        }
    }

    /// How far open `value` is: 0 closed, 1 fully open.
    pub fn fraction_open(&self, value: f64) -> f64 {
        ((value - self.lower) / (self.upper - self.lower)).clamp(0.0, 1.0)
    }

    /// `value` in the unit people read: degrees for hinges, centimetres for slides.
    pub fn readable(&self, value: f64) -> (f64, &'static str) {
        match self.kind {
            JointKind::Revolute => (value.to_degrees(), "degrees"),
            JointKind::Prismatic => (value * 100.0, "cm"),
        }
    }
}

/// A fiducial marker's id: an AprilTag 36h11 code, 0 to [`MarkerId::COUNT`] − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MarkerId(pub u16);

impl MarkerId {
    /// How many ids the 36h11 family has.
    pub const COUNT: u16 = 587;
}

impl std::fmt::Display for MarkerId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A printed square marker stuck on an object, for cameras to find it by.
///
/// Its frame is at the centre of the tag's black square, x to the right and y up as printed,
/// z out of the printed face (the frame `goalfilter-perception` measures tags in).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Its id.
    pub id: MarkerId,
    /// The side of its black square, metres (what a printed tag's size means).
    pub size_m: f64,
    /// Where it is on the object, in the object's frame. For a marker on the moving part of a
    /// door or drawer ([`Marker::moving`]), where it is with the joint at zero.
    pub object_from_marker: Pose,
    /// On the joint's moving part (a door's panel, a drawer's front) rather than the body: it
    /// turns or slides with the joint, so it tells the joint's value.
    pub moving: bool,
}

/// One perceived object.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Its id, as goals name it.
    pub id: ObjectId,
    /// What a detector would call it, e.g. "coffee pot".
    pub label: String,
    /// Other names people use for it.
    pub aliases: Vec<String>,
    /// Rigid, fixture or articulated.
    pub kind: ObjectKind,
    /// Box or cylinder.
    pub shape: Shape,
    /// Where it starts: the centre of its solid, turned by its yaw.
    pub world_from_object: Pose,
    /// Extents (x, y, z), metres; a cylinder's diameter is `x`.
    pub size_m: Vector3<f64>,
    /// What can be done with it.
    pub affordances: Affordances,
    /// Its joint, for articulated objects.
    pub joint: Option<Joint>,
    /// The markers stuck on it, if a camera is to find it.
    pub markers: Vec<Marker>,
}

impl SceneObject {
    /// What is perceived of it placed at `world_from_object` with its joint (if it has one) at
    /// `joint_value` (rad or m; `None` for the scene's initial value), seen at `seen_at`.
    pub fn perceived(
        &self,
        world_from_object: Pose,
        joint_value: Option<f64>,
        seen_at: Duration,
    ) -> ObjectState {
        let joint = self.joint.as_ref().map(|j| {
            let value = joint_value.unwrap_or(j.initial);
            JointState {
                kind: j.kind,
                axis: j.axis.into_inner(),
                origin_m: j.origin_m,
                lower: j.lower,
                upper: j.upper,
                value,
                handle_m: j.handle_at(value),
            }
        });
        ObjectState {
            id: self.id.clone(),
            world_from_object,
            kind: self.kind,
            shape: self.shape,
            size_m: self.size_m,
            affordances: self.affordances,
            joint,
            seen_at,
        }
    }

    /// Half its extents, metres.
    pub fn half_size_m(&self) -> Vector3<f64> {
        self.size_m / 2.0
    }

    /// True when the world point's horizontal position lies over the object's footprint, grown by
    /// `margin_m` on every side, for the object placed at `world_from_object`.
    pub fn footprint_contains(
        &self,
        world_from_object: &Pose,
        point_m: &Vector3<f64>,
        margin_m: f64,
    ) -> bool {
        let local =
            world_from_object.orientation.inverse() * (point_m - world_from_object.position_m);
        let half = self.half_size_m();
        match self.shape {
            Shape::Box => local.x.abs() <= half.x + margin_m && local.y.abs() <= half.y + margin_m,
            Shape::Cylinder => local.xy().norm() <= half.x + margin_m,
        }
    }

    /// The radius of the smallest vertical cylinder around the object's axis holding its footprint.
    pub fn footprint_radius_m(&self) -> f64 {
        let half = self.half_size_m();
        match self.shape {
            Shape::Box => half.xy().norm(),
            Shape::Cylinder => half.x,
        }
    }
}

/// An axis-aligned box in the world, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Lowest corner.
    pub min_m: Vector3<f64>,
    /// Highest corner.
    pub max_m: Vector3<f64>,
}

impl Workspace {
    /// True when the point lies inside (boundary included).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.min_m[i] && p[i] <= self.max_m[i])
    }

    /// The nearest point inside.
    pub fn clamp(&self, p: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            p.x.clamp(self.min_m.x, self.max_m.x),
            p.y.clamp(self.min_m.y, self.max_m.y),
            p.z.clamp(self.min_m.z, self.max_m.z),
        )
    }
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Short name, e.g. "kitchen".
    pub name: String,
    /// One or two sentences for people.
    pub description: String,
    /// True for scenes no starter skill was written for (the study's scene 3).
    pub out_of_distribution: bool,
    /// Where the end effector starts.
    pub home: Pose,
    /// Where the end effector may go.
    pub workspace: Workspace,
    /// The objects, in file order.
    pub objects: Vec<SceneObject>,
}

impl Scene {
    /// The object with this id.
    pub fn object(&self, id: &ObjectId) -> Option<&SceneObject> {
        self.objects.iter().find(|o| &o.id == id)
    }

    /// Where the object with this id sits in [`Scene::objects`].
    pub fn index_of(&self, id: &ObjectId) -> Option<usize> {
        self.objects.iter().position(|o| &o.id == id)
    }

    /// Every object id, comma-separated, for messages that name an id the scene lacks.
    pub fn object_ids(&self) -> String {
        self.objects
            .iter()
            .map(|o| o.id.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_moving_part_carries_its_handle_as_the_handle_rule_does() {
        for (kind, axis) in [
            (JointKind::Revolute, Vector3::new(0.0, -1.0, 0.0)),
            (JointKind::Prismatic, Vector3::new(-1.0, 0.0, 0.0)),
        ] {
            let joint = Joint {
                kind,
                axis: Unit::new_normalize(axis),
                origin_m: Vector3::new(-0.15, 0.0, -0.15),
                lower: 0.0,
                upper: 1.2,
                initial: 0.0,
                handle_m: Vector3::new(-0.17, 0.02, 0.11),
            };
            for value in [0.0, 0.3, 1.1] {
                let carried = joint.part_pose(value).transform_point_m(&joint.handle_m);
                assert!(
                    (carried - joint.handle_at(value)).norm() < 1e-12,
                    "{kind:?} at {value}"
                );
            }
        }
    }
}
