//! Skill jobs on their worker thread: plans come back without the caller waiting, a queue that
//! is full refuses instead of blocking, and a worker that cannot start is an error at once.

use std::sync::mpsc::{Receiver, sync_channel};
use std::time::{Duration, Instant};

use goalfilter_core::compress::CompressionConfig;
use goalfilter_core::{Goal, Gripper, Pose, Twist};
use goalfilter_session::{
    LearnRequest, PlanRequest, SessionError, SkillAnswer, SkillJobs, SkillRefused, SkillWork,
    ThreadedSkills, skill_work,
};
use goalfilter_sim::{SimConfig, World, builtin_scene};
use goalfilter_skills::{
    Budget, EpisodeSample, SkillError, SkillLibrary, SkillPlanner, SkillRunner, SkillScene,
    SkillWriter, WriteRequest, WrittenSkill, load_starter_skills,
};
use nalgebra::Vector3;

fn kitchen() -> SkillScene {
    goalfilter_session::from_sim::skill_scene(&World::new(
        builtin_scene("kitchen").unwrap(),
        SimConfig::default(),
    ))
}

fn wait_for(jobs: &mut dyn SkillJobs) -> SkillAnswer {
    let start = Instant::now();
    loop {
        if let Some(a) = jobs.poll(Duration::ZERO) {
            return a;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "no answer");
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn plans_come_back_from_the_worker() {
    let mut jobs = ThreadedSkills::new(|| {
        let mut library = SkillLibrary::in_memory()?;
        load_starter_skills(&mut library, 0)?;
        skill_work(library)
    })
    .unwrap();
    let goals: Vec<Goal> = ["open(oven)", "pick(bread)", "juggle(bread)"]
        .iter()
        .map(|g| g.parse().unwrap())
        .collect();
    let request = PlanRequest {
        goals: goals.clone(),
        scene: kitchen(),
        at_unix_ms: 0,
    };
    let asked = Instant::now();
    jobs.plan(request).unwrap();
    // Asking does not wait for the work.
    assert!(asked.elapsed() < Duration::from_millis(50));
    assert_eq!(jobs.pending(), 1);
    let SkillAnswer::Plans {
        plans, failures, ..
    } = wait_for(&mut jobs)
    else {
        panic!("not plans");
    };
    assert_eq!(jobs.pending(), 0);
    assert_eq!(failures, 0);
    let got: Vec<(&Goal, bool)> = plans.iter().map(|(g, p)| (g, p.is_some())).collect();
    assert_eq!(
        got,
        vec![(&goals[0], true), (&goals[1], true), (&goals[2], false)]
    );
}

/// A writer that waits until it is let go.
struct Stuck(Receiver<()>);

impl SkillWriter for Stuck {
    fn name(&self) -> &'static str {
        "stuck"
    }

    fn write(&mut self, _: &WriteRequest<'_>) -> Result<WrittenSkill, SkillError> {
        let _ = self.0.recv();
        Err(SkillError::Writer {
            writer: "stuck",
            goal: "juggle(bread)".to_owned(),
            message: "let go".to_owned(),
        })
    }
}

fn lesson() -> LearnRequest {
    // Twenty centimetres along x in two seconds.
    let samples: Vec<EpisodeSample> = (0..=200u32)
        .map(|i| EpisodeSample {
            t: Duration::from_millis(u64::from(i) * 10),
            world_from_ee: Pose {
                position_m: Vector3::new(0.3 + f64::from(i) * 0.001, 0.0, 0.3),
                ..Pose::IDENTITY
            },
            gripper: Gripper::Open,
            human: Twist::linear(0.1, 0.0, 0.0),
            world_from_anchor: Pose::IDENTITY,
        })
        .collect();
    LearnRequest {
        goal: "juggle(bread)".parse().unwrap(),
        samples,
        poses: Vec::new(),
        objects: 0,
        anchor: 0,
        start: kitchen(),
        corrected: false,
        compression: CompressionConfig::default(),
        at_unix_ms: 0,
    }
}

#[test]
fn a_full_queue_refuses_at_once_and_the_worker_carries_on() {
    let (release_tx, release_rx) = sync_channel::<()>(64);
    let mut jobs = ThreadedSkills::new(move || {
        Ok(SkillWork {
            planner: SkillPlanner::new(
                SkillLibrary::in_memory()?,
                SkillRunner::new(Budget::default())?,
            ),
            writer: Box::new(Stuck(release_rx)),
        })
    })
    .unwrap();
    // The first lesson holds the worker; the queue behind it fills; the next is refused, and
    // refusing does not wait.
    let mut accepted = 0;
    let refused = loop {
        let asked = Instant::now();
        match jobs.learn(lesson()) {
            Ok(()) => accepted += 1,
            Err(e) => {
                assert!(asked.elapsed() < Duration::from_millis(50));
                break e;
            }
        }
        assert!(accepted < 100, "the queue is unbounded");
        if accepted == 1 {
            // Let the worker take the first job off the queue before filling it.
            std::thread::sleep(Duration::from_millis(200));
        }
    };
    assert_eq!(refused, SkillRefused::Busy);
    assert!((8..=9).contains(&accepted), "{accepted} accepted");
    for _ in 0..accepted {
        release_tx.send(()).unwrap();
    }
    for _ in 0..accepted {
        match wait_for(&mut jobs) {
            SkillAnswer::Learnt { outcome, .. } => assert!(outcome.is_err()),
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(jobs.pending(), 0);
}

#[test]
fn a_worker_that_cannot_start_is_an_error() {
    let err = ThreadedSkills::new(|| Err(SessionError::Config("no sandbox".to_owned())))
        .unwrap_err()
        .to_string();
    assert!(err.contains("no sandbox"), "{err}");
}

/// A skill learnt from another object's demonstration, found by action and kind, does not stop
/// a goal from getting its own skill from its own demonstration; a generic skill (a starter,
/// written for the kind) does, unless the person corrected it.
#[test]
fn a_goal_served_by_a_skill_learnt_on_another_object_learns_its_own() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let mut work = skill_work(library).unwrap();
    let learn = |work: &mut SkillWork, goal: &str, corrected: bool| {
        let request = LearnRequest {
            goal: goal.parse().unwrap(),
            corrected,
            ..lesson()
        };
        match work.learn(&request) {
            SkillAnswer::Learnt { outcome, .. } => outcome.unwrap(),
            other => panic!("{other:?}"),
        }
    };
    // Nothing for juggling: the bread's demonstration is learnt.
    assert_eq!(learn(&mut work, "juggle(bread)", false), Some(1));
    // The mustard would get the bread's skill by kind; its own demonstration is learnt all
    // the same, as a skill of its own (not a refinement of the bread's).
    let own = learn(&mut work, "juggle(mustard)", false);
    assert!(own.is_some(), "{own:?}");
    let head = work
        .planner
        .library
        .head("juggle(mustard)")
        .unwrap()
        .expect("its own skill");
    assert_eq!(head.parent, None);
    // A pick is served by the starter skill for its kind: nothing is learnt unless corrected.
    assert_eq!(learn(&mut work, "pick(bread)", false), None);
    assert!(learn(&mut work, "pick(bread)", true).is_some());
    // And the mustard's own skill, now found exactly, is kept unless corrected.
    assert_eq!(learn(&mut work, "juggle(mustard)", false), None);
}
