//! Scenarios: what the simulated users want, as ordered task lists of goals.
//!
//! A scenario is the evaluation's secret. These types are kept apart from [`crate::scene`] and
//! nothing that the system under test receives (a [`Scene`], a perceived state, a state
//! description) refers to them.

use serde::Deserialize;
use toml::Spanned;

use goalfilter_core::Goal;

use crate::error::Result;
use crate::predicates::Verb;
use crate::scene::Scene;
use crate::scene_file::{Checker, parse_error};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    scene: String,
    tasks: Vec<Spanned<TaskFile>>,
    #[serde(default)]
    participants: Vec<Spanned<ParticipantFile>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ParticipantFile {
    id: String,
    tasks: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TaskFile {
    name: String,
    goals: Vec<String>,
}

/// One task: a name for people and the goals that make it up, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// E.g. "make a snack".
    pub name: String,
    /// E.g. `open(oven)`, `place(bread, oven)`, `close(oven)`.
    pub goals: Vec<Goal>,
}

/// A participant with a task order of their own.
#[derive(Debug, Clone, PartialEq)]
pub struct Participant {
    /// E.g. "p01".
    pub id: String,
    /// Indices into [`Scenario::tasks`], in the order this participant does them.
    pub task_order: Vec<usize>,
}

/// The tasks simulated users carry out in one scene, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Name of the scene it is written for.
    pub scene: String,
    /// The tasks, in the shared order.
    pub tasks: Vec<Task>,
    /// Participants with orders of their own; everyone else follows the shared order.
    pub participants: Vec<Participant>,
}

impl Scenario {
    /// The tasks participant `id` does, in their order (the shared order if they have none).
    pub fn tasks_for(&self, id: &str) -> Vec<&Task> {
        match self.participants.iter().find(|p| p.id == id) {
            Some(p) => p
                .task_order
                .iter()
                .filter_map(|&i| self.tasks.get(i))
                .collect(),
            None => self.tasks.iter().collect(),
        }
    }
}

/// The name of the scene a scenario file is written for, read before the scene is at hand.
///
/// # Errors
/// [`crate::SimError::Parse`] when the file is not TOML or has no `scene = "NAME"`.
pub fn scene_name_of(file: &str, text: &str) -> Result<String> {
    #[derive(Deserialize)]
    struct Header {
        scene: String,
    }
    let header: Header = toml::from_str(text).map_err(|e| parse_error(file, text, &e))?;
    Ok(header.scene)
}

/// Parses a scenario and checks it against its scene: every goal reads as `ACTION(OBJECT)` or
/// `ACTION(OBJECT, TARGET)`, uses a verb the simulator can judge (with a target where the verb
/// needs one) and names objects of the scene by id.
///
/// # Errors
/// [`crate::SimError::Parse`] or [`crate::SimError::Invalid`], naming the file, line and field.
pub fn parse_scenario(file: &str, text: &str, scene: &Scene) -> Result<Scenario> {
    let raw: ScenarioFile = toml::from_str(text).map_err(|e| parse_error(file, text, &e))?;
    let check = Checker { file, text };
    if raw.scene != scene.name {
        let problem = format!(
            "{:?}: expected the scene's name {:?}",
            raw.scene, scene.name
        );
        return Err(check.invalid(0, "scene", problem));
    }
    if raw.tasks.is_empty() {
        return Err(check.invalid(0, "tasks", "expected at least one [[tasks]] table"));
    }
    let mut tasks: Vec<Task> = Vec::with_capacity(raw.tasks.len());
    for (i, spanned) in raw.tasks.into_iter().enumerate() {
        let at = spanned.span().start;
        let task = spanned.into_inner();
        if task.goals.is_empty() {
            return Err(check.invalid(
                at,
                format!("tasks[{i}].goals"),
                "expected at least one goal",
            ));
        }
        if tasks.iter().any(|t| t.name == task.name) {
            let problem = format!("{:?} is used twice", task.name);
            return Err(check.invalid(at, format!("tasks[{i}].name"), problem));
        }
        let goals = (task.goals.iter().enumerate())
            .map(|(j, text)| {
                check_goal(
                    &check,
                    at,
                    &format!("tasks[{i}] ({}).goals[{j}]", task.name),
                    text,
                    scene,
                )
            })
            .collect::<Result<Vec<Goal>>>()?;
        tasks.push(Task {
            name: task.name,
            goals,
        });
    }
    let mut participants: Vec<Participant> = Vec::with_capacity(raw.participants.len());
    for (i, spanned) in raw.participants.into_iter().enumerate() {
        let at = spanned.span().start;
        let p = spanned.into_inner();
        if p.id.trim().is_empty() || participants.iter().any(|q| q.id == p.id) {
            let problem = format!("{:?}: expected a non-empty id used once", p.id);
            return Err(check.invalid(at, format!("participants[{i}].id"), problem));
        }
        let task_order = (p.tasks.iter().enumerate())
            .map(|(j, name)| {
                tasks.iter().position(|t| &t.name == name).ok_or_else(|| {
                    let known: Vec<&str> = tasks.iter().map(|t| t.name.as_str()).collect();
                    let field = format!("participants[{i}] ({}).tasks[{j}]", p.id);
                    check.invalid(
                        at,
                        field,
                        format!("{name:?}: expected a task name, one of {known:?}"),
                    )
                })
            })
            .collect::<Result<Vec<usize>>>()?;
        participants.push(Participant {
            id: p.id,
            task_order,
        });
    }
    Ok(Scenario {
        scene: raw.scene,
        tasks,
        participants,
    })
}

/// One goal of a task: it parses, its verb is one the simulator judges (with a target where the
/// verb needs one), and its objects are the scene's.
fn check_goal(
    check: &Checker<'_>,
    at: usize,
    field: &str,
    text: &str,
    scene: &Scene,
) -> Result<Goal> {
    let goal: Goal = text
        .parse()
        .map_err(|e| check.invalid(at, field, format!("{e}")))?;
    let Some(verb) = Verb::from_action(goal.action.as_str()) else {
        let known: Vec<&str> = Verb::ALL.iter().map(|v| v.as_str()).collect();
        let problem = format!(
            "{goal}: the simulator cannot judge the verb {:?}; expected one of {}",
            goal.action.as_str(),
            known.join(", ")
        );
        return Err(check.invalid(at, field, problem));
    };
    if verb.needs_target() && goal.target.is_none() {
        let v = verb.as_str();
        let problem = format!(
            "{goal}: {v} needs a target, e.g. {v}({}, TARGET)",
            goal.object
        );
        return Err(check.invalid(at, field, problem));
    }
    for id in std::iter::once(&goal.object).chain(goal.target.as_ref()) {
        if scene.object(id).is_none() {
            let problem = format!(
                "{goal}: no object with id {:?} in scene {:?}",
                id.as_str(),
                scene.name
            );
            return Err(check.invalid(at, field, problem));
        }
    }
    Ok(goal)
}
