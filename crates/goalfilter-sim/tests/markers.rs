//! Markers in scene files: read in the object's frame, and every mistake an error naming the
//! file, the line and the field.

use goalfilter_sim::{MarkerId, parse_scene};

const GOOD: &str = r#"
name = "markers"

[robot]
home_m = [0.4, 0.0, 0.3]

[workspace]
min_m = [0.0, -0.5, 0.0]
max_m = [1.0, 0.5, 0.8]

[[objects]]
id = "box"
label = "box"
kind = "articulated"
position_m = [0.7, 0.2, 0.1]
size_m = [0.2, 0.2, 0.2]
container = true
[objects.joint]
type = "revolute"
axis = [0.0, 0.0, -1.0]
origin_m = [-0.1, 0.1, 0.0]
limits = [0.0, 90.0]
handle_m = [-0.11, -0.08, 0.0]
[[objects.markers]]
id = 3
size_m = 0.04
object_from_marker = { position_m = [0.0, 0.0, 0.1] }
[[objects.markers]]
id = 4
size_m = 0.03
moving = true
object_from_marker = { position_m = [-0.1, 0.0, 0.0], rpy_deg = [90.0, 0.0, -90.0] }

[[objects]]
id = "cube"
label = "cube"
kind = "rigid"
position_m = [0.4, -0.2, 0.025]
size_m = [0.05, 0.05, 0.05]
graspable = true
markers = [
  { id = 586, size_m = 0.02, object_from_marker = { position_m = [0.0, 0.0, 0.025], quaternion_xyzw = [0.0, 0.0, 0.7071, 0.7071] } },
]
"#;

fn error_for(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "test bug: {from:?} not in the file");
    parse_scene("m.toml", &GOOD.replacen(from, to, 1))
        .expect_err("expected an error")
        .to_string()
}

fn assert_names(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "{message:?} should name {part:?}");
    }
}

#[test]
fn markers_are_read_in_their_objects_frames() {
    let scene = parse_scene("m.toml", GOOD).unwrap();
    let boxed = &scene.objects[0].markers;
    assert_eq!(boxed.len(), 2);
    assert_eq!(boxed[0].id, MarkerId(3));
    assert!(!boxed[0].moving && boxed[1].moving);
    assert!((boxed[0].object_from_marker.position_m.z - 0.1).abs() < 1e-12);
    // Roll 90° then yaw −90° about the fixed axes: the tag's face (its z) points along −x of
    // the box, its up (y) along +z.
    let r = boxed[1].object_from_marker.orientation;
    let face = r * nalgebra::Vector3::z();
    let up = r * nalgebra::Vector3::y();
    assert!(
        (face - nalgebra::Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-9,
        "{face}"
    );
    assert!((up - nalgebra::Vector3::z()).norm() < 1e-9, "{up}");
    // A quaternion printed to four digits is normalised, not refused.
    let cube = &scene.objects[1].markers[0];
    assert_eq!(cube.id, MarkerId(586));
    let yaw = cube.object_from_marker.orientation.euler_angles().2;
    assert!((yaw.to_degrees() - 90.0).abs() < 1e-3);
}

#[test]
fn unknown_keys_in_a_marker_name_the_line() {
    let m = error_for("id = 3\n", "id = 3\ncolour = \"red\"\n");
    assert_names(&m, &["m.toml:", "colour"]);
    let m = error_for(
        "position_m = [0.0, 0.0, 0.1] }",
        "position_m = [0.0, 0.0, 0.1], yaw = 3 }",
    );
    assert_names(&m, &["m.toml:27:", "yaw"]);
}

#[test]
fn a_marker_id_is_a_36h11_id_used_once_in_the_scene() {
    let m = error_for("id = 586", "id = 3");
    assert_names(
        &m,
        &[
            "m.toml:42:",
            "objects[1] (cube).markers[0].id",
            "marker 3 is used twice (also on box)",
        ],
    );
    let m = error_for("id = 4\n", "id = 3\n");
    assert_names(
        &m,
        &["m.toml:29:", "objects[0] (box).markers[1].id", "used twice"],
    );
    let m = error_for("id = 586", "id = 587");
    assert_names(
        &m,
        &[
            "markers[0].id",
            "587: expected an AprilTag 36h11 id, 0 to 586",
        ],
    );
    let m = error_for("id = 3\n", "id = -1\n");
    assert_names(&m, &["m.toml:25:", "-1: expected an AprilTag 36h11 id"]);
}

#[test]
fn sizes_and_poses_must_be_real() {
    let m = error_for("size_m = 0.04", "size_m = nan");
    assert_names(
        &m,
        &[
            "m.toml:26:",
            "markers[0].size_m",
            "NaN: expected a positive size",
        ],
    );
    let m = error_for("size_m = 0.03", "size_m = 0.0");
    assert_names(&m, &["markers[1].size_m", "expected a positive size"]);
    let m = error_for("[0.0, 0.0, 0.1] }", "[0.0, inf, 0.1] }");
    assert_names(
        &m,
        &[
            "markers[0].object_from_marker.position_m",
            "expected finite numbers",
        ],
    );
    let m = error_for(
        "rpy_deg = [90.0, 0.0, -90.0]",
        "rpy_deg = [90.0, nan, -90.0]",
    );
    assert_names(
        &m,
        &[
            "markers[1].object_from_marker.rpy_deg",
            "expected finite numbers",
        ],
    );
    let m = error_for("[0.0, 0.0, 0.7071, 0.7071]", "[0.0, 0.0, 0.0, 0.5]");
    assert_names(
        &m,
        &[
            "object_from_marker.quaternion_xyzw",
            "expected a unit quaternion",
        ],
    );
    let m = error_for(
        "rpy_deg = [90.0, 0.0, -90.0]",
        "rpy_deg = [90.0, 0.0, -90.0], quaternion_xyzw = [0.0, 0.0, 0.0, 1.0]",
    );
    assert_names(&m, &["markers[1]", "not both"]);
}

#[test]
fn only_a_door_or_drawer_has_a_moving_marker() {
    let m = error_for("size_m = 0.02,", "size_m = 0.02, moving = true,");
    assert_names(
        &m,
        &[
            "m.toml:42:",
            "objects[1] (cube).markers[0].moving",
            "has no joint",
        ],
    );
}

#[test]
fn every_bad_marker_is_reported_at_once() {
    let text = GOOD
        .replacen("size_m = 0.04", "size_m = -1.0", 1)
        .replacen("id = 586", "id = 900", 1);
    let m = parse_scene("m.toml", &text).unwrap_err().to_string();
    assert_names(&m, &["markers[0].size_m", "900: expected"]);
}
