//! The demo's comparison: the same simulated operator's tasks done by several operators (seeds)
//! with the condition run and with assistance off, in virtual time, each in a fresh in-memory
//! starter library, so one live run is not left to speak for the method. (The evaluation issue
//! brings the full study; this is its smallest honest version.)

use std::time::Duration;

use anyhow::Result;
use goalfilter_core::Goal;
use goalfilter_session::{Condition, SessionConfig, Summary, virtual_session};
use goalfilter_sim::{OperatorConfig, Scene, SimulatedOperator};
use goalfilter_skills::{SkillLibrary, load_starter_skills};
use serde::Serialize;

/// Means over the operators, per condition.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Side {
    pub condition: &'static str,
    pub successes: usize,
    pub control_time_s: f64,
    pub total_time_s: f64,
}

/// The comparison.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Baseline {
    /// Seeds of the operators, first to last.
    pub seeds: (u64, u64),
    pub with: Side,
    pub without: Side,
    /// Control time saved by assistance, as a fraction of the time without (negative: more).
    pub control_time_saved: f64,
}

/// What one run needs.
pub(crate) struct Trial<'a> {
    pub scene: &'a Scene,
    pub goals: &'a [Goal],
    pub cfg: &'a SessionConfig,
    pub period: Duration,
    pub limit: Duration,
    pub latency: Duration,
}

fn run_one(t: &Trial<'_>, condition: Condition, seed: u64) -> Result<Summary> {
    let mut library = SkillLibrary::in_memory()?;
    if !t.scene.out_of_distribution {
        load_starter_skills(&mut library, 0)?;
    }
    let cfg = SessionConfig {
        seed,
        ..t.cfg.clone()
    };
    let mut session = virtual_session(t.scene.clone(), condition, cfg, library, t.latency)?;
    let mut operator = SimulatedOperator::new(
        t.goals.to_vec(),
        OperatorConfig {
            seed,
            ..OperatorConfig::default()
        },
    );
    Ok(goalfilter_session::run_virtual(
        &mut session,
        &mut operator,
        t.period,
        t.limit,
    )?)
}

#[allow(clippy::cast_precision_loss)] // a handful of operators
fn side(condition: Condition, runs: &[Summary]) -> Side {
    let n = runs.len().max(1) as f64;
    Side {
        condition: condition.name(),
        successes: runs.iter().filter(|s| s.success).count(),
        control_time_s: runs.iter().map(|s| s.control_time_s).sum::<f64>() / n,
        total_time_s: runs.iter().map(|s| s.total_time_s).sum::<f64>() / n,
    }
}

/// `operators` operators from `first_seed` on, with `condition` and with teleop.
///
/// # Errors
/// When a session cannot be made.
pub(crate) fn compare(
    trial: &Trial<'_>,
    condition: Condition,
    first_seed: u64,
    operators: u64,
) -> Result<Baseline> {
    let mut with = Vec::new();
    let mut without = Vec::new();
    for seed in first_seed..first_seed + operators {
        with.push(run_one(trial, condition, seed)?);
        without.push(run_one(trial, Condition::Teleop, seed)?);
    }
    let (with, without) = (side(condition, &with), side(Condition::Teleop, &without));
    let control_time_saved = if without.control_time_s > 0.0 {
        1.0 - with.control_time_s / without.control_time_s
    } else {
        0.0
    };
    Ok(Baseline {
        seeds: (first_seed, first_seed + operators.saturating_sub(1)),
        with,
        without,
        control_time_saved,
    })
}
