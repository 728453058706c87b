//! The session acts in any `Workcell`: on the fake one (the scene's objects standing still and
//! a point robot), it drives the robot as the human does, asks the transition model about the
//! scene as perceived, and judges goals there.

use std::time::Duration;

use goalfilter_core::{Gripper, HumanInput, Robot, Twist};
use goalfilter_llm::{BuiltinProposer, VirtualTransitions};
use goalfilter_session::{
    Condition, FakeWorkcell, InlineSkills, Session, SessionConfig, skill_work,
};
use goalfilter_sim::builtin_scene;
use goalfilter_skills::{SkillLibrary, load_starter_skills};

fn session(condition: Condition) -> Session<FakeWorkcell> {
    let scene = builtin_scene("kitchen").unwrap();
    let cfg = condition.configure(SessionConfig::default(), &scene);
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    Session::new(
        FakeWorkcell::new(scene),
        cfg,
        Box::new(VirtualTransitions::new(
            Box::new(BuiltinProposer::default()),
            Duration::from_secs(2),
        )),
        Box::new(InlineSkills::new(skill_work(library).unwrap())),
    )
    .unwrap()
}

/// Steps `session` from `from_s` for `seconds` at 100 Hz with the human pushing toward +x.
fn drive(session: &mut Session<FakeWorkcell>, from_s: u32, seconds: u32) {
    for k in from_s * 100..(from_s + seconds) * 100 {
        let t = Duration::from_millis(10) * k;
        let input = HumanInput {
            t,
            twist: Twist::linear(0.05, 0.0, 0.0),
            gripper: Gripper::Open,
        };
        session.step(t, Some(input)).unwrap();
    }
}

#[test]
fn on_the_fake_workcell_teleoperation_moves_the_robot_as_the_human_drives() {
    let mut session = session(Condition::Teleop);
    let start = session.workcell().state().world_from_ee.position_m;
    drive(&mut session, 0, 1);
    let moved = session.workcell().state().world_from_ee.position_m - start;
    // 5 cm/s for a second, less what the safety layer's acceleration limit takes at the start.
    assert!(moved.x > 0.045 && moved.x <= 0.0501, "{moved:?}");
    assert!(moved.y.abs() < 1e-12 && moved.z.abs() < 1e-12, "{moved:?}");
}

#[test]
fn on_the_fake_workcell_the_transition_model_proposes_goals_from_the_scene_as_perceived() {
    let mut session = session(Condition::Ours);
    drive(&mut session, 0, 3);
    let goals = session.controller().belief().goals();
    assert!(!goals.is_empty(), "no goal set after 3 s");
    assert!(
        goals.iter().any(|g| g.to_string() == "open(oven)"),
        "{goals:?}"
    );
    assert_eq!(
        session.stats.completed.len(),
        0,
        "nothing is done in a still scene"
    );
}

#[test]
fn a_robot_measured_too_long_ago_is_not_moved() {
    let mut session = session(Condition::Teleop);
    drive(&mut session, 0, 1);
    // Later than the safety layer's stale-state limit: the arm stops at the next step (the
    // one after, the session has read the late measurement).
    session.workcell_mut().late_by =
        session.cfg.safety.state_stop_after + Duration::from_millis(10);
    let before = session.workcell().state().world_from_ee.position_m;
    drive(&mut session, 1, 1);
    let moved = session.workcell().state().world_from_ee.position_m - before;
    assert!(
        moved.norm() <= 0.05 * 0.01 + 1e-12,
        "{moved:?}: more than one step's motion"
    );
    // Fresh again, it moves as driven.
    session.workcell_mut().late_by = Duration::ZERO;
    drive(&mut session, 2, 1);
    assert!(session.workcell().state().world_from_ee.position_m.x > before.x + 0.04);
}

#[test]
fn commands_a_robot_cannot_take_are_counted_with_the_first_reason_and_nothing_panics() {
    let mut session = session(Condition::Ours);
    session.workcell_mut().robot.link_down = true;
    drive(&mut session, 0, 1);
    session.halt();
    assert_eq!(
        session.stats.command_failures, 101,
        "100 steps and the halt"
    );
    let why = session.stats.first_command_failure.as_deref().unwrap_or("");
    assert!(why.contains("link is down"), "{why}");
}
