//! `visualization_msgs/msg/MarkerArray`, for RViz: Jazzy's `Marker` with every field, the
//! texture and mesh fields left empty.

use super::{Header, Message, Pose, Time, Vector3};
use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;

/// `std_msgs/msg/ColorRGBA`, each in [0, 1].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Color {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

impl Color {
    fn write(self, w: &mut CdrWriter) {
        w.f32(self.r).f32(self.g).f32(self.b).f32(self.a);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            r: r.f32()?,
            g: r.f32()?,
            b: r.f32()?,
            a: r.f32()?,
        })
    }
}

/// `Marker.type`: the shapes the bridge draws.
pub mod kind {
    /// A sphere.
    pub const SPHERE: i32 = 2;
    /// A line strip through `points`.
    pub const LINE_STRIP: i32 = 4;
    /// Text facing the viewer.
    pub const TEXT_VIEW_FACING: i32 = 9;
}

/// `Marker.action`.
pub mod action {
    /// Add or modify.
    pub const ADD: i32 = 0;
    /// Delete every marker.
    pub const DELETE_ALL: i32 = 3;
}

/// `visualization_msgs/msg/Marker` (Jazzy).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Marker {
    /// When and in which frame.
    pub header: Header,
    /// Namespace; with `id`, what the marker replaces.
    pub ns: String,
    /// Id in the namespace.
    pub id: i32,
    /// Shape ([`kind`]).
    pub kind: i32,
    /// [`action`].
    pub action: i32,
    /// Where.
    pub pose: Pose,
    /// Size, m (for a line strip, `x` is its width; for text, `z` its height).
    pub scale: Vector3,
    /// Colour.
    pub color: Color,
    /// How long it stays (zero: until replaced).
    pub lifetime: Time,
    /// Whether it moves with its frame.
    pub frame_locked: bool,
    /// A line strip's points.
    pub points: Vec<Vector3>,
    /// Per-point colours (empty: `color`).
    pub colors: Vec<Color>,
    /// Text, for a text marker.
    pub text: String,
}

impl Marker {
    fn write(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.string(&self.ns)
            .i32(self.id)
            .i32(self.kind)
            .i32(self.action);
        self.pose.write(w);
        self.scale.write(w);
        self.color.write(w);
        self.lifetime.write(w);
        w.bool(self.frame_locked);
        w.len(self.points.len());
        for p in &self.points {
            p.write(w);
        }
        w.len(self.colors.len());
        for c in &self.colors {
            c.write(w);
        }
        // texture_resource, texture (header, format, data), uv_coordinates: empty.
        w.string("");
        Header::default().write(w);
        w.string("").len(0).len(0);
        w.string(&self.text);
        // mesh_resource, mesh_file (filename, data), mesh_use_embedded_materials.
        w.string("").string("").len(0).bool(false);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let header = Header::read(r)?;
        let (ns, id, kind, action) = (r.string()?, r.i32()?, r.i32()?, r.i32()?);
        let pose = Pose::read(r)?;
        let scale = Vector3::read(r)?;
        let color = Color::read(r)?;
        let lifetime = Time::read(r)?;
        let frame_locked = r.bool()?;
        let n = r.len(24)?;
        let points = (0..n).map(|_| Vector3::read(r)).collect::<Result<_>>()?;
        let n = r.len(16)?;
        let colors = (0..n).map(|_| Color::read(r)).collect::<Result<_>>()?;
        let _texture_resource = r.string()?;
        let _texture_header = Header::read(r)?;
        let _format = r.string()?;
        let n = r.len(1)?;
        r.raw(n)?;
        let n = r.len(8)?;
        for _ in 0..n {
            r.f32()?;
            r.f32()?;
        }
        let text = r.string()?;
        let _mesh_resource = r.string()?;
        let _filename = r.string()?;
        let n = r.len(1)?;
        r.raw(n)?;
        let _embedded = r.bool()?;
        Ok(Self {
            header,
            ns,
            id,
            kind,
            action,
            pose,
            scale,
            color,
            lifetime,
            frame_locked,
            points,
            colors,
            text,
        })
    }
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

impl Message for MarkerArray {
    const TYPE_NAME: &'static str = "visualization_msgs/msg/MarkerArray";

    fn write(&self, w: &mut CdrWriter) {
        w.len(self.markers.len());
        for m in &self.markers {
            m.write(w);
        }
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        // A marker is at least its header, three ints, pose, scale, colour, lifetime … : 200 B.
        let n = r.len(200)?;
        let markers = (0..n).map(|_| Marker::read(r)).collect::<Result<_>>()?;
        Ok(Self { markers })
    }
}
