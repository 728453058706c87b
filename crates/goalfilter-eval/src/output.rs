//! The files of a study's output directory, and merging shard directories.
//!
//! A run (or a shard) writes `study.json` (what the study was), `trials.csv` (every trial) and,
//! when it ran the traced trial, `belief.csv`. A whole study (or a merge) adds `summary.json`,
//! `statistics.json`, `report.md` and the plots.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{EvalError, Result};
use crate::plots::draw_all;
use crate::report::{StudyInfo, report};
use crate::summary::{SummaryRow, analyse, summarise};
use crate::trial::{BeliefSample, TrialRow, row_key};

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Io {
        path: path.to_owned(),
        source,
    }
}

fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> Result<()> {
    let mut w = csv::Writer::from_path(path).map_err(|e| EvalError::Results {
        path: path.to_owned(),
        problem: e.to_string(),
    })?;
    for r in rows {
        w.serialize(r).map_err(|e| EvalError::Results {
            path: path.to_owned(),
            problem: e.to_string(),
        })?;
    }
    w.flush().map_err(io(path))
}

fn read_csv<T: DeserializeOwned>(path: &Path) -> Result<Vec<T>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| EvalError::Results {
        path: path.to_owned(),
        problem: e.to_string(),
    })?;
    r.deserialize()
        .enumerate()
        .map(|(i, row)| {
            row.map_err(|e| EvalError::Results {
                path: path.to_owned(),
                problem: format!("row {}: {e}", i + 1),
            })
        })
        .collect()
}

fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| EvalError::Results {
        path: path.to_owned(),
        problem: e.to_string(),
    })?;
    text.push('\n');
    std::fs::write(path, text).map_err(io(path))
}

/// Writes what a run or shard produced: `study.json`, `trials.csv`, `belief.csv`.
///
/// # Errors
/// [`EvalError::Io`] naming the file.
pub fn write_run(
    dir: &Path,
    info: &StudyInfo,
    rows: &[TrialRow],
    belief: &[BeliefSample],
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    write_json(&dir.join("study.json"), info)?;
    write_csv(&dir.join("trials.csv"), rows)?;
    if !belief.is_empty() {
        write_csv(&dir.join("belief.csv"), belief)?;
    }
    Ok(())
}

/// Writes the report of a whole study: `summary.json`, `statistics.json`, `report.md` and the
/// plots; returns the summary (what `--json` prints).
///
/// # Errors
/// [`EvalError::Io`] or [`EvalError::Plot`] naming the file.
pub fn write_report(
    dir: &Path,
    info: &StudyInfo,
    rows: &[TrialRow],
    belief: &[BeliefSample],
) -> Result<Vec<SummaryRow>> {
    let summary = summarise(rows, &info.conditions, info.confident_weight);
    let analysis = analyse(rows, &info.conditions, info.confident_weight);
    write_json(&dir.join("summary.json"), &summary)?;
    write_json(&dir.join("statistics.json"), &analysis)?;
    let traced = belief.first().map_or_else(String::new, |_| {
        let (p, c, s, r, t) = crate::trial::traced_names(info);
        format!("belief over time: participant {p}, {c}, {s}, repetition {r}, task {t}")
    });
    let plots = draw_all(
        dir,
        &analysis,
        &summary,
        &info.conditions,
        (belief, &traced),
    )?;
    let text = report(info, &summary, &analysis, rows.len(), &plots);
    let path = dir.join("report.md");
    std::fs::write(&path, text).map_err(io(&path))?;
    Ok(summary)
}

/// Reads a run's or shard's `study.json`, `trials.csv` and `belief.csv`.
///
/// # Errors
/// [`EvalError::Io`] or [`EvalError::Results`] naming the file.
pub fn read_run(dir: &Path) -> Result<(StudyInfo, Vec<TrialRow>, Vec<BeliefSample>)> {
    let study = dir.join("study.json");
    let text = std::fs::read_to_string(&study).map_err(io(&study))?;
    let info: StudyInfo = serde_json::from_str(&text).map_err(|e| EvalError::Results {
        path: study.clone(),
        problem: format!("not a study.json written by goalfilter eval: {e}"),
    })?;
    let rows = read_csv(&dir.join("trials.csv"))?;
    let belief_path = dir.join("belief.csv");
    let belief = if belief_path.exists() {
        read_csv(&belief_path)?
    } else {
        Vec::new()
    };
    Ok((info, rows, belief))
}

/// Combines shard directories into the rows of the whole study: the shards must be of one
/// study (everything in `study.json` but the shard and command equal) and together be every
/// shard 1..N exactly once.
///
/// # Errors
/// [`EvalError::Results`] naming the directory that does not fit.
pub fn merge(dirs: &[PathBuf]) -> Result<(StudyInfo, Vec<TrialRow>, Vec<BeliefSample>)> {
    let mut first: Option<StudyInfo> = None;
    let mut seen: Vec<usize> = Vec::new();
    let mut count = 0;
    let (mut rows, mut belief) = (Vec::new(), Vec::new());
    for dir in dirs {
        let (info, r, b) = read_run(dir)?;
        let problem = |problem: String| EvalError::Results {
            path: dir.join("study.json"),
            problem,
        };
        let shard =
            crate::study::Shard::parse(&info.shard).map_err(|e| problem(format!("shard: {e}")))?;
        if let Some(f) = &first {
            let same = StudyInfo {
                command: f.command.clone(),
                shard: f.shard.clone(),
                ..info.clone()
            };
            if same != *f {
                return Err(problem(format!(
                    "not the same study as {} (seed, participants, conditions, scenes and \
                     settings must be equal)",
                    dirs[0].display()
                )));
            }
            if shard.count != count {
                return Err(problem(format!(
                    "shard {shard} of a study cut into {count}"
                )));
            }
        } else {
            count = shard.count;
            first = Some(info);
        }
        if seen.contains(&shard.index) {
            return Err(problem(format!("shard {shard} given twice")));
        }
        seen.push(shard.index);
        rows.extend(r);
        belief.extend(b);
    }
    let Some(mut info) = first else {
        return Err(EvalError::Settings {
            field: "merge",
            problem: "expected at least one directory".to_owned(),
        });
    };
    if seen.len() != count {
        let missing: Vec<String> = (1..=count)
            .filter(|i| !seen.contains(i))
            .map(|i| format!("{i}/{count}"))
            .collect();
        return Err(EvalError::Settings {
            field: "merge",
            problem: format!("shards missing: {}", missing.join(", ")),
        });
    }
    rows.sort_by_key(row_key);
    "1/1".clone_into(&mut info.shard);
    Ok((info, rows, belief))
}
