//! Scripts become plans through the primitive API: the geometry comes out as worked by hand, the
//! plan follows its object, the core's tracker can follow it, and misuse is an error value.

use goalfilter_core::facts::{Affordances, JointKind};
use goalfilter_core::{
    Frame, Goal, Gripper, ObjectId, ObjectState, PerceivedState, PlanTracker, Pose, TrackerConfig,
};
use goalfilter_skills::{Budget, SkillError, SkillJoint, SkillObject, SkillRunner, SkillScene};
use nalgebra::Vector3;

const OPEN_HINGED: &str = include_str!("../../../skills/open_hinged.luau");

/// An oven like the kitchen's: hinge along the bottom front edge, door turning down toward the robot.
fn oven_scene(at: Pose) -> SkillScene {
    SkillScene {
        objects: vec![SkillObject {
            id: ObjectId::new("oven"),
            world_from_object: at,
            size_m: Vector3::new(0.3, 0.36, 0.3),
            affordances: Affordances {
                container: true,
                ..Affordances::default()
            },
            joint: Some(SkillJoint {
                kind: JointKind::Revolute,
                axis: Vector3::new(0.0, -1.0, 0.0),
                origin_m: Vector3::new(-0.15, 0.0, -0.15),
                lower: 0.0,
                upper: 80f64.to_radians(),
                value: 0.0,
                handle_m: Vector3::new(-0.17, 0.0, 0.11),
            }),
        }],
        world_from_ee: Pose::from_position_m(0.4, 0.0, 0.3),
        gripper: Gripper::Open,
        held: None,
    }
}

#[test]
fn open_hinged_swings_the_handle_on_its_arc_as_worked_by_hand() {
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let scene = oven_scene(Pose::from_position_m(0.7, 0.0, 0.15));
    let plan = runner
        .plan(
            "open_hinged",
            OPEN_HINGED,
            &Goal::new("open", "oven"),
            &scene,
        )
        .unwrap();
    let w = plan.waypoints();
    assert_eq!(w.len(), 2 + 8);
    assert!(
        w.iter()
            .all(|p| p.frame == Frame::Object(ObjectId::new("oven")))
    );
    assert!(
        (w[0].position_m - Vector3::new(-0.23, 0.0, 0.11)).norm() < 1e-12,
        "approach 6 cm in front"
    );
    assert_eq!(w[1].gripper, Some(Gripper::Closed));
    // 72° (0.9 × 80°) about −y through the hinge: the arm (−0.02, 0, 0.26) becomes
    // (−0.02c − 0.26s, 0, −0.02s + 0.26c) with c = cos 72° = 0.309017, s = 0.951057.
    let end = w.last().unwrap();
    assert!(
        (end.position_m - Vector3::new(-0.403_455, 0.0, -0.088_677)).norm() < 1e-5,
        "{:?}",
        end.position_m
    );
    assert_eq!(end.gripper, Some(Gripper::Open));
}

#[test]
fn the_plan_follows_its_object_and_the_tracker_can_follow_the_plan() {
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let moved = Pose::from_position_yaw(Vector3::new(0.6, 0.3, 0.15), 30f64.to_radians());
    let scene = oven_scene(moved);
    let plan = runner
        .plan(
            "open_hinged",
            OPEN_HINGED,
            &Goal::new("open", "oven"),
            &scene,
        )
        .unwrap();
    let mut state = PerceivedState {
        objects: vec![ObjectState::at(ObjectId::new("oven"), moved)],
        ..PerceivedState::default()
    };
    state.robot.world_from_ee = scene.world_from_ee;
    let mut tracker = PlanTracker::new();
    tracker.set_plan(Some(plan.clone()));
    let cfg = TrackerConfig::default();
    for _ in 0..5_000 {
        if tracker.is_finished() {
            break;
        }
        if tracker.current_waypoint() == 1 {
            state.robot.gripper = Gripper::Closed;
        }
        if tracker.current_waypoint() + 1 == plan.waypoints().len() {
            state.robot.gripper = Gripper::Open;
        }
        let a_r = tracker.assistive_action(&state, &ObjectId::new("oven"), &cfg);
        state.robot.world_from_ee.position_m += a_r.linear_m_per_s * 0.01;
    }
    assert!(
        tracker.is_finished(),
        "stuck at waypoint {}",
        tracker.current_waypoint()
    );
    // It ended where the arc ends, in the world, for the moved and turned oven.
    let end_world = moved.transform_point_m(&plan.waypoints().last().unwrap().position_m);
    assert!((state.robot.world_from_ee.position_m - end_world).norm() <= 0.011);
}

#[test]
fn move_by_approach_and_the_vector_helpers_place_waypoints_as_written() {
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let scene = oven_scene(Pose::from_position_yaw(Vector3::new(0.7, 0.0, 0.15), 0.5));
    let goal = Goal::new("open", "oven");
    let source = "
        local h = object('oven').joint.handle
        approach('oven', add(h, scale(vec(-1, 0, 0), 0.06)))
        move_by(0.06, 0, 0)
        grasp()
        assert(math.abs(norm(cross(vec(1, 0, 0), vec(0, 1, 0))) - 1) < 1e-12)
        assert(dot(sub(vec(1, 2, 3), vec(1, 2, 2)), vec(0, 0, 1)) == 1)
    ";
    let plan = runner.plan("helpers", source, &goal, &scene).unwrap();
    let w = plan.waypoints();
    assert_eq!(w.len(), 2);
    assert_eq!(w[0].frame, Frame::Object(ObjectId::new("oven")));
    assert!((w[0].position_m - Vector3::new(-0.23, 0.0, 0.11)).norm() < 1e-12);
    assert!((w[1].position_m - Vector3::new(-0.17, 0.0, 0.11)).norm() < 1e-12);
    assert_eq!((w[0].gripper, w[1].gripper), (None, Some(Gripper::Closed)));
}

#[test]
fn misuse_of_the_api_is_an_error_value() {
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let scene = oven_scene(Pose::from_position_m(0.7, 0.0, 0.15));
    let goal = Goal::new("open", "oven");
    for (source, want) in [
        ("move_to('fridge', 0, 0, 0)", "no object \"fridge\""),
        ("move_to('oven', 0/0, 0, 0)", "finite"),
        ("grasp()", "no waypoint yet"),
        ("orient(1, 0, 0)", "no waypoint yet"),
        (
            "move_to('oven', 0, 0, 0) orient(1/0, 0, 0)",
            "finite angles",
        ),
        (
            "slide_along('oven', {x=1,y=0,z=0}, 0.1, 4)",
            "no waypoint yet",
        ),
        (
            "move_to('world', 0, 0, 0) rotate_about('oven', {x=0,y=0,z=1}, {x=0,y=0,z=0}, 1, 4)",
            "another frame",
        ),
        (
            "move_to('oven', 0, 0, 0) rotate_about('oven', {x=0,y=0,z=0}, {x=0,y=0,z=0}, 1, 4)",
            "axis is zero",
        ),
        ("local x = 1", "no usable plan"),
        ("move_by(0, 0, 0.1)", "no waypoint yet"),
        ("approach('world', vec(0, 0, 0))", "expected an object id"),
        ("approach('oven', vec(0, 0/0, 0))", "finite"),
        ("error('my own failure')", "my own failure"),
        ("within(0.1, 0.1, 0)", "no waypoint yet"),
        (
            "move_to('oven', 0, 0, 0) within(0.1, -0.1, 0)",
            "none negative",
        ),
        ("move_to('oven', 0, 0, 0) within(0/0, 0, 0)", "finite"),
    ] {
        let e = runner.plan("misuse", source, &goal, &scene).unwrap_err();
        assert!(matches!(e, SkillError::Runtime { .. }), "{source}: {e}");
        assert!(e.to_string().contains(want), "{source}: {e}");
    }
    // A script that overwrites a helper changes only its own run.
    let spoil = "vec = nil add = function() error('spoilt') end move_to('world', 0, 0, 0)";
    assert!(runner.plan("spoil", spoil, &goal, &scene).is_ok());
    assert!(
        runner
            .plan(
                "after",
                "approach('oven', add(vec(0, 0, 0), vec(0, 0, 0.1)))",
                &goal,
                &scene
            )
            .is_ok()
    );
    // Budgets still hold with the API present, and the runner works afterwards. Which budget
    // stops the loop first depends on how fast the machine runs it (a loaded machine reaches
    // the time budget before the operation budget): either is right.
    assert!(matches!(
        runner.plan("spin", "while true do end", &goal, &scene),
        Err(SkillError::OperationBudget { .. } | SkillError::TimeBudget { .. })
    ));
    assert!(
        runner
            .plan("open_hinged", OPEN_HINGED, &goal, &scene)
            .is_ok()
    );
}

const PLACE: &str = include_str!("../../../skills/place.luau");

/// A mug held over a 1 m × 1.4 m table, and a 22 cm plate on it.
fn table_scene() -> SkillScene {
    let rigid = |id: &str, at: Vector3<f64>, size: Vector3<f64>| SkillObject {
        id: ObjectId::new(id),
        world_from_object: Pose::from_position_m(at.x, at.y, at.z),
        size_m: size,
        affordances: Affordances {
            surface: true,
            graspable: id == "mug",
            ..Affordances::default()
        },
        joint: None,
    };
    SkillScene {
        objects: vec![
            rigid(
                "table",
                Vector3::new(0.6, 0.0, 0.0),
                Vector3::new(1.0, 1.4, 0.04),
            ),
            rigid(
                "plate",
                Vector3::new(0.5, 0.2, 0.03),
                Vector3::new(0.22, 0.22, 0.02),
            ),
            rigid(
                "mug",
                Vector3::new(0.4, -0.3, 0.2),
                Vector3::new(0.08, 0.08, 0.1),
            ),
        ],
        world_from_ee: Pose::from_position_m(0.4, -0.3, 0.2),
        gripper: Gripper::Closed,
        held: Some(ObjectId::new("mug")),
    }
}

#[test]
fn placing_on_a_surface_may_end_anywhere_on_it_clear_of_its_edges() {
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let scene = table_scene();
    let on = |target: &str| {
        runner
            .plan(
                "place",
                PLACE,
                &Goal::with_target("place", "mug", target),
                &scene,
            )
            .unwrap()
    };
    // The table: its half-size less the mug's half-width and 2 cm, at every waypoint.
    let table = on("table");
    for w in table.waypoints() {
        assert!(
            (w.extent_m - Vector3::new(0.44, 0.64, 0.0)).norm() < 1e-12,
            "{w:?}"
        );
    }
    // Where the hand is, it is over the table: the release is right below it, 5 mm above the top.
    let release = &table.waypoints()[1];
    assert_eq!(release.gripper, Some(Gripper::Open));
    let world_from_table = scene.objects[0].world_from_object;
    let ee_m = scene.world_from_ee.position_m;
    let below = release.nearest_m(&world_from_table, &ee_m);
    assert!(
        (below - Vector3::new(0.4, -0.3, 0.075)).norm() < 1e-12,
        "{below}"
    );
    // The plate has 5 cm of room each way.
    let plate = on("plate");
    assert!((plate.waypoints()[1].extent_m - Vector3::new(0.05, 0.05, 0.0)).norm() < 1e-12);
}
