//! Behaviour of the whole tick: the update by hand, the gate, arbitration, idle, faults.

use std::time::Duration;

use goalfilter_core::{
    Alignment, Belief, Config, Controller, Fault, Goal, Gripper, HumanInput, ObjectId, ObjectState,
    ParticleIndex, PerceivedState, Plan, Pose, RobotState, Twist, Waypoint,
};

/// The end effector at the origin; `ahead` at +x, `side` at +y, `behind` at −x.
fn scene() -> PerceivedState {
    let object =
        |id: &str, x, y| ObjectState::at(ObjectId::new(id), Pose::from_position_m(x, y, 0.0));
    PerceivedState {
        robot: RobotState {
            world_from_ee: Pose::IDENTITY,
            gripper: Gripper::Open,
        },
        objects: vec![
            object("ahead", 1.0, 0.0),
            object("side", 0.0, 1.0),
            object("behind", -1.0, 0.0),
        ],
        held: None,
        handle_held: None,
        robot_seen_at: std::time::Duration::ZERO,
    }
}

/// The paper's update alone, at β = 10 /s (the hand-worked numbers below): no goal
/// persistence, no feasibility (the defaults' fitted additions, tested on their own).
fn paper_config() -> Config {
    let mut cfg = Config::default();
    cfg.observation.beta_per_s = 10.0;
    cfg.observation.switch_rate_per_s = 0.0;
    cfg.observation.feasibility = false;
    cfg.observation.average_assistance = false;
    cfg.observation.rest_evidence_per_s = 0.0;
    cfg.observation.map_margin = 0.0;
    cfg.merge = goalfilter_core::MergePolicy::Replace;
    cfg
}

fn controller(goals: &[&str]) -> Controller {
    let mut c = Controller::new(paper_config()).unwrap();
    let goals = goals.iter().map(|o| Goal::new("reach", o));
    c.set_goal_set(&Belief::uniform(goals).unwrap());
    c
}

fn input(t_ms: u64, x: f64, y: f64) -> HumanInput {
    HumanInput {
        t: Duration::from_millis(t_ms),
        twist: Twist::linear(x, y, 0.0),
        gripper: Gripper::Open,
    }
}

fn weights(c: &Controller) -> Vec<f64> {
    c.belief().weights().to_vec()
}

#[test]
fn two_goals_update_as_worked_out_by_hand() {
    // Input along +x: cos(ahead) = 1, cos(side) = 0. β = 10 /s, ticks 10 ms apart, so each update
    // multiplies the odds ahead:side by exp(10·0.01·(1+1)) / exp(10·0.01·(0+1)) = e^0.1.
    let state = scene();
    let mut c = controller(&["ahead", "side"]);
    let first = c.tick(&input(0, 0.1, 0.0), &state);
    assert!(first.belief_updated);
    assert_eq!(
        weights(&c),
        [0.5, 0.5],
        "the first tick has no elapsed time"
    );
    c.tick(&input(10, 0.1, 0.0), &state);
    let w = weights(&c);
    let want = 1.0 / (1.0 + (-0.1_f64).exp()); // 0.524979
    assert!(
        (w[0] - want).abs() < 1e-12 && (w[1] - (1.0 - want)).abs() < 1e-12,
        "{w:?}"
    );
    for k in 2..=10 {
        c.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    let want = 1.0 / (1.0 + (-1.0_f64).exp()); // ten updates: odds e^1
    assert!((weights(&c)[0] - want).abs() < 1e-12);
}

#[test]
fn three_goals_update_as_worked_out_by_hand() {
    // Input along (1, 1)/√2: cos = (√½, √½, −√½). One update of 10 ms: exponents
    // 0.1·(1 + c). Weights ∝ exp(0.1·c): (e^0.0707, e^0.0707, e^−0.0707).
    let state = scene();
    let mut c = controller(&["ahead", "side", "behind"]);
    c.tick(&input(0, 0.1, 0.1), &state);
    c.tick(&input(10, 0.1, 0.1), &state);
    let h = 0.1 * std::f64::consts::FRAC_1_SQRT_2;
    let z = 2.0 * h.exp() + (-h).exp();
    let w = weights(&c);
    let want = [h.exp() / z, h.exp() / z, (-h).exp() / z];
    for (g, e) in w.iter().zip(want) {
        assert!((g - e).abs() < 1e-12, "{w:?} vs {want:?}");
    }
}

#[test]
fn assistance_engages_above_point_eight_and_blends_exactly() {
    let state = scene();
    let mut c = controller(&["ahead", "side", "behind"]);
    let mut engaged_at = None;
    for k in 0..200 {
        let cmd = c.tick(&input(10 * k, 0.1, 0.0), &state);
        if cmd.alpha > 0.0 && engaged_at.is_none() {
            engaged_at = Some(k);
            // a = 0.1·a_R + 0.9·a_H, with a_R the straight line to `ahead` at the 0.15 m/s limit.
            assert_eq!(cmd.assisted, Some(ParticleIndex(0)));
            let want = 0.1 * 0.15 + 0.9 * 0.1;
            assert!((cmd.twist.linear_m_per_s.x - want).abs() < 1e-12, "{cmd:?}");
            assert!(c.belief().weights()[0] > 0.8);
        }
    }
    // Odds ahead:each other grow e^0.1 then e^0.2 per 10 ms; 0.8 needs odds 8:1 against both.
    let k = engaged_at.expect("assistance never engaged");
    assert!((10..40).contains(&k), "engaged after {k} ticks");
    let w = weights(&c);
    assert!(
        (w[0] - 0.95).abs() < 1e-12,
        "the cap holds the MAP at 0.95: {w:?}"
    );
}

#[test]
fn the_gate_closes_when_every_goal_is_behind_the_human() {
    let state = scene();
    let mut c = controller(&["ahead", "side"]);
    // Build confidence in `ahead`, then turn round: the smoothed input turns within 1 s.
    for k in 0..100 {
        c.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    assert_eq!(c.alignment(), Alignment::Aligned);
    let mut closed_at = None;
    for k in 100..300 {
        let cmd = c.tick(&input(10 * k, -0.1, -0.01), &state);
        if cmd.alignment == Alignment::NoneAligned {
            closed_at.get_or_insert(k);
            assert_eq!(cmd.alpha, 0.0);
            assert_eq!(cmd.assisted, None);
            assert_eq!(
                cmd.twist,
                Twist::linear(-0.1, -0.01, 0.0),
                "pure teleoperation"
            );
        }
    }
    // The window holds 100 samples; at tick k, k − 99 of them are new. The mean's x reaches 0 at
    // k = 149 (half new; rounding may tip it) and is negative from k = 150; its y is negative
    // from the first new sample, so both goals are behind from then on.
    let k = closed_at.expect("the gate never closed");
    assert!((149..=150).contains(&k), "closed at tick {k}");
}

#[test]
fn without_goals_nothing_is_none_aligned() {
    // Before the first goal set arrives the human drives on their own: that no goal agrees with
    // them says nothing about a goal set, so it must not reach the transition model as "none
    // aligned" (it did, and the second set was asked for broadened, 2 s in).
    let state = scene();
    let mut c = Controller::new(paper_config()).unwrap();
    for k in 0..200 {
        let cmd = c.tick(&input(10 * k, 0.1, 0.0), &state);
        assert_eq!(cmd.alignment, Alignment::Unknown, "tick {k}");
        assert_eq!(cmd.twist, Twist::linear(0.1, 0.0, 0.0));
    }
    // Once there are goals, one behind the human is none aligned at once.
    c.set_goal_set(&Belief::uniform([Goal::new("reach", "behind")]).unwrap());
    let cmd = c.tick(&input(2000, 0.1, 0.0), &state);
    assert_eq!(cmd.alignment, Alignment::NoneAligned);
}

#[test]
fn an_idle_human_leaves_the_belief_alone_and_the_gripper_is_always_theirs() {
    let state = scene();
    let mut c = controller(&["ahead", "side"]);
    for k in 0..20 {
        c.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    let before = weights(&c);
    for k in 20..120 {
        let mut i = input(10 * k, 0.0, 0.0);
        i.gripper = Gripper::Closed;
        let cmd = c.tick(&i, &state);
        assert!(!cmd.belief_updated);
        assert_eq!(cmd.gripper, Gripper::Closed);
    }
    assert_eq!(weights(&c), before);
}

#[test]
fn no_assistance_before_any_evidence() {
    // A strong prior alone does not move the robot: the gate starts unknown.
    let state = scene();
    let mut c = Controller::new(Config::default()).unwrap();
    let prior = Belief::from_weights([
        (Goal::new("reach", "ahead"), 9.0),
        (Goal::new("reach", "side"), 1.0),
    ]);
    c.set_goal_set(&prior.unwrap());
    let cmd = c.tick(&input(0, 0.0, 0.0), &state);
    assert_eq!(cmd.alignment, Alignment::Unknown);
    assert_eq!(cmd.twist, Twist::ZERO);
}

#[test]
fn bad_numbers_give_zero_and_a_fault_never_a_panic() {
    let mut state = scene();
    let mut c = controller(&["ahead", "side"]);
    let cmd = c.tick(&input(0, f64::NAN, 0.0), &state);
    assert_eq!(
        (cmd.twist, cmd.fault),
        (Twist::ZERO, Some(Fault::HumanInputNotFinite))
    );
    state.robot.world_from_ee.position_m.x = f64::INFINITY;
    let cmd = c.tick(&input(10, 0.1, 0.0), &state);
    assert_eq!(
        (cmd.twist, cmd.fault),
        (Twist::ZERO, Some(Fault::RobotStateNotFinite))
    );
    state.robot.world_from_ee = Pose::IDENTITY;
    state.objects[1].world_from_object.position_m.y = f64::NAN;
    let cmd = c.tick(&input(20, 0.1, 0.0), &state);
    assert_eq!(cmd.fault, Some(Fault::ObjectStateNotFinite));
    assert_eq!(c.assistive_action(ParticleIndex(1)).unwrap(), Twist::ZERO);
    assert!(cmd.twist.is_finite());
    // The NaN sample never entered the smoothing window.
    assert!(c.smoothed_input().is_finite());
}

#[test]
fn a_new_goal_set_keeps_the_plans_of_goals_that_persist() {
    let state = scene();
    let mut c = controller(&["ahead", "side"]);
    let plan = Plan::new(vec![Waypoint::world(0.0, 0.0, 1.0)]).unwrap();
    c.set_plan(&Goal::new("reach", "ahead"), Some(plan.clone()))
        .unwrap();
    let next =
        Belief::uniform([Goal::new("reach", "behind"), Goal::new("reach", "ahead")]).unwrap();
    c.set_goal_set(&next);
    assert_eq!(
        c.tracker(ParticleIndex(1)).and_then(|t| t.plan()),
        Some(&plan)
    );
    assert_eq!(c.tracker(ParticleIndex(0)).and_then(|t| t.plan()), None);
    // Nothing proposed twice: the set stays.
    c.set_goal_set(&Belief::default());
    assert_eq!(c.belief(), &next);
    let err = c
        .set_plan(&Goal::new("open", "oven"), None)
        .unwrap_err()
        .to_string();
    assert!(err.contains("open(oven) is not in the goal set"), "{err}");
    // The plan steers: up toward (0, 0, 1) rather than along the straight line.
    c.tick(&input(0, 0.0, 0.0), &state);
    assert!(
        c.assistive_action(ParticleIndex(1))
            .unwrap()
            .linear_m_per_s
            .z
            > 0.0
    );
    assert_eq!(
        c.assistive_action(ParticleIndex(1))
            .unwrap()
            .linear_m_per_s
            .x,
        0.0
    );
}

#[test]
fn two_wordings_renamed_to_one_goal_add_their_weights_and_keep_its_plan() {
    let mut c = Controller::new(paper_config()).unwrap();
    let wipe = |g: &str| g.parse::<Goal>().unwrap();
    let set = Belief::from_weights([
        (wipe("wipe(plate)"), 0.5),
        (Goal::new("reach", "ahead"), 0.2),
        (wipe("wipe(sponge, plate)"), 0.3),
    ])
    .unwrap()
    .with_outside(0.1);
    c.set_goal_set(&set);
    let plan = Plan::new(vec![Waypoint::world(0.0, 0.0, 1.0)]).unwrap();
    c.set_plan(&wipe("wipe(sponge, plate)"), Some(plan.clone()))
        .unwrap();
    let one_form = |g: &Goal| {
        if *g == wipe("wipe(plate)") {
            wipe("wipe(sponge, plate)")
        } else {
            g.clone()
        }
    };
    let from = c.rename_goals(one_form).expect("a goal was renamed");
    // The new set's particles come from the old ones: the merged goal keeps the plan of the
    // wording already in its one form.
    assert_eq!(from, vec![2, 1]);
    assert_eq!(
        c.belief().goals(),
        &[wipe("wipe(sponge, plate)"), Goal::new("reach", "ahead")]
    );
    let w = weights(&c);
    assert!((w[0] - 0.8 * 0.9).abs() < 1e-12, "{w:?}");
    assert!((w[1] - 0.2 * 0.9).abs() < 1e-12, "{w:?}");
    assert!((c.belief().outside() - 0.1).abs() < 1e-12);
    assert_eq!(
        c.tracker(ParticleIndex(0)).and_then(|t| t.plan()),
        Some(&plan)
    );
    // Already in their one form: nothing changes.
    assert_eq!(c.rename_goals(one_form), None);
    assert_eq!(c.belief().len(), 2);
}

#[test]
fn full_autonomy_drives_alone_while_the_human_lets_go_until_overridden() {
    let state = scene();
    let cfg = Config {
        arbitration: goalfilter_core::Arbitration::FullAutonomy {
            commit_confidence: 0.8,
            override_cos: 0.0,
        },
        ..Config::default()
    };
    let mut c = Controller::new(cfg).unwrap();
    c.set_goal_set(
        &Belief::uniform([Goal::new("reach", "ahead"), Goal::new("reach", "side")]).unwrap(),
    );
    let mut k = 0;
    while c.tick(&input(10 * k, 0.1, 0.0), &state).alpha < 1.0 {
        k += 1;
        assert!(k < 500, "never committed");
    }
    // The human lets go: the robot carries on alone along its own action.
    for j in 1..=50 {
        let cmd = c.tick(&input(10 * (k + j), 0.0, 0.0), &state);
        assert_eq!(cmd.alpha, 1.0);
        assert_eq!(cmd.twist, c.assistive_action(ParticleIndex(0)).unwrap());
    }
    // The human pushes the other way long enough for the smoothed input to turn: control returns.
    let mut released = false;
    for j in 51..=200 {
        let cmd = c.tick(&input(10 * (k + j), -0.1, 0.0), &state);
        if cmd.alpha == 0.0 {
            released = true;
            assert_eq!(cmd.twist, Twist::linear(-0.1, 0.0, 0.0));
            break;
        }
    }
    assert!(released, "the override never took control back");
}

#[test]
fn progress_toward_each_goal_s_next_grasp_updates_as_worked_out_by_hand() {
    // The progress likelihood alone (β = 0), 30 per metre. Input along +x at 0.1 m/s, ticks
    // 10 ms apart: the hand moves 1 mm a tick. `ahead` has no plan, so its anchor is its
    // object, straight ahead (cos 1). `side` has a plan whose next grasp is at (0.5, 0.5, 0),
    // 45° off the input (cos 1/√2), though its first waypoint lies straight to the side: the
    // anchor is the grasp, not the route. Each update multiplies the odds ahead:side by
    // exp(30 · 0.001 · (1 − 1/√2)).
    let mut cfg = paper_config();
    cfg.observation.beta_per_s = 0.0;
    cfg.observation.progress_per_m = 30.0;
    let mut c = Controller::new(cfg).unwrap();
    let (ahead, side) = (Goal::new("reach", "ahead"), Goal::new("reach", "side"));
    c.set_goal_set(&Belief::uniform([ahead, side.clone()]).unwrap());
    let grasp = Waypoint {
        gripper: Some(Gripper::Closed),
        ..Waypoint::world(0.5, 0.5, 0.0)
    };
    let plan = Plan::new(vec![Waypoint::world(0.0, 0.5, 0.0), grasp]).unwrap();
    c.set_plan(&side, Some(plan)).unwrap();
    let state = scene();
    for k in 0..=10 {
        c.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    let per_update = 30.0 * 0.001 * (1.0 - std::f64::consts::FRAC_1_SQRT_2);
    let want = 1.0 / (1.0 + (-10.0 * per_update).exp());
    let w = weights(&c);
    assert!((w[0] - want).abs() < 1e-9, "{w:?} against {want}");
    // Off (the default), the same input leaves the belief where β = 0 puts it: even.
    let mut off = paper_config();
    off.observation.beta_per_s = 0.0;
    let mut c = Controller::new(off).unwrap();
    c.set_goal_set(&Belief::uniform([Goal::new("reach", "ahead"), side]).unwrap());
    for k in 0..=10 {
        c.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    assert_eq!(weights(&c), [0.5, 0.5]);
}

#[test]
fn without_a_plan_a_goal_with_a_target_heads_for_the_target() {
    // place(behind, ahead): the object is (taken to be) in hand; the straight line goes to
    // where it must be put, not to the object itself.
    let mut c = Controller::new(paper_config()).unwrap();
    let place = Goal::with_target("place", "behind", "ahead");
    c.set_goal_set(&Belief::uniform([place, Goal::new("reach", "side")]).unwrap());
    c.tick(&input(0, 0.1, 0.0), &scene());
    let a_r = c.assistive_action(ParticleIndex(0)).unwrap().linear_m_per_s;
    assert!(
        a_r.x > 0.0 && a_r.y.abs() < 1e-12 && a_r.z.abs() < 1e-12,
        "{a_r:?}"
    );
}

#[test]
fn an_open_world_counts_the_outside_as_a_goal_at_right_angles_and_a_closed_one_drops_it() {
    // Open: 0.2 outside, input along +x; per update the odds ahead:outside grow by
    // exp(β·dt·(1 + 1)) / exp(β·dt·(0 + 1)) = e^0.1, as against a goal at right angles.
    let state = scene();
    let prior = Belief::uniform([Goal::new("reach", "ahead"), Goal::new("reach", "behind")])
        .unwrap()
        .with_outside(0.2);
    let mut c = Controller::new(paper_config()).unwrap();
    c.set_goal_set(&prior);
    assert!((c.belief().outside() - 0.2).abs() < 1e-12);
    c.tick(&input(0, 0.1, 0.0), &state);
    c.tick(&input(10, 0.1, 0.0), &state);
    let (ahead, outside) = (weights(&c)[0], c.belief().outside());
    assert!(
        ((ahead / outside) / (0.4 / 0.2) - 0.1_f64.exp()).abs() < 1e-12,
        "{ahead} {outside}"
    );
    // Closed (the paper's world): the same prior installs with nothing outside.
    let mut cfg = paper_config();
    cfg.observation.open_world = false;
    let mut closed = Controller::new(cfg).unwrap();
    closed.set_goal_set(&prior);
    assert_eq!(closed.belief().outside(), 0.0);
    assert_eq!(weights(&closed), [0.5, 0.5]);
}

/// `carries_on` names the goal `agree_and_carry` would carry on toward if the human let go:
/// none before the belief is sure, the followed goal once it is, none again when the input
/// turns against it; the paper's rule never carries anything on.
#[test]
fn the_goal_it_would_carry_on_is_the_confident_one_the_human_follows() {
    let state = scene();
    let mut cfg = paper_config();
    cfg.arbitration = goalfilter_core::Arbitration::defaults_of("agree_and_carry").unwrap();
    let mut c = Controller::new(cfg).unwrap();
    let goals = ["ahead", "side"].map(|o| Goal::new("reach", o));
    c.set_goal_set(&Belief::uniform(goals).unwrap());
    c.tick(&input(0, 0.1, 0.0), &state);
    assert_eq!(c.carries_on(), None, "not sure yet");
    for k in 1..=100 {
        c.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    assert_eq!(c.carries_on(), Some(ParticleIndex(0)), "{:?}", weights(&c));
    for k in 101..=300 {
        c.tick(&input(10 * k, 0.0, 0.1), &state);
    }
    assert_ne!(c.carries_on(), Some(ParticleIndex(0)));
    let mut paper = controller(&["ahead", "side"]);
    for k in 0..=100 {
        paper.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    assert_eq!(paper.carries_on(), None);
}

#[test]
fn the_assistance_is_averaged_as_the_input_is_so_passing_a_goal_does_not_turn_it_against_the_hand()
{
    // The hand drives along +x at 0.1 m/s from the origin past `mark` at x = 0.1 m (reached at
    // t = 1 s). At t = 1.2 s the straight line to the mark points back (−x). The input's 1 s mean
    // still points +x; the plain a_R of the moment disagrees with it (cos −1), the a_R averaged
    // like the input (τ = 0.5 s) still agrees (its earlier samples, at 0.15 m/s, outweigh the
    // last 0.2 s at under 0.08 m/s). The belief's update counts the averaged one.
    let cosine_at_1200_ms = |average: bool| {
        let mut cfg = paper_config();
        cfg.observation.average_assistance = average;
        let mut c = Controller::new(cfg).unwrap();
        c.set_goal_set(&Belief::uniform([Goal::new("reach", "mark")]).unwrap());
        let mut state = scene();
        state.objects[0] =
            ObjectState::at(ObjectId::new("mark"), Pose::from_position_m(0.1, 0.0, 0.0));
        for k in 0..=120u32 {
            let t_s = f64::from(k) * 0.01;
            state.robot.world_from_ee = Pose::from_position_m(0.1 * t_s, 0.0, 0.0);
            c.tick(&input(u64::from(k) * 10, 0.1, 0.0), &state);
        }
        // The gate and the arbitration still judge the a_R of the moment.
        assert!((c.cosine(ParticleIndex(0)).unwrap() + 1.0).abs() < 1e-9);
        c.evidence_cosine(ParticleIndex(0)).unwrap()
    };
    assert!((cosine_at_1200_ms(false) + 1.0).abs() < 1e-9);
    assert!((cosine_at_1200_ms(true) - 1.0).abs() < 1e-9);
}

/// Two goals for the rest evidence alone (30 /s within 5 cm): `near` 3 cm to the side of the
/// hand, `far` a metre ahead.
fn resting(goals: [(&str, f64, f64); 2]) -> (Controller, PerceivedState) {
    let mut cfg = paper_config();
    cfg.observation.rest_evidence_per_s = 30.0;
    cfg.observation.rest_radius_m = 0.05;
    let mut c = Controller::new(cfg).unwrap();
    c.set_goal_set(
        &Belief::uniform(goals.iter().map(|(id, _, _)| Goal::new("reach", id))).unwrap(),
    );
    let mut state = scene();
    state.objects = goals
        .iter()
        .map(|(id, x, y)| ObjectState::at(ObjectId::new(id), Pose::from_position_m(*x, *y, 0.0)))
        .collect();
    (c, state)
}

#[test]
fn a_hand_at_rest_where_a_goal_needs_it_counts_for_that_goal_as_worked_out_by_hand() {
    // Idle input, ticks 10 ms apart: each update after the first multiplies the odds near:far
    // by exp(30 · 0.01) = e^0.3; ten ticks make nine updates.
    let (mut c, state) = resting([("near", 0.0, 0.03), ("far", 1.0, 0.0)]);
    for k in 0..10 {
        let cmd = c.tick(&input(10 * k, 0.0, 0.0), &state);
        assert!(cmd.belief_updated || k == 0, "tick {k}: {cmd:?}");
    }
    let want = 1.0 / (1.0 + (-9.0 * 0.3_f64).exp());
    let w = weights(&c);
    assert!((w[0] - want).abs() < 1e-9, "{w:?} against {want}");
}

#[test]
fn a_rest_near_no_goal_is_a_pause_and_changes_nothing() {
    let (mut c, state) = resting([("ahead", 1.0, 0.0), ("side", 0.0, 1.0)]);
    for k in 0..20 {
        c.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    let before = weights(&c);
    for k in 20..120 {
        let cmd = c.tick(&input(10 * k, 0.0, 0.0), &state);
        assert!(!cmd.belief_updated);
    }
    assert_eq!(weights(&c), before);
}

#[test]
fn a_human_who_lets_go_while_the_arm_is_assisted_is_not_resting_at_a_goal() {
    // Driving along +x makes `far` confident and assisted; letting go with `near` 3 cm away
    // then says nothing while the arm carries on at α·a_R.
    let (mut c, state) = resting([("near", 0.0, 0.03), ("far", 1.0, 0.0)]);
    let mut k = 0;
    while c.tick(&input(10 * k, 0.1, 0.0), &state).alpha == 0.0 {
        k += 1;
        assert!(k < 200, "assistance never engaged");
    }
    let before = weights(&c);
    for j in 1..50 {
        let cmd = c.tick(&input(10 * (k + j), 0.0, 0.0), &state);
        assert!(cmd.alpha > 0.0 && !cmd.belief_updated, "{cmd:?}");
    }
    assert_eq!(weights(&c), before);
}

#[test]
fn the_map_goal_is_held_until_another_exceeds_it_by_the_margin() {
    // Weights set by new sets (the replace merge), ticks idle so they stay as set.
    let set = |c: &mut Controller, ahead: f64, side: f64| {
        let goals = [
            (Goal::new("reach", "ahead"), ahead),
            (Goal::new("reach", "side"), side),
        ];
        c.set_goal_set(&Belief::from_weights(goals).unwrap());
    };
    let map_after = |c: &mut Controller, t_ms: u64| {
        c.tick(&input(t_ms, 0.0, 0.0), &scene());
        let (i, w) = c.map().unwrap();
        (c.belief().goal(i).unwrap().object.as_str().to_owned(), w)
    };
    let mut cfg = paper_config();
    cfg.observation.map_margin = 0.5;
    let mut held = Controller::new(cfg).unwrap();
    let mut argmax = controller(&["ahead", "side"]);
    for c in [&mut held, &mut argmax] {
        set(c, 0.6, 0.4);
        assert_eq!(map_after(c, 0).0, "ahead");
        // 0.55 against 0.45: the plain argmax moves; held, it waits for 1.5 × 0.45 = 0.675.
        set(c, 0.45, 0.55);
    }
    assert_eq!(map_after(&mut argmax, 10), ("side".to_owned(), 0.55));
    assert_eq!(map_after(&mut held, 10), ("ahead".to_owned(), 0.45));
    assert_eq!(held.map().map(|(i, _)| i), Some(ParticleIndex(0)));
    set(&mut held, 0.42, 0.58);
    assert_eq!(map_after(&mut held, 20).0, "ahead", "0.58 ≤ 1.5 × 0.42");
    set(&mut held, 0.38, 0.62);
    assert_eq!(map_after(&mut held, 30), ("side".to_owned(), 0.62));
    // Held now is "side": a set without it starts from the argmax again.
    held.set_goal_set(&Belief::uniform([Goal::new("reach", "behind")]).unwrap());
    assert_eq!(map_after(&mut held, 40).0, "behind");
}

#[test]
fn turning_the_hand_alone_says_nothing_on_the_linear_sub_space() {
    let state = scene();
    let mut c = controller(&["ahead", "side"]);
    for k in 0..20 {
        c.tick(&input(10 * k, 0.1, 0.0), &state);
    }
    let before = weights(&c);
    // Only a tilt: the smoothed input's linear part is the fading tail of the motion before.
    for k in 20..60 {
        let mut i = input(10 * k, 0.0, 0.0);
        i.twist.angular_rad_per_s = nalgebra::Vector3::new(1.0, 0.0, 0.0);
        let cmd = c.tick(&i, &state);
        assert!(!cmd.belief_updated, "tick {k}");
    }
    assert_eq!(weights(&c), before);
    // Moving again counts again.
    assert!(c.tick(&input(600, 0.1, 0.0), &state).belief_updated);
}

#[test]
fn a_plan_holding_the_hand_at_a_waypoint_gives_no_linear_evidence() {
    // "ahead" has a plan whose first waypoint is where the hand is, with a quarter turn to
    // make there: its action only keeps the hand in place while the turn is made.
    let state = scene();
    let mut c = controller(&["ahead", "side"]);
    let mut turn = Waypoint::world(0.004, 0.0, 0.0);
    turn.orientation = Some(nalgebra::UnitQuaternion::from_euler_angles(
        std::f64::consts::FRAC_PI_2,
        0.0,
        0.0,
    ));
    let plan = Plan::new(vec![turn, Waypoint::world(1.0, 0.0, 0.0)]).unwrap();
    c.set_plan(&Goal::new("reach", "ahead"), Some(plan))
        .unwrap();
    // The human drifts away from "ahead" by a few millimetres per second: against the
    // plan's station-keeping, but that is no evidence about the goal.
    for k in 0..50 {
        c.tick(&input(10 * k, -0.005, 0.0), &state);
    }
    assert!(c.holds_position(ParticleIndex(0)));
    assert!(
        c.assistive_action(ParticleIndex(0))
            .unwrap()
            .linear_m_per_s
            .x
            > 0.0,
        "it still steers"
    );
    assert_eq!(c.evidence_cosine(ParticleIndex(0)), None);
    let w = weights(&c);
    // "side" is orthogonal to the drift (cosine 0): the two stay as they were.
    assert!((w[0] - w[1]).abs() < 1e-9, "{w:?}");
}
