//! A small transform buffer: the newest transform of each child frame, and a frame's pose in
//! the base frame through its chain of parents (a marker detector publishes tags in the
//! camera's frame, the camera's pose comes from another node).

use std::collections::HashMap;
use std::time::Instant;

use goalfilter_core::Pose;

use crate::msgs::TfMessage;
use crate::topics::pose_of;

/// The longest chain of parents followed (a cycle, or a tree deeper than any arm's, stops).
const MAX_DEPTH: usize = 16;

/// Each child frame's newest transform: its parent, its pose in the parent, when it arrived.
#[derive(Debug, Default, Clone)]
pub struct TfBuffer {
    frames: HashMap<String, (String, Pose, Instant)>,
    /// Transforms refused for non-finite numbers or a zero quaternion.
    pub refused: u64,
}

impl TfBuffer {
    /// Takes in `msg`, arrived at `at`.
    pub fn insert(&mut self, msg: &TfMessage, at: Instant) {
        for t in &msg.transforms {
            let Some(p) = pose_of(&t.transform) else {
                self.refused += 1;
                continue;
            };
            let parent = t.header.frame_id.trim_start_matches('/');
            let child = t.child_frame_id.trim_start_matches('/');
            match self.frames.get_mut(child) {
                Some(slot) => {
                    slot.0.clear();
                    slot.0.push_str(parent);
                    slot.1 = p;
                    slot.2 = at;
                }
                None => {
                    self.frames
                        .insert(child.to_owned(), (parent.to_owned(), p, at));
                }
            }
        }
    }

    /// `frame`'s pose in `base`, and when the oldest transform on the way arrived; `None` when
    /// no chain of known transforms leads from `frame` to `base`.
    pub fn lookup(&self, base: &str, frame: &str) -> Option<(Pose, Instant)> {
        let base = base.trim_start_matches('/');
        let mut at = self.frames.get(frame.trim_start_matches('/'))?.2;
        let mut base_from_frame = Pose::default();
        let mut current = frame.trim_start_matches('/');
        for _ in 0..MAX_DEPTH {
            if current == base {
                return Some((base_from_frame, at));
            }
            let (parent, parent_from_current, arrived) = self.frames.get(current)?;
            base_from_frame = parent_from_current.compose(&base_from_frame);
            at = at.min(*arrived);
            current = parent;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{Header, TransformStamped};
    use crate::topics::pose;

    fn tf(parent: &str, child: &str, p: Pose) -> TransformStamped {
        TransformStamped {
            header: Header {
                frame_id: parent.into(),
                ..Header::default()
            },
            child_frame_id: child.into(),
            transform: pose(&p),
        }
    }

    #[test]
    fn a_tag_seen_by_a_camera_resolves_into_the_world() {
        let mut b = TfBuffer::default();
        let now = Instant::now();
        let camera = Pose::from_position_yaw([1.0, 0.0, 1.0].into(), std::f64::consts::FRAC_PI_2);
        b.insert(
            &TfMessage {
                transforms: vec![
                    tf("world", "camera", camera),
                    tf("/camera", "oven", Pose::from_position_m(0.5, 0.0, 0.0)),
                ],
            },
            now,
        );
        let (p, _) = b.lookup("world", "oven").unwrap();
        assert!((p.position_m - nalgebra::Vector3::new(1.0, 0.5, 1.0)).norm() < 1e-12);
        assert!(b.lookup("world", "cup").is_none());
        assert!(
            b.lookup("map", "oven").is_none(),
            "no chain to another base"
        );
        // A cycle ends.
        b.insert(
            &TfMessage {
                transforms: vec![tf("b", "a", Pose::default()), tf("a", "b", Pose::default())],
            },
            now,
        );
        assert!(b.lookup("world", "a").is_none());
    }
}
