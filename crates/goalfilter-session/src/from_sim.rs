//! The simulator as the skill engine sees it, now that `goalfilter-skills` knows only perceived
//! state: a [`SkillScene`] of a [`World`] is what the world perceives of itself, and a step of
//! the scripted operator's trace is an [`EpisodeSample`].

use goalfilter_core::judge::JudgeConfig;
use goalfilter_core::{PerceivedState, SceneSource};
use goalfilter_sim::{SimConfig, TraceStep, World};
use goalfilter_skills::{EpisodeSample, SkillScene};

/// The world's current state as a skill sees it: every object's pose, size, affordances and
/// joint, the end effector, the gripper and what it holds.
pub fn skill_scene(world: &World) -> SkillScene {
    let mut perceived = PerceivedState::default();
    world.perceive(std::time::Duration::ZERO, &mut perceived);
    SkillScene::from_perceived(&perceived)
}

/// One step of the simulator's scripted operator, traced on the goal's anchor object.
pub fn episode_sample(step: &TraceStep) -> EpisodeSample {
    EpisodeSample {
        t: step.t,
        world_from_ee: step.world_from_ee,
        gripper: step.gripper,
        human: step.twist,
        world_from_anchor: step.world_from_object,
    }
}

/// The thresholds the simulator judges goals by, for a [`goalfilter_core::judge::GoalJudge`]
/// judging the same world on what it perceives.
pub fn judge_config(sim: &SimConfig) -> JudgeConfig {
    JudgeConfig {
        lift_height_m: sim.lift_height_m,
        push_distance_m: sim.push_distance_m,
        press_depth_m: sim.press_depth_m,
        pour_tilt_rad: sim.pour_tilt_rad,
        pour_duration: sim.pour_duration,
        wipe_height_m: sim.wipe_height_m,
        wipe_length_m: sim.wipe_length_m,
        open_fraction: sim.open_fraction,
        closed_fraction: sim.closed_fraction,
    }
}
