//! End to end in virtual time: the simulated operator works through the kitchen scenario with
//! the built-in proposer and the starter library, and needs less control time with assistance
//! than without, with the same success; and with goal sets asked ahead, the next goal is in the
//! set when the goal is done.

use std::time::Duration;

use goalfilter_core::Goal;
use goalfilter_session::{
    Condition, CountingClock, Session, SessionConfig, StepReport, StepTiming, Summary, run,
    virtual_session,
};
use goalfilter_sim::{OperatorConfig, SimulatedOperator, builtin_scenario, builtin_scene};
use goalfilter_skills::{SkillLibrary, load_starter_skills};

const LATENCY: Duration = Duration::from_secs(2);

/// The kitchen scenario for `condition`: the session (built-in proposer, 2 s latency, the
/// starter library), the simulated operator and its goals in order.
fn kitchen(condition: Condition, seed: u64) -> (Session, SimulatedOperator, Vec<Goal>) {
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
        seed,
        ..SessionConfig::default()
    };
    let session = virtual_session(scene, condition, cfg, library, LATENCY).unwrap();
    let operator = SimulatedOperator::new(
        goals.clone(),
        OperatorConfig {
            seed,
            ..OperatorConfig::default()
        },
    );
    (session, operator, goals)
}

fn trial(condition: Condition, seed: u64) -> Summary {
    let (mut session, mut operator, _) = kitchen(condition, seed);
    let summary = goalfilter_session::run_virtual(
        &mut session,
        &mut operator,
        Duration::from_millis(10),
        Duration::from_mins(10),
    )
    .unwrap();
    eprintln!("{}: {summary:?}", condition.name());
    assert_eq!(
        operator.given_up,
        Vec::new(),
        "{}: the operator gave goals up",
        condition.name()
    );
    summary
}

#[test]
fn the_operator_completes_the_kitchen_scenario_with_and_without_assistance() {
    let ours = trial(Condition::Ours, 1);
    let teleop = trial(Condition::Teleop, 1);
    assert!(teleop.success && ours.success, "{teleop:?}\n{ours:?}");
    // The operator did every goal of the scenario; the session recognised most of them as
    // completions of a goal in its set, inferring all along.
    assert_eq!((ours.goals_completed, teleop.goals_completed), (14, 14));
    assert!(ours.goals_recognised >= 10, "{ours:?}");
    assert!(ours.transitions >= 14, "{ours:?}");
    // Grasps and doors past half-way between completions asked for goal sets too.
    assert!(ours.scene_changes > 0, "{ours:?}");
    // Inference that would catch a regression. Measured with the evidence from rest and the
    // goal sets asked ahead (issue 16): accuracy 0.65, recognition 0.79 (11 of 14 goals), true
    // goal in the set 0.82, 3.8 MAP changes per goal (asking ahead installs more sets; the
    // default study's mean rose 3.4 → 3.6), calibration error 0.09, right above 0.8 95 % of the
    // time. Before, with the update that compares the
    // smoothed input with each goal's a_R averaged alike: accuracy 0.50, recognition 0.57 (8 of
    // 14 goals), true goal in the set 0.74, 2.7 MAP changes per goal, calibration error 0.15,
    // right above 0.8 87 % of the time; this one trial moved both ways while the default
    // study's 252 trials gained (recognition 0.58 → 0.64, accuracy 0.52 → 0.57 in
    // distribution). Before, with the tracker that blends through
    // via-points at 4 /s and the operator whose trust follows the arm's pace: accuracy 0.58,
    // recognition 0.43 (6 of 14 goals; the default study's recognition did not change, 0.58),
    // true goal in the set 0.83, 3.1 MAP changes per goal, calibration error 0.12, right above
    // 0.8 92 % of the time. Before, with the open world (a share of the belief outside the set;
    // an impossible goal's weight goes there): 0.65, 0.57, 0.83, 3.1, 0.14 and 97 %. (In the closed world, with the operator that moves
    // on once a goal holds and grips only with the hand at rest, β refitted at 5 /s: 0.66, 0.64,
    // 0.87, 2.6, 0.16 and 79 %. With the operator that first withdrew to where its own way
    // ended, β = 3 /s: 0.69, 0.71, 0.82, 3.5, 0.08 and 88 %, recognition inflated by picks
    // "recognised" at their grasp; the unfitted belief then gave 0.49, 0.79, 0.70, 7.6, 0.25
    // and 68 %.)
    let i = &ours.inference;
    assert!(ours.goal_accuracy.is_some_and(|a| a >= 0.55), "{ours:?}");
    assert!(i.goal_recognition.is_some_and(|r| r >= 0.7), "{i:?}");
    assert!(i.truth_in_set.is_some_and(|s| s >= 0.75), "{i:?}");
    assert!(i.map_changes_per_goal.is_some_and(|c| c <= 4.0), "{i:?}");
    assert!(i.calibration_error.is_some_and(|e| e < 0.15), "{i:?}");
    assert!(i.threshold_precision.is_some_and(|p| p >= 0.9), "{i:?}");
    assert_eq!((teleop.transitions, teleop.goals_recognised), (0, 0));
}

/// Three operators (seeds 1–3): each is as successful with assistance as without, and together
/// they need less control time with it, and at least 15 % less with `ours-plus`'s arbitration.
/// (Since the first goal set is in before the operator starts: ours 205.0 s, ours-plus
/// 158.1 s, teleop 207.9 s. Since the simulator grasps a handle as a bar 2 cm thick: ours
/// 205.2 s, ours-plus 164.0 s,
/// teleop 207.9 s. Before, as a point, a bottle beside the oven door's handle took grasps meant
/// for the door, and it cost teleoperation most: ours 205.2 s, ours-plus 172.7 s, teleop
/// 227.1 s — the 5 % this test asked of `ours` until then came partly from that defect. Measured with the evidence from rest and the goal sets asked ahead: ours
/// 221.7 s, ours-plus 166.9 s, teleop 238.6 s. With the belief counting the averaged `a_R`: ours 223.9 s, ours-plus
/// 174.7 s, teleop 238.6 s; averaging `a_R` for the gate and the arbitration too gave ours 233.1 s
/// and ours-plus 176.8 s. With the via-point tracker, trust that follows the arm's pace and
/// ours-plus announcing what it would carry on: ours 218.0 s, ours-plus 183.6 s, teleop
/// 238.6 s. With trust that follows what the operator sees: ours 203.9 s, ours-plus 193.7 s,
/// teleop 238.6 s. Before: 207.1 s against 238.6 s over the three, −13 %; 225.4 s against 238.6 s in the closed world, whose confident help toward wrong
/// goals the operators undid; 214.6 against 216.4 s before the operator gripped at rest and
/// before the affordances. Before the operator moved on once a goal held, assistance saved
/// 2–10 %.)
#[test]
fn assistance_keeps_success_and_saves_control_time_in_the_kitchen() {
    let (mut ours_s, mut teleop_s, mut plus_s) = (0.0, 0.0, 0.0);
    for seed in 1..=3 {
        let ours = trial(Condition::Ours, seed);
        let teleop = trial(Condition::Teleop, seed);
        let plus = trial(Condition::OursPlus, seed);
        assert_eq!(ours.success, teleop.success, "seed {seed}: {ours:?}");
        assert_eq!(plus.success, teleop.success, "seed {seed}: {plus:?}");
        ours_s += ours.control_time_s;
        teleop_s += teleop.control_time_s;
        plus_s += plus.control_time_s;
    }
    eprintln!("control: ours {ours_s:.1} s, ours-plus {plus_s:.1} s, teleop {teleop_s:.1} s");
    assert!(
        ours_s < teleop_s,
        "ours {ours_s:.1} s vs teleop {teleop_s:.1} s of control"
    );
    assert!(
        plus_s < 0.85 * teleop_s,
        "ours-plus {plus_s:.1} s vs teleop {teleop_s:.1} s of control"
    );
    assert!(
        plus_s < ours_s,
        "ours-plus {plus_s:.1} s vs ours {ours_s:.1} s of control"
    );
}

/// Per goal of the kitchen scenario done: how long until the person's next goal had weight in
/// the set, and how many goal sets asked ahead went in.
fn delays_after_completions(condition: Condition) -> (Vec<Duration>, u64) {
    let (mut session, mut operator, goals) = kitchen(condition, 1);
    // The operator does the goals in order: after the k-th is done, the person's next goal is
    // the (k+1)-th. Measured: how long until it has weight in the set.
    let mut next = 0;
    let mut waiting: Option<(Duration, Goal)> = None;
    let mut delays = Vec::new();
    let order = goals;
    let mut on_step = |timing: StepTiming, report: &StepReport, session: &Session| {
        if let Some((done_at, goal)) = &waiting
            && session.weight_of(goal).is_some_and(|w| w > 0.01)
        {
            delays.push(timing.now.saturating_sub(*done_at));
            waiting = None;
        }
        for done in &report.completed {
            // A goal whose set was replaced before it was done is not reported: skip to the
            // one reported.
            if let Some(k) = (order.iter().skip(next)).position(|g| session.predicts(g, done)) {
                next += k + 1;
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
    assert!(
        at_once(&after) + 2 <= at_once(&ahead),
        "{after:?} without against {ahead:?}"
    );
}

#[test]
fn a_pick_being_finished_is_not_rejected() {
    // Between the grasp and the lift that completes it, a pick is the person's goal still: its
    // weight does not go (the hand holds the very object), so it does not collapse into a
    // rejection — which would tell the transition model the person did not want it.
    let mut rejected_then_done = Vec::new();
    for seed in 1..=2 {
        let (mut session, mut operator, _) = kitchen(Condition::Ours, seed);
        goalfilter_session::run_virtual(
            &mut session,
            &mut operator,
            Duration::from_millis(10),
            Duration::from_mins(10),
        )
        .unwrap();
        let picks_done: Vec<_> = (session.stats.completed.iter())
            .filter(|(g, _)| g.action.as_str() == "pick")
            .collect();
        assert!(picks_done.len() >= 3, "{picks_done:?}");
        for event in session.history().events() {
            if let goalfilter_core::HistoryEvent::Rejected { goal, t } = event
                && let Some((_, done)) = picks_done.iter().find(|(g, _)| g == goal)
                && *done >= *t
                && done.saturating_sub(*t) <= Duration::from_secs(1)
            {
                rejected_then_done.push((seed, goal.clone(), *t, *done));
            }
        }
    }
    assert_eq!(
        rejected_then_done,
        Vec::new(),
        "picks rejected as they were done"
    );
}
