//! The LLM skill writer against the loopback fake server: a good answer becomes a new version,
//! the prompt carries the API, the examples, the demonstration and the previous code, and every
//! bad answer (prose, broken code, a runaway loop, a dead server) leaves the previous version in
//! place with the failure logged.

use std::time::Duration;

use goalfilter_core::facts::Affordances;
use goalfilter_core::{Goal, Gripper, ObjectId, Pose};
use goalfilter_llm::LlmConfig;
use goalfilter_llm::fake_server::{FakeServer, Response, ok};
use goalfilter_skills::llm_writer::extract_script;
use goalfilter_skills::{
    Budget, DemoWaypoint, Demonstration, LlmSkillWriter, NewVersion, Provenance, SkillLibrary,
    SkillObject, SkillRunner, SkillScene, WriteRequest, learn,
};
use nalgebra::Vector3;

/// The fake server on loopback with `script`.
fn serve(script: Vec<Response>) -> FakeServer {
    goalfilter_llm::fake_server::serve(script).unwrap()
}

fn scene() -> SkillScene {
    SkillScene {
        objects: vec![SkillObject {
            id: ObjectId::new("toy_car"),
            world_from_object: Pose::from_position_m(0.3, -0.4, 0.03),
            size_m: Vector3::new(0.1, 0.05, 0.06),
            affordances: Affordances {
                graspable: true,
                ..Affordances::default()
            },
            joint: None,
        }],
        world_from_ee: Pose::from_position_m(0.3, 0.0, 0.3),
        gripper: Gripper::Open,
        held: None,
    }
}

fn demo() -> Demonstration {
    let w = |x: f64, gripper: Option<Gripper>| DemoWaypoint {
        position_m: [x, 0.0, 0.0],
        rpy_rad: None,
        gripper,
        anchor_moving: x > 0.0,
    };
    Demonstration {
        goal: "push(toy_car)".into(),
        anchor: "toy_car".into(),
        waypoints: vec![
            w(-0.11, Some(Gripper::Closed)),
            w(0.11, Some(Gripper::Open)),
        ],
    }
}

fn config(url: &str) -> LlmConfig {
    LlmConfig {
        base_url: url.to_owned(),
        model: "fake-coder".to_owned(),
        deadline: Duration::from_secs(2),
        request_timeout: Duration::from_millis(500),
        backoff_initial: Duration::from_millis(50),
        max_retries: 1,
        ..LlmSkillWriter::default_config()
    }
}

const GOOD: &str = "Here you are:\n```lua\nlocal g = goal()\nmove_to(g.object, -0.11, 0, 0)\ngrasp()\nmove_to(g.object, 0.11, 0, 0)\nrelease()\n```\nEnjoy.";

fn learn_with(
    answers: &[&str],
    previous: Option<&str>,
) -> (SkillLibrary, Result<u32, String>, Vec<serde_json::Value>) {
    let server = serve(vec![ok(answers, "stop")]);
    let mut writer = LlmSkillWriter::new(config(&server.url)).unwrap();
    let mut library = SkillLibrary::in_memory().unwrap();
    if let Some(source) = previous {
        library
            .save(&NewVersion {
                label: "push(toy_car)",
                object_kind: "graspable",
                provenance: Provenance::Demonstration,
                source,
                demonstration: None,
                note: "",
                created_unix_ms: 1,
            })
            .unwrap();
    }
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let goal: Goal = "push(toy_car)".parse().unwrap();
    let (scene, demo) = (scene(), demo());
    let request = WriteRequest {
        goal: &goal,
        demonstration: &demo,
        previous: previous.map(|source| goalfilter_skills::Previous {
            label: "push(toy_car)",
            version: 1,
            source,
        }),
        scene: &scene,
    };
    let result = learn(&mut library, &mut writer, &runner, &request, "graspable", 2)
        .map_err(|e| e.to_string());
    let requests = server.received();
    (library, result, requests)
}

#[test]
fn a_good_answer_becomes_a_version_and_the_prompt_carries_what_the_writer_needs() {
    let (library, result, requests) = learn_with(&[GOOD], None);
    assert_eq!(result, Ok(1));
    let head = library.head("push(toy_car)").unwrap().unwrap();
    assert_eq!(head.provenance, Provenance::Llm);
    assert!(head.source.starts_with("local g = goal()") && !head.source.contains("```"));
    assert!(head.note.contains("fake-coder"), "{}", head.note);
    let body = &requests[0];
    let system = body["messages"][0]["content"].as_str().unwrap();
    let user = body["messages"][1]["content"].as_str().unwrap();
    assert!(system.contains("rotate_about(frame, axis, point, angle, steps)"));
    assert!(
        system.contains("A skill for open(oven)") && system.contains("A skill for pick(bread)")
    );
    assert!(
        user.contains("Goal: push(toy_car)")
            && user.contains("(-0.110, 0.000, 0.000) gripper closed")
    );
    assert!(user.contains("toy_car: position (0.300, -0.400, 0.030)"));
    assert!(!user.contains("which the person corrected"));
    assert_eq!(body["max_tokens"], 1024);
}

#[test]
fn refining_sends_the_previous_code() {
    let previous = "move_to('toy_car', -0.2, 0, 0)\n";
    let (library, result, requests) = learn_with(&[GOOD], Some(previous));
    assert_eq!(result, Ok(2));
    let user = requests[0]["messages"][1]["content"].as_str().unwrap();
    assert!(user.contains("which the person corrected") && user.contains(previous.trim()));
    let history = library.history("push(toy_car)").unwrap();
    assert_eq!(
        (history[1].parent, history[1].provenance),
        (Some(1), Provenance::Llm)
    );
}

#[test]
fn bad_answers_leave_the_previous_version_and_are_logged() {
    let previous = "move_to('toy_car', -0.2, 0, 0)\n";
    for answers in [
        &["I cannot write code for robots, sorry."][..],
        &["```lua\nmove_to(g.object, \n```"],
        &["```lua\nwhile true do end\n```"],
        &["```lua\nmove_to('fridge', 0, 0, 0)\n```"],
        &["```lua\n```", ""],
    ] {
        let (library, result, _) = learn_with(answers, Some(previous));
        let e = result.unwrap_err();
        assert!(
            e.contains("no answer passed the dry run"),
            "{answers:?}: {e}"
        );
        let history = library.history("push(toy_car)").unwrap();
        assert_eq!(history.len(), 1, "{answers:?}: the previous version stays");
        let events = library.events("push(toy_car)").unwrap();
        assert_eq!(events.len(), 1, "{answers:?}");
        assert_eq!(events[0].kind, "writer refused");
    }
}

#[test]
fn the_first_answer_that_passes_is_taken() {
    let (library, result, _) = learn_with(&["```lua\nerror('no')\n```", GOOD], None);
    assert_eq!(result, Ok(1));
    let head = library.head("push(toy_car)").unwrap().unwrap();
    assert!(head.note.contains("answer 1"), "{}", head.note);
}

#[test]
fn a_dead_server_is_an_error_and_the_failure_is_kept() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut writer = LlmSkillWriter::new(config(&format!("http://127.0.0.1:{port}/v1"))).unwrap();
    let mut library = SkillLibrary::in_memory().unwrap();
    let runner = SkillRunner::new(Budget::default()).unwrap();
    let goal: Goal = "push(toy_car)".parse().unwrap();
    let (scene, demo) = (scene(), demo());
    let request = WriteRequest {
        goal: &goal,
        demonstration: &demo,
        previous: None,
        scene: &scene,
    };
    let e = learn(&mut library, &mut writer, &runner, &request, "graspable", 2).unwrap_err();
    assert!(e.to_string().contains("skill writer llm"), "{e}");
    assert!(library.history("push(toy_car)").unwrap().is_empty());
    assert_eq!(library.events("push(toy_car)").unwrap().len(), 1);
}

#[test]
fn scripts_are_taken_from_fences_or_bare_answers() {
    assert_eq!(
        extract_script("```luau\nmove_to('world', 0, 0, 0)\n```").unwrap(),
        "move_to('world', 0, 0, 0)\n"
    );
    assert_eq!(
        extract_script("text\n```\nx()\n```\nmore ```y```").unwrap(),
        "x()\n"
    );
    assert_eq!(extract_script("  grasp()  ").unwrap(), "grasp()\n");
    assert_eq!(
        extract_script("```lua\nunterminated()").unwrap(),
        "unterminated()\n"
    );
    assert!(extract_script("   ").is_none());
    assert!(extract_script("```lua\n```").is_none());
}
