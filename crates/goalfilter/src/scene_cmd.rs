//! `goalfilter scene …`: list, check and describe scenes.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use goalfilter_sim::{
    BUILTINS, Scene, SimConfig, World, builtin_scene, describe,
    describe::{joint_phrase, rounded},
    parse_scenario, parse_scene, scene_name_of,
};
use serde_json::json;

#[derive(Debug, Subcommand)]
pub(crate) enum SceneCommand {
    /// List the built-in scenes.
    List,
    /// Check scene files (and scenario files, named *.scenario.toml) and print every error.
    ///
    /// A scenario is checked against the scene it names: a file NAME.toml beside it, else the
    /// built-in scene NAME. Exits with status 2 when any file has an error.
    Check {
        /// The files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Print a scene's state description, as the transition model reads it, and its objects.
    Describe {
        /// A scene file, or the name of a built-in scene.
        scene: String,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
}

pub(crate) fn run(cmd: &SceneCommand) -> Result<()> {
    match cmd {
        SceneCommand::List => {
            for b in BUILTINS {
                let scene = builtin_scene(b.name)?;
                let kind = if scene.out_of_distribution {
                    "out-of-distribution"
                } else {
                    "in-distribution"
                };
                println!("{:<10} {:<20} {}", scene.name, kind, scene.description);
            }
            Ok(())
        }
        SceneCommand::Check { files } => check(files),
        SceneCommand::Describe { scene, json } => {
            let scene = load_scene(scene)?;
            let world = World::new(scene, SimConfig::default());
            if *json {
                println!("{}", serde_json::to_string_pretty(&describe_json(&world))?);
            } else {
                print!("{}", describe(&world));
                println!();
                print_table(&world);
            }
            Ok(())
        }
    }
}

/// A scene from a file path, or a built-in scene by name.
pub(crate) fn load_scene(name_or_path: &str) -> Result<Scene> {
    let path = Path::new(name_or_path);
    if path.exists() {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        Ok(parse_scene(&path.display().to_string(), &text)?)
    } else {
        builtin_scene(name_or_path)
            .with_context(|| format!("{name_or_path:?} is neither a file nor a built-in scene"))
    }
}

/// The text of the scene file `name_or_path` names (a file, or a built-in scene).
pub(crate) fn scene_text(name_or_path: &str) -> Result<String> {
    let path = Path::new(name_or_path);
    if path.exists() {
        return std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()));
    }
    goalfilter_sim::BUILTINS
        .iter()
        .find(|b| b.name == name_or_path)
        .map(|b| b.scene_toml.to_owned())
        .with_context(|| format!("{name_or_path:?} is neither a file nor a built-in scene"))
}

fn check(files: &[PathBuf]) -> Result<()> {
    let mut failed = 0;
    for path in files {
        match check_one(path) {
            Ok(summary) => println!("ok    {}: {summary}", path.display()),
            Err(e) => {
                failed += 1;
                println!("error {e:#}");
            }
        }
    }
    if failed > 0 {
        bail!("{failed} of {} files have errors", files.len());
    }
    Ok(())
}

fn check_one(path: &Path) -> Result<String> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let file = path.display().to_string();
    if !file.ends_with(".scenario.toml") {
        let scene = parse_scene(&file, &text)?;
        return Ok(format!(
            "scene {:?}, {} objects",
            scene.name,
            scene.objects.len()
        ));
    }
    let scene_name = scene_name_of(&file, &text)?;
    let scene_name = scene_name.as_str();
    let sibling = path.with_file_name(format!("{scene_name}.toml"));
    let scene = if sibling.exists() {
        load_scene(&sibling.display().to_string())?
    } else {
        builtin_scene(scene_name).with_context(|| {
            format!("{file}: scene {scene_name:?} is neither beside it nor built in")
        })?
    };
    let scenario = parse_scenario(&file, &text, &scene)?;
    let goals: usize = scenario.tasks.iter().map(|t| t.goals.len()).sum();
    Ok(format!(
        "scenario for {:?}, {} tasks, {goals} goals",
        scene.name,
        scenario.tasks.len()
    ))
}

fn affordances(world: &World, i: usize) -> Vec<&'static str> {
    let a = world.scene().objects[i].affordances;
    [
        (a.graspable, "graspable"),
        (a.container, "container"),
        (a.surface, "surface"),
        (a.wiper, "wiper"),
        (a.pourable, "pourable"),
        (a.button, "button"),
    ]
    .into_iter()
    .filter_map(|(on, name)| on.then_some(name))
    .collect()
}

fn describe_json(world: &World) -> serde_json::Value {
    let scene = world.scene();
    let objects: Vec<serde_json::Value> = scene
        .objects
        .iter()
        .zip(world.objects())
        .enumerate()
        .map(|(i, (o, r))| {
            let p = r.world_from_object.position_m;
            let joint = o.joint.as_ref().map(|j| {
                let (value, unit) = j.readable(r.joint_value);
                json!({
                    "type": format!("{:?}", j.kind).to_lowercase(),
                    "value": value,
                    "unit": unit,
                    "fraction_open": j.fraction_open(r.joint_value),
                    "state": joint_phrase(world, i),
                })
            });
            json!({
                "id": o.id.as_str(),
                "label": o.label,
                "aliases": o.aliases,
                "kind": format!("{:?}", o.kind).to_lowercase(),
                "shape": format!("{:?}", o.shape).to_lowercase(),
                "position_m": [p.x, p.y, p.z],
                "size_m": [o.size_m.x, o.size_m.y, o.size_m.z],
                "affordances": affordances(world, i),
                "joint": joint,
            })
        })
        .collect();
    json!({
        "scene": scene.name,
        "out_of_distribution": scene.out_of_distribution,
        "description": describe(world),
        "objects": objects,
    })
}

fn print_table(world: &World) {
    println!(
        "{:<14} {:<16} {:<12} {:<22} {:<18} {:<28} joint",
        "id", "label", "kind", "position (m)", "size (m)", "affordances"
    );
    for (i, (o, r)) in world
        .scene()
        .objects
        .iter()
        .zip(world.objects())
        .enumerate()
    {
        let p = r.world_from_object.position_m;
        let joint = o.joint.as_ref().map_or_else(String::new, |j| {
            let (value, unit) = j.readable(r.joint_value);
            format!(
                "{} {} {unit}",
                format!("{:?}", j.kind).to_lowercase(),
                rounded(value, 0)
            )
        });
        println!(
            "{:<14} {:<16} {:<12} {:<22} {:<18} {:<28} {joint}",
            o.id.as_str(),
            o.label,
            format!("{:?}", o.kind).to_lowercase(),
            format!(
                "({}, {}, {})",
                rounded(p.x, 2),
                rounded(p.y, 2),
                rounded(p.z, 2)
            ),
            format!(
                "{}×{}×{}",
                rounded(o.size_m.x, 2),
                rounded(o.size_m.y, 2),
                rounded(o.size_m.z, 2)
            ),
            affordances(world, i).join(","),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_file(name: &str, text: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("goalfilter-scene-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn check_reports_every_broken_file_and_fails() {
        let good = temp_file("good.toml", goalfilter_sim::BUILTINS[0].scene_toml);
        let broken = temp_file(
            "broken.toml",
            &goalfilter_sim::BUILTINS[0]
                .scene_toml
                .replace("limits = [0.0, 80.0]", "limits = [80.0, 0.0]"),
        );
        assert!(check(std::slice::from_ref(&good)).is_ok());
        let err = check(&[good.clone(), broken.clone()])
            .unwrap_err()
            .to_string();
        assert!(err.contains("1 of 2 files"), "{err}");
        let message = check_one(&broken).unwrap_err().to_string();
        assert!(
            message.contains("broken.toml:") && message.contains("(oven).joint.limits"),
            "{message}"
        );
        let missing = check_one(Path::new("/nonexistent/scene.toml")).unwrap_err();
        assert!(
            format!("{missing:#}").contains("/nonexistent/scene.toml: cannot read"),
            "{missing:#}"
        );
    }

    #[test]
    fn a_scenario_is_checked_against_the_scene_beside_it() {
        let scene = goalfilter_sim::BUILTINS[0]
            .scene_toml
            .replace("name = \"kitchen\"", "name = \"mine\"");
        temp_file("mine.toml", &scene);
        let scenario = temp_file(
            "mine.scenario.toml",
            "scene = \"mine\"\n[[tasks]]\nname = \"t\"\ngoals = [\"open(oven)\"]\n",
        );
        assert!(
            check_one(&scenario)
                .unwrap()
                .contains("scenario for \"mine\", 1 tasks, 1 goals")
        );
        let bad = temp_file(
            "bad.scenario.toml",
            "scene = \"mine\"\n[[tasks]]\nname = \"t\"\ngoals = [\"open(fridge)\"]\n",
        );
        let message = format!("{:#}", check_one(&bad).unwrap_err());
        assert!(
            message.contains("bad.scenario.toml:4:") && message.contains("\"fridge\""),
            "{message}"
        );
    }

    #[test]
    fn describe_json_lists_every_object_with_its_joint() {
        let world = World::new(builtin_scene("storage").unwrap(), SimConfig::default());
        let json = describe_json(&world);
        let objects = json["objects"].as_array().unwrap();
        assert_eq!(objects.len(), world.scene().objects.len());
        let drawer = objects.iter().find(|o| o["id"] == "drawer").unwrap();
        assert_eq!(drawer["joint"]["type"], "prismatic");
        assert_eq!(drawer["joint"]["unit"], "cm");
        assert!(
            json["description"]
                .as_str()
                .unwrap()
                .contains("Its drawer is closed.")
        );
        assert!(
            load_scene("no-such-scene")
                .unwrap_err()
                .to_string()
                .contains("neither a file nor a built-in scene")
        );
    }
}
