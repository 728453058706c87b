//! Learning out of distribution: skills learnt from a participant's first repetition of the
//! workshop's first two tasks (empty library at the start) cut their control time in the next
//! repetition. The arm is told the goal (`oracle`), so what is measured is the skills, not
//! inference.

use std::path::Path;
use std::time::Duration;

use goalfilter_session::{Condition, SessionConfig, Summary, run_virtual, virtual_session};
use goalfilter_sim::{OperatorConfig, SimulatedOperator, builtin_scenario, builtin_scene};
use goalfilter_skills::SkillLibrary;

fn repetition(library: &Path, seed: u64) -> Summary {
    let goals: Vec<_> = builtin_scenario("workshop").unwrap().tasks[..2]
        .iter()
        .flat_map(|t| t.goals.clone())
        .collect();
    let mut session = virtual_session(
        builtin_scene("workshop").unwrap(),
        Condition::Oracle,
        SessionConfig {
            seed,
            ..SessionConfig::default()
        },
        SkillLibrary::open(library).unwrap(),
        Duration::from_secs(2),
    )
    .unwrap();
    let mut operator = SimulatedOperator::new(
        goals,
        OperatorConfig {
            seed,
            ..OperatorConfig::default()
        },
    );
    let summary = run_virtual(
        &mut session,
        &mut operator,
        Duration::from_millis(10),
        Duration::from_secs(90),
    )
    .unwrap();
    assert!(summary.success, "seed {seed}: {summary:?}");
    summary
}

/// Measured: 18.4 → 12.2 s, 17.9 → 11.4 s and 18.8 → 12.2 s of control for seeds 1–3 (−34 %
/// over the three). With `oracle-plus` (told the goal, `ours-plus`' arbitration) 13.6 → 8.5,
/// 15.4 → 5.9 and 14.6 → 7.4 s (−50 %); with `ours-plus`, which must infer the goal, 17.9 →
/// 15.5, 17.5 → 15.3 and 17.9 → 15.3 s (−13 %): out of distribution the belief is sure too
/// late for the skills to be used much.
#[test]
fn skills_learnt_in_the_first_repetition_cut_control_time_in_the_next() {
    let dir = std::env::temp_dir().join(format!("goalfilter-learning-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut first_s, mut second_s) = (0.0, 0.0);
    for seed in 1..=3 {
        let library = dir.join(format!("library-{seed}.sqlite"));
        let first = repetition(&library, seed);
        assert!(first.skills_learnt > 0, "seed {seed}: nothing learnt");
        let second = repetition(&library, seed);
        eprintln!(
            "seed {seed}: control {:.1} s, then {:.1} s",
            first.control_time_s, second.control_time_s
        );
        first_s += first.control_time_s;
        second_s += second.control_time_s;
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        second_s < 0.85 * first_s,
        "{second_s:.1} s in the second repetition against {first_s:.1} s in the first"
    );
}
