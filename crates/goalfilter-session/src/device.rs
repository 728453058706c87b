//! The `InputDevice` seam: where the human's timestamped input comes from. Backends: the
//! simulated operator (here), keyboard, gamepad and UDP datagrams (in the binary), replay of a
//! log. The fake, [`ScriptedInputs`], hands out a fixed list of samples by time.

use std::collections::VecDeque;
use std::time::Duration;

use goalfilter_core::{Goal, HumanInput, Twist};
use goalfilter_sim::World;

/// What a device may look at: what the person sees.
#[derive(Debug, Clone, Copy)]
pub struct DeviceView<'a> {
    /// The session's time.
    pub now: Duration,
    /// The world (a person looks at the real scene; a simulated one at the simulator).
    pub world: &'a World,
    /// What the arm did last step (the command after blending and safety).
    pub arm_twist: Twist,
    /// What the session said at its last step it would carry on toward alone if let go
    /// ([`crate::StepReport::offer`]; `None` when it says nothing).
    pub offer: Option<&'a Goal>,
}

/// What the person was doing while they drove, as a simulated participant knows it: where the
/// control time goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlPhase {
    /// On the way to a place, farther than the fine radius from it.
    Travel,
    /// Near the place it heads for: the slow, precise end of a movement.
    Fine,
    /// Moving a door or drawer by its handle.
    Articulated,
    /// Taking over after it saw the arm go astray, until the arm moves its way again.
    Correction,
}

/// Control time split by [`ControlPhase`], seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct ControlByPhase {
    /// Travelling.
    pub travel_s: f64,
    /// Fine alignment near a place.
    pub fine_s: f64,
    /// Moving a joint by its handle.
    pub articulated_s: f64,
    /// Correcting the arm after a wrong pull.
    pub correction_s: f64,
}

impl ControlByPhase {
    /// Adds `dt_s` to `phase`.
    pub fn add(&mut self, phase: ControlPhase, dt_s: f64) {
        *match phase {
            ControlPhase::Travel => &mut self.travel_s,
            ControlPhase::Fine => &mut self.fine_s,
            ControlPhase::Articulated => &mut self.articulated_s,
            ControlPhase::Correction => &mut self.correction_s,
        } += dt_s;
    }
}

/// A source of human input.
pub trait InputDevice {
    /// A short name for logs.
    fn name(&self) -> &'static str;

    /// The input sampled now, or `None` when no new sample arrived (the safety layer decides
    /// what stale input means). Never blocks.
    fn poll(&mut self, view: &DeviceView<'_>) -> Option<HumanInput>;

    /// True when the person is done: a simulated operator has worked through its tasks, a
    /// keyboard user pressed quit.
    fn finished(&self) -> bool {
        false
    }

    /// Whether the person got everything done, when the device can tell (a simulated operator
    /// knows its tasks); `None` otherwise.
    fn succeeded(&self) -> Option<bool> {
        None
    }

    /// How many of its goals the person got done so far, when the device can tell.
    fn goals_done(&self) -> Option<usize> {
        None
    }

    /// The goal the person is working on, when the device knows it (simulated operators only;
    /// the session never sees it — only the metrics do).
    fn true_goal(&self) -> Option<&Goal> {
        None
    }

    /// What the person was doing at the last sample, when the device knows it (simulated
    /// operators only; for the measures, never for the session).
    fn control_phase(&self) -> Option<ControlPhase> {
        None
    }
}

/// The fake: samples released when the session's time reaches them.
#[derive(Debug, Clone, Default)]
pub struct ScriptedInputs {
    samples: VecDeque<HumanInput>,
}

impl ScriptedInputs {
    /// Samples in time order.
    pub fn new(samples: impl IntoIterator<Item = HumanInput>) -> Self {
        Self {
            samples: samples.into_iter().collect(),
        }
    }
}

impl InputDevice for ScriptedInputs {
    fn name(&self) -> &'static str {
        "scripted"
    }

    fn poll(&mut self, view: &DeviceView<'_>) -> Option<HumanInput> {
        let mut latest = None;
        while self.samples.front().is_some_and(|s| s.t <= view.now) {
            latest = self.samples.pop_front();
        }
        latest
    }

    fn finished(&self) -> bool {
        self.samples.is_empty()
    }
}
