//! Semantic goals: `ACTION(OBJECT)` and `ACTION(OBJECT, TARGET)`.
//!
//! Goals are the particles of the filter. Their text form is the one the paper uses and the one
//! an LLM is asked to write; it is read case-insensitively and tolerates white space, and it is
//! always written back in lower case, e.g. `place(mustard, cabinet)`.

use std::fmt;
use std::hash::{Hash, Hasher};
use std::str::FromStr;
use std::sync::Arc;

use crate::error::Error;

/// Defines a lower-case name type backed by a shared string: cloning is a reference count, and
/// comparing two clones of one name is a pointer comparison (the tick compares object ids every
/// tick, and the ids it compares are usually clones of the scene's).
macro_rules! shared_name {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Eq, PartialOrd, Ord)]
        pub struct $name(Arc<str>);

        impl $name {
            /// Makes a name from any text; it is trimmed and lower-cased.
            pub fn new(text: impl AsRef<str>) -> Self {
                Self(Arc::from(text.as_ref().trim().to_lowercase()))
            }

            /// The name as text.
            pub fn as_str(&self) -> &str {
                &self.0
            }

            /// Where this name's text is: equal for clones of one name. While a name is
            /// alive no other name has its token, so a name kept alive can be recognised
            /// by it with one comparison.
            #[allow(dead_code)] // Object ids use it; actions do not.
            #[inline]
            pub(crate) fn token(&self) -> usize {
                Arc::as_ptr(&self.0).cast::<u8>() as usize
            }
        }

        impl PartialEq for $name {
            #[inline]
            fn eq(&self, other: &Self) -> bool {
                Arc::ptr_eq(&self.0, &other.0) || self.0 == other.0
            }
        }

        impl Hash for $name {
            fn hash<H: Hasher>(&self, state: &mut H) {
                self.0.hash(state);
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&self.0)
            }
        }
    };
}

shared_name!(
    /// The id of an object in the scene, e.g. `oven` or `mug_2`. Lower case. Validity is checked
    /// where ids are parsed from goals; scenes may use any id.
    ObjectId
);

shared_name!(
    /// A goal's verb, e.g. `open` or `pick`. Lower case; canonical verbs are the canonicaliser's
    /// business, not this type's.
    Action
);

/// A semantic goal `ACTION(OBJECT)` or `ACTION(OBJECT, TARGET)`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Goal {
    /// What to do.
    pub action: Action,
    /// What to do it to; the object the straight-line assistance heads for.
    pub object: ObjectId,
    /// Where to do it, for two-place verbs such as `place(mug, shelf)`.
    pub target: Option<ObjectId>,
}

impl Goal {
    /// `action(object)`.
    pub fn new(action: impl AsRef<str>, object: impl AsRef<str>) -> Self {
        Self {
            action: Action::new(action),
            object: ObjectId::new(object),
            target: None,
        }
    }

    /// `action(object, target)`.
    pub fn with_target(
        action: impl AsRef<str>,
        object: impl AsRef<str>,
        target: impl AsRef<str>,
    ) -> Self {
        Self {
            target: Some(ObjectId::new(target)),
            ..Self::new(action, object)
        }
    }

    /// Where the goal is done: its target when it has one (the object goes there: place, pour,
    /// stack, wipe with a named wiper), else its object. What the straight-line assistance of a
    /// goal without a plan heads for.
    pub fn destination(&self) -> &ObjectId {
        self.target.as_ref().unwrap_or(&self.object)
    }
}

impl fmt::Display for Goal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.target {
            Some(target) => write!(f, "{}({}, {})", self.action, self.object, target),
            None => write!(f, "{}({})", self.action, self.object),
        }
    }
}

impl FromStr for Goal {
    type Err = Error;

    fn from_str(input: &str) -> Result<Self, Self::Err> {
        let fail = |reason| Error::GoalSyntax {
            input: input.to_owned(),
            reason,
        };
        let text = input.trim();
        let open = text
            .find('(')
            .ok_or_else(|| fail("no opening parenthesis"))?;
        let inner = text[open + 1..]
            .strip_suffix(')')
            .ok_or_else(|| fail("does not end with a closing parenthesis"))?;
        let verb = text[..open].trim();
        check_name(verb, "verb").map_err(fail)?;
        if !verb.starts_with(|c: char| c.is_ascii_alphabetic()) {
            return Err(fail("the verb must start with a letter"));
        }
        if inner.contains(['(', ')']) {
            return Err(fail("nested parentheses"));
        }
        let mut args = inner.split(',').map(str::trim);
        let object = args.next().unwrap_or_default();
        check_name(object, "object").map_err(fail)?;
        let target = args.next();
        if let Some(target) = target {
            check_name(target, "target").map_err(fail)?;
        }
        if args.next().is_some() {
            return Err(fail("more than two arguments"));
        }
        Ok(Goal {
            action: Action::new(verb),
            object: ObjectId::new(object),
            target: target.map(ObjectId::new),
        })
    }
}

/// Names are ASCII letters, digits, `_`, `-` and `.`; nothing else, not empty.
fn check_name(name: &str, role: &'static str) -> Result<(), &'static str> {
    if name.is_empty() {
        return Err(match role {
            "verb" => "the verb is empty",
            "object" => "the object is empty",
            _ => "the target is empty",
        });
    }
    let ok = name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(match role {
            "verb" => "the verb may hold only letters, digits, '_', '-' and '.'",
            "object" => "the object may hold only letters, digits, '_', '-' and '.'",
            _ => "the target may hold only letters, digits, '_', '-' and '.'",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_one_and_two_place_goals_case_and_space_insensitively() {
        let g: Goal = "  Open ( Oven ) ".parse().unwrap();
        assert_eq!(g, Goal::new("open", "oven"));
        assert_eq!(g.to_string(), "open(oven)");
        let g: Goal = "PLACE(Mustard,cabinet_1 )".parse().unwrap();
        assert_eq!(g, Goal::with_target("place", "mustard", "cabinet_1"));
        assert_eq!(g.to_string(), "place(mustard, cabinet_1)");
    }

    #[test]
    fn display_and_parse_round_trip() {
        for text in ["wipe(plate)", "pour(coffee, mug)", "press(button-2)"] {
            let g: Goal = text.parse().unwrap();
            assert_eq!(g.to_string(), text);
        }
    }

    #[test]
    fn rejects_what_is_not_a_goal_with_a_reason() {
        let cases = [
            ("open oven", "no opening parenthesis"),
            ("open(oven", "does not end with a closing parenthesis"),
            ("(oven)", "the verb is empty"),
            ("open()", "the object is empty"),
            ("place(mug, )", "the target is empty"),
            ("place(a, b, c)", "more than two arguments"),
            ("pick up(sponge)", "the verb may hold only"),
            ("open(the oven)", "the object may hold only"),
            ("open(f(x))", "nested parentheses"),
            ("2open(oven)", "the verb must start with a letter"),
        ];
        for (text, want) in cases {
            let err = text.parse::<Goal>().unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains(want), "{text:?}: {msg}");
            assert!(msg.contains(text), "the error names the input: {msg}");
        }
    }
}
