//! Hostile scripts: each is stopped within its budget with an error value, touches nothing outside,
//! and leaves the process (and the sandbox) fine for the next script.

use std::time::{Duration, Instant};

use goalfilter_skills::{Budget, Sandbox, SkillError};

/// Runs a script and renders what it returns as text (Luau numbers are floats: 2 is "2").
fn run(sandbox: &Sandbox, source: &str) -> Result<String, SkillError> {
    sandbox.run("hostile", source, |_, v| {
        Ok(match v {
            mlua::Value::Nil => "nil".to_owned(),
            mlua::Value::Number(n) => n.to_string(),
            mlua::Value::Integer(i) => i.to_string(),
            mlua::Value::String(s) => s.to_str()?.to_string(),
            other => format!("{other:?}"),
        })
    })
}

#[test]
fn an_endless_loop_is_stopped_by_the_operation_budget() {
    let sandbox = Sandbox::new(Budget::default()).unwrap();
    let start = Instant::now();
    let e = run(&sandbox, "while true do end").unwrap_err();
    assert!(
        matches!(
            e,
            SkillError::OperationBudget { .. } | SkillError::TimeBudget { .. }
        ),
        "{e}"
    );
    assert!(
        start.elapsed() < Duration::from_millis(500),
        "{:?}",
        start.elapsed()
    );
    // The sandbox still works afterwards.
    assert_eq!(run(&sandbox, "return 1 + 1").unwrap(), "2");
}

#[test]
fn a_slow_loop_under_a_big_operation_budget_is_stopped_by_the_clock() {
    let budget = Budget {
        operations: u64::MAX,
        time: Duration::from_millis(30),
        ..Budget::default()
    };
    let sandbox = Sandbox::new(budget).unwrap();
    let start = Instant::now();
    let e = run(&sandbox, "local x = 0 while true do x = x + 1 end").unwrap_err();
    assert!(matches!(e, SkillError::TimeBudget { .. }), "{e}");
    assert!(
        start.elapsed() < Duration::from_millis(300),
        "{:?}",
        start.elapsed()
    );
}

#[test]
fn huge_allocations_hit_the_memory_budget() {
    let budget = Budget {
        memory_bytes: 4 << 20,
        operations: u64::MAX,
        time: Duration::from_secs(5),
    };
    let sandbox = Sandbox::new(budget).unwrap();
    let e = run(
        &sandbox,
        "local t = {} for i = 1, 1e8 do t[i] = i end return #t",
    )
    .unwrap_err();
    assert!(matches!(e, SkillError::MemoryBudget { .. }), "{e}");
    // A giant string either fails or comes back empty; it never takes the memory.
    match run(&sandbox, "local s = string.rep('x', 1e10) return #s") {
        Err(_) => {}
        Ok(len) => assert_eq!(len, "0", "string.rep may only fail or come back empty"),
    }
    let e = run(
        &sandbox,
        "local s = 'x' for i = 1, 40 do s = s .. s end return #s",
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            SkillError::MemoryBudget { .. } | SkillError::Runtime { .. }
        ),
        "{e}"
    );
}

#[test]
fn deep_recursion_is_an_error_not_a_crash() {
    let sandbox = Sandbox::new(Budget::default()).unwrap();
    let e = run(
        &sandbox,
        "local function f(n) return f(n + 1) + 1 end return f(1)",
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            SkillError::Runtime { .. } | SkillError::OperationBudget { .. }
        ),
        "{e}"
    );
}

#[test]
fn the_outside_world_is_not_there() {
    let sandbox = Sandbox::new(Budget::default()).unwrap();
    let marker = std::env::temp_dir().join(format!("goalfilter-hostile-{}", std::process::id()));
    let path = marker.display().to_string().replace('\\', "/");
    for source in [
        format!("io.open('{path}', 'w'):write('x')"),
        "os.execute('touch /tmp/pwned')".to_owned(),
        "os.exit(1)".to_owned(),
        "require('os')".to_owned(),
        "load('return 1')()".to_owned(),
        "loadstring('return 1')()".to_owned(),
        "debug.getinfo(1)".to_owned(),
        "getfenv(0).x = 1".to_owned(),
        "setfenv(1, {})".to_owned(),
        "dofile('/etc/passwd')".to_owned(),
        "print('hello')".to_owned(),
        "collectgarbage('collect')".to_owned(),
    ] {
        let e = run(&sandbox, &source).unwrap_err();
        assert!(matches!(e, SkillError::Runtime { .. }), "{source}: {e}");
    }
    assert!(!marker.exists(), "a script wrote a file");
}

#[test]
fn the_standard_library_cannot_be_changed_for_the_next_script() {
    let sandbox = Sandbox::new(Budget::default()).unwrap();
    for source in [
        "getmetatable('').__index = function() return 'pwned' end",
        "string.rep = function() return 'pwned' end",
        "math.floor = nil",
        "_G.string = nil",
    ] {
        assert!(
            run(&sandbox, source).is_err(),
            "{source} changed the library"
        );
    }
    assert_eq!(run(&sandbox, "return ('ab'):rep(2)").unwrap(), "abab");
    // A global set by one script does not leak into the next.
    assert!(run(&sandbox, "leak = 42 return leak").is_ok());
    assert_eq!(run(&sandbox, "return leak").unwrap(), "nil");
}

#[test]
fn a_script_that_does_not_compile_says_where() {
    let sandbox = Sandbox::new(Budget::default()).unwrap();
    let e = run(&sandbox, "return (").unwrap_err();
    assert!(matches!(e, SkillError::Compile { .. }), "{e}");
    assert!(e.to_string().contains("hostile"), "{e}");
}

#[test]
fn scripts_are_compiled_once_by_content_and_each_run_is_fresh() {
    let sandbox = Sandbox::new(Budget::default()).unwrap();
    let counter = "count = (count or 0) + 1 return count";
    assert_eq!(run(&sandbox, counter).unwrap(), "1");
    assert_eq!(
        run(&sandbox, counter).unwrap(),
        "1",
        "the cached script starts from a fresh environment"
    );
    assert_eq!(sandbox.compiled_scripts(), 1);
    assert_eq!(run(&sandbox, "return 2").unwrap(), "2");
    assert_eq!(sandbox.compiled_scripts(), 2);
    assert!(run(&sandbox, "return (").is_err());
    assert_eq!(
        sandbox.compiled_scripts(),
        2,
        "what does not compile is not cached"
    );
}
