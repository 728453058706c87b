//! The camera file: a calibration as ROS's `camera_calibration` writes it loads unchanged once
//! a mount is added, and every mistake names the file, the line and the field.

use goalfilter_core::Pose;
use goalfilter_perception::PerceptionError;
use goalfilter_perception::camera_file::{Mount, parse_camera, read_camera};
use nalgebra::Vector3;

/// `camera_calibration`'s output for a monocular camera (its `ost.yaml`, numbers as it prints
/// them), with a wrist mount added at the end.
const OST: &str = "image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [ 423.46702,    0.     ,  320.16351,
            0.     ,  424.59583,  240.69426,
            0.     ,    0.     ,    1.     ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.330082, 0.096953, 0.001147, -0.000466, 0.000000]
rectification_matrix:
  rows: 3
  cols: 3
  data: [ 1.,  0.,  0.,
          0.,  1.,  0.,
          0.,  0.,  1.]
projection_matrix:
  rows: 3
  cols: 4
  data: [ 331.33539,    0.     ,  319.66751,    0.     ,
            0.     ,  380.64081,  239.92003,    0.     ,
            0.     ,    0.     ,    1.     ,    0.     ]
ee_from_camera:
  position_m: [0.0, 0.05, 0.02]
  rpy_deg: [0, 0, 90]
";

fn error_for(from: &str, to: &str) -> String {
    assert!(OST.contains(from), "test bug: {from:?}");
    parse_camera("cam.yaml", &OST.replacen(from, to, 1))
        .expect_err("expected an error")
        .to_string()
}

fn assert_names(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "{message:?} should name {part:?}");
    }
}

#[test]
fn a_ros_calibration_loads_as_it_is() {
    let cam = parse_camera("cam.yaml", OST).unwrap();
    assert_eq!(cam.name, "narrow_stereo");
    assert_eq!((cam.info.width_px, cam.info.height_px), (640, 480));
    assert_eq!(cam.info.k, [423.467_02, 424.595_83, 320.163_51, 240.694_26]);
    assert!((cam.info.distortion[0] + 0.330_082).abs() < 1e-15);
    let Mount::Wrist { ee_from_camera } = cam.mount else {
        panic!("a wrist camera");
    };
    assert!((ee_from_camera.position_m - Vector3::new(0.0, 0.05, 0.02)).norm() < 1e-12);
    // On the wrist, the camera is where the hand is at the frame's time.
    let hand = Pose::from_position_yaw(Vector3::new(0.4, 0.0, 0.3), 0.0);
    let world = cam.mount.world_from_camera(&hand);
    assert!((world.position_m - Vector3::new(0.4, 0.05, 0.32)).norm() < 1e-12);
}

#[test]
fn a_fixed_camera_is_where_its_file_says() {
    let text = OST.replace(
        "ee_from_camera:\n  position_m: [0.0, 0.05, 0.02]\n  rpy_deg: [0, 0, 90]\n",
        "world_from_camera: { position_m: [0.5, 0, 1.0], quaternion_xyzw: [1, 0, 0, 0] }\n",
    );
    let cam = parse_camera("cam.yaml", &text).unwrap();
    let at = cam.mount.world_from_camera(&Pose::IDENTITY);
    assert!((at.position_m - Vector3::new(0.5, 0.0, 1.0)).norm() < 1e-12);
    // Turned half about x: looking straight down.
    assert!((at.orientation * Vector3::z() + Vector3::z()).norm() < 1e-12);
}

#[test]
fn mistakes_name_the_file_line_and_field() {
    let m = error_for("camera_name:", "colour: red\ncamera_name:");
    assert_names(&m, &["cam.yaml:3:", "unknown field `colour`"]);
    let m = error_for("  cols: 5\n", "  cols: 4\n");
    assert_names(
        &m,
        &[
            "cam.yaml:11:",
            "distortion_coefficients:",
            "expected rows 1, cols 5",
        ],
    );
    let m = error_for("423.46702", "-423.46702");
    assert_names(
        &m,
        &[
            "cam.yaml:4:",
            "camera_matrix.data",
            "positive focal lengths",
        ],
    );
    let m = error_for("423.46702,    0.  ", "423.46702,    0.5 ");
    assert_names(&m, &["camera_matrix.data", "no skew"]);
    let m = error_for("-0.330082", ".nan");
    assert_names(
        &m,
        &["cam.yaml:11:", "distortion_coefficients.data", "finite"],
    );
    let m = error_for("plumb_bob", "equidistant");
    assert_names(
        &m,
        &[
            "cam.yaml:10:",
            "distortion_model",
            "\"equidistant\": expected \"plumb_bob\"",
        ],
    );
    let m = error_for("image_width: 640", "image_width: 0");
    assert_names(&m, &["cam.yaml:1:", "image_width", "0 × 480"]);
    let m = error_for(
        "rpy_deg: [0, 0, 90]",
        "rpy_deg: [0, 0, 90]\n  quaternion_xyzw: [0, 0, 0, 1]",
    );
    assert_names(
        &m,
        &["cam.yaml:27:", "ee_from_camera.quaternion_xyzw", "not both"],
    );
    let m = error_for("ee_from_camera:", "world_from_camera: {}\nee_from_camera:");
    assert_names(&m, &["ee_from_camera", "not both"]);
    let m = error_for(
        "ee_from_camera:\n  position_m: [0.0, 0.05, 0.02]\n  rpy_deg: [0, 0, 90]\n",
        "",
    );
    assert_names(&m, &["cam.yaml: world_from_camera: missing"]);
    let m = error_for("image_height: 480", "image_height: [480");
    assert_names(&m, &["cam.yaml:", "yaml"]);
}

#[test]
fn a_missing_file_is_named() {
    let dir = std::env::temp_dir().join("goalfilter-camera-file-test-missing");
    let e = read_camera(&dir.join("nothing.yaml")).unwrap_err();
    assert!(matches!(e, PerceptionError::File { .. }));
    assert_names(&e.to_string(), &["nothing.yaml", "cannot read it"]);
}
