//! Putting a session together for a condition: the parts every demo, test and (later) the
//! evaluation use, so they all run the same session code.

use std::time::Duration;

use goalfilter_core::Arbitration;
use goalfilter_llm::{BuiltinProposer, TransitionJobs, VirtualTransitions};
use goalfilter_sim::{Scene, SimConfig, World};
use goalfilter_skills::{
    Budget, DemonstrationWriter, DemonstrationWriterConfig, SkillLibrary, SkillPlanner, SkillRunner,
};

use crate::error::SessionError;
use crate::session::{Session, SessionConfig};
use crate::skill_jobs::{InlineSkills, SkillJobs, SkillWork};

/// A way of assisting, as the paper's study compares them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// The paper's method with its defaults.
    Ours,
    /// No assistance, no inference.
    Teleop,
}

impl Condition {
    /// Every condition, by name.
    pub const ALL: [Self; 2] = [Self::Ours, Self::Teleop];

    /// The condition called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The condition's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ours => "ours",
            Self::Teleop => "teleop",
        }
    }

    /// The session settings of this condition.
    pub fn configure(self, mut cfg: SessionConfig) -> SessionConfig {
        if self == Self::Teleop {
            cfg.core.arbitration = Arbitration::Teleop;
            cfg.transitions = false;
            cfg.learn = false;
        }
        cfg
    }
}

/// The skill work of every condition: the planner over `library` in a sandbox with the default
/// budget, and the demonstration writer.
///
/// # Errors
/// [`SessionError::Skills`] when the sandbox cannot be made.
pub fn skill_work(library: SkillLibrary) -> Result<SkillWork, SessionError> {
    Ok(SkillWork {
        planner: SkillPlanner::new(library, SkillRunner::new(Budget::default())?),
        writer: Box::new(DemonstrationWriter::new(
            DemonstrationWriterConfig::default(),
        )?),
    })
}

/// A session of `condition` on `scene` with `transitions` and `skills`.
///
/// # Errors
/// [`SessionError`] when the configuration fails.
pub fn session(
    scene: Scene,
    condition: Condition,
    cfg: SessionConfig,
    transitions: Box<dyn TransitionJobs>,
    skills: Box<dyn SkillJobs>,
) -> Result<Session, SessionError> {
    Session::new(
        World::new(scene, SimConfig::default()),
        condition.configure(cfg),
        transitions,
        skills,
    )
}

/// A virtual-time [`session`] with the built-in proposer, whose answers arrive `latency` after
/// they were asked for, and skill jobs done inline.
///
/// # Errors
/// As [`session`].
pub fn virtual_session(
    scene: Scene,
    condition: Condition,
    cfg: SessionConfig,
    library: SkillLibrary,
    latency: Duration,
) -> Result<Session, SessionError> {
    let transitions = VirtualTransitions::new(
        Box::new(BuiltinProposer::default()),
        cfg.core.coverage.clone(),
        latency,
    );
    let skills = InlineSkills::new(skill_work(library)?);
    session(
        scene,
        condition,
        cfg,
        Box::new(transitions),
        Box::new(skills),
    )
}
