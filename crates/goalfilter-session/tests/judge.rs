//! The core's `GoalJudge`, which judges goals on perceived state alone, agrees with the
//! simulator's predicates, which read its internals, at every step of every task of every
//! built-in scene, for every goal of the nine verbs on every object (and target), and on what
//! every object rests on or in.

use std::time::Duration;

use goalfilter_core::judge::{GoalJudge, JudgeConfig, Truth, Verb};
use goalfilter_core::{Goal, PerceivedState, SceneSource};
use goalfilter_session::{Condition, SessionConfig, virtual_session};
use goalfilter_sim::{
    BUILTINS, OperatorConfig, SimulatedOperator, builtin_scenario, builtin_scene, evaluate,
};
use goalfilter_skills::{SkillLibrary, load_starter_skills};

const PERIOD: Duration = Duration::from_millis(10);

/// Every goal of the nine verbs over the scene's objects: one-object verbs on each object,
/// targeted verbs on each ordered pair.
fn every_goal(ids: &[String]) -> Vec<Goal> {
    let mut goals = Vec::new();
    for verb in Verb::ALL {
        for o in ids {
            if verb.needs_target() {
                for t in ids.iter().filter(|t| *t != o) {
                    goals.push(format!("{}({o}, {t})", verb.as_str()).parse().unwrap());
                }
            } else {
                goals.push(format!("{}({o})", verb.as_str()).parse().unwrap());
                if verb == Verb::Wipe {
                    for t in ids.iter().filter(|t| *t != o) {
                        goals.push(format!("wipe({o}, {t})").parse().unwrap());
                    }
                }
            }
        }
    }
    goals
}

fn same(a: &Truth, b: &Truth) -> bool {
    matches!(
        (a, b),
        (Truth::Holds, Truth::Holds)
            | (Truth::DoesNotHold, Truth::DoesNotHold)
            | (Truth::Unknown(_), Truth::Unknown(_))
    )
}

#[test]
fn the_judge_on_perceived_state_agrees_with_the_simulator_at_every_step() {
    let (mut steps, mut checked, mut held_true) = (0usize, 0usize, 0usize);
    let mut disagreements: Vec<String> = Vec::new();
    for builtin in BUILTINS {
        let scene = builtin_scene(builtin.name).unwrap();
        let ids: Vec<String> = scene.objects.iter().map(|o| o.id.to_string()).collect();
        let goals = every_goal(&ids);
        let tasks = builtin_scenario(builtin.name).unwrap().tasks;
        // Assisted, with a participant driving freely; unassisted, one axis at a time and
        // changing their mind now and then.
        let runs = tasks.iter().enumerate().flat_map(|(k, task)| {
            [
                (k, task, Condition::OursPlus, OperatorConfig::default()),
                (
                    k,
                    task,
                    Condition::Teleop,
                    OperatorConfig {
                        one_axis: true,
                        switch_rate_per_s: 0.2,
                        ..OperatorConfig::default()
                    },
                ),
            ]
        });
        for (k, task, condition, operator_cfg) in runs {
            let mut library = SkillLibrary::in_memory().unwrap();
            load_starter_skills(&mut library, 0).unwrap();
            let mut session = virtual_session(
                scene.clone(),
                condition,
                SessionConfig::default(),
                library,
                Duration::from_secs(2),
            )
            .unwrap();
            let mut operator = SimulatedOperator::new(
                task.goals.clone(),
                OperatorConfig {
                    seed: k as u64 + 1,
                    ..operator_cfg
                },
            );
            let mut judge = GoalJudge::new(JudgeConfig::default());
            let mut perceived = PerceivedState::default();
            let mut first = true;
            let mut watch = |world: &goalfilter_sim::World| {
                world.perceive(std::time::Duration::ZERO, &mut perceived);
                judge.observe(&perceived, if first { Duration::ZERO } else { PERIOD });
                first = false;
                steps += 1;
                for (i, runtime) in world.objects().iter().enumerate() {
                    if judge.support(i) != runtime.support && disagreements.len() < 10 {
                        disagreements.push(format!(
                            "{} task {k} step {steps}: {} rests on {:?} for the judge, {:?} for the simulator",
                            builtin.name,
                            world.scene().objects[i].id,
                            judge.support(i),
                            runtime.support
                        ));
                    }
                }
                for goal in &goals {
                    let (ours, sim) = (judge.evaluate(&perceived, goal), evaluate(world, goal));
                    checked += 1;
                    held_true += usize::from(sim == Truth::Holds);
                    if !same(&ours, &sim) && disagreements.len() < 10 {
                        disagreements.push(format!(
                            "{} task {k} step {steps}: {goal}: judge {ours:?}, simulator {sim:?}",
                            builtin.name
                        ));
                    }
                }
            };
            // The scene as it starts (the session's first steps, waiting for its first goal
            // set, move nothing), then every step.
            watch(session.world());
            let summary = goalfilter_session::run(
                &mut session,
                &mut operator,
                PERIOD,
                Duration::from_secs(90),
                &mut goalfilter_session::CountingClock::default(),
                &mut |_, _, session| watch(session.world()),
            )
            .unwrap();
            assert!(
                summary.goals_completed > 0,
                "{} task {k}: {summary:?}",
                builtin.name
            );
        }
    }
    eprintln!("{steps} steps, {checked} judgements, {held_true} of them holding");
    assert!(disagreements.is_empty(), "{disagreements:#?}");
    assert!(steps > 0 && checked > 0 && held_true > 0);
}
