//! `goalfilter eval` from the command line: a small study with --json, two shards merged into
//! the same trials.csv as one run, and bad arguments named.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("goalfilter-eval-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The storage scene with one one-goal task.
fn scenes(dir: &Path) -> PathBuf {
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    std::fs::copy(root.join("storage.toml"), scenes.join("storage.toml")).unwrap();
    std::fs::write(
        scenes.join("storage.scenario.toml"),
        "scene = \"storage\"\n[[tasks]]\nname = \"lights\"\ngoals = [\"press(light_switch)\"]\n",
    )
    .unwrap();
    scenes
}

fn eval(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .arg("eval")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_small_study_prints_its_summary_and_shards_merge_into_the_same_trials() {
    let dir = temp_dir("study");
    let scenes = scenes(&dir);
    let scenes = scenes.to_str().unwrap();
    let common = [
        "--scenes",
        scenes,
        "--participants",
        "3",
        "--conditions",
        "teleop,ours",
    ];
    let whole = dir.join("whole");
    let out = eval(&[&["--out", whole.to_str().unwrap(), "--json"][..], &common].concat());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = summary.as_array().unwrap();
    assert_eq!(rows.len(), 2, "teleop and ours in one scene");
    for r in rows {
        assert_eq!(r["scene"], "storage");
        assert_eq!(r["trials"], 3);
        assert!(r["total_time_s"].as_f64().unwrap() > 0.0);
        assert!(r.get("control_time_s_se").is_some());
    }
    for file in [
        "trials.csv",
        "summary.json",
        "statistics.json",
        "report.md",
        "time.png",
    ] {
        assert!(whole.join(file).is_file(), "{file}");
    }
    let report = std::fs::read_to_string(whole.join("report.md")).unwrap();
    assert!(
        report.contains("Produced by `goalfilter eval --out"),
        "the command"
    );

    let mut shards = Vec::new();
    for i in 1..=2 {
        let d = dir.join(format!("shard{i}"));
        let shard = format!("{i}/2");
        let out = eval(
            &[
                &["--out", d.to_str().unwrap(), "--shard", &shard][..],
                &common,
            ]
            .concat(),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!d.join("report.md").exists(), "a shard writes no report");
        shards.push(d);
    }
    let merged = dir.join("merged");
    let out = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(["eval", "merge"])
        .args(&shards)
        .args(["--out", merged.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = |d: &Path| std::fs::read(d.join("trials.csv")).unwrap();
    assert_eq!(csv(&merged), csv(&whole));
    assert!(merged.join("report.md").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_are_named() {
    let dir = temp_dir("bad");
    let out_dir = dir.join("out");
    let out_dir = out_dir.to_str().unwrap();
    for (args, expect) in [
        (&[][..], "--out DIR is required"),
        (
            &["--out", out_dir, "--conditions", "ours,saps"][..],
            "unknown condition \"saps\"",
        ),
        (
            &["--out", out_dir, "--shard", "3/2"][..],
            "expected I/N with 1 ≤ I ≤ N",
        ),
        (
            &["--out", out_dir, "--participants", "0"][..],
            "participants: expected at least 1",
        ),
        (
            &["--out", out_dir, "--conditions", "ours,ours"][..],
            "ours is named twice",
        ),
        (
            &["--out", out_dir, "--scenes", "/nonexistent/scenes"][..],
            "/nonexistent/scenes: cannot read",
        ),
    ] {
        let out = eval(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(expect), "{args:?}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
