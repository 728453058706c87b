//! `goalfilter skills …` as a user runs it: a new library from the starter scripts, listed with
//! versions; a demonstration in the out-of-distribution workshop adds a skill; export, import,
//! and a bad import that is refused with exit status 2 and changes nothing.

use std::path::Path;
use std::process::{Command, Output};

fn goalfilter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(args)
        .env_remove("GOALFILTER_LIBRARY")
        .output()
        .unwrap()
}

fn ok_json(args: &[&str]) -> serde_json::Value {
    let out = goalfilter(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn list(library: &Path) -> Vec<(String, u64, String)> {
    let rows = ok_json(&[
        "skills",
        "list",
        "--json",
        "--library",
        library.to_str().unwrap(),
    ]);
    rows.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["label"].as_str().unwrap().to_owned(),
                r["version"].as_u64().unwrap(),
                r["provenance"].as_str().unwrap().to_owned(),
            )
        })
        .collect()
}

#[test]
fn init_list_learn_export_import() {
    let dir = std::env::temp_dir().join(format!("goalfilter-skills-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let lib = dir.join("skills.sqlite");
    let lib_s = lib.to_str().unwrap();
    ok_json(&["skills", "init", "--json", "--library", lib_s]);
    let skills = list(&lib);
    assert_eq!(skills.len(), goalfilter_skills::STARTER_SKILLS.len());
    assert!(skills.iter().all(|(_, v, p)| *v == 1 && p == "starter"));
    assert!(skills.iter().any(|(l, _, _)| l == "open(hinged)"));
    // A second init is refused and changes nothing.
    let again = goalfilter(&["skills", "init", "--library", lib_s]);
    assert_eq!(again.status.code(), Some(2));
    assert_eq!(list(&lib).len(), goalfilter_skills::STARTER_SKILLS.len());

    let learnt = ok_json(&[
        "skills",
        "learn",
        "--scene",
        "workshop",
        "--goal",
        "push(toy_car)",
        "--json",
        "--library",
        lib_s,
    ]);
    assert_eq!(learnt["provenance"], "demonstration");
    assert!(
        learnt["source"]
            .as_str()
            .unwrap()
            .contains("move_to(anchor,")
    );
    let skills = list(&lib);
    assert!(skills.contains(&("push(toy_car)".to_owned(), 1, "demonstration".to_owned())));

    let export = dir.join("export.json");
    let out = goalfilter(&[
        "skills",
        "export",
        "--library",
        lib_s,
        "--out",
        export.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let copy = dir.join("copy.sqlite");
    let report = ok_json(&[
        "skills",
        "import",
        export.to_str().unwrap(),
        "--json",
        "--library",
        copy.to_str().unwrap(),
    ]);
    let starters = goalfilter_skills::STARTER_SKILLS.len();
    assert_eq!(report["versions_added"], starters + 1);
    assert_eq!(list(&copy), list(&lib));

    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"format": "goalfilter-skill-library", "schema_version": 1, "skills": [{"label": "open(oven)"}]}"#).unwrap();
    let out = goalfilter(&[
        "skills",
        "import",
        bad.to_str().unwrap(),
        "--library",
        lib_s,
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("bad.json") && stderr.contains("missing field"),
        "{stderr}"
    );
    assert_eq!(list(&lib).len(), starters + 1);
    // Importing a bad file into a library that does not exist yet creates nothing.
    let never = dir.join("never.sqlite");
    let out = goalfilter(&[
        "skills",
        "import",
        bad.to_str().unwrap(),
        "--library",
        never.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(!never.exists());

    let rm = goalfilter(&["skills", "rm", "push(toy_car)", "--library", lib_s]);
    assert!(rm.status.success());
    assert_eq!(list(&lib).len(), goalfilter_skills::STARTER_SKILLS.len());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 15: `skills show 'open(oven)'`, the help's own example, works on a fresh library with
/// a scene (resolved as retrieval does) and says what to do without one; `skills api` prints
/// the primitive API; `skills try` names the ids a scene has when the goal names another.
#[test]
fn show_resolves_a_goal_api_prints_the_primitives_and_try_names_valid_ids() {
    let dir = std::env::temp_dir().join(format!("goalfilter-show-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let lib = dir.join("skills.sqlite");
    let lib_s = lib.to_str().unwrap();
    assert!(
        goalfilter(&["skills", "init", "--library", lib_s])
            .status
            .success()
    );
    let out = goalfilter(&[
        "skills",
        "show",
        "open(oven)",
        "--scene",
        "kitchen",
        "--library",
        lib_s,
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("open(oven) is served by open(hinged)"),
        "{stdout}"
    );
    assert!(stdout.contains("open(hinged) v1 (starter)"), "{stdout}");
    let out = goalfilter(&["skills", "show", "open(oven)", "--library", lib_s]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("open(hinged)") && stderr.contains("--scene"),
        "{stderr}"
    );
    let out = goalfilter(&["skills", "api"]);
    assert!(out.status.success());
    let api = String::from_utf8_lossy(&out.stdout);
    for name in ["move_to(frame", "rotate_about", "decline(", "objects()"] {
        assert!(api.contains(name), "{name} not in {api}");
    }
    let out = goalfilter(&[
        "skills",
        "try",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../skills/open_hinged.luau"),
        "--scene",
        "kitchen",
        "--goal",
        "open(ovn)",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no object \"ovn\"") && stderr.contains("oven, microwave"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Output into a pipe that closes early (`| head -1`) ends the process quietly; it panicked
/// with "failed printing to stdout: Broken pipe".
#[cfg(unix)]
#[test]
fn output_into_a_closed_pipe_ends_quietly() {
    use std::io::Read as _;
    let mut child = Command::new(env!("CARGO_BIN_EXE_goalfilter"))
        .args(["skills", "api"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let _ = child.wait().unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
}
