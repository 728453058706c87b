//! The scene file's markers: `[[objects.markers]]` tables (or `markers = [{ … }]`), each with
//! an AprilTag 36h11 id, its size and its pose on the object, checked like the rest of the
//! file: unknown keys (by serde), ids outside the family, ids used twice in the scene,
//! non-finite numbers, sizes that are not positive, rotations given twice or not a unit
//! quaternion, and moving markers on objects without a joint are errors naming the file, the
//! line and the field.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Deserialize;
use toml::Spanned;

use goalfilter_core::Pose;

use crate::error::SimError;
use crate::scene::{Marker, MarkerId};
use crate::scene_file::Checker;

/// How far from 1 a quaternion's norm may be (a calibration printed to a few digits) before it
/// is refused rather than normalised.
const UNIT_TOLERANCE: f64 = 1e-3;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MarkerFile {
    id: i64,
    size_m: f64,
    #[serde(default)]
    object_from_marker: PoseFile,
    #[serde(default)]
    moving: bool,
}

/// A pose as files write it (the scene file's markers, the camera file's mount): a position and
/// at most one of roll–pitch–yaw (degrees, about the fixed x, y and z axes in that order, as
/// URDF's `rpy`) or a quaternion in ROS's order (x, y, z, w). Neither is no rotation.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFile {
    /// Translation, metres.
    #[serde(default)]
    pub position_m: [f64; 3],
    /// Roll, pitch and yaw, degrees.
    pub rpy_deg: Option<[f64; 3]>,
    /// A unit quaternion, (x, y, z, w); one printed to a few digits is normalised.
    pub quaternion_xyzw: Option<[f64; 4]>,
}

impl PoseFile {
    /// The pose.
    ///
    /// # Errors
    /// The key that is wrong (`position_m`, `rpy_deg` or `quaternion_xyzw`) and what is wrong
    /// with it: a number that is not finite, both rotations given, or a quaternion whose norm
    /// is not 1 within 10⁻³.
    pub fn to_pose(&self) -> Result<Pose, (&'static str, String)> {
        if !self.position_m.iter().all(|v| v.is_finite()) {
            return Err((
                "position_m",
                format!("{:?}: expected finite numbers", self.position_m),
            ));
        }
        let orientation = match (self.rpy_deg, self.quaternion_xyzw) {
            (Some(_), Some(_)) => {
                return Err((
                    "quaternion_xyzw",
                    "give rpy_deg or quaternion_xyzw, not both".to_owned(),
                ));
            }
            (Some(rpy), None) => {
                if !rpy.iter().all(|v| v.is_finite()) {
                    return Err(("rpy_deg", format!("{rpy:?}: expected finite numbers")));
                }
                let [r, p, y] = rpy.map(f64::to_radians);
                UnitQuaternion::from_euler_angles(r, p, y)
            }
            (None, Some(q)) => {
                let [x, y, z, w] = q;
                let raw = Quaternion::new(w, x, y, z);
                if !q.iter().all(|v| v.is_finite()) || (raw.norm() - 1.0).abs() > UNIT_TOLERANCE {
                    return Err((
                        "quaternion_xyzw",
                        format!("{q:?}: expected a unit quaternion (x, y, z, w)"),
                    ));
                }
                UnitQuaternion::from_quaternion(raw)
            }
            (None, None) => UnitQuaternion::identity(),
        };
        Ok(Pose {
            position_m: Vector3::from(self.position_m),
            orientation,
        })
    }
}

/// Checks one object's markers; problems go to `problems`, good markers are returned.
/// `seen` holds every marker id of the scene's earlier objects, with its object's id: a camera
/// that sees a tag must know whose it is, so an id is used once in a scene.
pub(crate) fn check_markers(
    check: &Checker<'_>,
    object: (usize, &str),
    has_joint: bool,
    markers: Vec<Spanned<MarkerFile>>,
    seen: &mut Vec<(MarkerId, String)>,
    problems: &mut Vec<SimError>,
) -> Vec<Marker> {
    let (i, object_id) = object;
    let mut out: Vec<Marker> = Vec::with_capacity(markers.len());
    for (k, spanned) in markers.into_iter().enumerate() {
        let at = spanned.span().start;
        let m = spanned.into_inner();
        let field = |f: &str| format!("objects[{i}] ({object_id}).markers[{k}].{f}");
        let before = problems.len();
        let id = match u16::try_from(m.id) {
            Ok(id) if id < MarkerId::COUNT => Some(MarkerId(id)),
            _ => {
                let last = MarkerId::COUNT - 1;
                problems.push(check.invalid(
                    at,
                    field("id"),
                    format!("{}: expected an AprilTag 36h11 id, 0 to {last}", m.id),
                ));
                None
            }
        };
        if let Some(id) = id {
            if let Some((_, other)) = seen.iter().find(|(n, _)| *n == id) {
                problems.push(check.invalid(
                    at,
                    field("id"),
                    format!("marker {id} is used twice (also on {other})"),
                ));
            } else {
                seen.push((id, object_id.to_owned()));
            }
        }
        if !(m.size_m.is_finite() && m.size_m > 0.0) {
            problems.push(check.invalid(
                at,
                field("size_m"),
                format!("{}: expected a positive size in metres", m.size_m),
            ));
        }
        let pose = match m.object_from_marker.to_pose() {
            Ok(pose) => Some(pose),
            Err((key, problem)) => {
                let f = field(&format!("object_from_marker.{key}"));
                problems.push(check.invalid(at, f, problem));
                None
            }
        };
        if m.moving && !has_joint {
            problems.push(check.invalid(
                at,
                field("moving"),
                "only a door's or drawer's marker moves: this object has no joint",
            ));
        }
        if let (Some(id), Some(object_from_marker), true) = (id, pose, problems.len() == before) {
            out.push(Marker {
                id,
                size_m: m.size_m,
                object_from_marker,
                moving: m.moving,
            });
        }
    }
    out
}
