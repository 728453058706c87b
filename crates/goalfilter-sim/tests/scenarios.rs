//! Every task of every built-in scenario can be done in the simulator: the scripted operator's
//! hand-written waypoint script for each verb drives the end effector, and after each goal the
//! goal's predicate must hold (and must not have held before).

use goalfilter_sim::{
    BUILTINS, ScriptedOperator, SimConfig, Truth, World, builtin_scenario, builtin_scene, evaluate,
};

#[test]
fn a_scripted_operator_achieves_every_task_of_every_builtin_scenario() {
    for b in BUILTINS {
        let scene = builtin_scene(b.name).unwrap();
        let scenario = builtin_scenario(b.name).unwrap();
        let mut op = ScriptedOperator::new(World::new(scene, SimConfig::default()));
        for task in &scenario.tasks {
            for goal in &task.goals {
                assert_ne!(
                    evaluate(&op.world, goal),
                    Truth::Holds,
                    "{}: {goal} held before its script",
                    b.name
                );
                op.achieve(goal)
                    .unwrap_or_else(|e| panic!("{}: {e}", b.name));
                assert_eq!(
                    evaluate(&op.world, goal),
                    Truth::Holds,
                    "{}: task {:?}: {goal} does not hold",
                    b.name,
                    task.name
                );
            }
        }
    }
}

#[test]
fn a_block_grasped_off_centre_is_put_down_by_the_block_not_the_hand() {
    use goalfilter_core::{Gripper, ObjectId, Pose, RobotCommand, Twist};
    let mut world = World::new(builtin_scene("storage").unwrap(), SimConfig::default());
    let index = |w: &World, id: &str| w.scene().index_of(&ObjectId::new(id)).unwrap();
    let (red, blue) = (index(&world, "block_red"), index(&world, "block_blue"));
    let red_at = world.objects()[red].world_from_object.position_m;
    // Grasped 2.1 cm above its centre, as a hand that stopped short of it does.
    world.teleport_ee(Pose::from_position_m(red_at.x, red_at.y, red_at.z + 0.021));
    world.step(&RobotCommand {
        twist: Twist::ZERO,
        gripper: Gripper::Closed,
    });
    let mut op = ScriptedOperator::new(world);
    op.start_trace(0);
    op.achieve(&"stack(block_red, block_blue)".parse().unwrap())
        .unwrap();
    let trace = op.take_trace();
    let release = trace
        .iter()
        .find(|s| s.gripper == Gripper::Open)
        .expect("it lets go");
    let blue_top = op.world.objects()[blue].world_from_object.position_m.z + 0.025;
    let red_z = op.world.objects()[red].world_from_object.position_m.z;
    assert_eq!(
        evaluate(&op.world, &"stack(block_red, block_blue)".parse().unwrap()),
        Truth::Holds
    );
    assert!((red_z - (blue_top + 0.025)).abs() < 1e-9, "{red_z}");
    // It let go with the block's bottom 5 mm above the blue block's top, the hand 2.1 cm higher
    // than for a block held at its centre (which would have sunk the block 1.6 cm into the
    // blue one).
    let release_z = release.world_from_ee.position_m.z;
    assert!(
        (release_z - (blue_top + 0.025 + 0.005 + 0.021)).abs() < 0.006,
        "let go at {release_z}"
    );
}

#[test]
fn a_script_for_a_goal_it_cannot_do_says_why() {
    let mut op = ScriptedOperator::new(World::new(
        builtin_scene("kitchen").unwrap(),
        SimConfig::default(),
    ));
    for (text, want) in [
        ("water(plant)", "no object \"plant\""),
        ("sing(oven)", "no script for the verb \"sing\""),
        ("open(mug)", "no joint"),
    ] {
        let e = op.achieve(&text.parse().unwrap()).unwrap_err().to_string();
        assert!(e.contains(want), "{text}: {e}");
    }
}
