//! The `InputDevice` seam: where the human's timestamped input comes from. Backends: the
//! simulated operator (the simulator's), keyboard, gamepad and UDP datagrams (in the binary),
//! replay of a log. The fake, [`ScriptedInputs`], hands out a fixed list of samples by time. What the study
//! knows of the person (their goal, whether they got it done) is a trait of its own,
//! [`GroundTruth`], which only simulated participants and replayed logs answer.

use std::collections::VecDeque;
use std::time::Duration;

use crate::{Goal, HumanInput, Twist};

/// What a device may look at: what the person sees. `W` is the world the arm acts in, as the
/// run holds it (the simulator, or a robot's workcell): a person looks at the real scene, a
/// simulated one at the simulator; a joystick reads none of it.
#[derive(Debug)]
pub struct DeviceView<'a, W: ?Sized> {
    /// The session's time.
    pub now: Duration,
    /// The world the arm acts in.
    pub world: &'a W,
    /// What the arm did last step (the command after blending and safety).
    pub arm_twist: Twist,
    /// What the session said at its last step it would carry on toward alone if let go
    /// (the session's `StepReport::offer`; `None` when it says nothing).
    pub offer: Option<&'a Goal>,
}

impl<W: ?Sized> Clone for DeviceView<'_, W> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<W: ?Sized> Copy for DeviceView<'_, W> {}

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

/// A source of human input, looking at a world of type `W` (most devices look at none and
/// implement this for every `W`).
pub trait InputDevice<W: ?Sized> {
    /// A short name for logs.
    fn name(&self) -> &'static str;

    /// The input sampled now, or `None` when no new sample arrived (the safety layer decides
    /// what stale input means). Never blocks.
    fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput>;

    /// True when the person is done: a simulated operator has worked through its tasks, a
    /// keyboard user pressed quit.
    fn finished(&self) -> bool {
        false
    }
}

/// What the study knows of the person at a device and the system under test must not: whether
/// they got their tasks done, the goal they pursue and what they were doing. Only a simulated
/// participant, a replayed log or a judge of the person's task outside the session (the session
/// crate's `JudgedTask`) knows it; the session crate's `run` reads it for the measures, outside
/// the session. Every answer defaults to "not known".
pub trait GroundTruth {
    /// Whether the person got everything done; `None` when that is not known.
    fn succeeded(&self) -> Option<bool> {
        None
    }

    /// How many of their goals the person got done so far.
    fn goals_done(&self) -> Option<usize> {
        None
    }

    /// The goal the person is working on.
    fn true_goal(&self) -> Option<&Goal> {
        None
    }

    /// What the person was doing at the last sample.
    fn control_phase(&self) -> Option<ControlPhase> {
        None
    }
}

/// A person at a device, with what the study knows of them: what the session crate's `run`
/// drives.
pub trait Participant<W: ?Sized>: InputDevice<W> + GroundTruth {}

impl<W: ?Sized, T: InputDevice<W> + GroundTruth + ?Sized> Participant<W> for T {}

/// A device whose person the study knows nothing of (a keyboard, a gamepad, a program on the
/// network): every [`GroundTruth`] answer is "not known".
#[derive(Debug, Clone, Default)]
pub struct Unknown<D>(pub D);

impl<W: ?Sized, D: InputDevice<W>> InputDevice<W> for Unknown<D> {
    fn name(&self) -> &'static str {
        self.0.name()
    }

    fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput> {
        self.0.poll(view)
    }

    fn finished(&self) -> bool {
        self.0.finished()
    }
}

impl<D> GroundTruth for Unknown<D> {}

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

impl<W: ?Sized> InputDevice<W> for ScriptedInputs {
    fn name(&self) -> &'static str {
        "scripted"
    }

    fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput> {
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

/// Scripted samples come from no one the study knows.
impl GroundTruth for ScriptedInputs {}
