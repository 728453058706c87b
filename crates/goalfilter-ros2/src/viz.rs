//! What the belief looks like, for people watching in ROS 2: `RViz` markers (a sphere on each
//! goal's object, coloured from red at weight 0 to green at 1 and labelled with the goal and
//! its weight, and the MAP goal's plan as a line strip from the hand) and the belief as JSON on
//! a `std_msgs/msg/String` topic, for a lab's own tools.

use std::fmt::Write as _;

use goalfilter_core::{Belief, PerceivedState};
use nalgebra::Vector3;

use crate::error::Result;
use crate::msgs::{
    Color, Header, Marker, MarkerArray, Pose, StringMsg, Time, Vector3 as RosVector3, action, kind,
};
use crate::node::{Node, Publisher};
use crate::topics::{Topics, vector};

/// The markers' and the belief's publishers, and the messages they reuse.
pub struct Viz {
    markers: Publisher<MarkerArray>,
    belief: Publisher<StringMsg>,
    frame: String,
    msg: MarkerArray,
    text: StringMsg,
}

impl std::fmt::Debug for Viz {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Viz").finish_non_exhaustive()
    }
}

/// One frame of what to show.
#[derive(Debug, Clone, Copy)]
pub struct Shown<'a> {
    /// The session's time, s.
    pub t_s: f64,
    /// The belief.
    pub belief: &'a Belief,
    /// The MAP goal's index in it, if there is one.
    pub map: Option<usize>,
    /// The MAP goal's plan from the hand on, world frame.
    pub plan_m: &'a [Vector3<f64>],
    /// Where things are.
    pub perceived: &'a PerceivedState,
    /// The blend's α.
    pub alpha: f64,
}

fn color_of(weight: f64) -> Color {
    #[allow(clippy::cast_possible_truncation)] // a weight in [0, 1]
    let w = weight.clamp(0.0, 1.0) as f32;
    Color {
        r: 1.0 - w,
        g: w,
        b: 0.1,
        a: 0.8,
    }
}

fn at(p: &Vector3<f64>) -> Pose {
    Pose {
        position: vector(p),
        ..Pose::default()
    }
}

impl Viz {
    /// Declares the publishers on `node`.
    ///
    /// # Errors
    /// As [`Node::publisher`].
    pub fn new(node: &mut Node, topics: &Topics) -> Result<Self> {
        Ok(Self {
            markers: node.publisher(&topics.markers, 1)?,
            belief: node.publisher(&topics.belief, 1)?,
            frame: topics.base_frame.clone(),
            msg: MarkerArray::default(),
            text: StringMsg::default(),
        })
    }

    /// Publishes `shown`, stamped `now_unix_ns`.
    ///
    /// # Errors
    /// [`crate::Ros2Error::Zenoh`] when the session is closed.
    pub fn publish(&mut self, shown: &Shown<'_>, now_unix_ns: i64) -> Result<()> {
        let header = Header {
            stamp: Time::from_unix_ns(now_unix_ns),
            frame_id: self.frame.clone(),
        };
        let marker = |ns: &str, id: i32, kind: i32| Marker {
            header: header.clone(),
            ns: ns.into(),
            id,
            kind,
            action: action::ADD,
            lifetime: Time { sec: 1, nanosec: 0 },
            ..Marker::default()
        };
        self.msg.markers.clear();
        self.msg.markers.push(Marker {
            action: action::DELETE_ALL,
            ..marker("goalfilter", 0, kind::SPHERE)
        });
        let mut id = 0;
        for (k, (goal, weight)) in shown.belief.iter().enumerate() {
            let Some(o) = shown.perceived.objects.iter().find(|o| o.id == goal.object) else {
                continue;
            };
            let p = o.world_from_object.position_m;
            let mark = shown.map == Some(k);
            let size = if mark { 0.08 } else { 0.05 };
            id += 1;
            self.msg.markers.push(Marker {
                pose: at(&p),
                scale: RosVector3 {
                    x: size,
                    y: size,
                    z: size,
                },
                color: color_of(weight),
                ..marker("goals", id, kind::SPHERE)
            });
            let mut label = marker("labels", id, kind::TEXT_VIEW_FACING);
            label.pose = at(&(p + Vector3::new(0.0, 0.0, 0.08 + 0.04 * f64::from(id % 3))));
            label.scale.z = 0.03;
            label.color = Color {
                r: 1.0,
                g: 1.0,
                b: 1.0,
                a: 1.0,
            };
            let _ = write!(label.text, "{goal} {weight:.2}");
            self.msg.markers.push(label);
        }
        if !shown.plan_m.is_empty() {
            let mut line = marker("plan", 0, kind::LINE_STRIP);
            line.scale.x = 0.01;
            line.color = Color {
                r: 0.2,
                g: 0.6,
                b: 1.0,
                a: 1.0,
            };
            line.points
                .push(vector(&shown.perceived.robot.world_from_ee.position_m));
            line.points.extend(shown.plan_m.iter().map(vector));
            self.msg.markers.push(line);
        }
        self.markers.publish(&self.msg, now_unix_ns)?;
        self.text.data = belief_json(shown);
        self.belief.publish(&self.text, now_unix_ns)
    }
}

/// The belief as one JSON object: `{"t_s": …, "alpha": …, "map": "open(oven)" | null, "goals":
/// [{"goal": "open(oven)", "weight": 0.82}, …], "outside": …}`.
pub fn belief_json(shown: &Shown<'_>) -> String {
    let mut s = String::with_capacity(64 + 48 * shown.belief.len());
    let _ = write!(
        s,
        "{{\"t_s\": {:.3}, \"alpha\": {:.3}, \"map\": ",
        shown.t_s, shown.alpha
    );
    match shown.map.and_then(|k| shown.belief.goals().get(k)) {
        Some(g) => {
            let _ = write!(s, "\"{g}\"");
        }
        None => s.push_str("null"),
    }
    s.push_str(", \"goals\": [");
    for (k, (g, w)) in shown.belief.iter().enumerate() {
        let _ = write!(
            s,
            "{}{{\"goal\": \"{g}\", \"weight\": {w:.4}}}",
            if k == 0 { "" } else { ", " }
        );
    }
    let _ = write!(s, "], \"outside\": {:.4}}}", shown.belief.outside());
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_belief_reads_as_json() {
        let belief = Belief::uniform([
            "open(oven)".parse().unwrap(),
            "pick(bread)".parse().unwrap(),
        ])
        .unwrap();
        let perceived = PerceivedState::default();
        let json = belief_json(&Shown {
            t_s: 1.5,
            belief: &belief,
            map: Some(0),
            plan_m: &[],
            perceived: &perceived,
            alpha: 0.1,
        });
        assert!(
            json.starts_with("{\"t_s\": 1.500, \"alpha\": 0.100, \"map\": \"open(oven)\""),
            "{json}"
        );
        assert!(
            json.contains("{\"goal\": \"pick(bread)\", \"weight\": 0.5000}"),
            "{json}"
        );
        assert_eq!(json.matches('{').count(), json.matches('}').count());
    }
}
