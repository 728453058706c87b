//! Trajectory compression: recorded (pose, gripper) samples of the human's teleoperation become a
//! few waypoints, the paper's `ξ̂_H` (Muckell et al. 2014 compare such compressors).
//!
//! Douglas–Peucker on position, with orientation as a second test: a sample is kept when it lies
//! farther than `tolerance_m` from the chord between the kept neighbours, or its orientation is
//! farther than `tolerance_rad` from the chord's interpolated orientation. The trajectory is first
//! cut at every gripper change, so every change survives (as the first sample with the new state),
//! and so do both end points. Iterative (explicit stack), O(n log n) typical, O(n²) worst case.

use std::time::Duration;

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::geometry::Pose;
use crate::input::Gripper;
use crate::plan::{Frame, Waypoint};

/// One recorded sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// When it was recorded.
    pub t: Duration,
    /// End-effector pose.
    pub world_from_ee: Pose,
    /// Gripper state.
    pub gripper: Gripper,
}

/// Compression tolerances.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CompressionConfig {
    /// Largest position error a dropped sample may have, metres. Default 1 cm.
    pub tolerance_m: f64,
    /// Largest orientation error a dropped sample may have, radians. Default 0.1 rad.
    pub tolerance_rad: f64,
}

impl Default for CompressionConfig {
    fn default() -> Self {
        Self {
            tolerance_m: 0.01,
            tolerance_rad: 0.1,
        }
    }
}

impl CompressionConfig {
    /// Checks that both tolerances are positive finite numbers.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("compression.tolerance_m", self.tolerance_m),
            ("compression.tolerance_rad", self.tolerance_rad),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Config {
                    field,
                    value: v.to_string(),
                    expected: "a positive finite number",
                });
            }
        }
        Ok(())
    }
}

/// Indices of the samples Douglas–Peucker keeps, ascending.
///
/// # Errors
/// [`Error::Config`] for a tolerance that is not positive, [`Error::Invalid`] for a sample with a
/// non-finite pose (its index is named).
pub fn compress_indices(
    samples: &[TrajectorySample],
    cfg: &CompressionConfig,
) -> Result<Vec<usize>> {
    cfg.validate()?;
    if let Some(i) = samples.iter().position(|s| !s.world_from_ee.is_finite()) {
        return Err(Error::Invalid {
            what: "trajectory",
            reason: format!("sample {i} has a non-finite pose"),
        });
    }
    if samples.is_empty() {
        return Ok(Vec::new());
    }
    let mut keep = vec![false; samples.len()];
    let last = samples.len() - 1;
    keep[0] = true;
    keep[last] = true;
    let mut cuts = vec![0];
    for i in 1..samples.len() {
        if samples[i].gripper != samples[i - 1].gripper {
            keep[i] = true;
            cuts.push(i);
        }
    }
    cuts.push(last);
    let mut stack: Vec<(usize, usize)> = cuts.windows(2).map(|w| (w[0], w[1])).collect();
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (worst, exceeds) = farthest(samples, a, b, cfg);
        if exceeds {
            keep[worst] = true;
            stack.push((a, worst));
            stack.push((worst, b));
        }
    }
    Ok((0..samples.len()).filter(|&i| keep[i]).collect())
}

/// Compresses a trajectory into world-frame waypoints; a waypoint where the gripper changed (and
/// the last one) expects the gripper state recorded there.
///
/// # Errors
/// As [`compress_indices`].
pub fn compress(samples: &[TrajectorySample], cfg: &CompressionConfig) -> Result<Vec<Waypoint>> {
    let indices = compress_indices(samples, cfg)?;
    Ok(indices
        .iter()
        .map(|&i| {
            let s = &samples[i];
            let changed = i == 0 || samples[i - 1].gripper != s.gripper;
            Waypoint {
                frame: Frame::World,
                position_m: s.world_from_ee.position_m,
                orientation: Some(s.world_from_ee.orientation),
                gripper: (changed || i + 1 == samples.len()).then_some(s.gripper),
                tolerance_m: cfg.tolerance_m,
                tolerance_rad: cfg.tolerance_rad,
                extent_m: Vector3::zeros(),
            }
        })
        .collect())
}

/// The sample strictly between `a` and `b` with the largest error relative to the tolerances,
/// and whether it exceeds them.
fn farthest(
    samples: &[TrajectorySample],
    a: usize,
    b: usize,
    cfg: &CompressionConfig,
) -> (usize, bool) {
    let pa = samples[a].world_from_ee;
    let pb = samples[b].world_from_ee;
    let chord: Vector3<f64> = pb.position_m - pa.position_m;
    let length2 = chord.norm_squared();
    let mut worst = (a + 1, f64::NEG_INFINITY);
    for (i, s) in samples.iter().enumerate().take(b).skip(a + 1) {
        let p = s.world_from_ee.position_m;
        let u = if length2 > 0.0 {
            ((p - pa.position_m).dot(&chord) / length2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let position_error = (pa.position_m + chord * u - p).norm();
        // Orientation is interpolated in time (a synchronised error, as in SQUISH-E), which
        // also works where the end effector turns in place and the chord has no length.
        let span_s = (samples[b].t.saturating_sub(samples[a].t)).as_secs_f64();
        let u_t = if span_s > 0.0 {
            (s.t.saturating_sub(samples[a].t).as_secs_f64() / span_s).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = pa
            .orientation
            .try_slerp(&pb.orientation, u_t, 1e-9)
            .unwrap_or(pa.orientation);
        let angle_error = q.angle_to(&s.world_from_ee.orientation);
        let score = (position_error / cfg.tolerance_m).max(angle_error / cfg.tolerance_rad);
        if score > worst.1 {
            worst = (i, score);
        }
    }
    (worst.0, worst.1 > 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    fn sample(k: usize, x: f64, y: f64, gripper: Gripper) -> TrajectorySample {
        TrajectorySample {
            t: Duration::from_millis(10 * k as u64),
            world_from_ee: Pose::from_position_m(x, y, 0.0),
            gripper,
        }
    }

    #[test]
    fn an_l_shaped_path_keeps_its_corner_and_ends() {
        // 0..=100 along x, then 1..=100 along y: a corner at index 100.
        let mut path: Vec<TrajectorySample> = (0..=100)
            .map(|k| sample(k, k as f64 * 0.01, 0.0, Gripper::Open))
            .collect();
        path.extend((1..=100).map(|k| sample(100 + k, 1.0, k as f64 * 0.01, Gripper::Open)));
        let kept = compress_indices(&path, &CompressionConfig::default()).unwrap();
        assert_eq!(kept, vec![0, 100, 200]);
    }

    #[test]
    fn every_gripper_change_survives_even_on_a_straight_line() {
        let path: Vec<TrajectorySample> = (0..=100)
            .map(|k| {
                let g = if (30..70).contains(&k) {
                    Gripper::Closed
                } else {
                    Gripper::Open
                };
                sample(k, k as f64 * 0.01, 0.0, g)
            })
            .collect();
        let waypoints = compress(&path, &CompressionConfig::default()).unwrap();
        let kept: Vec<f64> = waypoints.iter().map(|w| w.position_m.x).collect();
        assert_eq!(kept.len(), 4);
        assert!((kept[1] - 0.30).abs() < 1e-12 && (kept[2] - 0.70).abs() < 1e-12);
        assert_eq!(waypoints[1].gripper, Some(Gripper::Closed));
        assert_eq!(waypoints[2].gripper, Some(Gripper::Open));
    }

    #[test]
    fn a_turn_in_place_is_kept_by_the_orientation_test() {
        // Standing still, the wrist turns steadily from 0 to 1 rad over samples 0..=5, then holds:
        // only the bend in orientation at sample 5 is needed.
        let mut path: Vec<TrajectorySample> = (0..=10)
            .map(|k| sample(k, 0.0, 0.0, Gripper::Open))
            .collect();
        for (k, s) in path.iter_mut().enumerate() {
            let yaw = (k as f64 / 5.0).min(1.0);
            s.world_from_ee.orientation = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
        }
        let kept = compress_indices(&path, &CompressionConfig::default()).unwrap();
        assert_eq!(kept, vec![0, 5, 10]);
    }

    #[test]
    fn bad_input_is_named() {
        let mut path = vec![sample(0, 0.0, 0.0, Gripper::Open); 3];
        path[2].world_from_ee.position_m.y = f64::NAN;
        let msg = compress_indices(&path, &CompressionConfig::default())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("sample 2"), "{msg}");
        let cfg = CompressionConfig {
            tolerance_m: 0.0,
            ..CompressionConfig::default()
        };
        let msg = compress_indices(&path[..1], &cfg).unwrap_err().to_string();
        assert!(msg.contains("compression.tolerance_m"), "{msg}");
        assert!(
            compress_indices(&[], &CompressionConfig::default())
                .unwrap()
                .is_empty()
        );
    }
}
