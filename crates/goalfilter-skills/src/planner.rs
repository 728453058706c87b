//! From a goal to a plan, outside the tick: retrieve the goal's skill from the library, run it
//! in the sandbox against the scene, and record the run against the skill version. A goal
//! without a skill, whose skill declines it, or whose skill fails or runs over a budget, gets no
//! plan — the core's tracker then falls back to the straight line toward the goal's object.

use goalfilter_core::{Goal, Plan};

use crate::api::{SkillRunner, SkillScene};
use crate::error::SkillError;
use crate::library::{Match, SkillLibrary, object_kinds};

/// What happened when a plan was asked for.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanOutcome {
    /// The skill `label` v`version` yielded a plan.
    Planned {
        /// The plan.
        plan: Plan,
        /// The skill used.
        label: String,
        /// Its version.
        version: u32,
        /// Found by exact label or by kind.
        matched: Match,
    },
    /// The library has no skill for the goal (straight-line fallback).
    NoSkill,
    /// The skill found does not plan for this goal's shape (it called `decline(why)`;
    /// straight-line fallback). Not recorded as a failure.
    Declined {
        /// The skill.
        label: String,
        /// Its version.
        version: u32,
        /// Why, in the script's words.
        reason: String,
    },
    /// The skill failed; the failure was recorded against its version (straight-line fallback).
    Failed {
        /// The skill.
        label: String,
        /// Its version.
        version: u32,
        /// Why.
        error: SkillError,
    },
}

impl PlanOutcome {
    /// The plan, if there is one.
    pub fn plan(&self) -> Option<&Plan> {
        match self {
            Self::Planned { plan, .. } => Some(plan),
            _ => None,
        }
    }
}

/// Retrieves and runs skills, keeping their statistics.
#[derive(Debug)]
pub struct SkillPlanner {
    /// The library skills come from.
    pub library: SkillLibrary,
    runner: SkillRunner,
}

impl SkillPlanner {
    /// A planner over `library`, running scripts in `runner`.
    pub fn new(library: SkillLibrary, runner: SkillRunner) -> Self {
        Self { library, runner }
    }

    /// The runner (for dry runs by the skill writers).
    pub fn runner(&self) -> &SkillRunner {
        &self.runner
    }

    /// Asks `writer` for a skill from `request` and saves it after a dry run ([`crate::learn`]),
    /// under the kind of the goal's object; returns the new version.
    ///
    /// # Errors
    /// As [`crate::learn`]; the previous version stays.
    pub fn learn(
        &mut self,
        writer: &mut dyn crate::writer::SkillWriter,
        request: &crate::writer::WriteRequest<'_>,
        at_unix_ms: i64,
    ) -> Result<u32, SkillError> {
        let kind = request
            .scene
            .object(&request.goal.object)
            .map_or("object", |o| object_kinds(o)[0]);
        crate::writer::learn(
            &mut self.library,
            writer,
            &self.runner,
            request,
            kind,
            at_unix_ms,
        )
    }

    /// A plan for `goal` in `scene`, recording the run (at `at_unix_ms`) against the skill.
    ///
    /// # Errors
    /// [`SkillError::Library`] only when the library itself fails; a failing skill is an
    /// outcome, not an error.
    pub fn plan(
        &mut self,
        goal: &Goal,
        scene: &SkillScene,
        at_unix_ms: i64,
    ) -> Result<PlanOutcome, SkillError> {
        let Some(object) = scene.object(&goal.object) else {
            return Ok(PlanOutcome::NoSkill);
        };
        let kinds = object_kinds(object);
        let Some(found) = self.library.retrieve(goal, &kinds)? else {
            return Ok(PlanOutcome::NoSkill);
        };
        let (label, version) = (found.key.label, found.version.version);
        match self.runner.plan(&label, &found.version.source, goal, scene) {
            Ok(plan) => {
                self.library
                    .record_run(&label, version, Ok(()), at_unix_ms)?;
                Ok(PlanOutcome::Planned {
                    plan,
                    label,
                    version,
                    matched: found.matched,
                })
            }
            Err(SkillError::Declined { reason, .. }) => Ok(PlanOutcome::Declined {
                label,
                version,
                reason,
            }),
            Err(error) => {
                let message = format!("{goal}: {error}");
                self.library
                    .record_run(&label, version, Err(&message), at_unix_ms)?;
                Ok(PlanOutcome::Failed {
                    label,
                    version,
                    error,
                })
            }
        }
    }
}
