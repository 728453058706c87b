//! Carrying out a goal the way a history claims it was done: the scripted operator's motion,
//! but only when the goal can be done in the state it meets (nothing is picked with the hand
//! full, nothing is put into a closed oven), and only counted when its predicate then holds.
//! `goalfilter propose --history` and `skills learn --after` rebuild a state this way, so an
//! impossible history is an error naming the goal and why, not a bread inside a closed oven.

use goalfilter_core::{Goal, ObjectId};

use crate::error::{Result, SimError};
use crate::predicates::{Truth, Verb, evaluate};
use crate::script::ScriptedOperator;
use crate::world::{Held, Support};

fn cannot(goal: &Goal, reason: String) -> SimError {
    SimError::Script {
        goal: goal.to_string(),
        reason,
    }
}

impl ScriptedOperator {
    /// Why `goal` cannot be carried out in the world as it is now, if it cannot.
    pub fn why_not(&self, goal: &Goal) -> Option<String> {
        let world = &self.world;
        let scene = world.scene();
        let Some(verb) = Verb::from_action(goal.action.as_str()) else {
            return Some(format!(
                "the simulator has no verb {:?}",
                goal.action.as_str()
            ));
        };
        let index = |id: &ObjectId| scene.index_of(id);
        let Some(o) = index(&goal.object) else {
            return Some(format!(
                "no object {:?}; the scene has {}",
                goal.object.as_str(),
                scene.object_ids()
            ));
        };
        let t = match &goal.target {
            Some(id) => match index(id) {
                Some(t) => Some(t),
                None => {
                    return Some(format!(
                        "no target object {:?}; the scene has {}",
                        id.as_str(),
                        scene.object_ids()
                    ));
                }
            },
            None if verb.needs_target() => return Some(format!("{goal} needs a target")),
            None => None,
        };
        let id = |i: usize| scene.objects[i].id.as_str();
        let held = match world.held() {
            Held::Object { index, .. } => Some(index),
            _ => None,
        };
        let closed = |c: usize| {
            scene.objects[c].joint.as_ref().is_some_and(|j| {
                j.fraction_open(world.objects()[c].joint_value) < world.config().open_fraction
            })
        };
        match verb {
            Verb::Pick => {
                if !scene.objects[o].affordances.graspable {
                    return Some(format!("{} cannot be grasped", id(o)));
                }
                if let Some(h) = held {
                    return Some(format!("the hand already holds {} (place it first)", id(h)));
                }
                if let Support::In(c) = world.objects()[o].support
                    && closed(c)
                {
                    return Some(format!("{} is inside {}, which is closed", id(o), id(c)));
                }
            }
            Verb::Place | Verb::Stack | Verb::Pour => {
                if held != Some(o) {
                    return Some(format!("{} is not in the hand (pick it first)", id(o)));
                }
                if let Some(t) = t
                    && scene.objects[t].affordances.container
                    && closed(t)
                {
                    return Some(format!("{} is closed (open it first)", id(t)));
                }
            }
            Verb::Open | Verb::Close => {
                if scene.objects[o].joint.is_none() {
                    return Some(format!("{} has no door or drawer", id(o)));
                }
                if let Some(h) = held {
                    return Some(format!("the hand holds {}; a handle needs it free", id(h)));
                }
            }
            Verb::Wipe => {
                let wiper = t.map_or(held, |_| Some(o));
                if !wiper.is_some_and(|w| held == Some(w) && scene.objects[w].affordances.wiper) {
                    return Some("no wiper is in the hand (pick one first)".to_owned());
                }
            }
            Verb::Push | Verb::Press => {
                if let Some(h) = held {
                    return Some(format!("the hand holds {}", id(h)));
                }
            }
        }
        None
    }

    /// Carries out `goal` if it can be done now ([`Self::why_not`]) and checks that its
    /// predicate holds afterwards (a verb the simulator cannot judge is taken as done).
    ///
    /// # Errors
    /// [`SimError::Script`] naming the goal and why it cannot be done, or that it did not hold.
    pub fn carry_out(&mut self, goal: &Goal) -> Result<()> {
        if let Some(why) = self.why_not(goal) {
            return Err(cannot(goal, format!("cannot be carried out: {why}")));
        }
        self.achieve(goal)?;
        match evaluate(&self.world, goal) {
            Truth::Holds | Truth::Unknown(_) => Ok(()),
            Truth::DoesNotHold => Err(cannot(
                goal,
                "was carried out but does not hold afterwards".to_owned(),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::builtin_scene;
    use crate::world::{SimConfig, World};

    fn kitchen() -> ScriptedOperator {
        ScriptedOperator::new(World::new(
            builtin_scene("kitchen").unwrap(),
            SimConfig::default(),
        ))
    }

    fn carry(op: &mut ScriptedOperator, goals: &[&str]) -> std::result::Result<(), String> {
        for g in goals {
            op.carry_out(&g.parse().unwrap())
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    #[test]
    fn a_possible_history_is_carried_out() {
        let mut op = kitchen();
        carry(
            &mut op,
            &[
                "open(oven)",
                "pick(bread)",
                "place(bread, oven)",
                "close(oven)",
                "pick(sponge)",
                "wipe(sponge, plate)",
            ],
        )
        .unwrap();
    }

    /// The two histories, refused with the goal and the reason.
    #[test]
    fn an_impossible_history_names_the_goal_and_why() {
        let e = carry(&mut kitchen(), &["pick(bread)", "place(bread, oven)"]).unwrap_err();
        assert!(
            e.contains("place(bread, oven)") && e.contains("oven is closed"),
            "{e}"
        );
        let e = carry(&mut kitchen(), &["pick(mug)", "pick(bread)"]).unwrap_err();
        assert!(
            e.contains("pick(bread)") && e.contains("already holds mug"),
            "{e}"
        );
        let e = carry(&mut kitchen(), &["place(bread, plate)"]).unwrap_err();
        assert!(e.contains("bread is not in the hand"), "{e}");
        let e = carry(&mut kitchen(), &["wipe(plate)"]).unwrap_err();
        assert!(e.contains("no wiper is in the hand"), "{e}");
        let e = carry(&mut kitchen(), &["open(plate)"]).unwrap_err();
        assert!(e.contains("plate has no door"), "{e}");
        let e = carry(&mut kitchen(), &["open(ovn)"]).unwrap_err();
        assert!(e.contains("no object \"ovn\"") && e.contains("oven"), "{e}");
    }
}
