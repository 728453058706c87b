//! The gripper's `control_msgs/action/GripperCommand` action, from the client's side: a goal
//! out for each change of the commanded state, and for each accepted goal a request for its
//! result, which the server answers when the fingers have stopped. Only the newest goal's
//! answers count; an older goal's are taken in and dropped.

use std::time::Duration;

use goalfilter_core::Gripper;

use crate::error::Result;
use crate::msgs::{GetResultRequest, GetResultResponse, GoalId, SendGoalRequest, SendGoalResponse};
use crate::node::{Node, ServiceClient};
use crate::topics::Topics;
use crate::unix_ns;

/// What the newest goal's answers said.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Heard {
    /// The server refused it.
    Refused,
    /// It is over: how, and where the fingers stopped.
    Ended(GetResultResponse),
}

/// The newest goal.
#[derive(Debug, Clone, Copy)]
struct Newest {
    /// The number of its `send_goal` call.
    sent: u64,
    goal_id: GoalId,
    /// The number of its `get_result` call, once it was accepted.
    result: Option<u64>,
}

/// The action's two services, as a client.
pub(crate) struct GripperLink {
    send: ServiceClient<SendGoalResponse>,
    results: ServiceClient<GetResultResponse>,
    goals: u8,
    newest: Option<Newest>,
    /// How long a goal may wait to be accepted, and its result to arrive.
    timeouts: (Duration, Duration),
}

impl GripperLink {
    /// Clients of `topics`' gripper action on `node`.
    pub(crate) fn new(
        node: &mut Node,
        topics: &Topics,
        timeouts: (Duration, Duration),
    ) -> Result<Self> {
        Ok(Self {
            send: node.service_client(
                &topics.send_goal_service(),
                "control_msgs/action/GripperCommand_SendGoal",
            )?,
            results: node.service_client(
                &topics.get_result_service(),
                "control_msgs/action/GripperCommand_GetResult",
            )?,
            goals: 0,
            newest: None,
            timeouts,
        })
    }

    /// Sends the goal that puts the gripper in `state`.
    pub(crate) fn send(&mut self, state: Gripper, topics: &Topics) -> Result<()> {
        self.goals = self.goals.wrapping_add(1);
        let mut goal_id = [0u8; 16];
        goal_id[..8].copy_from_slice(&unix_ns().to_le_bytes());
        goal_id[8] = self.goals;
        let request = SendGoalRequest {
            goal_id,
            command: topics.gripper_command(state),
        };
        let sent = self.send.call(&request, unix_ns(), self.timeouts.0)?;
        self.newest = Some(Newest {
            sent,
            goal_id,
            result: None,
        });
        Ok(())
    }

    /// The next thing the newest goal's answers say, asking for its result once it is
    /// accepted; `None` when nothing more has arrived.
    ///
    /// # Errors
    /// When the request for the result cannot be sent.
    pub(crate) fn heard(&mut self) -> Result<Option<Heard>> {
        while let Some((call, answer)) = self.send.answer() {
            let Some(newest) = self.newest.as_mut().filter(|n| n.sent == call) else {
                continue;
            };
            if !answer.accepted {
                self.newest = None;
                return Ok(Some(Heard::Refused));
            }
            let request = GetResultRequest {
                goal_id: newest.goal_id,
            };
            newest.result = Some(self.results.call(&request, unix_ns(), self.timeouts.1)?);
        }
        while let Some((call, answer)) = self.results.answer() {
            if self.newest.is_some_and(|n| n.result == Some(call)) {
                self.newest = None;
                return Ok(Some(Heard::Ended(answer)));
            }
        }
        Ok(None)
    }

    /// Goals that failed (no server, no answer in time), and the first reason.
    pub(crate) fn goal_failures(&self) -> (u64, Option<String>) {
        self.send.failures()
    }

    /// Results that did not arrive, and the first reason.
    pub(crate) fn result_failures(&self) -> (u64, Option<String>) {
        self.results.failures()
    }
}
