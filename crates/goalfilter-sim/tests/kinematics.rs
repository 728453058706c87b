//! Hinges, slides, grasping, settling, limits and determinism against hand-worked numbers, and
//! each predicate false before and true after its effect.

use goalfilter_core::{Goal, Gripper, ObjectId, Pose, RobotCommand, Twist};
use goalfilter_sim::{Held, SimConfig, Support, Truth, World, builtin_scene, evaluate};
use nalgebra::Vector3;

fn world(name: &str) -> World {
    World::new(builtin_scene(name).unwrap(), SimConfig::default())
}

fn index(w: &World, id: &str) -> usize {
    w.scene().index_of(&ObjectId::new(id)).unwrap()
}

fn close(a: Vector3<f64>, b: Vector3<f64>, tol: f64) -> bool {
    (a - b).norm() < tol
}

fn command(twist: Twist, gripper: Gripper) -> RobotCommand {
    RobotCommand { twist, gripper }
}

fn goal(text: &str) -> Goal {
    text.parse().unwrap()
}

#[test]
fn the_oven_handle_turns_on_its_hinge_as_worked_out_by_hand() {
    let mut w = world("kitchen");
    let oven = index(&w, "oven");
    // Hinge (−0.15, 0, −0.15), handle (−0.17, 0, 0.11), axis −y. At 45°, the arm (−0.02, 0, 0.26)
    // turns to (−0.02c − 0.26s, 0, −0.02s + 0.26c) with c = s = √½: (−0.19799, 0, 0.16971).
    w.set_joint_value(oven, 45f64.to_radians());
    let want = Vector3::new(0.72 - 0.15 - 0.197_990, 0.38, 0.15 - 0.15 + 0.169_706);
    assert!(
        close(w.handle_position_m(oven).unwrap(), want, 1e-6),
        "{:?}",
        w.handle_position_m(oven)
    );
}

#[test]
fn the_drawer_handle_slides_along_its_axis() {
    let mut w = world("storage");
    let drawer = index(&w, "drawer");
    w.set_joint_value(drawer, 0.1);
    assert!(close(
        w.handle_position_m(drawer).unwrap(),
        Vector3::new(0.72 - 0.17 - 0.1, -0.36, 0.06),
        1e-12
    ));
    w.set_joint_value(drawer, 5.0);
    assert_eq!(
        w.objects()[drawer].joint_value,
        0.20,
        "clamped to the upper limit"
    );
}

#[test]
fn pulling_a_held_handle_turns_the_door_by_arc_length_over_radius() {
    let mut w = world("kitchen");
    let oven = index(&w, "oven");
    w.teleport_ee(Pose {
        position_m: w.handle_position_m(oven).unwrap(),
        ..w.world_from_ee()
    });
    w.step(&command(Twist::ZERO, Gripper::Closed));
    assert_eq!(w.held(), Held::Handle { index: oven });
    // At 0° the handle's path runs toward the robot (−x): tangent = (−y) × (−0.02, 0, 0.26) =
    // (−0.26, 0, −0.02)/r with r = √(0.02² + 0.26²) = 0.260768. 0.1 m/s for 10 ms is 1 mm of arc.
    let r = (0.02f64.powi(2) + 0.26f64.powi(2)).sqrt();
    let tangent = Vector3::new(-0.26, 0.0, -0.02) / r;
    let v = tangent * 0.1;
    w.step(&command(Twist::linear(v.x, v.y, v.z), Gripper::Closed));
    let angle = w.objects()[oven].joint_value;
    assert!((angle - 0.001 / r).abs() < 1e-9, "{angle}");
    assert!(
        close(
            w.world_from_ee().position_m,
            w.handle_position_m(oven).unwrap(),
            1e-12
        ),
        "held on the path"
    );
    // Pushing the door shut past its limit stops at the limit.
    for _ in 0..50 {
        w.step(&command(Twist::linear(-v.x, -v.y, -v.z), Gripper::Closed));
    }
    assert_eq!(w.objects()[oven].joint_value, 0.0);
    assert_eq!(evaluate(&w, &goal("close(oven)")), Truth::Holds);
}

#[test]
fn an_open_drawer_carries_its_contents() {
    let mut w = world("storage");
    let drawer = index(&w, "drawer");
    let block = index(&w, "block_red");
    w.set_joint_value(drawer, 0.2);
    let inside = Vector3::new(0.72, -0.36, 0.05);
    let start = w.objects()[block].world_from_object.position_m;
    w.teleport_ee(Pose::from_position_m(start.x, start.y, start.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    w.teleport_ee(Pose::from_position_m(inside.x, inside.y, inside.z));
    w.step(&command(Twist::ZERO, Gripper::Open));
    assert_eq!(w.objects()[block].support, Support::In(drawer));
    assert_eq!(
        evaluate(&w, &goal("place(block_red, drawer)")),
        Truth::Holds
    );
    // Close it by its handle: the block rides along, 0.2 m in +x.
    let handle = w.handle_position_m(drawer).unwrap();
    w.teleport_ee(Pose::from_position_m(handle.x, handle.y, handle.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    let before = w.objects()[block].world_from_object.position_m;
    for _ in 0..200 {
        w.step(&command(Twist::linear(0.2, 0.0, 0.0), Gripper::Closed));
    }
    assert_eq!(w.objects()[drawer].joint_value, 0.0);
    let moved = w.objects()[block].world_from_object.position_m - before;
    assert!(close(moved, Vector3::new(0.2, 0.0, 0.0), 1e-9), "{moved:?}");
}

#[test]
fn grasping_needs_the_gripper_within_tolerance() {
    let mut w = world("storage");
    let block = index(&w, "block_blue");
    let c = w.objects()[block].world_from_object.position_m;
    // The block's side is 2.5 cm from its centre: 5.4 cm from the centre is 2.9 cm from it.
    w.teleport_ee(Pose::from_position_m(c.x + 0.054, c.y, c.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    assert!(matches!(w.held(), Held::Object { index, .. } if index == block));
    w.step(&command(Twist::ZERO, Gripper::Open));
    let c = w.objects()[block].world_from_object.position_m;
    w.teleport_ee(Pose::from_position_m(c.x + 0.057, c.y, c.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    assert_eq!(w.held(), Held::Nothing, "3.2 cm is too far");
}

#[test]
fn released_objects_settle_on_or_in_what_is_below() {
    let mut w = world("storage");
    let (red, blue, bowl, table) = (
        index(&w, "block_red"),
        index(&w, "block_blue"),
        index(&w, "bowl"),
        index(&w, "table"),
    );
    let carry = |w: &mut World, from: Vector3<f64>, to: Vector3<f64>| {
        w.teleport_ee(Pose::from_position_m(from.x, from.y, from.z));
        w.step(&command(Twist::ZERO, Gripper::Closed));
        w.teleport_ee(Pose::from_position_m(to.x, to.y, to.z));
        w.step(&command(Twist::ZERO, Gripper::Open));
    };
    let blue_at = w.objects()[blue].world_from_object.position_m;
    let red_at = w.objects()[red].world_from_object.position_m;
    carry(&mut w, red_at, blue_at + Vector3::new(0.0, 0.0, 0.2));
    assert_eq!(w.objects()[red].support, Support::On(blue));
    assert!(
        (w.objects()[red].world_from_object.position_m.z - 0.075).abs() < 1e-12,
        "on the blue block's top at 0.05"
    );
    assert_eq!(
        evaluate(&w, &goal("stack(block_red, block_blue)")),
        Truth::Holds
    );
    let red_at = w.objects()[red].world_from_object.position_m;
    let bowl_at = w.objects()[bowl].world_from_object.position_m;
    carry(&mut w, red_at, bowl_at + Vector3::new(0.0, 0.0, 0.1));
    assert_eq!(w.objects()[red].support, Support::In(bowl));
    assert_eq!(
        evaluate(&w, &goal("stack(block_red, block_blue)")),
        Truth::DoesNotHold
    );
    let red_at = w.objects()[red].world_from_object.position_m;
    carry(&mut w, red_at, Vector3::new(0.3, 0.2, 0.3));
    assert_eq!(w.objects()[red].support, Support::On(table));
    assert!((w.objects()[red].world_from_object.position_m.z - 0.025).abs() < 1e-12);
}

#[test]
fn a_block_let_go_sunk_into_another_rests_on_it_not_inside_it() {
    let mut w = world("storage");
    let (red, blue, table) = (
        index(&w, "block_red"),
        index(&w, "block_blue"),
        index(&w, "table"),
    );
    let red_at = w.objects()[red].world_from_object.position_m;
    let blue_at = w.objects()[blue].world_from_object.position_m;
    w.teleport_ee(Pose::from_position_m(red_at.x, red_at.y, red_at.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    // The kinematic hand pushes the red block 2 cm into the blue one (its centre 0.5 cm above
    // the blue block's top at 0.05 m): a real block would have stood on it.
    w.teleport_ee(Pose::from_position_m(blue_at.x, blue_at.y, 0.055));
    w.step(&command(Twist::ZERO, Gripper::Open));
    assert_eq!(w.objects()[red].support, Support::On(blue));
    assert!((w.objects()[red].world_from_object.position_m.z - 0.075).abs() < 1e-12);
    assert_eq!(
        evaluate(&w, &goal("stack(block_red, block_blue)")),
        Truth::Holds
    );
    // Sunk below the blue block's top it is beside or under it, not on it: it falls to the
    // table (where the scene check would call the two an overlap).
    let red_at = w.objects()[red].world_from_object.position_m;
    w.teleport_ee(Pose::from_position_m(red_at.x, red_at.y, red_at.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    w.teleport_ee(Pose::from_position_m(blue_at.x + 0.04, blue_at.y, 0.045));
    w.step(&command(Twist::ZERO, Gripper::Open));
    assert_eq!(w.objects()[red].support, Support::On(table));
}

#[test]
fn speed_and_workspace_limits_hold() {
    let mut w = world("kitchen");
    let start = w.world_from_ee().position_m;
    w.step(&command(Twist::linear(10.0, 0.0, 0.0), Gripper::Open));
    assert!(
        (w.world_from_ee().position_m.x - start.x - 0.0025).abs() < 1e-12,
        "0.25 m/s for 10 ms"
    );
    for _ in 0..1000 {
        w.step(&command(Twist::linear(0.0, 0.0, -0.25), Gripper::Open));
    }
    assert_eq!(w.world_from_ee().position_m.z, 0.0, "the workspace floor");
    w.step(&command(Twist::linear(f64::NAN, 0.0, 0.0), Gripper::Open));
    assert!(
        w.world_from_ee().position_m.iter().all(|v| v.is_finite()),
        "NaN commands are ignored"
    );
}

#[test]
fn the_same_commands_give_bit_identical_trajectories() {
    let run = || {
        let mut w = world("kitchen");
        let mut trace = Vec::new();
        for k in 0..3000u32 {
            let t = f64::from(k) * 0.01;
            let twist = Twist {
                linear_m_per_s: Vector3::new(
                    (t * 1.3).sin(),
                    (t * 0.7).cos(),
                    (t * 2.1).sin() * 0.5,
                ) * 0.2,
                angular_rad_per_s: Vector3::new(0.0, 0.0, (t * 0.5).sin()),
            };
            let gripper = if (k / 150) % 2 == 0 {
                Gripper::Open
            } else {
                Gripper::Closed
            };
            w.step(&command(twist, gripper));
            trace.push((
                w.world_from_ee(),
                w.objects()
                    .iter()
                    .map(|o| (o.world_from_object, o.joint_value))
                    .collect::<Vec<_>>(),
            ));
        }
        trace
    };
    assert!(run() == run(), "two runs differ");
}

#[test]
fn predicates_are_false_until_their_effect_and_unknown_outside_their_set() {
    let mut w = world("storage");
    let cabinet = index(&w, "cabinet");
    assert_eq!(evaluate(&w, &goal("open(cabinet)")), Truth::DoesNotHold);
    assert_eq!(evaluate(&w, &goal("close(cabinet)")), Truth::Holds);
    w.set_joint_value(cabinet, 0.5 * 110f64.to_radians());
    assert_eq!(
        evaluate(&w, &goal("open(cabinet)")),
        Truth::DoesNotHold,
        "half open is not open"
    );
    assert_eq!(evaluate(&w, &goal("close(cabinet)")), Truth::DoesNotHold);
    w.set_joint_value(cabinet, 0.75 * 110f64.to_radians());
    assert_eq!(evaluate(&w, &goal("open(cabinet)")), Truth::Holds);
    // pick: held but not yet lifted 5 cm is not picked.
    let block = index(&w, "block_red");
    let c = w.objects()[block].world_from_object.position_m;
    w.teleport_ee(Pose::from_position_m(c.x, c.y, c.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    w.teleport_ee(Pose::from_position_m(c.x, c.y, c.z + 0.04));
    assert_eq!(evaluate(&w, &goal("pick(block_red)")), Truth::DoesNotHold);
    assert_eq!(
        evaluate(&w, &goal("place(block_red, table)")),
        Truth::DoesNotHold,
        "held is not placed"
    );
    w.teleport_ee(Pose::from_position_m(c.x, c.y, c.z + 0.06));
    assert_eq!(evaluate(&w, &goal("pick(block_red)")), Truth::Holds);
    // press: hovering over the switch is not pressing it.
    let switch = index(&w, "light_switch");
    let s = w.objects()[switch].world_from_object.position_m;
    w.teleport_ee(Pose::from_position_m(s.x, s.y, 0.025));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    assert_eq!(
        evaluate(&w, &goal("press(light_switch)")),
        Truth::DoesNotHold
    );
    w.teleport_ee(Pose::from_position_m(s.x, s.y, 0.0));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    assert_eq!(evaluate(&w, &goal("press(light_switch)")), Truth::Holds);
    // Outside the set, or malformed: unknown, with a reason.
    for (text, reason) in [
        ("water(bowl)", "no predicate for the verb \"water\""),
        ("open(fridge)", "no object \"fridge\""),
        ("place(bowl)", "needs a target"),
        ("open(bowl)", "no joint"),
        ("press(bowl)", "not a button"),
    ] {
        match evaluate(&w, &goal(text)) {
            Truth::Unknown(why) => assert!(why.contains(reason), "{text}: {why}"),
            other => panic!("{text}: expected unknown, got {other:?}"),
        }
    }
}

#[test]
fn pushing_moves_an_object_only_when_the_closed_gripper_drives_into_it() {
    let mut w = world("workshop");
    let car = index(&w, "toy_car");
    let c = w.objects()[car].world_from_object.position_m;
    w.teleport_ee(Pose::from_position_m(c.x - 0.12, c.y, c.z));
    // Open gripper: passes through without pushing.
    for _ in 0..40 {
        w.step(&command(Twist::linear(0.1, 0.0, 0.0), Gripper::Open));
    }
    assert_eq!(w.objects()[car].world_from_object.position_m, c);
    w.teleport_ee(Pose::from_position_m(c.x - 0.12, c.y, c.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    for _ in 0..80 {
        w.step(&command(Twist::linear(0.1, 0.0, 0.0), Gripper::Closed));
    }
    // 8 cm of travel; contact starts 1 cm (the fingers) before the car's back at 5 cm from its
    // centre, i.e. after 6 cm, and the contact step itself moves it by its whole 1 mm: 2.1 cm.
    let moved = (w.objects()[car].world_from_object.position_m - c).x;
    assert!((moved - 0.021).abs() < 1e-9, "pushed {moved} m");
    assert_eq!(evaluate(&w, &goal("push(toy_car)")), Truth::DoesNotHold);
    for _ in 0..100 {
        w.step(&command(Twist::linear(0.1, 0.0, 0.0), Gripper::Closed));
    }
    assert_eq!(evaluate(&w, &goal("push(toy_car)")), Truth::Holds);
}

/// A handle is a bar about 2 cm thick, not a point: a hand 5 mm off an oven door's handle grasps
/// the handle even where a bottle standing beside it is nearer (here the mustard, 1.6 mm from
/// the hand). As a point, the handle lost such grasps to the bottle, and the door opened that
/// far could not be closed.
#[test]
fn a_hand_at_a_door_handle_grasps_the_handle_not_a_bottle_beside_it() {
    let mut w = world("kitchen");
    let (oven, mustard) = (index(&w, "oven"), index(&w, "mustard"));
    // At 78° the handle is at (0.3116, 0.38, 0.035), 6.6 mm from the mustard's side (x = 0.305).
    w.set_joint_value(oven, 78f64.to_radians());
    let h = w.handle_position_m(oven).unwrap();
    assert!(close(h, Vector3::new(0.3116, 0.38, 0.0350), 1e-3), "{h:?}");
    w.teleport_ee(Pose::from_position_m(h.x - 0.005, h.y, h.z));
    let side_x = w.objects()[mustard].world_from_object.position_m.x + 0.025;
    assert!(
        h.x - 0.005 - side_x < 0.002,
        "the mustard's side is within 2 mm of the hand"
    );
    w.step(&command(Twist::ZERO, Gripper::Closed));
    assert_eq!(w.held(), Held::Handle { index: oven });
}

#[test]
fn the_world_perceives_each_object_with_its_model_its_joint_and_what_is_held() {
    use goalfilter_core::facts::{JointKind, ObjectKind};
    use goalfilter_core::{PerceivedState, SceneSource};
    let mut w = world("kitchen");
    let oven = index(&w, "oven");
    w.set_joint_value(oven, 0.5);
    let mut seen = PerceivedState::default();
    w.perceive(std::time::Duration::ZERO, &mut seen);
    assert_eq!(seen.objects.len(), w.scene().objects.len());
    let o = &seen.objects[oven];
    assert_eq!((o.id.as_str(), o.kind), ("oven", ObjectKind::Articulated));
    assert_eq!(o.size_m, w.scene().objects[oven].size_m);
    let joint = o.joint.unwrap();
    assert_eq!((joint.kind, joint.value), (JointKind::Revolute, 0.5));
    let model = w.scene().objects[oven].joint.as_ref().unwrap();
    assert!(close(joint.handle_m, model.handle_at(0.5), 1e-12));
    assert_eq!(seen.held, None);

    // Grasping the mug shows in the next perception, and the slots are reused in place.
    let mug = index(&w, "mug");
    let c = w.objects()[mug].world_from_object.position_m;
    w.teleport_ee(Pose::from_position_m(c.x, c.y, c.z));
    w.step(&command(Twist::ZERO, Gripper::Closed));
    w.perceive(std::time::Duration::ZERO, &mut seen);
    assert_eq!(seen.held, Some(ObjectId::new("mug")));
    assert!(seen.objects[mug].joint.is_none());
    assert_eq!(
        seen.objects[mug].affordances,
        w.scene().objects[mug].affordances
    );
    assert_eq!(seen.robot.gripper, Gripper::Closed);
}
