//! `goalfilter skills init|list|show|history|export|import|rm`: the skill library from the
//! command line. Every command takes `--library PATH` (default: `$GOALFILTER_LIBRARY`, else
//! `$XDG_DATA_HOME/goalfilter/skills.sqlite`, else `~/.local/share/goalfilter/skills.sqlite`) and
//! `--json`.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use goalfilter_sim::{SimConfig, World};
use goalfilter_skills::{SkillLibrary, SkillVersion, load_starter_skills};
use serde_json::json;

/// Where the library is and how to print.
#[allow(clippy::doc_markdown)] // --help text, shown verbatim.
#[derive(Debug, Args)]
pub(crate) struct LibraryArgs {
    /// The library file (default: $GOALFILTER_LIBRARY, else the user's data directory).
    #[arg(long)]
    pub(crate) library: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub(crate) json: bool,
}

// Doc comments here are --help text, shown verbatim: no Markdown backticks.
#[allow(clippy::doc_markdown)]
#[derive(Debug, Subcommand)]
pub(crate) enum LibraryCommand {
    /// Create a library holding the starter skills (refused if the file already holds skills).
    Init(LibraryArgs),
    /// List the skills with their newest version, provenance and run statistics.
    List(LibraryArgs),
    /// Print one skill's script and details (the newest version unless --version is given).
    ///
    /// The starter skills are stored by object kind ('open(hinged)'); a goal such as
    /// 'open(oven)' finds the skill retrieval would use when a scene is named (--scene kitchen).
    Show {
        /// The skill's label, e.g. 'open(hinged)', or a goal such as 'open(oven)' with --scene.
        label: String,
        /// Which version.
        #[arg(long)]
        version: Option<u32>,
        /// A scene file or built-in scene name: a goal that is not a label is resolved as
        /// retrieval does (exact label, else action and the object's kinds).
        #[arg(long)]
        scene: Option<String>,
        #[command(flatten)]
        args: LibraryArgs,
    },
    /// Print every version of a skill (parent, provenance, time, note, runs) and its event log.
    History {
        /// The skill's label.
        label: String,
        #[command(flatten)]
        args: LibraryArgs,
    },
    /// Write the whole library as JSON (to stdout, or to --out).
    Export {
        /// The file to write.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        args: LibraryArgs,
    },
    /// Add the skills of an exported JSON file (checked whole first; a bad file changes nothing).
    Import {
        /// The exported file.
        file: PathBuf,
        #[command(flatten)]
        args: LibraryArgs,
    },
    /// Remove a skill with all its versions.
    Rm {
        /// The skill's label.
        label: String,
        #[command(flatten)]
        args: LibraryArgs,
    },
}

/// The default library file.
pub(crate) fn default_library_path() -> PathBuf {
    if let Some(p) = std::env::var_os("GOALFILTER_LIBRARY") {
        return PathBuf::from(p);
    }
    let data = std::env::var_os("XDG_DATA_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))
        .unwrap_or_else(|| PathBuf::from("."));
    data.join("goalfilter").join("skills.sqlite")
}

/// Milliseconds since the Unix epoch, now.
pub(crate) fn now_unix_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_millis()).unwrap_or(i64::MAX))
}

/// Milliseconds since the Unix epoch as a UTC date and time, `2026-12-15 17:04:05 UTC` (the
/// proleptic Gregorian calendar, as `date -u` prints it).
pub(crate) fn utc_text(unix_ms: i64) -> String {
    let secs = unix_ms.div_euclid(1000);
    let (days, rest) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Days since 1970-01-01 to year, month, day (H. Hinnant's civil_from_days).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02} UTC",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

/// Opens a library that must exist already.
pub(crate) fn open_existing(path: &Path) -> Result<SkillLibrary> {
    if !path.exists() {
        bail!(
            "no skill library at {}; create one with `goalfilter skills init --library {}`",
            path.display(),
            path.display()
        );
    }
    Ok(SkillLibrary::open(path)?)
}

pub(crate) fn path_of(args: &LibraryArgs) -> PathBuf {
    args.library.clone().unwrap_or_else(default_library_path)
}

fn version_json(v: &SkillVersion) -> serde_json::Value {
    json!({
        "version": v.version,
        "parent": v.parent,
        "provenance": v.provenance.as_str(),
        "created_unix_ms": v.created_unix_ms,
        "note": v.note,
        "runs": v.stats.runs,
        "failures": v.stats.failures,
        "last_error": v.stats.last_error,
        "demonstration_waypoints": v.demonstration.as_ref().map(|d| d.waypoints.len()),
    })
}

pub(crate) fn run(cmd: &LibraryCommand) -> Result<()> {
    match cmd {
        LibraryCommand::Init(args) => init(args),
        LibraryCommand::List(args) => list(args),
        LibraryCommand::Show {
            label,
            version,
            scene,
            args,
        } => show(label, *version, scene.as_deref(), args),
        LibraryCommand::History { label, args } => history(label, args),
        LibraryCommand::Export { out, args } => {
            let library = open_existing(&path_of(args))?;
            let text = serde_json::to_string_pretty(&library.export()?)?;
            match out {
                Some(file) => {
                    std::fs::write(file, text + "\n")
                        .with_context(|| format!("cannot write {}", file.display()))?;
                    eprintln!("wrote {}", file.display());
                }
                None => println!("{text}"),
            }
            Ok(())
        }
        LibraryCommand::Import { file, args } => {
            let text = std::fs::read_to_string(file)
                .with_context(|| format!("cannot read {}", file.display()))?;
            let path = path_of(args);
            if !path.exists() {
                // Check the file before a new library is created for it.
                SkillLibrary::in_memory()?.import_json(&file.display().to_string(), &text)?;
            }
            let mut library = open_or_create(&path)?;
            let report = library.import_json(&file.display().to_string(), &text)?;
            if args.json {
                println!("{}", serde_json::to_string(&report)?);
            } else {
                println!(
                    "{}: {} skills added, {} versions added, {} already there",
                    path.display(),
                    report.skills_added,
                    report.versions_added,
                    report.versions_skipped
                );
            }
            Ok(())
        }
        LibraryCommand::Rm { label, args } => {
            let path = path_of(args);
            let mut library = open_existing(&path)?;
            if !library.remove(label)? {
                bail!("{}: no skill {label:?}", path.display());
            }
            if args.json {
                println!("{}", json!({ "removed": label }));
            } else {
                println!("{}: removed {label}", path.display());
            }
            Ok(())
        }
    }
}

pub(crate) fn open_or_create(path: &Path) -> Result<SkillLibrary> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the directory {}", dir.display()))?;
    }
    Ok(SkillLibrary::open(path)?)
}

fn init(args: &LibraryArgs) -> Result<()> {
    let path = path_of(args);
    let mut library = open_or_create(&path)?;
    let existing = library.list()?.len();
    if existing > 0 {
        bail!(
            "{} already holds {existing} skills; nothing was changed (remove the file to start over)",
            path.display()
        );
    }
    let n = load_starter_skills(&mut library, now_unix_ms())?;
    if args.json {
        println!(
            "{}",
            json!({ "library": path.display().to_string(), "skills": n })
        );
    } else {
        println!("{}: created with {n} starter skills", path.display());
    }
    Ok(())
}

fn list(args: &LibraryArgs) -> Result<()> {
    let library = open_existing(&path_of(args))?;
    let skills = library.list()?;
    if args.json {
        let rows: Vec<_> = skills
            .iter()
            .map(|s| {
                json!({
                    "label": s.key.label,
                    "action": s.key.action,
                    "object_kind": s.key.object_kind,
                    "version": s.head,
                    "provenance": s.provenance.as_str(),
                    "runs": s.stats.runs,
                    "failures": s.stats.failures,
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    println!(
        "{:<28} {:<10} {:>7}  {:<13} {:>5} {:>8}",
        "skill", "kind", "version", "provenance", "runs", "failures"
    );
    for s in &skills {
        println!(
            "{:<28} {:<10} {:>7}  {:<13} {:>5} {:>8}",
            s.key.label,
            s.key.object_kind,
            format!("v{}", s.head),
            s.provenance.as_str(),
            s.stats.runs,
            s.stats.failures
        );
    }
    println!("{} skills in {}", skills.len(), library.path());
    Ok(())
}

/// The label `asked` names in `library`: itself when it is one; else, with a scene, the skill
/// retrieval would use for the goal; else an error listing the skills for its action.
fn resolve(library: &SkillLibrary, asked: &str, scene: Option<&str>) -> Result<String> {
    if !library.history(asked)?.is_empty() {
        return Ok(asked.to_owned());
    }
    let path = library.path();
    let goal: goalfilter_core::Goal = asked
        .parse()
        .with_context(|| format!("{path}: no skill {asked:?}"))?;
    let same_action: Vec<String> = library
        .list()?
        .into_iter()
        .filter(|s| s.key.action == goal.action.as_str())
        .map(|s| s.key.label)
        .collect();
    let Some(scene_name) = scene else {
        bail!(
            "{path}: no skill labelled {asked:?}; skills for {}: {} (skills are stored by \
             object kind; add --scene SCENE to find the one retrieval uses for {asked})",
            goal.action.as_str(),
            if same_action.is_empty() {
                "none".to_owned()
            } else {
                same_action.join(", ")
            }
        );
    };
    let world = World::new(
        crate::scene_cmd::load_scene(scene_name)?,
        SimConfig::default(),
    );
    let skill_scene = goalfilter_session::from_sim::skill_scene(&world);
    let object = skill_scene.object(&goal.object).with_context(|| {
        format!(
            "--scene {scene_name}: no object {:?}; it has {}",
            goal.object.as_str(),
            world.scene().object_ids()
        )
    })?;
    let kinds = goalfilter_skills::object_kinds(object);
    match library.retrieve(&goal, &kinds)? {
        Some(found) => Ok(found.key.label),
        None => bail!(
            "{path}: no skill for {goal} in {scene_name} (its object counts as {}); the robot \
             takes the straight line toward it",
            kinds.join(", ")
        ),
    }
}

fn show(label: &str, version: Option<u32>, scene: Option<&str>, args: &LibraryArgs) -> Result<()> {
    let path = path_of(args);
    let library = open_existing(&path)?;
    let resolved = resolve(&library, label, scene)?;
    if resolved != label && !args.json {
        println!("{label} is served by {resolved}");
    }
    let label = resolved.as_str();
    let history = library.history(label)?;
    let Some(v) = (match version {
        Some(n) => history.iter().find(|v| v.version == n),
        None => history.last(),
    }) else {
        match version {
            Some(n) if !history.is_empty() => {
                bail!(
                    "{}: {label} has no version {n} (its newest is v{})",
                    path.display(),
                    history.len()
                )
            }
            _ => bail!("{}: no skill {label:?}", path.display()),
        }
    };
    if args.json {
        let mut j = version_json(v);
        j["label"] = json!(label);
        j["source"] = json!(v.source);
        j["demonstration"] = serde_json::to_value(&v.demonstration)?;
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "{label} v{} ({}{}) — {}",
            v.version,
            v.provenance,
            v.parent.map(|p| format!(", from v{p}")).unwrap_or_default(),
            v.note
        );
        println!("{}", v.source.trim_end());
    }
    Ok(())
}

fn history(label: &str, args: &LibraryArgs) -> Result<()> {
    let path = path_of(args);
    let library = open_existing(&path)?;
    let versions = library.history(label)?;
    if versions.is_empty() {
        bail!("{}: no skill {label:?}", path.display());
    }
    let events = library.events(label)?;
    if args.json {
        let events: Vec<_> = events
            .iter()
            .map(|e| {
                json!({ "version": e.version, "at_unix_ms": e.at_unix_ms, "kind": e.kind,
                        "message": e.message })
            })
            .collect();
        let versions: Vec<_> = versions.iter().map(version_json).collect();
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({ "label": label, "versions": versions, "events": events })
            )?
        );
        return Ok(());
    }
    for v in &versions {
        println!(
            "v{:<3} {:<13} parent {:<5} {}  runs {} failures {}  {}",
            v.version,
            v.provenance.as_str(),
            v.parent.map_or("-".to_owned(), |p| format!("v{p}")),
            utc_text(v.created_unix_ms),
            v.stats.runs,
            v.stats.failures,
            v.note
        );
    }
    for e in &events {
        let v = e.version.map_or("-".to_owned(), |v| format!("v{v}"));
        println!(
            "  {} ({v}, {}): {}",
            e.kind,
            utc_text(e.at_unix_ms),
            e.message
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_read_as_utc_dates() {
        assert_eq!(utc_text(0), "1970-01-01 00:00:00 UTC");
        assert_eq!(utc_text(951_782_400_000), "2000-02-29 00:00:00 UTC");
        assert_eq!(utc_text(1_797_354_245_123), "2026-12-15 17:04:05 UTC");
        assert_eq!(utc_text(-1000), "1969-12-31 23:59:59 UTC");
    }
}
