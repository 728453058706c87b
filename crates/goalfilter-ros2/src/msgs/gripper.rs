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

/// `GripperCommand_GetResult_Request`: the result of the goal with this id, once it is over.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GetResultRequest {
    /// The goal's id.
    pub goal_id: GoalId,
}

impl Message for GetResultRequest {
    const TYPE_NAME: &'static str = "control_msgs/action/GripperCommand_GetResult_Request";

    fn write(&self, w: &mut CdrWriter) {
        w.raw(&self.goal_id);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            goal_id: read_id(r)?,
        })
    }
}

/// `action_msgs/msg/GoalStatus`'s codes for how a goal ended.
pub mod goal_status {
    /// The server does not know the goal.
    pub const UNKNOWN: i8 = 0;
    /// The goal was carried out.
    pub const SUCCEEDED: i8 = 4;
    /// The goal was cancelled.
    pub const CANCELED: i8 = 5;
    /// The server gave the goal up.
    pub const ABORTED: i8 = 6;
}

/// `control_msgs/action/GripperCommand_Result`: where the fingers ended up.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GripperResult {
    /// The width the gripper stopped at, m.
    pub position: f64,
    /// The effort it applied, N.
    pub effort: f64,
    /// Its fingers stopped on something before the goal's width.
    pub stalled: bool,
    /// It reached the goal's width.
    pub reached_goal: bool,
}

/// `GripperCommand_GetResult_Response`: how the goal ended ([`goal_status`]) and where.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GetResultResponse {
    /// A [`goal_status`] code.
    pub status: i8,
    /// The result.
    pub result: GripperResult,
}

impl Message for GetResultResponse {
    const TYPE_NAME: &'static str = "control_msgs/action/GripperCommand_GetResult_Response";

    fn write(&self, w: &mut CdrWriter) {
        w.i8(self.status)
            .f64(self.result.position)
            .f64(self.result.effort)
            .bool(self.result.stalled)
            .bool(self.result.reached_goal);
    }

    fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            status: r.i8()?,
            result: GripperResult {
                position: r.f64()?,
                effort: r.f64()?,
                stalled: r.bool()?,
                reached_goal: r.bool()?,
            },
        })
    }
}
