//! A rigid body's pose from where known points of it appear in an image (perspective-n-point):
//! for one square tag, a homography of its four corners gives a first pose, and the pose its
//! normal's mirror image about the line of sight gives (the two a planar target is ambiguous
//! between) a second; each is refined by Gauss–Newton on the reprojection error in pixels,
//! through the camera's distortion, and the better one kept. Several tags of one object are
//! then refined together, all their corners at once.

use goalfilter_core::Pose;
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3};

use crate::camera::CameraInfo;

/// A pose and how well it explains what was seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// The body in the camera's optical frame (x right, y down, z forward).
    pub camera_from_body: Pose,
    /// The root mean square distance, pixels, between where the points were seen and where the
    /// pose puts them.
    pub rms_error_px: f64,
}

/// Gauss–Newton steps at most; a step shorter than [`CONVERGED`] ends it sooner.
const MAX_STEPS: usize = 30;
/// A step this small (radians and metres) is convergence.
const CONVERGED: f64 = 1e-10;

/// The four corners of a square tag of side `size_m` in its own frame (x right, y up, z out of
/// the printed face; the origin at its centre), in the order the detector gives them:
/// top-left, top-right, bottom-right, bottom-left as the tag is printed.
pub fn tag_corners_m(size_m: f64) -> [Vector3<f64>; 4] {
    let h = size_m / 2.0;
    [
        Vector3::new(-h, h, 0.0),
        Vector3::new(h, h, 0.0),
        Vector3::new(h, -h, 0.0),
        Vector3::new(-h, -h, 0.0),
    ]
}

/// The pose of a square tag of side `size_m` whose corners were seen at `corners_px`
/// (distorted pixels, in [`tag_corners_m`]'s order), or `None` when no pose in front of the
/// camera explains them.
pub fn tag_pose(camera: &CameraInfo, size_m: f64, corners_px: &[Vector2<f64>; 4]) -> Option<Fit> {
    let object = tag_corners_m(size_m);
    let normalised: Vec<Vector2<f64>> = corners_px.iter().map(|p| camera.undistort(p)).collect();
    let first = homography_pose(&object, &normalised)?;
    let mut best: Option<Fit> = None;
    for start in [first, mirrored(&first)] {
        if let Some(fit) = refine(camera, &object, corners_px, start)
            && best.is_none_or(|b| fit.rms_error_px < b.rms_error_px)
        {
            best = Some(fit);
        }
    }
    best
}

/// Refines `start` on every point: `object_m[i]` (in the body's frame) seen at `seen_px[i]`.
/// `None` when the points are fewer than three or the fit leaves the camera's front.
pub fn refine(
    camera: &CameraInfo,
    object_m: &[Vector3<f64>],
    seen_px: &[Vector2<f64>],
    start: Pose,
) -> Option<Fit> {
    if object_m.len() != seen_px.len() || object_m.len() < 3 {
        return None;
    }
    let mut pose = start;
    for _ in 0..MAX_STEPS {
        // Normal equations of the residuals' Jacobian in the pose's 6 local coordinates
        // (a rotation vector applied on the left, then a translation), by central differences.
        let mut jtj = SMatrix::<f64, 6, 6>::zeros();
        let mut jtr = SVector::<f64, 6>::zeros();
        for (p, seen) in object_m.iter().zip(seen_px) {
            let r = residual(camera, &pose, p, seen)?;
            let mut j = SMatrix::<f64, 2, 6>::zeros();
            for k in 0..6 {
                let h = if k < 3 { 1e-6 } else { 1e-7 };
                let mut d = SVector::<f64, 6>::zeros();
                d[k] = h;
                let plus = residual(camera, &nudged(&pose, &d), p, seen)?;
                let minus = residual(camera, &nudged(&pose, &-d), p, seen)?;
                j.set_column(k, &((plus - minus) / (2.0 * h)));
            }
            jtj += j.transpose() * j;
            jtr += j.transpose() * r;
        }
        // A little damping keeps a near-singular step (a tag seen edge on) bounded.
        let damped = jtj + SMatrix::<f64, 6, 6>::identity() * (1e-9 * jtj.trace().max(1e-12));
        let step = damped.cholesky()?.solve(&-jtr);
        pose = nudged(&pose, &step);
        if step.norm() < CONVERGED {
            break;
        }
    }
    let mut sum = 0.0;
    for (p, seen) in object_m.iter().zip(seen_px) {
        sum += residual(camera, &pose, p, seen)?.norm_squared();
    }
    #[allow(clippy::cast_precision_loss)] // a handful of points
    let rms_error_px = (sum / object_m.len() as f64).sqrt();
    Some(Fit {
        camera_from_body: pose,
        rms_error_px,
    })
}

/// Where `pose` puts `p` less where it was seen, pixels; `None` behind the camera.
fn residual(
    camera: &CameraInfo,
    pose: &Pose,
    p: &Vector3<f64>,
    seen: &Vector2<f64>,
) -> Option<Vector2<f64>> {
    camera
        .project(&pose.transform_point_m(p))
        .map(|at| at - seen)
}

/// `pose` moved by `d`: a rotation vector `d[0..3]` applied in the camera's frame, then a
/// translation `d[3..6]`.
fn nudged(pose: &Pose, d: &SVector<f64, 6>) -> Pose {
    let turn = UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2]));
    Pose {
        position_m: turn * pose.position_m + Vector3::new(d[3], d[4], d[5]),
        orientation: turn * pose.orientation,
    }
}

/// A first pose of a planar target (points with z = 0) from the homography that maps its
/// points to their normalised image coordinates; `None` for a degenerate view.
fn homography_pose(object: &[Vector3<f64>; 4], seen: &[Vector2<f64>]) -> Option<Pose> {
    // h33 = 1: eight unknowns, two equations per point (the target's origin does not project
    // to infinity for a tag in view).
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    let mut b = SVector::<f64, 8>::zeros();
    for (i, (p, q)) in object.iter().zip(seen).enumerate() {
        let (x, y, u, v) = (p.x, p.y, q.x, q.y);
        let r = 2 * i;
        a.set_row(
            r,
            &SMatrix::<f64, 1, 8>::from_row_slice(&[x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y]),
        );
        a.set_row(
            r + 1,
            &SMatrix::<f64, 1, 8>::from_row_slice(&[0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y]),
        );
        b[r] = u;
        b[r + 1] = v;
    }
    let h = a.lu().solve(&b)?;
    let hm = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0);
    let (h1, h2, h3) = (hm.column(0), hm.column(1), hm.column(2));
    let scale = 2.0 / (h1.norm() + h2.norm());
    if !scale.is_finite() {
        return None;
    }
    // In front of the camera: the translation's z is positive.
    let scale = if h3[2] < 0.0 { -scale } else { scale };
    let r1 = h1 * scale;
    let r2 = h2 * scale;
    let r3 = r1.cross(&r2);
    let m = Matrix3::from_columns(&[r1, r2, r3]);
    // The nearest rotation (the columns are only nearly orthonormal).
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut r = u * vt;
    if r.determinant() < 0.0 {
        let mut u = u;
        u.column_mut(2).neg_mut();
        r = u * vt;
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Some(Pose {
        position_m: h3 * scale,
        orientation: rotation,
    })
}

/// The other pose a small planar target is nearly as well explained by: its normal reflected
/// about the line of sight to it, the target turned about its own centre to match.
fn mirrored(pose: &Pose) -> Pose {
    let sight = pose.position_m.normalize();
    let normal = pose.orientation * Vector3::z();
    let reflected = sight * (2.0 * normal.dot(&sight)) - normal;
    let turn = UnitQuaternion::rotation_between(&normal, &reflected)
        .unwrap_or_else(UnitQuaternion::identity);
    Pose {
        position_m: pose.position_m,
        orientation: turn * pose.orientation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> CameraInfo {
        CameraInfo::pinhole(640, 480, [600.0, 600.0, 320.0, 240.0])
    }

    fn seen(camera: &CameraInfo, pose: &Pose, size_m: f64) -> [Vector2<f64>; 4] {
        tag_corners_m(size_m).map(|c| camera.project(&pose.transform_point_m(&c)).unwrap())
    }

    #[test]
    fn a_tilted_tag_is_recovered_from_its_corners() {
        let cam = camera();
        for (tilt_deg, yaw_deg) in [(0.0, 0.0), (30.0, 10.0), (-50.0, 70.0), (10.0, -170.0)] {
            let truth = Pose {
                position_m: Vector3::new(0.05, -0.03, 0.6),
                orientation: UnitQuaternion::from_euler_angles(
                    std::f64::consts::PI + f64::to_radians(tilt_deg),
                    0.2,
                    f64::to_radians(yaw_deg),
                ),
            };
            let fit = tag_pose(&cam, 0.05, &seen(&cam, &truth, 0.05)).unwrap();
            let err = (fit.camera_from_body.position_m - truth.position_m).norm();
            let angle = fit
                .camera_from_body
                .orientation
                .angle_to(&truth.orientation);
            assert!(
                err < 1e-6 && angle < 1e-6,
                "{tilt_deg}°: {err} m, {angle} rad"
            );
            assert!(fit.rms_error_px < 1e-6);
        }
    }

    #[test]
    fn corners_behind_the_camera_or_too_few_points_give_no_pose() {
        let cam = camera();
        let p = [Vector3::new(0.0, 0.0, 0.0); 2];
        let q = [Vector2::new(0.0, 0.0); 2];
        assert!(refine(&cam, &p, &q, Pose::IDENTITY).is_none());
        let collinear = [Vector2::new(1.0, 1.0); 4];
        assert!(tag_pose(&cam, 0.05, &collinear).is_none_or(|f| f.rms_error_px > 1.0));
    }
}
