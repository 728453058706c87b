//! Transition machinery, independent of any backend: proposals, canonicalisation, semantic bins,
//! the sequential Good–Turing stop, the prior, and merging a new goal set into the belief.
//!
//! A backend (LLM or built-in) produces batches of stochastic proposals in parallel; they are
//! processed here one at a time (paper §5.1). Each is parsed, canonicalised (so "grab(Sponge)" and
//! "pick(sponge)" share a bin) and counted. After each, coverage `C = 1 − f1/n` is checked (f1:
//! bins seen exactly once, n: proposals counted); at `C ≥ 0.95` the rest is ignored, bins seen
//! once are dropped, and the survivors become particles with prior weight count / total.

use std::collections::HashMap;

use crate::belief::Belief;
use crate::error::{Error, Result};
use crate::goal::{Action, Goal, ObjectId};

/// One sampled proposal: the text as the backend wrote it, and what parsing made of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Proposal {
    /// The raw text, e.g. `"Open(Oven)"`.
    pub raw: String,
    /// The parsed goal, or why it could not be parsed.
    pub parsed: Result<Goal>,
}

impl Proposal {
    /// Parses raw text into a proposal.
    pub fn parse(raw: impl Into<String>) -> Self {
        let raw = raw.into();
        let parsed = raw.parse();
        Self { raw, parsed }
    }
}

/// Maps a goal in any wording to its canonical goal, or refuses it (unknown verb, object not in
/// the scene). The built-in table and the LLM "same goal?" filter are backends of this hook.
pub trait Canonicaliser {
    /// The canonical form of `goal`.
    ///
    /// # Errors
    /// [`Error::Rejected`] saying why the goal cannot stand.
    fn canonicalise(&self, goal: &Goal) -> Result<Goal>;
}

/// Accepts every parsed goal as it is: bins then merge only identical text (up to case and
/// spacing).
#[derive(Debug, Clone, Copy, Default)]
pub struct IdentityCanonicaliser;

impl Canonicaliser for IdentityCanonicaliser {
    fn canonicalise(&self, goal: &Goal) -> Result<Goal> {
        Ok(goal.clone())
    }
}

/// An in-memory canonicaliser from two tables: verb wordings → canonical verb, object names or
/// aliases → object id. Anything not in a table is rejected. Used as the seam's fake, and handy
/// for small fixed vocabularies.
#[derive(Debug, Clone, Default)]
pub struct MapCanonicaliser {
    verbs: HashMap<String, Action>,
    objects: HashMap<String, ObjectId>,
}

impl MapCanonicaliser {
    /// An empty table (it rejects everything).
    pub fn new() -> Self {
        Self::default()
    }

    /// Maps `wording` (and the canonical verb itself) to `canonical`.
    #[must_use]
    pub fn verb(mut self, wording: &str, canonical: &str) -> Self {
        let canonical = Action::new(canonical);
        self.verbs
            .insert(canonical.as_str().to_owned(), canonical.clone());
        self.verbs
            .insert(Action::new(wording).as_str().to_owned(), canonical);
        self
    }

    /// Maps `alias` (and the id itself) to the object `id`.
    #[must_use]
    pub fn object(mut self, alias: &str, id: &str) -> Self {
        let id = ObjectId::new(id);
        self.objects.insert(id.as_str().to_owned(), id.clone());
        self.objects
            .insert(ObjectId::new(alias).as_str().to_owned(), id);
        self
    }
}

impl Canonicaliser for MapCanonicaliser {
    fn canonicalise(&self, goal: &Goal) -> Result<Goal> {
        let reject = |reason: String| Error::Rejected {
            goal: goal.to_string(),
            reason,
        };
        let action = self
            .verbs
            .get(goal.action.as_str())
            .ok_or_else(|| reject(format!("unknown verb {:?}", goal.action.as_str())))?;
        let object = |id: &ObjectId| {
            self.objects
                .get(id.as_str())
                .cloned()
                .ok_or_else(|| reject(format!("no object {:?} in the scene", id.as_str())))
        };
        Ok(Goal {
            action: action.clone(),
            object: object(&goal.object)?,
            target: goal.target.as_ref().map(object).transpose()?,
        })
    }
}

/// When to stop processing proposals.
///
/// Read from a table tagged by `rule`; keys left out keep their defaults: `rule` the paper's
/// `good_turing` at 0.95 after 10 samples; `fixed` 20 samples (one default batch).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum Stopping {
    /// The paper's: stop at Good–Turing coverage `1 − f1/n ≥ target`, once at least
    /// `min_samples` proposals were counted.
    GoodTuring {
        /// Coverage to reach. Paper: 0.95.
        target: f64,
        /// Proposals counted before the rule may stop. Not in the paper (0 there): with two equal
        /// first proposals the literal rule stops at once with one goal, so we wait for 10.
        min_samples: usize,
    },
    /// Ablation `ours-fixed-n`: count exactly this many proposals, no coverage test.
    Fixed {
        /// Proposals to count.
        samples: usize,
    },
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct StoppingKeys {
    rule: Option<String>,
    target: Option<f64>,
    min_samples: Option<usize>,
    samples: Option<usize>,
}

impl<'de> serde::Deserialize<'de> for Stopping {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let k = StoppingKeys::deserialize(d)?;
        let rule = k.rule.as_deref().unwrap_or("good_turing");
        crate::tagged::check_keys(
            "coverage.stopping",
            "rule",
            rule,
            &[
                ("good_turing", &["target", "min_samples"]),
                ("fixed", &["samples"]),
            ],
            &[
                ("target", k.target.is_some()),
                ("min_samples", k.min_samples.is_some()),
                ("samples", k.samples.is_some()),
            ],
        )
        .map_err(serde::de::Error::custom)?;
        Ok(if rule == "fixed" {
            Self::Fixed {
                samples: k.samples.unwrap_or(20),
            }
        } else {
            Self::GoodTuring {
                target: k.target.unwrap_or(0.95),
                min_samples: k.min_samples.unwrap_or(10),
            }
        })
    }
}

/// Parameters of a transition.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoverageConfig {
    /// The stopping rule. Default: Good–Turing at 0.95 after 10 samples.
    pub stopping: Stopping,
    /// Proposals per parallel batch (K). Default 20.
    pub samples_per_batch: usize,
    /// Proposals at most over all batches of one transition, counted or not. Default 100.
    pub max_samples: usize,
    /// Drop bins seen once when the transition ends. Paper: yes.
    pub drop_singletons: bool,
}

impl Default for CoverageConfig {
    fn default() -> Self {
        Self {
            stopping: Stopping::GoodTuring {
                target: 0.95,
                min_samples: 10,
            },
            samples_per_batch: 20,
            max_samples: 100,
            drop_singletons: true,
        }
    }
}

impl CoverageConfig {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field.
    pub fn validate(&self) -> Result<()> {
        if let Stopping::GoodTuring { target, .. } = self.stopping
            && !(target > 0.0 && target <= 1.0)
        {
            return Err(Error::Config {
                field: "coverage.stopping.target",
                value: target.to_string(),
                expected: "a coverage in (0, 1]",
            });
        }
        if self.samples_per_batch == 0 {
            return Err(Error::Config {
                field: "coverage.samples_per_batch",
                value: "0".to_owned(),
                expected: "at least 1",
            });
        }
        if self.max_samples < self.samples_per_batch {
            return Err(Error::Config {
                field: "coverage.max_samples",
                value: self.max_samples.to_string(),
                expected: "at least samples_per_batch",
            });
        }
        Ok(())
    }
}

/// A semantic bin: one canonical goal and how often it was proposed.
#[derive(Debug, Clone, PartialEq)]
pub struct Bin {
    /// The canonical goal.
    pub goal: Goal,
    /// Proposals that fell into it.
    pub count: usize,
}

/// Why a transition stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Coverage reached its target (or the fixed count was reached).
    Covered,
    /// The sample budget ran out first.
    Budget,
    /// Proposals ran out before either (the caller finished early).
    Exhausted,
}

/// A proposal that did not count, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Refusal {
    /// The raw text.
    pub raw: String,
    /// Parse error or canonicaliser rejection.
    pub error: Error,
}

/// The sequential binning and stopping of one transition.
#[derive(Debug, Clone)]
pub struct CoverageSampler {
    cfg: CoverageConfig,
    bins: Vec<Bin>,
    counted: usize,
    seen: usize,
    refusals: Vec<Refusal>,
    stopped: Option<StopReason>,
    last: Option<usize>,
}

/// The outcome of a transition.
#[derive(Debug, Clone, PartialEq)]
pub struct ProposedGoalSet {
    /// The new particles with their prior (empty when nothing was proposed twice).
    pub prior: Belief,
    /// Every bin, the dropped singletons included, in order of first proposal.
    pub bins: Vec<Bin>,
    /// Coverage when processing stopped.
    pub coverage: f64,
    /// Proposals that counted (n).
    pub counted: usize,
    /// Proposals refused (unparseable or rejected), with reasons.
    pub refusals: Vec<Refusal>,
    /// Why processing stopped.
    pub stop: StopReason,
}

impl CoverageSampler {
    /// A fresh transition.
    pub fn new(cfg: CoverageConfig) -> Self {
        Self {
            cfg,
            bins: Vec::new(),
            counted: 0,
            seen: 0,
            refusals: Vec::new(),
            stopped: None,
            last: None,
        }
    }

    /// Good–Turing coverage `1 − f1/n` of what was counted so far (0 before anything).
    pub fn coverage(&self) -> f64 {
        if self.counted == 0 {
            return 0.0;
        }
        let singletons = self.bins.iter().filter(|b| b.count == 1).count();
        1.0 - singletons as f64 / self.counted as f64
    }

    /// True once processing has stopped; later proposals are ignored.
    pub fn is_done(&self) -> bool {
        self.stopped.is_some()
    }

    /// Proposals seen so far, counted or refused; a backend asks for another batch while this is
    /// below `max_samples` and the sampler is not done.
    pub fn seen(&self) -> usize {
        self.seen
    }

    /// The refusals so far, in order.
    pub fn refusals(&self) -> &[Refusal] {
        &self.refusals
    }

    /// The canonical goal of the last proposal that counted.
    pub fn last_goal(&self) -> Option<&Goal> {
        self.last.and_then(|i| self.bins.get(i)).map(|b| &b.goal)
    }

    /// Processes one proposal; returns true when processing should stop.
    pub fn push(&mut self, proposal: &Proposal, canonicaliser: &dyn Canonicaliser) -> bool {
        if self.stopped.is_some() {
            return true;
        }
        self.seen += 1;
        match proposal
            .parsed
            .clone()
            .and_then(|g| canonicaliser.canonicalise(&g))
        {
            Ok(goal) => {
                self.counted += 1;
                let i = if let Some(i) = self.bins.iter().position(|b| b.goal == goal) {
                    self.bins[i].count += 1;
                    i
                } else {
                    self.bins.push(Bin { goal, count: 1 });
                    self.bins.len() - 1
                };
                self.last = Some(i);
            }
            Err(error) => self.refusals.push(Refusal {
                raw: proposal.raw.clone(),
                error,
            }),
        }
        let covered = match self.cfg.stopping {
            Stopping::GoodTuring {
                target,
                min_samples,
            } => self.counted >= min_samples.max(1) && self.coverage() >= target,
            Stopping::Fixed { samples } => self.counted >= samples,
        };
        if covered {
            self.stopped = Some(StopReason::Covered);
        } else if self.seen >= self.cfg.max_samples {
            self.stopped = Some(StopReason::Budget);
        }
        self.stopped.is_some()
    }

    /// Ends the transition: drops singletons (if configured) and weights each remaining bin by
    /// its count over the total count of the remaining bins.
    pub fn finish(self) -> ProposedGoalSet {
        let coverage = self.coverage();
        let keep = |b: &&Bin| !(self.cfg.drop_singletons && b.count < 2);
        let prior = Belief::from_weights(
            self.bins
                .iter()
                .filter(keep)
                .map(|b| (b.goal.clone(), b.count as f64)),
        )
        // Bins are distinct and counts positive, so this cannot fail; an empty set is the fallback.
        .unwrap_or_default();
        ProposedGoalSet {
            prior,
            bins: self.bins,
            coverage,
            counted: self.counted,
            refusals: self.refusals,
            stop: self.stopped.unwrap_or(StopReason::Exhausted),
        }
    }
}

/// How a new goal set enters the belief.
///
/// Read from a table tagged by `rule`; keys left out keep their defaults: `rule` is
/// `carry_over` with `posterior_share` 0.75 (ours, fitted: see [`MergePolicy::default`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum MergePolicy {
    /// The paper's: the new set with its prior replaces the belief.
    Replace,
    /// Goals that persist keep part of their posterior: `w = (1−s)·prior + s·posterior`, where
    /// `s` is `posterior_share` and new goals have posterior 0; then renormalised.
    CarryOver {
        /// Share of the old posterior, in [0, 1].
        posterior_share: f64,
    },
}

impl Default for MergePolicy {
    /// Carry three quarters of the old posterior over to the goals that persist (not the
    /// paper's `replace`). Fitted (issue 16) with `scripts/fit_belief.py` on the built-in scenes:
    /// the log score was flat over shares 0.25–0.75 (−1.97 to −1.99, against −2.01 for
    /// `replace`), and 0.75 gave the fewest MAP changes per goal (7.6 → 5.1 in distribution)
    /// and the best accuracy (0.48 → 0.51).
    fn default() -> Self {
        Self::CarryOver {
            posterior_share: 0.75,
        }
    }
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MergeKeys {
    rule: Option<String>,
    posterior_share: Option<f64>,
}

impl<'de> serde::Deserialize<'de> for MergePolicy {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let k = MergeKeys::deserialize(d)?;
        let rule = k.rule.as_deref().unwrap_or("carry_over");
        crate::tagged::check_keys(
            "merge",
            "rule",
            rule,
            &[("replace", &[]), ("carry_over", &["posterior_share"])],
            &[("posterior_share", k.posterior_share.is_some())],
        )
        .map_err(serde::de::Error::custom)?;
        Ok(if rule == "carry_over" {
            Self::CarryOver {
                posterior_share: k.posterior_share.unwrap_or(0.75),
            }
        } else {
            Self::Replace
        })
    }
}

impl MergePolicy {
    /// Checks the share.
    ///
    /// # Errors
    /// [`Error::Config`] when `posterior_share` is outside [0, 1].
    pub fn validate(&self) -> Result<()> {
        match *self {
            Self::CarryOver { posterior_share } if !(0.0..=1.0).contains(&posterior_share) => {
                Err(Error::Config {
                    field: "merge.posterior_share",
                    value: posterior_share.to_string(),
                    expected: "a number in [0, 1]",
                })
            }
            _ => Ok(()),
        }
    }

    /// The belief after `prior` arrives while `current` holds. An empty `prior` (nothing was
    /// proposed twice, or the backend talked nonsense) leaves `current` in place.
    pub fn merge(&self, current: &Belief, prior: &Belief) -> Belief {
        if prior.is_empty() {
            return current.clone();
        }
        match *self {
            Self::Replace => prior.clone(),
            Self::CarryOver { posterior_share } => {
                let mut merged = prior.clone();
                for (goal, w) in prior.goals().iter().zip(merged.weights_mut()) {
                    let old = current.position(goal).and_then(|i| current.weight(i));
                    *w = (1.0 - posterior_share) * *w + posterior_share * old.unwrap_or(0.0);
                }
                Belief::from_weights(merged.iter().map(|(g, w)| (g.clone(), w)))
                    .map_or_else(|_| prior.clone(), |b| b.with_outside(prior.outside()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(texts: &[&str], cfg: CoverageConfig, canon: &dyn Canonicaliser) -> ProposedGoalSet {
        let mut sampler = CoverageSampler::new(cfg);
        for t in texts {
            if sampler.push(&Proposal::parse(*t), canon) {
                break;
            }
        }
        sampler.finish()
    }

    #[test]
    fn coverage_stops_on_a_hand_made_stream() {
        // n:   1  2  3  4  5  6  7  8  9  10 11 12 13 14 15 16 17 18 19 20
        // A A B A C B A B A D A B A B A B A B A B ...
        // After 10: bins A=5, B=3, C=1, D=1 → f1 = 2, C = 0.8. The singletons C and D stay
        // singletons, so C = 1 − 2/n reaches 0.95 at n = 40.
        let mut stream = vec!["open(oven)", "open(oven)", "wipe(plate)", "open(oven)"];
        stream.extend(["pick(sponge)", "wipe(plate)", "open(oven)", "wipe(plate)"]);
        stream.extend(["open(oven)", "pour(coffee, mug)"]);
        for _ in 0..40 {
            stream.extend(["open(oven)", "wipe(plate)"]);
        }
        let mut sampler = CoverageSampler::new(CoverageConfig::default());
        let canon = IdentityCanonicaliser;
        for (k, t) in stream.iter().enumerate() {
            let done = sampler.push(&Proposal::parse(*t), &canon);
            if k + 1 == 10 {
                assert!((sampler.coverage() - 0.8).abs() < 1e-12);
            }
            if done {
                assert_eq!(k + 1, 40, "stops exactly when 1 − 2/n ≥ 0.95");
                break;
            }
        }
        let set = sampler.finish();
        assert_eq!(set.stop, StopReason::Covered);
        assert_eq!(set.counted, 40);
        assert!((set.coverage - 0.95).abs() < 1e-12);
        // Singletons dropped; prior = counts over accepted bins: open 20 of 38, wipe 18 of 38.
        let names: Vec<String> = set.prior.goals().iter().map(ToString::to_string).collect();
        assert_eq!(names, ["open(oven)", "wipe(plate)"]);
        assert!((set.prior.weights()[0] - 20.0 / 38.0).abs() < 1e-12);
        assert!((set.prior.weights()[1] - 18.0 / 38.0).abs() < 1e-12);
        assert_eq!(set.bins.len(), 4);
    }

    #[test]
    fn min_samples_holds_back_the_literal_rules_early_stop() {
        let literal = CoverageConfig {
            stopping: Stopping::GoodTuring {
                target: 0.95,
                min_samples: 0,
            },
            ..CoverageConfig::default()
        };
        let stream = ["open(oven)"; 30];
        assert_eq!(run(&stream, literal, &IdentityCanonicaliser).counted, 2);
        assert_eq!(
            run(&stream, CoverageConfig::default(), &IdentityCanonicaliser).counted,
            10
        );
        let fixed = CoverageConfig {
            stopping: Stopping::Fixed { samples: 25 },
            ..CoverageConfig::default()
        };
        assert_eq!(run(&stream, fixed, &IdentityCanonicaliser).counted, 25);
    }

    #[test]
    fn canonicalisation_bins_wordings_together_and_refusals_do_not_count() {
        let canon = MapCanonicaliser::new()
            .verb("grab", "pick")
            .verb("take", "pick")
            .object("Sponge", "sponge_1");
        let texts = [
            "grab(Sponge)",
            "pick(sponge_1)",
            "TAKE( sponge )",
            "fly(sponge)",
            "oops",
        ];
        let set = run(&texts, CoverageConfig::default(), &canon);
        assert_eq!(set.counted, 3);
        assert_eq!(
            set.bins,
            vec![Bin {
                goal: Goal::new("pick", "sponge_1"),
                count: 3
            }]
        );
        assert_eq!(set.refusals.len(), 2);
        assert!(
            set.refusals[0]
                .error
                .to_string()
                .contains("unknown verb \"fly\"")
        );
        assert!(matches!(set.refusals[1].error, Error::GoalSyntax { .. }));
        assert_eq!(set.stop, StopReason::Exhausted);
    }

    #[test]
    fn the_budget_ends_a_transition_that_never_converges() {
        let cfg = CoverageConfig {
            max_samples: 20,
            ..CoverageConfig::default()
        };
        let texts: Vec<String> = (0..50).map(|k| format!("pick(obj{k})")).collect();
        let refs: Vec<&str> = texts.iter().map(String::as_str).collect();
        let set = run(&refs, cfg, &IdentityCanonicaliser);
        assert_eq!(set.stop, StopReason::Budget);
        assert_eq!(set.counted, 20);
        assert!(set.prior.is_empty(), "all singletons are dropped");
        // An empty proposal leaves the current belief in place.
        let current = Belief::uniform([Goal::new("open", "oven")]).unwrap();
        assert_eq!(MergePolicy::Replace.merge(&current, &set.prior), current);
    }

    #[test]
    fn carry_over_keeps_part_of_the_posterior_of_goals_that_persist() {
        let current = Belief::from_weights([
            (Goal::new("open", "oven"), 0.9),
            (Goal::new("wipe", "plate"), 0.1),
        ])
        .unwrap();
        let prior = Belief::from_weights([
            (Goal::new("open", "oven"), 0.5),
            (Goal::new("pick", "sponge"), 0.5),
        ])
        .unwrap();
        let merged = MergePolicy::CarryOver {
            posterior_share: 0.5,
        }
        .merge(&current, &prior);
        // oven: 0.5·0.5 + 0.5·0.9 = 0.70; sponge: 0.5·0.5 + 0 = 0.25; sum 0.95.
        let w = merged.weights();
        assert!((w[0] - 0.70 / 0.95).abs() < 1e-12 && (w[1] - 0.25 / 0.95).abs() < 1e-12);
        assert_eq!(MergePolicy::Replace.merge(&current, &prior), prior);
    }
}
