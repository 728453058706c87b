//! The built-in proposer on the built-in scenes: walking each scenario's first task, the next goal
//! is always in the proposed set, and a goal just completed loses its weight.

use std::time::Duration;

use goalfilter_core::{
    Belief, CoverageConfig, History, HistoryEvent, ProposalContext, Stopping, run_transition,
};
use goalfilter_llm::{BuiltinProposer, SceneCanonicaliser};
use goalfilter_sim::{
    BUILTINS, ScriptedOperator, SimConfig, World, builtin_scenario, builtin_scene, describe, facts,
};

fn propose(world: &World, history: &History, seed: u64) -> Belief {
    propose_with(world, history, seed, &CoverageConfig::default())
}

fn propose_with(world: &World, history: &History, seed: u64, cfg: &CoverageConfig) -> Belief {
    let facts = facts(world);
    let description = describe(world);
    let current = Belief::default();
    let context = ProposalContext {
        description: &description,
        facts: &facts,
        history,
        current: &current,
        none_aligned: false,
        now: Duration::from_mins(10),
        seed,
    };
    let outcome = run_transition(
        &mut BuiltinProposer::default(),
        &context,
        cfg,
        &SceneCanonicaliser::new(&facts),
    );
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    outcome.set.prior
}

/// Walking each scenario's first task, the next goal is proposed: always when the transition
/// samples plenty (200 proposals, no early stop), and in most transitions under the paper's
/// Good–Turing stop, which ends as soon as no goal was seen only once. The built-in proposer reads
/// flags, not labels, so after the oven opens every graspable object is an equally likely next
/// pick; a transition that stops after 30-odd samples can miss one of six.
#[test]
fn the_next_goal_of_every_first_task_is_proposed() {
    let plenty = CoverageConfig {
        stopping: Stopping::Fixed { samples: 200 },
        max_samples: 200,
        ..CoverageConfig::default()
    };
    for b in BUILTINS {
        let scenario = builtin_scenario(b.name).unwrap();
        let mut op = ScriptedOperator::new(World::new(
            builtin_scene(b.name).unwrap(),
            SimConfig::default(),
        ));
        let mut history = History::default();
        for (k, goal) in scenario.tasks[0].goals.iter().enumerate() {
            let set = propose_with(&op.world, &history, 1, &plenty);
            let names: Vec<String> = set.goals().iter().map(ToString::to_string).collect();
            assert!(
                set.position(goal).is_some(),
                "{}: step {k}: {goal} not in {names:?}",
                b.name
            );
            let hits = (1..=10)
                .filter(|&seed| propose(&op.world, &history, seed).position(goal).is_some())
                .count();
            assert!(
                hits >= 7,
                "{}: step {k}: {goal} proposed in only {hits} of 10 transitions",
                b.name
            );
            op.achieve(goal).unwrap();
            history.push(HistoryEvent::Completed {
                goal: goal.clone(),
                t: Duration::from_secs(k as u64),
            });
        }
    }
}

#[test]
fn a_completed_goal_and_a_rejected_one_lose_weight() {
    let world = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
    let open_oven: goalfilter_core::Goal = "open(oven)".parse().unwrap();
    let before = propose(&world, &History::default(), 5);
    let w_before = before.weight(before.position(&open_oven).unwrap()).unwrap();
    let mut history = History::default();
    history.push(HistoryEvent::Completed {
        goal: open_oven.clone(),
        t: Duration::from_secs(1),
    });
    let after = propose(&world, &history, 5);
    let w_after = after
        .position(&open_oven)
        .and_then(|i| after.weight(i))
        .unwrap_or(0.0);
    assert!(w_after < 0.5 * w_before, "{w_before} → {w_after}");
    let mut history = History::default();
    history.push(HistoryEvent::Rejected {
        goal: open_oven.clone(),
        t: Duration::from_secs(590),
    });
    let rejected = propose(&world, &history, 5);
    let w_rejected = rejected
        .position(&open_oven)
        .and_then(|i| rejected.weight(i))
        .unwrap_or(0.0);
    assert!(
        w_rejected < 0.6 * w_before,
        "rejected 10 s ago: {w_before} → {w_rejected}"
    );
}

#[test]
fn a_rejected_goal_keeps_its_weight_times_the_rejected_factor_for_a_while() {
    let world = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
    let open_oven: goalfilter_core::Goal = "open(oven)".parse().unwrap();
    let facts = facts(&world);
    let current = Belief::default();
    let weight_at = |history: &History, now: Duration| {
        let context = ProposalContext {
            description: "",
            facts: &facts,
            history,
            current: &current,
            none_aligned: false,
            now,
            seed: 1,
        };
        let table = BuiltinProposer::default().distribution(&context);
        table.iter().find(|(g, _)| *g == open_oven).map(|(_, w)| *w)
    };
    let before = weight_at(&History::default(), Duration::from_mins(10)).unwrap();
    let mut history = History::default();
    history.push(HistoryEvent::Rejected {
        goal: open_oven.clone(),
        t: Duration::from_secs(590),
    });
    let cfg = goalfilter_llm::BuiltinConfig::default();
    let soon = weight_at(&history, Duration::from_mins(10)).unwrap();
    assert!(
        (soon - cfg.rejected_factor * before).abs() < 1e-12,
        "{before} → {soon}"
    );
    let later = weight_at(&history, Duration::from_secs(590) + cfg.rejected_for * 2).unwrap();
    assert!((later - before).abs() < 1e-12, "{before} → {later}");
}

#[test]
fn the_same_seed_gives_the_same_set() {
    let world = World::new(builtin_scene("storage").unwrap(), SimConfig::default());
    let history = History::default();
    assert_eq!(propose(&world, &history, 9), propose(&world, &history, 9));
}
