//! A camera's intrinsics and lens distortion, as ROS's `sensor_msgs/msg/CameraInfo` holds them
//! (the pinhole matrix K and the `plumb_bob` coefficients k1, k2, p1, p2, k3), in the
//! optical frame: x right, y down, z forward.

use nalgebra::{Vector2, Vector3};

/// What a camera's calibration says about how it images the world.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfo {
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Focal lengths and principal point, pixels: `[fx, fy, cx, cy]`.
    pub k: [f64; 4],
    /// `plumb_bob` distortion: `[k1, k2, p1, p2, k3]` (all zero for none).
    pub distortion: [f64; 5],
}

/// Fixed-point iterations that undo the distortion (what OpenCV's `undistortPoints` does).
const UNDISTORT_STEPS: usize = 20;

impl CameraInfo {
    /// A camera without distortion.
    pub fn pinhole(width_px: u32, height_px: u32, k: [f64; 4]) -> Self {
        Self {
            width_px,
            height_px,
            k,
            distortion: [0.0; 5],
        }
    }

    /// Where a point in the camera's frame appears, pixels (distorted as the lens does);
    /// `None` for a point not in front of the camera.
    pub fn project(&self, p_m: &Vector3<f64>) -> Option<Vector2<f64>> {
        if p_m.z <= 1e-9 || !p_m.iter().all(|v| v.is_finite()) {
            return None;
        }
        let (x, y) = self.distort(p_m.x / p_m.z, p_m.y / p_m.z);
        let [fx, fy, cx, cy] = self.k;
        Some(Vector2::new(fx * x + cx, fy * y + cy))
    }

    /// The normalised image coordinates (x/z, y/z) of what appears at the pixel `px`, the
    /// lens's distortion undone.
    pub fn undistort(&self, px: &Vector2<f64>) -> Vector2<f64> {
        let [fx, fy, cx, cy] = self.k;
        let (xd, yd) = ((px.x - cx) / fx, (px.y - cy) / fy);
        if self.distortion.iter().all(|d| *d == 0.0) {
            return Vector2::new(xd, yd);
        }
        let [k1, k2, p1, p2, k3] = self.distortion;
        let (mut x, mut y) = (xd, yd);
        for _ in 0..UNDISTORT_STEPS {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            let dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
            let dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
            x = (xd - dx) / radial;
            y = (yd - dy) / radial;
        }
        Vector2::new(x, y)
    }

    fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        (
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        )
    }

    /// Whether the pixel `px` is in the image.
    pub fn contains(&self, px: &Vector2<f64>) -> bool {
        px.x >= 0.0
            && px.y >= 0.0
            && px.x < f64::from(self.width_px)
            && px.y < f64::from(self.height_px)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undistorting_a_projection_gives_the_point_back() {
        let cam = CameraInfo {
            distortion: [-0.28, 0.07, 0.001, -0.0005, 0.0],
            ..CameraInfo::pinhole(640, 480, [610.0, 605.0, 318.0, 243.0])
        };
        for p in [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.2, -0.15, 0.7),
            Vector3::new(-0.3, 0.2, 0.9),
        ] {
            let px = cam.project(&p).unwrap();
            let back = cam.undistort(&px);
            assert!(
                (back - Vector2::new(p.x / p.z, p.y / p.z)).norm() < 1e-9,
                "{p:?}"
            );
        }
        assert!(cam.project(&Vector3::new(0.0, 0.0, -1.0)).is_none());
        assert!(cam.project(&Vector3::new(f64::NAN, 0.0, 1.0)).is_none());
    }
}
