//! Canonicalisation: proposals in any wording become canonical goals over the scene's ids before
//! anything is binned, so `grab(Sponge)`, `pick_up(the_sponge)` and `pick(sponge)` share a bin.
//!
//! Verbs go through a synonym table onto the nine verbs the simulator judges; objects resolve by
//! id, label or alias, ignoring case, articles and the separators `-`, `.` and spaces. A name that
//! two objects share resolves to neither. Verbs that need a target (`place`, `pour`, `stack`)
//! must have one, and an object cannot be its own target. Wordings of one goal that differ in
//! the verb go to one form too: stacking onto a rigid object that is no container is placing
//! onto it ([`SceneFacts::canonical`]).

use std::collections::HashMap;

use goalfilter_core::facts::SceneFacts;
use goalfilter_core::{Action, Canonicaliser, Error, Goal, ObjectId, Result};

/// Canonical verbs and the wordings that mean them.
pub const VERB_SYNONYMS: &[(&str, &[&str])] = &[
    (
        "pick",
        &[
            "pick", "pick_up", "pickup", "grab", "grasp", "take", "lift", "get", "hold", "fetch",
        ],
    ),
    (
        "place",
        &[
            "place",
            "put",
            "put_in",
            "put_into",
            "put_inside",
            "put_on",
            "place_in",
            "place_on",
            "set",
            "set_down",
            "drop",
            "insert",
            "store",
            "hang",
            "move",
        ],
    ),
    ("open", &["open", "pull_open", "open_up"]),
    ("close", &["close", "shut", "push_shut", "close_up"]),
    ("pour", &["pour", "pour_into", "pour_in", "water", "fill"]),
    ("wipe", &["wipe", "clean", "scrub", "wash"]),
    ("push", &["push", "slide", "shove", "nudge"]),
    (
        "press",
        &[
            "press",
            "push_button",
            "switch_on",
            "turn_on",
            "toggle",
            "hit",
            "flip",
        ],
    ),
    ("stack", &["stack", "stack_on", "put_on_top", "pile"]),
];

/// Verbs whose goals need a target.
const NEEDS_TARGET: &[&str] = &["place", "pour", "stack"];
/// Verbs whose goals take no target (`wipe` may name the wiper and the surface).
const NO_TARGET: &[&str] = &["pick", "open", "close", "push", "press"];

/// Lower case, separators to `_`, leading articles dropped.
pub fn normalise(name: &str) -> String {
    let mut s: String = name
        .trim()
        .chars()
        .map(|c| {
            if matches!(c, '-' | '.' | ' ') {
                '_'
            } else {
                c.to_ascii_lowercase()
            }
        })
        .collect();
    for article in ["the_", "a_", "an_"] {
        if let Some(rest) = s.strip_prefix(article) {
            s = rest.to_owned();
        }
    }
    s
}

/// The canonicaliser for one scene.
#[derive(Debug, Clone)]
pub struct SceneCanonicaliser {
    verbs: HashMap<String, Action>,
    objects: HashMap<String, ObjectId>,
    /// The scene's facts, for goals that the same states complete
    /// ([`SceneFacts::canonical`]).
    facts: SceneFacts,
}

impl SceneCanonicaliser {
    /// Builds the tables from the scene's facts.
    pub fn new(facts: &SceneFacts) -> Self {
        let mut verbs = HashMap::new();
        for (canonical, wordings) in VERB_SYNONYMS {
            let action = Action::new(canonical);
            for w in *wordings {
                verbs.insert((*w).to_owned(), action.clone());
            }
        }
        // Ids always resolve; a label or alias resolves when exactly one object has it.
        let mut objects: HashMap<String, ObjectId> = facts
            .objects
            .iter()
            .map(|o| (normalise(o.id.as_str()), o.id.clone()))
            .collect();
        let mut names: HashMap<String, Option<ObjectId>> = HashMap::new();
        for o in &facts.objects {
            for name in std::iter::once(&o.label).chain(&o.aliases) {
                let key = normalise(name);
                if objects.contains_key(&key) {
                    continue;
                }
                names
                    .entry(key)
                    .and_modify(|owner| {
                        if owner.as_ref() != Some(&o.id) {
                            *owner = None;
                        }
                    })
                    .or_insert_with(|| Some(o.id.clone()));
            }
        }
        objects.extend(
            names
                .into_iter()
                .filter_map(|(key, owner)| owner.map(|id| (key, id))),
        );
        Self {
            verbs,
            objects,
            facts: facts.clone(),
        }
    }

    /// True when `wording` (normalised) is in the verb table.
    pub fn knows_verb(&self, wording: &str) -> bool {
        self.verbs.contains_key(&normalise(wording))
    }

    /// The object a name resolves to, if it resolves.
    pub fn object(&self, name: &str) -> Option<&ObjectId> {
        self.objects.get(&normalise(name))
    }
}

impl Canonicaliser for SceneCanonicaliser {
    fn canonicalise(&self, goal: &Goal) -> Result<Goal> {
        let reject = |reason: String| Error::Rejected {
            goal: goal.to_string(),
            reason,
        };
        let action = self
            .verbs
            .get(&normalise(goal.action.as_str()))
            .ok_or_else(|| reject(format!("unknown verb {:?}", goal.action.as_str())))?;
        let resolve = |id: &ObjectId| {
            self.object(id.as_str())
                .cloned()
                .ok_or_else(|| reject(format!("unknown object {:?}", id.as_str())))
        };
        let object = resolve(&goal.object)?;
        let target = goal.target.as_ref().map(resolve).transpose()?;
        if target.is_none() && NEEDS_TARGET.contains(&action.as_str()) {
            return Err(reject(format!("{} needs a target", action.as_str())));
        }
        if target.is_some() && NO_TARGET.contains(&action.as_str()) {
            return Err(reject(format!("{} takes no target", action.as_str())));
        }
        if target.as_ref() == Some(&object) {
            return Err(reject("an object cannot be its own target".to_owned()));
        }
        Ok(self.facts.canonical(&Goal {
            action: action.clone(),
            object,
            target,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use goalfilter_core::facts::{Affordances, ObjectFacts, ObjectKind};

    fn facts() -> SceneFacts {
        let object = |id: &str, label: &str, aliases: &[&str]| ObjectFacts {
            id: ObjectId::new(id),
            label: label.to_owned(),
            aliases: aliases.iter().map(|a| (*a).to_owned()).collect(),
            kind: ObjectKind::Rigid,
            affordances: Affordances::default(),
            joint: None,
            relation: None,
        };
        SceneFacts {
            objects: vec![
                object("coffee_pot", "coffee pot", &["pot", "coffee"]),
                object("mug", "mug", &["cup"]),
                object("block_red", "block", &["red block"]),
                object("block_blue", "block", &[]),
                object("oven", "oven", &[]),
            ],
            held: None,
        }
    }

    fn canon(text: &str) -> std::result::Result<String, String> {
        let goal: Goal = text.parse().map_err(|e: Error| e.to_string())?;
        SceneCanonicaliser::new(&facts())
            .canonicalise(&goal)
            .map(|g| g.to_string())
            .map_err(|e| e.to_string())
    }

    #[test]
    fn wordings_share_a_canonical_goal() {
        for text in [
            "grab(coffee_pot)",
            "Pick_Up(the_coffee-pot)",
            "take(Pot)",
            "pick(coffee.pot)",
        ] {
            assert_eq!(canon(text).as_deref(), Ok("pick(coffee_pot)"), "{text}");
        }
        assert_eq!(
            canon("pour_into(coffee, cup)").as_deref(),
            Ok("pour(coffee_pot, mug)")
        );
        assert_eq!(canon("shut(oven)").as_deref(), Ok("close(oven)"));
        // Onto a rigid block (no container) stacking is placing: one goal, one bin.
        assert_eq!(
            canon("stack(red_block, block_blue)").as_deref(),
            Ok("place(block_red, block_blue)")
        );
    }

    #[test]
    fn what_cannot_stand_is_refused_with_the_reason() {
        let cases = [
            ("fly(oven)", "unknown verb \"fly\""),
            ("pick(toaster)", "unknown object \"toaster\""),
            ("pick(block)", "unknown object \"block\""), // two objects are labelled "block"
            ("place(mug)", "place needs a target"),
            ("place(mug, mug)", "own target"),
            ("open(oven, mug)", "open takes no target"),
        ];
        for (text, want) in cases {
            let got = canon(text).unwrap_err();
            assert!(got.contains(want), "{text}: {got}");
        }
    }
}
