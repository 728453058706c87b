//! The study as a whole, on a small scene directory (two short tasks in the kitchen, one in the
//! out-of-distribution workshop): the same seed gives the same rows, shards merge into the
//! single run, teleop never blends, the report has its structure, and broken scene
//! directories are refused with the file named.

use std::path::{Path, PathBuf};

use goalfilter_eval::{
    EvalError, Shard, StudyConfig, StudyInfo, StudyRun, load_scenes, merge, run_study,
    write_report, write_run,
};
use goalfilter_session::Condition;
use goalfilter_sim::BUILTINS;

/// A fresh directory under the system's temporary one.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "goalfilter-eval-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn builtin_text(name: &str) -> &'static str {
    BUILTINS.iter().find(|b| b.name == name).unwrap().scene_toml
}

/// The kitchen with one short task and the workshop (out of distribution) with one.
fn small_scenes(dir: &Path) {
    std::fs::write(dir.join("kitchen.toml"), builtin_text("kitchen")).unwrap();
    std::fs::write(
        dir.join("kitchen.scenario.toml"),
        "scene = \"kitchen\"\n[[tasks]]\nname = \"fetch the bread\"\ngoals = [\"pick(bread)\"]\n",
    )
    .unwrap();
    std::fs::write(dir.join("workshop.toml"), builtin_text("workshop")).unwrap();
    std::fs::write(
        dir.join("workshop.scenario.toml"),
        "scene = \"workshop\"\n[[tasks]]\nname = \"push the car\"\ngoals = [\"push(toy_car)\"]\n",
    )
    .unwrap();
}

fn small_study(conditions: Vec<Condition>) -> StudyConfig {
    StudyConfig {
        participants: 2,
        seed: 5,
        conditions,
        ood_repetitions: 2,
        ..StudyConfig::default()
    }
}

fn info(cfg: &StudyConfig, scenes: &[goalfilter_eval::StudyScene], shard: Shard) -> StudyInfo {
    StudyInfo::of(cfg, scenes, shard, "goalfilter eval (test)".to_owned())
}

#[test]
fn the_same_seed_gives_the_same_rows_and_shards_merge_into_the_single_run() {
    let dir = temp_dir("shards");
    small_scenes(&dir);
    let cfg = small_study(vec![Condition::Teleop, Condition::Ours]);
    let scenes = load_scenes(&dir, cfg.ood_repetitions).unwrap();
    let single = run_study(&cfg, &scenes, Shard::ALL, &|_| {}).unwrap();
    // 2 participants × 2 conditions × (1 task + 1 task × 2 repetitions).
    assert_eq!(single.rows.len(), 12);
    let again = run_study(&cfg, &scenes, Shard::ALL, &|_| {}).unwrap();
    assert_eq!(single, again, "the same seed, the same rows");
    assert!(!single.belief.is_empty(), "the traced trial's belief");

    let whole = dir.join("whole");
    write_run(
        &whole,
        &info(&cfg, &scenes, Shard::ALL),
        &single.rows,
        &single.belief,
    )
    .unwrap();
    let mut shard_dirs = Vec::new();
    for i in 1..=3 {
        let shard = Shard { index: i, count: 3 };
        let StudyRun { rows, belief } = run_study(&cfg, &scenes, shard, &|_| {}).unwrap();
        assert!(rows.len() < single.rows.len());
        let d = dir.join(format!("shard{i}"));
        write_run(&d, &info(&cfg, &scenes, shard), &rows, &belief).unwrap();
        shard_dirs.push(d);
    }
    // In any order.
    shard_dirs.reverse();
    let (merged_info, rows, belief) = merge(&shard_dirs).unwrap();
    assert_eq!(rows, single.rows);
    assert_eq!(belief, single.belief);
    assert_eq!(merged_info.shard, "1/1");
    let merged = dir.join("merged");
    write_run(&merged, &merged_info, &rows, &belief).unwrap();
    let csv = |d: &Path| std::fs::read(d.join("trials.csv")).unwrap();
    assert_eq!(csv(&merged), csv(&whole), "trials.csv byte for byte");

    // A shard missing, or given twice, is refused.
    let e = merge(&shard_dirs[..2]).unwrap_err().to_string();
    assert!(e.contains("shards missing: 1/3"), "{e}");
    let twice = [shard_dirs[0].clone(), shard_dirs[0].clone()];
    let e = merge(&twice).unwrap_err().to_string();
    assert!(e.contains("given twice"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn teleop_never_blends_and_oracle_knows_the_goal() {
    let dir = temp_dir("conditions");
    small_scenes(&dir);
    let cfg = small_study(vec![
        Condition::Teleop,
        Condition::Oracle,
        Condition::Static,
    ]);
    let scenes = load_scenes(&dir, cfg.ood_repetitions).unwrap();
    let run = run_study(&cfg, &scenes, Shard::ALL, &|_| {}).unwrap();
    for r in &run.rows {
        match r.condition.as_str() {
            "teleop" => {
                assert_eq!(r.assisted_time_s, 0.0, "{r:?}");
                assert_eq!((r.goal_accuracy, r.assist_inference_ratio), (None, None));
                assert_eq!(r.transitions, 0);
            }
            "oracle" => {
                assert!(r.assisted_time_s > 0.0, "{r:?}");
                assert_eq!((r.goal_accuracy, r.transitions), (None, 0), "{r:?}");
            }
            _ => {
                assert_eq!(r.transitions, 0, "a fixed set is never proposed: {r:?}");
                // Accuracy counts assisted steps only (static never infers by transition), so
                // a trial it never helped in has none; recognition is always judged.
                assert!(r.goal_recognition.is_some(), "{r:?}");
            }
        }
        assert_eq!(r.goals, 1);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each group's median MAP changes per goal in `out/statistics.json` is the median of its
/// trials' values.
fn assert_medians_match(out: &Path, rows: &[goalfilter_eval::TrialRow]) {
    let text = std::fs::read_to_string(out.join("statistics.json")).unwrap();
    let groups: serde_json::Value = serde_json::from_str(&text).unwrap();
    for g in groups.as_array().unwrap() {
        let scenes: Vec<&str> = g["group"]["scenes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap())
            .collect();
        let ours = g["calibration"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["condition"] == "ours")
            .unwrap();
        let mut changes: Vec<f64> = rows
            .iter()
            .filter(|r| r.condition == "ours" && scenes.contains(&r.scene.as_str()))
            .filter_map(|r| r.map_changes_per_goal)
            .collect();
        changes.sort_by(f64::total_cmp);
        let n = changes.len();
        let want = if n % 2 == 1 {
            changes[n / 2]
        } else {
            f64::midpoint(changes[n / 2 - 1], changes[n / 2])
        };
        let got = ours["median_map_changes_per_goal"].as_f64().unwrap();
        assert!(
            (got - want).abs() < 1e-12,
            "{scenes:?}: {got} against {want}"
        );
    }
}

#[test]
fn the_report_has_the_papers_structure_and_every_plot() {
    let dir = temp_dir("report");
    small_scenes(&dir);
    let cfg = small_study(vec![Condition::Teleop, Condition::Casper, Condition::Ours]);
    let scenes = load_scenes(&dir, cfg.ood_repetitions).unwrap();
    let run = run_study(&cfg, &scenes, Shard::ALL, &|_| {}).unwrap();
    let out = dir.join("out");
    let study = info(&cfg, &scenes, Shard::ALL);
    write_run(&out, &study, &run.rows, &run.belief).unwrap();
    let summary = write_report(&out, &study, &run.rows, &run.belief).unwrap();
    // condition × scene × repetition: 3 × (1 + 2).
    assert_eq!(summary.len(), 9);
    let json = serde_json::to_value(&summary).unwrap();
    for key in [
        "condition",
        "scene",
        "repetition",
        "trials",
        "success_rate",
        "success_rate_se",
        "total_time_s",
        "total_time_s_se",
        "control_time_s",
        "control_time_s_se",
        "goal_accuracy",
        "goal_accuracy_se",
        "assist_inference_ratio",
        "assist_inference_ratio_se",
    ] {
        assert!(json[0].get(key).is_some(), "summary lacks {key}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    let headings: Vec<&str> = report.lines().filter(|l| l.starts_with('#')).collect();
    assert_eq!(
        headings,
        [
            "# goalfilter: the simulated user study",
            "## In distribution: kitchen",
            "## Out of distribution: workshop",
            "## Where `ours` does not come out ahead",
            "## Plots",
            "## Per scene and repetition",
        ]
    );
    assert!(report.contains("Produced by `goalfilter eval (test)`"));
    assert!(report.contains("seed 5"));
    assert!(report.contains(
        "| condition | success | total time (s) | control time (s) | goal accuracy | assist/inference |"
    ));
    for c in ["teleop", "casper", "ours"] {
        assert!(report.contains(&format!("\n| {c} | ")), "row of {c}");
    }
    assert!(
        report.contains("repetition 1 | repetition 2 |"),
        "learning curve"
    );
    for plot in [
        "time",
        "success",
        "goal_accuracy",
        "assist_inference",
        "learning",
        "belief",
    ] {
        for ext in ["svg", "png"] {
            let path = out.join(format!("{plot}.{ext}"));
            let size = std::fs::metadata(&path).map_or(0, |m| m.len());
            assert!(size > 1000, "{} is missing or empty", path.display());
        }
        assert!(
            report.contains(&format!("]({plot}.svg)")),
            "{plot} not linked"
        );
    }
    let png = std::fs::read(out.join("time.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_medians_match(&out, &run.rows);
    assert!(report.contains("| median MAP changes per goal |"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn broken_scene_directories_are_refused_with_the_file_named() {
    let dir = temp_dir("broken");
    let e = load_scenes(&dir.join("nowhere"), 3).unwrap_err();
    assert!(e.to_string().contains("cannot read the directory"), "{e}");

    let e = load_scenes(&dir, 3).unwrap_err();
    assert!(matches!(e, EvalError::ScenesDir { .. }));
    assert!(e.to_string().contains("no NAME.scenario.toml"), "{e}");

    std::fs::write(
        dir.join("lab.scenario.toml"),
        "scene = \"lab\"\n[[tasks]]\nname = \"x\"\ngoals = [\"pick(cup)\"]\n",
    )
    .unwrap();
    let e = load_scenes(&dir, 3).unwrap_err().to_string();
    assert!(e.contains("lab.toml is missing"), "{e}");

    std::fs::write(dir.join("lab.toml"), "this is not toml = [").unwrap();
    let e = load_scenes(&dir, 3).unwrap_err().to_string();
    assert!(e.contains("lab.toml:1"), "{e}");

    std::fs::write(dir.join("lab.toml"), builtin_text("kitchen")).unwrap();
    let e = load_scenes(&dir, 3).unwrap_err().to_string();
    assert!(
        e.contains("lab.scenario.toml") && e.contains("kitchen"),
        "{e}"
    );

    std::fs::write(
        dir.join("lab.scenario.toml"),
        "scene = \"kitchen\"\n[[tasks]]\nname = \"x\"\ngoals = [\"juggle(cup)\"]\n",
    )
    .unwrap();
    std::fs::write(dir.join("kitchen.toml"), builtin_text("kitchen")).unwrap();
    let e = load_scenes(&dir, 3).unwrap_err().to_string();
    assert!(e.contains("lab.scenario.toml:"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn told_the_goal_the_oracle_needs_less_control_time_than_ours_in_distribution() {
    let dir = temp_dir("oracle");
    std::fs::write(dir.join("kitchen.toml"), builtin_text("kitchen")).unwrap();
    std::fs::write(
        dir.join("kitchen.scenario.toml"),
        "scene = \"kitchen\"\n[[tasks]]\nname = \"make a snack\"\n\
         goals = [\"open(oven)\", \"pick(bread)\", \"place(bread, oven)\", \"close(oven)\"]\n",
    )
    .unwrap();
    let cfg = StudyConfig {
        participants: 3,
        seed: 1,
        conditions: vec![Condition::Oracle, Condition::Ours],
        ..StudyConfig::default()
    };
    let scenes = load_scenes(&dir, 1).unwrap();
    let run = run_study(&cfg, &scenes, Shard::ALL, &|_| {}).unwrap();
    let sum = |c: &str, f: fn(&goalfilter_eval::TrialRow) -> f64| -> f64 {
        run.rows.iter().filter(|r| r.condition == c).map(f).sum()
    };
    let control = |r: &goalfilter_eval::TrialRow| r.control_time_s;
    let success = |r: &goalfilter_eval::TrialRow| f64::from(u8::from(r.success));
    assert!(
        sum("oracle", control) < sum("ours", control),
        "control time: oracle {} s, ours {} s",
        sum("oracle", control),
        sum("ours", control)
    );
    // Measured: oracle 2 of 3, ours 3 of 3 — the third participant, the slowest, runs out of
    // time under the oracle's stronger blending (7 of 8 against 8 of 8 with eight participants).
    assert!(
        sum("oracle", success) + 1.0 >= sum("ours", success),
        "successes: oracle {}, ours {}",
        sum("oracle", success),
        sum("ours", success)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
