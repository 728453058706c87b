//! Running a study (or one shard of it): chains in parallel over the cores, rows in the
//! canonical order whatever order they finished in.

use rayon::prelude::*;

use crate::error::Result;
use crate::population::population;
use crate::study::{Shard, StudyConfig, StudyScene, chains};
use crate::trial::{BeliefSample, TrialRow, row_key, run_chain, traced};

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRun {
    /// Every trial, in the order of [`row_key`].
    pub rows: Vec<TrialRow>,
    /// The belief trace of the trial [`traced`] names, when it was in this shard.
    pub belief: Vec<BeliefSample>,
}

/// Trials a shard of the study has (for a progress bar).
pub fn trial_count(cfg: &StudyConfig, scenes: &[StudyScene], shard: Shard) -> usize {
    chains(cfg, scenes)
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.takes(*i))
        .map(|(_, c)| {
            let s = &scenes[c.scene];
            s.scenario.tasks.len() * s.repetitions
        })
        .sum()
}

/// Runs `shard` of the study on the current rayon pool; `progress` is told how many trials each
/// finished chain had.
///
/// # Errors
/// The first failing trial's [`crate::EvalError`].
pub fn run_study(
    cfg: &StudyConfig,
    scenes: &[StudyScene],
    shard: Shard,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<StudyRun> {
    cfg.validate()?;
    let people = population(cfg.participants, cfg.seed, &cfg.model);
    let mine: Vec<_> = chains(cfg, scenes)
        .into_iter()
        .enumerate()
        .filter(|(i, _)| shard.takes(*i))
        .map(|(_, c)| c)
        .collect();
    let (p0, c0, s0, ..) = traced(&cfg.conditions);
    let done: Vec<Result<(Vec<TrialRow>, Vec<BeliefSample>)>> = mine
        .par_iter()
        .map(|&chain| {
            let mut belief = Vec::new();
            let tracing = (chain.participant, chain.condition, chain.scene) == (p0, c0, s0);
            let rows = run_chain(
                cfg,
                scenes,
                &people[chain.participant],
                chain,
                tracing.then_some(&mut belief),
            )?;
            progress(rows.len());
            Ok((rows, belief))
        })
        .collect();
    let mut rows = Vec::new();
    let mut belief = Vec::new();
    for chain in done {
        let (r, b) = chain?;
        rows.extend(r);
        belief.extend(b);
    }
    rows.sort_by_key(row_key);
    Ok(StudyRun { rows, belief })
}
