//! Poses and twists, with units and frames in their names.
//!
//! Positions are metres, angles radians, velocities per second. A pose named `a_from_b` maps
//! coordinates in frame `b` into frame `a` (so `world_from_ee` places the end effector in the
//! world), as in rerun's and Sophus' conventions.

use nalgebra::{Quaternion, Unit, UnitQuaternion, Vector3};

/// A rigid pose: a position in metres and an orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Translation, metres.
    pub position_m: Vector3<f64>,
    /// Rotation.
    pub orientation: UnitQuaternion<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// No translation, no rotation.
    pub const IDENTITY: Self = Self {
        position_m: Vector3::new(0.0, 0.0, 0.0),
        orientation: Unit::new_unchecked(Quaternion::new(1.0, 0.0, 0.0, 0.0)),
    };

    /// A pure translation.
    pub fn from_position_m(x: f64, y: f64, z: f64) -> Self {
        Self {
            position_m: Vector3::new(x, y, z),
            orientation: UnitQuaternion::identity(),
        }
    }

    /// A translation and a rotation about the world's vertical axis (yaw), as scene files give it.
    pub fn from_position_yaw(position_m: Vector3<f64>, yaw_rad: f64) -> Self {
        Self {
            position_m,
            orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw_rad),
        }
    }

    /// Composition: with `self = a_from_b` and `b_from_c`, returns `a_from_c`.
    #[must_use]
    pub fn compose(&self, b_from_c: &Pose) -> Pose {
        Pose {
            position_m: self.position_m + self.orientation * b_from_c.position_m,
            orientation: self.orientation * b_from_c.orientation,
        }
    }

    /// The inverse: with `self = a_from_b`, returns `b_from_a`.
    #[must_use]
    pub fn inverse(&self) -> Pose {
        let b_from_a = self.orientation.inverse();
        Pose {
            position_m: -(b_from_a * self.position_m),
            orientation: b_from_a,
        }
    }

    /// Maps a point given in this pose's child frame into its parent frame.
    pub fn transform_point_m(&self, point_m: &Vector3<f64>) -> Vector3<f64> {
        self.position_m + self.orientation * point_m
    }

    /// True when every number in the pose is finite.
    pub fn is_finite(&self) -> bool {
        self.position_m.iter().all(|v| v.is_finite())
            && self.orientation.coords.iter().all(|v| v.is_finite())
    }
}

/// A spatial velocity: linear in m/s, angular in rad/s, both in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear_m_per_s: Vector3<f64>,
    /// Angular velocity (axis times rate), rad/s.
    pub angular_rad_per_s: Vector3<f64>,
}

impl Twist {
    /// No motion.
    pub const ZERO: Self = Self {
        linear_m_per_s: Vector3::new(0.0, 0.0, 0.0),
        angular_rad_per_s: Vector3::new(0.0, 0.0, 0.0),
    };

    /// A purely linear twist.
    pub fn linear(x_m_per_s: f64, y_m_per_s: f64, z_m_per_s: f64) -> Self {
        Self {
            linear_m_per_s: Vector3::new(x_m_per_s, y_m_per_s, z_m_per_s),
            angular_rad_per_s: Vector3::zeros(),
        }
    }

    /// True when all six numbers are finite.
    pub fn is_finite(&self) -> bool {
        self.linear_m_per_s.iter().all(|v| v.is_finite())
            && self.angular_rad_per_s.iter().all(|v| v.is_finite())
    }

    /// `self·s`, component-wise.
    #[must_use]
    pub fn scaled(&self, s: f64) -> Twist {
        Twist {
            linear_m_per_s: self.linear_m_per_s * s,
            angular_rad_per_s: self.angular_rad_per_s * s,
        }
    }

    /// `self + other`, component-wise.
    #[must_use]
    pub fn plus(&self, other: &Twist) -> Twist {
        Twist {
            linear_m_per_s: self.linear_m_per_s + other.linear_m_per_s,
            angular_rad_per_s: self.angular_rad_per_s + other.angular_rad_per_s,
        }
    }
}

/// Scales `v` down so that its norm is at most `max_norm`; leaves shorter vectors alone.
pub(crate) fn clamp_norm(v: Vector3<f64>, max_norm: f64) -> Vector3<f64> {
    let n = v.norm();
    // Also false for NaN, which passes through for the caller to catch.
    if n > max_norm { v * (max_norm / n) } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn compose_applies_the_parent_rotation_to_the_child_offset() {
        let world_from_obj = Pose::from_position_yaw(Vector3::new(1.0, 0.0, 0.0), FRAC_PI_2);
        let obj_from_handle = Pose::from_position_m(0.5, 0.0, 0.0);
        let world_from_handle = world_from_obj.compose(&obj_from_handle);
        assert!((world_from_handle.position_m - Vector3::new(1.0, 0.5, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn inverse_undoes_the_pose() {
        let a_from_b = Pose::from_position_yaw(Vector3::new(1.0, -2.0, 0.5), 0.7);
        let p = Vector3::new(0.3, 0.1, -0.2);
        let back = a_from_b
            .inverse()
            .transform_point_m(&a_from_b.transform_point_m(&p));
        assert!((back - p).norm() < 1e-12);
        let identity = a_from_b.compose(&a_from_b.inverse());
        assert!(identity.position_m.norm() < 1e-12 && identity.orientation.angle() < 1e-12);
    }

    #[test]
    fn clamp_norm_only_shortens() {
        let v = Vector3::new(3.0, 4.0, 0.0);
        assert!((clamp_norm(v, 1.0).norm() - 1.0).abs() < 1e-12);
        assert_eq!(clamp_norm(v, 10.0), v);
    }
}
