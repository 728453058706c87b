//! The episode since the last completion: what the session records of the human's motion so
//! that, once it is known which goal it was, the skill jobs can learn from it.

use std::time::Duration;

use goalfilter_core::{Goal, HumanInput, PerceivedState};
use goalfilter_skills::{EpisodeSample, SkillScene};

use super::Session;
use crate::skill_jobs::LearnRequest;

/// The episode since the last completion: what a recorder needs once it is known which goal
/// it was (every object's pose per sample, `poses[i * objects + k]`, since the anchor is not
/// known yet), and the scene it began in.
#[derive(Debug)]
pub(super) struct Episode {
    pub(super) samples: Vec<EpisodeSample>,
    pub(super) poses: Vec<goalfilter_core::Pose>,
    pub(super) start: SkillScene,
    /// Time between samples kept (doubles each time the buffers fill).
    pub(super) every: Duration,
}

/// Samples an episode's buffers hold (80 s at 100 Hz) before it keeps every other one: the
/// buffers never grow, so recording costs the step the same at 100 Hz and 1 kHz.
const EPISODE_SAMPLES: usize = 8192;

impl Episode {
    fn new(seen: &PerceivedState, every: Duration) -> Self {
        Self {
            samples: Vec::with_capacity(EPISODE_SAMPLES),
            poses: Vec::with_capacity(EPISODE_SAMPLES * seen.objects.len()),
            start: SkillScene::from_perceived(seen),
            every,
        }
    }

    /// Keeps every other sample (the first and, as the next sample comes, the latest stay).
    fn thin(&mut self, objects: usize) {
        let kept = self.samples.len().div_ceil(2);
        for i in 1..kept {
            self.samples[i] = self.samples[2 * i];
            self.poses
                .copy_within(2 * i * objects..(2 * i + 1) * objects, i * objects);
        }
        self.samples.truncate(kept);
        self.poses.truncate(kept * objects);
        self.every *= 2;
    }
}

impl<W: crate::workcell::Workcell> Session<W> {
    pub(super) fn record(&mut self, now: Duration, human: &HumanInput) {
        if !self.cfg.learn {
            return;
        }
        let seen = &self.perceived;
        let every = self.cfg.record_period;
        let episode = self
            .episode
            .get_or_insert_with(|| Episode::new(seen, every));
        // A sample every `every`, and whenever the gripper changes (the writer cuts there).
        let gripper = seen.robot.gripper;
        let due = episode.samples.last().is_none_or(|last| {
            now.saturating_sub(last.t) >= episode.every || last.gripper != gripper
        });
        if !due {
            return;
        }
        if episode.samples.len() == EPISODE_SAMPLES {
            episode.thin(seen.objects.len());
        }
        episode.samples.push(EpisodeSample {
            t: now,
            world_from_ee: seen.robot.world_from_ee,
            gripper,
            human: human.twist,
            world_from_anchor: goalfilter_core::Pose::IDENTITY,
        });
        episode
            .poses
            .extend(seen.objects.iter().map(|o| o.world_from_object));
    }

    /// Hands the episode that ended with `goal` to the skill jobs, which learn from it when the
    /// library had no skill for it or the human rejected its assistance.
    pub(super) fn learn_from_episode(&mut self, goal: &Goal, now: Duration) {
        let Some(Episode {
            samples,
            poses,
            start,
            ..
        }) = self.episode.take()
        else {
            return;
        };
        let anchor = goalfilter_skills::anchor_of(goal);
        let Some(k) = self.perceived.objects.iter().position(|o| &o.id == anchor) else {
            return;
        };
        let request = LearnRequest {
            goal: goal.clone(),
            samples,
            poses,
            objects: self.perceived.objects.len(),
            anchor: k,
            start,
            corrected: self.corrected_in_episode.contains(goal),
            compression: self.cfg.core.compression,
            at_unix_ms: self.at_unix_ms(now),
        };
        if self.skills.learn(request).is_err() {
            self.stats.skill_jobs_refused += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use goalfilter_core::SceneSource;
    use goalfilter_core::{Gripper, Pose, Twist};
    use goalfilter_sim::{SimConfig, World, builtin_scene};
    use nalgebra::Vector3;

    #[test]
    fn a_full_episode_keeps_every_other_sample_with_its_poses() {
        let world = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
        let mut seen = PerceivedState::default();
        world.perceive(std::time::Duration::ZERO, &mut seen);
        let mut episode = Episode::new(&seen, Duration::from_millis(10));
        let objects = 3u32;
        for i in 0..9u32 {
            episode.samples.push(EpisodeSample {
                t: Duration::from_millis(u64::from(i) * 10),
                world_from_ee: Pose::IDENTITY,
                gripper: Gripper::Open,
                human: Twist::ZERO,
                world_from_anchor: Pose::IDENTITY,
            });
            for k in 0..objects {
                episode.poses.push(Pose {
                    position_m: Vector3::new(f64::from(i), f64::from(k), 0.0),
                    ..Pose::IDENTITY
                });
            }
        }
        episode.thin(3);
        let kept: Vec<u128> = episode.samples.iter().map(|s| s.t.as_millis()).collect();
        assert_eq!(kept, vec![0, 20, 40, 60, 80]);
        assert_eq!(episode.every, Duration::from_millis(20));
        assert_eq!(episode.poses.len(), 5 * 3);
        for (p, i) in episode.poses.iter().zip(0u32..) {
            let (sample, k) = (i / 3, i % 3);
            let want = Vector3::new(2.0 * f64::from(sample), f64::from(k), 0.0);
            assert_eq!(p.position_m, want);
        }
    }
}
