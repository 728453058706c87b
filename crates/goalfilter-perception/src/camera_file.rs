//! The camera file: a calibration in the YAML layout of ROS's `camera_calibration` (what
//! `camera_calibration_parsers` writes and `camera_info_manager` reads), so a calibration loads
//! as it is, plus where the camera is: `world_from_camera` for a camera fixed in the world, or
//! `ee_from_camera` for one on the wrist. Either pose is of the camera's optical frame (x right,
//! y down, z forward, as `CameraInfo`'s `frame_id` is), written as a [`PoseFile`].
//!
//! ```yaml
//! image_width: 640
//! image_height: 480
//! camera_name: table
//! camera_matrix: { rows: 3, cols: 3, data: [600, 0, 320, 0, 600, 240, 0, 0, 1] }
//! distortion_model: plumb_bob
//! distortion_coefficients: { rows: 1, cols: 5, data: [0, 0, 0, 0, 0] }
//! world_from_camera: { position_m: [0.5, 0, 1.0], rpy_deg: [180, 0, -90] }
//! ```
//!
//! The rectification and projection matrices are read and checked for shape but not used:
//! goalfilter works on the raw (distorted) image with K and the distortion, as a monocular
//! calibration has R = I and P = K | 0.

use std::path::Path;

use goalfilter_core::Pose;
use goalfilter_sim::PoseFile;
use serde::Deserialize;

use crate::camera::CameraInfo;
use crate::error::{PerceptionError, Result};
use crate::image::GrayImage;

/// Where a camera is.
#[derive(Debug, Clone, PartialEq)]
pub enum Mount {
    /// Fixed in the world.
    World {
        /// The optical frame in the world.
        world_from_camera: Pose,
    },
    /// On the end effector: where it is depends on the arm at the frame's time.
    Wrist {
        /// The optical frame in the end effector's frame.
        ee_from_camera: Pose,
    },
}

impl Mount {
    /// The camera's optical frame in the world, given the end effector's pose when the frame
    /// was taken (unused for a fixed camera).
    pub fn world_from_camera(&self, world_from_ee: &Pose) -> Pose {
        match self {
            Self::World { world_from_camera } => *world_from_camera,
            Self::Wrist { ee_from_camera } => world_from_ee.compose(ee_from_camera),
        }
    }
}

/// A calibrated camera and where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Its `camera_name`.
    pub name: String,
    /// Intrinsics and distortion.
    pub info: CameraInfo,
    /// Where it is.
    pub mount: Mount,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraYaml {
    image_width: u32,
    image_height: u32,
    #[serde(default)]
    camera_name: String,
    camera_matrix: MatrixYaml,
    distortion_model: String,
    distortion_coefficients: MatrixYaml,
    rectification_matrix: Option<MatrixYaml>,
    projection_matrix: Option<MatrixYaml>,
    world_from_camera: Option<PoseFile>,
    ee_from_camera: Option<PoseFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MatrixYaml {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

/// Reads a camera file.
///
/// # Errors
/// [`PerceptionError::File`] naming the file, the line where known, the field and what was
/// expected.
pub fn read_camera(path: &Path) -> Result<Camera> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| PerceptionError::File {
        file: name.clone(),
        line: None,
        field: "file".to_owned(),
        problem: format!("cannot read it: {e}"),
    })?;
    parse_camera(&name, &text)
}

/// Parses a camera file's text; `file` names it in errors.
///
/// # Errors
/// As [`read_camera`].
pub fn parse_camera(file: &str, text: &str) -> Result<Camera> {
    let bad = |key: &str, field: &str, problem: String| PerceptionError::File {
        file: file.to_owned(),
        line: line_of(text, key),
        field: field.to_owned(),
        problem,
    };
    let raw: CameraYaml = serde_yaml_ng::from_str(text).map_err(|e| PerceptionError::File {
        file: file.to_owned(),
        line: e.location().map(|l| l.line()),
        field: "yaml".to_owned(),
        problem: e.to_string(),
    })?;
    let info = intrinsics(&raw, &bad)?;
    let pose = |key: &str, p: &PoseFile| {
        p.to_pose()
            .map_err(|(k, problem)| bad(key, &format!("{key}.{k}"), problem))
    };
    let mount = match (&raw.world_from_camera, &raw.ee_from_camera) {
        (Some(w), None) => Mount::World {
            world_from_camera: pose("world_from_camera", w)?,
        },
        (None, Some(e)) => Mount::Wrist {
            ee_from_camera: pose("ee_from_camera", e)?,
        },
        (Some(_), Some(_)) => {
            return Err(bad(
                "ee_from_camera",
                "ee_from_camera",
                "give world_from_camera (a fixed camera) or ee_from_camera (a wrist camera), \
                 not both"
                    .to_owned(),
            ));
        }
        (None, None) => {
            return Err(PerceptionError::File {
                file: file.to_owned(),
                line: None,
                field: "world_from_camera".to_owned(),
                problem: "missing: add world_from_camera (a fixed camera) or ee_from_camera \
                          (a wrist camera) to the calibration"
                    .to_owned(),
            });
        }
    };
    Ok(Camera {
        name: raw.camera_name,
        info,
        mount,
    })
}

/// The calibration's intrinsics and distortion, checked.
fn intrinsics(
    raw: &CameraYaml,
    bad: &dyn Fn(&str, &str, String) -> PerceptionError,
) -> Result<CameraInfo> {
    GrayImage::check_size(
        "image_width × image_height",
        raw.image_width,
        raw.image_height,
    )
    .map_err(|e| bad("image_width", "image_width", e.to_string()))?;
    let k = &raw.camera_matrix;
    shape(k, 3, 3).map_err(|p| bad("camera_matrix", "camera_matrix", p))?;
    let d = &k.data;
    let (fx, skew, cx, fy, cy) = (d[0], d[1], d[2], d[4], d[5]);
    if !d.iter().all(|v| v.is_finite()) || fx <= 0.0 || fy <= 0.0 {
        return Err(bad(
            "camera_matrix",
            "camera_matrix.data",
            format!("{d:?}: expected finite numbers with positive focal lengths"),
        ));
    }
    let off = |v: f64, want: f64| (v - want).abs() > 1e-9;
    if off(skew, 0.0) || off(d[3], 0.0) || off(d[6], 0.0) || off(d[7], 0.0) || off(d[8], 1.0) {
        return Err(bad(
            "camera_matrix",
            "camera_matrix.data",
            format!("{d:?}: expected [fx, 0, cx, 0, fy, cy, 0, 0, 1] (no skew)"),
        ));
    }
    if raw.distortion_model != "plumb_bob" {
        return Err(bad(
            "distortion_model",
            "distortion_model",
            format!(
                "{:?}: expected \"plumb_bob\" (the only model goalfilter has)",
                raw.distortion_model
            ),
        ));
    }
    let dist = &raw.distortion_coefficients;
    shape(dist, 1, 5).map_err(|p| bad("distortion_coefficients", "distortion_coefficients", p))?;
    if !dist.data.iter().all(|v| v.is_finite()) {
        return Err(bad(
            "distortion_coefficients",
            "distortion_coefficients.data",
            format!("{:?}: expected finite numbers", dist.data),
        ));
    }
    for (key, m, rows, cols) in [
        ("rectification_matrix", &raw.rectification_matrix, 3, 3),
        ("projection_matrix", &raw.projection_matrix, 3, 4),
    ] {
        if let Some(m) = m {
            shape(m, rows, cols).map_err(|p| bad(key, key, p))?;
        }
    }
    let mut distortion = [0.0; 5];
    distortion.copy_from_slice(&dist.data);
    Ok(CameraInfo {
        width_px: raw.image_width,
        height_px: raw.image_height,
        k: [fx, fy, cx, cy],
        distortion,
    })
}

/// Checks a matrix's declared shape and that its data fills it.
fn shape(m: &MatrixYaml, rows: usize, cols: usize) -> std::result::Result<(), String> {
    if m.rows != rows || m.cols != cols || m.data.len() != rows * cols {
        return Err(format!(
            "rows {}, cols {} and {} numbers: expected rows {rows}, cols {cols} and {} numbers",
            m.rows,
            m.cols,
            m.data.len(),
            rows * cols
        ));
    }
    Ok(())
}

/// The line (1-based) where a top-level `key:` is written, if it is.
fn line_of(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            l.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with(':'))
        })
        .map(|i| i + 1)
}
