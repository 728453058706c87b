//! Demonstration → skill: a scripted demonstration is recorded and compressed, the demonstration
//! writer turns it into a script, and that script's plan reproduces the demonstrated path and
//! achieves the goal after the object has been moved and turned — in the kitchen (a hinge), the
//! storage room (a drawer) and the out-of-distribution workshop (a push, from an empty library).

mod support;

use goalfilter_core::{Frame, Goal, ObjectId, Plan, Pose};
use goalfilter_sim::{Scene, SimConfig, Truth, World, builtin_scene};
use goalfilter_skills::synth::points_distance_m;
use goalfilter_skills::{
    Budget, Demonstration, DemonstrationWriter, DemonstrationWriterConfig, Match, Previous,
    Provenance, SkillLibrary, SkillRunner, SkillScene, SkillWriter, WriteRequest, learn,
    object_kinds, task_waypoints,
};
use nalgebra::{UnitQuaternion, Vector3};

fn goal(s: &str) -> Goal {
    s.parse().unwrap()
}

/// `scene` with object `id` shifted by `(dx, dy)` and turned by `dyaw` about its centre.
fn moved(mut scene: Scene, id: &str, dx: f64, dy: f64, dyaw: f64) -> Scene {
    let i = scene.index_of(&ObjectId::new(id)).unwrap();
    let pose = &mut scene.objects[i].world_from_object;
    pose.position_m += Vector3::new(dx, dy, 0.0);
    pose.orientation = UnitQuaternion::from_euler_angles(0.0, 0.0, dyaw) * pose.orientation;
    scene
}

fn write(demo: &Demonstration, g: &Goal, scene: &SkillScene, previous: Option<&str>) -> String {
    let mut writer = DemonstrationWriter::new(DemonstrationWriterConfig::default()).unwrap();
    writer
        .write(&WriteRequest {
            goal: g,
            demonstration: demo,
            previous: previous.map(|source| Previous {
                label: "open(hinged)",
                version: 1,
                source,
            }),
            scene,
        })
        .unwrap()
        .source
}

/// The plan's path in the world, waypoint by waypoint.
fn world_path(plan: &Plan, scene: &SkillScene) -> Vec<Vector3<f64>> {
    plan.waypoints()
        .iter()
        .map(|w| match &w.frame {
            Frame::World => w.position_m,
            Frame::Object(id) => scene
                .object(id)
                .unwrap()
                .world_from_object
                .transform_point_m(&w.position_m),
        })
        .collect()
}

/// Every still demonstration waypoint of the task (not the hand's start, nor its way from
/// there to the approach: [`task_waypoints`]), placed on the moved anchor, lies within `tol_m`
/// of the plan's path.
fn assert_reproduces(demo: &Demonstration, plan: &Plan, scene: &SkillScene, tol_m: f64) {
    let anchor: Pose = scene
        .object(&ObjectId::new(demo.anchor.as_str()))
        .unwrap()
        .world_from_object;
    let path = world_path(plan, scene);
    let start_gripper = demo.waypoints[0].gripper.unwrap_or(scene.gripper);
    let task = task_waypoints(demo, start_gripper, &DemonstrationWriterConfig::default());
    for (i, w) in task.iter().enumerate().filter(|(_, w)| !w.anchor_moving) {
        let p = anchor.transform_point_m(&w.position());
        let d = points_distance_m(&p, &path);
        assert!(
            d < tol_m,
            "{}: task waypoint {i} is {d:.4} m from the plan",
            demo.goal
        );
    }
}

/// Demonstrates `g` in `scene_name`, writes a skill, moves the anchor, and checks the new plan.
fn learn_and_replay(scene_name: &str, g: &str, expect: &str, shift: (f64, f64, f64)) -> String {
    let g = goal(g);
    let scene = builtin_scene(scene_name).unwrap();
    let start = World::new(scene.clone(), SimConfig::default());
    let (_, demo) = support::demonstrate(start.clone(), &g);
    let source = write(&demo, &g, &support::scene_of(&start), None);
    assert!(
        source.contains(expect),
        "{g}: expected {expect:?} in\n{source}"
    );
    let anchor = goalfilter_skills::anchor_of(&g).to_string();
    let mut world = World::new(
        moved(scene, &anchor, shift.0, shift.1, shift.2),
        SimConfig::default(),
    );
    let now = support::scene_of(&world);
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let plan = runner
        .plan("learnt", &source, &g, &now)
        .unwrap_or_else(|e| panic!("{e}\n{source}"));
    assert_reproduces(&demo, &plan, &now, 0.015);
    assert_eq!(
        support::follow(&mut world, &plan, &g),
        Truth::Holds,
        "{g}\n{source}"
    );
    source
}

#[test]
fn a_demonstrated_hinge_becomes_a_rotation_about_the_hinge_that_follows_the_oven() {
    learn_and_replay(
        "kitchen",
        "open(oven)",
        "rotate_about(anchor, j.axis, j.origin,",
        (0.04, 0.05, 0.3),
    );
}

#[test]
fn a_demonstrated_drawer_pull_becomes_a_slide_along_the_drawer() {
    learn_and_replay(
        "storage",
        "open(drawer)",
        "slide_along(anchor, j.axis,",
        (0.03, -0.04, -0.25),
    );
}

#[test]
fn a_demonstration_in_the_workshop_teaches_a_goal_the_library_did_not_have() {
    let g = goal("push(toy_car)");
    let scene = builtin_scene("workshop").unwrap();
    let start = World::new(scene.clone(), SimConfig::default());
    let start_scene = support::scene_of(&start);
    let kinds = object_kinds(start_scene.object(&g.object).unwrap());
    let mut library = SkillLibrary::in_memory().unwrap();
    assert!(
        library.retrieve(&g, &kinds).unwrap().is_none(),
        "the OOD library starts empty"
    );
    let (_, demo) = support::demonstrate(start, &g);
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let mut writer = DemonstrationWriter::new(DemonstrationWriterConfig::default()).unwrap();
    let request = WriteRequest {
        goal: &g,
        demonstration: &demo,
        previous: None,
        scene: &start_scene,
    };
    let v = learn(&mut library, &mut writer, &runner, &request, kinds[0], 1).unwrap();
    assert_eq!(v, 1);
    // Next time, the car stands elsewhere and is turned.
    let mut world = World::new(
        moved(scene, "toy_car", 0.08, 0.12, 0.5),
        SimConfig::default(),
    );
    let now = support::scene_of(&world);
    let found = library.retrieve(&g, &kinds).unwrap().unwrap();
    assert_eq!(found.matched, Match::Exact);
    assert_eq!(found.version.provenance, Provenance::Demonstration);
    let plan = runner
        .plan("push", &found.version.source, &g, &now)
        .unwrap();
    assert_reproduces(&demo, &plan, &now, 0.015);
    assert_eq!(
        support::follow(&mut world, &plan, &g),
        Truth::Holds,
        "{}",
        found.version.source
    );
}

#[test]
fn a_correction_replaces_the_segments_the_human_changed_and_keeps_the_rest() {
    let g = goal("open(oven)");
    let scene = builtin_scene("kitchen").unwrap();
    let start = World::new(scene, SimConfig::default());
    let start_scene = support::scene_of(&start);
    let starter = include_str!("../../../skills/open_hinged.luau");
    // The human opened the oven their own way (from above, and farther): a correction.
    let (_, demo) = support::demonstrate(start.clone(), &g);
    let mut writer = DemonstrationWriter::new(DemonstrationWriterConfig::default()).unwrap();
    let refined = writer
        .write(&WriteRequest {
            goal: &g,
            demonstration: &demo,
            previous: Some(Previous {
                label: "open(hinged)",
                version: 1,
                source: starter,
            }),
            scene: &start_scene,
        })
        .unwrap();
    assert_eq!(refined.provenance, Provenance::Refined);
    assert!(refined.note.contains("segments [0"), "{}", refined.note);
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let plan = runner
        .plan("refined", &refined.source, &g, &start_scene)
        .unwrap();
    // The approach is the human's: it passes over the handle from above.
    let handle = start
        .handle_position_m(start.scene().index_of(&g.object).unwrap())
        .unwrap();
    let path = world_path(&plan, &start_scene);
    assert!(
        path.iter()
            .any(|p| (p.xy() - handle.xy()).norm() < 0.01 && p.z > handle.z + 0.1),
        "{}",
        refined.source
    );
    let mut world = start.clone();
    assert_eq!(support::follow(&mut world, &plan, &g), Truth::Holds);
    // Demonstrating what the skill already does is nothing to refine.
    let again = writer.write(&WriteRequest {
        goal: &g,
        demonstration: &demo,
        previous: Some(Previous {
            label: "open(oven)",
            version: 1,
            source: &refined.source,
        }),
        scene: &start_scene,
    });
    let e = again.unwrap_err().to_string();
    assert!(e.contains("nothing to refine"), "{e}");
}
