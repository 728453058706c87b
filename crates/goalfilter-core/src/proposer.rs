//! The transition model's seam: a [`GoalProposer`] draws stochastic proposals from a context, and
//! [`run_transition`] turns batches of them into a goal set through the bins and the Good–Turing
//! stop of [`crate::transition`].
//!
//! The seam is synchronous on purpose: a backend blocks while it samples, and the caller decides
//! where that happens (a worker off the control thread in real time; inline, with a simulated
//! latency, in virtual time). Randomness enters as a seed in the context.

use std::collections::VecDeque;
use std::time::Duration;

use crate::belief::Belief;
use crate::error::{Error, Result};
use crate::facts::SceneFacts;
use crate::history::History;
use crate::transition::{
    Canonicaliser, CoverageConfig, CoverageSampler, Proposal, ProposedGoalSet,
};

/// What a transition is conditioned on.
#[derive(Debug, Clone, Copy)]
pub struct ProposalContext<'a> {
    /// The templated state description (paper §3).
    pub description: &'a str,
    /// The structured facts beside it.
    pub facts: &'a SceneFacts,
    /// Completed and rejected goals and "none aligned" episodes.
    pub history: &'a History,
    /// The current goal set and its weights.
    pub current: &'a Belief,
    /// True when, since the last transition, no goal explained the human's input.
    pub none_aligned: bool,
    /// The session's time now, to judge how recent history events are.
    pub now: Duration,
    /// Seed for this transition's randomness.
    pub seed: u64,
}

/// A backend that proposes goals.
pub trait GoalProposer {
    /// A short name for reports, e.g. "builtin" or "llm".
    fn name(&self) -> &'static str;

    /// Draws `n` independent stochastic proposals as raw text, one goal each (more or fewer may
    /// come back; each becomes one [`Proposal`]). `batch` counts the batches of this transition
    /// from 0, so a backend can vary its randomness between them.
    ///
    /// # Errors
    /// [`Error::Backend`] when the backend failed (unreachable, timed out, refused).
    fn sample(
        &mut self,
        context: &ProposalContext<'_>,
        n: usize,
        batch: usize,
    ) -> Result<Vec<String>>;

    /// Calls to a language model made so far (0 for backends that make none).
    fn calls(&self) -> usize {
        0
    }
}

/// A proposer that replays scripted batches: the seam's in-memory fake.
#[derive(Debug, Clone, Default)]
pub struct ScriptedProposer {
    /// The batches still to hand out, each a result the next `sample` returns.
    pub batches: VecDeque<Result<Vec<String>>>,
}

impl ScriptedProposer {
    /// A proposer that hands out these batches in order, then fails.
    pub fn new(batches: impl IntoIterator<Item = Result<Vec<String>>>) -> Self {
        Self {
            batches: batches.into_iter().collect(),
        }
    }
}

impl GoalProposer for ScriptedProposer {
    fn name(&self) -> &'static str {
        "scripted"
    }

    fn sample(
        &mut self,
        _context: &ProposalContext<'_>,
        _n: usize,
        _batch: usize,
    ) -> Result<Vec<String>> {
        self.batches.pop_front().unwrap_or_else(|| {
            Err(Error::Backend {
                backend: "scripted",
                message: "no scripted batch left".to_owned(),
            })
        })
    }
}

/// What one transition did.
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionOutcome {
    /// The goal set and how it was reached (possibly from fewer batches than wanted).
    pub set: ProposedGoalSet,
    /// Every raw proposal in the order processed, with its fate.
    pub proposals: Vec<ProposalFate>,
    /// Batches requested from the backend.
    pub batches: usize,
    /// The backend's error, if a batch failed; processing stopped there.
    pub error: Option<Error>,
}

/// What became of one raw proposal.
#[derive(Debug, Clone, PartialEq)]
pub struct ProposalFate {
    /// The text as the backend wrote it.
    pub raw: String,
    /// Its canonical goal, when it counted.
    pub goal: Option<crate::goal::Goal>,
    /// Why it did not count, when it did not.
    pub refused: Option<String>,
    /// False when processing had already stopped (coverage reached) before it.
    pub processed: bool,
}

/// Requests batches of `cfg.samples_per_batch` proposals and processes them one by one until
/// coverage is reached, the sample budget is spent, or the backend fails.
pub fn run_transition(
    proposer: &mut dyn GoalProposer,
    context: &ProposalContext<'_>,
    cfg: &CoverageConfig,
    canonicaliser: &dyn Canonicaliser,
) -> TransitionOutcome {
    let mut sampler = CoverageSampler::new(cfg.clone());
    let mut proposals = Vec::new();
    let mut batches = 0;
    let mut error = None;
    while !sampler.is_done() && sampler.seen() < cfg.max_samples {
        let want = cfg.samples_per_batch.min(cfg.max_samples - sampler.seen());
        batches += 1;
        let texts = match proposer.sample(context, want, batches - 1) {
            Ok(texts) => texts,
            Err(e) => {
                error = Some(e);
                break;
            }
        };
        if texts.is_empty() {
            error = Some(Error::Backend {
                backend: "transition",
                message: format!("{} returned no proposals", proposer.name()),
            });
            break;
        }
        for raw in texts {
            let proposal = Proposal::parse(raw);
            let processed = !sampler.is_done();
            let refusals_before = sampler.refusals().len();
            sampler.push(&proposal, canonicaliser);
            let refused = sampler
                .refusals()
                .get(refusals_before)
                .map(|r| r.error.to_string());
            let goal = if processed && refused.is_none() {
                sampler.last_goal().cloned()
            } else {
                None
            };
            proposals.push(ProposalFate {
                raw: proposal.raw,
                goal,
                refused,
                processed,
            });
        }
    }
    TransitionOutcome {
        set: sampler.finish(),
        proposals,
        batches,
        error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transition::{IdentityCanonicaliser, StopReason};

    fn texts(items: &[&str]) -> Vec<String> {
        items.iter().map(|s| (*s).to_owned()).collect()
    }

    fn run(proposer: &mut ScriptedProposer, cfg: &CoverageConfig) -> TransitionOutcome {
        let (facts, history, belief) =
            (SceneFacts::default(), History::default(), Belief::default());
        let context = ProposalContext {
            description: "",
            facts: &facts,
            history: &history,
            current: &belief,
            none_aligned: false,
            now: Duration::ZERO,
            seed: 7,
        };
        run_transition(proposer, &context, cfg, &IdentityCanonicaliser)
    }

    #[test]
    fn batches_are_requested_until_coverage_and_the_rest_is_left_unprocessed() {
        let cfg = CoverageConfig {
            samples_per_batch: 4,
            ..CoverageConfig::default()
        };
        // 12 proposals in three batches: after the 10th (min samples), f1 = 0, so it stops there.
        let mut p = ScriptedProposer::new([
            Ok(texts(&[
                "open(oven)",
                "open(oven)",
                "wipe(plate)",
                "wipe(plate)",
            ])),
            Ok(texts(&[
                "open(oven)",
                "open(oven)",
                "wipe(plate)",
                "open(oven)",
            ])),
            Ok(texts(&[
                "open(oven)",
                "wipe(plate)",
                "fly(me)",
                "open(oven)",
            ])),
        ]);
        let out = run(&mut p, &cfg);
        assert_eq!(out.batches, 3);
        assert_eq!(out.set.stop, StopReason::Covered);
        assert_eq!(out.set.counted, 10);
        assert_eq!(out.proposals.len(), 12);
        assert!(
            out.proposals[..10]
                .iter()
                .all(|f| f.processed && f.goal.is_some())
        );
        assert!(
            out.proposals[10..]
                .iter()
                .all(|f| !f.processed && f.goal.is_none())
        );
        assert!(out.error.is_none());
    }

    #[test]
    fn a_failing_backend_stops_the_transition_and_reports_why() {
        let cfg = CoverageConfig {
            samples_per_batch: 2,
            ..CoverageConfig::default()
        };
        let mut p = ScriptedProposer::new([
            Ok(texts(&["open(oven)", "open oven"])),
            Err(Error::Backend {
                backend: "llm",
                message: "HTTP 500".to_owned(),
            }),
        ]);
        let out = run(&mut p, &cfg);
        assert_eq!(out.batches, 2);
        assert_eq!(
            out.error.map(|e| e.to_string()),
            Some("llm: HTTP 500".to_owned())
        );
        assert!(
            out.proposals[1]
                .refused
                .as_deref()
                .is_some_and(|r| r.contains("no opening parenthesis"))
        );
        assert!(out.set.prior.is_empty(), "a singleton is not a goal set");
        let mut empty = ScriptedProposer::new([Ok(texts(&[]))]);
        let out = run(&mut empty, &cfg);
        assert!(
            out.error
                .is_some_and(|e| e.to_string().contains("no proposals"))
        );
    }
}
