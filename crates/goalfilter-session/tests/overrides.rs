//! A person working against the help toward a goal the belief is sure of corrects that goal's
//! plan; it does not reject the goal. (In the default study most such overrides were of the
//! participant's own goal, whose plan led elsewhere for a moment.)

use std::time::Duration;

use goalfilter_core::{Goal, Gripper, HumanInput, Twist};
use goalfilter_session::{Condition, SessionConfig, virtual_session};
use goalfilter_sim::builtin_scene;
use goalfilter_skills::{SkillLibrary, load_starter_skills};
use nalgebra::Vector3;

#[test]
fn driving_against_a_confident_goal_corrects_its_plan_and_leaves_it_unrejected() {
    let scene = builtin_scene("kitchen").unwrap();
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let mut session = virtual_session(
        scene,
        Condition::Oracle,
        SessionConfig::default(),
        library,
        Duration::from_millis(100),
    )
    .unwrap();
    let goal: Goal = "open(oven)".parse().unwrap();
    let oven = session
        .world()
        .scene()
        .object(&goal.object)
        .unwrap()
        .world_from_object
        .position_m;
    let hand = session.world().world_from_ee().position_m;
    // Straight away from the oven, at a walking pace for an arm.
    let away: Vector3<f64> = (hand - oven).normalize() * 0.1;
    let dt = Duration::from_millis(10);
    let mut corrected_at = None;
    for k in 0..150u32 {
        let now = dt * k;
        session.tell(Some(&goal), now);
        let input = HumanInput {
            t: now,
            twist: Twist {
                linear_m_per_s: away,
                ..Twist::ZERO
            },
            gripper: Gripper::Open,
        };
        session.step(now, Some(input)).unwrap();
        if corrected_at.is_none() && session.stats.corrections > 0 {
            corrected_at = Some(now);
        }
    }
    let at = corrected_at.expect("a second and a half against the oven corrected nothing");
    assert!(
        at <= Duration::from_millis(1200),
        "corrected only at {at:?}"
    );
    assert_eq!(session.stats.corrections, 1, "one correction per episode");
    assert_eq!(session.stats.rejected, 0);
    let events: Vec<_> = session.history().events().collect();
    assert!(
        !(events.iter()).any(|e| matches!(e, goalfilter_core::HistoryEvent::Rejected { .. })),
        "{events:?}"
    );
}
