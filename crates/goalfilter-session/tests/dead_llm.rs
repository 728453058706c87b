//! The LLM proposer pointed at a port where nothing listens: every transition comes back empty,
//! the session gives no assistance (as teleop does), and the operator still finishes; nothing
//! panics.

use std::time::Duration;

use goalfilter_core::Goal;
use goalfilter_llm::{LlmConfig, LlmProposer, TransitionJobs, VirtualTransitions};
use goalfilter_session::{
    Condition, CountingClock, InlineSkills, Session, SessionConfig, session, skill_work,
};
use goalfilter_sim::{OperatorConfig, SimulatedOperator, builtin_scenario, builtin_scene};
use goalfilter_skills::{SkillLibrary, load_starter_skills};

/// The LLM proposer at port 9 (discard) on loopback: refused at once on any ordinary machine.
fn dead_llm() -> VirtualTransitions {
    let proposer = LlmProposer::new(LlmConfig {
        base_url: "http://127.0.0.1:9/v1".to_owned(),
        deadline: Duration::from_secs(2),
        request_timeout: Duration::from_secs(1),
        max_retries: 1,
        backoff_initial: Duration::from_millis(5),
        ..LlmConfig::default()
    })
    .unwrap();
    VirtualTransitions::new(Box::new(proposer), Duration::from_secs(2))
}

/// `ours` on the kitchen's first task with `transitions` and the starter library, its
/// operator and its goals.
fn first_task(transitions: Box<dyn TransitionJobs>) -> (Session, SimulatedOperator, Vec<Goal>) {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let skills = InlineSkills::new(skill_work(library).unwrap());
    let session = session(
        builtin_scene("kitchen").unwrap(),
        Condition::Ours,
        SessionConfig::default(),
        transitions,
        Box::new(skills),
    )
    .unwrap();
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let operator = SimulatedOperator::new(goals.clone(), OperatorConfig::default());
    (session, operator, goals)
}

#[test]
fn a_dead_llm_server_leaves_the_human_in_control_to_the_end() {
    let (mut session, mut operator, goals) = first_task(Box::new(dead_llm()));
    let summary = goalfilter_session::run(
        &mut session,
        &mut operator,
        Duration::from_millis(10),
        Duration::from_secs(90),
        &mut CountingClock::default(),
        &mut |_, report, _| assert_eq!(report.alpha, 0.0),
    )
    .unwrap();
    assert!(summary.success, "{summary:?}");
    assert_eq!(summary.goals_completed, goals.len());
    assert!(summary.transitions >= 5, "{summary:?}");
    // Issue 15: the failures are counted and the first is kept with its reason.
    assert_eq!(
        summary.transitions_failed, summary.transitions,
        "{summary:?}"
    );
    let first = summary.first_transition_failure.as_deref().unwrap_or("");
    assert!(first.contains("127.0.0.1:9"), "{first}");
    assert_eq!(summary.ended, goalfilter_session::Ending::TasksDone);
    // Issue 15: the ratio's two times and the latency behind them (virtual: 2 s each).
    assert_eq!(summary.transition_latency_mean_s, Some(2.0));
    assert!(summary.inferring_time_s > 0.0 && summary.inferring_time_s <= summary.total_time_s);
    assert_eq!(summary.assisted_time_s, 0.0);
    assert_eq!(summary.goals_recognised, 0);
    assert!(session.controller().belief().is_empty());
}

#[test]
fn a_dead_server_behind_the_lane_that_asks_ahead_puts_nothing_in() {
    // The goal sets of the state as it is come from the built-in proposer; those asked ahead
    // from the dead server, and come back empty: nothing goes in from them, the rest works.
    let live = VirtualTransitions::new(
        Box::new(goalfilter_llm::BuiltinProposer::default()),
        Duration::from_secs(2),
    );
    let (session, mut operator, _) = first_task(Box::new(live));
    let mut session = session.with_anticipation(Box::new(dead_llm()));
    let summary = goalfilter_session::run_virtual(
        &mut session,
        &mut operator,
        Duration::from_millis(10),
        Duration::from_secs(90),
    )
    .unwrap();
    assert!(summary.success, "{summary:?}");
    let (asked, used) = session.stats.anticipations;
    assert!(asked >= 2, "asked ahead {asked} times");
    assert_eq!(used, 0);
    assert_eq!(
        summary.transitions_failed, 0,
        "the first lane's never failed"
    );
}
