//! The person's true goal, where the session is told it (`oracle`, `oracle-plus`) and where
//! the measures judge the belief against it.

use std::time::Duration;

use super::{GoalSource, Session};

impl<W: crate::workcell::Workcell> Session<W> {
    /// The person names their goal (`None`: they have none now). With [`GoalSource::Told`] a
    /// new goal becomes the whole goal set once it has been named for
    /// [`SessionConfig::told_after`](super::SessionConfig::told_after); otherwise the session does not listen.
    pub fn tell(&mut self, goal: Option<&goalfilter_core::Goal>, now: Duration) {
        if self.cfg.goals != GoalSource::Told {
            return;
        }
        let Some(goal) = goal else { return };
        if self.controller.belief().goals() == std::slice::from_ref(goal) {
            return;
        }
        let since = match &self.told_since {
            Some((g, since)) if g == goal => *since,
            _ => {
                self.told_since = Some((goal.clone(), now));
                now
            }
        };
        if now.saturating_sub(since) < self.cfg.told_after {
            return;
        }
        if let Ok(prior) = goalfilter_core::Belief::uniform([goal.clone()]) {
            self.install(&prior, now);
        }
    }

    /// True when `map` counts as a right prediction of the person's `truth`: the same goal (in
    /// any wording the same states complete: `stack(x, t)` and `place(x, t)` onto a rigid `t`
    /// that is no container, [`SceneFacts::same_goal`](goalfilter_core::facts::SceneFacts::same_goal)),
    /// or under a [`GoalSource::Fixed`] set of objects, a goal heading for the same object.
    pub fn predicts(&self, truth: &goalfilter_core::Goal, map: &goalfilter_core::Goal) -> bool {
        match self.cfg.goals {
            GoalSource::Fixed(_) => map.object == *goalfilter_skills::anchor_of(truth),
            GoalSource::Proposed | GoalSource::Told => self.kinds.same_goal(truth, map),
        }
    }

    /// The weight the belief gives the person's `truth` (0 when no goal of the set is it, in any
    /// wording [`Session::predicts`] accepts; `None` without a goal set).
    pub fn weight_of(&self, truth: &goalfilter_core::Goal) -> Option<f64> {
        let belief = self.controller.belief();
        (!belief.is_empty()).then(|| {
            let exact = belief.position(truth).map(|i| i.0);
            exact
                .or_else(|| {
                    belief
                        .goals()
                        .iter()
                        .position(|g| self.kinds.same_goal(truth, g))
                })
                .and_then(|i| belief.weights().get(i).copied())
                .unwrap_or(0.0)
        })
    }
}
