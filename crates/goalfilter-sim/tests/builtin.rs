//! The built-in scenes and scenarios load and check.

use goalfilter_sim::{BUILTINS, builtin_scenario, builtin_scene};

#[test]
fn every_builtin_scene_and_scenario_loads() {
    for b in BUILTINS {
        let scene = builtin_scene(b.name).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scene.name, b.name);
        let scenario = builtin_scenario(b.name).unwrap_or_else(|e| panic!("{e}"));
        assert!(!scenario.tasks.is_empty());
    }
    assert!(builtin_scene("workshop").unwrap().out_of_distribution);
    let err = builtin_scene("garage").unwrap_err().to_string();
    assert!(
        err.contains("garage") && err.contains("kitchen, storage, workshop"),
        "{err}"
    );
}
