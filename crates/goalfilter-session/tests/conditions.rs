//! The conditions are configurations of the same session: each changes what its name says and
//! nothing else, and the static-set ablation asks for one goal set only.

use std::time::Duration;

use goalfilter_core::transition::Stopping;
use goalfilter_session::{Condition, SessionConfig};
use goalfilter_sim::{OperatorConfig, SimulatedOperator, builtin_scenario, builtin_scene};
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
    // The belief's fitted parts, one at a time, and all of them undone.
    let with_observation = |o: goalfilter_core::observation::ObservationConfig| {
        let mut c = ours.clone();
        c.core.observation = o;
        c
    };
    let no_persistence = Condition::OursNoPersistence.configure(SessionConfig::default(), &kitchen);
    assert_eq!(no_persistence.core.observation.switch_rate_per_s, 0.0);
    assert_eq!(
        with_observation(no_persistence.core.observation.clone()),
        no_persistence
    );
    let no_feasibility = Condition::OursNoFeasibility.configure(SessionConfig::default(), &kitchen);
    assert!(!no_feasibility.core.observation.feasibility);
    assert_eq!(
        with_observation(no_feasibility.core.observation.clone()),
        no_feasibility
    );
    let closed = Condition::OursClosedWorld.configure(SessionConfig::default(), &kitchen);
    assert!(!closed.core.observation.open_world);
    assert_eq!(with_observation(closed.core.observation.clone()), closed);
    let replace = Condition::OursReplace.configure(SessionConfig::default(), &kitchen);
    assert_eq!(replace.core.merge, goalfilter_core::MergePolicy::Replace);
    let unaveraged = Condition::OursUnaveraged.configure(SessionConfig::default(), &kitchen);
    assert!(!unaveraged.core.observation.average_assistance);
    assert_eq!(
        with_observation(unaveraged.core.observation.clone()),
        unaveraged
    );
    let argmax = Condition::OursArgmax.configure(SessionConfig::default(), &kitchen);
    assert_eq!(argmax.core.observation.map_margin, 0.0);
    assert!(ours.core.observation.map_margin > 0.0);
    assert_eq!(with_observation(argmax.core.observation.clone()), argmax);
    let no_keep = Condition::OursNoKeep.configure(SessionConfig::default(), &kitchen);
    assert!(no_keep.keep_weight >= 1.0 && ours.keep_weight < 1.0);
    assert_eq!(
        SessionConfig {
            keep_weight: ours.keep_weight,
            ..no_keep
        },
        ours
    );
    let unfitted = Condition::OursUnfitted.configure(SessionConfig::default(), &kitchen);
    let o = &unfitted.core.observation;
    assert_eq!(
        (
            o.beta_per_s,
            o.switch_rate_per_s,
            o.feasibility,
            o.open_world,
            o.average_assistance,
            o.map_margin,
            unfitted.keep_weight
        ),
        (10.0, 0.0, false, false, false, 0.0, 1.0)
    );
    assert_eq!(unfitted.core.merge, goalfilter_core::MergePolicy::Replace);
    let plus = Condition::OursPlus.configure(SessionConfig::default(), &kitchen);
    assert!(matches!(
        plus.core.arbitration,
        goalfilter_core::Arbitration::AgreeAndCarry { .. }
    ));
    assert!(plus.announce && !ours.announce);
    let mut back = plus.clone();
    back.core.arbitration = ours.core.arbitration;
    back.announce = false;
    assert_eq!(
        back, ours,
        "ours-plus changes the arbitration and announces what it would carry on, nothing else"
    );
    for c in Condition::ALL {
        assert_eq!(Condition::from_name(c.name()), Some(c));
    }
}

#[test]
fn oracle_plus_is_the_oracle_with_ours_plus_arbitration_and_announcement() {
    let kitchen = builtin_scene("kitchen").unwrap();
    let plus = Condition::OursPlus.configure(SessionConfig::default(), &kitchen);
    let oracle = Condition::Oracle.configure(SessionConfig::default(), &kitchen);
    let mut oracle_plus = Condition::OraclePlus.configure(SessionConfig::default(), &kitchen);
    assert_eq!(oracle_plus.core.arbitration, plus.core.arbitration);
    assert!(oracle_plus.announce && !Condition::OraclePlus.infers());
    oracle_plus.core.arbitration = oracle.core.arbitration;
    oracle_plus.announce = false;
    assert_eq!(oracle_plus, oracle);
}

/// A session of `condition` in the kitchen with the starter skills and `transitions` (by
/// default the built-in proposer answering after 2 s).
fn kitchen(
    condition: Condition,
    transitions: Option<Box<dyn goalfilter_llm::TransitionJobs>>,
) -> goalfilter_session::Session {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let transitions = transitions.unwrap_or_else(|| {
        Box::new(goalfilter_llm::VirtualTransitions::new(
            Box::new(goalfilter_llm::BuiltinProposer::default()),
            Duration::from_secs(2),
        ))
    });
    let skills =
        goalfilter_session::InlineSkills::new(goalfilter_session::skill_work(library).unwrap());
    goalfilter_session::session(
        builtin_scene("kitchen").unwrap(),
        condition,
        SessionConfig::default(),
        transitions,
        Box::new(skills),
    )
    .unwrap()
}

/// The default operator does the kitchen's first task in `session` for at most `limit`;
/// `on_step` sees every step.
fn drive(
    mut session: goalfilter_session::Session,
    limit: Duration,
    on_step: &mut dyn FnMut(&goalfilter_session::StepReport, &goalfilter_session::Session),
) -> goalfilter_session::Summary {
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let mut operator = SimulatedOperator::new(goals, OperatorConfig::default());
    goalfilter_session::run(
        &mut session,
        &mut operator,
        Duration::from_millis(10),
        limit,
        &mut goalfilter_session::CountingClock::default(),
        &mut |_, report, session| on_step(report, session),
    )
    .unwrap()
}

/// [`drive`] for 90 s in a [`kitchen`] session of `condition`.
fn watch(
    condition: Condition,
    on_step: &mut dyn FnMut(&goalfilter_session::StepReport, &goalfilter_session::Session),
) -> goalfilter_session::Summary {
    drive(kitchen(condition, None), Duration::from_secs(90), on_step)
}

#[test]
fn the_static_set_is_proposed_once() {
    let run = |condition| {
        drive(
            kitchen(condition, None),
            Duration::from_secs(30),
            &mut |_, _| {},
        )
    };
    let once = run(Condition::OursStaticSet);
    assert_eq!(once.transitions, 1, "{once:?}");
    let ours = run(Condition::Ours);
    assert!(ours.transitions > 3, "{ours:?}");
}

#[test]
fn casper_gives_no_help_while_it_infers_and_drives_alone_once_committed() {
    let (mut inferring_steps, mut alone_steps) = (0, 0);
    let summary = watch(Condition::Casper, &mut |report, _| {
        if report.inferring {
            inferring_steps += 1;
            assert_eq!(report.alpha, 0.0, "help while inferring");
        }
        if report.alpha == 1.0 {
            alone_steps += 1;
        }
        assert!(
            report.alpha == 0.0 || report.alpha == 1.0,
            "α {}",
            report.alpha
        );
    });
    assert!(inferring_steps > 100, "{summary:?}");
    assert!(alone_steps > 100, "never committed: {summary:?}");
    assert_eq!(summary.skills_learnt, 0, "casper does not learn");
}

#[test]
fn the_oracle_is_told_the_true_goal_and_static_keeps_every_object() {
    let mut sets = Vec::new();
    let summary = watch(Condition::Oracle, &mut |_, session| {
        let goals = session.controller().belief().goals().to_vec();
        assert!(goals.len() <= 1, "{goals:?}");
        if goals.first() != sets.last() {
            sets.extend(goals);
        }
    });
    let truth = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    assert_eq!(sets, truth, "{summary:?}");
    assert_eq!(summary.goal_accuracy, Some(1.0), "told, it is always right");

    let objects = builtin_scene("kitchen").unwrap().objects.len();
    let summary = watch(Condition::Static, &mut |_, session| {
        let goals = session.controller().belief().goals();
        assert!(goals.is_empty() || goals.len() == objects);
        assert!(
            goals
                .iter()
                .all(|g| g.action.as_str() == "reach" && g.target.is_none())
        );
    });
    assert_eq!(summary.transitions, 0);
    assert!(summary.assisted_time_s > 0.0, "{summary:?}");
    // Measured: accuracy 0.39 (by object; one trial, so it swings: 0.59 at β = 3 /s, 0.82
    // before the operator moved on once a goal held), three goals of four recognised.
    assert!(
        summary.goal_accuracy.is_some_and(|a| a >= 0.3),
        "{summary:?}"
    );
    assert!(
        summary.inference.goal_recognition.is_some_and(|r| r >= 0.4),
        "{summary:?}"
    );
}

/// Transition jobs that note how many proposals each answered transition processed.
struct Noting(
    goalfilter_llm::VirtualTransitions,
    std::rc::Rc<std::cell::RefCell<Vec<usize>>>,
);

impl goalfilter_llm::TransitionJobs for Noting {
    fn request(
        &mut self,
        request: goalfilter_llm::TransitionRequest,
    ) -> Result<u64, goalfilter_llm::Refused> {
        self.0.request(request)
    }

    fn poll(&mut self, now: Duration) -> Option<goalfilter_llm::TransitionAnswer> {
        let answer = self.0.poll(now)?;
        let set = &answer.outcome.set;
        self.1.borrow_mut().push(set.counted + set.refusals.len());
        Some(answer)
    }

    fn busy(&self) -> bool {
        self.0.busy()
    }
}

#[test]
fn the_fixed_n_ablation_runs_a_fixed_number_of_proposals_and_ours_runs_to_coverage() {
    let processed = |condition| {
        let noted = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
        let transitions = goalfilter_llm::VirtualTransitions::new(
            Box::new(goalfilter_llm::BuiltinProposer::default()),
            Duration::from_secs(2),
        );
        let session = kitchen(
            condition,
            Some(Box::new(Noting(transitions, noted.clone()))),
        );
        drive(session, Duration::from_secs(30), &mut |_, _| {});
        noted.take()
    };
    let fixed = processed(Condition::OursFixedN);
    assert!(!fixed.is_empty());
    assert!(fixed.iter().all(|&n| n == 20), "{fixed:?}");
    let ours = processed(Condition::Ours);
    assert!(ours.iter().any(|&n| n != 20), "{ours:?}");
}

#[test]
fn the_goals_possible_follow_the_scene_within_a_scene_check() {
    // Whether or not a transition was asked for at the moment the scene changed (that used to
    // hide the change from the feasibility check until the next goal set arrived).
    let period = SessionConfig::default().scene_check_period;
    let (mut since, mut last_held, mut checked) = (Duration::ZERO, None, 0);
    let mut t = Duration::ZERO;
    let summary = watch(Condition::Ours, &mut |_, session| {
        t += Duration::from_millis(10);
        let facts = goalfilter_sim::facts(session.world());
        if facts.held != last_held {
            (since, last_held) = (t, facts.held.clone());
        }
        if t.saturating_sub(since) <= period + Duration::from_millis(20) {
            return;
        }
        let controller = session.controller();
        for (goal, &possible) in controller
            .belief()
            .goals()
            .iter()
            .zip(controller.possible())
        {
            // Possible is feasible, less the goals done and over (a pick once lifted: done
            // once, it stays done though its object is lowered again).
            let over = goalfilter_core::facts::SceneFacts::over_when_done(goal);
            assert!(
                possible == facts.feasible(goal) || (over && !possible),
                "{goal} at {t:?} with {:?} held since {since:?}: possible {possible}",
                facts.held
            );
            checked += usize::from(!possible);
        }
    });
    assert!(
        checked > 100,
        "{checked} impossible goals seen: {summary:?}"
    );
}

#[test]
fn a_goal_told_late_goes_in_that_long_after_the_person_starts_it() {
    let truth = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    for late in [Duration::ZERO, Duration::from_millis(1500)] {
        let mut library = SkillLibrary::in_memory().unwrap();
        load_starter_skills(&mut library, 0).unwrap();
        let session = goalfilter_session::session(
            builtin_scene("kitchen").unwrap(),
            Condition::OraclePlus,
            SessionConfig {
                told_after: late,
                ..SessionConfig::default()
            },
            Box::new(goalfilter_llm::VirtualTransitions::new(
                Box::new(goalfilter_llm::BuiltinProposer::default()),
                Duration::from_secs(2),
            )),
            Box::new(goalfilter_session::InlineSkills::new(
                goalfilter_session::skill_work(library).unwrap(),
            )),
        )
        .unwrap();
        let (mut sets, mut first_told, mut step) = (Vec::new(), None, 0u128);
        let summary = drive(session, Duration::from_secs(90), &mut |_, session| {
            let goals = session.controller().belief().goals().to_vec();
            if !goals.is_empty() {
                first_told.get_or_insert(step);
            }
            if goals.first() != sets.last() {
                sets.extend(goals);
            }
            step += 1;
        });
        assert!(summary.success, "{summary:?}");
        assert_eq!(sets, truth, "every goal is told, in order, however late");
        // The person starts the first goal at the first step (a told goal needs no
        // transition to wait for); it goes in `late` later, at 10 ms a step.
        assert_eq!(first_told, Some(late.as_millis() / 10));
    }
}
