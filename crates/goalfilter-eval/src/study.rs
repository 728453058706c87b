//! The protocol: which scenes, conditions and participants a study has, the order each
//! participant meets the conditions in (a Latin square), and the chains of trials that make it
//! up — sliced into shards for runs across machines.

use std::path::{Path, PathBuf};
use std::time::Duration;

use goalfilter_session::Condition;
use goalfilter_sim::{BUILTINS, Scenario, Scene, parse_scenario, parse_scene, scene_name_of};

use crate::error::{EvalError, Result};
use crate::population::ParticipantModel;

/// One scene of a study with its scenario.
#[derive(Debug, Clone)]
pub struct StudyScene {
    /// The scene (its `out_of_distribution` flag decides the library and the repetitions).
    pub scene: Scene,
    /// What the participants do in it.
    pub scenario: Scenario,
    /// How often each participant does its tasks (1 in distribution).
    pub repetitions: usize,
}

impl StudyScene {
    /// The scene's name.
    pub fn name(&self) -> &str {
        &self.scene.name
    }

    /// Out of distribution: an empty skill library, carried from one repetition to the next.
    pub fn ood(&self) -> bool {
        self.scene.out_of_distribution
    }
}

/// The settings of a study. `Default` is the paper's: 12 participants, the four methods it
/// compares plus the `static` special case, 90 s per task, three repetitions out of
/// distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyConfig {
    /// Participants. Default 12 (the paper's N).
    pub participants: usize,
    /// The study's seed. Default 1.
    pub seed: u64,
    /// The conditions compared. Default `teleop`, `static`, `casper`, `oracle`, `ours`.
    pub conditions: Vec<Condition>,
    /// Repetitions of an out-of-distribution scene. Default 3 (the paper's).
    pub ood_repetitions: usize,
    /// A task not done within this is a failure. Default 90 s (the paper's).
    pub trial_limit: Duration,
    /// The control period of the simulated runs. Default 10 ms (100 Hz).
    pub period: Duration,
    /// How long the transition model takes to answer, in virtual time. Default 2 s.
    pub transition_latency: Duration,
    /// Where participants come from.
    pub model: ParticipantModel,
    /// The session settings every condition starts from (each condition then changes what
    /// makes it that condition). Default: the session's defaults.
    pub session: goalfilter_session::SessionConfig,
}

impl Default for StudyConfig {
    fn default() -> Self {
        Self {
            participants: 12,
            seed: 1,
            conditions: vec![
                Condition::Teleop,
                Condition::Static,
                Condition::Casper,
                Condition::Oracle,
                Condition::Ours,
                Condition::OursPlus,
            ],
            ood_repetitions: 3,
            trial_limit: Duration::from_secs(90),
            period: Duration::from_millis(10),
            transition_latency: Duration::from_secs(2),
            model: ParticipantModel::default(),
            session: goalfilter_session::SessionConfig::default(),
        }
    }
}

impl StudyConfig {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`EvalError::Settings`] naming the setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, problem: &str| {
            Err(EvalError::Settings {
                field,
                problem: problem.to_owned(),
            })
        };
        if self.participants == 0 {
            return bad("participants", "expected at least 1");
        }
        if self.conditions.is_empty() {
            return bad("conditions", "expected at least one condition");
        }
        let mut seen = Vec::new();
        for c in &self.conditions {
            if seen.contains(c) {
                return bad("conditions", &format!("{} is named twice", c.name()));
            }
            seen.push(*c);
        }
        if self.ood_repetitions == 0 {
            return bad("ood_repetitions", "expected at least 1");
        }
        if self.period.is_zero() || self.trial_limit < self.period {
            return bad(
                "period",
                "expected a control period above zero and below the trial limit",
            );
        }
        Ok(())
    }
}

/// The three built-in scenes (kitchen, storage: in distribution; workshop: out of it).
///
/// # Errors
/// [`EvalError::Scene`] if a built-in file fails to parse (a build defect).
pub fn builtin_scenes(ood_repetitions: usize) -> Result<Vec<StudyScene>> {
    BUILTINS
        .iter()
        .map(|b| {
            let scene = parse_scene(&format!("builtin:{}", b.name), b.scene_toml)?;
            let scenario = parse_scenario(
                &format!("builtin:{}.scenario", b.name),
                b.scenario_toml,
                &scene,
            )?;
            Ok(with_repetitions(scene, scenario, ood_repetitions))
        })
        .collect()
}

fn with_repetitions(scene: Scene, scenario: Scenario, ood_repetitions: usize) -> StudyScene {
    let repetitions = if scene.out_of_distribution {
        ood_repetitions
    } else {
        1
    };
    StudyScene {
        scene,
        scenario,
        repetitions,
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| EvalError::Io {
        path: path.to_owned(),
        source,
    })
}

/// The scenes of a directory laid out like the repository's `scenes/`: every
/// `NAME.scenario.toml` with the scene file it names (`scene = "NAME"`) as `NAME.toml` beside
/// it; in the order of their names.
///
/// # Errors
/// [`EvalError::ScenesDir`] for a missing or empty directory or a scenario without its scene
/// file; [`EvalError::Scene`] for a file that does not parse (file, line and field named).
pub fn load_scenes(dir: &Path, ood_repetitions: usize) -> Result<Vec<StudyScene>> {
    let problem = |problem: String| EvalError::ScenesDir {
        dir: dir.to_owned(),
        problem,
    };
    let entries =
        std::fs::read_dir(dir).map_err(|e| problem(format!("cannot read the directory: {e}")))?;
    let mut scenarios: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with(".scenario.toml"))
        })
        .collect();
    scenarios.sort();
    if scenarios.is_empty() {
        return Err(problem(
            "no NAME.scenario.toml in it: expected scene files NAME.toml, each with a \
             NAME.scenario.toml beside it (see scenes/ in the repository)"
                .to_owned(),
        ));
    }
    let mut out: Vec<StudyScene> = Vec::with_capacity(scenarios.len());
    for path in scenarios {
        let text = read(&path)?;
        let file = path.display().to_string();
        let name = scene_name_of(&file, &text)?;
        let scene_path = dir.join(format!("{name}.toml"));
        if !scene_path.is_file() {
            return Err(problem(format!(
                "{file} is written for scene {name:?}, but {} is missing",
                scene_path.display()
            )));
        }
        let scene = parse_scene(&scene_path.display().to_string(), &read(&scene_path)?)?;
        if out.iter().any(|s| s.name() == scene.name) {
            return Err(problem(format!(
                "{file}: a second scenario for scene {:?} (one per scene)",
                scene.name
            )));
        }
        let scenario = parse_scenario(&file, &text, &scene)?;
        out.push(with_repetitions(scene, scenario, ood_repetitions));
    }
    Ok(out)
}

/// Row `row` of a Latin square over `k` conditions: the order (indices into the conditions)
/// in which that participant meets them. Williams's design: each condition comes in each
/// position once per `k` participants and, for even `k`, follows every other condition once.
pub fn latin_square_row(k: usize, row: usize) -> Vec<usize> {
    // The first row 0, 1, k−1, 2, k−2, …; the others shift it.
    let mut first = Vec::with_capacity(k);
    let (mut low, mut high) = (0usize, k);
    for j in 0..k {
        if j % 2 == 0 {
            first.push(low);
            low += 1;
        } else {
            high -= 1;
            first.push(high);
        }
    }
    first.into_iter().map(|c| (c + row) % k.max(1)).collect()
}

/// A participant's trials under one condition in one scene, run in order (the library of an
/// out-of-distribution scene is carried along it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Chain {
    /// The participant's index.
    pub participant: usize,
    /// The condition.
    pub condition: Condition,
    /// Where the participant met the condition in its order (0-based).
    pub order: usize,
    /// Index into the study's scenes.
    pub scene: usize,
}

/// Every chain of the study, participant by participant, each in its Latin-square order of
/// conditions, scene by scene.
pub fn chains(cfg: &StudyConfig, scenes: &[StudyScene]) -> Vec<Chain> {
    let k = cfg.conditions.len();
    let mut out = Vec::with_capacity(cfg.participants * k * scenes.len());
    for participant in 0..cfg.participants {
        for (order, c) in latin_square_row(k, participant).into_iter().enumerate() {
            for scene in 0..scenes.len() {
                out.push(Chain {
                    participant,
                    condition: cfg.conditions[c],
                    order,
                    scene,
                });
            }
        }
    }
    out
}

/// The `index`-th (1-based) of `count` disjoint slices of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based.
    pub index: usize,
    /// How many slices.
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const ALL: Self = Self { index: 1, count: 1 };

    /// Parses `I/N` (1 ≤ I ≤ N).
    ///
    /// # Errors
    /// [`EvalError::Settings`] for anything else.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || EvalError::Settings {
            field: "shard",
            problem: format!("{text:?}: expected I/N with 1 ≤ I ≤ N, e.g. 2/8"),
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// Whether the chain at `position` of [`chains`] is this shard's (dealt round the shards,
    /// so each gets a share of every condition and scene).
    pub fn takes(self, position: usize) -> bool {
        position % self.count == self.index - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_of_the_square_is_an_order_and_every_position_sees_every_condition() {
        for k in 1..=9 {
            let rows: Vec<Vec<usize>> = (0..k).map(|r| latin_square_row(k, r)).collect();
            for row in &rows {
                let mut sorted = row.clone();
                sorted.sort_unstable();
                assert_eq!(sorted, (0..k).collect::<Vec<_>>());
            }
            for position in 0..k {
                let mut column: Vec<usize> = rows.iter().map(|r| r[position]).collect();
                column.sort_unstable();
                assert_eq!(column, (0..k).collect::<Vec<_>>(), "k {k}");
            }
        }
        // Even k: every condition directly follows every other exactly once (Williams).
        let k = 4;
        let mut pairs = std::collections::HashSet::new();
        for r in 0..k {
            for w in latin_square_row(k, r).windows(2) {
                assert!(pairs.insert((w[0], w[1])));
            }
        }
        assert_eq!(pairs.len(), k * (k - 1));
    }

    #[test]
    fn shards_are_disjoint_and_cover_the_study() {
        let cfg = StudyConfig::default();
        let scenes = builtin_scenes(3).unwrap();
        let all = chains(&cfg, &scenes);
        assert_eq!(all.len(), 12 * 6 * 3);
        let n = 7;
        let mut taken = vec![0; all.len()];
        for i in 1..=n {
            let shard = Shard::parse(&format!("{i}/{n}")).unwrap();
            for (p, t) in taken.iter_mut().enumerate() {
                *t += usize::from(shard.takes(p));
            }
        }
        assert!(taken.iter().all(|&t| t == 1));
        for bad in ["0/3", "4/3", "x/3", "3", "1/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_builtin_study_has_two_scenes_in_distribution_and_one_out_of_it() {
        let scenes = builtin_scenes(3).unwrap();
        let reps: Vec<(String, bool, usize)> = scenes
            .iter()
            .map(|s| (s.name().to_owned(), s.ood(), s.repetitions))
            .collect();
        assert_eq!(
            reps,
            vec![
                ("kitchen".to_owned(), false, 1),
                ("storage".to_owned(), false, 1),
                ("workshop".to_owned(), true, 3)
            ]
        );
        assert!(StudyConfig::default().validate().is_ok());
        let twice = StudyConfig {
            conditions: vec![Condition::Ours, Condition::Ours],
            ..StudyConfig::default()
        };
        assert!(twice.validate().is_err());
    }
}
