//! The paper's LLM filtering, for what the tables cannot settle: a proposal whose objects resolve
//! but whose verb is no known wording (`heat(mug)`, `shut_tight(oven)`) is put to the model —
//! which of the robot's actions does it mean, if any? Answers are cached per wording, so each new
//! wording costs one call per filter; every call is counted.

use std::cell::RefCell;
use std::collections::HashMap;
use std::time::Instant;

use goalfilter_core::{Action, Canonicaliser, Error, Goal, Result};
use serde_json::{Value, json};

use crate::canon::{SceneCanonicaliser, VERB_SYNONYMS, normalise};
use crate::chat::ChatClient;

const SYSTEM: &str = "You map a verb that a person used for a robot goal onto one of the robot's \
actions. Answer with JSON only: {\"action\": one of the listed actions, or \"none\" if none means \
the same}.";

/// A canonicaliser that asks an LLM about unknown verbs.
#[derive(Debug)]
pub struct LlmFilter<'a> {
    base: &'a SceneCanonicaliser,
    client: &'a ChatClient,
    deadline: Instant,
    cache: RefCell<HashMap<String, Option<Action>>>,
}

impl<'a> LlmFilter<'a> {
    /// A filter over `base` that asks through `client` until `deadline`.
    pub fn new(base: &'a SceneCanonicaliser, client: &'a ChatClient, deadline: Instant) -> Self {
        Self {
            base,
            client,
            deadline,
            cache: RefCell::new(HashMap::new()),
        }
    }

    fn ask(&self, verb: &str, goal: &Goal) -> Result<Option<Action>> {
        let actions: Vec<&str> = VERB_SYNONYMS.iter().map(|(v, _)| *v).collect();
        let mut choices: Vec<Value> = actions.iter().map(|a| Value::from(*a)).collect();
        choices.push(Value::from("none"));
        let user =
            json!({ "verb": verb, "goal": goal.to_string(), "actions": actions }).to_string();
        let schema = json!({
            "type": "object",
            "properties": { "action": { "type": "string", "enum": choices } },
            "required": ["action"],
            "additionalProperties": false,
        });
        let answers = self
            .client
            .complete(SYSTEM, &user, Some(&schema), 1, 0, self.deadline)?;
        let content = answers
            .first()
            .and_then(|c| c.pointer("/message/content"))
            .and_then(Value::as_str)
            .unwrap_or_default();
        let action = serde_json::from_str::<Value>(content.trim())
            .ok()
            .and_then(|v| v.get("action").and_then(Value::as_str).map(str::to_owned))
            .or_else(|| {
                actions
                    .iter()
                    .find(|a| content.contains(**a))
                    .map(|a| (*a).to_owned())
            });
        Ok(action
            .filter(|a| actions.contains(&a.as_str()))
            .map(Action::new))
    }
}

impl Canonicaliser for LlmFilter<'_> {
    fn canonicalise(&self, goal: &Goal) -> Result<Goal> {
        let verb = normalise(goal.action.as_str());
        if self.base.knows_verb(&verb) {
            return self.base.canonicalise(goal);
        }
        let cached = self.cache.borrow().get(&verb).cloned();
        let meaning = if let Some(meaning) = cached {
            meaning
        } else {
            let meaning = self.ask(&verb, goal)?;
            self.cache
                .borrow_mut()
                .insert(verb.clone(), meaning.clone());
            meaning
        };
        match meaning {
            Some(action) => self.base.canonicalise(&Goal {
                action,
                ..goal.clone()
            }),
            None => Err(Error::Rejected {
                goal: goal.to_string(),
                reason: format!("unknown verb {verb:?} (the LLM filter found no action it means)"),
            }),
        }
    }
}
