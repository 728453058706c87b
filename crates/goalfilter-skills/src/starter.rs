//! The starter library: hand-written scripts for the verbs of the in-distribution scenes, shipped
//! in the repository's `skills/` folder and compiled into the binary, so `skills init` works from
//! any directory. Each is stored under a kind-level label (`open(hinged)`), which retrieval by
//! action and object kind finds for every hinged door; the out-of-distribution scene's verbs
//! (push) have none. A goal whose shape a script does not plan for (`wipe(sponge)`: the sponge
//! is no surface) is declined by the script, and the robot takes the straight line toward the
//! goal's object, as for a goal with no skill at all.

use crate::error::SkillError;
use crate::library::{NewVersion, SkillLibrary};
use crate::record::Provenance;

/// One starter skill.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StarterSkill {
    /// The label it is stored under.
    pub label: &'static str,
    /// The object kind it is for.
    pub object_kind: &'static str,
    /// The script's file name in `skills/`.
    pub file: &'static str,
    /// The script.
    pub source: &'static str,
}

macro_rules! starter {
    ($label:literal, $kind:literal, $file:literal) => {
        StarterSkill {
            label: $label,
            object_kind: $kind,
            file: $file,
            source: include_str!(concat!("../../../skills/", $file)),
        }
    };
}

/// Every starter skill.
pub const STARTER_SKILLS: &[StarterSkill] = &[
    starter!("open(hinged)", "hinged", "open_hinged.luau"),
    starter!("close(hinged)", "hinged", "close_hinged.luau"),
    starter!("open(sliding)", "sliding", "open_drawer.luau"),
    starter!("close(sliding)", "sliding", "close_drawer.luau"),
    starter!("pick(graspable)", "graspable", "pick.luau"),
    starter!("place(graspable)", "graspable", "place.luau"),
    starter!("stack(graspable)", "graspable", "place.luau"),
    starter!("wipe(wiper)", "wiper", "wipe.luau"),
    starter!("wipe(surface)", "surface", "wipe.luau"),
    starter!("pour(pourable)", "pourable", "pour.luau"),
    starter!("press(button)", "button", "press.luau"),
];

/// Saves every starter skill into `library` as a new version (provenance `starter`) and returns
/// how many were saved.
///
/// # Errors
/// [`SkillError::Library`] from saving.
pub fn load_starter_skills(
    library: &mut SkillLibrary,
    at_unix_ms: i64,
) -> Result<usize, SkillError> {
    for s in STARTER_SKILLS {
        library.save(&NewVersion {
            label: s.label,
            object_kind: s.object_kind,
            provenance: Provenance::Starter,
            source: s.source,
            demonstration: None,
            note: &format!("starter skill skills/{}", s.file),
            created_unix_ms: at_unix_ms,
        })?;
    }
    Ok(STARTER_SKILLS.len())
}
