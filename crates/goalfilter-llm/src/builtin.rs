//! The built-in proposer: a commonsense table of what people do with household objects, sampled
//! like an LLM would be — a categorical over plausible goals with a tail of odd ones, drawn with a
//! seed — so the Good–Turing stop has real work to do. No server, no network, deterministic.
//!
//! The table reads only affordance flags, kinds, joint states, relations and what is held, never
//! labels, so unfamiliar objects get sensible goals too; and it never sees a scenario.

use std::time::Duration;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use goalfilter_core::facts::{ObjectFacts, ObjectKind, Relation, SceneFacts};
use goalfilter_core::{Goal, GoalProposer, ObjectId, ProposalContext, Result};

use crate::canon::{VERB_SYNONYMS, normalise};

/// Weights and habits of the built-in proposer. Ours: chosen so that on the built-in scenes the
/// sensible next goals carry most of the mass and a transition settles in 20–60 samples.
#[derive(Debug, Clone, PartialEq)]
pub struct BuiltinConfig {
    /// Weight of each odd goal in the tail (a plausible goal weighs about 1).
    pub tail_weight: f64,
    /// Chance that a sample is worded with a synonym and the object's label, as LLMs do.
    pub rewording: f64,
    /// Factor on goals already completed.
    pub completed_factor: f64,
    /// Goals rejected this recently have their weight multiplied by `rejected_factor`.
    pub rejected_for: Duration,
    /// Factor on goals rejected within `rejected_for`. A rejection is the session's guess
    /// that the person went elsewhere, and it is often wrong (on the default study about
    /// three in ten were of the participant's own goal), so it weakens a goal rather than
    /// ruling it out. 0.3: on held-out simulated trials (seed 2) the mean of the in- and
    /// out-of-distribution goal accuracy was 0.653 with 0 (left out), 0.655 with 0.3 and
    /// 0.658 with 1 — within noise of each other — and 0.3 keeps a right rejection worth
    /// something.
    pub rejected_factor: f64,
    /// With "none aligned" feedback, weights are raised to this power (flattening) and the tail
    /// is multiplied by `1 / broaden` — the proposal broadens.
    pub broaden: f64,
}

impl Default for BuiltinConfig {
    fn default() -> Self {
        Self {
            tail_weight: 0.01,
            rewording: 0.2,
            completed_factor: 0.1,
            rejected_for: Duration::from_secs(30),
            rejected_factor: 0.3,
            broaden: 0.5,
        }
    }
}

/// The offline proposer.
#[derive(Debug, Clone, Default)]
pub struct BuiltinProposer {
    /// Its parameters.
    pub config: BuiltinConfig,
}

impl BuiltinProposer {
    /// The categorical the samples are drawn from, before rewording: goals with weights.
    pub fn distribution(&self, context: &ProposalContext<'_>) -> Vec<(Goal, f64)> {
        let facts = context.facts;
        let mut table: Vec<(Goal, f64)> = Vec::new();
        let mut add = |goal: Goal, w: f64| {
            if let Some(entry) = table.iter_mut().find(|(g, _)| *g == goal) {
                entry.1 += w;
            } else {
                table.push((goal, w));
            }
        };
        let held = facts.held.as_ref().and_then(|id| facts.object(id));
        for o in &facts.objects {
            plausible_goals(facts, o, held, &mut add);
        }
        let cfg = &self.config;
        let mut tail_weight = cfg.tail_weight;
        if context.none_aligned {
            for (_, w) in &mut table {
                *w = w.powf(cfg.broaden);
            }
            tail_weight /= cfg.broaden;
        }
        // The odd ones: every one-object verb on every object, at a small weight.
        for o in &facts.objects {
            for verb in ["pick", "open", "close", "push", "press", "wipe"] {
                let goal = goal(verb, &o.id, None);
                if !table.iter().any(|(g, _)| *g == goal) {
                    table.push((goal, tail_weight));
                }
            }
        }
        for (goal, w) in &mut table {
            if context.history.completed().any(|g| g == goal) {
                *w *= cfg.completed_factor;
            }
            let since = context.now.saturating_sub(cfg.rejected_for);
            if context.history.rejected_since(goal, since) {
                *w *= cfg.rejected_factor;
            }
        }
        table.retain(|(_, w)| *w > 0.0);
        table
    }
}

fn goal(verb: &str, object: &ObjectId, target: Option<&ObjectId>) -> Goal {
    Goal {
        action: goalfilter_core::Action::new(verb),
        object: object.clone(),
        target: target.cloned(),
    }
}

fn is_open(o: &ObjectFacts) -> bool {
    o.joint.is_none_or(|(_, f)| f >= 0.5)
}

/// The commonsense table for one object.
fn plausible_goals(
    facts: &SceneFacts,
    o: &ObjectFacts,
    held: Option<&ObjectFacts>,
    add: &mut impl FnMut(Goal, f64),
) {
    let a = o.affordances;
    let holding_this = held.is_some_and(|h| h.id == o.id);
    if holding_this && a.graspable {
        for t in facts.objects.iter().filter(|t| t.id != o.id) {
            let ta = t.affordances;
            if ta.container && is_open(t) {
                if a.pourable {
                    add(goal("pour", &o.id, Some(&t.id)), 2.0);
                }
                add(
                    goal("place", &o.id, Some(&t.id)),
                    if a.pourable { 0.5 } else { 2.0 },
                );
            }
            if ta.surface {
                let w = if t.kind == ObjectKind::Fixture {
                    0.6
                } else {
                    1.0
                };
                add(goal("place", &o.id, Some(&t.id)), w);
                if a.wiper {
                    add(
                        goal("wipe", &o.id, Some(&t.id)),
                        if t.kind == ObjectKind::Fixture {
                            0.5
                        } else {
                            2.0
                        },
                    );
                }
                if a.surface && ta.graspable {
                    add(goal("stack", &o.id, Some(&t.id)), 1.5);
                }
            }
        }
        return;
    }
    let busy = if held.is_some() { 0.05 } else { 1.0 };
    if a.graspable {
        let enclosed = match &o.relation {
            Some(Relation::In(c)) => facts.object(c).is_some_and(|c| !is_open(c)),
            _ => false,
        };
        add(
            goal("pick", &o.id, None),
            busy * if enclosed { 0.2 } else { 1.0 },
        );
        if a.wiper {
            for s in facts
                .objects
                .iter()
                .filter(|s| s.affordances.surface && s.kind == ObjectKind::Rigid)
            {
                add(goal("wipe", &s.id, None), busy * 0.4);
            }
        }
    }
    if let Some((_, fraction)) = o.joint {
        // With the hands full, working a door or drawer is less likely (but not ruled out).
        let hands = if held.is_some() { 0.3 } else { 1.0 };
        if fraction <= 0.05 {
            add(goal("open", &o.id, None), 1.5 * hands);
        } else if fraction >= 0.7 {
            add(goal("close", &o.id, None), 1.2 * hands);
            if a.container {
                for x in facts.objects.iter().filter(|x| x.affordances.graspable) {
                    let already_in = x.relation == Some(Relation::In(o.id.clone()));
                    if !already_in {
                        add(goal("place", &x.id, Some(&o.id)), 0.6 * busy);
                    }
                }
            }
        } else {
            add(goal("open", &o.id, None), 0.8 * hands);
            add(goal("close", &o.id, None), 0.8 * hands);
        }
    }
    if a.button {
        add(goal("press", &o.id, None), 1.0);
    }
    if o.kind == ObjectKind::Rigid && !a.graspable {
        add(goal("push", &o.id, None), 0.5);
    }
}

/// Writes a goal the way a person or an LLM might: sometimes with a synonym and the label.
fn reword(goal: &Goal, facts: &SceneFacts, rng: &mut ChaCha8Rng) -> String {
    let verb = VERB_SYNONYMS
        .iter()
        .find(|(canonical, _)| *canonical == goal.action.as_str())
        .map_or(goal.action.as_str(), |(_, wordings)| {
            wordings[rng.random_range(0..wordings.len())]
        });
    let name = |id: &ObjectId| {
        facts
            .object(id)
            .map_or_else(|| id.as_str().to_owned(), |o| normalise(&o.label))
    };
    match &goal.target {
        Some(t) => format!("{verb}({}, {})", name(&goal.object), name(t)),
        None => format!("{verb}({})", name(&goal.object)),
    }
}

impl GoalProposer for BuiltinProposer {
    fn name(&self) -> &'static str {
        "builtin"
    }

    fn sample(
        &mut self,
        context: &ProposalContext<'_>,
        n: usize,
        batch: usize,
    ) -> Result<Vec<String>> {
        let table = self.distribution(context);
        let total: f64 = table.iter().map(|(_, w)| w).sum();
        if table.is_empty() || total <= 0.0 {
            return Ok(Vec::new());
        }
        let stream = context.seed ^ (batch as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut rng = ChaCha8Rng::seed_from_u64(stream);
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let mut pick = rng.random::<f64>() * total;
            let mut chosen = &table[table.len() - 1].0;
            for (goal, w) in &table {
                if pick < *w {
                    chosen = goal;
                    break;
                }
                pick -= w;
            }
            if rng.random::<f64>() < self.config.rewording {
                out.push(reword(chosen, context.facts, &mut rng));
            } else {
                out.push(chosen.to_string());
            }
        }
        Ok(out)
    }
}
