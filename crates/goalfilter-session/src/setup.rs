//! Putting a session together for a condition: the parts every demo, test and (later) the
//! evaluation use, so they all run the same session code.

use std::time::Duration;

use goalfilter_core::Arbitration;
use goalfilter_core::transition::Stopping;
use goalfilter_llm::{BuiltinProposer, TransitionJobs, VirtualTransitions};
use goalfilter_sim::{Scene, SimConfig, World};
use goalfilter_skills::{
    Budget, DemonstrationWriter, DemonstrationWriterConfig, SkillLibrary, SkillPlanner, SkillRunner,
};

use crate::error::SessionError;
use crate::session::{Session, SessionConfig};
use crate::skill_jobs::{InlineSkills, SkillJobs, SkillWork};

/// A way of assisting, as the paper's study compares them, or an ablation of ours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Condition {
    /// The paper's method with its defaults.
    Ours,
    /// No assistance, no inference.
    Teleop,
    /// Ours with the goal set proposed once, at the start, and never again.
    OursStaticSet,
    /// Ours without the Good–Turing stop: every transition counts a fixed number of proposals
    /// (one batch, K).
    OursFixedN,
    /// Ours without the weight cap (a goal's weight may reach 1).
    OursNoCap,
    /// Ours with the skill library never updated from the human's corrections.
    OursNoCorrection,
}

impl Condition {
    /// Every condition, by name.
    pub const ALL: [Self; 6] = [
        Self::Ours,
        Self::Teleop,
        Self::OursStaticSet,
        Self::OursFixedN,
        Self::OursNoCap,
        Self::OursNoCorrection,
    ];

    /// The condition called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The condition's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ours => "ours",
            Self::Teleop => "teleop",
            Self::OursStaticSet => "ours-static-set",
            Self::OursFixedN => "ours-fixed-n",
            Self::OursNoCap => "ours-no-cap",
            Self::OursNoCorrection => "ours-no-correction",
        }
    }

    /// The session settings of this condition, from `cfg` (ours).
    pub fn configure(self, mut cfg: SessionConfig) -> SessionConfig {
        match self {
            Self::Ours => {}
            Self::Teleop => {
                cfg.core.arbitration = Arbitration::Teleop;
                cfg.transitions = false;
                cfg.learn = false;
            }
            Self::OursStaticSet => cfg.repropose = false,
            Self::OursFixedN => {
                cfg.core.coverage.stopping = Stopping::Fixed {
                    samples: cfg.core.coverage.samples_per_batch,
                };
            }
            Self::OursNoCap => cfg.core.observation.weight_cap = 1.0,
            Self::OursNoCorrection => cfg.learn = false,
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
