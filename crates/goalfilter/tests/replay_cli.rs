//! `demo --record` and `replay`: a recorded session, in virtual or in real time, replays to the
//! same commands bit for bit and the same study figures; a damaged log is refused with its file
//! and line.

use std::path::Path;
use std::process::{Command, Output};

fn goalfilter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(args)
        .output()
        .unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn record_and_replay(log: &Path, demo_args: &[&str]) -> (serde_json::Value, serde_json::Value) {
    let log_arg = log.to_str().unwrap();
    let mut args = vec!["demo", "--json", "--record", log_arg];
    args.extend_from_slice(demo_args);
    let recorded = json(&goalfilter(&args));
    let replayed = json(&goalfilter(&["replay", log_arg, "--json"]));
    (recorded, replayed)
}

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("goalfilter-replay-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_virtual_session_replays_to_the_same_commands_and_figures() {
    let log = dir().join("virtual.jsonl");
    let (recorded, replayed) = record_and_replay(&log, &["--fast"]);
    let n = replayed["commands_recorded"].as_u64().unwrap();
    assert!(n > 1000, "{replayed}");
    assert_eq!(replayed["commands_identical"], n, "{replayed}");
    assert_eq!(replayed["commands_replayed"], n, "{replayed}");
    assert_eq!(replayed["inputs_out_of_step"], 0);
    for field in [
        "success",
        "total_time_s",
        "control_time_s",
        "goal_accuracy",
        "assisted_time_s",
        "goals_completed",
        "goals_recognised",
        "goals_rejected",
        "transitions",
        "steps",
    ] {
        assert_eq!(recorded[field], replayed[field], "{field}");
    }
}

#[test]
fn a_real_time_session_replays_to_the_same_commands() {
    // Answers arrive when the worker threads finish; the log says at which step.
    let log = dir().join("real-time.jsonl");
    let (recorded, replayed) = record_and_replay(&log, &["--seconds", "3"]);
    assert_eq!(recorded["steps"], 300);
    assert_eq!(replayed["commands_identical"], 300, "{replayed}");
    assert_eq!(recorded["transitions"], replayed["transitions"]);
    assert_eq!(recorded["control_time_s"], replayed["control_time_s"]);
}

#[test]
fn damaged_logs_are_refused_with_their_file_and_line() {
    let d = dir();
    let good = d.join("good.jsonl");
    json(&goalfilter(&[
        "demo",
        "--fast",
        "--json",
        "--seconds",
        "2",
        "--record",
        good.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&good).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let cases = [
        (
            "garbled.jsonl",
            format!("{}\n{}\n{{oops\n", lines[0], lines[1]),
            "garbled.jsonl:3",
        ),
        (
            "cut.jsonl",
            lines[..lines.len() - 1].join("\n"),
            "cut short",
        ),
        (
            "not-a-log.jsonl",
            "{\"kind\": \"end\", \"success\": true, \"goals_done\": 1, \"dropped\": 0}\n"
                .to_owned(),
            "not-a-log.jsonl:1: expected the header",
        ),
    ];
    for (name, body, expect) in cases {
        let path = d.join(name);
        std::fs::write(&path, body).unwrap();
        let out = goalfilter(&["replay", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(expect), "{name}: {stderr}");
    }
}
