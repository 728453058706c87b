//! Shared by the skill tests: following a plan in the simulator with the core's tracker, and
//! recording a scripted demonstration.
#![allow(dead_code, unreachable_pub)]

use goalfilter_core::compress::CompressionConfig;
use goalfilter_core::{
    Frame, Goal, PerceivedState, Plan, PlanTracker, Pose, RobotCommand, SceneSource, TrackerConfig,
};
use goalfilter_sim::TraceStep;
use goalfilter_sim::{ScriptedOperator, Truth, World, evaluate};
use goalfilter_skills::{Demonstration, EpisodeSample, Recorder, SkillScene, anchor_of};

/// Follows `plan` with the core's tracker (the test playing the human only presses the gripper
/// button where the plan expects it) and returns whether `goal` then holds.
pub fn follow(world: &mut World, plan: &Plan, goal: &Goal) -> Truth {
    let mut tracker = PlanTracker::new();
    tracker.set_plan(Some(plan.clone()));
    let cfg = TrackerConfig::default();
    let mut perceived = PerceivedState::default();
    let mut gripper = world.gripper();
    for _ in 0..8_000 {
        world.perceive(std::time::Duration::ZERO, &mut perceived);
        if tracker.is_finished() {
            break;
        }
        if let Some(w) = plan.waypoints().get(tracker.current_waypoint()) {
            let world_from_frame = match &w.frame {
                Frame::World => Pose::IDENTITY,
                Frame::Object(id) => {
                    perceived
                        .objects
                        .iter()
                        .find(|o| &o.id == id)
                        .unwrap()
                        .world_from_object
                }
            };
            let ee_m = perceived.robot.world_from_ee.position_m;
            let at = (w.nearest_m(&world_from_frame, &ee_m) - ee_m).norm();
            if let Some(expected) = w.gripper
                && at <= w.tolerance_m
            {
                gripper = expected;
            }
        }
        let a_r = tracker.assistive_action(&perceived, &goal.object, &cfg);
        world.step(&RobotCommand {
            twist: a_r,
            gripper,
        });
    }
    assert!(
        tracker.is_finished(),
        "{goal}: stuck at waypoint {} of {}",
        tracker.current_waypoint(),
        plan.waypoints().len()
    );
    evaluate(world, goal)
}

/// The scripted operator carries `goal` out in `world` while a recorder watches; returns the
/// world afterwards and the compressed demonstration.
pub fn demonstrate(world: World, goal: &Goal) -> (World, Demonstration) {
    let index = world.scene().index_of(anchor_of(goal)).unwrap();
    let mut op = ScriptedOperator::new(world);
    op.start_trace(index);
    op.achieve(goal).unwrap();
    assert_eq!(
        evaluate(&op.world, goal),
        Truth::Holds,
        "the demonstration of {goal}"
    );
    let mut recorder = Recorder::new(goal.clone(), 4096);
    recorder.extend(op.take_trace().iter().map(sample_of));
    let demo = recorder.finish(&CompressionConfig::default()).unwrap();
    (op.world, demo)
}

/// The world as a skill sees it: what the world perceives of itself.
pub fn scene_of(world: &World) -> SkillScene {
    let mut perceived = PerceivedState::default();
    world.perceive(std::time::Duration::ZERO, &mut perceived);
    SkillScene::from_perceived(&perceived)
}

/// One step of the simulator's scripted operator, traced on the goal's anchor object.
pub fn sample_of(s: &TraceStep) -> EpisodeSample {
    EpisodeSample {
        t: s.t,
        world_from_ee: s.world_from_ee,
        gripper: s.gripper,
        human: s.twist,
        world_from_anchor: s.world_from_object,
    }
}
