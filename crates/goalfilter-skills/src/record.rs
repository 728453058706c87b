//! The records the library keeps: skills, their versions, and run statistics.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::demonstration::Demonstration;

/// Where a skill version came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Provenance {
    /// A hand-written starter script shipped with goalfilter.
    Starter,
    /// Written by a language model.
    Llm,
    /// Synthesised from one demonstration.
    Demonstration,
    /// A previous version with the segments the human corrected replaced.
    Refined,
}

impl Provenance {
    /// The name stored in the library and in exports.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Starter => "starter",
            Self::Llm => "llm",
            Self::Demonstration => "demonstration",
            Self::Refined => "refined",
        }
    }
}

impl fmt::Display for Provenance {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Provenance {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "starter" => Self::Starter,
            "llm" => Self::Llm,
            "demonstration" => Self::Demonstration,
            "refined" => Self::Refined,
            other => {
                return Err(format!(
                    "provenance {other:?}: expected starter, llm, demonstration or refined"
                ));
            }
        })
    }
}

/// What a skill is for.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SkillKey {
    /// `action(object)` or `action(object, target)`.
    pub label: String,
    /// The action, for retrieval by kind.
    pub action: String,
    /// The kind of object it was written for ([`crate::library::object_kinds`], first).
    pub object_kind: String,
}

/// How a version has done.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunStats {
    /// Times it was run into a plan.
    pub runs: u64,
    /// Times that failed.
    pub failures: u64,
    /// The last failure's message.
    pub last_error: Option<String>,
}

/// One version of a skill.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkillVersion {
    /// 1, 2, … within its skill.
    pub version: u32,
    /// The version it was derived from.
    pub parent: Option<u32>,
    /// Where it came from.
    pub provenance: Provenance,
    /// When it was made, milliseconds since the Unix epoch.
    pub created_unix_ms: i64,
    /// The script.
    pub source: String,
    /// The demonstration it was conditioned on, if any.
    pub demonstration: Option<Demonstration>,
    /// Why it exists (which segments a refinement replaced, where an import came from).
    pub note: String,
    /// How it has done.
    pub stats: RunStats,
}
