//! Every goal the built-in proposer can emit, in every built-in scene and in every state its
//! scenario passes through, gets a plan from the starter library or the documented straight-line
//! fallback (no skill, or a skill that declines the goal's shape) — never a script error. This is
//! the test the `wipe(sponge)` failure (issue 15) was missing: a one-object `wipe` reached the
//! two-object script and failed converting `nil`.

use std::collections::BTreeSet;
use std::time::Duration;

use goalfilter_core::{Belief, History, HistoryEvent, ProposalContext};
use goalfilter_llm::BuiltinProposer;
use goalfilter_sim::{
    BUILTINS, ScriptedOperator, SimConfig, World, builtin_scenario, builtin_scene,
};
use goalfilter_skills::{
    Budget, PlanOutcome, SkillLibrary, SkillPlanner, SkillRunner, load_starter_skills,
};

/// Plans every goal of the proposer's distribution (plausible goals and the tail of odd ones,
/// with and without "none aligned") in `world`'s state; returns the script errors and counts
/// the outcomes.
fn plan_all(
    planner: &mut SkillPlanner,
    world: &World,
    history: &History,
    counts: &mut [usize; 3],
    seen: &mut BTreeSet<String>,
) -> Vec<String> {
    let facts = goalfilter_sim::facts(world);
    let description = goalfilter_sim::describe(world);
    let current = Belief::default();
    let scene = goalfilter_session::from_sim::skill_scene(world);
    let mut errors = Vec::new();
    for none_aligned in [false, true] {
        let context = ProposalContext {
            description: &description,
            facts: &facts,
            history,
            current: &current,
            none_aligned,
            now: Duration::from_secs(1000),
            seed: 1,
        };
        for (goal, _) in BuiltinProposer::default().distribution(&context) {
            seen.insert(goal.to_string());
            match planner.plan(&goal, &scene, 0).unwrap() {
                PlanOutcome::Planned { .. } => counts[0] += 1,
                PlanOutcome::NoSkill => counts[1] += 1,
                PlanOutcome::Declined { .. } => counts[2] += 1,
                PlanOutcome::Failed { label, error, .. } => {
                    errors.push(format!("{} {goal} ({label}): {error}", world.scene().name));
                }
            }
        }
    }
    errors
}

/// A planner over a fresh starter library.
fn starter_planner() -> SkillPlanner {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    SkillPlanner::new(library, SkillRunner::new(Budget::default()).unwrap())
}

#[test]
fn every_goal_the_builtin_proposer_emits_plans_or_falls_back_without_a_script_error() {
    let mut planner = starter_planner();
    let (mut counts, mut seen, mut errors) = ([0usize; 3], BTreeSet::new(), Vec::new());
    let mut states = 0;
    for b in BUILTINS {
        let scenario = builtin_scenario(b.name).unwrap();
        let mut operator = ScriptedOperator::new(World::new(
            builtin_scene(b.name).unwrap(),
            SimConfig::default(),
        ));
        let mut history = History::default();
        let goals: Vec<_> = scenario.tasks.iter().flat_map(|t| &t.goals).collect();
        // The state before each goal, and after the last.
        for k in 0..=goals.len() {
            let world = &operator.world;
            errors.extend(plan_all(
                &mut planner,
                world,
                &history,
                &mut counts,
                &mut seen,
            ));
            states += 1;
            if let Some(goal) = goals.get(k) {
                operator.carry_out(goal).unwrap_or_else(|e| panic!("{e}"));
                history.push(HistoryEvent::Completed {
                    goal: (*goal).clone(),
                    t: Duration::from_secs(k as u64),
                });
            }
        }
    }
    assert!(errors.is_empty(), "script errors:\n{}", errors.join("\n"));
    // The walk reaches the shapes that failed before: a one-object wipe of a surface (planned:
    // fetch the sponge, then wipe) and of the sponge itself (declined, straight line).
    for shape in [
        "wipe(plate)",
        "wipe(sponge)",
        "wipe(sponge, plate)",
        "pour(coffee_pot, mug)",
    ] {
        assert!(seen.contains(shape), "{shape} was never proposed");
    }
    assert!(states > 20, "{states} states");
    assert!(
        counts[0] > 0 && counts[1] > 0 && counts[2] > 0,
        "{counts:?}"
    );
}

#[test]
fn a_one_object_wipe_of_a_surface_fetches_the_wiper_or_uses_the_one_in_hand() {
    let mut planner = starter_planner();
    let mut operator = ScriptedOperator::new(World::new(
        builtin_scene("kitchen").unwrap(),
        SimConfig::default(),
    ));
    let wipe: goalfilter_core::Goal = "wipe(plate)".parse().unwrap();
    let empty_handed = goalfilter_session::from_sim::skill_scene(&operator.world);
    let PlanOutcome::Planned { plan, label, .. } = planner.plan(&wipe, &empty_handed, 0).unwrap()
    else {
        panic!("wipe(plate) with nothing in hand got no plan");
    };
    assert_eq!(label, "wipe(surface)");
    let first = &plan.waypoints()[0];
    assert_eq!(
        first.frame,
        goalfilter_core::Frame::Object(goalfilter_core::ObjectId::new("sponge"))
    );
    operator
        .carry_out(&"pick(sponge)".parse().unwrap())
        .unwrap();
    let in_hand = goalfilter_session::from_sim::skill_scene(&operator.world);
    assert_eq!(in_hand.held, Some(goalfilter_core::ObjectId::new("sponge")));
    let with_sponge = planner.plan(&wipe, &in_hand, 0).unwrap();
    let plan = with_sponge.plan().expect("a plan with the sponge in hand");
    assert!(
        plan.waypoints()
            .iter()
            .all(|w| w.frame
                == goalfilter_core::Frame::Object(goalfilter_core::ObjectId::new("plate"))),
        "with the sponge held, the plan stays on the plate"
    );
}
