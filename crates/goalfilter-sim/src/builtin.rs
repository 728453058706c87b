//! The built-in scenes and their scenarios, compiled into the binary from `scenes/` at the
//! repository's root (where users can copy and edit them).

use crate::error::{Result, SimError};
use crate::scenario::{Scenario, parse_scenario};
use crate::scene::Scene;
use crate::scene_file::parse_scene;

/// One built-in scene with its scenario, as text.
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    /// The scene's name.
    pub name: &'static str,
    /// The scene file.
    pub scene_toml: &'static str,
    /// The scenario file.
    pub scenario_toml: &'static str,
}

/// The paper's three scenes: two in-distribution, one out-of-distribution.
pub const BUILTINS: [Builtin; 3] = [
    Builtin {
        name: "kitchen",
        scene_toml: include_str!("../../../scenes/kitchen.toml"),
        scenario_toml: include_str!("../../../scenes/kitchen.scenario.toml"),
    },
    Builtin {
        name: "storage",
        scene_toml: include_str!("../../../scenes/storage.toml"),
        scenario_toml: include_str!("../../../scenes/storage.scenario.toml"),
    },
    Builtin {
        name: "workshop",
        scene_toml: include_str!("../../../scenes/workshop.toml"),
        scenario_toml: include_str!("../../../scenes/workshop.scenario.toml"),
    },
];

fn find(name: &str) -> Result<&'static Builtin> {
    BUILTINS
        .iter()
        .find(|b| b.name == name)
        .ok_or_else(|| SimError::UnknownScene {
            name: name.to_owned(),
            known: BUILTINS
                .iter()
                .map(|b| b.name)
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// A built-in scene by name.
///
/// # Errors
/// [`SimError::UnknownScene`] for a name that is not built in.
pub fn builtin_scene(name: &str) -> Result<Scene> {
    let b = find(name)?;
    parse_scene(&format!("builtin:{name}"), b.scene_toml)
}

/// A built-in scene's scenario. For the evaluation and simulated users only.
///
/// # Errors
/// [`SimError::UnknownScene`] for a name that is not built in.
pub fn builtin_scenario(name: &str) -> Result<Scenario> {
    let b = find(name)?;
    let scene = builtin_scene(name)?;
    parse_scenario(&format!("builtin:{name}.scenario"), b.scenario_toml, &scene)
}
