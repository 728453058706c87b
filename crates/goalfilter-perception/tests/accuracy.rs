//! Tags rendered at known poses (`synth`) through a 640 × 480 pinhole camera, at 0.4–1.0 m,
//! 40 px and more across, tilted up to 50°, on textured backgrounds with noise, blur, a lighting
//! gradient and occluders beside them: every tag found (the issue asks for 99 %), and each
//! within 1 cm and 2° of the truth. Tag-free pictures give nothing; broken files are errors
//! that name them.

use goalfilter_core::Pose;
use goalfilter_perception::camera::CameraInfo;
use goalfilter_perception::detect::Detector;
use goalfilter_perception::image::GrayImage;
use goalfilter_perception::pose::tag_pose;
use goalfilter_perception::synth::{Effects, PlacedTag, Renderer, render};
use nalgebra::{UnitQuaternion, Vector3};
use rand::{RngExt as _, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn camera() -> CameraInfo {
    CameraInfo {
        distortion: [-0.12, 0.03, 0.0005, -0.0003, 0.0],
        ..CameraInfo::pinhole(640, 480, [600.0, 600.0, 321.5, 238.5])
    }
}

/// A tag facing the camera within `max_tilt_deg`, at `z_m`, somewhere in the view.
fn a_tag(rng: &mut ChaCha8Rng, id: u16, z_m: f64, size_m: f64) -> PlacedTag {
    let tilt = rng.random_range(-50.0f64..50.0).to_radians();
    let turn = rng.random_range(0.0..std::f64::consts::TAU);
    let spin = rng.random_range(0.0..std::f64::consts::TAU);
    // Facing the camera (its z towards the camera), tilted about an axis in its plane.
    let facing = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let tilted = UnitQuaternion::from_scaled_axis(Vector3::new(turn.cos(), turn.sin(), 0.0) * tilt);
    let spun = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spin);
    let reach = 0.25 * z_m;
    PlacedTag {
        id,
        size_m,
        camera_from_tag: Pose {
            position_m: Vector3::new(
                rng.random_range(-reach..reach),
                rng.random_range(-0.7 * reach..0.7 * reach),
                z_m,
            ),
            orientation: tilted * facing * spun,
        },
    }
}

fn hard(seed: u64, occluders: Vec<[u32; 4]>) -> Effects {
    Effects {
        noise_sigma: 4.0,
        blur_radius_px: 1,
        gradient: 0.35,
        occluders,
        seed,
    }
}

#[test]
fn tags_are_found_within_1_cm_and_2_degrees() {
    let cam = camera();
    let renderer = Renderer::new(&cam);
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let mut detector = Detector::new();
    let (mut shown, mut found) = (0, 0);
    let (mut worst_m, mut worst_deg): (f64, f64) = (0.0, 0.0);
    for trial in 0..60u64 {
        let z = rng.random_range(0.4..1.0);
        // 0.08 m is 48 px across at 1 m in this camera.
        let tag = a_tag(&mut rng, u16::try_from(trial * 7 % 587).unwrap(), z, 0.08);
        // An occluder in a corner of the picture, away from the tag's middle third.
        let occluder = if trial % 2 == 0 {
            [0, 0, 90, 70]
        } else {
            [540, 400, 100, 80]
        };
        let image = renderer.render(&[tag], &hard(trial, vec![occluder]));
        let corners = goalfilter_perception::pose::tag_corners_m(tag.size_m)
            .map(|c| cam.project(&tag.camera_from_tag.transform_point_m(&c)));
        let visible = corners.iter().all(|c| {
            c.is_some_and(|p| {
                cam.contains(&p) && !(p.x < 100.0 && p.y < 80.0) && !(p.x > 530.0 && p.y > 390.0)
            })
        });
        if !visible {
            continue;
        }
        shown += 1;
        let sightings = detector.detect(&image).unwrap();
        assert!(
            sightings.iter().all(|s| s.id == tag.id),
            "trial {trial}: a wrong id"
        );
        let Some(s) = sightings.first() else { continue };
        found += 1;
        let fit = tag_pose(&cam, tag.size_m, &s.corners_px).unwrap();
        let err_m = (fit.camera_from_body.position_m - tag.camera_from_tag.position_m).norm();
        let err_deg = fit
            .camera_from_body
            .orientation
            .angle_to(&tag.camera_from_tag.orientation)
            .to_degrees();
        worst_m = worst_m.max(err_m);
        worst_deg = worst_deg.max(err_deg);
        assert!(
            err_m <= 0.01 && err_deg <= 2.0,
            "trial {trial} at {z:.2} m: {err_m:.4} m, {err_deg:.2}° (reprojection {:.2} px)",
            fit.rms_error_px
        );
    }
    println!("{found} of {shown} found; worst {worst_m:.4} m, {worst_deg:.2}°");
    assert!(shown >= 40, "{shown} tags in view");
    assert!(
        found * 100 >= shown * 99,
        "{found} of {shown} visible tags found"
    );
}

#[test]
fn pictures_without_tags_give_nothing() {
    let renderer = Renderer::new(&camera());
    let mut detector = Detector::new();
    for seed in 0..15 {
        let image = renderer.render(&[], &hard(seed, vec![[200, 150, 120, 90]]));
        let found = detector.detect(&image).unwrap();
        assert!(found.is_empty(), "seed {seed}: {found:?}");
    }
}

#[test]
fn broken_image_files_are_errors_that_name_them() {
    let dir = std::env::temp_dir().join(format!("gf-perception-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let empty = dir.join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    let good = dir.join("good.png");
    render(&camera(), &[], &Effects::default())
        .write_png(&good)
        .unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let truncated = dir.join("truncated.png");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let tiny = dir.join("tiny.png");
    GrayImage::new(1, 1).write_png(&tiny).unwrap();
    // A PNG whose header says 16384 × 16384: refused before anything is decoded.
    let huge = dir.join("huge.png");
    let mut header = bytes[..33].to_vec();
    header[16..20].copy_from_slice(&16384u32.to_be_bytes());
    header[20..24].copy_from_slice(&16384u32.to_be_bytes());
    let crc = crc32(&header[12..29]);
    header[29..33].copy_from_slice(&crc.to_be_bytes());
    // An empty IDAT chunk: the header is complete, the pixels missing.
    header.extend_from_slice(&0u32.to_be_bytes());
    header.extend_from_slice(b"IDAT");
    header.extend_from_slice(&crc32(b"IDAT").to_be_bytes());
    std::fs::write(&huge, &header).unwrap();
    let text = dir.join("notes.png");
    std::fs::write(&text, b"these are not pixels").unwrap();
    for (path, expected) in [
        (&empty, ""),
        (&truncated, ""),
        (&tiny, "1 × 1"),
        (&huge, "16384 × 16384"),
        (&text, ""),
    ] {
        let err = GrayImage::read(path).unwrap_err().to_string();
        assert!(
            err.contains(&path.display().to_string()) && err.contains(expected),
            "{err}"
        );
    }
    assert!(GrayImage::read(&good).is_ok());
    assert!(GrayImage::read(&dir.join("missing.png")).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// PNG's chunk checksum (CRC-32, ISO 3309), over a chunk's type and data.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for b in bytes {
        crc ^= u32::from(*b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn a_kept_background_changes_no_pixel() {
    let cam = camera();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let tags: Vec<PlacedTag> = (0..3)
        .map(|i| a_tag(&mut rng, 40 + i, 0.5 + 0.2 * f64::from(i), 0.06))
        .collect();
    let effects = hard(5, vec![[300, 200, 40, 40]]);
    let plain = Renderer::new(&cam).render(&tags, &effects);
    let mut kept = Renderer::new(&cam);
    kept.keep_background(effects.seed);
    assert_eq!(kept.render(&tags, &effects), plain);
    // Another seed is drawn in full, as without it.
    let other = hard(6, Vec::new());
    assert_eq!(
        kept.render(&tags, &other),
        Renderer::new(&cam).render(&tags, &other)
    );
}
