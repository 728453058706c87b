//! The rules a step applies: grasping and releasing, settling, driving a joint through its
//! handle, pushing, pressing, pouring and wiping. Each is a small explicit function of the world.

use nalgebra::Vector3;

use goalfilter_core::judge::{FLOOR_M, POUR_MARGIN_M, SETTLE_RISE_M, tilt_rad};
use goalfilter_core::{Gripper, Pose};

use crate::scene::{JointKind, ObjectKind, SceneObject, Shape};
use crate::world::{Held, Support, World};

/// Half the width of the closed fingers: how near an object's side pushing starts.
const FINGER_RADIUS_M: f64 = 0.01;

/// `a⁻¹ · b` for rigid poses.
fn relative(a: &Pose, b: &Pose) -> Pose {
    let inverse = a.orientation.inverse();
    Pose {
        position_m: inverse * (b.position_m - a.position_m),
        orientation: inverse * b.orientation,
    }
}

/// Radius of a door's or drawer's handle bar: 1 cm (a 2 cm bar, about what oven and cabinet
/// handles are).
const HANDLE_RADIUS_M: f64 = 0.01;

/// Distance from a world point to an object's solid (0 inside).
fn distance_to(object: &SceneObject, world_from_object: &Pose, p: &Vector3<f64>) -> f64 {
    let local = world_from_object.orientation.inverse() * (p - world_from_object.position_m);
    let half = object.half_size_m();
    match object.shape {
        Shape::Box => {
            let outside = local.abs() - half;
            outside.map(|v| v.max(0.0)).norm()
        }
        Shape::Cylinder => {
            let radial = (local.xy().norm() - half.x).max(0.0);
            let vertical = (local.z.abs() - half.z).max(0.0);
            radial.hypot(vertical)
        }
    }
}

/// Top and bottom heights of an upright object at `pose`.
fn top_z(object: &SceneObject, pose: &Pose) -> f64 {
    pose.position_m.z + object.half_size_m().z
}

fn bottom_z(object: &SceneObject, pose: &Pose) -> f64 {
    pose.position_m.z - object.half_size_m().z
}

/// Closing the gripper: grasp the nearest handle or graspable object within tolerance.
pub(crate) fn grasp(world: &mut World) {
    if world.held != Held::Nothing {
        return;
    }
    let ee = world.ee.position_m;
    let tolerance = world.cfg.grasp_tolerance_m;
    // Nearest surface first; among equals (inside a container the gripper is at distance 0 from
    // both), the nearest centre, then the smaller object: it takes the bowl's contents, not the bowl.
    let mut best: Option<((f64, f64, f64), Held)> = None;
    for (i, (object, runtime)) in world.scene.objects.iter().zip(&world.objects).enumerate() {
        let candidate = if object.joint.is_some() {
            world.handle_position_m(i).map(|h| {
                // A handle is a bar, not a point: its surface is `HANDLE_RADIUS_M` from the
                // point it is given by. As a point, a bottle standing 6.6 mm off an oven door's
                // handle was nearer a hand a few millimetres off the handle and took the grasp
                // meant for the door.
                let d = (h - ee).norm();
                (
                    ((d - HANDLE_RADIUS_M).max(0.0), d, 0.0),
                    Held::Handle { index: i },
                )
            })
        } else if object.affordances.graspable {
            let pose = runtime.world_from_object;
            Some((
                (
                    distance_to(object, &pose, &ee),
                    (pose.position_m - ee).norm(),
                    object.size_m.product(),
                ),
                Held::Object {
                    index: i,
                    ee_from_object: relative(&world.ee, &pose),
                    grasped_bottom_z_m: bottom_z(object, &pose),
                },
            ))
        } else {
            None
        };
        if let Some((d, held)) = candidate
            && d.0 <= tolerance
            && best.is_none_or(|(b, _)| d < b)
        {
            best = Some((d, held));
        }
    }
    if let Some((_, held)) = best {
        if let Held::Object { index, .. } = held {
            world.objects[index].support = Support::None;
        }
        world.held = held;
    }
}

/// Opening the gripper: let go; a carried object settles.
pub(crate) fn release(world: &mut World) {
    let held = std::mem::replace(&mut world.held, Held::Nothing);
    if let Held::Object { index, .. } = held {
        settle(world, index);
    }
}

/// The support an object would come to rest on if dropped from where it is: the highest
/// surface top or open container floor under its centre whose resting height is at most
/// `rise_m` above its current centre, or a surface (not a container) whose top is below its
/// centre however deep its bottom went into it: the kinematic hand can push a held object into
/// another, which a real one cannot, and a block let go sunk 2 cm into the block it was stacked
/// on would otherwise fall through it to the table and stand inside it. Returns the support and
/// the resting centre height.
pub(crate) fn support_below(world: &World, i: usize, rise_m: f64) -> Option<(Support, f64)> {
    let object = &world.scene.objects[i];
    let pose = world.objects[i].world_from_object;
    let centre = pose.position_m;
    let half_z = object.half_size_m().z;
    let held = match world.held {
        Held::Object { index, .. } => Some(index),
        _ => None,
    };
    let mut best: Option<(Support, f64)> = None;
    for (j, (other, runtime)) in world.scene.objects.iter().zip(&world.objects).enumerate() {
        if j == i || Some(j) == held {
            continue;
        }
        let other_pose = runtime.world_from_object;
        if !other.footprint_contains(&other_pose, &centre, 0.0) {
            continue;
        }
        let open = other
            .joint
            .as_ref()
            .is_none_or(|joint| joint.fraction_open(runtime.joint_value) >= 0.5);
        let mut consider = |support: Support, z: f64, reach: bool| {
            if (reach || z <= centre.z + rise_m) && best.is_none_or(|(_, b)| z > b) {
                best = Some((support, z));
            }
        };
        if other.affordances.container && open {
            consider(
                Support::In(j),
                bottom_z(other, &other_pose) + FLOOR_M + half_z,
                false,
            );
        }
        if other.affordances.surface {
            let top = top_z(other, &other_pose);
            // Not a container's top: what sinks into a container is in it.
            let sunk_in = top <= centre.z && !other.affordances.container;
            consider(Support::On(j), top + half_z, sunk_in);
        }
    }
    best
}

/// Puts a released object down upright (keeping its heading) on the support below it, or on the
/// floor (z = 0) when there is none.
pub(crate) fn settle(world: &mut World, i: usize) {
    let half_z = world.scene.objects[i].half_size_m().z;
    let (support, z) = support_below(world, i, SETTLE_RISE_M).unwrap_or((Support::None, half_z));
    let runtime = &mut world.objects[i];
    let heading = runtime.world_from_object.orientation * Vector3::x();
    let yaw = heading.y.atan2(heading.x);
    let mut position = runtime.world_from_object.position_m;
    position.z = z;
    runtime.world_from_object = Pose::from_position_yaw(position, yaw);
    runtime.support = support;
}

/// A held handle turns its hinge or slides its drawer by the end effector's motion projected on
/// the joint's degree of freedom; the end effector is then put back on the handle's path.
pub(crate) fn drive_joint(world: &mut World, i: usize) {
    let Some(joint) = world.scene.objects[i].joint.clone() else {
        return;
    };
    let Some(handle) = world.handle_position_m(i) else {
        return;
    };
    let body = world.objects[i].world_from_object;
    let axis = body.orientation * joint.axis.into_inner();
    let pull = world.ee.position_m - handle;
    let value = world.objects[i].joint_value;
    let change = match joint.kind {
        JointKind::Revolute => {
            let origin = body.transform_point_m(&joint.origin_m);
            let arm = handle - origin;
            let tangent = axis.cross(&arm);
            let radius = tangent.norm();
            if radius < 1e-9 {
                0.0
            } else {
                pull.dot(&tangent) / (radius * radius)
            }
        }
        JointKind::Prismatic => pull.dot(&axis),
    };
    let new_value = (value + change).clamp(joint.lower, joint.upper);
    world.objects[i].joint_value = new_value;
    if joint.kind == JointKind::Prismatic {
        // Contents ride in the drawer.
        let shift = axis * (new_value - value);
        for runtime in &mut world.objects {
            if runtime.support == Support::In(i) {
                runtime.world_from_object.position_m += shift;
            }
        }
    }
    if let Some(on_path) = world.handle_position_m(i) {
        world.ee.position_m = on_path;
    }
}

/// The closed, empty gripper moving through a rigid object's side pushes it along the table.
pub(crate) fn push(world: &mut World, before: Vector3<f64>) {
    if world.gripper != Gripper::Closed || world.held != Held::Nothing {
        return;
    }
    let mut motion = world.ee.position_m - before;
    motion.z = 0.0;
    if motion.norm_squared() == 0.0 {
        return;
    }
    let ee = world.ee.position_m;
    for i in 0..world.objects.len() {
        let object = &world.scene.objects[i];
        if object.kind != ObjectKind::Rigid {
            continue;
        }
        let pose = world.objects[i].world_from_object;
        let inside = object.footprint_contains(&pose, &ee, FINGER_RADIUS_M)
            && ee.z >= bottom_z(object, &pose)
            && ee.z <= top_z(object, &pose);
        let toward = (pose.position_m - before).xy().dot(&motion.xy()) > 0.0;
        if inside && toward {
            world.objects[i].world_from_object.position_m += motion;
            let still_supported = match world.objects[i].support {
                Support::On(j) | Support::In(j) => world.scene.objects[j].footprint_contains(
                    &world.objects[j].world_from_object,
                    &world.objects[i].world_from_object.position_m,
                    0.0,
                ),
                Support::None => false,
            };
            if !still_supported {
                settle(world, i);
            }
        }
    }
}

/// The end effector pushed into a button presses it (latched).
pub(crate) fn press(world: &mut World) {
    let ee = world.ee.position_m;
    let depth = world.cfg.press_depth_m;
    for (object, runtime) in world.scene.objects.iter().zip(world.objects.iter_mut()) {
        if object.affordances.button
            && object.footprint_contains(&runtime.world_from_object, &ee, 0.0)
            && ee.z <= top_z(object, &runtime.world_from_object) - depth
            && ee.z >= bottom_z(object, &runtime.world_from_object)
        {
            runtime.pressed = true;
        }
    }
}

/// A held pourable tilted past the pour angle above a container pours into it; after the pour
/// duration the container counts as poured into (latched on the pourable).
pub(crate) fn pour(world: &mut World, dt_s: f64) {
    let Held::Object { index, .. } = world.held else {
        world.progress.pouring = None;
        return;
    };
    if !world.scene.objects[index].affordances.pourable {
        return;
    }
    let pose = world.objects[index].world_from_object;
    let tilt = tilt_rad(&pose.orientation);
    let target = (tilt >= world.cfg.pour_tilt_rad)
        .then(|| {
            world
                .scene
                .objects
                .iter()
                .zip(&world.objects)
                .enumerate()
                .position(|(j, (o, r))| {
                    j != index
                        && o.affordances.container
                        && o.footprint_contains(
                            &r.world_from_object,
                            &pose.position_m,
                            POUR_MARGIN_M,
                        )
                        && pose.position_m.z > top_z(o, &r.world_from_object) - POUR_MARGIN_M
                })
        })
        .flatten();
    let Some(j) = target else {
        world.progress.pouring = None;
        return;
    };
    let so_far = match world.progress.pouring {
        Some((k, s)) if k == j => s + dt_s,
        _ => dt_s,
    };
    world.progress.pouring = Some((j, so_far));
    if so_far >= world.cfg.pour_duration.as_secs_f64()
        && !world.objects[index].poured_into.contains(&j)
    {
        world.objects[index].poured_into.push(j);
    }
}

/// A held wiper moved over a surface just above it wipes it; after the wipe length the surface
/// counts as wiped (latched on the wiper).
pub(crate) fn wipe(world: &mut World, before: Vector3<f64>) {
    let Held::Object { index, .. } = world.held else {
        world.progress.wiping = None;
        return;
    };
    let wiper = &world.scene.objects[index];
    if !wiper.affordances.wiper {
        return;
    }
    let pose = world.objects[index].world_from_object;
    let bottom = bottom_z(wiper, &pose);
    let height = world.cfg.wipe_height_m;
    // The surface just under the wiper: of those within reach, the one whose top is nearest.
    let mut surface: Option<(usize, f64)> = None;
    for (j, (o, r)) in world.scene.objects.iter().zip(&world.objects).enumerate() {
        let gap = (bottom - top_z(o, &r.world_from_object)).abs();
        if j != index
            && o.affordances.surface
            && gap <= height
            && o.footprint_contains(&r.world_from_object, &pose.position_m, 0.0)
            && surface.is_none_or(|(_, g)| gap < g)
        {
            surface = Some((j, gap));
        }
    }
    let surface = surface.map(|(j, _)| j);
    let Some(j) = surface else {
        world.progress.wiping = None;
        return;
    };
    let stroke = (world.ee.position_m - before).xy().norm();
    let so_far = match world.progress.wiping {
        Some((k, m)) if k == j => m + stroke,
        _ => stroke,
    };
    world.progress.wiping = Some((j, so_far));
    if so_far >= world.cfg.wipe_length_m && !world.objects[index].wiped.contains(&j) {
        world.objects[index].wiped.push(j);
    }
}
