//! Getting ready: the session asks for its first goal set before the person takes the stick,
//! and the run's times count from when they do (`SessionConfig::first_set_wait`).

use std::time::Duration;

use goalfilter_llm::{
    BuiltinProposer, Refused, TransitionAnswer, TransitionJobs, TransitionRequest,
    VirtualTransitions,
};
use goalfilter_session::{
    Condition, CountingClock, InlineSkills, SessionConfig, Summary, session, skill_work,
};
use goalfilter_sim::{OperatorConfig, SimulatedOperator, builtin_scenario, builtin_scene};
use goalfilter_skills::{SkillLibrary, load_starter_skills};

const PERIOD: Duration = Duration::from_millis(10);

/// A transition model that takes every request and never answers (a server that hangs).
struct Silent {
    asked: bool,
}

impl TransitionJobs for Silent {
    fn request(&mut self, _request: TransitionRequest) -> Result<u64, Refused> {
        if self.asked {
            return Err(Refused::Busy);
        }
        self.asked = true;
        Ok(0)
    }

    fn poll(&mut self, _now: Duration) -> Option<TransitionAnswer> {
        None
    }

    fn busy(&self) -> bool {
        self.asked
    }
}

/// What the run showed at the person's first step.
struct Start {
    /// The session time of the first step the person was in.
    first_step: Duration,
    /// Goals in the set at that step.
    goals_then: usize,
    summary: Summary,
    /// The session time of the last step.
    last_step: Duration,
}

/// `condition` on the kitchen's first task with `transitions`, the starter library and
/// `first_set_wait`.
fn first_task(
    condition: Condition,
    transitions: Box<dyn TransitionJobs>,
    first_set_wait: Duration,
) -> Start {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let cfg = SessionConfig {
        first_set_wait,
        ..SessionConfig::default()
    };
    let mut session = session(
        builtin_scene("kitchen").unwrap(),
        condition,
        cfg,
        transitions,
        Box::new(InlineSkills::new(skill_work(library).unwrap())),
    )
    .unwrap();
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let mut operator = SimulatedOperator::new(goals, OperatorConfig::default());
    let mut first: Option<(Duration, usize)> = None;
    let mut last_step = Duration::ZERO;
    let summary = goalfilter_session::run(
        &mut session,
        &mut operator,
        PERIOD,
        Duration::from_secs(90),
        &mut CountingClock::default(),
        &mut |timing, report, _| {
            first.get_or_insert((timing.now, report.goal_set_size));
            last_step = timing.now;
        },
    )
    .unwrap();
    let (first_step, goals_then) = first.unwrap();
    Start {
        first_step,
        goals_then,
        summary,
        last_step,
    }
}

fn builtin(latency: Duration) -> Box<dyn TransitionJobs> {
    Box::new(VirtualTransitions::new(
        Box::new(BuiltinProposer::default()),
        latency,
    ))
}

#[test]
fn the_person_starts_with_the_first_goal_set_in_and_the_times_count_from_then() {
    let start = first_task(
        Condition::Ours,
        builtin(Duration::from_secs(2)),
        Duration::from_secs(30),
    );
    // The answer is taken at the step at 2 s; the person is in from the step after.
    assert_eq!(start.first_step, Duration::from_secs(2) + PERIOD);
    assert!(
        start.goals_then > 0,
        "no goal set at the person's first step"
    );
    assert!(start.summary.success, "{:?}", start.summary);
    let counted = (start.last_step + PERIOD).saturating_sub(start.first_step);
    assert!(
        (start.summary.total_time_s - counted.as_secs_f64()).abs() < 1e-9,
        "total {} s, steps from the person's first to the last {} s",
        start.summary.total_time_s,
        counted.as_secs_f64()
    );
}

#[test]
fn without_the_wait_the_person_starts_at_once_and_without_a_goal_set() {
    let start = first_task(
        Condition::Ours,
        builtin(Duration::from_secs(2)),
        Duration::ZERO,
    );
    assert_eq!(start.first_step, Duration::ZERO);
    assert_eq!(start.goals_then, 0);
    assert!(start.summary.success, "{:?}", start.summary);
}

#[test]
fn a_transition_model_that_never_answers_holds_the_start_back_only_for_the_wait() {
    let start = first_task(
        Condition::Ours,
        Box::new(Silent { asked: false }),
        Duration::from_secs(1),
    );
    assert_eq!(start.first_step, Duration::from_secs(1));
    assert_eq!(start.goals_then, 0);
    assert!(start.summary.success, "{:?}", start.summary);
    assert_eq!(start.summary.assisted_time_s, 0.0);
}

#[test]
fn conditions_that_need_no_goal_set_from_the_model_start_at_once() {
    for condition in [Condition::Teleop, Condition::Oracle, Condition::Static] {
        let start = first_task(
            condition,
            builtin(Duration::from_secs(2)),
            Duration::from_secs(30),
        );
        assert_eq!(start.first_step, Duration::ZERO, "{}", condition.name());
    }
}
