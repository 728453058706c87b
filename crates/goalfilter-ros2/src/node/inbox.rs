//! Where samples wait for the control loop: a bounded queue that drops its oldest when full,
//! as a keep-last history does, and counts what did not decode.

use std::collections::VecDeque;
use std::sync::{Mutex, MutexGuard, PoisonError};

use crate::error::Result;

/// Samples waiting for the control loop, the newest `capacity` kept, and what failed to decode.
#[derive(Debug)]
pub(crate) struct Inbox<T> {
    state: Mutex<InboxState<T>>,
    capacity: usize,
}

#[derive(Debug)]
pub(crate) struct InboxState<T> {
    pub(crate) items: VecDeque<T>,
    pub(crate) dropped: u64,
    pub(crate) bad: u64,
    pub(crate) first_bad: Option<String>,
}

impl<T> Inbox<T> {
    pub(crate) fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            state: Mutex::new(InboxState {
                items: VecDeque::with_capacity(capacity),
                dropped: 0,
                bad: 0,
                first_bad: None,
            }),
            capacity,
        }
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, InboxState<T>> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    pub(crate) fn push(&self, item: Result<T>) {
        let mut s = self.lock();
        match item {
            Ok(item) => {
                if s.items.len() == self.capacity {
                    s.items.pop_front();
                    s.dropped += 1;
                }
                s.items.push_back(item);
            }
            Err(e) => {
                s.bad += 1;
                if s.first_bad.is_none() {
                    s.first_bad = Some(e.to_string());
                }
            }
        }
    }

    pub(crate) fn take(&self) -> Option<T> {
        self.lock().items.pop_front()
    }

    pub(crate) fn troubles(&self) -> Troubles {
        let s = self.lock();
        Troubles {
            dropped: s.dropped,
            undecodable: s.bad,
            first_undecodable: s.first_bad.clone(),
        }
    }
}

/// What a subscription has seen go wrong.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Troubles {
    /// Samples dropped because the inbox was full.
    pub dropped: u64,
    /// Samples that did not decode.
    pub undecodable: u64,
    /// The first of those, with its reason.
    pub first_undecodable: Option<String>,
}
