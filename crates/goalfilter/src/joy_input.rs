//! `sensor_msgs/msg/Joy` from ROS 2 as an input device (`demo --user ros2-joy`): the `joy`
//! node's messages, mapped as the gamepad is mapped (the left stick moves the hand in x and y,
//! the right stick in z and turns it about z, the triggers roll it, A toggles the gripper,
//! Start ends the session). Axis and button indices are `joy_node`'s for an Xbox-layout pad
//! by default, and the config file's `[ros2.joy]` changes them ([`JoyMapping`]). ROS's axes
//! point left and up; ours right and up, so x axes are negated. Triggers read 1 released and
//! −1 pressed. A joystick silent for [`SILENT_AFTER`] gives no input (the safety layer then
//! fades the arm to a stop).

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use goalfilter_core::{DeviceView, HumanInput, InputDevice};
use goalfilter_ros2::msgs::Joy;
use goalfilter_ros2::node::{Node, NodeConfig, Subscription, Transport};

use crate::gamepad::{PadButton, PadEvent, PadState, StickAxis};

/// No `Joy` for this long: no input. (`joy_node` repeats its last message at 20 Hz.)
pub(crate) const SILENT_AFTER: Duration = Duration::from_millis(500);

/// Which `Joy` axis or button is which (the config file's `[ros2.joy]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct JoyMapping {
    /// Left stick, horizontal (ROS: +1 left). Default 0.
    pub left_x: usize,
    /// Left stick, vertical (+1 up). Default 1.
    pub left_y: usize,
    /// Left trigger (1 released, −1 pressed). Default 2.
    pub left_trigger: usize,
    /// Right stick, horizontal. Default 3.
    pub right_x: usize,
    /// Right stick, vertical. Default 4.
    pub right_y: usize,
    /// Right trigger. Default 5.
    pub right_trigger: usize,
    /// The gripper's button (A). Default 0.
    pub gripper: usize,
    /// The button that ends the session (Start). Default 7.
    pub quit: usize,
}

impl Default for JoyMapping {
    fn default() -> Self {
        Self {
            left_x: 0,
            left_y: 1,
            left_trigger: 2,
            right_x: 3,
            right_y: 4,
            right_trigger: 5,
            gripper: 0,
            quit: 7,
        }
    }
}

impl JoyMapping {
    /// The pad events `joy` means after `before` (buttons act on being pressed).
    pub(crate) fn events(&self, joy: &Joy, before: Option<&Joy>) -> Vec<PadEvent> {
        let axis = |i: usize| joy.axes.get(i).copied().unwrap_or(0.0);
        let trigger = |i: usize| match joy.axes.get(i) {
            Some(v) => (1.0 - v) / 2.0,
            None => 0.0,
        };
        let pressed = |i: usize| {
            joy.buttons.get(i).is_some_and(|b| *b != 0)
                && before.is_none_or(|b| b.buttons.get(i).is_none_or(|b| *b == 0))
        };
        let mut out = vec![
            PadEvent::Axis(StickAxis::LeftX, -axis(self.left_x)),
            PadEvent::Axis(StickAxis::LeftY, axis(self.left_y)),
            PadEvent::Axis(StickAxis::RightX, -axis(self.right_x)),
            PadEvent::Axis(StickAxis::RightY, axis(self.right_y)),
            PadEvent::Trigger(false, trigger(self.left_trigger)),
            PadEvent::Trigger(true, trigger(self.right_trigger)),
        ];
        if pressed(self.gripper) {
            out.push(PadEvent::Button(PadButton::South, true));
        }
        if pressed(self.quit) {
            out.push(PadEvent::Button(PadButton::Start, true));
        }
        out
    }
}

/// The device: its own node, subscribed to the joystick's topic.
pub(crate) struct RosJoy {
    joy: Subscription<Joy>,
    mapping: JoyMapping,
    state: PadState,
    last: Option<(Joy, Instant)>,
    _node: Node,
}

/// Subscribes to `topic` over `transport`.
pub(crate) fn open(
    transport: Transport,
    domain: u32,
    topic: &str,
    mapping: JoyMapping,
) -> Result<RosJoy> {
    let mut node = Node::open(NodeConfig {
        name: "goalfilter_joy".into(),
        namespace: "/".into(),
        domain,
        transport,
    })
    .context("opening the joystick's ROS 2 node")?;
    let joy = node
        .subscription(topic, 10)
        .with_context(|| format!("subscribing to {topic}"))?;
    Ok(RosJoy {
        joy,
        mapping,
        state: PadState::default(),
        last: None,
        _node: node,
    })
}

impl<W: ?Sized> InputDevice<W> for RosJoy {
    fn name(&self) -> &'static str {
        "ros2-joy"
    }

    fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput> {
        while let Some(joy) = self.joy.take() {
            for e in self
                .mapping
                .events(&joy, self.last.as_ref().map(|(j, _)| j))
            {
                self.state.on_event(e);
            }
            self.last = Some((joy, Instant::now()));
        }
        match &self.last {
            Some((_, at)) if at.elapsed() <= SILENT_AFTER => self.state.input(view.now),
            _ => None,
        }
    }

    fn finished(&self) -> bool {
        self.state.quit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use goalfilter_core::Gripper;

    fn joy(axes: [f32; 6], buttons: [i32; 8]) -> Joy {
        Joy {
            axes: axes.to_vec(),
            buttons: buttons.to_vec(),
            ..Joy::default()
        }
    }

    #[test]
    fn the_left_stick_pushed_up_and_left_moves_the_hand_forward_and_left() {
        let m = JoyMapping::default();
        let mut pad = PadState::default();
        // Up and to the left; triggers released (1.0).
        for e in m.events(&joy([0.7, 0.7, 1.0, 0.0, 0.0, 1.0], [0; 8]), None) {
            pad.on_event(e);
        }
        let input = pad.input(Duration::ZERO).unwrap();
        let v = input.twist.linear_m_per_s;
        assert!(v.x > 0.05 && v.y > 0.05 && v.z.abs() < 1e-12, "{v:?}");
        assert!(
            input.twist.angular_rad_per_s.norm() < 1e-12,
            "released triggers do not roll"
        );
        assert_eq!(input.gripper, Gripper::Open);
        // A toggles the gripper once per press, not while held.
        let held = joy([0.0; 6], [1, 0, 0, 0, 0, 0, 0, 0]);
        for e in m.events(&held, None) {
            pad.on_event(e);
        }
        for e in m.events(&held, Some(&held)) {
            pad.on_event(e);
        }
        assert_eq!(pad.input(Duration::ZERO).unwrap().gripper, Gripper::Closed);
        // Short messages (a pad with fewer axes) read as centred, never panic.
        for e in m.events(&Joy::default(), None) {
            pad.on_event(e);
        }
        assert!(
            pad.input(Duration::ZERO)
                .unwrap()
                .twist
                .linear_m_per_s
                .norm()
                < 1e-12
        );
    }
}
