//! The history the transition model is conditioned on: completed and rejected goals and
//! "none aligned" episodes, newest last, bounded in length.

use std::collections::VecDeque;
use std::time::Duration;

use crate::goal::Goal;

/// One thing that happened to the goal set.
#[derive(Debug, Clone, PartialEq)]
pub enum HistoryEvent {
    /// The goal was achieved.
    Completed {
        /// Which goal.
        goal: Goal,
        /// When.
        t: Duration,
    },
    /// The human turned the goal down (overrode its assistance, or its weight collapsed).
    Rejected {
        /// Which goal.
        goal: Goal,
        /// When.
        t: Duration,
    },
    /// No goal in the set explained the human's input for `duration` (the paper's feedback to
    /// the transition model).
    NoneAligned {
        /// When the episode began.
        t: Duration,
        /// How long it lasted.
        duration: Duration,
    },
}

impl HistoryEvent {
    /// When the event happened (began).
    pub fn t(&self) -> Duration {
        match self {
            Self::Completed { t, .. } | Self::Rejected { t, .. } | Self::NoneAligned { t, .. } => {
                *t
            }
        }
    }
}

/// A bounded log of [`HistoryEvent`]s; the oldest is forgotten when it is full.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    events: VecDeque<HistoryEvent>,
    capacity: usize,
}

impl Default for History {
    /// Room for the last 64 events.
    fn default() -> Self {
        Self::with_capacity(64)
    }
}

impl History {
    /// An empty history keeping at most `capacity` events (at least one).
    pub fn with_capacity(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            events: VecDeque::with_capacity(capacity),
            capacity,
        }
    }

    /// Appends an event, forgetting the oldest if full.
    pub fn push(&mut self, event: HistoryEvent) {
        if self.events.len() == self.capacity {
            self.events.pop_front();
        }
        self.events.push_back(event);
    }

    /// Events, oldest first.
    pub fn events(&self) -> impl DoubleEndedIterator<Item = &HistoryEvent> {
        self.events.iter()
    }

    /// Goals completed, oldest first.
    pub fn completed(&self) -> impl Iterator<Item = &Goal> {
        self.events.iter().filter_map(|e| match e {
            HistoryEvent::Completed { goal, .. } => Some(goal),
            _ => None,
        })
    }

    /// True when `goal` was rejected at or after `since`.
    pub fn rejected_since(&self, goal: &Goal, since: Duration) -> bool {
        self.events
            .iter()
            .any(|e| matches!(e, HistoryEvent::Rejected { goal: g, t } if g == goal && *t >= since))
    }

    /// Number of events held.
    pub fn len(&self) -> usize {
        self.events.len()
    }

    /// True when nothing happened yet.
    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_newest_events_within_capacity() {
        let mut h = History::with_capacity(2);
        let s = Duration::from_secs;
        h.push(HistoryEvent::Completed {
            goal: Goal::new("open", "oven"),
            t: s(1),
        });
        h.push(HistoryEvent::Rejected {
            goal: Goal::new("wipe", "plate"),
            t: s(2),
        });
        h.push(HistoryEvent::NoneAligned {
            t: s(3),
            duration: s(1),
        });
        assert_eq!(h.len(), 2);
        assert_eq!(h.completed().count(), 0, "the oldest was forgotten");
        assert!(h.rejected_since(&Goal::new("wipe", "plate"), s(2)));
        assert!(!h.rejected_since(&Goal::new("wipe", "plate"), s(3)));
        assert_eq!(h.events().last().map(HistoryEvent::t), Some(s(3)));
    }
}
