//! The seam between the session and the world it acts in: a robot to command, a scene to
//! perceive (the core's `Robot` and `SceneSource`), and the scene's model — what its objects
//! are, their sizes, labels and joints, and the workspace. The simulator's [`World`] is one;
//! a bridge to a real robot is another. Goals are judged and the scene is described on what is
//! perceived (`goalfilter_core::judge`), never on a backend's internals.
//!
//! [`FakeWorkcell`] is the fake beside it: the scene's objects where the scene file puts them
//! and the core's `FakeRobot`, which integrates commands exactly.

use std::time::Duration;

use goalfilter_core::judge::JudgeConfig;
use goalfilter_core::{FakeRobot, PerceivedState, Robot, RobotCommand, RobotState, SceneSource};
use goalfilter_sim::{Scene, World};

/// A world a session can act in.
pub trait Workcell: Robot + SceneSource {
    /// The scene's model: objects (kinds, shapes, sizes, affordances, joints, labels), the
    /// robot's home and the workspace.
    fn scene(&self) -> &Scene;

    /// The thresholds goals are judged by. Default: [`JudgeConfig::default`], the simulator's.
    fn judge_config(&self) -> JudgeConfig {
        JudgeConfig::default()
    }
}

impl Workcell for World {
    fn scene(&self) -> &Scene {
        World::scene(self)
    }

    fn judge_config(&self) -> JudgeConfig {
        crate::from_sim::judge_config(self.config())
    }
}

/// The fake: a scene whose objects stay where the scene file puts them (joints at their
/// initial values), and a point robot that starts at the scene's home and integrates its
/// commands exactly; nothing is ever grasped.
#[derive(Debug, Clone)]
pub struct FakeWorkcell {
    /// The scene.
    pub scene: Scene,
    /// The robot, public so tests can place it (and take its link down).
    pub robot: FakeRobot,
    /// How late its measurement of the robot is: `robot_seen_at` is this long before `now`.
    pub late_by: Duration,
}

impl FakeWorkcell {
    /// `scene` with the robot at its home, gripper open.
    pub fn new(scene: Scene) -> Self {
        let robot = FakeRobot {
            state: RobotState {
                world_from_ee: scene.home,
                ..RobotState::default()
            },
            link_down: false,
        };
        Self {
            scene,
            robot,
            late_by: Duration::ZERO,
        }
    }
}

impl Robot for FakeWorkcell {
    fn state(&self) -> RobotState {
        self.robot.state()
    }

    fn command(&mut self, command: &RobotCommand, dt: Duration) -> goalfilter_core::Result<()> {
        self.robot.command(command, dt)
    }
}

impl SceneSource for FakeWorkcell {
    fn perceive(&self, now: Duration, out: &mut PerceivedState) {
        out.robot = self.robot.state();
        out.robot_seen_at = now.saturating_sub(self.late_by);
        out.objects.clear();
        out.objects.extend(
            self.scene
                .objects
                .iter()
                .map(|o| o.perceived(o.world_from_object, None, now)),
        );
        out.held = None;
        out.handle_held = None;
    }
}

impl Workcell for FakeWorkcell {
    fn scene(&self) -> &Scene {
        &self.scene
    }
}
