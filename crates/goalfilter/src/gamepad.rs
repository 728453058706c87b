//! A gamepad as an input device. The mapping is pure and always built (and unit-tested on
//! synthetic events); reading a real pad with `gilrs` is behind the `gamepad` cargo feature,
//! because gilrs needs libudev's headers on Linux (`.ci/run` installs them and builds it).
//!
//! Mapping (a standard pad as gilrs names it): the left stick moves the hand in x (up) and y
//! (left); the right stick's vertical moves it in z and its horizontal turns it about z; the
//! triggers roll it (right minus left); South (A, ✕) toggles the gripper; Start ends the
//! session. Each stick has a radial dead-zone, rescaled so that the output rises from zero at
//! the dead-zone's edge. A pad that is unplugged gives no input (the safety layer then stops the
//! arm); plugged back in, it carries on.

// Without the feature only the tests use the mapping; it stays built so that they run anyway.
#![cfg_attr(not(feature = "gamepad"), allow(dead_code))]

use std::time::Duration;

use goalfilter_core::{Gripper, HumanInput, Twist};
use nalgebra::Vector3;

/// Top linear speed, at full deflection.
pub(crate) const PAD_SPEED_M_PER_S: f64 = 0.15;
/// Top angular speed, at full deflection.
pub(crate) const PAD_TURN_RAD_PER_S: f64 = 0.5;
/// Sticks within this radius of the centre count as centred.
pub(crate) const DEAD_ZONE: f64 = 0.15;

/// A stick axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum StickAxis {
    LeftX,
    LeftY,
    RightX,
    RightY,
}

/// A button that does something.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PadButton {
    /// Toggles the gripper.
    South,
    /// Ends the session.
    Start,
}

/// What a pad reports, already in our terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PadEvent {
    /// A stick axis moved to a value in [−1, 1] (up and right positive).
    Axis(StickAxis, f32),
    /// The left (`false`) or right (`true`) trigger moved to a value in [0, 1].
    Trigger(bool, f32),
    /// A button went down (`true`) or up.
    Button(PadButton, bool),
    /// A pad was plugged in.
    Connected,
    /// The pad was unplugged.
    Disconnected,
}

/// A stick's two axes after the radial dead-zone, rescaled to reach 1 at full deflection.
pub(crate) fn dead_zone(x: f64, y: f64) -> (f64, f64) {
    let r = x.hypot(y);
    if !r.is_finite() || r <= DEAD_ZONE {
        return (0.0, 0.0);
    }
    let scaled = ((r - DEAD_ZONE) / (1.0 - DEAD_ZONE)).min(1.0);
    (x / r * scaled, y / r * scaled)
}

/// The pad's state, from its events.
#[derive(Debug, Clone, Default)]
pub(crate) struct PadState {
    /// Left x, left y, right x, right y.
    sticks: [f64; 4],
    /// Left and right trigger.
    triggers: [f64; 2],
    gripper: Gripper,
    connected: bool,
    quit: bool,
}

impl PadState {
    /// One event.
    pub(crate) fn on_event(&mut self, event: PadEvent) {
        let clamp = |v: f32| f64::from(v).clamp(-1.0, 1.0);
        match event {
            PadEvent::Axis(axis, v) => {
                self.connected = true;
                let i = match axis {
                    StickAxis::LeftX => 0,
                    StickAxis::LeftY => 1,
                    StickAxis::RightX => 2,
                    StickAxis::RightY => 3,
                };
                self.sticks[i] = if v.is_finite() { clamp(v) } else { 0.0 };
            }
            PadEvent::Trigger(right, v) => {
                self.connected = true;
                self.triggers[usize::from(right)] = if v.is_finite() {
                    clamp(v).max(0.0)
                } else {
                    0.0
                };
            }
            PadEvent::Button(PadButton::South, true) => {
                self.connected = true;
                self.gripper = match self.gripper {
                    Gripper::Open => Gripper::Closed,
                    Gripper::Closed => Gripper::Open,
                };
            }
            PadEvent::Button(PadButton::Start, true) => self.quit = true,
            PadEvent::Button(_, false) => {}
            PadEvent::Connected => self.connected = true,
            PadEvent::Disconnected => {
                // Nothing held over to when it comes back.
                self.sticks = [0.0; 4];
                self.triggers = [0.0; 2];
                self.connected = false;
            }
        }
    }

    /// The human's input at `now`, or nothing while no pad is connected.
    pub(crate) fn input(&self, now: Duration) -> Option<HumanInput> {
        if !self.connected {
            return None;
        }
        let (lx, ly) = dead_zone(self.sticks[0], self.sticks[1]);
        let (rx, ry) = dead_zone(self.sticks[2], self.sticks[3]);
        let roll = self.triggers[1] - self.triggers[0];
        Some(HumanInput {
            t: now,
            twist: Twist {
                // Stick up is +x (away from the operator), stick left is +y.
                linear_m_per_s: Vector3::new(ly, -lx, ry) * PAD_SPEED_M_PER_S,
                angular_rad_per_s: Vector3::new(roll, 0.0, -rx) * PAD_TURN_RAD_PER_S,
            },
            gripper: self.gripper,
        })
    }

    /// Start was pressed.
    pub(crate) fn quit(&self) -> bool {
        self.quit
    }
}

#[cfg(feature = "gamepad")]
pub(crate) use real::open;

/// The real pad, read by gilrs on a thread of its own.
#[cfg(feature = "gamepad")]
mod real {
    use std::sync::mpsc::{Receiver, TryRecvError, TrySendError, sync_channel};
    use std::time::Duration;

    use anyhow::{Result, anyhow};
    use gilrs::{Axis, Button, EventType, Gilrs};
    use goalfilter_core::{DeviceView, HumanInput, InputDevice};

    use super::{PadButton, PadEvent, PadState, StickAxis};

    fn ours(event: EventType) -> Option<PadEvent> {
        Some(match event {
            EventType::AxisChanged(axis, v, _) => PadEvent::Axis(
                match axis {
                    Axis::LeftStickX => StickAxis::LeftX,
                    Axis::LeftStickY => StickAxis::LeftY,
                    Axis::RightStickX => StickAxis::RightX,
                    Axis::RightStickY => StickAxis::RightY,
                    _ => return None,
                },
                v,
            ),
            EventType::ButtonChanged(Button::LeftTrigger2, v, _) => PadEvent::Trigger(false, v),
            EventType::ButtonChanged(Button::RightTrigger2, v, _) => PadEvent::Trigger(true, v),
            EventType::ButtonPressed(Button::South, _) => PadEvent::Button(PadButton::South, true),
            EventType::ButtonPressed(Button::Start, _) => PadEvent::Button(PadButton::Start, true),
            EventType::Connected => PadEvent::Connected,
            EventType::Disconnected => PadEvent::Disconnected,
            _ => return None,
        })
    }

    /// The device: drains what the reader thread sends.
    pub(crate) struct Gamepad {
        events: Receiver<PadEvent>,
        state: PadState,
    }

    /// Starts the reader thread (gilrs lives there).
    pub(crate) fn open() -> Result<Gamepad> {
        let (tx, rx) = sync_channel::<PadEvent>(256);
        let (ready_tx, ready_rx) = sync_channel::<Result<bool, String>>(1);
        std::thread::Builder::new()
            .name("goalfilter-gamepad".to_owned())
            .spawn(move || {
                let mut gilrs = match Gilrs::new() {
                    Ok(g) => g,
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.to_string()));
                        return;
                    }
                };
                let any = gilrs.gamepads().next().is_some();
                let _ = ready_tx.send(Ok(any));
                if any {
                    let _ = tx.try_send(PadEvent::Connected);
                }
                loop {
                    while let Some(ev) = gilrs.next_event_blocking(Some(Duration::from_millis(50)))
                    {
                        if let Some(e) = ours(ev.event)
                            && let Err(TrySendError::Disconnected(_)) = tx.try_send(e)
                        {
                            return;
                        }
                    }
                }
            })?;
        let any = ready_rx
            .recv()
            .map_err(|_| anyhow!("the gamepad reader died at start"))?
            .map_err(|e| anyhow!("cannot read gamepads: {e}"))?;
        if !any {
            eprintln!("no gamepad yet: plug one in (the arm stays still until then)");
        }
        Ok(Gamepad {
            events: rx,
            state: PadState::default(),
        })
    }

    impl<W: ?Sized> InputDevice<W> for Gamepad {
        fn name(&self) -> &'static str {
            "gamepad"
        }

        fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput> {
            loop {
                match self.events.try_recv() {
                    Ok(e) => self.state.on_event(e),
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => {
                        self.state.on_event(PadEvent::Disconnected);
                        break;
                    }
                }
            }
            self.state.input(view.now)
        }

        fn finished(&self) -> bool {
            self.state.quit()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn twist(state: &PadState) -> Twist {
        state.input(Duration::ZERO).unwrap().twist
    }

    #[test]
    fn the_dead_zone_is_radial_and_rescaled() {
        assert_eq!(dead_zone(0.1, 0.1), (0.0, 0.0));
        assert_eq!(dead_zone(f64::NAN, 0.5), (0.0, 0.0));
        let (x, y) = dead_zone(1.0, 0.0);
        assert!((x - 1.0).abs() < 1e-12 && y == 0.0);
        // Just outside the edge: barely moving, in the stick's direction.
        let (x, y) = dead_zone(0.0, -0.2);
        assert!(x == 0.0 && y < 0.0 && y > -0.1, "{y}");
        // Corners of a square pad give no more than full speed.
        let (x, y) = dead_zone(1.0, 1.0);
        assert!((x.hypot(y) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sticks_and_triggers_map_to_the_twist() {
        let mut pad = PadState::default();
        pad.on_event(PadEvent::Connected);
        assert_eq!(twist(&pad), Twist::ZERO);
        pad.on_event(PadEvent::Axis(StickAxis::LeftY, 1.0));
        assert_eq!(
            twist(&pad).linear_m_per_s,
            Vector3::new(PAD_SPEED_M_PER_S, 0.0, 0.0)
        );
        pad.on_event(PadEvent::Axis(StickAxis::LeftY, 0.0));
        pad.on_event(PadEvent::Axis(StickAxis::LeftX, -1.0));
        assert_eq!(
            twist(&pad).linear_m_per_s,
            Vector3::new(0.0, PAD_SPEED_M_PER_S, 0.0)
        );
        // A resting stick that drifts a little is inside its dead-zone.
        pad.on_event(PadEvent::Axis(StickAxis::LeftX, 0.05));
        pad.on_event(PadEvent::Axis(StickAxis::RightX, 0.05));
        assert_eq!(twist(&pad), Twist::ZERO);
        pad.on_event(PadEvent::Axis(StickAxis::LeftX, 0.0));
        pad.on_event(PadEvent::Axis(StickAxis::RightX, 0.0));
        pad.on_event(PadEvent::Axis(StickAxis::RightY, -1.0));
        let t = twist(&pad);
        assert_eq!(t.linear_m_per_s, Vector3::new(0.0, 0.0, -PAD_SPEED_M_PER_S));
        assert_eq!(t.angular_rad_per_s, Vector3::zeros());
        pad.on_event(PadEvent::Axis(StickAxis::RightY, 0.0));
        pad.on_event(PadEvent::Axis(StickAxis::RightX, 1.0));
        let yaw = twist(&pad).angular_rad_per_s;
        assert_eq!(
            yaw,
            Vector3::new(0.0, 0.0, -PAD_TURN_RAD_PER_S),
            "stick right turns clockwise"
        );
        pad.on_event(PadEvent::Axis(StickAxis::RightX, 0.0));
        pad.on_event(PadEvent::Trigger(true, 1.0));
        pad.on_event(PadEvent::Trigger(false, 0.25));
        let t = twist(&pad);
        assert!((t.angular_rad_per_s.x - 0.75 * PAD_TURN_RAD_PER_S).abs() < 1e-12);
        // Out-of-range and NaN values are clamped or ignored.
        pad.on_event(PadEvent::Axis(StickAxis::LeftY, 7.0));
        pad.on_event(PadEvent::Trigger(true, f32::NAN));
        let t = twist(&pad);
        assert_eq!(t.linear_m_per_s.x, PAD_SPEED_M_PER_S);
        assert!(t.angular_rad_per_s.x < 0.0);
    }

    #[test]
    fn south_toggles_the_gripper_on_press_and_start_quits() {
        let mut pad = PadState::default();
        pad.on_event(PadEvent::Button(PadButton::South, true));
        pad.on_event(PadEvent::Button(PadButton::South, false));
        assert_eq!(pad.input(Duration::ZERO).unwrap().gripper, Gripper::Closed);
        pad.on_event(PadEvent::Button(PadButton::South, true));
        assert_eq!(pad.input(Duration::ZERO).unwrap().gripper, Gripper::Open);
        assert!(!pad.quit());
        pad.on_event(PadEvent::Button(PadButton::Start, true));
        assert!(pad.quit());
    }

    #[test]
    fn unplugged_gives_nothing_and_forgets_the_sticks() {
        let mut pad = PadState::default();
        assert_eq!(pad.input(Duration::ZERO), None, "no pad yet");
        pad.on_event(PadEvent::Axis(StickAxis::LeftY, 1.0));
        pad.on_event(PadEvent::Button(PadButton::South, true));
        pad.on_event(PadEvent::Disconnected);
        assert_eq!(pad.input(Duration::ZERO), None);
        pad.on_event(PadEvent::Connected);
        let back = pad.input(Duration::from_secs(1)).unwrap();
        assert_eq!(
            back.twist,
            Twist::ZERO,
            "the stick held when it was unplugged"
        );
        assert_eq!(back.gripper, Gripper::Closed, "the gripper stays as it was");
        assert_eq!(back.t, Duration::from_secs(1));
    }
}
