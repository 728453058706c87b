//! `goalfilter demo --fast --json` as CI runs it: the simulated operator finishes the kitchen's
//! first task in virtual time, in both conditions, and the summary carries the study's fields;
//! and a live demo driven over UDP by another program.

use std::net::UdpSocket;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn demo(args: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(["demo", "--fast", "--json"])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn a_fast_demo_reports_the_studys_figures_for_both_conditions() {
    let ours = demo(&[]);
    for field in [
        "success",
        "total_time_s",
        "control_time_s",
        "goal_accuracy",
        "assist_inference_ratio",
        "goals_completed",
        "tick_p99_us",
        "deadline_misses",
    ] {
        assert!(ours.get(field).is_some(), "no {field} in {ours}");
    }
    assert_eq!(ours["success"], true, "{ours}");
    assert!(ours["goals_completed"].as_u64().unwrap() >= 4, "{ours}");
    assert!(ours["assisted_time_s"].as_f64().unwrap() > 0.0, "{ours}");
    assert_eq!(ours["deadline_misses"], 0, "virtual time is never late");
    let teleop = demo(&["--condition", "teleop"]);
    assert_eq!(teleop["success"], true, "{teleop}");
    assert_eq!(teleop["assisted_time_s"], 0.0);
    assert!(teleop["goal_accuracy"].is_null());
}

#[test]
fn bad_arguments_are_named() {
    for (args, expect) in [
        (
            &["--condition", "saps"][..],
            "--condition \"saps\": expected one of ours, teleop, static, casper, oracle",
        ),
        (&["--user", "keyboard"], "a person drives in real time"),
        (
            &["--user", "joystick"],
            "--user \"joystick\": expected simulated, keyboard, gamepad, ros2-joy, udp or udp:ADDR",
        ),
        (&["--robot", "ur5"], "--robot \"ur5\": expected sim or ros2"),
        (
            &["--robot", "ros2"],
            "--user simulated: the simulated operator drives the built-in simulator",
        ),
        (
            &["--robot", "ros2", "--user", "ros2-joy"],
            "--user ros2-joy: a person drives in real time",
        ),
        (
            &["--user", "ros2-joy"],
            "--user ros2-joy reads the joystick over ROS 2",
        ),
        (
            &["--scene", "moon"],
            "\"moon\" is neither a file nor a built-in scene",
        ),
        (&["--rate-hz", "0"], "--rate-hz 0"),
        // Issue 15: a negative number reaches the check (it was "unexpected argument '-5'"),
        // and more tasks than the scenario has is an error (it silently meant all).
        (
            &["--seconds", "-5"],
            "--seconds -5: expected a positive number",
        ),
        (
            &["--tasks", "99"],
            "--tasks 99: the kitchen scenario has 4 tasks",
        ),
        (
            &["--user", "udp"],
            "--user udp: a person drives in real time",
        ),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
            .args(["demo", "--fast"])
            .args(args)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(expect), "{args:?}: {stderr}");
    }
}

#[test]
fn the_config_file_chooses_the_arm_and_the_flag_wins() {
    let dir = std::env::temp_dir().join(format!("goalfilter-robot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("lab.toml");
    std::fs::write(&file, "[runtime]\nrobot = \"ros2\"\n").unwrap();
    let demo = |extra: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
            .args(["demo", "--fast", "--json", "--compare", "0", "--config"])
            .arg(&file)
            .args(extra)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    // The file says ros2: the simulated operator cannot drive it.
    let (code, stderr) = demo(&[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("with --robot ros2 use ros2-joy"),
        "{stderr}"
    );
    // --robot sim wins over the file.
    let (code, stderr) = demo(&["--robot", "sim"]);
    assert_eq!(code, Some(0), "{stderr}");
    std::fs::write(&file, "[runtime]\nrobot = \"ur5\"\n").unwrap();
    let (code, stderr) = demo(&[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("runtime.robot = \"ur5\": expected sim or ros2"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn another_program_drives_the_arm_over_udp_and_ends_the_session() {
    // A free port: bound, read and released (another process could take it in between).
    let addr = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap();
    let bad = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(["demo", "--json", "--user", "udp:nowhere"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--user udp:nowhere: expected"));

    let demo = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(["demo", "--json", "--compare", "0", "--seconds", "30"])
        .args(["--user", &format!("udp:{addr}")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Push +x at 100 Hz for 5 s (datagrams sent before the demo listens are lost), one broken
    // datagram among them, then quit until the demo is gone.
    let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
    let started = Instant::now();
    let mut seq = 0u64;
    while started.elapsed() < Duration::from_secs(5) {
        seq += 1;
        let text = if seq == 50 {
            r#"{"linear_m_per_s": [0.1, 0, 0], "gripper": "ajar"}"#.to_owned()
        } else {
            format!(r#"{{"seq": {seq}, "linear_m_per_s": [0.1, 0, 0], "gripper": "open"}}"#)
        };
        sender.send_to(text.as_bytes(), addr).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    // A quiet second before the quit: the sender stops, the session goes on.
    std::thread::sleep(Duration::from_secs(1));
    let mut demo = demo;
    while demo.try_wait().unwrap().is_none() && started.elapsed() < Duration::from_mins(1) {
        let quit = br#"{"quit": true}"#;
        sender.send_to(quit, addr).unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    let out = demo.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let total = summary["total_time_s"].as_f64().unwrap();
    let control = summary["control_time_s"].as_f64().unwrap();
    assert!(total < 29.0, "quit ended the session: {summary}");
    assert!(control > 1.0, "the datagrams drove the arm: {summary}");
    // Issue 15: the sender quit; the device cannot tell whether tasks were done, so this is no
    // "success" (it was), and the quiet second before the quit is not control time.
    assert_eq!(summary["ended"], "device_finished", "{summary}");
    assert_eq!(summary["success"], false, "{summary}");
    assert!(control < total - 0.5, "{summary}");
    assert!(
        stderr.contains("unknown variant `ajar`"),
        "the broken datagram is named: {stderr}"
    );
}

/// Issue 15: the temporary library of a demo without `--library` is removed at the end, also
/// when skills were learnt into it (it was left in the temporary directory).
#[test]
fn the_temporary_library_is_removed_even_when_skills_were_learnt() {
    let out = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(["demo", "--fast", "--scene", "workshop", "--compare", "0"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let path = stderr
        .split("skill library ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .unwrap_or_else(|| panic!("no library named in {stderr}"));
    assert!(path.ends_with(".sqlite"), "{path}");
    assert!(
        !std::path::Path::new(path).exists(),
        "{path} was left behind"
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let learnt = stdout.contains("learnt") && !stdout.contains(" 0 skill versions learnt");
    assert!(
        !learnt || stderr.contains("went with it"),
        "learnt skills should be mentioned:\n{stdout}\n{stderr}"
    );
}

/// Issue 15: the status line rewrites itself with carriage returns only on a terminal; into a
/// pipe or a log a live demo writes none (it wrote 12 KB per 15 s).
#[test]
fn a_live_demo_writes_no_status_line_when_stderr_is_not_a_terminal() {
    let out = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(["demo", "--seconds", "1.5", "--compare", "0"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        !stderr.contains("t   0.") && !stderr.contains("MAP "),
        "{stderr}"
    );
    assert!(stderr.len() < 2000, "{} bytes: {stderr}", stderr.len());
}
