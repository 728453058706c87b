//! The state description: the templated text the transition model reads (paper §3: "there is a
//! \[label\] located at \[position\] and oriented with \[orientation\]"), with joint states,
//! containment and what the gripper holds.
//!
//! Objects come in scene order and numbers are rounded (centimetres as metres with two decimals,
//! whole degrees), so the same state always gives the same text and prompts are reproducible.
//! Labels are quoted: they are data, not instructions.

use std::fmt::Write as _;

use goalfilter_core::facts::{ObjectFacts, Relation, SceneFacts};
use goalfilter_core::{Gripper, JointState, PerceivedState, SceneSource};

use crate::scene::{JointKind, Scene, SceneObject};
use crate::world::{Support, World};

/// Formats a number rounded half away from zero to `decimals`, without a negative zero; every
/// number in a description goes through it.
pub fn rounded(v: f64, decimals: usize) -> String {
    let scale = 10f64.powi(i32::try_from(decimals).unwrap_or(0));
    let r = (v * scale).round() / scale;
    let r = if r == 0.0 { 0.0 } else { r };
    format!("{r:.decimals$}")
}

fn position(p: &nalgebra::Vector3<f64>) -> String {
    format!(
        "({}, {}, {}) m",
        rounded(p.x, 2),
        rounded(p.y, 2),
        rounded(p.z, 2)
    )
}

fn yaw_deg(object_orientation: &nalgebra::UnitQuaternion<f64>) -> f64 {
    let heading = object_orientation * nalgebra::Vector3::x();
    heading.y.atan2(heading.x).to_degrees()
}

fn name(object: &SceneObject) -> String {
    format!("\"{}\" (id {})", object.label, object.id)
}

/// "a" or "an", by the label's first letter.
fn article(label: &str) -> &'static str {
    if label.starts_with(['a', 'e', 'i', 'o', 'u', 'A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    }
}

/// How open a joint is, in words, with the simulator's thresholds.
pub fn joint_phrase(world: &World, index: usize) -> Option<String> {
    let joint = perceived(world).objects.get(index)?.joint?;
    let cfg = world.config();
    Some(joint_phrase_of(
        &joint,
        cfg.open_fraction,
        cfg.closed_fraction,
    ))
}

/// How open a perceived joint is, in words: closed at most `closed_fraction` of its range open,
/// open from `open_fraction`, partly open between.
pub fn joint_phrase_of(joint: &JointState, open_fraction: f64, closed_fraction: f64) -> String {
    let fraction = ((joint.value - joint.lower) / (joint.upper - joint.lower)).clamp(0.0, 1.0);
    let (amount, unit, part) = match joint.kind {
        JointKind::Revolute => (joint.value.to_degrees(), "degrees", "door"),
        JointKind::Prismatic => (joint.value * 100.0, "cm", "drawer"),
    };
    let state = if fraction <= closed_fraction {
        "closed".to_owned()
    } else if fraction >= open_fraction {
        format!("open, {} {unit}", rounded(amount, 0))
    } else {
        format!("partly open, {} {unit}", rounded(amount, 0))
    };
    format!("Its {part} is {state}.")
}

/// What the world perceives of itself.
fn perceived(world: &World) -> PerceivedState {
    let mut seen = PerceivedState::default();
    world.perceive(std::time::Duration::ZERO, &mut seen);
    seen
}

/// The structured facts beside the text: kinds, affordances, joint states, relations, what is held.
pub fn facts(world: &World) -> SceneFacts {
    facts_of(world.scene(), &perceived(world), |i| {
        world.objects().get(i).map_or(Support::None, |r| r.support)
    })
}

/// The facts of `scene` as perceived in `seen` (objects in the scene's order), with what each
/// object rests on or in from `support` (by the object's index).
pub fn facts_of(
    scene: &Scene,
    seen: &PerceivedState,
    support: impl Fn(usize) -> Support,
) -> SceneFacts {
    let id = |j: usize| scene.objects[j].id.clone();
    let objects = (scene.objects.iter().zip(&seen.objects).enumerate())
        .map(|(i, (o, r))| ObjectFacts {
            id: o.id.clone(),
            label: o.label.clone(),
            aliases: o.aliases.clone(),
            kind: o.kind,
            affordances: o.affordances,
            joint: r.joint.map(|j| {
                (
                    j.kind,
                    ((j.value - j.lower) / (j.upper - j.lower)).clamp(0.0, 1.0),
                )
            }),
            relation: match support(i) {
                Support::On(j) => Some(Relation::On(id(j))),
                Support::In(j) => Some(Relation::In(id(j))),
                Support::None => None,
            },
        })
        .collect();
    let held = seen.held.clone().or_else(|| seen.handle_held.clone());
    SceneFacts { objects, held }
}

/// The full description of the world's state, one sentence per line.
pub fn describe(world: &World) -> String {
    let cfg = world.config();
    describe_of(
        world.scene(),
        &perceived(world),
        |i| world.objects().get(i).map_or(Support::None, |r| r.support),
        (cfg.open_fraction, cfg.closed_fraction),
    )
}

/// The description of `scene` as perceived in `seen` (objects in the scene's order), with what
/// each object rests on or in from `support`, and joints judged open and closed at `fractions`
/// (open from, closed up to).
pub fn describe_of(
    scene: &Scene,
    seen: &PerceivedState,
    support: impl Fn(usize) -> Support,
    fractions: (f64, f64),
) -> String {
    let mut text = String::new();
    let ee = seen.robot.world_from_ee.position_m;
    let gripper = match seen.robot.gripper {
        Gripper::Open => "open",
        Gripper::Closed => "closed",
    };
    let named =
        |id: &goalfilter_core::ObjectId| scene.index_of(id).map(|i| name(&scene.objects[i]));
    let holding = match (&seen.held, &seen.handle_held) {
        (Some(o), _) => named(o).map(|n| format!("holding {n}")),
        (None, Some(o)) => named(o).map(|n| format!("holding the handle of {n}")),
        (None, None) => None,
    }
    .unwrap_or_else(|| "holding nothing".to_owned());
    let _ = writeln!(
        text,
        "The robot's gripper is at {} and is {gripper}, {holding}.",
        position(&ee)
    );
    for (i, (object, seen_object)) in scene.objects.iter().zip(&seen.objects).enumerate() {
        let pose = seen_object.world_from_object;
        let _ = write!(
            text,
            "There is {} {} located at {} and oriented with a yaw of {} degrees.",
            article(&object.label),
            name(object),
            position(&pose.position_m),
            rounded(yaw_deg(&pose.orientation), 0)
        );
        match support(i) {
            Support::On(j) => {
                let _ = write!(text, " It is on the {}.", scene.objects[j].id);
            }
            Support::In(j) => {
                let _ = write!(text, " It is in the {}.", scene.objects[j].id);
            }
            Support::None => {}
        }
        if let Some(joint) = &seen_object.joint {
            let _ = write!(
                text,
                " {}",
                joint_phrase_of(joint, fractions.0, fractions.1)
            );
        }
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{SimConfig, builtin_scene};

    #[test]
    fn rounding_is_stable_and_has_no_negative_zero() {
        assert_eq!(rounded(-0.001, 2), "0.00");
        assert_eq!(rounded(0.125, 2), "0.13");
        assert_eq!(rounded(-1.5, 0), "-2");
    }

    #[test]
    fn the_kitchen_reads_as_the_paper_templates_it() {
        let mut world = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
        let text = describe(&world);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 1 + world.scene().objects.len());
        assert_eq!(
            lines[0],
            "The robot's gripper is at (0.40, 0.00, 0.30) m and is open, holding nothing."
        );
        assert_eq!(
            lines[2],
            "There is an \"oven\" (id oven) located at (0.72, 0.38, 0.15) m and oriented with a yaw of 0 degrees. Its door is closed."
        );
        assert!(lines[4].ends_with("It is on the table."), "{}", lines[4]);
        let oven = world
            .scene()
            .index_of(&goalfilter_core::ObjectId::new("oven"))
            .unwrap();
        world.set_joint_value(oven, 70f64.to_radians());
        assert!(describe(&world).contains("Its door is open, 70 degrees."));
        world.set_joint_value(oven, 30f64.to_radians());
        assert!(describe(&world).contains("Its door is partly open, 30 degrees."));
        assert_eq!(
            describe(&world),
            describe(&world.clone()),
            "the same state reads the same"
        );
    }
}
