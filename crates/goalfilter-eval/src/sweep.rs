//! `eval --sweep PARAM=V1,V2,…`: the study run once per value of one participant parameter,
//! everyone given that value, and each condition's control-time saving against teleop's over
//! the values (`sweep.json`, `sweep.md`, `sweep.svg`/`.png`). The question it answers: does
//! the assistance still help — and does it do no harm — for people unlike the default ones
//! (sceptical or trusting, slow or quick, precise or not)? One session setting can be swept
//! too, `told_after_s` (how late `oracle` and `oracle-plus` are told each goal): how fast
//! inference must be for an arbitration to save what it does told at once.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::error::{EvalError, Result};
use crate::population::ParticipantModel;
use crate::study::StudyConfig;
use crate::summary::groups_of;
use crate::trial::TrialRow;

/// The parameters a sweep can set: [`ParticipantModel`]'s fields (`reliance` from 0, sceptical,
/// to 1, trusting) and the session's `told_after_s`.
pub const SWEEPABLE: [&str; 14] = [
    "reliance",
    "speed_m_per_s",
    "noise",
    "reaction_s",
    "pause_rate_per_s",
    "one_axis_share",
    "fine_trust_rate_per_s",
    "patience_s",
    "switch_rate_per_s",
    "switch_for_s",
    "offer_rate_per_s",
    "trust_cos",
    "trust_loss",
    "told_after_s",
];

/// Reads `PARAM=V1,V2,…`.
///
/// # Errors
/// [`EvalError::Settings`] naming what is wrong and what was expected.
pub fn parse(text: &str) -> Result<(String, Vec<f64>)> {
    let bad = |problem: String| EvalError::Settings {
        field: "--sweep",
        problem,
    };
    let (name, values) = text
        .split_once('=')
        .ok_or_else(|| bad(format!("{text:?}: expected PARAM=V1,V2,…")))?;
    let name = name.trim();
    if !SWEEPABLE.contains(&name) {
        return Err(bad(format!(
            "unknown parameter {name:?}; expected one of {}",
            SWEEPABLE.join(", ")
        )));
    }
    let values = values
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| bad(format!("{name}: {v:?} is not a number ≥ 0")))
        })
        .collect::<Result<Vec<_>>>()?;
    if values.len() < 2 {
        return Err(bad(format!("{name}: expected at least two values")));
    }
    if matches!(
        name,
        "reliance" | "one_axis_share" | "trust_cos" | "trust_loss"
    ) && let Some(v) = values.iter().find(|v| **v > 1.0)
    {
        return Err(bad(format!("{name}: {v} is above 1")));
    }
    Ok((name.to_owned(), values))
}

/// Sets `name` (one of [`SWEEPABLE`], as [`parse`] checked) to `value`: for everyone, or for
/// the session every condition starts from.
pub fn set(study: &mut StudyConfig, name: &str, value: f64) {
    if name == "told_after_s" {
        study.session.told_after = std::time::Duration::from_secs_f64(value);
        return;
    }
    set_participants(&mut study.model, name, value);
}

/// Gives everyone `value` for the participant parameter `name`.
fn set_participants(model: &mut ParticipantModel, name: &str, value: f64) {
    let range = match name {
        "reliance" => &mut model.reliance,
        "speed_m_per_s" => &mut model.speed_m_per_s,
        "noise" => &mut model.noise,
        "reaction_s" => &mut model.reaction_s,
        "pause_rate_per_s" => &mut model.pause_rate_per_s,
        "fine_trust_rate_per_s" => &mut model.fine_trust_rate_per_s,
        "patience_s" => &mut model.patience_s,
        "switch_rate_per_s" => &mut model.switch_rate_per_s,
        "switch_for_s" => &mut model.switch_for_s,
        "offer_rate_per_s" => &mut model.offer_rate_per_s,
        "one_axis_share" => {
            model.one_axis_share = value;
            return;
        }
        "trust_cos" => {
            model.trust_cos = value;
            return;
        }
        "trust_loss" => {
            model.trust_loss = value;
            return;
        }
        _ => return,
    };
    *range = value..=value;
}

/// One condition in one analysis group at one value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The parameter's value.
    pub value: f64,
    /// "in distribution" or the out-of-distribution scene.
    pub group: String,
    /// The condition.
    pub condition: String,
    /// Mean over the group's trials.
    pub success_rate: f64,
    /// Mean over the group's trials, s.
    pub total_time_s: f64,
    /// Mean over the group's trials, s.
    pub control_time_s: f64,
    /// `1 − control / teleop's control` (`null` without teleop among the conditions).
    pub control_saving: Option<f64>,
}

/// The points of one study, run at `value`.
pub fn points(value: f64, rows: &[TrialRow], conditions: &[String]) -> Vec<SweepPoint> {
    let mut out = Vec::new();
    for g in groups_of(rows) {
        let mean = |c: &str, f: fn(&TrialRow) -> f64| {
            let these: Vec<f64> = rows
                .iter()
                .filter(|r| r.condition == c && g.scenes.contains(&r.scene))
                .map(f)
                .collect();
            (!these.is_empty()).then(|| these.iter().sum::<f64>() / these.len() as f64)
        };
        let teleop = mean("teleop", |r| r.control_time_s).filter(|t| *t > 0.0);
        for c in conditions {
            let Some(control_time_s) = mean(c, |r| r.control_time_s) else {
                continue;
            };
            out.push(SweepPoint {
                value,
                group: g.name.clone(),
                condition: c.clone(),
                success_rate: mean(c, |r| f64::from(u8::from(r.success))).unwrap_or(0.0),
                total_time_s: mean(c, |r| r.total_time_s).unwrap_or(0.0),
                control_time_s,
                control_saving: teleop.map(|t| 1.0 - control_time_s / t),
            });
        }
    }
    out
}

/// The sweep as a Markdown table, one row per value, group and condition.
pub fn table(param: &str, points: &[SweepPoint]) -> String {
    let mut out = format!(
        "# goalfilter: the study over {param}\n\nEveryone given each value in turn; means over \
         the group's trials. Saving: 1 − control time / teleop's.\n\n| {param} | group | \
         condition | success | total time (s) | control time (s) | saving |\n\
         |---|---|---|---|---|---|---|\n"
    );
    for p in points {
        let saving = p
            .control_saving
            .map_or_else(|| "–".to_owned(), |s| format!("{:+.0} %", 100.0 * s));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.2} | {:.1} | {:.1} | {saving} |",
            p.value, p.group, p.condition, p.success_rate, p.total_time_s, p.control_time_s
        );
    }
    out
}

/// Writes `sweep.json`, `sweep.md` and the plot into `dir`.
///
/// # Errors
/// [`EvalError::Io`] or [`EvalError::Plot`] naming the file.
pub fn write(dir: &Path, param: &str, points: &[SweepPoint]) -> Result<()> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| EvalError::Io { path, source }
    };
    let json = dir.join("sweep.json");
    let text = serde_json::to_string_pretty(points).map_err(|e| EvalError::Results {
        path: json.clone(),
        problem: e.to_string(),
    })?;
    std::fs::write(&json, text).map_err(io(&json))?;
    let md = dir.join("sweep.md");
    std::fs::write(&md, table(param, points)).map_err(io(&md))?;
    crate::plots::draw_sweep(dir, param, points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sweep_names_a_known_parameter_and_two_values_or_more() {
        assert_eq!(
            parse("reliance=0, 0.5,1").unwrap(),
            ("reliance".to_owned(), vec![0.0, 0.5, 1.0])
        );
        for bad in [
            "reliance",
            "trustiness=0,1",
            "reliance=0.5",
            "reliance=0,x",
            "reliance=0,1.5",
            "noise=0,NaN",
            "speed_m_per_s=-1,1",
            "trust_cos=0.5,1.2",
        ] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.starts_with("study settings: --sweep:"), "{bad}: {e}");
        }
        let mut study = StudyConfig::default();
        set(&mut study, "reliance", 0.25);
        set(&mut study, "one_axis_share", 1.0);
        let m = &study.model;
        assert_eq!((m.reliance.clone(), m.one_axis_share), (0.25..=0.25, 1.0));
        set(&mut study, "trust_cos", 0.6);
        set(&mut study, "trust_loss", 0.1);
        set(&mut study, "told_after_s", 1.5);
        let m = &study.model;
        assert_eq!((m.trust_cos, m.trust_loss), (0.6, 0.1));
        assert_eq!(study.session.told_after.as_secs_f64(), 1.5);
        let p = &crate::population::population(1, 1, m)[0].operator;
        assert_eq!((p.trust_cos, p.trust_loss), (0.6, 0.1));
    }
}
