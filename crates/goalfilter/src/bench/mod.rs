//! `goalfilter bench …`: measurements that print figures (JSON with `--json`).

mod perception;
mod ros2;
mod runtime;
mod sim;
mod skills;
mod tick;
mod transition;

use anyhow::Result;
use clap::Subcommand;

#[derive(Debug, Subcommand)]
pub(crate) enum BenchCommand {
    /// Time the core's control tick and count its allocations, beside a numpy baseline.
    ///
    /// The tick (smoothing, every particle's assistive action, the weight update, arbitration,
    /// blending) runs on a synthetic workload: N goals on a ring (4, 32 and 256 by default), with
    /// straight-line actions only and with half the goals following three-waypoint plans, and a
    /// simulated human who moves, pauses and pulls away. The same straight-line tick written in
    /// numpy (the project's numpy reference script in its bench folder) runs in the same run,
    /// its blocks taking turns with the tick's, and its final weights are checked against the
    /// tick's. Reports per-tick percentiles, allocations per tick (which must be 0), and numpy's
    /// and the plans' cost against the straight-line tick's.
    Tick(tick::TickArgs),
    /// Time the simulator: a session in a built-in scene with a straight-line scripted operator.
    ///
    /// The operator visits every graspable object in turn in straight lines, grasps it, carries
    /// it to the home pose and lets go; every step also perceives the scene and evaluates a goal,
    /// as a session does. Reports simulated seconds per wall second (`real_time_factor`).
    Sim(sim::SimArgs),
    /// Time the transition model's machinery: binning and the coverage stop over 1,000
    /// proposals, and one whole transition of the built-in proposer on a built-in scene.
    Transition(transition::TransitionArgs),
    /// Time the skills: script → plan per starter skill (first and warm runs), retrieval,
    /// demonstration → script, and the per-tick cost of tracking N skill plans.
    ///
    /// The tracking measurement holds the arm still, so every tracker works on its first
    /// waypoint (re-anchored to its object each tick), as trackers do between waypoints.
    Skills(skills::SkillsArgs),
    /// Run the whole session in real time on the control thread (the simulated operator does
    /// every task of the scene with the paper's method) and report what a step costs and how
    /// many deadlines were missed: the 1 kHz check.
    Runtime(runtime::RuntimeArgs),
    /// Time the ROS 2 bridge: a joystick's `Joy` in, through a teleoperated session on the
    /// bridge, to the `TwistStamped` out, against the simulator as a ROS 2 robot, all on
    /// loopback; and the control loop's deadline misses with the bridge on.
    Ros2(ros2::Ros2Args),
    /// Time perception: AprilTag detection and each tag's pose on one core, at 640 × 480 and
    /// 1280 × 720, on rendered frames of four tags (`fps_640x480`, `fps_1280x720`, and the
    /// latency from a frame's pixels to its poses).
    Perception(perception::PerceptionArgs),
}

pub(crate) fn run(cmd: &BenchCommand) -> Result<()> {
    match cmd {
        BenchCommand::Tick(args) => tick::run(args),
        BenchCommand::Sim(args) => sim::run(args),
        BenchCommand::Transition(args) => transition::run(args),
        BenchCommand::Skills(args) => skills::run(args),
        BenchCommand::Ros2(a) => ros2::run(a),
        BenchCommand::Runtime(args) => runtime::run(args),
        BenchCommand::Perception(args) => perception::run(args),
    }
}
