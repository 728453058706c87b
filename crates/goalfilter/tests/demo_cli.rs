//! `goalfilter demo --fast --json` as CI runs it: the simulated operator finishes the kitchen's
//! first task in virtual time, in both conditions, and the summary carries the study's fields.

use std::process::Command;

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
            "--user \"joystick\": expected simulated, keyboard or gamepad",
        ),
        (
            &["--scene", "moon"],
            "\"moon\" is neither a file nor a built-in scene",
        ),
        (&["--rate-hz", "0"], "--rate-hz 0"),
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
