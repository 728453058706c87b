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
