//! Goal predicates: whether an `ACTION(OBJECT)` goal holds in a world state.
//!
//! The simulator knows a closed set of verbs ([`Verb`]). A goal with any other verb is *unknown
//! to the simulator*: the system under test may still propose it and assist it, but the simulator
//! cannot mark it done, so an evaluation counts it as not achieved and says so.

use goalfilter_core::Goal;

use crate::scene::ObjectKind;
use crate::world::{Held, Support, World};

pub use goalfilter_core::judge::{Truth, Verb};

/// Whether `goal` holds in `world`.
pub fn evaluate(world: &World, goal: &Goal) -> Truth {
    let (verb, object, target) =
        match goalfilter_core::judge::resolve(goal, |id| world.scene().index_of(id)) {
            Ok(resolved) => resolved,
            Err(unknown) => return unknown,
        };
    let cfg = world.config();
    let runtime = &world.objects()[object];
    let scene_object = &world.scene().objects[object];
    let joint_fraction = || {
        scene_object
            .joint
            .as_ref()
            .map(|j| j.fraction_open(runtime.joint_value))
    };
    let holds = match verb {
        Verb::Pick => match world.held() {
            Held::Object {
                index,
                grasped_bottom_z_m,
                ..
            } if index == object => {
                let bottom = runtime.world_from_object.position_m.z - scene_object.half_size_m().z;
                bottom - grasped_bottom_z_m >= cfg.lift_height_m
            }
            _ => false,
        },
        Verb::Place => {
            let t = target.unwrap_or(usize::MAX);
            !is_held(world, object)
                && matches!(runtime.support, Support::On(s) | Support::In(s) if s == t)
        }
        Verb::Stack => {
            let t = target.unwrap_or(usize::MAX);
            !is_held(world, object)
                && runtime.support == Support::On(t)
                && world.scene().objects[t].kind == ObjectKind::Rigid
        }
        Verb::Open => match joint_fraction() {
            Some(f) => f >= cfg.open_fraction,
            None => return Truth::Unknown(format!("{} has no joint to open", goal.object)),
        },
        Verb::Close => match joint_fraction() {
            Some(f) => f <= cfg.closed_fraction,
            None => return Truth::Unknown(format!("{} has no joint to close", goal.object)),
        },
        Verb::Pour => runtime.poured_into.contains(&target.unwrap_or(usize::MAX)),
        Verb::Wipe => match target {
            // wipe(wiper, surface)
            Some(surface) => runtime.wiped.contains(&surface),
            // wipe(surface), by any wiper
            None => world.objects().iter().any(|r| r.wiped.contains(&object)),
        },
        Verb::Push => {
            let moved = runtime.world_from_object.position_m - runtime.start_position_m;
            moved.xy().norm() >= cfg.push_distance_m
        }
        Verb::Press => {
            if !scene_object.affordances.button {
                return Truth::Unknown(format!("{} is not a button", goal.object));
            }
            runtime.pressed
        }
    };
    if holds {
        Truth::Holds
    } else {
        Truth::DoesNotHold
    }
}

fn is_held(world: &World, object: usize) -> bool {
    matches!(world.held(), Held::Object { index, .. } if index == object)
}
