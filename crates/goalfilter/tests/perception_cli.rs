//! `goalfilter perceive` and `goalfilter markers` on the shipped example
//! (`examples/perception/`: the built-in kitchen, whose objects carry markers, seen by the
//! camera in `camera.yaml`). The example's pictures are the renderer's, from the poses below;
//! this test checks that the committed files are those pictures, and `GOALFILTER_BLESS=1`
//! writes them anew (after a change to the renderer or the poses).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use goalfilter_core::{ObjectState, Pose};
use goalfilter_perception::camera_file::{Camera, read_camera};
use goalfilter_perception::detect::Detector;
use goalfilter_perception::image::GrayImage;
use goalfilter_perception::synth::{Effects, Renderer, scene_tags};
use goalfilter_sim::{Scene, builtin_scene};
use nalgebra::Vector3;

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/perception")
}

fn camera() -> Camera {
    read_camera(&example().join("camera.yaml")).unwrap()
}

/// What changes from one picture to the next.
struct Change {
    id: &'static str,
    position_m: Option<[f64; 3]>,
    yaw_deg: Option<f64>,
    joint: Option<f64>,
}

fn change(id: &'static str) -> Change {
    Change {
        id,
        position_m: None,
        yaw_deg: None,
        joint: None,
    }
}

/// The example's pictures: their names and the kitchen's objects in each.
fn frames(scene: &Scene) -> Vec<(&'static str, Vec<ObjectState>)> {
    let plan: [(&str, Vec<Change>); 3] = [
        ("frame_00.jpg", vec![]),
        (
            "frame_01.jpg",
            vec![
                Change {
                    joint: Some(60f64.to_radians()),
                    ..change("microwave")
                },
                Change {
                    position_m: Some([0.55, -0.05, 0.05]),
                    yaw_deg: Some(30.0),
                    ..change("mug")
                },
            ],
        ),
        (
            "frame_02.jpg",
            vec![
                Change {
                    joint: Some(35f64.to_radians()),
                    ..change("oven")
                },
                // The bread on the plate, hiding part of the plate's tag.
                Change {
                    position_m: Some([0.48, 0.02, 0.04]),
                    ..change("bread")
                },
                Change {
                    yaw_deg: Some(45.0),
                    ..change("sponge")
                },
            ],
        ),
    ];
    let mut objects: Vec<ObjectState> = scene
        .objects
        .iter()
        .map(|o| o.perceived(o.world_from_object, None, Duration::ZERO))
        .collect();
    plan.into_iter()
        .map(|(name, changes)| {
            for c in changes {
                let o = objects.iter_mut().find(|o| o.id.as_str() == c.id).unwrap();
                let p = c
                    .position_m
                    .map_or(o.world_from_object.position_m, Vector3::from);
                let yaw = c.yaw_deg.map_or_else(
                    || o.world_from_object.orientation.euler_angles().2,
                    f64::to_radians,
                );
                o.world_from_object = Pose::from_position_yaw(p, yaw);
                if let (Some(v), Some(j)) = (c.joint, o.joint.as_mut()) {
                    j.value = v;
                }
            }
            (name, objects.clone())
        })
        .collect()
}

/// The example's pictures are JPEG files, as a webcam's frames are, and smaller than PNG.
const JPEG_QUALITY: u8 = 90;

fn render(scene: &Scene, camera: &Camera, objects: &[ObjectState], seed: u64) -> GrayImage {
    let world_from_camera = camera.mount.world_from_camera(&Pose::IDENTITY);
    let tags = scene_tags(scene, objects, &world_from_camera);
    let effects = Effects {
        noise_sigma: 2.0,
        blur_radius_px: 1,
        gradient: 0.15,
        occluders: Vec::new(),
        seed,
    };
    Renderer::new(&camera.info).render(&tags, &effects)
}

#[test]
fn the_example_pictures_are_the_renderers() {
    let scene = builtin_scene("kitchen").unwrap();
    let camera = camera();
    let bless = std::env::var_os("GOALFILTER_BLESS").is_some();
    for (seed, (name, objects)) in (1u64..).zip(frames(&scene)) {
        let picture = render(&scene, &camera, &objects, seed);
        let path = example().join("images").join(name);
        if bless {
            picture.write_jpeg(&path, JPEG_QUALITY).unwrap();
            continue;
        }
        // What the committed file decodes to, against the same picture through the same
        // encoder and decoder.
        let committed = GrayImage::read(&path).unwrap();
        let scratch =
            std::env::temp_dir().join(format!("goalfilter-example-{}-{name}", std::process::id()));
        picture.write_jpeg(&scratch, JPEG_QUALITY).unwrap();
        let picture = GrayImage::read(&scratch).unwrap();
        std::fs::remove_file(&scratch).unwrap();
        assert_eq!(
            (committed.width_px, committed.height_px),
            (picture.width_px, picture.height_px)
        );
        // Bit for bit on one machine; a libm elsewhere may round a few samples differently.
        let off = committed
            .pixels
            .iter()
            .zip(&picture.pixels)
            .filter(|(a, b)| a.abs_diff(**b) > 2)
            .count();
        assert!(
            off * 1000 <= picture.pixels.len(),
            "{name}: {off} pixels differ from the renderer's; GOALFILTER_BLESS=1 writes them anew"
        );
    }
}

fn goalfilter(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(args)
        .output()
        .unwrap()
}

/// `goalfilter perceive` of `scene` on the pictures in `images`, through the example camera.
fn perceive(scene: &str, images: &Path, more: &[&str]) -> std::process::Output {
    let cam = example().join("camera.yaml");
    let mut args = vec![
        "perceive",
        "--scene",
        scene,
        "--camera",
        cam.to_str().unwrap(),
        "--images",
        images.to_str().unwrap(),
    ];
    args.extend_from_slice(more);
    goalfilter(&args)
}

#[test]
fn perceive_finds_the_example_objects_where_they_are() {
    let scene = builtin_scene("kitchen").unwrap();
    let images = example().join("images");
    let out = perceive("kitchen", &images, &["--json"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let truth = frames(&scene);
    let lines: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), truth.len());
    let mut seen = 0;
    for (line, (name, objects)) in lines.iter().zip(&truth) {
        assert_eq!(line["frame"], *name);
        for o in line["objects"].as_array().unwrap() {
            let id = o["id"].as_str().unwrap();
            let t = objects.iter().find(|t| t.id.as_str() == id).unwrap();
            let p: Vec<f64> = serde_json::from_value(o["position_m"].clone()).unwrap();
            let err_m = (Vector3::from_vec(p) - t.world_from_object.position_m).norm();
            assert!(err_m < 0.01, "{name}: {id} {err_m:.4} m off: {o}");
            if let (Some(j), Some(value)) = (t.joint, o["joint"]["value_deg"].as_f64()) {
                let err_deg = (value - j.value.to_degrees()).abs();
                assert!(err_deg < 3.0, "{name}: {id}'s door {err_deg:.2}° off: {o}");
            }
            seen += 1;
        }
    }
    // Eight objects with markers in three pictures, and the plate's tag hidden by the bread in
    // the last.
    assert!(
        seen >= 23,
        "{seen} objects seen in three pictures:\n{stdout}"
    );
}

#[test]
fn perceive_refuses_what_it_cannot_use() {
    let dir = std::env::temp_dir().join(format!("goalfilter-perceive-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A folder without pictures.
    let out = perceive("kitchen", &dir, &[]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no PNG or JPEG pictures"));
    // A broken picture and one of the wrong size are named and skipped; the run fails at the
    // end, after the good one.
    std::fs::copy(example().join("images/frame_00.jpg"), dir.join("a.jpg")).unwrap();
    std::fs::write(dir.join("b.png"), b"\x89PNG\r\n\x1a\n broken").unwrap();
    GrayImage::new(64, 48)
        .write_png(&dir.join("c.png"))
        .unwrap();
    let out = perceive("kitchen", &dir, &[]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(!out.status.success());
    assert!(
        stdout.contains("a.jpg") && stdout.contains("microwave"),
        "{stdout}"
    );
    assert!(
        stderr.contains("b.png") && stderr.contains("c.png: 64 × 48 pixels"),
        "{stderr}"
    );
    assert!(
        stderr.contains("2 of 3 pictures could not be used"),
        "{stderr}"
    );
    // A scene without markers.
    let out = perceive("storage", &dir, &[]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no object has markers"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `perceive --device`: what is no camera is named as such; the two sources exclude each other.
/// (No test here has a camera: the frames a camera sends are converted as
/// `goalfilter-perception`'s `tests/raw_frame.rs` checks.)
#[test]
fn perceive_from_a_device_names_what_is_no_camera() {
    let cam = example().join("camera.yaml");
    let cam = cam.to_str().unwrap();
    let device = |device: &str, more: &[&str]| {
        let mut args = vec![
            "perceive", "--scene", "kitchen", "--camera", cam, "--device", device,
        ];
        args.extend_from_slice(more);
        let out = goalfilter(&args);
        assert!(!out.status.success(), "{device} is no camera");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let missing = device("/dev/goalfilter-no-such-camera", &[]);
    assert!(
        missing.contains("/dev/goalfilter-no-such-camera: cannot open it"),
        "{missing}"
    );
    let null = device("/dev/null", &["--frames", "3"]);
    assert!(
        null.contains("/dev/null: not a V4L2 video device"),
        "{null}"
    );
    let images = example().join("images");
    let both = device("/dev/null", &["--images", images.to_str().unwrap()]);
    assert!(both.contains("cannot be used with"), "{both}");
    let out = perceive("kitchen", &images, &["--frames", "3"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--device"), "{stderr}");
    let out = goalfilter(&["perceive", "--scene", "kitchen", "--camera", cam]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("--images") && stderr.contains("--device"),
        "{stderr}"
    );
}

#[test]
fn markers_are_printable_found_and_true_to_size() {
    let dir = std::env::temp_dir().join(format!("goalfilter-markers-{}", std::process::id()));
    let out = goalfilter(&[
        "markers",
        "--scene",
        "kitchen",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let scene = builtin_scene("kitchen").unwrap();
    let mut detector = Detector::new();
    let mut count = 0;
    for o in &scene.objects {
        for m in &o.markers {
            let path = dir.join(format!("{}_{}.png", o.id, m.id));
            let sheet = GrayImage::read(&path).unwrap();
            // The printed tag is found, with its id.
            let found = detector.detect(&sheet).unwrap();
            assert_eq!(found.len(), 1, "{}", path.display());
            assert_eq!(found[0].id, m.id.0);
            // At the density the file records, the black square is the marker's size.
            let decoder =
                png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
            let reader = decoder.read_info().unwrap();
            let dims = reader.info().pixel_dims.unwrap();
            assert_eq!(dims.unit, png::Unit::Meter);
            let side_px = (found[0].corners_px[1] - found[0].corners_px[0]).norm();
            let side_m = side_px / f64::from(dims.xppu);
            assert!(
                (side_m - m.size_m).abs() < 0.001,
                "{}: {side_m} m",
                path.display()
            );
            count += 1;
        }
    }
    assert_eq!(count, 10);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_session_seen_through_the_camera_gets_the_first_task_done() {
    let cam = example().join("camera.yaml");
    let out = goalfilter(&[
        "demo",
        "--fast",
        "--scene",
        "kitchen",
        "--perception",
        cam.to_str().unwrap(),
        "--tasks",
        "1",
        "--compare",
        "0",
        // A slow camera keeps the test short; the session still sees everything it needs.
        "--camera-fps",
        "5",
        "--json",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(summary["ended"], "tasks_done", "{summary}");
    assert_eq!(summary["command_failures"], 0, "{summary}");
    assert!(
        summary["goals_completed"].as_u64().unwrap() >= 1,
        "{summary}"
    );
}

#[test]
fn a_session_through_a_camera_refuses_what_it_cannot_do() {
    let cam = example().join("camera.yaml");
    let cam = cam.to_str().unwrap();
    for (args, said) in [
        (
            vec!["demo", "--fast", "--scene", "storage", "--perception", cam],
            "no object of storage has markers",
        ),
        (
            vec![
                "demo",
                "--fast",
                "--perception",
                cam,
                "--record",
                "/nonexistent/r.jsonl",
            ],
            "recording a session seen through a camera is not supported yet",
        ),
        (
            vec![
                "demo",
                "--robot",
                "ros2",
                "--scene",
                "storage",
                "--user",
                "udp",
                "--perception",
                cam,
            ],
            "no object of the scene storage has markers",
        ),
        (
            vec!["demo", "--fast", "--perception", cam, "--camera-fps", "0"],
            "--camera-fps 0: expected 1 to 120",
        ),
        (
            vec!["demo", "--fast", "--perception", "/nonexistent/camera.yaml"],
            "/nonexistent/camera.yaml",
        ),
    ] {
        let out = goalfilter(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains(said),
            "{args:?}: {stderr}"
        );
    }
}
