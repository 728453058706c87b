//! A task given to a person at a robot goalfilter does not simulate (a ROS 2 arm, say), judged
//! on what the workcell perceives: [`JudgedTask`] wraps the person's device and works through
//! the task's goals in order, each done once it holds on the perceived state, by the rules and
//! thresholds the session's own judge uses (`goalfilter_core::judge`). The run then ends when the
//! task is done and reports success, as it does for a simulated participant.
//!
//! Goals count in order because a task's later goals can hold before the earlier ones are done
//! (`close(oven)` holds before anyone opened the oven). The judge here is its own, outside the
//! session, as every [`GroundTruth`] answer is: the system under test learns nothing from it.

use std::time::Duration;

use goalfilter_core::judge::{GoalJudge, Truth};
use goalfilter_core::{DeviceView, Goal, GroundTruth, HumanInput, InputDevice, PerceivedState};

use crate::Workcell;

/// A person's device and the task they were given, judged on perceived state.
#[derive(Debug)]
pub struct JudgedTask<D> {
    device: D,
    goals: Vec<Goal>,
    done: usize,
    /// Made at the first poll, with the workcell's thresholds.
    judge: Option<GoalJudge>,
    perceived: PerceivedState,
    last_poll: Option<Duration>,
}

impl<D> JudgedTask<D> {
    /// `device`'s person, asked to get `goals` done in this order.
    pub fn new(device: D, goals: Vec<Goal>) -> Self {
        Self {
            device,
            goals,
            done: 0,
            judge: None,
            perceived: PerceivedState::default(),
            last_poll: None,
        }
    }

    /// The task's goals.
    pub fn goals(&self) -> &[Goal] {
        &self.goals
    }

    /// The device.
    pub fn device(&self) -> &D {
        &self.device
    }

    /// True when every goal is done.
    pub fn task_done(&self) -> bool {
        self.done == self.goals.len()
    }
}

impl<W: Workcell, D: InputDevice<W>> InputDevice<W> for JudgedTask<D> {
    fn name(&self) -> &'static str {
        self.device.name()
    }

    /// Judges the task on the workcell as it is now, then reads the device.
    fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput> {
        view.world.perceive(view.now, &mut self.perceived);
        let dt = self
            .last_poll
            .map_or(Duration::ZERO, |t| view.now.saturating_sub(t));
        self.last_poll = Some(view.now);
        let judge = self
            .judge
            .get_or_insert_with(|| GoalJudge::new(view.world.judge_config()));
        judge.observe(&self.perceived, dt);
        while let Some(goal) = self.goals.get(self.done)
            && judge.evaluate(&self.perceived, goal) == Truth::Holds
        {
            self.done += 1;
        }
        self.device.poll(view)
    }

    /// When the task is done, or the person says they are.
    fn finished(&self) -> bool {
        self.task_done() || self.device.finished()
    }
}

/// What the judge saw; the person's goal at each moment is not known (they may take the task's
/// goals in another order than the one it is judged in).
impl<D> GroundTruth for JudgedTask<D> {
    fn succeeded(&self) -> Option<bool> {
        Some(self.task_done())
    }

    fn goals_done(&self) -> Option<usize> {
        Some(self.done)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FakeWorkcell;
    use goalfilter_core::ScriptedInputs;

    fn view(world: &FakeWorkcell, now: Duration) -> DeviceView<'_, FakeWorkcell> {
        DeviceView {
            now,
            world,
            arm_twist: goalfilter_core::Twist::ZERO,
            offer: None,
        }
    }

    #[test]
    fn goals_count_in_order_and_the_task_ends_the_run_when_done() {
        let scene = goalfilter_sim::builtin_scene("kitchen").unwrap();
        let mut world = FakeWorkcell::new(scene);
        let goals: Vec<Goal> = ["open(oven)", "close(oven)"]
            .iter()
            .map(|g| g.parse().unwrap())
            .collect();
        // One sample far ahead: the person is still at it throughout.
        let later = HumanInput {
            t: Duration::from_secs(1000),
            twist: goalfilter_core::Twist::ZERO,
            gripper: goalfilter_core::Gripper::Open,
        };
        let mut task = JudgedTask::new(ScriptedInputs::new([later]), goals);
        // The oven starts closed: close(oven) holds, but it is the second goal.
        task.poll(&view(&world, Duration::ZERO));
        assert_eq!(GroundTruth::goals_done(&task), Some(0));
        assert!(!InputDevice::<FakeWorkcell>::finished(&task));
        let oven = world
            .scene
            .objects
            .iter()
            .position(|o| o.id.as_str() == "oven")
            .unwrap();
        let joint = world.scene.objects[oven].joint.as_mut().unwrap();
        joint.initial = joint.upper;
        task.poll(&view(&world, Duration::from_millis(10)));
        assert_eq!(GroundTruth::goals_done(&task), Some(1));
        assert_eq!(GroundTruth::succeeded(&task), Some(false));
        let joint = world.scene.objects[oven].joint.as_mut().unwrap();
        joint.initial = joint.lower;
        task.poll(&view(&world, Duration::from_millis(20)));
        assert_eq!(GroundTruth::goals_done(&task), Some(2));
        assert_eq!(GroundTruth::succeeded(&task), Some(true));
        assert!(InputDevice::<FakeWorkcell>::finished(&task));
    }
}
