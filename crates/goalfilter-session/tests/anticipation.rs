//! Asking ahead: with `anticipate` on, the goal set for after a goal is there when the goal is
//! done; without it, it comes a transition's latency later.

use std::time::Duration;

use goalfilter_core::Goal;
use goalfilter_session::{
    Condition, CountingClock, OperatorConfig, SessionConfig, SimulatedOperator, run,
    virtual_session,
};
use goalfilter_sim::{builtin_scenario, builtin_scene};
use goalfilter_skills::{SkillLibrary, load_starter_skills};

const LATENCY: Duration = Duration::from_secs(2);

/// Per goal of the kitchen scenario done: how long until the person's next goal had weight in
/// the set, and how many asked-ahead sets went in.
fn delays_after_completions(condition: Condition) -> (Vec<Duration>, u64) {
    let scene = builtin_scene("kitchen").unwrap();
    let goals: Vec<_> = builtin_scenario("kitchen")
        .unwrap()
        .tasks
        .iter()
        .flat_map(|t| t.goals.clone())
        .collect();
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let cfg = SessionConfig {
        seed: 1,
        ..SessionConfig::default()
    };
    let mut session = virtual_session(scene, condition, cfg, library, LATENCY).unwrap();
    let mut operator = SimulatedOperator::new(
        goals.clone(),
        OperatorConfig {
            seed: 1,
            ..OperatorConfig::default()
        },
    );
    // The operator does the goals in order: after the k-th is done, the person's next goal is
    // the (k+1)-th. Measured: how long until it has weight in the set.
    let mut next = 0;
    let mut waiting: Option<(Duration, Goal)> = None;
    let mut delays = Vec::new();
    let order = goals.clone();
    let mut on_step = |timing: goalfilter_session::StepTiming,
                       report: &goalfilter_session::StepReport,
                       session: &goalfilter_session::Session| {
        if let Some((done_at, goal)) = &waiting
            && session.weight_of(goal).is_some_and(|w| w > 0.01)
        {
            delays.push(timing.now.saturating_sub(*done_at));
            waiting = None;
        }
        for done in &report.completed {
            if order.get(next).is_some_and(|g| session.predicts(g, done)) {
                next += 1;
                waiting = order.get(next).map(|g| (timing.now, g.clone()));
            }
        }
    };
    let summary = run(
        &mut session,
        &mut operator,
        Duration::from_millis(10),
        Duration::from_mins(10),
        &mut CountingClock::default(),
        &mut on_step,
    )
    .unwrap();
    assert!(summary.success, "{}: {summary:?}", condition.name());
    (delays, session.stats.anticipations.1)
}

/// How many of `delays` are within a step or so of the completion.
fn at_once(delays: &[Duration]) -> usize {
    delays
        .iter()
        .filter(|d| **d <= Duration::from_millis(50))
        .count()
}

#[test]
fn the_goal_set_for_after_a_goal_is_there_when_it_is_done() {
    let (ahead, used) = delays_after_completions(Condition::Ours);
    let (after, none) = delays_after_completions(Condition::OursNoAnticipation);
    eprintln!("asked ahead: {ahead:?} ({used} used)\nafter: {after:?}");
    assert_eq!(none, 0, "nothing is asked ahead when it is off");
    assert!(used >= 5, "only {used} asked-ahead sets went in");
    // Asked ahead, the person's next goal is often in the set at the very step the goal is
    // done (a door's once the hand lets go of the handle); without, only when the old set
    // happened to hold it, else a transition's latency later.
    assert!(at_once(&ahead) >= 4, "{ahead:?}");
    assert!(at_once(&after) <= 1, "{after:?}");
}
