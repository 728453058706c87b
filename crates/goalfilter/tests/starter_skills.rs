//! The starter skills against the simulator: each script, run in the sandbox on the current
//! state, yields a plan that the core's tracker follows (the test playing the human only presses
//! the gripper button where the plan expects it) until the goal's predicate holds.

use goalfilter_core::{
    Frame, Goal, PerceivedState, PlanTracker, RobotCommand, SceneSource, TrackerConfig,
};
use goalfilter_sim::{SimConfig, Truth, World, builtin_scene, evaluate};
use goalfilter_skills::{Budget, SkillJoint, SkillObject, SkillRunner, SkillScene};

fn skill_scene(world: &World) -> SkillScene {
    let objects = world
        .scene()
        .objects
        .iter()
        .zip(world.objects())
        .map(|(o, r)| SkillObject {
            id: o.id.clone(),
            world_from_object: r.world_from_object,
            size_m: o.size_m,
            affordances: o.affordances,
            joint: o.joint.as_ref().map(|j| SkillJoint {
                kind: j.kind,
                axis: j.axis.into_inner(),
                origin_m: j.origin_m,
                lower: j.lower,
                upper: j.upper,
                value: r.joint_value,
                handle_m: j.handle_at(r.joint_value),
            }),
        })
        .collect();
    SkillScene {
        objects,
        world_from_ee: world.world_from_ee(),
        gripper: world.gripper(),
    }
}

fn script(name: &str) -> String {
    let path = format!("{}/../../skills/{name}.luau", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Runs a starter skill to the end of its plan and returns whether the goal then holds.
fn run(world: &mut World, runner: &SkillRunner, skill: &str, goal: &str) -> Truth {
    let goal: Goal = goal.parse().unwrap();
    let plan = runner
        .plan(skill, &script(skill), &goal, &skill_scene(world))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut tracker = PlanTracker::new();
    tracker.set_plan(Some(plan.clone()));
    let cfg = TrackerConfig::default();
    let mut perceived = PerceivedState::default();
    let mut gripper = world.gripper();
    for _ in 0..6_000 {
        world.perceive(&mut perceived);
        if tracker.is_finished() {
            break;
        }
        // The human presses the button when the arm is where the plan expects it.
        if let Some(w) = plan.waypoints().get(tracker.current_waypoint()) {
            let world_from_frame = match &w.frame {
                Frame::World => goalfilter_core::Pose::IDENTITY,
                Frame::Object(id) => {
                    perceived
                        .objects
                        .iter()
                        .find(|o| &o.id == id)
                        .unwrap()
                        .world_from_object
                }
            };
            let at = (world_from_frame.transform_point_m(&w.position_m)
                - perceived.robot.world_from_ee.position_m)
                .norm();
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
        "{skill} for {goal}: stuck at waypoint {} of {}",
        tracker.current_waypoint(),
        plan.waypoints().len()
    );
    evaluate(world, &goal)
}

#[test]
fn the_starter_skills_achieve_their_goals_in_the_simulator() {
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let mut kitchen = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
    for (skill, goal) in [
        ("open_hinged", "open(oven)"),
        ("pick", "pick(bread)"),
        ("place", "place(bread, oven)"),
        ("close_hinged", "close(oven)"),
        ("open_hinged", "open(microwave)"),
        ("pick", "pick(mug)"),
        ("place", "place(mug, plate)"),
        ("close_hinged", "close(microwave)"),
        ("pick", "pick(sponge)"),
        ("wipe", "wipe(sponge, plate)"),
        ("place", "place(sponge, microwave)"),
        ("pick", "pick(coffee_pot)"),
        ("pour", "pour(coffee_pot, mug)"),
    ] {
        assert_eq!(
            run(&mut kitchen, &runner, skill, goal),
            Truth::Holds,
            "kitchen: {skill} for {goal}"
        );
    }
    let mut storage = World::new(builtin_scene("storage").unwrap(), SimConfig::default());
    for (skill, goal) in [
        ("open_drawer", "open(drawer)"),
        ("pick", "pick(block_red)"),
        ("place", "place(block_red, drawer)"),
        ("close_drawer", "close(drawer)"),
        ("open_hinged", "open(cabinet)"),
        ("close_hinged", "close(cabinet)"),
    ] {
        assert_eq!(
            run(&mut storage, &runner, skill, goal),
            Truth::Holds,
            "storage: {skill} for {goal}"
        );
    }
}
