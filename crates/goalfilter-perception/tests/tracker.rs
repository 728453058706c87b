//! From rendered frames of a scene's markers to its objects' poses: several tags on a body are
//! fused, a door's and a drawer's own tags give their joints' values, an object not seen keeps
//! its last pose and time, a wrist camera is placed by the hand's pose at the frame's time, and
//! a tag that disagrees with its object's others is left out.

use std::time::Duration;

use goalfilter_core::{ObjectId, ObjectState, PerceivedState, Pose};
use goalfilter_perception::camera::CameraInfo;
use goalfilter_perception::camera_file::{Camera, Mount};
use goalfilter_perception::detect::Detector;
use goalfilter_perception::synth::{Effects, Renderer, look_at, scene_tags};
use goalfilter_perception::tracker::{Tracker, TrackerConfig};
use goalfilter_sim::{MarkerId, Scene, parse_scene};
use nalgebra::Vector3;

const SCENE: &str = r#"
name = "tracked"

[robot]
home_m = [0.4, 0.0, 0.3]

[workspace]
min_m = [0.1, -0.5, 0.0]
max_m = [0.9, 0.5, 0.7]

[[objects]]
id = "box"
label = "box"
kind = "rigid"
position_m = [0.36, -0.10, 0.05]
yaw_deg = 20
size_m = [0.12, 0.10, 0.10]
graspable = true
markers = [
  { id = 1, size_m = 0.05, object_from_marker = { position_m = [0.0, 0.0, 0.05] } },
  { id = 2, size_m = 0.05, object_from_marker = { position_m = [-0.06, 0.0, 0.0], rpy_deg = [90, 0, -90] } },
]

[[objects]]
id = "oven"
label = "oven"
kind = "articulated"
position_m = [0.6, 0.2, 0.15]
size_m = [0.3, 0.3, 0.3]
container = true
# A microwave's door, turning about its left front edge.
[objects.joint]
type = "revolute"
axis = [0.0, 0.0, -1.0]
origin_m = [-0.15, 0.15, 0.0]
limits = [0.0, 100.0]
handle_m = [-0.17, -0.12, 0.0]
[[objects.markers]]
id = 10
size_m = 0.08
object_from_marker = { position_m = [0.0, 0.0, 0.15] }
[[objects.markers]]
id = 11
size_m = 0.08
moving = true
object_from_marker = { position_m = [-0.15, 0.0, 0.0], rpy_deg = [90, 0, -90] }

[[objects]]
id = "drawer"
label = "drawer"
kind = "articulated"
position_m = [0.6, -0.25, 0.08]
size_m = [0.2, 0.2, 0.16]
container = true
[objects.joint]
type = "prismatic"
axis = [-1.0, 0.0, 0.0]
limits = [0.0, 0.15]
handle_m = [-0.11, 0.0, 0.0]
[[objects.markers]]
id = 20
size_m = 0.05
object_from_marker = { position_m = [0.0, 0.0, 0.08] }
[[objects.markers]]
id = 21
size_m = 0.04
moving = true
object_from_marker = { position_m = [-0.1, 0.0, 0.0], rpy_deg = [90, 0, -90] }
"#;

fn scene() -> Scene {
    parse_scene("tracked.toml", SCENE).unwrap()
}

fn info() -> CameraInfo {
    CameraInfo {
        distortion: [-0.1, 0.02, 0.0, 0.0, 0.0],
        ..CameraInfo::pinhole(640, 480, [560.0, 560.0, 320.0, 240.0])
    }
}

/// Behind and above the robot's base, looking at the table.
fn eye() -> Pose {
    look_at(
        &Vector3::new(-0.05, 0.0, 0.55),
        &Vector3::new(0.55, 0.0, 0.05),
    )
    .unwrap()
}

fn fixed() -> Camera {
    Camera {
        name: "fixed".into(),
        info: info(),
        mount: Mount::World {
            world_from_camera: eye(),
        },
    }
}

/// The scene's objects at their file poses, with the joints at these values.
fn placed(scene: &Scene, oven_rad: f64, drawer_m: f64) -> Vec<ObjectState> {
    scene
        .objects
        .iter()
        .map(|o| {
            let value = match o.id.as_str() {
                "oven" => Some(oven_rad),
                "drawer" => Some(drawer_m),
                _ => None,
            };
            o.perceived(o.world_from_object, value, Duration::ZERO)
        })
        .collect()
}

fn frame(
    scene: &Scene,
    objects: &[ObjectState],
    world_from_camera: &Pose,
    seed: u64,
) -> Vec<goalfilter_perception::detect::Sighting> {
    let tags = scene_tags(scene, objects, world_from_camera);
    let effects = Effects {
        noise_sigma: 2.0,
        blur_radius_px: 1,
        gradient: 0.2,
        seed,
        ..Effects::default()
    };
    let image = Renderer::new(&info()).render(&tags, &effects);
    Detector::new().detect(&image).unwrap()
}

fn position_error_m(a: &Pose, b: &Pose) -> f64 {
    (a.position_m - b.position_m).norm()
}

fn angle_error_deg(a: &Pose, b: &Pose) -> f64 {
    a.orientation.angle_to(&b.orientation).to_degrees()
}

#[test]
fn a_body_with_two_tags_is_fused_and_joints_are_read_from_their_own_tags() {
    let scene = scene();
    let truth = placed(&scene, 40f64.to_radians(), 0.10);
    let sightings = frame(&scene, &truth, &eye(), 1);
    let mut tracker = Tracker::new(scene.clone(), fixed(), TrackerConfig::default());
    let at = Duration::from_millis(1500);
    let report = tracker.update(&sightings, at, &Pose::IDENTITY);
    assert_eq!(report.seen, vec![0, 1, 2], "{report:?}");
    assert!(report.unknown_tags.is_empty() && report.refused_tags.is_empty());
    let e = &tracker.estimates()[0];
    assert_eq!(e.tags, vec![MarkerId(1), MarkerId(2)]);
    let (pose, seen) = e.pose.unwrap();
    assert_eq!(seen, at);
    let (dp, da) = (
        position_error_m(&pose, &truth[0].world_from_object),
        angle_error_deg(&pose, &truth[0].world_from_object),
    );
    assert!(dp < 0.005 && da < 1.0, "box: {dp:.4} m, {da:.2}°");
    let (oven, _) = tracker.estimates()[1].joint.unwrap();
    assert!(
        (oven.to_degrees() - 40.0).abs() < 1.5,
        "oven door at {:.2}°",
        oven.to_degrees()
    );
    let (drawer, _) = tracker.estimates()[2].joint.unwrap();
    // Two tags' errors add up in a joint's value: the body's (one small tag seen at 45°) and
    // the front's; the issue's limit for one tag's position is 1 cm.
    assert!((drawer - 0.10).abs() < 0.01, "drawer at {drawer:.4} m");
    // What the session reads: the camera's poses and values, seen at the frame's time.
    let mut out = PerceivedState::default();
    tracker.perceive_into(&mut out);
    assert_eq!(out.objects.len(), 3);
    assert_eq!(out.objects[0].seen_at, at);
    let door = out.objects[1].joint.unwrap();
    assert!((door.value - oven).abs() < 1e-12);
}

#[test]
fn an_object_not_seen_keeps_its_last_pose_and_time() {
    let scene = scene();
    let truth = placed(&scene, 0.0, 0.0);
    let mut tracker = Tracker::new(scene.clone(), fixed(), TrackerConfig::default());
    let first = Duration::from_secs(1);
    tracker.update(&frame(&scene, &truth, &eye(), 2), first, &Pose::IDENTITY);
    let before = tracker.estimates().to_vec();
    // Only the box is in the next frame.
    let only_box: Vec<_> = truth
        .iter()
        .filter(|o| o.id.as_str() == "box")
        .cloned()
        .collect();
    let later = Duration::from_secs(3);
    let report = tracker.update(&frame(&scene, &only_box, &eye(), 3), later, &Pose::IDENTITY);
    assert_eq!(report.seen, vec![0]);
    assert_eq!(tracker.estimates()[1], before[1], "the oven is as it was");
    assert_eq!(tracker.estimates()[1].seen_at(), Some(first));
    assert_eq!(tracker.estimates()[0].seen_at(), Some(later));
    let mut out = PerceivedState::default();
    tracker.perceive_into(&mut out);
    assert_eq!(out.objects[1].seen_at, first);
    assert_eq!(out.objects[0].seen_at, later);
}

#[test]
fn objects_never_seen_are_as_the_scene_file_has_them_and_as_old_as_the_session() {
    let scene = scene();
    let tracker = Tracker::new(scene.clone(), fixed(), TrackerConfig::default());
    let mut out = PerceivedState::default();
    tracker.perceive_into(&mut out);
    for (o, model) in out.objects.iter().zip(&scene.objects) {
        assert_eq!(o.world_from_object, model.world_from_object);
        assert_eq!(o.seen_at, Duration::ZERO);
    }
}

#[test]
fn a_wrist_camera_is_placed_by_the_hand_at_the_frames_time() {
    let scene = scene();
    let truth = placed(&scene, 0.0, 0.0);
    // The hand above the table, pointing its camera (mounted 3 cm ahead of it) at the box.
    let hand = Pose {
        position_m: Vector3::new(0.2, -0.05, 0.4),
        orientation: nalgebra::UnitQuaternion::from_euler_angles(0.1, 0.2, -0.3),
    };
    let world_from_camera = look_at(
        &(hand.position_m + Vector3::new(0.03, 0.0, 0.0)),
        &truth[0].world_from_object.position_m,
    )
    .unwrap();
    let ee_from_camera = hand.inverse().compose(&world_from_camera);
    let wrist = Camera {
        name: "wrist".into(),
        info: info(),
        mount: Mount::Wrist { ee_from_camera },
    };
    let sightings = frame(&scene, &truth, &world_from_camera, 4);
    let mut tracker = Tracker::new(scene.clone(), wrist, TrackerConfig::default());
    let report = tracker.update(&sightings, Duration::from_secs(2), &hand);
    assert!(report.seen.contains(&0), "{report:?}");
    let (pose, _) = tracker.estimates()[0].pose.unwrap();
    let dp = position_error_m(&pose, &truth[0].world_from_object);
    assert!(dp < 0.005, "box through the wrist camera: {dp:.4} m off");
    // The same frame with the hand said to be 10 cm to the left puts the box 10 cm left.
    let mut moved = hand;
    moved.position_m.y += 0.1;
    tracker.update(&sightings, Duration::from_secs(3), &moved);
    let (shifted, _) = tracker.estimates()[0].pose.unwrap();
    assert!(((shifted.position_m - pose.position_m) - Vector3::new(0.0, 0.1, 0.0)).norm() < 1e-6);
}

#[test]
fn a_tag_that_disagrees_with_its_objects_others_is_left_out_and_strangers_are_named() {
    let scene = scene();
    let truth = placed(&scene, 0.0, 0.0);
    // Someone moved the box's side tag 4 cm along the box after the scene file was written,
    // and a tag of another set is in view.
    let mut moved = scene.clone();
    moved.objects[0].markers[1].object_from_marker.position_m.y += 0.04;
    let mut tags = scene_tags(&moved, &truth, &eye());
    let mut stranger = tags[0];
    stranger.id = 300;
    stranger.camera_from_tag.position_m.x += 0.15;
    tags.push(stranger);
    let image = Renderer::new(&info()).render(&tags, &Effects::default());
    let sightings = Detector::new().detect(&image).unwrap();
    let mut tracker = Tracker::new(scene, fixed(), TrackerConfig::default());
    let report = tracker.update(&sightings, Duration::from_secs(1), &Pose::IDENTITY);
    assert_eq!(report.unknown_tags, vec![300]);
    let e = &tracker.estimates()[0];
    assert_eq!(
        e.tags.len(),
        1,
        "one tag alone, not a fusion that disagrees: {e:?}"
    );
    assert!(e.rms_error_px <= TrackerConfig::default().max_rms_error_px);
    assert_eq!(tracker.estimates()[0].id, ObjectId::new("box"));
}
