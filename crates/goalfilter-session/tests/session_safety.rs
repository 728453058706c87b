//! The session behind its safety layer: NaN input gives exactly zero, input that stops arriving
//! fades out and then gives exactly zero, and a skill that errors leaves its goal with the
//! straight-line fallback instead of stopping the session.

use std::time::Duration;

use goalfilter_core::{Gripper, HumanInput, Twist};
use goalfilter_session::{Condition, SessionConfig, virtual_session};
use goalfilter_sim::builtin_scene;
use goalfilter_skills::{NewVersion, Provenance, SkillLibrary, load_starter_skills};

fn input(t_ms: u64, x: f64) -> HumanInput {
    HumanInput {
        t: Duration::from_millis(t_ms),
        twist: Twist::linear(x, 0.0, 0.0),
        gripper: Gripper::Open,
    }
}

/// A session of `ours` in the kitchen on `library`, transitions answered after 100 ms.
fn kitchen(library: SkillLibrary) -> goalfilter_session::Session {
    virtual_session(
        builtin_scene("kitchen").unwrap(),
        Condition::Ours,
        SessionConfig::default(),
        library,
        Duration::from_millis(100),
    )
    .unwrap()
}

#[test]
fn nan_and_stale_input_give_what_the_safety_rules_say_and_a_broken_skill_is_survived() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    for (label, object_kind) in [
        ("open(hinged)", "hinged"),
        ("pick(graspable)", "graspable"),
        ("place(graspable)", "graspable"),
    ] {
        library
            .save(&NewVersion {
                label,
                object_kind,
                provenance: Provenance::Llm,
                source: "error('broken on purpose')",
                demonstration: None,
                note: "",
                created_unix_ms: 1,
            })
            .unwrap();
    }
    let mut session = kitchen(library);
    let mut sent = Vec::new();
    for k in 0..100u64 {
        let now = Duration::from_millis(10 * k);
        let sample = match k {
            30 => Some(input(10 * k, f64::NAN)),
            0..=49 => Some(input(10 * k, 0.1)),
            _ => None, // the stick's messages stop at 0.49 s
        };
        sent.push(
            session
                .step(now, sample)
                .unwrap()
                .sent
                .twist
                .linear_m_per_s
                .x,
        );
    }
    assert!(sent[29] > 0.05, "moving before the NaN: {}", sent[29]);
    assert_eq!(sent[30], 0.0, "NaN input: exactly zero");
    assert!(sent[45] > 0.05, "moving again");
    // 100 ms after the last sample the command fades, at 200 ms it is exactly zero.
    assert!(
        sent[55] > 0.0 && sent[55] < sent[49] + 1e-12,
        "fading: {}",
        sent[55]
    );
    assert!(sent[69..].iter().all(|&x| x == 0.0), "{:?}", &sent[69..]);
    // The broken skills were run (a goal set arrived) and charged, and the session went on.
    assert!(!session.controller().belief().is_empty());
    // The session counted them; each was recorded against its version.
    assert!(
        session.stats.skill_failures >= 1,
        "no broken skill was run: {:?}",
        session.controller().belief().goals()
    );
    // Issue 15: the first failure is kept with the skill, its version, the goal and why.
    let first = session
        .stats
        .first_skill_failure
        .clone()
        .unwrap_or_default();
    assert!(
        first.contains(" v2 for ") && first.contains("broken on purpose"),
        "{first}"
    );
}

/// Issue 15: a device that stops sending (a UDP sender that goes quiet) is a human who is not
/// driving. Samples arrive from 1.57 s to 2.56 s of a 6 s session; control time is that second
/// and the safety layer's 200 ms stop age, not the 4.43 s to the session's end it used to be.
#[test]
fn control_time_counts_only_fresh_input_when_a_device_goes_quiet() {
    let mut library = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut library, 0).unwrap();
    let mut session = kitchen(library);
    let mut active_steps = 0u32;
    for k in 0..600u64 {
        let sample = (157..=256).contains(&k).then(|| input(10 * k, 0.05));
        let report = session.step(Duration::from_millis(10 * k), sample).unwrap();
        active_steps += u32::from(report.human_active);
    }
    let control_time_s = f64::from(active_steps) * 0.01;
    assert!(
        (1.0..=1.25).contains(&control_time_s),
        "control time {control_time_s} s"
    );
}
