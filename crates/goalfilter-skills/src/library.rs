//! The skill library: versioned skills keyed by `Action(Object)`, in one SQLite file.
//!
//! Every change is a new version that names its parent; nothing is overwritten, so a bad
//! refinement can always be traced and undone. The file uses WAL with `synchronous=FULL`: once
//! [`SkillLibrary::save`] has returned, the version survives a crash or a `kill -9` (the
//! durability test checks exactly that); only a scratch library
//! ([`SkillLibrary::open_scratch`], the study's temporary ones) gives that up for speed. Time
//! is an argument (`*_unix_ms`), never read here.
//!
//! Retrieval ([`SkillLibrary::retrieve`]): the exact label first (`open(oven)`), then a skill for
//! the same action and the same object kind (`open(microwave)` may reuse `open(oven)`'s code,
//! which reads the microwave's joint at run time), the most recently changed first; then none.

use std::path::Path;

use goalfilter_core::Goal;
use rusqlite::{Connection, OptionalExtension, params};

use crate::api::SkillObject;
use crate::error::SkillError;
use crate::record::{Provenance, RunStats, SkillKey, SkillVersion};

/// The schema this code reads and writes.
pub const SCHEMA_VERSION: u32 = 1;
/// `PRAGMA application_id` of a goalfilter library ("GFSL").
const APPLICATION_ID: i32 = 0x4746_534c;

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS skills (
    label TEXT PRIMARY KEY,
    action TEXT NOT NULL,
    object_kind TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS versions (
    label TEXT NOT NULL REFERENCES skills(label) ON DELETE CASCADE,
    version INTEGER NOT NULL,
    parent INTEGER,
    provenance TEXT NOT NULL,
    created_unix_ms INTEGER NOT NULL,
    source TEXT NOT NULL,
    demonstration TEXT,
    note TEXT NOT NULL,
    runs INTEGER NOT NULL DEFAULT 0,
    failures INTEGER NOT NULL DEFAULT 0,
    last_error TEXT,
    PRIMARY KEY (label, version)
);
CREATE TABLE IF NOT EXISTS events (
    id INTEGER PRIMARY KEY,
    label TEXT NOT NULL REFERENCES skills(label) ON DELETE CASCADE,
    version INTEGER,
    at_unix_ms INTEGER NOT NULL,
    kind TEXT NOT NULL,
    message TEXT NOT NULL
);
";

/// A new version to save.
#[derive(Debug, Clone, PartialEq)]
pub struct NewVersion<'a> {
    /// The skill's label, `action(object)` or `action(object, target)`.
    pub label: &'a str,
    /// The kind of object it was written for (the first of [`object_kinds`]).
    pub object_kind: &'a str,
    /// Where it came from.
    pub provenance: Provenance,
    /// The script.
    pub source: &'a str,
    /// The demonstration it was conditioned on.
    pub demonstration: Option<&'a crate::Demonstration>,
    /// A line on why it exists.
    pub note: &'a str,
    /// When, in milliseconds since the Unix epoch.
    pub created_unix_ms: i64,
}

/// How a retrieval matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Match {
    /// The skill's label is the goal.
    Exact,
    /// Same action, same object kind.
    Kind,
}

/// A skill found for a goal: the head version of the skill.
#[derive(Debug, Clone, PartialEq)]
pub struct Retrieved {
    /// Which skill.
    pub key: SkillKey,
    /// Its newest version.
    pub version: SkillVersion,
    /// How it was found.
    pub matched: Match,
}

/// Something that happened to a skill: a failed run, a refused writer answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SkillEvent {
    /// The version it happened to (the head at the time), if there was one.
    pub version: Option<u32>,
    /// When, milliseconds since the Unix epoch.
    pub at_unix_ms: i64,
    /// `run failed` or `writer refused`.
    pub kind: String,
    /// What was said.
    pub message: String,
}

/// One line of `skills list`.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillSummary {
    /// Which skill.
    pub key: SkillKey,
    /// Its newest version number.
    pub head: u32,
    /// Provenance of the newest version.
    pub provenance: Provenance,
    /// Run statistics of the newest version.
    pub stats: RunStats,
}

/// The kinds an object counts as for retrieval, most specific first: `hinged`, `sliding`,
/// `button`, `wiper`, `pourable`, `graspable`, `container`, `surface`, and `object` when none
/// applies (a toy car that is pushed, a fixture). A skill written for an object is stored under its first kind; `pick(sponge)` finds
/// `pick(graspable)` through the sponge's second kind.
pub fn object_kinds(o: &SkillObject) -> Vec<&'static str> {
    use goalfilter_core::facts::JointKind;
    let a = o.affordances;
    let mut kinds = Vec::with_capacity(3);
    match o.joint.as_ref().map(|j| j.kind) {
        Some(JointKind::Revolute) => kinds.push("hinged"),
        Some(JointKind::Prismatic) => kinds.push("sliding"),
        None => {}
    }
    for (on, kind) in [
        (a.button, "button"),
        (a.wiper, "wiper"),
        (a.pourable, "pourable"),
        (a.graspable, "graspable"),
        (a.container, "container"),
        (a.surface, "surface"),
    ] {
        if on {
            kinds.push(kind);
        }
    }
    if kinds.is_empty() {
        kinds.push("object");
    }
    kinds
}

/// A skill library on disk (or in memory).
#[derive(Debug)]
pub struct SkillLibrary {
    conn: Connection,
    path: String,
}

impl SkillLibrary {
    /// Opens the library at `path`, creating it when the file does not exist.
    ///
    /// # Errors
    /// [`SkillError::Library`] naming the file when it cannot be opened, is not a goalfilter
    /// library, or has a schema version this build does not know.
    pub fn open(path: &Path) -> Result<Self, SkillError> {
        let name = path.display().to_string();
        let conn = Connection::open(path).map_err(|e| SkillError::Library {
            path: name.clone(),
            message: format!("cannot open: {e}"),
        })?;
        Self::init(conn, name)
    }

    /// Opens a scratch library at `path`, a file nothing needs after the process: as
    /// [`SkillLibrary::open`], but without waiting for the disk at each save
    /// (`synchronous=OFF`), so a crash may lose what was saved. The study's out-of-distribution
    /// chains carry their skills in one: on a disk that took milliseconds per sync, syncing
    /// made the default study 2.5 times slower (76 s against 30 s).
    ///
    /// # Errors
    /// As [`SkillLibrary::open`].
    pub fn open_scratch(path: &Path) -> Result<Self, SkillError> {
        let lib = Self::open(path)?;
        lib.conn
            .pragma_update(None, "synchronous", "OFF")
            .map_err(|e| lib.err(format!("cannot configure: {e}")))?;
        Ok(lib)
    }

    /// A library that lives in memory (tests, and `--fast` runs that keep nothing).
    ///
    /// # Errors
    /// [`SkillError::Library`] if SQLite cannot start.
    pub fn in_memory() -> Result<Self, SkillError> {
        let conn = Connection::open_in_memory().map_err(|e| SkillError::Library {
            path: ":memory:".into(),
            message: e.to_string(),
        })?;
        Self::init(conn, ":memory:".into())
    }

    /// The file it lives in.
    pub fn path(&self) -> &str {
        &self.path
    }

    pub(crate) fn err(&self, e: impl std::fmt::Display) -> SkillError {
        lib_err(&self.path, e)
    }

    fn init(conn: Connection, path: String) -> Result<Self, SkillError> {
        let lib = Self { conn, path };
        let app: i32 = lib
            .conn
            .query_row("PRAGMA application_id", [], |r| r.get(0))
            .map_err(|e| lib.err(format!("not an SQLite database ({e})")))?;
        let tables: i64 = lib
            .conn
            .query_row("SELECT count(*) FROM sqlite_master", [], |r| r.get(0))
            .map_err(|e| lib.err(format!("not an SQLite database ({e})")))?;
        if tables > 0 && app != APPLICATION_ID {
            return Err(lib.err(
                "an SQLite database, but not a goalfilter skill library (its application_id differs)",
            ));
        }
        lib.conn
            .pragma_update(None, "journal_mode", "WAL")
            .and_then(|()| lib.conn.pragma_update(None, "synchronous", "FULL"))
            .and_then(|()| lib.conn.pragma_update(None, "foreign_keys", "ON"))
            .and_then(|()| lib.conn.busy_timeout(std::time::Duration::from_secs(5)))
            .map_err(|e| lib.err(format!("cannot configure: {e}")))?;
        // The tables, the application id and the schema version go in one transaction: a
        // process killed while creating the library leaves an empty file, which the next open
        // creates again, never tables without the id (which no open would accept).
        lib.conn
            .execute_batch(&format!(
                "BEGIN IMMEDIATE; {SCHEMA} PRAGMA application_id = {APPLICATION_ID}; \
                 INSERT OR IGNORE INTO meta (key, value) VALUES ('schema_version', '{SCHEMA_VERSION}'); \
                 COMMIT;"
            ))
            .map_err(|e| lib.err(format!("cannot create the tables: {e}")))?;
        let stored: Option<String> = lib
            .conn
            .query_row(
                "SELECT value FROM meta WHERE key = 'schema_version'",
                [],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| lib.err(e))?;
        match stored {
            Some(v) if v == SCHEMA_VERSION.to_string() => {}
            None => return Err(lib.err("no schema version recorded")),
            Some(v) => {
                return Err(lib.err(format!(
                    "schema version {v}; this goalfilter reads version {SCHEMA_VERSION}"
                )));
            }
        }
        Ok(lib)
    }

    /// Saves a new version of `new.label` (creating the skill if needed) whose parent is the
    /// current head, and returns its version number. When this returns, the version is on disk.
    ///
    /// # Errors
    /// [`SkillError::Library`] for a label that is not `action(object[, target])`, an empty
    /// source, or a database failure (nothing is saved then).
    pub fn save(&mut self, new: &NewVersion<'_>) -> Result<u32, SkillError> {
        let goal: Goal = new
            .label
            .parse()
            .map_err(|e| self.err(format!("label: {e}")))?;
        if new.source.trim().is_empty() {
            return Err(self.err(format!("{}: the script is empty", new.label)));
        }
        let demonstration = new
            .demonstration
            .map(serde_json::to_string)
            .transpose()
            .map_err(|e| self.err(e))?;
        let label = goal.to_string();
        let tx = self
            .conn
            .transaction()
            .map_err(|e| lib_err(&self.path, e))?;
        tx.execute(
            "INSERT INTO skills (label, action, object_kind) VALUES (?1, ?2, ?3)
             ON CONFLICT(label) DO UPDATE SET object_kind = excluded.object_kind",
            params![label, goal.action.as_str(), new.object_kind],
        )
        .map_err(|e| lib_err(&self.path, e))?;
        let head: Option<u32> = tx
            .query_row(
                "SELECT max(version) FROM versions WHERE label = ?1",
                [&label],
                |r| r.get(0),
            )
            .map_err(|e| lib_err(&self.path, e))?;
        let version = head.map_or(1, |h| h + 1);
        tx.execute(
            "INSERT INTO versions (label, version, parent, provenance, created_unix_ms, source,
                                   demonstration, note)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
            params![
                label,
                version,
                head,
                new.provenance.as_str(),
                new.created_unix_ms,
                new.source,
                demonstration,
                new.note
            ],
        )
        .map_err(|e| lib_err(&self.path, e))?;
        tx.commit().map_err(|e| lib_err(&self.path, e))?;
        Ok(version)
    }

    /// Records one run of a skill version: a success, or a failure with its message (kept in
    /// the version's statistics and in the event log).
    ///
    /// # Errors
    /// [`SkillError::Library`] for an unknown version or a database failure.
    pub fn record_run(
        &mut self,
        label: &str,
        version: u32,
        outcome: Result<(), &str>,
        at_unix_ms: i64,
    ) -> Result<(), SkillError> {
        let tx = self
            .conn
            .transaction()
            .map_err(|e| lib_err(&self.path, e))?;
        let changed = match outcome {
            Ok(()) => tx.execute(
                "UPDATE versions SET runs = runs + 1 WHERE label = ?1 AND version = ?2",
                params![label, version],
            ),
            Err(message) => tx
                .execute(
                    "UPDATE versions SET runs = runs + 1, failures = failures + 1, last_error = ?3
                     WHERE label = ?1 AND version = ?2",
                    params![label, version, message],
                )
                .and_then(|n| {
                    tx.execute(
                        "INSERT INTO events (label, version, at_unix_ms, kind, message)
                         VALUES (?1, ?2, ?3, 'run failed', ?4)",
                        params![label, version, at_unix_ms, message],
                    )?;
                    Ok(n)
                }),
        }
        .map_err(|e| lib_err(&self.path, e))?;
        if changed == 0 {
            return Err(lib_err(
                &self.path,
                format!("no version {version} of {label}"),
            ));
        }
        tx.commit().map_err(|e| lib_err(&self.path, e))
    }

    /// Records that a skill writer's answer for `label` was refused (the previous version stays).
    ///
    /// # Errors
    /// [`SkillError::Library`] for a database failure; an unknown label is created first, so the
    /// failure of a first attempt is kept too.
    pub fn record_writer_failure(
        &mut self,
        label: &str,
        object_kind: &str,
        message: &str,
        at_unix_ms: i64,
    ) -> Result<(), SkillError> {
        let goal: Goal = label.parse().map_err(|e| self.err(format!("label: {e}")))?;
        let tx = self
            .conn
            .transaction()
            .map_err(|e| lib_err(&self.path, e))?;
        tx.execute(
            "INSERT INTO skills (label, action, object_kind) VALUES (?1, ?2, ?3)
             ON CONFLICT(label) DO NOTHING",
            params![goal.to_string(), goal.action.as_str(), object_kind],
        )
        .and_then(|_| {
            tx.execute(
                "INSERT INTO events (label, version, at_unix_ms, kind, message)
                 VALUES (?1, (SELECT max(version) FROM versions WHERE label = ?1), ?2,
                         'writer refused', ?3)",
                params![goal.to_string(), at_unix_ms, message],
            )
        })
        .map_err(|e| lib_err(&self.path, e))?;
        tx.commit().map_err(|e| lib_err(&self.path, e))
    }

    /// The event log of a skill (failed runs, refused writer answers), oldest first.
    ///
    /// # Errors
    /// [`SkillError::Library`] for a database failure.
    pub fn events(&self, label: &str) -> Result<Vec<SkillEvent>, SkillError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT version, at_unix_ms, kind, message FROM events WHERE label = ?1
                 ORDER BY id",
            )
            .map_err(|e| self.err(e))?;
        st.query_map([label], |r| {
            Ok(SkillEvent {
                version: r.get(0)?,
                at_unix_ms: r.get(1)?,
                kind: r.get(2)?,
                message: r.get(3)?,
            })
        })
        .and_then(Iterator::collect)
        .map_err(|e| self.err(e))
    }

    /// The skill's key, if the library has it.
    ///
    /// # Errors
    /// [`SkillError::Library`] for a database failure.
    pub fn key(&self, label: &str) -> Result<Option<SkillKey>, SkillError> {
        self.conn
            .query_row(
                "SELECT label, action, object_kind FROM skills WHERE label = ?1",
                [label],
                |r| {
                    Ok(SkillKey {
                        label: r.get(0)?,
                        action: r.get(1)?,
                        object_kind: r.get(2)?,
                    })
                },
            )
            .optional()
            .map_err(|e| self.err(e))
    }

    /// Every version of a skill, oldest first (empty when there is no such skill).
    ///
    /// # Errors
    /// [`SkillError::Library`] for a database failure or a stored row this build cannot read.
    pub fn history(&self, label: &str) -> Result<Vec<SkillVersion>, SkillError> {
        self.versions_where("label = ?1", label)
    }

    /// The newest version of a skill.
    ///
    /// # Errors
    /// As [`SkillLibrary::history`].
    pub fn head(&self, label: &str) -> Result<Option<SkillVersion>, SkillError> {
        Ok(self
            .versions_where(
                "label = ?1 AND version = (SELECT max(version) FROM versions WHERE label = ?1)",
                label,
            )?
            .pop())
    }

    fn versions_where(
        &self,
        condition: &str,
        label: &str,
    ) -> Result<Vec<SkillVersion>, SkillError> {
        let sql = format!(
            "SELECT version, parent, provenance, created_unix_ms, source, demonstration, note,
                    runs, failures, last_error
             FROM versions WHERE {condition} ORDER BY version"
        );
        let mut st = self.conn.prepare(&sql).map_err(|e| self.err(e))?;
        let rows = st
            .query_map([label], |r| {
                Ok((
                    r.get::<_, u32>(0)?,
                    r.get::<_, Option<u32>>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, i64>(3)?,
                    r.get::<_, String>(4)?,
                    r.get::<_, Option<String>>(5)?,
                    r.get::<_, String>(6)?,
                    r.get::<_, i64>(7)?,
                    r.get::<_, i64>(8)?,
                    r.get::<_, Option<String>>(9)?,
                ))
            })
            .and_then(Iterator::collect::<Result<Vec<_>, _>>)
            .map_err(|e| self.err(e))?;
        rows.into_iter()
            .map(
                |(
                    version,
                    parent,
                    provenance,
                    created,
                    source,
                    demo,
                    note,
                    runs,
                    failures,
                    last,
                )| {
                    let provenance = provenance
                        .parse()
                        .map_err(|e: String| self.err(format!("{label} v{version}: {e}")))?;
                    let demonstration = demo
                        .map(|d| serde_json::from_str(&d))
                        .transpose()
                        .map_err(|e| self.err(format!("{label} v{version}: demonstration: {e}")))?;
                    Ok(SkillVersion {
                        version,
                        parent,
                        provenance,
                        created_unix_ms: created,
                        source,
                        demonstration,
                        note,
                        stats: RunStats {
                            runs: u64::try_from(runs).unwrap_or(0),
                            failures: u64::try_from(failures).unwrap_or(0),
                            last_error: last,
                        },
                    })
                },
            )
            .collect()
    }

    /// Every skill with its newest version, by label.
    ///
    /// # Errors
    /// [`SkillError::Library`] for a database failure.
    pub fn list(&self) -> Result<Vec<SkillSummary>, SkillError> {
        let keys = self.keys(
            "SELECT label, action, object_kind FROM skills ORDER BY label",
            &[],
        )?;
        let mut out = Vec::with_capacity(keys.len());
        for key in keys {
            if let Some(head) = self.head(&key.label)? {
                out.push(SkillSummary {
                    key,
                    head: head.version,
                    provenance: head.provenance,
                    stats: head.stats,
                });
            }
        }
        Ok(out)
    }

    fn keys(&self, sql: &str, args: &[&str]) -> Result<Vec<SkillKey>, SkillError> {
        let mut st = self.conn.prepare(sql).map_err(|e| self.err(e))?;
        st.query_map(rusqlite::params_from_iter(args), |r| {
            Ok(SkillKey {
                label: r.get(0)?,
                action: r.get(1)?,
                object_kind: r.get(2)?,
            })
        })
        .and_then(Iterator::collect)
        .map_err(|e| self.err(e))
    }

    /// The skill to use for `goal` on an object of the given kinds (most specific first, as
    /// [`object_kinds`] lists them): the exact label, then the same action and a kind, in the
    /// object's order of kinds, the most recently changed skill first; then none.
    ///
    /// # Errors
    /// [`SkillError::Library`] for a database failure.
    pub fn retrieve(&self, goal: &Goal, kinds: &[&str]) -> Result<Option<Retrieved>, SkillError> {
        let label = goal.to_string();
        if let (Some(key), Some(version)) = (self.key(&label)?, self.head(&label)?) {
            return Ok(Some(Retrieved {
                key,
                version,
                matched: Match::Exact,
            }));
        }
        for kind in kinds {
            let candidates = self.keys(
                "SELECT s.label, s.action, s.object_kind FROM skills s
                 JOIN versions v ON v.label = s.label
                 WHERE s.action = ?1 AND s.object_kind = ?2
                 GROUP BY s.label ORDER BY max(v.created_unix_ms) DESC, s.label",
                &[goal.action.as_str(), kind],
            )?;
            if let Some(key) = candidates.into_iter().next()
                && let Some(version) = self.head(&key.label)?
            {
                return Ok(Some(Retrieved {
                    key,
                    version,
                    matched: Match::Kind,
                }));
            }
        }
        Ok(None)
    }

    /// Removes a skill with all its versions and events; false when there was none.
    ///
    /// # Errors
    /// [`SkillError::Library`] for a database failure.
    pub fn remove(&mut self, label: &str) -> Result<bool, SkillError> {
        let n = self
            .conn
            .execute("DELETE FROM skills WHERE label = ?1", [label])
            .map_err(|e| self.err(e))?;
        Ok(n > 0)
    }

    /// Runs SQLite's integrity check.
    ///
    /// # Errors
    /// [`SkillError::Library`] with SQLite's findings when the file is damaged.
    pub fn integrity_check(&self) -> Result<(), SkillError> {
        let result: String = self
            .conn
            .query_row("PRAGMA integrity_check", [], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        if result == "ok" {
            Ok(())
        } else {
            Err(self.err(format!("integrity check failed: {result}")))
        }
    }

    pub(crate) fn connection(&mut self) -> &mut Connection {
        &mut self.conn
    }
}

pub(crate) fn lib_err(path: &str, e: impl std::fmt::Display) -> SkillError {
    SkillError::Library {
        path: path.to_owned(),
        message: e.to_string(),
    }
}
