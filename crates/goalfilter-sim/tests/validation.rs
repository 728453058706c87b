//! Broken scene and scenario files give errors that name the file, the line and the field.

use goalfilter_sim::{SimError, builtin_scene, parse_scenario, parse_scene};

const GOOD: &str = r#"
name = "test"

[robot]
home_m = [0.4, 0.0, 0.3]

[workspace]
min_m = [0.0, -0.5, 0.0]
max_m = [1.0, 0.5, 0.8]

[[objects]]
id = "table"
label = "table"
kind = "fixture"
position_m = [0.5, 0.0, -0.02]
size_m = [1.0, 1.0, 0.04]
surface = true

[[objects]]
id = "box"
label = "box"
kind = "articulated"
position_m = [0.7, 0.2, 0.1]
size_m = [0.2, 0.2, 0.2]
container = true
[objects.joint]
type = "revolute"
axis = [0.0, 0.0, -1.0]
origin_m = [-0.1, 0.1, 0.0]
limits = [0.0, 90.0]
handle_m = [-0.11, -0.08, 0.0]

[[objects]]
id = "cube"
label = "cube"
kind = "rigid"
position_m = [0.4, -0.2, 0.025]
size_m = [0.05, 0.05, 0.05]
graspable = true
"#;

/// The message for `GOOD` with `from` replaced by `to`.
fn error_for(from: &str, to: &str) -> String {
    assert!(
        GOOD.contains(from),
        "test bug: {from:?} not in the good file"
    );
    let text = GOOD.replacen(from, to, 1);
    parse_scene("test.toml", &text)
        .expect_err("expected an error")
        .to_string()
}

fn assert_names(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "{message:?} should name {part:?}");
    }
}

#[test]
fn the_good_file_loads() {
    let scene = parse_scene("test.toml", GOOD).unwrap();
    assert_eq!(scene.objects.len(), 3);
    let joint = scene.objects[1].joint.as_ref().unwrap();
    assert!(
        (joint.upper - std::f64::consts::FRAC_PI_2).abs() < 1e-12,
        "limits are read in degrees"
    );
}

#[test]
fn syntax_and_schema_errors_name_file_line_and_field() {
    let m = error_for("surface = true", "surface = true\ncolour = \"red\"");
    assert_names(&m, &["test.toml:", "colour"]);
    assert!(
        m.starts_with("test.toml:18:"),
        "the line of the unknown key: {m}"
    );
    let m = error_for("limits = [0.0, 90.0]\n", "");
    assert_names(&m, &["test.toml:", "limits"]);
    let m = error_for("kind = \"rigid\"", "kind = \"floppy\"");
    assert_names(&m, &["test.toml:", "floppy", "rigid"]);
    let m = error_for("size_m = [0.05, 0.05, 0.05]", "size_m = [0.05, 0.05]");
    assert_names(&m, &["test.toml:"]);
    let m = error_for("name = \"test\"", "name = \"test");
    assert_names(&m, &["test.toml:2:"]);
}

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).expect("needle in text");
    text[..at].matches('\n').count() + 1
}

#[test]
fn meaning_errors_name_file_line_and_field() {
    // (replace this, with this, the error's line is that of this text, and the message names these)
    let cases: &[(&str, &str, &str, &[&str])] = &[
        (
            "position_m = [0.4, -0.2, 0.025]",
            "position_m = [0.4, nan, 0.025]",
            "position_m = [0.4, nan",
            &["objects[2] (cube).position_m", "finite"],
        ),
        (
            "id = \"cube\"",
            "id = \"box\"",
            "id = \"box\"\nlabel = \"cube\"",
            &["objects[2].id", "\"box\" is used twice"],
        ),
        (
            "id = \"cube\"",
            "id = \"the cube\"",
            "id = \"the cube\"",
            &["objects[2].id", "letters, digits"],
        ),
        (
            "limits = [0.0, 90.0]",
            "limits = [90.0, 0.0]",
            "limits = [90.0",
            &["objects[1] (box).joint.limits", "closed < open"],
        ),
        (
            "limits = [0.0, 90.0]",
            "limits = [0.0, 90.0]\nvalue = 120.0",
            "value = 120.0",
            &["objects[1] (box).joint.value", "outside the limits"],
        ),
        (
            "axis = [0.0, 0.0, -1.0]",
            "axis = [0.0, 0.0, 0.0]",
            "axis = [0.0, 0.0, 0.0]",
            &["objects[1] (box).joint.axis", "non-zero"],
        ),
        (
            "size_m = [0.05, 0.05, 0.05]",
            "size_m = [0.05, 0.0, 0.05]",
            "size_m = [0.05, 0.0",
            &["objects[2] (cube).size_m", "positive"],
        ),
        (
            "graspable = true\n\"#",
            "graspable = true\nbutton = true\n\"#",
            "kind = \"rigid\"",
            &["objects[2] (cube).kind", "buttons"],
        ),
        (
            "kind = \"fixture\"",
            "kind = \"fixture\"\ngraspable = true",
            "kind = \"fixture\"",
            &["objects[0] (table).kind", "graspable objects"],
        ),
        (
            "kind = \"articulated\"",
            "kind = \"rigid\"",
            "kind = \"rigid\"",
            &["objects[1] (box).kind", "only articulated"],
        ),
        (
            "home_m = [0.4, 0.0, 0.3]",
            "home_m = [1.4, 0.0, 0.3]",
            "home_m",
            &["robot.home_m", "outside the workspace"],
        ),
        (
            "max_m = [1.0, 0.5, 0.8]",
            "max_m = [1.0, -0.5, 0.8]",
            "[workspace]",
            &["workspace", "below max_m"],
        ),
        (
            "position_m = [0.4, -0.2, 0.025]",
            "position_m = [0.7, 0.31, 0.1]",
            "position_m = [0.7, 0.31",
            &["objects[2] (cube).position_m", "overlaps box by 0.015 m"],
        ),
    ];
    for (from, to, line_needle, parts) in cases {
        let source = if from.ends_with("\"#") {
            GOOD.to_owned() + "\"#"
        } else {
            GOOD.to_owned()
        };
        let text = source
            .replacen(from, to, 1)
            .trim_end_matches("\"#")
            .to_owned();
        assert_ne!(text, GOOD, "test bug: {from:?} did not change the file");
        let e = parse_scene("test.toml", &text).expect_err(to);
        let SimError::Invalid { line, .. } = &e else {
            panic!("{to:?}: expected a meaning error, got {e}");
        };
        let m = e.to_string();
        assert!(m.starts_with("test.toml:"), "{m}");
        assert_eq!(*line, line_of(&text, line_needle), "{m}");
        assert_names(&m, parts);
    }
}

#[test]
fn an_object_resting_in_a_container_is_not_an_overlap() {
    // The cube sits inside the box (a container): allowed.
    let text = GOOD.replacen(
        "position_m = [0.4, -0.2, 0.025]",
        "position_m = [0.7, 0.2, 0.05]",
        1,
    );
    parse_scene("test.toml", &text).unwrap();
}

#[test]
fn scenario_errors_name_the_task_and_goal() {
    let scene = builtin_scene("kitchen").unwrap();
    let scenario = |goals: &str| {
        format!("scene = \"kitchen\"\n\n[[tasks]]\nname = \"t\"\ngoals = [{goals}]\n")
    };
    let cases: &[(&str, &[&str])] = &[
        (
            "\"open(oven)\", \"fly(oven)\"",
            &[
                "s.toml:5:",
                "tasks[0] (t).goals[1]",
                "cannot judge the verb \"fly\"",
            ],
        ),
        (
            "\"open(toaster)\"",
            &["tasks[0] (t).goals[0]", "no object with id \"toaster\""],
        ),
        (
            "\"place(bread)\"",
            &["tasks[0] (t).goals[0]", "needs a target"],
        ),
        (
            "\"open oven\"",
            &["tasks[0] (t).goals[0]", "no opening parenthesis"],
        ),
        ("", &["tasks[0].goals", "at least one goal"]),
    ];
    for (goals, parts) in cases {
        let e = parse_scenario("s.toml", &scenario(goals), &scene).unwrap_err();
        assert_names(&e.to_string(), parts);
    }
    let e = parse_scenario(
        "s.toml",
        "scene = \"storage\"\n[[tasks]]\nname = \"t\"\ngoals = [\"open(oven)\"]\n",
        &scene,
    )
    .unwrap_err();
    assert_names(&e.to_string(), &["s.toml:1:", "scene", "\"kitchen\""]);
    let e = parse_scenario(
        "s.toml",
        "scene = \"kitchen\"\nsecret = 1\ntasks = []\n",
        &scene,
    )
    .unwrap_err();
    assert_names(&e.to_string(), &["s.toml:2:", "secret"]);
}

#[test]
fn participants_have_orders_of_their_own_over_named_tasks() {
    let scene = builtin_scene("kitchen").unwrap();
    let scenario = goalfilter_sim::builtin_scenario("kitchen").unwrap();
    let names = |id: &str| {
        scenario
            .tasks_for(id)
            .iter()
            .map(|t| t.name.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(names("p02")[0], "pour coffee");
    assert_eq!(
        names("p01")[0],
        "make a snack",
        "unlisted participants use the shared order"
    );
    let text = "scene = \"kitchen\"\n[[tasks]]\nname = \"a\"\ngoals = [\"open(oven)\"]\n[[participants]]\nid = \"p1\"\ntasks = [\"b\"]\n";
    let e = parse_scenario("s.toml", text, &scene)
        .unwrap_err()
        .to_string();
    assert_names(
        &e,
        &[
            "s.toml:7:",
            "participants[0] (p1).tasks[0]",
            "\"b\": expected a task name",
        ],
    );
}

/// Issue 15: an object outside the workspace (a sponge at x = 3 m with the workspace ending at
/// 0.95 m passed, and the demo then stopped "not finished") is an error, and so is a handle the
/// hand cannot reach.
#[test]
fn objects_outside_the_workspace_or_out_of_reach_are_errors() {
    let m = error_for(
        "position_m = [0.4, -0.2, 0.025]",
        "position_m = [3.0, -0.2, 0.025]",
    );
    assert_names(
        &m,
        &[
            "test.toml:",
            "objects[2] (cube).position_m",
            "lies outside the workspace",
        ],
    );
    // The box's centre is inside, but its handle sticks out above the workspace's ceiling.
    let m = error_for(
        "handle_m = [-0.11, -0.08, 0.0]",
        "handle_m = [-0.11, -0.08, 0.75]",
    );
    assert_names(
        &m,
        &[
            "objects[1] (box).position_m",
            "unreachable by the arm",
            "its handle",
        ],
    );
}

/// Issue 15: every problem of a file is reported, in the file's order, each with its line.
#[test]
fn every_problem_in_a_file_is_reported() {
    let text = GOOD
        .replacen("label = \"table\"", "label = \"\"", 1)
        .replacen("limits = [0.0, 90.0]", "limits = [90.0, 0.0]", 1)
        .replacen(
            "position_m = [0.4, -0.2, 0.025]",
            "position_m = [3.0, -0.2, 0.025]",
            1,
        );
    let e = parse_scene("test.toml", &text).unwrap_err();
    let SimError::Problems { problems, .. } = &e else {
        panic!("expected several problems, got {e}");
    };
    assert_eq!(problems.len(), 3, "{e}");
    let m = e.to_string();
    assert!(m.starts_with("3 problems in test.toml:"), "{m}");
    let (label, limits, cube) = (
        m.find("(table).label").unwrap(),
        m.find("(box).joint.limits").unwrap(),
        m.find("(cube).position_m").unwrap(),
    );
    assert!(label < limits && limits < cube, "in the file's order: {m}");
}
