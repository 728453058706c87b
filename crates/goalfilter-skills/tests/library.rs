//! The library: versions and parents, retrieval order, run statistics, the writer's refusal log,
//! export/import (and bad imports changing nothing), and files that are not libraries.

use goalfilter_core::Goal;
use goalfilter_skills::{
    Budget, Demonstration, FixedWriter, Match, NewVersion, Provenance, SkillError, SkillLibrary,
    SkillRunner, SkillScene, WriteRequest, learn, load_starter_skills,
};

fn version<'a>(label: &'a str, kind: &'a str, source: &'a str, at: i64) -> NewVersion<'a> {
    NewVersion {
        label,
        object_kind: kind,
        provenance: Provenance::Demonstration,
        source,
        demonstration: None,
        note: "",
        created_unix_ms: at,
    }
}

fn goal(s: &str) -> Goal {
    s.parse().unwrap()
}

#[test]
fn every_save_is_a_new_version_with_its_parent() {
    let mut lib = SkillLibrary::in_memory().unwrap();
    assert_eq!(
        lib.save(&version("open(oven)", "hinged", "-- a", 10))
            .unwrap(),
        1
    );
    assert_eq!(
        lib.save(&version("open(oven)", "hinged", "-- b", 20))
            .unwrap(),
        2
    );
    let history = lib.history("open(oven)").unwrap();
    assert_eq!(history.len(), 2);
    assert_eq!((history[0].parent, history[1].parent), (None, Some(1)));
    assert_eq!(history[1].source, "-- b");
    assert_eq!(lib.head("open(oven)").unwrap().unwrap().version, 2);
    // Labels are stored canonically and must be goals.
    assert_eq!(
        lib.save(&version(" Open( Oven ) ", "hinged", "-- c", 30))
            .unwrap(),
        3
    );
    assert!(matches!(
        lib.save(&version("open oven", "hinged", "-- d", 40)),
        Err(SkillError::Library { .. })
    ));
    assert!(
        lib.save(&version("open(oven)", "hinged", "  ", 40))
            .is_err()
    );
    assert_eq!(lib.history("open(oven)").unwrap().len(), 3);
}

#[test]
fn retrieval_is_exact_label_then_action_and_kind_then_none() {
    let mut lib = SkillLibrary::in_memory().unwrap();
    lib.save(&version("open(oven)", "hinged", "-- oven", 10))
        .unwrap();
    lib.save(&version("open(cabinet)", "hinged", "-- cabinet", 20))
        .unwrap();
    lib.save(&version("pick(graspable)", "graspable", "-- pick", 5))
        .unwrap();
    let exact = lib
        .retrieve(&goal("open(oven)"), &["hinged"])
        .unwrap()
        .unwrap();
    assert_eq!(
        (exact.matched, exact.version.source.as_str()),
        (Match::Exact, "-- oven")
    );
    // Same action and kind: the most recently changed.
    let kind = lib
        .retrieve(&goal("open(microwave)"), &["hinged"])
        .unwrap()
        .unwrap();
    assert_eq!(
        (kind.matched, kind.key.label.as_str()),
        (Match::Kind, "open(cabinet)")
    );
    // The object's kinds are tried in order.
    let sponge = lib
        .retrieve(&goal("pick(sponge)"), &["wiper", "graspable"])
        .unwrap();
    assert_eq!(sponge.unwrap().key.label, "pick(graspable)");
    assert!(
        lib.retrieve(&goal("open(drawer)"), &["sliding"])
            .unwrap()
            .is_none()
    );
    assert!(
        lib.retrieve(&goal("close(oven)"), &["hinged"])
            .unwrap()
            .is_none()
    );
    assert!(lib.remove("open(oven)").unwrap());
    assert!(!lib.remove("open(oven)").unwrap());
    let after = lib
        .retrieve(&goal("open(oven)"), &["hinged"])
        .unwrap()
        .unwrap();
    assert_eq!(after.matched, Match::Kind);
}

#[test]
fn runs_and_failures_are_counted_against_the_version() {
    let mut lib = SkillLibrary::in_memory().unwrap();
    lib.save(&version("open(oven)", "hinged", "-- a", 10))
        .unwrap();
    lib.save(&version("open(oven)", "hinged", "-- b", 20))
        .unwrap();
    lib.record_run("open(oven)", 2, Ok(()), 30).unwrap();
    lib.record_run("open(oven)", 2, Err("stopped after 50ms"), 40)
        .unwrap();
    lib.record_run("open(oven)", 1, Ok(()), 50).unwrap();
    let h = lib.history("open(oven)").unwrap();
    assert_eq!((h[0].stats.runs, h[0].stats.failures), (1, 0));
    assert_eq!((h[1].stats.runs, h[1].stats.failures), (2, 1));
    assert_eq!(h[1].stats.last_error.as_deref(), Some("stopped after 50ms"));
    let events = lib.events("open(oven)").unwrap();
    assert_eq!(events.len(), 1);
    assert_eq!(
        (events[0].version, events[0].kind.as_str()),
        (Some(2), "run failed")
    );
    assert!(lib.record_run("open(oven)", 9, Ok(()), 60).is_err());
}

#[test]
fn a_written_script_that_fails_its_dry_run_is_refused_and_logged() {
    let mut lib = SkillLibrary::in_memory().unwrap();
    lib.save(&version(
        "open(oven)",
        "hinged",
        "move_to('world', 0, 0, 0)",
        10,
    ))
    .unwrap();
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let demo = Demonstration {
        goal: "open(oven)".into(),
        anchor: "oven".into(),
        waypoints: Vec::new(),
    };
    let g = goal("open(oven)");
    let scene = SkillScene::default();
    let request = WriteRequest {
        goal: &g,
        demonstration: &demo,
        previous: None,
        scene: &scene,
    };
    let mut broken = FixedWriter::new("while true do end");
    let e = learn(&mut lib, &mut broken, &runner, &request, "hinged", 20).unwrap_err();
    assert!(e.to_string().contains("dry run"), "{e}");
    assert_eq!(
        lib.history("open(oven)").unwrap().len(),
        1,
        "the previous version stays"
    );
    let events = lib.events("open(oven)").unwrap();
    assert_eq!(
        (events[0].kind.as_str(), events[0].version),
        ("writer refused", Some(1))
    );
    let mut good = FixedWriter::new("move_to('world', 0.1, 0, 0.2)");
    assert_eq!(
        learn(&mut lib, &mut good, &runner, &request, "hinged", 30).unwrap(),
        2
    );
    let head = lib.head("open(oven)").unwrap().unwrap();
    assert_eq!(head.demonstration.as_ref(), Some(&demo));
    // Issue 15: refining another label's skill (found by kind) says so in the new version.
    let starter = "move_to('world', 0.2, 0, 0.2)";
    let across = WriteRequest {
        goal: &goal("open(microwave)"),
        demonstration: &demo,
        previous: Some(goalfilter_skills::Previous {
            label: "open(hinged)",
            version: 3,
            source: starter,
        }),
        scene: &scene,
    };
    assert_eq!(
        learn(&mut lib, &mut good, &runner, &across, "hinged", 40).unwrap(),
        1
    );
    let v1 = lib.head("open(microwave)").unwrap().unwrap();
    assert_eq!(v1.parent, None);
    assert!(
        v1.note
            .starts_with("refines open(hinged) v3 (another skill"),
        "{}",
        v1.note
    );
}

#[test]
fn export_and_import_carry_every_version() {
    let mut a = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut a, 1).unwrap();
    a.save(&version("open(hinged)", "hinged", "-- refined", 2))
        .unwrap();
    let text = serde_json::to_string(&a.export().unwrap()).unwrap();
    let mut b = SkillLibrary::in_memory().unwrap();
    let report = b.import_json("a.json", &text).unwrap();
    let n = goalfilter_skills::STARTER_SKILLS.len();
    assert_eq!((report.skills_added, report.versions_added), (n, n + 1));
    let h = b.history("open(hinged)").unwrap();
    assert_eq!((h.len(), h[1].parent), (2, Some(1)));
    assert!(h[1].note.contains("imported from a.json"), "{}", h[1].note);
    // Importing again adds nothing: the scripts are already there.
    let again = b.import_json("a.json", &text).unwrap();
    assert_eq!((again.versions_added, again.versions_skipped), (0, n + 1));
    // Into a library with its own history: appended after the head, parents mapped.
    let mut c = SkillLibrary::in_memory().unwrap();
    c.save(&version("open(hinged)", "hinged", "-- c's own", 0))
        .unwrap();
    c.import_json("a.json", &text).unwrap();
    let h = c.history("open(hinged)").unwrap();
    assert_eq!(h.len(), 3);
    assert_eq!((h[1].parent, h[2].parent), (None, Some(2)));
}

#[test]
fn bad_imports_are_refused_and_change_nothing() {
    let mut lib = SkillLibrary::in_memory().unwrap();
    load_starter_skills(&mut lib, 1).unwrap();
    let before = lib.export().unwrap();
    let good = serde_json::to_value(&before).unwrap();
    let mut cases: Vec<(&str, String)> = vec![
        ("not JSON", "{\"format\": ".to_owned()),
        (
            "format",
            "{\"schema_version\": 1, \"skills\": []}".to_owned(),
        ),
        (
            "schema_version: expected 1, found 7",
            "{\"format\": \"goalfilter-skill-library\", \"schema_version\": 7, \"skills\": []}"
                .to_owned(),
        ),
    ];
    let mut bad_parent = good.clone();
    bad_parent["skills"][3]["versions"][0]["parent"] = serde_json::json!(4);
    cases.push(("skills[3].versions[0].parent", bad_parent.to_string()));
    let mut bad_label = good.clone();
    bad_label["skills"][0]["label"] = serde_json::json!("open oven");
    cases.push(("skills[0].label", bad_label.to_string()));
    let mut unknown = good.clone();
    unknown["skills"][1]["versions"][0]["colour"] = serde_json::json!("red");
    cases.push(("colour", unknown.to_string()));
    let mut late_error = good.clone();
    late_error["skills"][9]["versions"][0]["source"] = serde_json::json!(" ");
    late_error["skills"][0]["label"] = serde_json::json!("close(new_thing)");
    cases.push(("skills[9].versions[0].source", late_error.to_string()));
    // Issue 15: a script that does not compile refuses the whole file, naming the skill (it was
    // imported, and failed at every run after).
    let mut broken = good.clone();
    broken["skills"][0]["label"] = serde_json::json!("close(new_thing)");
    broken["skills"][9]["versions"][0]["source"] = serde_json::json!("local x = (");
    let broken_label = good["skills"][9]["label"].as_str().unwrap().to_owned();
    let broken_expect = format!("skill {broken_label} v1 does not compile");
    cases.push((&broken_expect, broken.to_string()));
    for (expect, text) in cases {
        let e = lib.import_json("bad.json", &text).unwrap_err();
        let message = e.to_string();
        assert!(matches!(e, SkillError::Import { .. }), "{message}");
        assert!(
            message.contains(expect) && message.contains("bad.json"),
            "{message}"
        );
        assert_eq!(lib.export().unwrap(), before, "after {expect}");
    }
}

#[test]
fn files_that_are_not_libraries_are_named_in_the_error() {
    let dir = std::env::temp_dir().join(format!("goalfilter-lib-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = dir.join("notes.sqlite");
    std::fs::write(&text, "these are my notes, not a database\n".repeat(100)).unwrap();
    let e = SkillLibrary::open(&text).unwrap_err().to_string();
    assert!(
        e.contains("notes.sqlite") && e.contains("not an SQLite database"),
        "{e}"
    );
    assert_eq!(
        std::fs::read_to_string(&text).unwrap(),
        "these are my notes, not a database\n".repeat(100),
        "the file is untouched"
    );
    let other = dir.join("other.sqlite");
    let _ = std::fs::remove_file(&other);
    rusqlite::Connection::open(&other)
        .unwrap()
        .execute_batch("CREATE TABLE t (x INTEGER)")
        .unwrap();
    let e = SkillLibrary::open(&other).unwrap_err().to_string();
    assert!(e.contains("not a goalfilter skill library"), "{e}");
    let newer = dir.join("newer.sqlite");
    let _ = std::fs::remove_file(&newer);
    drop(SkillLibrary::open(&newer).unwrap());
    rusqlite::Connection::open(&newer)
        .unwrap()
        .execute(
            "UPDATE meta SET value = '9' WHERE key = 'schema_version'",
            [],
        )
        .unwrap();
    let e = SkillLibrary::open(&newer).unwrap_err().to_string();
    assert!(e.contains("schema version 9"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_scratch_library_keeps_its_versions_for_the_next_open_and_is_checked_as_any() {
    let dir = std::env::temp_dir().join(format!("goalfilter-scratch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("chain.sqlite");
    let _ = std::fs::remove_file(&path);
    {
        let mut lib = SkillLibrary::open_scratch(&path).unwrap();
        lib.save(&version("pick(cup)", "rigid", "-- a", 10))
            .unwrap();
    }
    // What one trial saved, the next trial's open finds (the study's chains rely on it).
    let lib = SkillLibrary::open_scratch(&path).unwrap();
    assert_eq!(lib.head("pick(cup)").unwrap().unwrap().source, "-- a");
    drop(lib);
    let text = dir.join("notes.sqlite");
    std::fs::write(&text, "not a database\n".repeat(100)).unwrap();
    let e = SkillLibrary::open_scratch(&text).unwrap_err().to_string();
    assert!(e.contains("notes.sqlite"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
