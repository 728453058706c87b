//! `control_msgs/action/GripperCommand`: the goal a gripper controller takes (a width to move
//! to and the most effort to use) and its answers, as the action's services carry them.

use super::{Message, Time};
use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;

/// An action goal's id (`unique_identifier_msgs/msg/UUID`).
pub type GoalId = [u8; 16];

fn read_id(r: &mut CdrReader<'_>) -> Result<GoalId> {
    let mut id = [0u8; 16];
    id.copy_from_slice(r.raw(16)?);
    Ok(id)
}

/// `control_msgs/msg/GripperCommand`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GripperCommand {
    /// The width to move to, m (or the controller's joint unit).
    pub position: f64,
    /// The most effort to use, N (0: no limit).
    pub max_effort: f64,
}

/// `GripperCommand_SendGoal_Request`: a goal with its id.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SendGoalRequest {
    /// The goal's id.
    pub goal_id: GoalId,
    /// The command.
    pub command: GripperCommand,
}

impl Message for SendGoalRequest {
    const TYPE_NAME: &'static str = "control_msgs/action/GripperCommand_SendGoal_Request";

    fn write(&self, w: &mut CdrWriter) {
        w.raw(&self.goal_id)
            .f64(self.command.position)
            .f64(self.command.max_effort);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            goal_id: read_id(r)?,
            command: GripperCommand {
                position: r.f64()?,
                max_effort: r.f64()?,
            },
        })
    }
}

/// `GripperCommand_SendGoal_Response`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SendGoalResponse {
    /// Whether the controller took the goal.
    pub accepted: bool,
    /// When.
    pub stamp: Time,
}

impl Message for SendGoalResponse {
    const TYPE_NAME: &'static str = "control_msgs/action/GripperCommand_SendGoal_Response";

    fn write(&self, w: &mut CdrWriter) {
        w.bool(self.accepted)
            .i32(self.stamp.sec)
            .u32(self.stamp.nanosec);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            accepted: r.bool()?,
            stamp: Time {
                sec: r.i32()?,
                nanosec: r.u32()?,
            },
        })
    }
}
