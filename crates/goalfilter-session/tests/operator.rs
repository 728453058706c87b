//! The simulated operator's styles: one axis at a time (a joystick with mode switching),
//! pauses, and changes of mind. Pausing or changing its mind, it still gets the kitchen's
//! first task done, more slowly; one axis at a time it gets the first goals done but not the
//! whole task (the door's arc, driven one axis at a time, is slow enough that it gives a goal
//! up).

#![allow(
    clippy::large_types_passed_by_value,
    reason = "the helpers take an operator's configuration as the tests write it, by value"
)]

use std::time::Duration;

use goalfilter_core::{DeviceView, Goal, Gripper, GroundTruth, HumanInput, InputDevice};
use goalfilter_session::{Condition, SessionConfig, Summary, virtual_session};
use goalfilter_sim::{OperatorConfig, SimulatedOperator, World, builtin_scenario, builtin_scene};
use goalfilter_skills::SkillLibrary;
use nalgebra::Vector3;

/// Wraps the operator to keep every input it gives, the goals it pursued, in turn, and where
/// the hand was at each input.
struct Watched(
    SimulatedOperator,
    Vec<HumanInput>,
    Vec<Goal>,
    Vec<Vector3<f64>>,
);

impl InputDevice<World> for Watched {
    fn name(&self) -> &'static str {
        "watched"
    }

    fn poll(&mut self, view: &DeviceView<'_, World>) -> Option<HumanInput> {
        let input = self.0.poll(view);
        if input.is_some() {
            self.3.push(view.world.world_from_ee().position_m);
        }
        self.1.extend(input);
        if let Some(g) = self.0.true_goal()
            && self.2.last() != Some(g)
        {
            self.2.push(g.clone());
        }
        input
    }

    fn finished(&self) -> bool {
        self.0.finished()
    }
}

impl GroundTruth for Watched {
    fn succeeded(&self) -> Option<bool> {
        Some(self.0.succeeded())
    }

    fn goals_done(&self) -> Option<usize> {
        Some(self.0.done.len())
    }
}

fn teleop(cfg: OperatorConfig) -> (Summary, Vec<HumanInput>) {
    let (summary, inputs, _) = pursue(cfg);
    (summary, inputs)
}

fn pursue(cfg: OperatorConfig) -> (Summary, Vec<HumanInput>, Vec<Goal>) {
    let (summary, device) = run_teleop(cfg);
    (summary, device.1, device.2)
}

/// The kitchen's first task under teleoperation, with the operator as it ended.
fn run_teleop(cfg: OperatorConfig) -> (Summary, Watched) {
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    run_in("kitchen", goals, cfg)
}

/// `goals` in a built-in scene under teleoperation, for at most two minutes.
fn run_in(scene: &str, goals: Vec<Goal>, cfg: OperatorConfig) -> (Summary, Watched) {
    let mut session = virtual_session(
        builtin_scene(scene).unwrap(),
        Condition::Teleop,
        SessionConfig::default(),
        SkillLibrary::in_memory().unwrap(),
        Duration::from_secs(2),
    )
    .unwrap();
    let mut device = Watched(
        SimulatedOperator::new(goals, cfg),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let summary = goalfilter_session::run_virtual(
        &mut session,
        &mut device,
        Duration::from_millis(10),
        Duration::from_mins(2),
    )
    .unwrap();
    (summary, device)
}

#[test]
fn one_axis_at_a_time_moves_one_axis_at_a_time_and_gets_goals_done() {
    let (free, _) = teleop(OperatorConfig::default());
    let (one, inputs) = teleop(OperatorConfig {
        one_axis: true,
        ..OperatorConfig::default()
    });
    assert!(free.success, "{free:?}");
    assert!(one.goals_completed >= 2, "{one:?}");
    for i in &inputs {
        let t = i.twist;
        let moving = t
            .linear_m_per_s
            .iter()
            .chain(t.angular_rad_per_s.iter())
            .filter(|v| **v != 0.0)
            .count();
        assert!(moving <= 1, "{t:?}");
    }
    assert!(one.total_time_s > free.total_time_s, "{one:?}\n{free:?}");
}

#[test]
fn pauses_add_time_without_input() {
    let (calm, _) = teleop(OperatorConfig::default());
    let (pausing, _) = teleop(OperatorConfig {
        pause_rate_per_s: 0.3,
        ..OperatorConfig::default()
    });
    assert!(pausing.success, "{pausing:?}");
    let idle = |s: &Summary| s.total_time_s - s.control_time_s;
    assert!(idle(&pausing) > idle(&calm) + 2.0, "{pausing:?}\n{calm:?}");
}

#[test]
fn changing_its_mind_it_heads_for_the_next_goal_goes_back_and_still_finishes() {
    let (calm, _, calm_goals) = pursue(OperatorConfig::default());
    let (fickle, _, goals) = pursue(OperatorConfig {
        switch_rate_per_s: 0.2,
        ..OperatorConfig::default()
    });
    let task = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    assert_eq!(
        calm_goals, task,
        "without changes of mind, the task in order"
    );
    assert!(fickle.success, "{fickle:?} {goals:?}");
    assert!(
        goals.len() > task.len(),
        "never changed its mind: {goals:?}"
    );
    // Every change of mind is to the next goal and back: the goals pursued, with each
    // detour removed, are the task in order.
    let mut kept: Vec<Goal> = Vec::new();
    for g in goals {
        if kept.len() >= 2 && kept[kept.len() - 2] == g {
            kept.pop();
        } else {
            kept.push(g);
        }
    }
    assert_eq!(kept, task);
    assert!(
        fickle.total_time_s > calm.total_time_s,
        "{fickle:?}\n{calm:?}"
    );
}

#[test]
fn moving_on_once_the_effect_holds_ends_each_goal_sooner_and_still_finishes() {
    let timings = |moves_on: bool| {
        let (summary, device) = run_teleop(OperatorConfig {
            moves_on,
            ..OperatorConfig::default()
        });
        assert!(summary.success, "moves_on {moves_on}: {summary:?}");
        (summary, device.0.done)
    };
    let (whole, whole_done) = timings(false);
    let (chained, chained_done) = timings(true);
    assert_eq!(whole_done.len(), chained_done.len());
    // The first goal (open the oven) ends when the door is open, not after the hand has
    // withdrawn to where the scripted way ended.
    assert!(
        chained_done[0].1 + Duration::from_millis(500) < whole_done[0].1,
        "{chained_done:?}\n{whole_done:?}"
    );
    assert!(
        chained.total_time_s + 2.0 < whole.total_time_s,
        "{chained:?}\n{whole:?}"
    );
}

#[test]
fn a_goal_ending_in_a_release_is_over_the_moment_the_gripper_opens() {
    // The kitchen's first task: open(oven) ends when its handle is let go, place(bread, oven)
    // when the bread is. (A pick ends later, when the bread is lifted: its predicate says so.)
    let (summary, device) = run_teleop(OperatorConfig::default());
    assert!(summary.success, "{summary:?}");
    let releases: Vec<Duration> = device
        .1
        .windows(2)
        .filter(|w| w[0].gripper == Gripper::Closed && w[1].gripper == Gripper::Open)
        .map(|w| w[1].t)
        .collect();
    for (goal, at) in &device.0.done {
        if goal.action.as_str() == "open" || goal.action.as_str() == "place" {
            let release = releases.iter().rev().find(|r| *r <= at).unwrap();
            let after = at.saturating_sub(*release);
            assert!(
                after <= Duration::from_millis(20),
                "{goal}: {after:?} after the release"
            );
        }
    }
}

/// A quick operator who sees late (0.2 m/s, 0.3 s): its P law overshoots the spot.
fn quick_and_late(grips_at_rest: bool) -> OperatorConfig {
    OperatorConfig {
        speed_m_per_s: 0.2,
        perception_delay: Duration::from_millis(300),
        trusts: false,
        grips_at_rest,
        repicks: 0,
        ..OperatorConfig::default()
    }
}

fn stack_red_on_blue() -> Vec<Goal> {
    builtin_scenario("storage").unwrap().tasks[1].goals.clone()
}

#[test]
fn it_grasps_and_lets_go_only_with_the_hand_at_rest_so_a_quick_operator_stacks_the_block() {
    let (summary, device) = run_in("storage", stack_red_on_blue(), quick_and_late(true));
    assert!(summary.success, "{summary:?} {:?}", device.0.given_up);
    // Each change of the gripper comes after 0.1 s in which the hand moved less than 2 mm
    // (inputs every 10 ms; it waits until it sees 1 mm in 0.1 s, a perception delay late).
    let mut changes = 0;
    for i in 1..device.1.len() {
        if device.1[i].gripper != device.1[i - 1].gripper {
            changes += 1;
            let back = i.saturating_sub(10);
            let moved = (device.3[i] - device.3[back]).norm();
            assert!(moved < 2e-3, "moved {moved} m before the change at {i}");
        }
    }
    assert_eq!(changes, 2, "a grasp and a release");
    // Letting go on the fly, the same operator drops the block past the blue one.
    let (hasty, device) = run_in("storage", stack_red_on_blue(), quick_and_late(false));
    assert!(!hasty.success, "{hasty:?} {:?}", device.0.done);
}

#[test]
fn a_goal_that_needs_the_object_in_hand_starts_by_picking_it_up() {
    // Stacking the red block when it is on the table: a pick first, then the stack.
    let stack = stack_red_on_blue()[1].clone();
    let (summary, device) = run_in("storage", vec![stack.clone()], OperatorConfig::default());
    assert!(summary.success, "{summary:?}");
    let done: Vec<Goal> = device.0.done.iter().map(|(g, _)| g.clone()).collect();
    assert_eq!(done, vec![Goal::new("pick", "block_red"), stack.clone()]);
    assert_eq!(device.2, done, "its true goal is the pick while it picks");
    // Without picking things up again it does not get the stack done.
    let (summary, _) = run_in(
        "storage",
        vec![stack],
        OperatorConfig {
            repicks: 0,
            give_up_after: Duration::from_secs(10),
            ..OperatorConfig::default()
        },
    );
    assert!(!summary.success, "{summary:?}");
}

/// The kitchen, and an operator for `goals` that lets go at every chance, without direction
/// noise (which would make an arm carrying on its way look astray).
fn eager_to_let_go(goals: &[Goal]) -> (goalfilter_sim::World, SimulatedOperator) {
    let world = goalfilter_sim::World::new(
        builtin_scene("kitchen").unwrap(),
        goalfilter_sim::SimConfig::default(),
    );
    let cfg = OperatorConfig {
        trust_rate_per_s: 1000.0,
        fine_trust_rate_per_s: 1000.0,
        noise: 0.0,
        ..OperatorConfig::default()
    };
    (world, SimulatedOperator::new(goals.iter().cloned(), cfg))
}

#[test]
fn control_time_splits_into_travel_fine_alignment_and_doors_and_only_a_wrong_pull_is_corrected() {
    use goalfilter_core::ControlPhase;
    use goalfilter_session::run_virtual;
    // The oven task under teleoperation: every driven step has one phase, a door is driven by
    // its handle, and an arm that only ever does what the stick says is never corrected.
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let mut session = virtual_session(
        builtin_scene("kitchen").unwrap(),
        Condition::Teleop,
        SessionConfig::default(),
        SkillLibrary::in_memory().unwrap(),
        Duration::from_secs(2),
    )
    .unwrap();
    let mut operator = SimulatedOperator::new(goals.clone(), OperatorConfig::default());
    let period = Duration::from_millis(10);
    let s = run_virtual(&mut session, &mut operator, period, Duration::from_mins(2)).unwrap();
    assert!(s.success);
    let p = s
        .control_by_phase
        .expect("a simulated operator knows its phase");
    let sum = p.travel_s + p.fine_s + p.articulated_s + p.correction_s;
    assert!(
        (sum - s.control_time_s).abs() < 1e-9,
        "{p:?} against {}",
        s.control_time_s
    );
    assert!(
        p.travel_s > 1.0 && p.fine_s > 0.5 && p.articulated_s > 0.5,
        "{p:?}"
    );
    assert_eq!(p.correction_s, 0.0);

    // By hand: an operator that lets go at every chance, and an arm that, let go, carries on
    // the way the stick last pushed it, or moves back against it. Going astray, it takes over
    // and is correcting until the arm moves its way again (here: as the stick says), and it
    // trusts the arm less; carried on its way, it trusts it more and corrects nothing.
    let by_hand = |astray: bool| {
        let (world, mut operator) = eager_to_let_go(&goals);
        let (mut pushed, mut arm) = (goalfilter_core::Twist::ZERO, goalfilter_core::Twist::ZERO);
        let mut seen = Vec::new();
        for k in 0..1000u32 {
            let view = DeviceView {
                now: period * k,
                world: &world,
                arm_twist: arm,
                offer: None,
            };
            let input = operator.poll(&view).unwrap();
            if input.twist.linear_m_per_s.norm() > 1e-3 {
                pushed = input.twist;
                seen.push(operator.control_phase().unwrap());
                arm = input.twist;
            } else {
                let sign = if astray { -1.0 } else { 1.0 };
                arm = goalfilter_core::Twist {
                    linear_m_per_s: sign * pushed.linear_m_per_s,
                    angular_rad_per_s: pushed.angular_rad_per_s,
                };
            }
        }
        (seen, operator.trust())
    };
    let (seen, astray_trust) = by_hand(true);
    let corrected = seen
        .iter()
        .filter(|&&p| p == ControlPhase::Correction)
        .count();
    assert!(corrected > 0, "never corrected: {seen:?}");
    assert!(
        corrected < seen.len(),
        "a correction ends once the arm moves its way: {seen:?}"
    );
    assert!(
        astray_trust < 0.1,
        "an arm that keeps going astray is not trusted: {astray_trust}"
    );
    let (seen, trust) = by_hand(false);
    // Only where its way turns (a waypoint it cannot reach, the hand being held still here, is
    // passed by) does the arm carrying on the old way look astray.
    let corrected_carrying_on = seen
        .iter()
        .filter(|&&p| p == ControlPhase::Correction)
        .count();
    assert!(4 * corrected_carrying_on < corrected, "{seen:?}");
    // Carrying on as fast as it would go itself, the arm is watched until the way turns (the
    // hand here never moves, so that is when it passes a waypoint by): trust rises through
    // the holds and falls at each turn, and ends well above the astray arm's.
    assert!(
        trust > 0.3 && trust > 4.0 * astray_trust,
        "an arm that carries on is trusted more: {trust} against {astray_trust}"
    );
}

/// Trust follows the arm's pace: let go, an arm that carries on toward where the operator was
/// heading (what its last push aimed at, under its own proportional law) as fast as it would
/// have, earns trust; one that goes the same way at a tenth of that speed loses it.
#[test]
fn an_arm_that_crawls_on_is_trusted_less_than_one_that_keeps_pace() {
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let period = Duration::from_millis(10);
    let trust_after = |share: f64| {
        let (mut world, mut operator) = eager_to_let_go(&goals);
        let gain = operator.cfg.gain_per_s;
        let mut arm = goalfilter_core::Twist::ZERO;
        let mut aim: Option<Vector3<f64>> = None;
        let mut pushed = Vector3::zeros();
        for k in 0..1000u32 {
            let view = DeviceView {
                now: period * k,
                world: &world,
                arm_twist: arm,
                offer: None,
            };
            let input = operator.poll(&view).unwrap();
            let ee = world.world_from_ee().position_m;
            if input.twist.linear_m_per_s.norm() > 1e-3 {
                pushed = input.twist.linear_m_per_s;
                aim = None;
                arm = input.twist;
            } else {
                let at = *aim.get_or_insert(ee + pushed / gain);
                let way = (at - ee) * gain;
                let speed = way.norm().min(pushed.norm());
                arm = goalfilter_core::Twist {
                    linear_m_per_s: way.normalize() * speed * share,
                    angular_rad_per_s: Vector3::zeros(),
                };
                if !arm.is_finite() {
                    arm = goalfilter_core::Twist::ZERO;
                }
            }
            world.step(&goalfilter_core::RobotCommand {
                twist: arm,
                gripper: input.gripper,
            });
        }
        operator.trust()
    };
    let (quick, crawling) = (trust_after(1.0), trust_after(0.1));
    // Measured: 0.48 keeping pace (it slows as it nears the aim), 0.27 crawling.
    assert!(crawling < 0.4, "a crawling arm: {crawling}");
    assert!(quick > crawling + 0.15, "{quick} against {crawling}");
}

/// Told that the arm would carry on toward the goal it pursues, the operator lets go more
/// often; told of another goal, as often as told nothing.
#[test]
fn an_announcement_of_its_own_goal_makes_it_let_go_more_often() {
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let other = Goal::new("pick", "mug");
    assert_ne!(goals[0], other);
    let period = Duration::from_millis(10);
    let lets_go = |offer: Option<&Goal>| {
        let world = goalfilter_sim::World::new(
            builtin_scene("kitchen").unwrap(),
            goalfilter_sim::SimConfig::default(),
        );
        let mut operator = SimulatedOperator::new(goals.clone(), OperatorConfig::default());
        let (mut driving, mut count) = (false, 0);
        for k in 0..3000u32 {
            let view = DeviceView {
                now: period * k,
                world: &world,
                arm_twist: goalfilter_core::Twist::ZERO,
                offer,
            };
            let input = operator.poll(&view).unwrap();
            let drives = input.twist.linear_m_per_s.norm() > 1e-3;
            count += usize::from(driving && !drives);
            driving = drives;
        }
        count
    };
    let (own, none, elsewhere) = (
        lets_go(Some(&goals[0])),
        lets_go(None),
        lets_go(Some(&other)),
    );
    assert_eq!(
        none, elsewhere,
        "another goal's announcement changes nothing"
    );
    // Measured: 62 let-gos against 41 in 30 s (the hand held still here, so much of the time
    // goes to waiting at waypoints it cannot reach, where it does not let go).
    assert!(4 * own > 5 * none, "{own} against {none}");
}

/// An operator that lets go and watches an arm carry a block back toward the spot it was
/// pulled away from does not let the block go on the way, however long the arm takes: the
/// time it watches is not time stuck short of the spot (it once released a block 6 cm from
/// the block it was to be stacked on because the arm it watched had stopped there).
#[test]
fn watching_the_arm_it_does_not_take_the_spot_as_reached_and_let_the_block_go_short_of_it() {
    use goalfilter_core::{Pose, RobotCommand, Twist};
    let mut world = goalfilter_sim::World::new(
        builtin_scene("storage").unwrap(),
        goalfilter_sim::SimConfig::default(),
    );
    let index = |w: &goalfilter_sim::World, id: &str| {
        w.scene()
            .index_of(&goalfilter_core::ObjectId::new(id))
            .unwrap()
    };
    let (red, blue) = (index(&world, "block_red"), index(&world, "block_blue"));
    let blue_at = world.objects()[blue].world_from_object.position_m;
    // Where the hand lets the red block go: its bottom just above the blue block's top.
    let spot = Vector3::new(blue_at.x, blue_at.y, blue_at.z + 0.025 + 0.025 + 0.005);
    let cfg = OperatorConfig {
        trust_rate_per_s: 1000.0,
        fine_trust_rate_per_s: 1000.0,
        noise: 0.0,
        patience: Duration::from_mins(10),
        ..OperatorConfig::default()
    };
    let goals: Vec<Goal> = ["pick(block_red)", "stack(block_red, block_blue)"]
        .iter()
        .map(|g| g.parse().unwrap())
        .collect();
    let mut operator = SimulatedOperator::new(goals, cfg);
    let period = Duration::from_millis(10);
    let (mut arm, mut pulled, mut watched_s) = (Twist::ZERO, false, 0.0);
    let mut pushed = Twist::ZERO;
    for k in 0..6000u32 {
        let view = DeviceView {
            now: period * k,
            world: &world,
            arm_twist: arm,
            offer: None,
        };
        let input = operator.poll(&view).unwrap();
        let ee = world.world_from_ee().position_m;
        let holds =
            matches!(world.held(), goalfilter_sim::Held::Object { index, .. } if index == red);
        if holds && input.gripper == Gripper::Open {
            let off_m = (ee - spot).norm();
            assert!(off_m < 0.02, "let go {off_m:.3} m from the spot, at {k}");
            assert!(pulled && watched_s > 1.5, "{pulled} {watched_s}");
            return;
        }
        if holds && !pulled && (ee - spot).norm() < 0.02 {
            // Pulled 6 cm back (as a wrong plan would), past where it had come.
            world.teleport_ee(Pose::from_position_m(ee.x - 0.06, ee.y, ee.z));
            pulled = true;
        }
        arm = if input.twist.linear_m_per_s.norm() > 1e-3 {
            pushed = input.twist;
            input.twist
        } else if pulled {
            watched_s += period.as_secs_f64();
            // Let go, the arm creeps back toward the spot at 6 mm/s.
            let v = (spot - ee).normalize() * 0.006;
            Twist::linear(v.x, v.y, v.z)
        } else {
            // Before the pull, let go, it carries on as last pushed.
            pushed
        };
        world.step(&RobotCommand {
            twist: arm,
            gripper: input.gripper,
        });
    }
    panic!("it never let the block go");
}

/// A way that did not do the goal is tried again from where the hand is, as often as it takes,
/// until the operator gives the goal up; it never stands still holding the stick meanwhile.
/// (Pressing a mug, which is no button, never holds.) Until a later version it tried once more
/// only and then waited for the give-up: a press that stopped short of the switch's travel
/// twice left the participant idle for half a minute.
#[test]
fn a_way_that_did_not_do_the_goal_is_tried_again_until_it_gives_up() {
    let cfg = OperatorConfig {
        give_up_after: Duration::from_secs(20),
        pause_rate_per_s: 0.0,
        switch_rate_per_s: 0.0,
        ..OperatorConfig::default()
    };
    let (_, device) = run_in("kitchen", vec!["press(mug)".parse().unwrap()], cfg);
    assert_eq!(device.0.given_up.len(), 1, "it gives the press up");
    let driving_between = |from_s: f64, to_s: f64| {
        device
            .1
            .iter()
            .filter(|i| (from_s..to_s).contains(&i.t.as_secs_f64()))
            .filter(|i| i.twist.linear_m_per_s.norm() > 1e-3)
            .count()
    };
    // Its way down into the mug and back takes a few seconds: by 15 s it has been round more
    // than twice, and it is still driving.
    assert!(driving_between(0.0, 5.0) > 50);
    assert!(
        driving_between(15.0, 19.5) > 50,
        "{}",
        driving_between(15.0, 19.5)
    );
}

/// Over a link with latency (the person's input reaches the arm up to 250 ms late, as over ROS 2
/// on a busy machine) the operator still does the kitchen's first task: having let the oven's
/// handle go, it waits to see the gripper open before it plans its way to the bread. Until a
/// later version it planned that way from a hand still holding the handle, found none, and
/// gave the bread's goals up at once (from 50 ms late on).
#[test]
fn over_a_late_link_it_waits_for_the_gripper_before_its_next_goal() {
    for late_steps in [0, 5, 10, 15, 20, 25] {
        let person = kitchen_task_over_a_link(late_steps);
        assert!(
            person.given_up.is_empty(),
            "{late_steps} steps late: gave up {:?}",
            person.given_up
        );
        assert_eq!(
            person.done.len(),
            4,
            "{late_steps} steps late: {:?}",
            person.done
        );
    }
}

/// The kitchen's first task, the person's input reaching the simulator `late_steps` steps of
/// 10 ms late; the person as it ended (within two minutes).
fn kitchen_task_over_a_link(late_steps: usize) -> SimulatedOperator {
    use goalfilter_core::{RobotCommand, Twist};
    use goalfilter_sim::SimConfig;
    let goals = builtin_scenario("kitchen").unwrap().tasks[0].goals.clone();
    let cfg = OperatorConfig {
        pause_rate_per_s: 0.0,
        switch_rate_per_s: 0.0,
        ..OperatorConfig::default()
    };
    let mut world = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
    let mut person = SimulatedOperator::new(goals, cfg);
    let mut held = RobotCommand {
        twist: Twist::ZERO,
        gripper: Gripper::Open,
    };
    let mut in_flight = std::collections::VecDeque::from(vec![held; late_steps]);
    let dt_s = world.config().step.as_secs_f64();
    let mut last_ee = world.world_from_ee().position_m;
    for _ in 0..12_000 {
        if person.finished() {
            break;
        }
        let ee = world.world_from_ee().position_m;
        let view = DeviceView {
            now: world.time(),
            world: &world,
            arm_twist: Twist {
                linear_m_per_s: (ee - last_ee) / dt_s,
                angular_rad_per_s: Vector3::zeros(),
            },
            offer: None,
        };
        last_ee = ee;
        if let Some(input) = person.poll(&view) {
            held = RobotCommand {
                twist: input.twist,
                gripper: input.gripper,
            };
        }
        in_flight.push_back(held);
        let command = in_flight.pop_front().unwrap();
        world.step(&command);
    }
    person
}
