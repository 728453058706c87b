//! Waypoints with an extent: "anywhere on the table will do".

use goalfilter_core::{
    Frame, Gripper, ObjectId, ObjectState, PerceivedState, Plan, PlanTracker, Pose, TrackerConfig,
    Waypoint,
};
use nalgebra::{UnitQuaternion, Vector3};

/// A 1 m × 0.6 m table whose frame is turned a quarter turn about the vertical, its middle at
/// (0.5, 0, 0).
fn table_state(ee_m: Vector3<f64>) -> PerceivedState {
    let mut state = PerceivedState {
        objects: vec![ObjectState::at(
            ObjectId::new("table"),
            Pose {
                position_m: Vector3::new(0.5, 0.0, 0.0),
                orientation: UnitQuaternion::from_euler_angles(
                    0.0,
                    0.0,
                    std::f64::consts::FRAC_PI_2,
                ),
            },
        )],
        ..PerceivedState::default()
    };
    state.robot.world_from_ee.position_m = ee_m;
    // Holding what it is to put down.
    state.robot.gripper = Gripper::Closed;
    state
}

/// Put down 2 cm above the table anywhere within ±0.4 m × ±0.2 m of its middle (in its frame),
/// then lift.
fn place_anywhere() -> Plan {
    let on_table = |z_m: f64| Waypoint {
        frame: Frame::Object(ObjectId::new("table")),
        extent_m: Vector3::new(0.4, 0.2, 0.0),
        ..Waypoint::world(0.0, 0.0, z_m)
    };
    let release = Waypoint {
        gripper: Some(Gripper::Open),
        ..on_table(0.02)
    };
    Plan::new(vec![on_table(0.1), release, on_table(0.1)]).unwrap()
}

#[test]
fn the_nearest_point_of_the_box_in_its_frame_is_the_target() {
    let plan = place_anywhere();
    let wp = &plan.waypoints()[1];
    let world_from_table = table_state(Vector3::zeros()).objects[0].world_from_object;
    // The table's x runs along the world's y: ±0.4 m in world y, ±0.2 m in world x.
    let inside = wp.nearest_m(&world_from_table, &Vector3::new(0.6, 0.3, 0.5));
    assert!(
        (inside - Vector3::new(0.6, 0.3, 0.02)).norm() < 1e-12,
        "{inside}"
    );
    let outside = wp.nearest_m(&world_from_table, &Vector3::new(1.2, -0.9, 0.5));
    assert!(
        (outside - Vector3::new(0.7, -0.4, 0.02)).norm() < 1e-12,
        "{outside}"
    );
    // Without an extent, the point itself.
    let point = Waypoint {
        extent_m: Vector3::zeros(),
        ..wp.clone()
    };
    let middle = point.nearest_m(&world_from_table, &Vector3::new(1.2, -0.9, 0.5));
    assert!(
        (middle - Vector3::new(0.5, 0.0, 0.02)).norm() < 1e-12,
        "{middle}"
    );
}

#[test]
fn over_the_table_the_assistance_goes_straight_down_and_waits_for_the_release() {
    let cfg = TrackerConfig::default();
    let table = ObjectId::new("table");
    let mut tracker = PlanTracker::new();
    tracker.set_plan(Some(place_anywhere()));
    // Off the middle but over the table: straight down, not toward the middle.
    let mut state = table_state(Vector3::new(0.65, 0.3, 0.3));
    let a = tracker.assistive_action(&state, &table, &cfg);
    let v = a.linear_m_per_s;
    assert!(v.z < 0.0 && v.x.abs() < 1e-12 && v.y.abs() < 1e-12, "{v}");
    // Where it would rest to let go: 2 cm above the table below the hand.
    let ee_m = state.robot.world_from_ee.position_m;
    let d = tracker
        .rest_distance_m(&state, &table, &ee_m, true)
        .unwrap();
    assert!((d - 0.28).abs() < 1e-12, "{d}");
    // Down there with the gripper still closed, it waits; once open it lifts, from there.
    state.robot.world_from_ee.position_m = Vector3::new(0.65, 0.3, 0.02);
    let wait = tracker.assistive_action(&state, &table, &cfg);
    assert_eq!(tracker.current_waypoint(), 1);
    assert!(wait.linear_m_per_s.norm() < 1e-12, "{wait:?}");
    state.robot.gripper = Gripper::Open;
    let lift = tracker
        .assistive_action(&state, &table, &cfg)
        .linear_m_per_s;
    assert_eq!(tracker.current_waypoint(), 2);
    assert!(
        lift.z > 0.0 && lift.x.abs() < 1e-12 && lift.y.abs() < 1e-12,
        "{lift}"
    );
    // From beside the table, toward its nearest edge.
    tracker.set_plan(Some(place_anywhere()));
    let state = table_state(Vector3::new(0.5, 0.9, 0.1));
    let toward = tracker
        .assistive_action(&state, &table, &cfg)
        .linear_m_per_s;
    assert!(toward.y < 0.0 && toward.x.abs() < 1e-12, "{toward:?}");
}

#[test]
fn a_negative_or_broken_extent_is_refused() {
    for bad in [-0.1, f64::NAN, f64::INFINITY] {
        let wp = Waypoint {
            extent_m: Vector3::new(0.1, bad, 0.0),
            ..Waypoint::world(0.0, 0.0, 0.0)
        };
        let msg = Plan::new(vec![wp]).unwrap_err().to_string();
        assert!(msg.contains("waypoint 0: extent_m"), "{bad}: {msg}");
    }
}
