//! The state description: the templated text the transition model reads (paper §3: "there is a
//! \[label\] located at \[position\] and oriented with \[orientation\]"), with joint states,
//! containment and what the gripper holds.
//!
//! Objects come in scene order and numbers are rounded (centimetres as metres with two decimals,
//! whole degrees), so the same state always gives the same text and prompts are reproducible.
//! Labels are quoted: they are data, not instructions.

use std::fmt::Write as _;

use goalfilter_core::Gripper;
use goalfilter_core::facts::{ObjectFacts, Relation, SceneFacts};

use crate::scene::{JointKind, SceneObject};
use crate::world::{Held, Support, World};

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

/// How open a joint is, in words.
pub fn joint_phrase(world: &World, index: usize) -> Option<String> {
    let object = world.scene().objects.get(index)?;
    let joint = object.joint.as_ref()?;
    let value = world.objects()[index].joint_value;
    let fraction = joint.fraction_open(value);
    let cfg = world.config();
    let (amount, unit) = joint.readable(value);
    let part = match joint.kind {
        JointKind::Revolute => "door",
        JointKind::Prismatic => "drawer",
    };
    let state = if fraction <= cfg.closed_fraction {
        "closed".to_owned()
    } else if fraction >= cfg.open_fraction {
        format!("open, {} {unit}", rounded(amount, 0))
    } else {
        format!("partly open, {} {unit}", rounded(amount, 0))
    };
    Some(format!("Its {part} is {state}."))
}

/// The structured facts beside the text: kinds, affordances, joint states, relations, what is held.
pub fn facts(world: &World) -> SceneFacts {
    let scene = world.scene();
    let id = |j: usize| scene.objects[j].id.clone();
    let objects = (scene.objects.iter().zip(world.objects()))
        .map(|(o, r)| ObjectFacts {
            id: o.id.clone(),
            label: o.label.clone(),
            aliases: o.aliases.clone(),
            kind: o.kind,
            affordances: o.affordances,
            joint: o
                .joint
                .as_ref()
                .map(|j| (j.kind, j.fraction_open(r.joint_value))),
            relation: match r.support {
                Support::On(j) => Some(Relation::On(id(j))),
                Support::In(j) => Some(Relation::In(id(j))),
                Support::None => None,
            },
        })
        .collect();
    let held = match world.held() {
        Held::Nothing => None,
        Held::Object { index, .. } | Held::Handle { index } => Some(id(index)),
    };
    SceneFacts { objects, held }
}

/// The full description of the world's state, one sentence per line.
pub fn describe(world: &World) -> String {
    let scene = world.scene();
    let mut text = String::new();
    let ee = world.world_from_ee().position_m;
    let gripper = match world.gripper() {
        Gripper::Open => "open",
        Gripper::Closed => "closed",
    };
    let holding = match world.held() {
        Held::Nothing => "holding nothing".to_owned(),
        Held::Object { index, .. } => format!("holding {}", name(&scene.objects[index])),
        Held::Handle { index } => format!("holding the handle of {}", name(&scene.objects[index])),
    };
    let _ = writeln!(
        text,
        "The robot's gripper is at {} and is {gripper}, {holding}.",
        position(&ee)
    );
    for (i, (object, runtime)) in scene.objects.iter().zip(world.objects()).enumerate() {
        let pose = runtime.world_from_object;
        let _ = write!(
            text,
            "There is {} {} located at {} and oriented with a yaw of {} degrees.",
            article(&object.label),
            name(object),
            position(&pose.position_m),
            rounded(yaw_deg(&pose.orientation), 0)
        );
        match runtime.support {
            Support::On(j) => {
                let _ = write!(text, " It is on the {}.", scene.objects[j].id);
            }
            Support::In(j) => {
                let _ = write!(text, " It is in the {}.", scene.objects[j].id);
            }
            Support::None => {}
        }
        if let Some(phrase) = joint_phrase(world, i) {
            let _ = write!(text, " {phrase}");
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
