//! What the session watches each step: "none aligned", the human overriding a confident goal,
//! a confident goal's weight collapsing, the scene changing, and goals completing. Each goes
//! into the history the transition model sees, and most ask for a new goal set.

use std::fmt::Write as _;
use std::time::Duration;

use goalfilter_core::facts::SceneFacts;
use goalfilter_core::judge::Truth;
use goalfilter_core::{Alignment, Goal, HistoryEvent};

use super::{GoalMarks, Session};

/// Indices of goals that were confident (weight above `confident`) and whose weight has now
/// fallen below `collapse` while the human drives; marks them so each collapses once. A goal
/// that is no longer `possible` (done, or ruled out by the scene) lost its weight to that, not
/// to the human's going elsewhere: it does not collapse.
pub(super) fn collapsed(
    marks: &mut [GoalMarks],
    weights: &[f64],
    possible: &[bool],
    (confident, collapse): (f64, f64),
    active: bool,
) -> Vec<usize> {
    let mut out = Vec::new();
    for (i, (m, &w)) in marks.iter_mut().zip(weights).enumerate() {
        if !possible.get(i).copied().unwrap_or(true) {
            m.confident = false;
        } else if w > confident {
            m.confident = true;
        } else if m.confident && w < collapse && active {
            m.confident = false;
            out.push(i);
        }
    }
    out
}

/// A goal is complete when the simulator says its predicate holds, or — for a verb it cannot
/// judge — when its plan was followed to the end.
pub(super) fn complete(truth: &Truth, plan_finished: bool) -> bool {
    match truth {
        Truth::Holds => true,
        Truth::DoesNotHold => false,
        Truth::Unknown(_) => plan_finished,
    }
}

/// The scene's discrete state: what is held, what is on or in what, and which joints are more
/// open than closed. Continuous motion (a door swinging) changes it once, half-way; a cup
/// knocked off its plate changes it at once. (Measured with the simulated operator: a finer
/// signature — closed, part-way, open — starts a transition as each door starts to move,
/// whose fresh goal set then has no evidence yet, and costs about 5 % control time.)
pub(super) fn signature(facts: &SceneFacts) -> String {
    let mut s = String::with_capacity(32 * facts.objects.len());
    let _ = write!(s, "held {:?};", facts.held);
    for o in &facts.objects {
        let joint = o.joint.map(|(_, f)| if f < 0.5 { 'c' } else { 'o' });
        let _ = write!(s, "{} {:?} {joint:?};", o.id, o.relation);
    }
    s
}

impl<W: crate::workcell::Workcell> Session<W> {
    pub(super) fn watch_alignment(&mut self, now: Duration, alignment: Alignment, active: bool) {
        if alignment == Alignment::NoneAligned && active {
            let since = *self.none_aligned_since.get_or_insert(now);
            if now.saturating_sub(since) >= self.cfg.none_aligned_after
                && !self.none_aligned_reported
            {
                self.history.push(HistoryEvent::NoneAligned {
                    t: since,
                    duration: now.saturating_sub(since),
                });
                self.none_aligned_reported = true;
                self.trigger = true;
            }
        } else if alignment != Alignment::NoneAligned {
            self.none_aligned_since = None;
        }
    }

    /// Rejects the goal at index `i` of the set (once per set).
    fn reject(&mut self, i: usize, now: Duration) {
        let Some(goal) = self.controller.belief().goals().get(i).cloned() else {
            return;
        };
        if let Some(m) = self.marks.get_mut(i) {
            if m.rejected || m.done {
                return;
            }
            m.rejected = true;
        }
        self.history.push(HistoryEvent::Rejected {
            goal: goal.clone(),
            t: now,
        });
        self.corrected_in_episode.push(goal);
        self.stats.rejected += 1;
        self.trigger = true;
    }

    /// The human working against a confident MAP goal's assistance (cosine < 0) for
    /// `override_after` corrects that goal's plan: the episode, once its goal is done, is
    /// learnt from as a correction. It does not reject the goal. Measured on the default
    /// study (seed 1, `ours`): of 38 such overrides, 30 were of the participant's own goal,
    /// whose plan led elsewhere for a moment (around an object to push it, past a waypoint);
    /// the belief, which counts the same input, is left to judge the goal.
    pub(super) fn watch_override(
        &mut self,
        now: Duration,
        map: Option<&(Goal, f64)>,
        active: bool,
    ) {
        let against = map.and_then(|(goal, w)| {
            let i = self.controller.belief().position(goal)?.0;
            let cos = self.controller.cosine(goalfilter_core::ParticleIndex(i))?;
            (*w > self.cfg.confident_weight && active && cos < 0.0).then_some(goal)
        });
        let Some(goal) = against else {
            self.against_since = None;
            return;
        };
        let since = *self.against_since.get_or_insert(now);
        if now.saturating_sub(since) >= self.cfg.override_after
            && !self.corrected_in_episode.contains(goal)
        {
            self.corrected_in_episode.push(goal.clone());
            self.stats.corrections += 1;
            self.against_since = None;
        }
    }

    /// A goal that was confident and whose weight then fell below `collapse_weight` while the
    /// human kept driving was rejected: the human went elsewhere.
    pub(super) fn watch_collapse(&mut self, now: Duration, active: bool) {
        let limits = (self.cfg.confident_weight, self.cfg.collapse_weight);
        let weights = self.controller.belief().weights();
        let possible = self.controller.possible();
        for i in collapsed(&mut self.marks, weights, possible, limits, active) {
            self.reject(i, now);
        }
    }

    /// Every `scene_check_period`, compares the scene's discrete state with the one the
    /// transition model last saw and asks for a new goal set when it changed.
    pub(super) fn watch_scene(&mut self, now: Duration) {
        let due = self
            .scene_signature
            .1
            .is_none_or(|t| now.saturating_sub(t) >= self.cfg.scene_check_period);
        if !due {
            return;
        }
        let now_facts = self.scene_facts();
        let signature = signature(&now_facts);
        if signature != self.possible_signature {
            // Whatever the transitions saw: the goals possible follow the scene itself.
            if self.refresh_possible(&now_facts, signature.clone()) {
                self.replan(now);
            }
        }
        if self.scene_signature.1.is_some() && signature != self.scene_signature.0 && !self.trigger
        {
            self.trigger = true;
            self.stats.scene_changes += 1;
        }
        self.scene_signature = (signature, Some(now));
    }

    /// Goals of the set completed since the set was installed: the predicate turned true, or —
    /// for a verb the simulator cannot judge — the goal's plan was followed to its end.
    pub(super) fn completions(&mut self, now: Duration) -> Vec<Goal> {
        let mut completed = Vec::new();
        for (i, goal) in self.controller.belief().goals().iter().enumerate() {
            if self.marks.get(i).is_none_or(|m| m.done) {
                continue;
            }
            let finished = self
                .controller
                .tracker(goalfilter_core::ParticleIndex(i))
                .is_some_and(goalfilter_core::PlanTracker::is_finished);
            if complete(&self.judge.evaluate(&self.perceived, goal), finished) {
                completed.push(goal.clone());
            }
        }
        for goal in &completed {
            if let Some(i) = self.controller.belief().position(goal)
                && let Some(m) = self.marks.get_mut(i.0)
            {
                m.done = true;
            }
            self.history.push(HistoryEvent::Completed {
                goal: goal.clone(),
                t: now,
            });
            self.stats.completed.push((goal.clone(), now));
            self.learn_from_episode(goal, now);
            self.trigger = true;
        }
        for goal in &completed {
            self.anticipated_done(goal);
        }
        if !completed.is_empty() {
            let facts = self.scene_facts();
            let signature = signature(&facts);
            let _ = self.refresh_possible(&facts, signature);
            self.corrected_in_episode.clear();
            self.episode = None;
            self.replan(now);
        }
        completed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use goalfilter_core::ObjectId;
    use goalfilter_core::facts::{JointKind, ObjectFacts, ObjectKind, Relation};

    #[test]
    fn a_confident_goal_collapses_once_and_only_while_the_human_drives() {
        let mut marks = vec![GoalMarks::default(); 3];
        let limits = (0.8, 0.05);
        let all = [true; 3];
        // Nothing was confident yet: a low weight is no collapse.
        assert!(collapsed(&mut marks, &[0.02, 0.49, 0.49], &all, limits, true).is_empty());
        assert!(collapsed(&mut marks, &[0.9, 0.05, 0.05], &all, limits, true).is_empty());
        // Idle: the weight falls but the human is not driving elsewhere.
        assert!(collapsed(&mut marks, &[0.01, 0.98, 0.01], &all, limits, false).is_empty());
        assert_eq!(
            collapsed(&mut marks, &[0.01, 0.98, 0.01], &all, limits, true),
            vec![0]
        );
        assert!(collapsed(&mut marks, &[0.01, 0.98, 0.01], &all, limits, true).is_empty());
    }

    #[test]
    fn a_goal_that_became_impossible_does_not_collapse() {
        // A pick whose object is lifted (done) loses its weight to being done, not to the
        // human going elsewhere; once possible again it must be confident anew to collapse.
        let mut marks = vec![GoalMarks::default(); 2];
        let limits = (0.8, 0.05);
        assert!(collapsed(&mut marks, &[0.9, 0.1], &[true, true], limits, true).is_empty());
        let done = [false, true];
        assert!(collapsed(&mut marks, &[0.01, 0.99], &done, limits, true).is_empty());
        assert!(collapsed(&mut marks, &[0.01, 0.99], &[true, true], limits, true).is_empty());
    }

    #[test]
    fn an_unjudgeable_goal_is_complete_when_its_plan_is() {
        assert!(complete(&Truth::Holds, false));
        assert!(!complete(&Truth::DoesNotHold, true));
        assert!(!complete(&Truth::Unknown("juggle".to_owned()), false));
        assert!(complete(&Truth::Unknown("juggle".to_owned()), true));
    }

    #[test]
    fn the_signature_changes_with_what_is_held_where_things_are_and_doors_half_way() {
        let object = |id: &str, joint: Option<f64>, relation| ObjectFacts {
            id: ObjectId::new(id),
            label: id.to_owned(),
            aliases: vec![],
            kind: ObjectKind::Rigid,
            affordances: goalfilter_core::facts::Affordances::default(),
            joint: joint.map(|f| (JointKind::Revolute, f)),
            relation,
        };
        let scene = |door: f64, cup_on_plate: bool, held: Option<&str>| SceneFacts {
            objects: vec![
                object("oven", Some(door), None),
                object(
                    "cup",
                    None,
                    cup_on_plate.then(|| Relation::On(ObjectId::new("plate"))),
                ),
            ],
            held: held.map(ObjectId::new),
        };
        let base = signature(&scene(0.1, true, None));
        assert_eq!(base, signature(&scene(0.3, true, None)), "a door swinging");
        assert_ne!(base, signature(&scene(0.6, true, None)), "past half-way");
        assert_ne!(base, signature(&scene(0.1, false, None)), "the cup fell");
        assert_ne!(
            base,
            signature(&scene(0.1, true, Some("cup"))),
            "the cup is held"
        );
    }
}
