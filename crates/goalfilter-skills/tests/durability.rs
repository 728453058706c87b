//! Durability: a child process saves skill versions in a loop and prints an acknowledgement
//! after each `save` returns; the parent kills it with SIGKILL at a random moment, many times
//! over the same file. Every acknowledged save must be there afterwards, and SQLite's integrity
//! check must pass.
//!
//! The child is this test binary itself, re-run with `--ignored --exact` on
//! `child_saves_until_killed` and the library's path in `GOALFILTER_DURABILITY_CHILD`.

use std::collections::HashMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

use goalfilter_skills::{NewVersion, Provenance, SkillLibrary};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const CHILD_ENV: &str = "GOALFILTER_DURABILITY_CHILD";
const ROUNDS: usize = 30;

fn label_of(k: u64) -> String {
    format!("open(door_{})", k % 7)
}

fn source_of(k: u64) -> String {
    format!("-- save {k}\nmove_to('world', 0.1, 0.0, 0.2)\n")
}

/// The child half: not a test on its own (ignored); the parent runs it and kills it.
#[test]
#[ignore = "run by kill_9_never_loses_an_acknowledged_save as its child process"]
fn child_saves_until_killed() {
    let path = PathBuf::from(std::env::var_os(CHILD_ENV).expect("run by the parent test"));
    let first: u64 = std::env::var("GOALFILTER_DURABILITY_FIRST")
        .unwrap()
        .parse()
        .unwrap();
    let mut library = SkillLibrary::open(&path).unwrap();
    for k in first.. {
        let label = label_of(k);
        let source = source_of(k);
        let version = library
            .save(&NewVersion {
                label: &label,
                object_kind: "hinged",
                provenance: Provenance::Demonstration,
                source: &source,
                demonstration: None,
                note: "durability",
                created_unix_ms: i64::try_from(k).unwrap(),
            })
            .unwrap();
        println!("ack {k} {version}");
    }
}

/// Reads the child's acknowledgements until it dies.
fn run_child(path: &Path, first: u64, kill_after: Duration) -> Vec<(u64, u32)> {
    let exe = std::env::current_exe().unwrap();
    let mut child = Command::new(exe)
        .args([
            "--ignored",
            "--exact",
            "child_saves_until_killed",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, path)
        .env("GOALFILTER_DURABILITY_FIRST", first.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut acks = Vec::new();
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            let mut words = line.split_whitespace();
            if words.next() == Some("ack")
                && let (Some(k), Some(v)) = (words.next(), words.next())
                && let (Ok(k), Ok(v)) = (k.parse(), v.parse())
            {
                acks.push((k, v));
            }
        }
        acks
    });
    std::thread::sleep(kill_after);
    // `Child::kill` is SIGKILL on Unix: no destructor, no flush, no SQLite shutdown.
    child.kill().unwrap();
    child.wait().unwrap();
    reader.join().unwrap()
}

#[test]
fn kill_9_never_loses_an_acknowledged_save() {
    let dir = std::env::temp_dir().join(format!("goalfilter-durability-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("skills.sqlite");
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut acknowledged: Vec<(u64, u32)> = Vec::new();
    let mut next = 0;
    for round in 0..ROUNDS {
        let kill_after = Duration::from_millis(rng.random_range(30..250));
        let acks = run_child(&path, next, kill_after);
        if let Some(&(k, _)) = acks.last() {
            next = k + 1;
        }
        // The next round starts after the last acknowledged save; a save that was in flight
        // may or may not be there, and the next save of its label gets the next version.
        next += 1;
        acknowledged.extend(acks);
        let library = SkillLibrary::open(&path).unwrap();
        library
            .integrity_check()
            .unwrap_or_else(|e| panic!("round {round}: {e}"));
        let mut stored = HashMap::new();
        for door in 0..7 {
            let label = label_of(door);
            for v in library.history(&label).unwrap() {
                stored.insert((label.clone(), v.version), v.source);
            }
        }
        for &(k, version) in &acknowledged {
            assert_eq!(
                stored.get(&(label_of(k), version)).map(String::as_str),
                Some(source_of(k).as_str()),
                "round {round}: acknowledged save {k} (v{version} of {}) is missing",
                label_of(k)
            );
        }
    }
    assert!(
        acknowledged.len() >= ROUNDS,
        "the children acknowledged only {} saves; the test did not exercise the library",
        acknowledged.len()
    );
    eprintln!(
        "{} acknowledged saves over {ROUNDS} kills, all present",
        acknowledged.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
