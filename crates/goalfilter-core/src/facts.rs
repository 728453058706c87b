//! What the transition model may know about the scene besides its text description: each
//! object's kind, affordances, joint state and what it rests on or in, and what the gripper holds.
//!
//! These are facts a robot's perception could supply. They are built once per transition (never
//! in the tick) by whoever owns the scene — the simulator, or a perception pipeline.

use serde::Deserialize;

use crate::goal::ObjectId;

/// How an object behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    /// A free body that can be grasped, carried, pushed and set down.
    Rigid,
    /// Fixed to the world: tables, shelves, hooks, buttons.
    Fixture,
    /// Fixed, with one moving part on a joint: doors and drawers.
    Articulated,
}

/// The solid an object's size describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A box of `size_m` = (x, y, z) extents.
    #[default]
    Box,
    /// An upright cylinder of diameter `size_m.x` and height `size_m.z`.
    Cylinder,
}

/// The type of a one-degree-of-freedom joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// A hinge: values are angles in radians (degrees in files).
    Revolute,
    /// A slide: values are distances in metres.
    Prismatic,
}

/// What can be done with an object.
#[allow(clippy::struct_excessive_bools)] // Independent yes/no affordances, as scene files write them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Affordances {
    /// The gripper can hold it.
    pub graspable: bool,
    /// Things can be put inside it.
    pub container: bool,
    /// Things can be put on top of it.
    pub surface: bool,
    /// It wipes (a sponge, a cloth).
    pub wiper: bool,
    /// It can be poured from (a pot, a watering can).
    pub pourable: bool,
    /// It is a button that can be pressed.
    pub button: bool,
}

/// Where an object rests.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Relation {
    /// On top of another object.
    On(ObjectId),
    /// Inside a container.
    In(ObjectId),
}

/// One object as the transition model may know it.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectFacts {
    /// Its id, as goals name it.
    pub id: ObjectId,
    /// What a detector would call it.
    pub label: String,
    /// Other names people use for it.
    pub aliases: Vec<String>,
    /// Rigid, fixture or articulated.
    pub kind: ObjectKind,
    /// What can be done with it.
    pub affordances: Affordances,
    /// For articulated objects: the joint's type and how far open it is (0 closed, 1 open).
    pub joint: Option<(JointKind, f64)>,
    /// What it rests on or in, if known.
    pub relation: Option<Relation>,
}

/// The whole scene as the transition model may know it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneFacts {
    /// The objects, in a stable order.
    pub objects: Vec<ObjectFacts>,
    /// What the gripper holds, if anything (a handle counts as its object).
    pub held: Option<ObjectId>,
}

impl SceneFacts {
    /// The facts of the object with this id.
    pub fn object(&self, id: &ObjectId) -> Option<&ObjectFacts> {
        self.objects.iter().find(|o| &o.id == id)
    }

    /// Whether one gripper can pursue `goal` from this state, by what is held and what the
    /// goal's object affords (never by labels):
    ///
    /// - picking needs a graspable object and the hand free or on that object (a grasped
    ///   object not yet lifted is a pick being finished);
    /// - opening and closing need an object with a joint, and the hand free or on that object
    ///   (its handle);
    /// - pushing needs the hand free (the closed, empty fingers push) and a loose rigid object
    ///   (a fixture or a cabinet does not slide);
    /// - pressing needs a button, and the hand not on a handle (it moves with the door);
    /// - placing, stacking, pouring and wiping with a named wiper need that object in hand;
    ///   wiping a surface needs a wiper in hand.
    ///
    /// Any other verb, and any goal whose object the facts do not know, is possible.
    pub fn feasible(&self, goal: &crate::Goal) -> bool {
        let held = self.held.as_ref();
        let free_or_on = |id: &ObjectId| held.is_none_or(|h| h == id);
        let object = self.object(&goal.object);
        let affords = |f: fn(&ObjectFacts) -> bool| object.is_none_or(f);
        match (goal.action.as_str(), &goal.target) {
            ("pick", _) => free_or_on(&goal.object) && affords(|o| o.affordances.graspable),
            ("open" | "close", _) => free_or_on(&goal.object) && affords(|o| o.joint.is_some()),
            ("push", _) => held.is_none() && affords(|o| o.kind == ObjectKind::Rigid),
            // A hand on a door's or drawer's handle moves with it: it lets go before it presses.
            ("press", _) => {
                held.is_none_or(|h| self.object(h).is_none_or(|h| h.joint.is_none()))
                    && affords(|o| o.affordances.button)
            }
            ("place" | "stack" | "pour", _) | ("wipe", Some(_)) => held == Some(&goal.object),
            ("wipe", None) => held
                .and_then(|h| self.object(h))
                .is_some_and(|h| h.affordances.wiper),
            _ => true,
        }
    }

    /// Whether `goal`, once done, is over — the person cannot carry it on and pursues another.
    /// A goal whose end is a change of grip is: a pick once its object is lifted, a place or a
    /// stack once its object is let go. A goal that moves something by degrees (a joint
    /// opened or closed, an object pushed, a pour, a wipe, a press) is not: people carry such a
    /// motion past the point where it first counts as done, to their own end of it.
    pub fn over_when_done(goal: &crate::Goal) -> bool {
        matches!(goal.action.as_str(), "pick" | "place" | "stack")
    }

    /// The wiper in hand, when the hand holds one.
    fn held_wiper(&self) -> Option<&ObjectId> {
        self.held
            .as_ref()
            .filter(|h| self.object(h).is_some_and(|o| o.affordances.wiper))
    }

    /// `goal` in its one form, as borrowed parts (verb, object, target): `place` for `stack`
    /// onto a rigid object that is no container (placing holds when the object rests on or in
    /// the target, stacking when it rests on a rigid target: with nothing to go in, the same
    /// states); `wipe(W, S)` for `wipe(S)` while the wiper `W` is in hand (the surface wiped
    /// with the wiper held, as wiping S with it names it); else as it is. Judged by kind,
    /// affordances and what is held, never by labels.
    fn canonical_parts<'a>(
        &'a self,
        goal: &'a crate::Goal,
    ) -> (&'a str, &'a ObjectId, Option<&'a ObjectId>) {
        let onto_solid = |t: &ObjectId| {
            self.object(t)
                .is_some_and(|t| t.kind == ObjectKind::Rigid && !t.affordances.container)
        };
        let verb = goal.action.as_str();
        match &goal.target {
            Some(t) if verb == "stack" && onto_solid(t) => ("place", &goal.object, Some(t)),
            None if verb == "wipe" => match self.held_wiper() {
                Some(w) if *w != goal.object => ("wipe", w, Some(&goal.object)),
                _ => (verb, &goal.object, None),
            },
            t => (verb, &goal.object, t.as_ref()),
        }
    }

    /// The one form of `goal` among goals that the same states complete ([`Self::same_goal`]):
    /// `stack(x, t)` onto a rigid object `t` that is no container is `place(x, t)`, and
    /// `wipe(s)` with a wiper `w` in hand is `wipe(w, s)`. The transition model's semantic bins
    /// then count both wordings as one goal, and its weight is not split between them. Other
    /// goals are returned as they are.
    pub fn canonical(&self, goal: &crate::Goal) -> crate::Goal {
        let (verb, object, target) = self.canonical_parts(goal);
        crate::Goal {
            action: crate::goal::Action::new(verb),
            object: object.clone(),
            target: target.cloned(),
        }
    }

    /// The facts once `goal` is done, as far as they can say: picking puts the object in hand
    /// (resting on nothing); placing or stacking lets it go onto the target, or into it when the
    /// target is a container; opening and closing move the joint all the way; pouring,
    /// pushing, pressing and wiping leave what is held, on or in what, and the joints as they
    /// are. `None` when the goal is not [feasible](Self::feasible) now, names an object the
    /// facts do not know, or has a verb whose outcome they cannot tell. For the transition
    /// model asked ahead of time which goals may follow the one the person is finishing.
    pub fn after(&self, goal: &crate::Goal) -> Option<Self> {
        if !self.feasible(goal) {
            return None;
        }
        let i = self.objects.iter().position(|o| o.id == goal.object)?;
        let mut next = self.clone();
        match (goal.action.as_str(), &goal.target) {
            ("pick", None) => {
                next.held = Some(goal.object.clone());
                next.objects[i].relation = None;
            }
            ("place" | "stack", Some(t)) => {
                let target = self.object(t)?;
                next.held = None;
                next.objects[i].relation = Some(if target.affordances.container {
                    Relation::In(t.clone())
                } else {
                    Relation::On(t.clone())
                });
            }
            ("open" | "close", None) => {
                let open = goal.action.as_str() == "open";
                let joint = next.objects[i].joint.as_mut()?;
                joint.1 = if open { 1.0 } else { 0.0 };
                // A hand on the handle lets go of it once the door or drawer is where it goes.
                if next.held.as_ref() == Some(&goal.object) {
                    next.held = None;
                }
            }
            ("pour", Some(_)) | ("push" | "press", None) | ("wipe", _) => {}
            _ => return None,
        }
        Some(next)
    }

    /// True when `a` and `b` have the same [`Self::canonical`] form (without allocating).
    pub fn same_goal(&self, a: &crate::Goal, b: &crate::Goal) -> bool {
        self.canonical_parts(a) == self.canonical_parts(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(id: &str, affordances: Affordances) -> ObjectFacts {
        ObjectFacts {
            id: ObjectId::new(id),
            label: id.to_owned(),
            aliases: Vec::new(),
            kind: ObjectKind::Rigid,
            affordances,
            joint: None,
            relation: None,
        }
    }

    #[test]
    fn one_gripper_picks_with_a_free_hand_and_places_what_it_holds() {
        let grasp = Affordances {
            graspable: true,
            ..Affordances::default()
        };
        let wiper = Affordances {
            wiper: true,
            ..grasp
        };
        let oven = ObjectFacts {
            kind: ObjectKind::Articulated,
            joint: Some((JointKind::Revolute, 0.0)),
            ..object("oven", Affordances::default())
        };
        let button = Affordances {
            button: true,
            ..Affordances::default()
        };
        let switch = ObjectFacts {
            kind: ObjectKind::Fixture,
            ..object("switch", button)
        };
        let mut facts = SceneFacts {
            objects: vec![object("mug", grasp), object("sponge", wiper), oven, switch],
            held: None,
        };
        let ok = |facts: &SceneFacts, g: &str| facts.feasible(&g.parse().unwrap());
        for g in [
            "pick(mug)",
            "open(oven)",
            "push(mug)",
            "press(switch)",
            "stir(mug)",
            "pick(vase)",
        ] {
            assert!(ok(&facts, g), "{g} with a free hand");
        }
        // What the objects do not afford: no grasp on an oven, no joint on a mug, a cabinet or a
        // wall switch does not slide, a mug is no button.
        for g in [
            "pick(oven)",
            "open(mug)",
            "close(switch)",
            "push(oven)",
            "push(switch)",
            "press(mug)",
        ] {
            assert!(!ok(&facts, g), "{g} is not afforded");
        }
        for g in [
            "place(mug, oven)",
            "pour(mug, oven)",
            "wipe(sponge, mug)",
            "wipe(mug)",
        ] {
            assert!(!ok(&facts, g), "{g} with a free hand");
        }
        facts.held = Some(ObjectId::new("mug"));
        // The mug grasped is a pick being finished until it is lifted; the session takes a
        // completed goal out of the running itself.
        assert!(ok(&facts, "place(mug, oven)") && ok(&facts, "pick(mug)"));
        // The closed, empty fingers push; a button can be pressed with the hand full.
        assert!(!ok(&facts, "push(sponge)") && ok(&facts, "press(switch)"));
        assert!(!ok(&facts, "pick(sponge)") && !ok(&facts, "open(oven)"));
        assert!(!ok(&facts, "wipe(oven)"), "a mug is no wiper");
        facts.held = Some(ObjectId::new("sponge"));
        assert!(ok(&facts, "wipe(mug)") && ok(&facts, "wipe(sponge, mug)"));
        // A handle counts as its object: the oven's door can be closed while its handle is held.
        facts.held = Some(ObjectId::new("oven"));
        assert!(ok(&facts, "close(oven)") && !ok(&facts, "pick(mug)"));
        assert!(
            !ok(&facts, "press(switch)"),
            "the hand lets go of the handle first"
        );
    }

    #[test]
    fn stacking_onto_a_rigid_object_that_is_no_container_is_placing_onto_it() {
        let block = Affordances {
            graspable: true,
            surface: true,
            ..Affordances::default()
        };
        let cup = Affordances {
            graspable: true,
            container: true,
            ..Affordances::default()
        };
        let shelf = ObjectFacts {
            kind: ObjectKind::Fixture,
            ..object("shelf", block)
        };
        let facts = SceneFacts {
            objects: vec![
                object("red", block),
                object("blue", block),
                object("cup", cup),
                shelf,
            ],
            held: None,
        };
        let g = |t: &str| t.parse::<crate::Goal>().unwrap();
        assert_eq!(
            facts.canonical(&g("stack(red, blue)")),
            g("place(red, blue)")
        );
        assert!(facts.same_goal(&g("stack(red, blue)"), &g("place(red, blue)")));
        assert!(facts.same_goal(&g("place(red, blue)"), &g("stack(red, blue)")));
        // Into a cup is not onto it; a shelf is no rigid body (stacking on it never holds).
        for t in ["cup", "shelf"] {
            let stack = g(&format!("stack(red, {t})"));
            assert_eq!(facts.canonical(&stack), stack);
            assert!(!facts.same_goal(&stack, &g(&format!("place(red, {t})"))));
        }
        assert!(!facts.same_goal(&g("stack(red, blue)"), &g("place(blue, red)")));
        assert!(!facts.same_goal(&g("pick(red)"), &g("place(red, blue)")));
    }

    #[test]
    fn wiping_a_surface_with_the_wiper_in_hand_is_one_goal_in_either_wording() {
        let sponge = Affordances {
            graspable: true,
            wiper: true,
            ..Affordances::default()
        };
        let block = Affordances {
            graspable: true,
            ..Affordances::default()
        };
        let plate = Affordances {
            surface: true,
            ..block
        };
        let mut facts = SceneFacts {
            objects: vec![
                object("sponge", sponge),
                object("plate", plate),
                object("red", block),
            ],
            held: None,
        };
        let g = |t: &str| t.parse::<crate::Goal>().unwrap();
        // Empty-handed, wipe(plate) also fetches a wiper: not the same as wiping with the sponge.
        assert_eq!(facts.canonical(&g("wipe(plate)")), g("wipe(plate)"));
        assert!(!facts.same_goal(&g("wipe(plate)"), &g("wipe(sponge, plate)")));
        facts.held = Some(ObjectId::new("sponge"));
        assert_eq!(facts.canonical(&g("wipe(plate)")), g("wipe(sponge, plate)"));
        assert!(facts.same_goal(&g("wipe(plate)"), &g("wipe(sponge, plate)")));
        assert!(facts.same_goal(&g("wipe(sponge, plate)"), &g("wipe(plate)")));
        // Wiping the wiper itself is not wiping something with it.
        assert_eq!(facts.canonical(&g("wipe(sponge)")), g("wipe(sponge)"));
        // A block in hand is no wiper.
        facts.held = Some(ObjectId::new("red"));
        assert_eq!(facts.canonical(&g("wipe(plate)")), g("wipe(plate)"));
    }

    #[test]
    fn the_facts_after_a_goal_say_what_it_leaves_held_where_and_how_open() {
        let grasp = Affordances {
            graspable: true,
            ..Affordances::default()
        };
        let bowl = Affordances {
            container: true,
            ..grasp
        };
        let oven = ObjectFacts {
            kind: ObjectKind::Articulated,
            affordances: Affordances {
                container: true,
                ..Affordances::default()
            },
            joint: Some((JointKind::Revolute, 0.0)),
            ..object("oven", Affordances::default())
        };
        let table = ObjectFacts {
            kind: ObjectKind::Fixture,
            ..object(
                "table",
                Affordances {
                    surface: true,
                    ..Affordances::default()
                },
            )
        };
        let mut mug = object("mug", grasp);
        mug.relation = Some(Relation::On(ObjectId::new("table")));
        let facts = SceneFacts {
            objects: vec![mug, object("bowl", bowl), oven, table],
            held: None,
        };
        let g = |t: &str| t.parse::<crate::Goal>().unwrap();
        let picked = facts.after(&g("pick(mug)")).unwrap();
        assert_eq!(picked.held, Some(ObjectId::new("mug")));
        assert_eq!(picked.object(&ObjectId::new("mug")).unwrap().relation, None);
        // Into a container, onto anything else.
        let into = picked.after(&g("place(mug, bowl)")).unwrap();
        assert_eq!(into.held, None);
        let on = |f: &SceneFacts| f.object(&ObjectId::new("mug")).unwrap().relation.clone();
        assert_eq!(on(&into), Some(Relation::In(ObjectId::new("bowl"))));
        let onto = picked.after(&g("stack(mug, table)")).unwrap();
        assert_eq!(on(&onto), Some(Relation::On(ObjectId::new("table"))));
        // A door goes all the way; a hand on its handle lets go.
        let mut holding_handle = facts.clone();
        holding_handle.held = Some(ObjectId::new("oven"));
        let opened = holding_handle.after(&g("open(oven)")).unwrap();
        assert_eq!(opened.held, None);
        assert_eq!(
            opened.object(&ObjectId::new("oven")).unwrap().joint,
            Some((JointKind::Revolute, 1.0))
        );
        let closed = opened.after(&g("close(oven)")).unwrap();
        assert_eq!(
            closed.object(&ObjectId::new("oven")).unwrap().joint,
            Some((JointKind::Revolute, 0.0))
        );
        // Pouring changes nothing the facts hold; what cannot be done now, or is unknown, is None.
        assert_eq!(picked.after(&g("pour(mug, bowl)")), Some(picked.clone()));
        for goal in ["place(mug, bowl)", "pick(oven)", "pick(vase)", "stir(mug)"] {
            assert_eq!(facts.after(&g(goal)), None, "{goal}");
        }
    }
}
