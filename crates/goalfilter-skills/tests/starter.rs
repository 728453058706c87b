//! The starter library against the simulator: for each goal of the in-distribution scenes, the
//! skill retrieved from a fresh library (by exact label, else by action and object kind) is run
//! in the sandbox on the current state, and its plan, followed by the core's tracker, makes the
//! goal's predicate hold.

mod support;

use goalfilter_core::Goal;
use goalfilter_sim::{SimConfig, Truth, World, builtin_scene};
use goalfilter_skills::{
    Budget, Match, NewVersion, PlanOutcome, Provenance, SkillLibrary, SkillPlanner, SkillRunner,
    load_starter_skills, object_kinds,
};

fn run(library: &SkillLibrary, runner: &SkillRunner, world: &mut World, goal: &str) -> Truth {
    let goal: Goal = goal.parse().unwrap();
    let scene = support::scene_of(world);
    let kinds = object_kinds(scene.object(&goal.object).unwrap());
    let found = library
        .retrieve(&goal, &kinds)
        .unwrap()
        .unwrap_or_else(|| panic!("no skill for {goal} ({kinds:?})"));
    assert_eq!(found.matched, Match::Kind, "{goal}");
    let plan = runner
        .plan(&found.key.label, &found.version.source, &goal, &scene)
        .unwrap_or_else(|e| panic!("{e}"));
    support::follow(world, &plan, &goal)
}

#[test]
fn the_starter_library_achieves_every_in_distribution_goal() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let mut kitchen = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
    for goal in [
        "open(oven)",
        "pick(bread)",
        "place(bread, oven)",
        "close(oven)",
        "open(microwave)",
        "pick(mug)",
        "place(mug, plate)",
        "close(microwave)",
        "pick(sponge)",
        "wipe(sponge, plate)",
        "place(sponge, microwave)",
        "pick(coffee_pot)",
        "pour(coffee_pot, mug)",
    ] {
        assert_eq!(
            run(&library, &runner, &mut kitchen, goal),
            Truth::Holds,
            "kitchen: {goal}"
        );
    }
    let mut storage = World::new(builtin_scene("storage").unwrap(), SimConfig::default());
    for goal in [
        "press(light_switch)",
        "pick(block_red)",
        "stack(block_red, block_blue)",
        "open(drawer)",
        "pick(bowl)",
        "place(bowl, drawer)",
        "close(drawer)",
        "open(cabinet)",
        "close(cabinet)",
    ] {
        assert_eq!(
            run(&library, &runner, &mut storage, goal),
            Truth::Holds,
            "storage: {goal}"
        );
    }
}

/// The one-object `wipe(S)` the built-in proposer emits: the starter script fetches the sponge
/// and wipes the plate with it; `wipe(sponge)` (no surface) is declined, not failed.
#[test]
fn a_one_object_wipe_is_carried_out_and_a_wipe_of_no_surface_is_declined() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let mut kitchen = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
    assert_eq!(
        run(&library, &runner, &mut kitchen, "wipe(plate)"),
        Truth::Holds
    );
    let mut planner = SkillPlanner::new(library, runner);
    let scene = support::scene_of(&kitchen);
    let outcome = planner
        .plan(&"wipe(sponge)".parse().unwrap(), &scene, 0)
        .unwrap();
    assert!(
        matches!(&outcome, PlanOutcome::Declined { reason, .. } if reason.contains("not a surface")),
        "{outcome:?}"
    );
    let stats = planner.library.list().unwrap();
    assert!(stats.iter().all(|s| s.stats.failures == 0), "{stats:?}");
}

/// People pour from a hand's breadth above the rim or from a little more: the starter pour's
/// hold over the target (upright, then tilted) counts as reached anywhere within 6 cm of its
/// height and 2 cm of its middle, so a pour held lower or higher than the script's height still
/// advances to the tilt (and the hand's rest there counts for the pour).
#[test]
fn the_starter_pour_holds_over_the_target_within_a_band_of_heights() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let kitchen = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
    let scene = support::scene_of(&kitchen);
    let goal: Goal = "pour(coffee_pot, mug)".parse().unwrap();
    let kinds = object_kinds(scene.object(&goal.object).unwrap());
    let found = library.retrieve(&goal, &kinds).unwrap().unwrap();
    let plan = runner
        .plan(&found.key.label, &found.version.source, &goal, &scene)
        .unwrap();
    let hold = &plan.waypoints()[..2];
    assert!(hold[0].orientation.is_some() && hold[1].orientation.is_some());
    for w in hold {
        assert_eq!(w.position_m, hold[0].position_m);
        assert!((w.extent_m.z - 0.06).abs() < 1e-12, "{w:?}");
        assert!((w.extent_m.x - 0.02).abs() < 1e-12, "{w:?}");
    }
}

#[test]
fn the_out_of_distribution_verbs_have_no_starter_skill() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let world = World::new(builtin_scene("workshop").unwrap(), SimConfig::default());
    let scene = support::scene_of(&world);
    let goal: Goal = "push(toy_car)".parse().unwrap();
    let kinds = object_kinds(scene.object(&goal.object).unwrap());
    assert!(library.retrieve(&goal, &kinds).unwrap().is_none());
}

#[test]
fn the_planner_records_every_run_and_a_failing_skill_gives_no_plan() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let mut planner = SkillPlanner::new(library, SkillRunner::new(Budget::default()).unwrap());
    let kitchen = support::scene_of(&World::new(
        builtin_scene("kitchen").unwrap(),
        SimConfig::default(),
    ));
    let open: Goal = "open(oven)".parse().unwrap();
    let outcome = planner.plan(&open, &kitchen, 10).unwrap();
    assert!(
        matches!(&outcome, PlanOutcome::Planned { label, matched: Match::Kind, .. } if label == "open(hinged)"),
        "{outcome:?}"
    );
    assert!(outcome.plan().is_some());
    // A broken exact skill takes precedence, fails, and is charged for it.
    planner
        .library
        .save(&NewVersion {
            label: "open(oven)",
            object_kind: "hinged",
            provenance: Provenance::Llm,
            source: "while true do end",
            demonstration: None,
            note: "",
            created_unix_ms: 20,
        })
        .unwrap();
    let outcome = planner.plan(&open, &kitchen, 30).unwrap();
    assert!(
        matches!(outcome, PlanOutcome::Failed { version: 1, .. }),
        "{outcome:?}"
    );
    assert!(outcome.plan().is_none());
    let stats = planner.library.head("open(oven)").unwrap().unwrap().stats;
    assert_eq!((stats.runs, stats.failures), (1, 1));
    // The operation budget stops the loop, or on a loaded machine the time budget first.
    let error = stats.last_error.unwrap();
    assert!(
        error.contains("operations") || error.contains("time budget"),
        "{error}"
    );
    let starter = planner.library.head("open(hinged)").unwrap().unwrap().stats;
    assert_eq!((starter.runs, starter.failures), (1, 0));
    // No skill, or no such object: no plan, nothing recorded.
    let fly: Goal = "fly(oven)".parse().unwrap();
    assert_eq!(
        planner.plan(&fly, &kitchen, 40).unwrap(),
        PlanOutcome::NoSkill
    );
    let ghost: Goal = "open(ghost)".parse().unwrap();
    assert_eq!(
        planner.plan(&ghost, &kitchen, 40).unwrap(),
        PlanOutcome::NoSkill
    );
}
