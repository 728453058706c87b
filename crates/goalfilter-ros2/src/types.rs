//! The ROS 2 types the bridge speaks, described field by field, and their REP-2016 type hashes
//! (`RIHS01_…`), which `rmw_zenoh` puts in every key expression: a publisher and a subscriber
//! meet only when name, type and hash agree, so a wrong hash is silence.
//!
//! REP 2016 hashes a canonical JSON form of the type's description and of every type it refers
//! to, in turn (sorted by name): field names, a numeric type id (the base type, plus 48 for a
//! fixed array, 96 for a bounded and 144 for an unbounded sequence), capacities and the nested
//! type's name, with Python's `json.dumps` separators. A service is a synthetic type of its
//! request, response and event messages. The descriptions here are written from the `.msg`
//! definitions of ROS 2 Jazzy; `tests/type_hashes.rs` checks every hash against the value ROS
//! itself prints (and `rosbags`, an independent implementation, computes).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::LazyLock;

use sha2::{Digest, Sha256};

/// A field's base type (REP 2016's `FieldType` ids).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Base {
    /// Another message, by its full name.
    Nested(&'static str),
    /// `int8`.
    I8,
    /// `uint8`.
    U8,
    /// `int32`.
    I32,
    /// `uint32`.
    U32,
    /// `int64`.
    I64,
    /// `float32`.
    F32,
    /// `float64`.
    F64,
    /// `bool`.
    Bool,
    /// `string` (unbounded).
    Str,
}

impl Base {
    fn id(self) -> u32 {
        match self {
            Self::Nested(_) => 1,
            Self::I8 => 2,
            Self::U8 => 3,
            Self::I32 => 6,
            Self::U32 => 7,
            Self::I64 => 8,
            Self::F32 => 10,
            Self::F64 => 11,
            Self::Bool => 15,
            Self::Str => 17,
        }
    }
}

/// How many of the base type a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Count {
    /// One.
    One,
    /// A fixed array of this many.
    Array(u32),
    /// A sequence of at most this many.
    Bounded(u32),
    /// A sequence of any length.
    Unbounded,
}

/// One field of a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    /// Its name.
    pub name: &'static str,
    /// Its base type.
    pub base: Base,
    /// How many.
    pub count: Count,
}

const fn one(name: &'static str, base: Base) -> Field {
    Field {
        name,
        base,
        count: Count::One,
    }
}

const fn seq(name: &'static str, base: Base) -> Field {
    Field {
        name,
        base,
        count: Count::Unbounded,
    }
}

/// A message type: its full name (`pkg/msg/Name`) and fields.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeDef {
    /// The full name.
    pub name: String,
    /// The fields, in order.
    pub fields: Vec<Field>,
}

fn def(name: &str, fields: &[Field]) -> TypeDef {
    TypeDef {
        name: name.to_owned(),
        fields: fields.to_vec(),
    }
}

const TIME: &str = "builtin_interfaces/msg/Time";
const HEADER: &str = "std_msgs/msg/Header";
const VECTOR3: &str = "geometry_msgs/msg/Vector3";
const POINT: &str = "geometry_msgs/msg/Point";
const QUATERNION: &str = "geometry_msgs/msg/Quaternion";
const POSE: &str = "geometry_msgs/msg/Pose";
const UUID: &str = "unique_identifier_msgs/msg/UUID";

fn xyz(name: &str) -> TypeDef {
    use Base::F64;
    def(name, &[one("x", F64), one("y", F64), one("z", F64)])
}

/// The basic, geometry, tf and sensor messages.
fn messages() -> Vec<TypeDef> {
    use Base::{F32, F64, I32, Nested, Str, U8, U32};
    let header = [one("stamp", Nested(TIME)), one("frame_id", Str)];
    vec![
        def(TIME, &[one("sec", I32), one("nanosec", U32)]),
        def(
            "builtin_interfaces/msg/Duration",
            &[one("sec", I32), one("nanosec", U32)],
        ),
        def(HEADER, &header),
        def("std_msgs/msg/String", &[one("data", Str)]),
        def(
            "std_msgs/msg/ColorRGBA",
            &[one("r", F32), one("g", F32), one("b", F32), one("a", F32)],
        ),
        xyz(VECTOR3),
        xyz(POINT),
        def(
            QUATERNION,
            &[one("x", F64), one("y", F64), one("z", F64), one("w", F64)],
        ),
        def(
            POSE,
            &[
                one("position", Nested(POINT)),
                one("orientation", Nested(QUATERNION)),
            ],
        ),
        def(
            "geometry_msgs/msg/PoseStamped",
            &[one("header", Nested(HEADER)), one("pose", Nested(POSE))],
        ),
        def(
            "geometry_msgs/msg/Twist",
            &[
                one("linear", Nested(VECTOR3)),
                one("angular", Nested(VECTOR3)),
            ],
        ),
        def(
            "geometry_msgs/msg/TwistStamped",
            &[
                one("header", Nested(HEADER)),
                one("twist", Nested("geometry_msgs/msg/Twist")),
            ],
        ),
        def(
            "geometry_msgs/msg/Transform",
            &[
                one("translation", Nested(VECTOR3)),
                one("rotation", Nested(QUATERNION)),
            ],
        ),
        def(
            "geometry_msgs/msg/TransformStamped",
            &[
                one("header", Nested(HEADER)),
                one("child_frame_id", Str),
                one("transform", Nested("geometry_msgs/msg/Transform")),
            ],
        ),
        def(
            "tf2_msgs/msg/TFMessage",
            &[seq(
                "transforms",
                Nested("geometry_msgs/msg/TransformStamped"),
            )],
        ),
        def(
            "sensor_msgs/msg/Joy",
            &[
                one("header", Nested(HEADER)),
                seq("axes", F32),
                seq("buttons", I32),
            ],
        ),
        def(
            "sensor_msgs/msg/Image",
            &[
                one("header", Nested(HEADER)),
                one("height", U32),
                one("width", U32),
                one("encoding", Str),
                one("is_bigendian", U8),
                one("step", U32),
                seq("data", U8),
            ],
        ),
        def(
            "sensor_msgs/msg/JointState",
            &[
                one("header", Nested(HEADER)),
                seq("name", Str),
                seq("position", F64),
                seq("velocity", F64),
                seq("effort", F64),
            ],
        ),
    ]
}

/// RViz's markers.
fn markers() -> Vec<TypeDef> {
    use Base::{Bool, F32, I32, Nested, Str, U8};
    vec![
        def(
            "sensor_msgs/msg/CompressedImage",
            &[
                one("header", Nested(HEADER)),
                one("format", Str),
                seq("data", U8),
            ],
        ),
        def(
            "visualization_msgs/msg/UVCoordinate",
            &[one("u", F32), one("v", F32)],
        ),
        def(
            "visualization_msgs/msg/MeshFile",
            &[one("filename", Str), seq("data", U8)],
        ),
        def(
            "visualization_msgs/msg/Marker",
            &[
                one("header", Nested(HEADER)),
                one("ns", Str),
                one("id", I32),
                one("type", I32),
                one("action", I32),
                one("pose", Nested(POSE)),
                one("scale", Nested(VECTOR3)),
                one("color", Nested("std_msgs/msg/ColorRGBA")),
                one("lifetime", Nested("builtin_interfaces/msg/Duration")),
                one("frame_locked", Bool),
                seq("points", Nested(POINT)),
                seq("colors", Nested("std_msgs/msg/ColorRGBA")),
                one("texture_resource", Str),
                one("texture", Nested("sensor_msgs/msg/CompressedImage")),
                seq(
                    "uv_coordinates",
                    Nested("visualization_msgs/msg/UVCoordinate"),
                ),
                one("text", Str),
                one("mesh_resource", Str),
                one("mesh_file", Nested("visualization_msgs/msg/MeshFile")),
                one("mesh_use_embedded_materials", Bool),
            ],
        ),
        def(
            "visualization_msgs/msg/MarkerArray",
            &[seq("markers", Nested("visualization_msgs/msg/Marker"))],
        ),
    ]
}

/// The actions' messages (the gripper's, and the tutorial's Fibonacci, whose published hashes
/// check how actions are hashed).
fn action_messages() -> Vec<TypeDef> {
    use Base::{Bool, F64, I32, I64, Nested, U8};
    let gripper_state = [
        one("position", F64),
        one("effort", F64),
        one("stalled", Bool),
        one("reached_goal", Bool),
    ];
    vec![
        def(
            UUID,
            &[Field {
                name: "uuid",
                base: U8,
                count: Count::Array(16),
            }],
        ),
        def(
            "service_msgs/msg/ServiceEventInfo",
            &[
                one("event_type", U8),
                one("stamp", Nested(TIME)),
                Field {
                    name: "client_gid",
                    base: U8,
                    count: Count::Array(16),
                },
                one("sequence_number", I64),
            ],
        ),
        def(
            "control_msgs/msg/GripperCommand",
            &[one("position", F64), one("max_effort", F64)],
        ),
        def(
            "control_msgs/action/GripperCommand_Goal",
            &[one("command", Nested("control_msgs/msg/GripperCommand"))],
        ),
        def("control_msgs/action/GripperCommand_Result", &gripper_state),
        def(
            "control_msgs/action/GripperCommand_Feedback",
            &gripper_state,
        ),
        def(
            "control_msgs/action/GripperCommand_FeedbackMessage",
            &[
                one("goal_id", Nested(UUID)),
                one(
                    "feedback",
                    Nested("control_msgs/action/GripperCommand_Feedback"),
                ),
            ],
        ),
        def(
            "action_tutorials_interfaces/action/Fibonacci_Goal",
            &[one("order", I32)],
        ),
        def(
            "action_tutorials_interfaces/action/Fibonacci_Result",
            &[seq("sequence", I32)],
        ),
        def(
            "action_tutorials_interfaces/action/Fibonacci_Feedback",
            &[seq("partial_sequence", I32)],
        ),
        def(
            "action_tutorials_interfaces/action/Fibonacci_FeedbackMessage",
            &[
                one("goal_id", Nested(UUID)),
                one(
                    "feedback",
                    Nested("action_tutorials_interfaces/action/Fibonacci_Feedback"),
                ),
            ],
        ),
    ]
}

/// An action's two services, each from its request's and response's fields (the names are
/// leaked once, at start-up, to give them the `'static` life fields need).
fn action_services(action: &str, goal: &'static str, result: &'static str) -> Vec<TypeDef> {
    use Base::{Bool, I8, Nested};
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    let mut out = service(
        leak(format!("{action}_SendGoal")),
        &[one("goal_id", Nested(UUID)), one("goal", Nested(goal))],
        &[one("accepted", Bool), one("stamp", Nested(TIME))],
    );
    out.extend(service(
        leak(format!("{action}_GetResult")),
        &[one("goal_id", Nested(UUID))],
        &[one("status", I8), one("result", Nested(result))],
    ));
    out
}

/// A service's synthetic top type and its request, response and event messages.
fn service(name: &'static str, request: &[Field], response: &[Field]) -> Vec<TypeDef> {
    use Base::Nested;
    let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
    let (req, resp, event) = (
        leak(format!("{name}_Request")),
        leak(format!("{name}_Response")),
        leak(format!("{name}_Event")),
    );
    vec![
        def(
            name,
            &[
                one("request_message", Nested(req)),
                one("response_message", Nested(resp)),
                one("event_message", Nested(event)),
            ],
        ),
        def(req, request),
        def(resp, response),
        def(
            event,
            &[
                one("info", Nested("service_msgs/msg/ServiceEventInfo")),
                Field {
                    name: "request",
                    base: Nested(req),
                    count: Count::Bounded(1),
                },
                Field {
                    name: "response",
                    base: Nested(resp),
                    count: Count::Bounded(1),
                },
            ],
        ),
    ]
}

static REGISTRY: LazyLock<BTreeMap<String, TypeDef>> = LazyLock::new(|| {
    let mut all = messages();
    all.extend(markers());
    all.extend(action_messages());
    all.extend(action_services(
        "control_msgs/action/GripperCommand",
        "control_msgs/action/GripperCommand_Goal",
        "control_msgs/action/GripperCommand_Result",
    ));
    all.extend(action_services(
        "action_tutorials_interfaces/action/Fibonacci",
        "action_tutorials_interfaces/action/Fibonacci_Goal",
        "action_tutorials_interfaces/action/Fibonacci_Result",
    ));
    all.into_iter().map(|d| (d.name.clone(), d)).collect()
});

/// The description of `name`, if the bridge knows the type.
pub fn type_def(name: &str) -> Option<&'static TypeDef> {
    REGISTRY.get(name)
}

fn write_struct(out: &mut String, d: &TypeDef) {
    let _ = write!(out, "{{\"type_name\": \"{}\", \"fields\": [", d.name);
    for (i, f) in d.fields.iter().enumerate() {
        let (increment, capacity) = match f.count {
            Count::One => (0, 0),
            Count::Array(n) => (48, n),
            Count::Bounded(n) => (96, n),
            Count::Unbounded => (144, 0),
        };
        let nested = match f.base {
            Base::Nested(n) => n,
            _ => "",
        };
        let _ = write!(
            out,
            "{}{{\"name\": \"{}\", \"type\": {{\"type_id\": {}, \"capacity\": {capacity}, \
             \"string_capacity\": 0, \"nested_type_name\": \"{nested}\"}}}}",
            if i == 0 { "" } else { ", " },
            f.name,
            f.base.id() + increment,
        );
    }
    out.push_str("]}");
}

/// REP 2016's canonical JSON of `name` and everything it refers to; `None` for a type the
/// bridge does not know (or one that refers to one it does not).
pub fn canonical_json(name: &str) -> Option<String> {
    let top = type_def(name)?;
    let mut referenced = BTreeMap::new();
    let mut todo: Vec<&TypeDef> = vec![top];
    while let Some(d) = todo.pop() {
        for f in &d.fields {
            if let Base::Nested(n) = f.base
                && n != name
                && !referenced.contains_key(n)
            {
                let nd = type_def(n)?;
                referenced.insert(n, nd);
                todo.push(nd);
            }
        }
    }
    let mut out = String::from("{\"type_description\": ");
    write_struct(&mut out, top);
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, d) in referenced.values().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        write_struct(&mut out, d);
    }
    out.push_str("]}");
    Some(out)
}

/// The REP-2016 hash of `name` (`RIHS01_` and 64 hex digits); `None` for a type the bridge
/// does not know.
pub fn rihs01(name: &str) -> Option<String> {
    let json = canonical_json(name)?;
    let digest = Sha256::digest(json.as_bytes());
    let mut out = String::from("RIHS01_");
    for b in digest {
        let _ = write!(out, "{b:02x}");
    }
    Some(out)
}

/// The DDS form of a type's name that `rmw_zenoh` puts in keys: `pkg/msg/Name` →
/// `pkg::msg::dds_::Name_`.
pub fn dds_name(name: &str) -> String {
    let mut parts: Vec<&str> = name.split('/').collect();
    let last = parts.pop().unwrap_or_default();
    format!("{}::dds_::{last}_", parts.join("::"))
}
