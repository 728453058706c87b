//! The simulated operator's styles: one axis at a time (a joystick with mode switching) and
//! pauses. Pausing, it still gets the kitchen's first task done, more slowly; one axis at a
//! time it gets the first goals done but not yet the whole task (the door's arc, driven one
//! axis at a time, is slow enough that it gives a goal up: open in issue 7).

use std::time::Duration;

use goalfilter_core::HumanInput;
use goalfilter_session::{
    Condition, DeviceView, InputDevice, OperatorConfig, SessionConfig, SimulatedOperator, Summary,
    virtual_session,
};
use goalfilter_sim::{builtin_scenario, builtin_scene};
use goalfilter_skills::SkillLibrary;

/// Wraps the operator to keep every input it gives.
struct Watched(SimulatedOperator, Vec<HumanInput>);

impl InputDevice for Watched {
    fn name(&self) -> &'static str {
        "watched"
    }

    fn poll(&mut self, view: &DeviceView<'_>) -> Option<HumanInput> {
        let input = self.0.poll(view);
        self.1.extend(input);
        input
    }

    fn finished(&self) -> bool {
        self.0.finished()
    }

    fn succeeded(&self) -> Option<bool> {
        Some(self.0.succeeded())
    }

    fn goals_done(&self) -> Option<usize> {
        Some(self.0.done.len())
    }
}

fn teleop(cfg: OperatorConfig) -> (Summary, Vec<HumanInput>) {
    let mut session = virtual_session(
        builtin_scene("kitchen").unwrap(),
        Condition::Teleop,
        SessionConfig::default(),
        SkillLibrary::in_memory().unwrap(),
        Duration::from_secs(2),
    )
    .unwrap();
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let mut device = Watched(SimulatedOperator::new(goals, cfg), Vec::new());
    let summary = goalfilter_session::run_virtual(
        &mut session,
        &mut device,
        Duration::from_millis(10),
        Duration::from_mins(2),
    )
    .unwrap();
    (summary, device.1)
}

#[test]
fn one_axis_at_a_time_moves_one_axis_at_a_time_and_gets_goals_done() {
    let (free, _) = teleop(OperatorConfig::default());
    let (one, inputs) = teleop(OperatorConfig {
        one_axis: true,
        ..OperatorConfig::default()
    });
    assert!(free.success, "{free:?}");
    assert!(one.goals_completed >= 2, "{one:?}");
    for i in &inputs {
        let t = i.twist;
        let moving = t
            .linear_m_per_s
            .iter()
            .chain(t.angular_rad_per_s.iter())
            .filter(|v| **v != 0.0)
            .count();
        assert!(moving <= 1, "{t:?}");
    }
    assert!(one.total_time_s > free.total_time_s, "{one:?}\n{free:?}");
}

#[test]
fn pauses_add_time_without_input() {
    let (calm, _) = teleop(OperatorConfig::default());
    let (pausing, _) = teleop(OperatorConfig {
        pause_rate_per_s: 0.3,
        ..OperatorConfig::default()
    });
    assert!(pausing.success, "{pausing:?}");
    let idle = |s: &Summary| s.total_time_s - s.control_time_s;
    assert!(idle(&pausing) > idle(&calm) + 2.0, "{pausing:?}\n{calm:?}");
}
