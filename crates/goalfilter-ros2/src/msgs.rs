//! The messages the bridge sends and reads, as plain structs, each with its CDR encoding.
//! Field names are ROS's; units are ROS's (metres, radians, seconds, REP 103). Every type's
//! layout follows its description in [`crate::types`], and `tests/cdr.rs` checks both against
//! payloads an independent implementation wrote.

use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;

/// A ROS message: its full type name, and its fields in CDR.
pub trait Message: Sized {
    /// `pkg/msg/Name`.
    const TYPE_NAME: &'static str;

    /// Writes the fields (not the header) after what `w` holds.
    fn write(&self, w: &mut CdrWriter);

    /// Reads the fields.
    ///
    /// # Errors
    /// [`crate::Ros2Error::Decode`] for bytes that are not this message.
    fn read(r: &mut CdrReader<'_>) -> Result<Self>;

    /// The whole payload: header and fields, in `w`'s buffer.
    fn encode<'w>(&self, w: &'w mut CdrWriter) -> &'w [u8] {
        w.begin();
        self.write(w);
        w.bytes()
    }

    /// A message from a whole payload.
    ///
    /// # Errors
    /// [`crate::Ros2Error::Decode`] for bytes that are not this message.
    fn decode(payload: &[u8]) -> Result<Self> {
        Self::read(&mut CdrReader::new(payload, Self::TYPE_NAME)?)
    }
}

/// `builtin_interfaces/msg/Time` (and `Duration`, which has the same fields).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past them, below 10^9.
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds since the Unix epoch (ROS stamps are wall-clock time).
    pub fn from_unix_ns(ns: i64) -> Self {
        Self {
            sec: i32::try_from(ns.div_euclid(1_000_000_000)).unwrap_or(i32::MAX),
            nanosec: u32::try_from(ns.rem_euclid(1_000_000_000)).unwrap_or(0),
        }
    }

    /// As seconds.
    pub fn as_secs_f64(self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    fn write(self, w: &mut CdrWriter) {
        w.i32(self.sec).u32(self.nanosec);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            sec: r.i32()?,
            nanosec: r.u32()?,
        })
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Header {
    /// When.
    pub stamp: Time,
    /// In which frame.
    pub frame_id: String,
}

impl Header {
    fn write(&self, w: &mut CdrWriter) {
        self.stamp.write(w);
        w.string(&self.frame_id);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            stamp: Time::read(r)?,
            frame_id: r.string()?,
        })
    }
}

/// `geometry_msgs/msg/Vector3` (and `Point`, which has the same fields).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vector3 {
    fn write(self, w: &mut CdrWriter) {
        w.f64(self.x).f64(self.y).f64(self.z);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            x: r.f64()?,
            y: r.f64()?,
            z: r.f64()?,
        })
    }
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

impl Quaternion {
    fn write(self, w: &mut CdrWriter) {
        w.f64(self.x).f64(self.y).f64(self.z).f64(self.w);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            x: r.f64()?,
            y: r.f64()?,
            z: r.f64()?,
            w: r.f64()?,
        })
    }
}

/// `geometry_msgs/msg/Pose` (and `Transform`: translation and rotation).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pose {
    /// Where.
    pub position: Vector3,
    /// Which way.
    pub orientation: Quaternion,
}

impl Pose {
    fn write(self, w: &mut CdrWriter) {
        self.position.write(w);
        self.orientation.write(w);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            position: Vector3::read(r)?,
            orientation: Quaternion::read(r)?,
        })
    }
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseStamped {
    /// When and in which frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

impl Message for PoseStamped {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/PoseStamped";

    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        self.pose.write(w);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            header: Header::read(r)?,
            pose: Pose::read(r)?,
        })
    }
}

/// `geometry_msgs/msg/TwistStamped`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TwistStamped {
    /// When and in which frame.
    pub header: Header,
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

impl Message for TwistStamped {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/TwistStamped";

    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        self.linear.write(w);
        self.angular.write(w);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            header: Header::read(r)?,
            linear: Vector3::read(r)?,
            angular: Vector3::read(r)?,
        })
    }
}

/// `geometry_msgs/msg/TransformStamped`: `child_frame_id`'s pose in `header.frame_id`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TransformStamped {
    /// When, and the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// Translation and rotation.
    pub transform: Pose,
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

/// The fewest bytes a `TransformStamped` takes (stamp, two empty strings, seven doubles).
const TRANSFORM_MIN_BYTES: usize = 8 + 5 + 5 + 56;

impl Message for TfMessage {
    const TYPE_NAME: &'static str = "tf2_msgs/msg/TFMessage";

    fn write(&self, w: &mut CdrWriter) {
        w.len(self.transforms.len());
        for t in &self.transforms {
            t.header.write(w);
            w.string(&t.child_frame_id);
            t.transform.write(w);
        }
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let n = r.len(TRANSFORM_MIN_BYTES)?;
        let mut transforms = Vec::with_capacity(n);
        for _ in 0..n {
            transforms.push(TransformStamped {
                header: Header::read(r)?,
                child_frame_id: r.string()?,
                transform: Pose::read(r)?,
            });
        }
        Ok(Self { transforms })
    }
}

/// `sensor_msgs/msg/Joy`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Joy {
    /// When.
    pub header: Header,
    /// Axes, each in [−1, 1].
    pub axes: Vec<f32>,
    /// Buttons, 1 when pressed.
    pub buttons: Vec<i32>,
}

impl Message for Joy {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/Joy";

    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.len(self.axes.len());
        for a in &self.axes {
            w.f32(*a);
        }
        w.len(self.buttons.len());
        for b in &self.buttons {
            w.i32(*b);
        }
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let header = Header::read(r)?;
        let n = r.len(4)?;
        let axes = (0..n).map(|_| r.f32()).collect::<Result<_>>()?;
        let n = r.len(4)?;
        let buttons = (0..n).map(|_| r.i32()).collect::<Result<_>>()?;
        Ok(Self {
            header,
            axes,
            buttons,
        })
    }
}

/// `sensor_msgs/msg/JointState`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointState {
    /// When.
    pub header: Header,
    /// The joints' names.
    pub name: Vec<String>,
    /// Positions (rad or m).
    pub position: Vec<f64>,
    /// Velocities.
    pub velocity: Vec<f64>,
    /// Efforts.
    pub effort: Vec<f64>,
}

fn write_f64s(w: &mut CdrWriter, v: &[f64]) {
    w.len(v.len());
    for x in v {
        w.f64(*x);
    }
}

fn read_f64s(r: &mut CdrReader<'_>) -> Result<Vec<f64>> {
    let n = r.len(8)?;
    (0..n).map(|_| r.f64()).collect()
}

impl Message for JointState {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/JointState";

    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.len(self.name.len());
        for n in &self.name {
            w.string(n);
        }
        write_f64s(w, &self.position);
        write_f64s(w, &self.velocity);
        write_f64s(w, &self.effort);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let header = Header::read(r)?;
        let n = r.len(5)?;
        let name = (0..n).map(|_| r.string()).collect::<Result<_>>()?;
        Ok(Self {
            header,
            name,
            position: read_f64s(r)?,
            velocity: read_f64s(r)?,
            effort: read_f64s(r)?,
        })
    }
}

/// `std_msgs/msg/String`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

impl Message for StringMsg {
    const TYPE_NAME: &'static str = "std_msgs/msg/String";

    fn write(&self, w: &mut CdrWriter) {
        w.string(&self.data);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self { data: r.string()? })
    }
}

mod gripper;
mod image;
mod marker;

pub use gripper::{
    GetResultRequest, GetResultResponse, GoalId, GripperCommand, GripperResult, SendGoalRequest,
    SendGoalResponse, goal_status,
};
pub use image::{CompressedImage, Image};
pub use marker::{Color, Marker, MarkerArray, action, kind};
