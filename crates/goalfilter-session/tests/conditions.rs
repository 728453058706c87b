//! The conditions are configurations of the same session: each changes what its name says and
//! nothing else, and the static-set ablation asks for one goal set only.

use std::time::Duration;

use goalfilter_core::transition::Stopping;
use goalfilter_session::{
    Condition, OperatorConfig, SessionConfig, SimulatedOperator, virtual_session,
};
use goalfilter_sim::{builtin_scenario, builtin_scene};
use goalfilter_skills::{SkillLibrary, load_starter_skills};

#[test]
fn each_ablation_changes_one_thing() {
    let kitchen = builtin_scene("kitchen").unwrap();
    let ours = Condition::Ours.configure(SessionConfig::default(), &kitchen);
    assert_eq!(ours, SessionConfig::default());
    let fixed = Condition::OursFixedN.configure(SessionConfig::default(), &kitchen);
    assert_eq!(
        fixed.core.coverage.stopping,
        Stopping::Fixed { samples: 20 }
    );
    assert_eq!(
        SessionConfig {
            core: goalfilter_core::Config {
                coverage: ours.core.coverage.clone(),
                ..fixed.core.clone()
            },
            ..fixed.clone()
        },
        ours
    );
    let no_cap = Condition::OursNoCap.configure(SessionConfig::default(), &kitchen);
    assert_eq!(no_cap.core.observation.weight_cap, 1.0);
    let no_correction = Condition::OursNoCorrection.configure(SessionConfig::default(), &kitchen);
    assert!(!no_correction.learn && no_correction.transitions);
    let static_set = Condition::OursStaticSet.configure(SessionConfig::default(), &kitchen);
    assert!(!static_set.repropose && static_set.transitions && static_set.learn);
    for c in Condition::ALL {
        assert_eq!(Condition::from_name(c.name()), Some(c));
    }
}

#[test]
fn the_static_set_is_proposed_once() {
    let run = |condition| {
        let mut library = SkillLibrary::in_memory().unwrap();
        load_starter_skills(&mut library, 0).unwrap();
        let mut session = virtual_session(
            builtin_scene("kitchen").unwrap(),
            condition,
            SessionConfig::default(),
            library,
            Duration::from_secs(2),
        )
        .unwrap();
        let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
        let mut operator = SimulatedOperator::new(goals, OperatorConfig::default());
        goalfilter_session::run_virtual(
            &mut session,
            &mut operator,
            Duration::from_millis(10),
            Duration::from_secs(30),
        )
        .unwrap()
    };
    let once = run(Condition::OursStaticSet);
    assert_eq!(once.transitions, 1, "{once:?}");
    let ours = run(Condition::Ours);
    assert!(ours.transitions > 3, "{ours:?}");
}
