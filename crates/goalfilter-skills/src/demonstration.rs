//! Recording a goal episode and compressing it into a demonstration: waypoints in the frame of
//! the goal's anchor object (the target of a two-place goal, else the object).
//!
//! Every waypoint is expressed in the anchor's frame *as it was when the episode began*. Where
//! the anchor stood still (a door's cabinet, a plate), that is the anchor's live frame, and the
//! skill written from it follows the anchor when it moves between episodes. Where the anchor
//! itself moved during the episode (the toy car being pushed, the bread being carried), the
//! waypoint is marked `anchor_moving`: a skill places it relative to where the anchor stands when
//! the plan is made, fixed in the world from then on — a waypoint riding on a moving anchor would
//! run away from the hand.

use std::time::Duration;

use goalfilter_core::compress::{CompressionConfig, TrajectorySample, compress_indices};
use goalfilter_core::{Goal, Gripper, ObjectId, Pose, Twist};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::SkillError;

/// One tick of a goal episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeSample {
    /// When it was recorded.
    pub t: Duration,
    /// The end effector.
    pub world_from_ee: Pose,
    /// The gripper.
    pub gripper: Gripper,
    /// What the human commanded.
    pub human: Twist,
    /// The anchor object's pose.
    pub world_from_anchor: Pose,
}

/// One waypoint of a demonstration, in the anchor's frame at the start of the episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoWaypoint {
    /// Where the end effector was, metres.
    pub position_m: [f64; 3],
    /// How it was turned (roll, pitch, yaw in radians), when the episode turned it at all.
    pub rpy_rad: Option<[f64; 3]>,
    /// The gripper state, where it changed (and at the end).
    pub gripper: Option<Gripper>,
    /// The anchor had moved from its starting pose by this sample.
    pub anchor_moving: bool,
}

impl DemoWaypoint {
    /// The position as a vector.
    pub fn position(&self) -> Vector3<f64> {
        Vector3::from(self.position_m)
    }
}

/// A compressed demonstration of one goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Demonstration {
    /// The goal, as a label (`open(oven)`).
    pub goal: String,
    /// The object whose frame the waypoints are in.
    pub anchor: String,
    /// The waypoints, in order.
    pub waypoints: Vec<DemoWaypoint>,
}

/// How far the anchor may drift and still count as standing still.
const STILL_M: f64 = 0.002;
const STILL_RAD: f64 = 0.02;

/// Records one goal episode.
#[derive(Debug, Clone)]
pub struct Recorder {
    goal: Goal,
    samples: Vec<EpisodeSample>,
}

/// The object a goal's waypoints are anchored to: its target if it has one, else its object.
pub fn anchor_of(goal: &Goal) -> &ObjectId {
    goal.target.as_ref().unwrap_or(&goal.object)
}

impl Recorder {
    /// A recorder for `goal` with room for `capacity` samples before it grows.
    pub fn new(goal: Goal, capacity: usize) -> Self {
        Self {
            goal,
            samples: Vec::with_capacity(capacity),
        }
    }

    /// The goal being recorded.
    pub fn goal(&self) -> &Goal {
        &self.goal
    }

    /// Adds a sample.
    pub fn push(&mut self, sample: EpisodeSample) {
        self.samples.push(sample);
    }

    /// Adds samples.
    pub fn extend(&mut self, samples: impl IntoIterator<Item = EpisodeSample>) {
        self.samples.extend(samples);
    }

    /// The samples so far.
    pub fn samples(&self) -> &[EpisodeSample] {
        &self.samples
    }

    /// Starts over for another goal, keeping the buffer.
    pub fn restart(&mut self, goal: Goal) {
        self.goal = goal;
        self.samples.clear();
    }

    /// Compresses the episode into a demonstration.
    ///
    /// # Errors
    /// [`SkillError::Demonstration`] for fewer than two samples or a non-finite pose (named by
    /// its index).
    pub fn finish(&self, cfg: &CompressionConfig) -> Result<Demonstration, SkillError> {
        let fail = |message: String| SkillError::Demonstration {
            goal: self.goal.to_string(),
            message,
        };
        if self.samples.len() < 2 {
            return Err(fail(format!(
                "{} samples recorded; at least 2 are needed",
                self.samples.len()
            )));
        }
        if let Some(i) = self
            .samples
            .iter()
            .position(|s| !(s.world_from_ee.is_finite() && s.world_from_anchor.is_finite()))
        {
            return Err(fail(format!("sample {i} has a non-finite pose")));
        }
        let start = self.samples[0].world_from_anchor;
        let anchor_from_world = start.inverse();
        let in_anchor: Vec<TrajectorySample> = self
            .samples
            .iter()
            .map(|s| TrajectorySample {
                t: s.t,
                world_from_ee: anchor_from_world.compose(&s.world_from_ee),
                gripper: s.gripper,
            })
            .collect();
        let kept =
            compress_indices(&in_anchor, cfg).map_err(|e| fail(format!("compression: {e}")))?;
        let first = in_anchor[0].world_from_ee.orientation;
        let turned = in_anchor
            .iter()
            .any(|s| s.world_from_ee.orientation.angle_to(&first) > cfg.tolerance_rad);
        let waypoints = kept
            .iter()
            .map(|&i| {
                let s = &in_anchor[i];
                let changed = i == 0 || in_anchor[i - 1].gripper != s.gripper;
                let anchor = self.samples[i].world_from_anchor;
                let moving = (anchor.position_m - start.position_m).norm() > STILL_M
                    || anchor.orientation.angle_to(&start.orientation) > STILL_RAD;
                DemoWaypoint {
                    position_m: s.world_from_ee.position_m.into(),
                    rpy_rad: turned.then(|| {
                        let (r, p, y) = s.world_from_ee.orientation.euler_angles();
                        [r, p, y]
                    }),
                    gripper: (changed || i + 1 == in_anchor.len()).then_some(s.gripper),
                    anchor_moving: moving,
                }
            })
            .collect();
        Ok(Demonstration {
            goal: self.goal.to_string(),
            anchor: anchor_of(&self.goal).to_string(),
            waypoints,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_ms: u64, x: f64, gripper: Gripper, anchor_x: f64) -> EpisodeSample {
        EpisodeSample {
            t: Duration::from_millis(t_ms),
            world_from_ee: Pose::from_position_m(x, 0.0, 0.2),
            gripper,
            human: Twist::ZERO,
            world_from_anchor: Pose::from_position_yaw(Vector3::new(anchor_x, 0.5, 0.0), 0.5),
        }
    }

    #[test]
    fn waypoints_are_in_the_anchor_frame_with_gripper_changes_and_motion_marked() {
        let goal: Goal = "push(car)".parse().unwrap();
        let mut r = Recorder::new(goal, 16);
        for k in 0u8..=10 {
            let x = 0.1 * f64::from(k);
            let gripper = if k >= 5 {
                Gripper::Closed
            } else {
                Gripper::Open
            };
            let anchor_x = if k > 7 { 0.3 + x } else { 1.0 };
            r.push(sample(10 * u64::from(k), x, gripper, anchor_x));
        }
        let demo = r.finish(&CompressionConfig::default()).unwrap();
        assert_eq!(demo.anchor, "car");
        assert!(demo.waypoints.iter().all(|w| w.rpy_rad.is_none()));
        let first = &demo.waypoints[0];
        // World (0, 0, 0.2) seen from an anchor at (1, 0.5, 0) turned 0.5 rad.
        let expected = Pose::from_position_yaw(Vector3::new(1.0, 0.5, 0.0), 0.5)
            .inverse()
            .transform_point_m(&Vector3::new(0.0, 0.0, 0.2));
        assert!((first.position() - expected).norm() < 1e-12);
        assert_eq!(first.gripper, Some(Gripper::Open));
        assert!(!first.anchor_moving);
        let grasp = demo
            .waypoints
            .iter()
            .find(|w| w.gripper == Some(Gripper::Closed))
            .unwrap();
        assert!(!grasp.anchor_moving);
        assert!(demo.waypoints.last().unwrap().anchor_moving);
    }

    #[test]
    fn too_short_or_non_finite_episodes_are_refused() {
        let goal: Goal = "pick(cup)".parse().unwrap();
        let mut r = Recorder::new(goal.clone(), 4);
        r.push(sample(0, 0.0, Gripper::Open, 1.0));
        assert!(matches!(
            r.finish(&CompressionConfig::default()),
            Err(SkillError::Demonstration { .. })
        ));
        r.push(sample(10, f64::NAN, Gripper::Open, 1.0));
        let e = r.finish(&CompressionConfig::default()).unwrap_err();
        assert!(e.to_string().contains("sample 1"), "{e}");
        r.restart(goal);
        assert!(r.samples().is_empty());
    }
}
