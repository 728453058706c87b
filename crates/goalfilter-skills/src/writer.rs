//! The `SkillWriter` seam: something that turns a goal, a demonstration and (when refining) the
//! previous script into a new script. Two writers exist: [`crate::DemonstrationWriter`] (offline,
//! the default) and the LLM writer in `goalfilter-llm`. [`FixedWriter`] is the in-memory fake.
//!
//! [`learn`] is the one way a written skill reaches the library: the script is dry-run in the
//! sandbox against the scene the episode began in, and only a script that yields a plan is saved;
//! otherwise the previous version stays and the refusal is logged against the skill.

use goalfilter_core::Goal;

use crate::api::{SkillRunner, SkillScene};
use crate::demonstration::Demonstration;
use crate::error::SkillError;
use crate::library::{NewVersion, SkillLibrary};
use crate::record::Provenance;

/// What a writer is asked to write.
#[derive(Debug, Clone, Copy)]
pub struct WriteRequest<'a> {
    /// The goal the skill is for.
    pub goal: &'a Goal,
    /// The human's demonstration of it (compressed, in the anchor's frame).
    pub demonstration: &'a Demonstration,
    /// The skill the robot used, when the demonstration corrects it.
    pub previous: Option<Previous<'a>>,
    /// The scene as it was when the episode began (dry runs and refinement run against it).
    pub scene: &'a SkillScene,
}

/// The skill version a correction refines: its label (which may be another goal's, or a kind's
/// such as `open(hinged)`, when retrieval found it by the object's kind), version and script.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Previous<'a> {
    /// Its label.
    pub label: &'a str,
    /// Its version.
    pub version: u32,
    /// Its script.
    pub source: &'a str,
}

/// What a writer produced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WrittenSkill {
    /// The script.
    pub source: String,
    /// Demonstration, refined or llm.
    pub provenance: Provenance,
    /// One line on how it was made.
    pub note: String,
}

/// Writes skills.
pub trait SkillWriter {
    /// A short name for logs and errors.
    fn name(&self) -> &'static str;

    /// Writes a script for the request.
    ///
    /// # Errors
    /// [`SkillError::Writer`] when it cannot.
    fn write(&mut self, request: &WriteRequest<'_>) -> Result<WrittenSkill, SkillError>;
}

/// A writer that answers every request with the same script (tests and dry runs of the loop).
#[derive(Debug, Clone)]
pub struct FixedWriter {
    /// The script it returns.
    pub source: String,
    /// Requests it has seen.
    pub calls: usize,
}

impl FixedWriter {
    /// A writer that always returns `source`.
    pub fn new(source: impl Into<String>) -> Self {
        Self {
            source: source.into(),
            calls: 0,
        }
    }
}

impl SkillWriter for FixedWriter {
    fn name(&self) -> &'static str {
        "fixed"
    }

    fn write(&mut self, request: &WriteRequest<'_>) -> Result<WrittenSkill, SkillError> {
        self.calls += 1;
        Ok(WrittenSkill {
            source: self.source.clone(),
            provenance: if request.previous.is_some() {
                Provenance::Refined
            } else {
                Provenance::Demonstration
            },
            note: "fixed script".to_owned(),
        })
    }
}

/// Asks `writer` for a skill, dry-runs it against the request's scene and saves it as a new
/// version of the goal's skill. Returns the version number.
///
/// `object_kind` is the kind the skill is stored under; `at_unix_ms` stamps the version (or the
/// refusal).
///
/// # Errors
/// The writer's error or the dry run's, after logging it against the skill (the previous version
/// stays); [`SkillError::Library`] when saving fails.
pub fn learn(
    library: &mut SkillLibrary,
    writer: &mut dyn SkillWriter,
    runner: &SkillRunner,
    request: &WriteRequest<'_>,
    object_kind: &str,
    at_unix_ms: i64,
) -> Result<u32, SkillError> {
    let label = request.goal.to_string();
    let written = writer.write(request).and_then(|w| {
        runner
            .plan(&label, &w.source, request.goal, request.scene)
            .map_err(|e| SkillError::Writer {
                writer: writer.name(),
                goal: label.clone(),
                message: format!("its script failed the dry run: {e}"),
            })
            .map(|_| w)
    });
    // A refinement of another label's skill (a kind's, or another goal's found by kind) starts
    // a new skill whose first version has no parent: the note says where it came from.
    let note = |w: &WrittenSkill| match request.previous {
        Some(p) if p.label != label => format!(
            "refines {} v{} (another skill, found by the object's kind): {}",
            p.label, p.version, w.note
        ),
        _ => w.note.clone(),
    };
    match written {
        Ok(w) => library.save(&NewVersion {
            label: &label,
            object_kind,
            provenance: w.provenance,
            source: &w.source,
            demonstration: Some(request.demonstration),
            note: &note(&w),
            created_unix_ms: at_unix_ms,
        }),
        Err(e) => {
            library.record_writer_failure(&label, object_kind, &e.to_string(), at_unix_ms)?;
            Err(e)
        }
    }
}
