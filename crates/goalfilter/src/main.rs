//! `goalfilter`: the command-line tool of goal-oriented shared autonomy.
//!
//! Subcommands: `demo` (a session on the simulator), `bench` (the tick, the simulator,
//! transitions, skills), `scene` (list, check, describe), `propose` (one transition) and `skills`
//! (try, learn, and the library). Later issues add the evaluation and the dashboard. The binary is the only place that
//! reads clocks, prints and uses `anyhow`; the libraries return typed errors.

mod baseline;
mod bench;
mod camera_world;
mod config;
mod dashboard;
mod demo_cmd;
mod demo_perception;
mod demo_ros2;
mod demo_transitions;
mod eval_cmd;
mod gamepad;
mod joy_input;
mod keyboard;
mod learn_cmd;
mod library_cmd;
mod markers_cmd;
mod perceive_cmd;
mod perceive_ros2;
mod propose_cmd;
mod record;
mod replay_cmd;
mod ros2_config;
mod runtime;
mod scene_cmd;
mod sim_camera;
mod sim_node_cmd;
mod skills_cmd;
mod summary_text;
mod udp_input;

use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};
use goalfilter_core::alloc_counter::CountingAllocator;

// Counting every allocation costs one thread-local increment; it lets `bench tick` prove the tick
// allocates nothing.
#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Goal-oriented shared autonomy for teleoperated robot arms.
///
/// A particle filter over semantic goals ACTION(OBJECT): it infers from the human's input which goal
/// they pursue and blends a little assistance into their command when it is sure.
#[derive(Debug, Parser)]
#[command(name = "goalfilter", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a shared-autonomy session on the simulator with the simulated operator, live (or
    /// --fast in virtual time), and print what happened: goals completed, time, the human's
    /// control time, goal prediction, assistance.
    Demo(demo_cmd::DemoArgs),
    /// Measure parts of goalfilter on this machine and print the figures.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Run the transition model once on a scene and show the goal set it proposes, with the
    /// coverage reached and the fate of every raw proposal.
    Propose(propose_cmd::ProposeArgs),
    /// Skills: try a script, learn one from a demonstration, and look after the skill library.
    #[command(subcommand)]
    Skills(skills_cmd::SkillsCommand),
    /// List, check and describe the scenes the simulator runs.
    #[command(subcommand)]
    Scene(scene_cmd::SceneCommand),
    /// Re-run a session recorded with demo --record in virtual time and check that it sends the
    /// recorded commands, bit for bit; print its summary.
    Replay(replay_cmd::ReplayArgs),
    /// The configuration file: print the complete default, or check files.
    #[command(subcommand)]
    Config(config::ConfigCommand),
    /// The paper's user study in simulation: simulated participants do every scene's tasks
    /// under each condition; writes trials.csv, summary.json, statistics.json, report.md and
    /// plots into --out. `eval merge` combines shards.
    Eval(eval_cmd::EvalArgs),
    /// The kinematic simulator as a ROS 2 robot over Zenoh (as ROS 2 Jazzy's Zenoh middleware
    /// speaks it) or DDS (--transport dds): Servo's twists and the gripper action's goals in,
    /// the transforms of the end effector and every object and the joints out; --zenoh-router
    /// makes it the Zenoh router.
    SimNode(sim_node_cmd::SimNodeArgs),
    /// Where a scene's objects are in each picture (of a folder, a V4L2 camera or a ROS 2
    /// topic), from the AprilTag markers the scene file puts on them and a calibrated camera.
    Perceive(perceive_cmd::PerceiveArgs),
    /// Printable PNGs of a scene's markers (AprilTag 36h11), each labelled with its id, size
    /// and object, and sized to print true at 100 %.
    Markers(markers_cmd::MarkersArgs),
}

/// Output into a closed pipe (`goalfilter skills history L | head -1`) ends the process quietly,
/// as other command-line tools do, instead of panicking in `println!`. Sockets are unaffected:
/// the standard library sends on them with `MSG_NOSIGNAL`.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)] // One FFI call setting a signal's disposition back to the default.
fn quiet_on_closed_pipe() {
    // SAFETY: called first thing in `main`, before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(target_os = "linux"))]
fn quiet_on_closed_pipe() {}

fn main() -> ExitCode {
    quiet_on_closed_pipe();
    let cli = Cli::parse();
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("goalfilter: {error:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: &Cli) -> Result<()> {
    match &cli.command {
        Command::Demo(d) => demo_cmd::run(d),
        Command::SimNode(a) => sim_node_cmd::run(a),
        Command::Perceive(a) => perceive_cmd::run(a),
        Command::Markers(a) => markers_cmd::run(a),
        Command::Bench(b) => bench::run(b),
        Command::Scene(s) => scene_cmd::run(s),
        Command::Propose(p) => propose_cmd::run(p),
        Command::Skills(s) => skills_cmd::run(s),
        Command::Config(c) => config::run(c),
        Command::Replay(r) => replay_cmd::run(r),
        Command::Eval(e) => eval_cmd::run(e),
    }
}
