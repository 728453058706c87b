//! Putting a session together for a condition: the parts every demo, test and (later) the
//! evaluation use, so they all run the same session code.

use std::time::Duration;

use goalfilter_core::Arbitration;
use goalfilter_core::transition::{MergePolicy, Stopping};
use goalfilter_llm::{BuiltinProposer, TransitionJobs, VirtualTransitions};
use goalfilter_sim::{Scene, SimConfig, World};
use goalfilter_skills::{
    Budget, DemonstrationWriter, DemonstrationWriterConfig, SkillLibrary, SkillPlanner, SkillRunner,
};

use crate::error::SessionError;
use crate::session::{GoalSource, Session, SessionConfig, Turns};
use crate::skill_jobs::{InlineSkills, SkillJobs, SkillWork};
use crate::workcell::Workcell;

/// A way of assisting, as the paper's study compares them, or an ablation of ours. Each is a
/// configuration of the same session code ([`Condition::configure`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Condition {
    /// The paper's method with its defaults.
    Ours,
    /// No assistance, no inference.
    Teleop,
    /// Predict-and-blend over a fixed goal set of every object with straight-line assistance
    /// (Dragan & Srinivasa 2013; Javdani et al. 2018): the paper's method with the set fixed
    /// (its "special case"), goals `reach(OBJECT)`, no skills.
    Static,
    /// Our re-implementation of CASPER's scheme as the paper describes it (not the authors'
    /// code): the same parallel proposals, a fixed number of them (the vote), commit to the
    /// hypothesis once it passes 0.8 and drive its skill alone (α = 1) until the human
    /// overrides; no assistance while it infers, no re-inference while it drives, no learning.
    Casper,
    /// The true goal is told (as SAPS's users said theirs), the same skills, and SAPS-style
    /// blending by agreement (α = 0.5·sigmoid(10·(cos − 0.5))): an upper bound on inference.
    Oracle,
    /// The true goal is told, as in [`Condition::Oracle`], with `ours-plus`' arbitration and
    /// announcement ([`Condition::OursPlus`]): what that arbitration gives with perfect
    /// inference, so that the gap between the two is inference's.
    OraclePlus,
    /// Ours with the goal set proposed once, at the start, and never again.
    OursStaticSet,
    /// Ours without the Good–Turing stop: every transition counts a fixed number of proposals
    /// (one batch, K).
    OursFixedN,
    /// Ours without the weight cap (a goal's weight may reach 1).
    OursNoCap,
    /// Ours with the skill library never updated from the human's corrections.
    OursNoCorrection,
    /// Ours without goal persistence (no switching rate: the paper's update alone).
    OursNoPersistence,
    /// Ours without the feasibility of goals (a pick with the hand full, or of an oven, keeps
    /// its weight).
    OursNoFeasibility,
    /// Ours in the paper's closed world: no probability outside the goal set, and the weight of
    /// a goal that becomes impossible goes to the goals left.
    OursClosedWorld,
    /// Ours with the paper's merge: a new goal set replaces the belief (no evidence carried).
    OursReplace,
    /// Ours comparing the smoothed input with each goal's assistive action of the moment, as
    /// the paper's text reads (no averaged `a_R`: `observation.average_assistance` off).
    OursUnaveraged,
    /// Ours with the belief as it was before it was fitted: β = 10 /s, no persistence, no
    /// feasibility, the closed world, the paper's replace merge, the `a_R` of the moment.
    OursUnfitted,
    /// Ours with evidence from progress as well (Dragan & Srinivasa 2013): each goal's weight
    /// also grows with the distance the human's input moves the hand toward where the goal
    /// next needs it (`observation.progress_per_m` = [`PROGRESS_PER_M`]).
    OursProgress,
    /// Ours with an arbitration of our own ([`Arbitration::AgreeAndCarry`]): α grows with the
    /// belief's confidence and the human's agreement with the plan, up to 0.6, and when the
    /// human lets go of a confident goal whose plan they were following, the robot carries on
    /// along it alone until they move again. Safety limits as every condition's.
    OursPlus,
    /// The progress likelihood alone, without the paper's cosine (β = 0,
    /// `progress_per_m` = 2 × [`PROGRESS_PER_M`]): the ablation of [`Condition::OursProgress`].
    OursProgressOnly,
    /// Ours without asking ahead: the goal set for after a goal is asked for once the goal is
    /// done, as in the paper ([`SessionConfig::anticipate`] off).
    OursNoAnticipation,
    /// Ours without the evidence from rest: the belief is not updated while the human is idle,
    /// as in the paper (`observation.rest_evidence_per_s` = 0).
    OursNoRest,
    /// Ours without keeping goals a new set lacks: a transition's set replaces the goals that
    /// persist not ([`SessionConfig::keep_weight`] = 1).
    OursNoKeep,
    /// Ours with the MAP goal the plain argmax of the weights, as in the paper, not held
    /// against near-equal rivals (`observation.map_margin` = 0).
    OursArgmax,
}

/// The progress likelihood's strength in `ours-progress`, per metre moved toward a goal's
/// anchor. Ours: the best predictive log score of the true goal among 10, 30 and 100 per metre
/// on the default study's scenes with 36 participants, with β = 3 /s beside it; beside the
/// refitted β = 5 /s, 10 and 30 change the log score little (−1.63 and −1.68 against −1.61 in
/// distribution, −2.13 and −2.08 against −2.14 out of it).
pub const PROGRESS_PER_M: f64 = 30.0;

impl Condition {
    /// Every condition, by name.
    pub const ALL: [Self; 23] = [
        Self::Ours,
        Self::Teleop,
        Self::Static,
        Self::Casper,
        Self::Oracle,
        Self::OursStaticSet,
        Self::OursFixedN,
        Self::OursNoCap,
        Self::OursNoCorrection,
        Self::OursNoPersistence,
        Self::OursNoFeasibility,
        Self::OursClosedWorld,
        Self::OursReplace,
        Self::OursUnaveraged,
        Self::OursUnfitted,
        Self::OursProgress,
        Self::OursProgressOnly,
        Self::OursNoAnticipation,
        Self::OursNoRest,
        Self::OursNoKeep,
        Self::OursArgmax,
        Self::OursPlus,
        Self::OraclePlus,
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
            Self::Static => "static",
            Self::Casper => "casper",
            Self::Oracle => "oracle",
            Self::OursStaticSet => "ours-static-set",
            Self::OursFixedN => "ours-fixed-n",
            Self::OursNoCap => "ours-no-cap",
            Self::OursNoCorrection => "ours-no-correction",
            Self::OursNoPersistence => "ours-no-persistence",
            Self::OursNoFeasibility => "ours-no-feasibility",
            Self::OursClosedWorld => "ours-closed-world",
            Self::OursReplace => "ours-replace",
            Self::OursUnaveraged => "ours-unaveraged",
            Self::OursUnfitted => "ours-unfitted",
            Self::OursProgress => "ours-progress",
            Self::OursProgressOnly => "ours-progress-only",
            Self::OursNoAnticipation => "ours-no-anticipation",
            Self::OursNoRest => "ours-no-rest",
            Self::OursNoKeep => "ours-no-keep",
            Self::OursArgmax => "ours-argmax",
            Self::OursPlus => "ours-plus",
            Self::OraclePlus => "oracle-plus",
        }
    }

    /// True for the conditions that infer a goal (whose goal accuracy means something).
    pub fn infers(self) -> bool {
        !matches!(self, Self::Teleop | Self::Oracle | Self::OraclePlus)
    }

    /// The session settings of this condition on `scene`, from `cfg` (ours).
    pub fn configure(self, mut cfg: SessionConfig, scene: &Scene) -> SessionConfig {
        match self {
            Self::Ours => {}
            Self::Teleop => {
                cfg.core.arbitration = Arbitration::Teleop;
                cfg.transitions = false;
                cfg.learn = false;
            }
            Self::Static => {
                let every_object = scene
                    .objects
                    .iter()
                    .map(|o| goalfilter_core::Goal::new("reach", o.id.as_str()));
                if let Ok(set) = goalfilter_core::Belief::uniform(every_object) {
                    cfg.goals = GoalSource::Fixed(set);
                }
                cfg.transitions = false;
                cfg.learn = false;
            }
            Self::Casper => {
                cfg.core.arbitration = Arbitration::FullAutonomy {
                    commit_confidence: 0.8,
                    override_cos: 0.0,
                };
                cfg.core.coverage.stopping = Stopping::Fixed {
                    samples: cfg.core.coverage.samples_per_batch,
                };
                cfg.turns = Turns::OneAtATime;
                cfg.learn = false;
                cfg.anticipate = false;
                cfg.keep_weight = 1.0;
                cfg.core.observation.map_margin = 0.0;
            }
            Self::Oracle => {
                cfg.core.arbitration = Arbitration::CosineSigmoid {
                    steepness: 10.0,
                    midpoint_cos: 0.5,
                    max_alpha: 0.5,
                };
                cfg.goals = GoalSource::Told;
                // Told, the goal is never outside the set.
                cfg.core.observation.open_world = false;
                cfg.transitions = false;
            }
            Self::OraclePlus => {
                cfg.core.arbitration =
                    Arbitration::defaults_of("agree_and_carry").unwrap_or_default();
                cfg.announce = true;
                cfg.goals = GoalSource::Told;
                cfg.core.observation.open_world = false;
                cfg.transitions = false;
            }
            Self::OursStaticSet => cfg.repropose = false,
            Self::OursFixedN => {
                cfg.core.coverage.stopping = Stopping::Fixed {
                    samples: cfg.core.coverage.samples_per_batch,
                };
            }
            Self::OursNoCap => cfg.core.observation.weight_cap = 1.0,
            Self::OursNoCorrection => cfg.learn = false,
            Self::OursNoPersistence => cfg.core.observation.switch_rate_per_s = 0.0,
            Self::OursNoFeasibility => cfg.core.observation.feasibility = false,
            Self::OursClosedWorld => cfg.core.observation.open_world = false,
            Self::OursReplace => cfg.core.merge = MergePolicy::Replace,
            Self::OursUnaveraged => cfg.core.observation.average_assistance = false,
            Self::OursUnfitted => {
                let o = &mut cfg.core.observation;
                (o.beta_per_s, o.switch_rate_per_s, o.feasibility) = (10.0, 0.0, false);
                (o.open_world, o.average_assistance) = (false, false);
                (o.rest_evidence_per_s, o.map_margin) = (0.0, 0.0);
                cfg.core.merge = MergePolicy::Replace;
                cfg.anticipate = false;
                cfg.keep_weight = 1.0;
            }
            Self::OursProgress => cfg.core.observation.progress_per_m = PROGRESS_PER_M,
            Self::OursPlus => {
                cfg.core.arbitration =
                    Arbitration::defaults_of("agree_and_carry").unwrap_or_default();
                cfg.announce = true;
            }
            Self::OursProgressOnly => {
                cfg.core.observation.beta_per_s = 0.0;
                cfg.core.observation.progress_per_m = 2.0 * PROGRESS_PER_M;
            }
            Self::OursNoAnticipation => cfg.anticipate = false,
            Self::OursNoRest => cfg.core.observation.rest_evidence_per_s = 0.0,
            Self::OursNoKeep => cfg.keep_weight = 1.0,
            Self::OursArgmax => cfg.core.observation.map_margin = 0.0,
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

/// A session of `condition` on `scene`, in the simulator, with `transitions` and `skills`.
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
    session_in(
        World::new(scene, SimConfig::default()),
        condition,
        cfg,
        transitions,
        skills,
    )
}

/// A session of `condition` acting in `workcell` (a robot behind a bridge, or a fake), with
/// `transitions` and `skills`.
///
/// # Errors
/// [`SessionError`] when the configuration fails.
pub fn session_in<W: Workcell>(
    workcell: W,
    condition: Condition,
    cfg: SessionConfig,
    transitions: Box<dyn TransitionJobs>,
    skills: Box<dyn SkillJobs>,
) -> Result<Session<W>, SessionError> {
    let cfg = condition.configure(cfg, workcell.scene());
    Session::new(workcell, cfg, transitions, skills)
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
    virtual_session_in(
        World::new(scene, SimConfig::default()),
        condition,
        cfg,
        library,
        latency,
    )
}

/// [`virtual_session`] acting in `workcell` (a robot behind a bridge, say): the built-in
/// proposer answering after `latency`, and skill jobs done inline.
///
/// # Errors
/// As [`session_in`].
pub fn virtual_session_in<W: Workcell>(
    workcell: W,
    condition: Condition,
    cfg: SessionConfig,
    library: SkillLibrary,
    latency: Duration,
) -> Result<Session<W>, SessionError> {
    let transitions = VirtualTransitions::new(Box::new(BuiltinProposer::default()), latency);
    let ahead = VirtualTransitions::new(Box::new(BuiltinProposer::default()), latency);
    let skills = InlineSkills::new(skill_work(library)?);
    Ok(session_in(
        workcell,
        condition,
        cfg,
        Box::new(transitions),
        Box::new(skills),
    )?
    .with_anticipation(Box::new(ahead)))
}
