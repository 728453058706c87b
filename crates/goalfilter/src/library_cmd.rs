//! `goalfilter skills init|list|show|history|export|import|rm`: the skill library from the
//! command line. Every command takes `--library PATH` (default: `$GOALFILTER_LIBRARY`, else
//! `$XDG_DATA_HOME/goalfilter/skills.sqlite`, else `~/.local/share/goalfilter/skills.sqlite`) and
//! `--json`.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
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
    Show {
        /// The skill's label, e.g. 'open(hinged)' or 'open(oven)'.
        label: String,
        /// Which version.
        #[arg(long)]
        version: Option<u32>,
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
            args,
        } => show(label, *version, args),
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

fn show(label: &str, version: Option<u32>, args: &LibraryArgs) -> Result<()> {
    let path = path_of(args);
    let library = open_existing(&path)?;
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
            "v{:<3} {:<13} parent {:<5} at {} ms  runs {} failures {}  {}",
            v.version,
            v.provenance.as_str(),
            v.parent.map_or("-".to_owned(), |p| format!("v{p}")),
            v.created_unix_ms,
            v.stats.runs,
            v.stats.failures,
            v.note
        );
    }
    for e in &events {
        let v = e.version.map_or("-".to_owned(), |v| format!("v{v}"));
        println!("  {} ({v}, at {} ms): {}", e.kind, e.at_unix_ms, e.message);
    }
    Ok(())
}
