//! The session counts a goal right in any wording the same states complete: stacking onto a rigid
//! object that is no container is placing onto it; into a bowl is not onto it.

use std::time::Duration;

use goalfilter_core::Goal;
use goalfilter_session::{Condition, SessionConfig, virtual_session};
use goalfilter_sim::builtin_scene;
use goalfilter_skills::{SkillLibrary, load_starter_skills};

#[test]
fn stacking_onto_a_block_is_placing_onto_it_and_into_a_bowl_is_not() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let session = virtual_session(
        builtin_scene("storage").unwrap(),
        Condition::Ours,
        SessionConfig::default(),
        library,
        Duration::from_millis(100),
    )
    .unwrap();
    let g = |text: &str| text.parse::<Goal>().unwrap();
    assert!(session.predicts(
        &g("stack(block_red, block_blue)"),
        &g("place(block_red, block_blue)")
    ));
    assert!(session.predicts(
        &g("place(block_red, block_blue)"),
        &g("stack(block_red, block_blue)")
    ));
    assert!(!session.predicts(&g("stack(block_red, bowl)"), &g("place(block_red, bowl)")));
    assert!(!session.predicts(
        &g("stack(block_red, block_blue)"),
        &g("place(block_blue, block_red)")
    ));
    // Before any goal set there is no weight to give.
    assert_eq!(session.weight_of(&g("stack(block_red, block_blue)")), None);
}
