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
        "plans_corrected",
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
    // Three seconds of the person's, after the steps that waited for the first goal set.
    assert!(recorded["steps"].as_u64().unwrap() >= 300, "{recorded}");
    assert_eq!(replayed["commands_recorded"], 300, "{replayed}");
    assert_eq!(replayed["commands_identical"], 300, "{replayed}");
    assert_eq!(recorded["steps"], replayed["steps"]);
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
            format!("{}\n{}\n{{oops\n{}\n", lines[0], lines[1], lines[2]),
            "garbled.jsonl:3",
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

/// Issue 15: a record cut by a crash (no end entry, perhaps half a last line) replays what it
/// holds and says where it stops; before, `replay` refused it.
#[test]
fn a_record_cut_short_replays_what_it_holds_and_says_where_it_stops() {
    let d = dir();
    let good = d.join("whole.jsonl");
    json(&goalfilter(&[
        "demo",
        "--fast",
        "--json",
        "--seconds",
        "3",
        "--record",
        good.to_str().unwrap(),
    ]));
    let text = std::fs::read_to_string(&good).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let keep = lines.len() * 2 / 3;
    let half = &lines[keep][..lines[keep].len() / 2];
    for (name, body, says) in [
        (
            "no-end.jsonl",
            lines[..keep].join("\n") + "\n",
            format!("no-end.jsonl:{keep}: the record ends there without its end entry"),
        ),
        (
            "half-line.jsonl",
            lines[..keep].join("\n") + "\n" + half,
            format!("half-line.jsonl:{}: the last line is cut off", keep + 1),
        ),
    ] {
        let path = d.join(name);
        std::fs::write(&path, body).unwrap();
        let out = goalfilter(&["replay", path.to_str().unwrap(), "--json"]);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(stderr.contains(&says), "{name}: {stderr}");
        let replayed = json(&out);
        let n = replayed["commands_recorded"].as_u64().unwrap();
        assert!(n > 50, "{name}: {replayed}");
        assert_eq!(replayed["commands_identical"], n, "{name}: {replayed}");
    }
}

/// Issue 15: SIGINT (Ctrl-C) during a live recorded session ends it cleanly: the summary is
/// printed, the record gets its end entry and replays whole. Before, the process died at once
/// with the record cut mid-line.
#[cfg(unix)]
#[test]
fn ctrl_c_ends_a_live_session_cleanly_with_its_record_and_summary() {
    use std::time::{Duration, Instant};
    let log = dir().join("interrupted.jsonl");
    let mut child = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args([
            "demo",
            "--json",
            "--seconds",
            "60",
            "--compare",
            "0",
            "--record",
        ])
        .arg(&log)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the session is running (the record has grown past its header).
    let started = Instant::now();
    while std::fs::read_to_string(&log).map_or(0, |t| t.lines().count()) < 50 {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the demo did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(1500));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let deadline = Instant::now() + Duration::from_secs(30);
    while child.try_wait().unwrap().is_none() {
        assert!(
            Instant::now() < deadline,
            "the demo did not end after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let summary = json(&out);
    assert_eq!(summary["ended"], "interrupted", "{summary}");
    assert_eq!(summary["success"], false);
    let t = summary["total_time_s"].as_f64().unwrap();
    assert!(t > 1.0 && t < 50.0, "{summary}");
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(
        text.lines().last().unwrap().contains("\"kind\":\"end\""),
        "the record ends with its end entry"
    );
    let replay = goalfilter(&["replay", log.to_str().unwrap(), "--json"]);
    let stderr = String::from_utf8_lossy(&replay.stderr).into_owned();
    assert!(!stderr.contains("cut"), "{stderr}");
    let replayed = json(&replay);
    assert_eq!(
        replayed["commands_identical"], replayed["commands_recorded"],
        "{replayed}"
    );
}
