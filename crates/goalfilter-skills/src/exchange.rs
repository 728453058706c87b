//! Sharing libraries between labs: a JSON export with a format name and schema version, and an
//! import that checks the whole file before it writes anything, in one transaction.
//!
//! Importing into a library that already has a skill appends the incoming versions after its
//! head (renumbered, parents mapped, the original number kept in the note); a version whose
//! script the library already has is skipped.

use std::collections::{HashMap, HashSet};

use goalfilter_core::Goal;
use rusqlite::params;
use serde::{Deserialize, Serialize};

use crate::error::SkillError;
use crate::library::{SCHEMA_VERSION, SkillLibrary, lib_err};
use crate::record::SkillVersion;

/// The `format` field of every export.
pub const EXPORT_FORMAT: &str = "goalfilter-skill-library";

/// A whole library as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LibraryExport {
    /// Always [`EXPORT_FORMAT`].
    pub format: String,
    /// The library schema the export was written from.
    pub schema_version: u32,
    /// Every skill.
    pub skills: Vec<ExportedSkill>,
}

/// One skill with all its versions, oldest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExportedSkill {
    /// `action(object[, target])`.
    pub label: String,
    /// The label's action.
    pub action: String,
    /// The object kind it was written for.
    pub object_kind: String,
    /// Its versions.
    pub versions: Vec<SkillVersion>,
}

/// What an import did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ImportReport {
    /// Skills the library did not have before.
    pub skills_added: usize,
    /// Versions written.
    pub versions_added: usize,
    /// Versions whose script the library already had.
    pub versions_skipped: usize,
}

impl SkillLibrary {
    /// The whole library, ready to be written as JSON.
    ///
    /// # Errors
    /// [`SkillError::Library`] for a database failure.
    pub fn export(&self) -> Result<LibraryExport, SkillError> {
        let mut skills = Vec::new();
        for summary in self.list()? {
            let key = summary.key;
            skills.push(ExportedSkill {
                versions: self.history(&key.label)?,
                label: key.label,
                action: key.action,
                object_kind: key.object_kind,
            });
        }
        Ok(LibraryExport {
            format: EXPORT_FORMAT.to_owned(),
            schema_version: SCHEMA_VERSION,
            skills,
        })
    }

    /// Imports an export's JSON text (`origin` names it in errors and notes).
    ///
    /// # Errors
    /// [`SkillError::Import`] naming the field for malformed JSON, another format or schema
    /// version, or an inconsistent skill; the library is unchanged then.
    pub fn import_json(&mut self, origin: &str, text: &str) -> Result<ImportReport, SkillError> {
        let fail = |message: String| SkillError::Import {
            origin: origin.to_owned(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| fail(format!("not JSON: {e}")))?;
        match value.get("format").and_then(serde_json::Value::as_str) {
            Some(EXPORT_FORMAT) => {}
            other => {
                return Err(fail(format!(
                    "format: expected {EXPORT_FORMAT:?}, found {}",
                    other.map_or("nothing".to_owned(), |f| format!("{f:?}"))
                )));
            }
        }
        match value
            .get("schema_version")
            .and_then(serde_json::Value::as_u64)
        {
            Some(v) if v == u64::from(SCHEMA_VERSION) => {}
            other => {
                return Err(fail(format!(
                    "schema_version: expected {SCHEMA_VERSION}, found {}",
                    other.map_or("nothing".to_owned(), |v| v.to_string())
                )));
            }
        }
        let export: LibraryExport =
            serde_json::from_value(value).map_err(|e| fail(format!("{e}")))?;
        validate(&export).map_err(fail)?;
        self.write_import(origin, &export)
    }

    fn write_import(
        &mut self,
        origin: &str,
        export: &LibraryExport,
    ) -> Result<ImportReport, SkillError> {
        let path = self.path().to_owned();
        let db = |e: rusqlite::Error| lib_err(&path, e);
        let mut report = ImportReport::default();
        let tx = self.connection().transaction().map_err(db)?;
        for skill in &export.skills {
            let inserted = tx
                .execute(
                    "INSERT INTO skills (label, action, object_kind) VALUES (?1, ?2, ?3)
                     ON CONFLICT(label) DO NOTHING",
                    params![skill.label, skill.action, skill.object_kind],
                )
                .map_err(db)?;
            report.skills_added += inserted;
            let mut existing: HashMap<String, u32> = HashMap::new();
            {
                let mut st = tx
                    .prepare("SELECT source, version FROM versions WHERE label = ?1")
                    .map_err(db)?;
                let rows = st
                    .query_map([&skill.label], |r| Ok((r.get(0)?, r.get(1)?)))
                    .map_err(db)?;
                for row in rows {
                    let (source, version) = row.map_err(db)?;
                    existing.insert(source, version);
                }
            }
            let mut head: u32 = existing.values().copied().max().unwrap_or(0);
            let mut renumbered: HashMap<u32, u32> = HashMap::new();
            for v in &skill.versions {
                if let Some(&have) = existing.get(&v.source) {
                    renumbered.insert(v.version, have);
                    report.versions_skipped += 1;
                    continue;
                }
                head += 1;
                renumbered.insert(v.version, head);
                let parent = v.parent.and_then(|p| renumbered.get(&p).copied());
                let demonstration = v
                    .demonstration
                    .as_ref()
                    .map(serde_json::to_string)
                    .transpose()
                    .map_err(|e| lib_err(&path, e))?;
                let note = if v.note.is_empty() {
                    format!("imported from {origin} (v{})", v.version)
                } else {
                    format!("{} (imported from {origin}, v{})", v.note, v.version)
                };
                tx.execute(
                    "INSERT INTO versions (label, version, parent, provenance, created_unix_ms,
                                           source, demonstration, note, runs, failures, last_error)
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
                    params![
                        skill.label,
                        head,
                        parent,
                        v.provenance.as_str(),
                        v.created_unix_ms,
                        v.source,
                        demonstration,
                        note,
                        i64::try_from(v.stats.runs).unwrap_or(i64::MAX),
                        i64::try_from(v.stats.failures).unwrap_or(i64::MAX),
                        v.stats.last_error
                    ],
                )
                .map_err(db)?;
                existing.insert(v.source.clone(), head);
                report.versions_added += 1;
            }
        }
        tx.commit().map_err(db)?;
        Ok(report)
    }
}

/// Checks an export for consistency; the message names the field.
fn validate(export: &LibraryExport) -> Result<(), String> {
    let mut labels = HashSet::new();
    for (i, skill) in export.skills.iter().enumerate() {
        let at = format!("skills[{i}]");
        let goal: Goal = skill
            .label
            .parse()
            .map_err(|e| format!("{at}.label: {e}"))?;
        if goal.to_string() != skill.label {
            return Err(format!(
                "{at}.label: {:?} is not written canonically; expected {:?}",
                skill.label,
                goal.to_string()
            ));
        }
        if !labels.insert(&skill.label) {
            return Err(format!("{at}.label: {:?} appears twice", skill.label));
        }
        if skill.action != goal.action.as_str() {
            return Err(format!(
                "{at}.action: {:?} does not match the label's action {:?}",
                skill.action,
                goal.action.as_str()
            ));
        }
        if skill.object_kind.trim().is_empty() {
            return Err(format!(
                "{at}.object_kind: expected a kind such as \"hinged\""
            ));
        }
        if skill.versions.is_empty() {
            return Err(format!("{at}.versions: expected at least one version"));
        }
        let mut seen = HashSet::new();
        let mut last = 0;
        for (j, v) in skill.versions.iter().enumerate() {
            let at = format!("{at}.versions[{j}]");
            if v.version <= last {
                return Err(format!(
                    "{at}.version: {} after {last}; expected increasing numbers from 1",
                    v.version
                ));
            }
            last = v.version;
            if let Some(p) = v.parent
                && !seen.contains(&p)
            {
                return Err(format!("{at}.parent: {p} is not an earlier version"));
            }
            seen.insert(v.version);
            if v.source.trim().is_empty() {
                return Err(format!("{at}.source: the script is empty"));
            }
            // Every script compiles (Luau's compiler, as the sandbox runs it; nothing is run)
            // before anything is written: one that does not refuses the whole file.
            crate::sandbox::compile(&skill.label, &v.source).map_err(|e| {
                format!(
                    "{at}.source: skill {} v{} does not compile: {}",
                    skill.label,
                    v.version,
                    match e {
                        SkillError::Compile { message, .. } => message,
                        other => other.to_string(),
                    }
                )
            })?;
        }
    }
    Ok(())
}
