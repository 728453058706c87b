//! Trials: one participant doing one task under one condition, in virtual time, from a fresh
//! world; and the chains they come in (a participant's tasks in a scene, repetition after
//! repetition, the out-of-distribution library carried along).

use std::path::PathBuf;
use std::time::Duration;

use goalfilter_core::Goal;
use goalfilter_session::{
    Condition, Session, SessionConfig, StepReport, StepTiming, run, virtual_session,
};
use goalfilter_sim::{OperatorConfig, SimulatedOperator};
use goalfilter_skills::{SkillLibrary, load_starter_skills};
use serde::{Deserialize, Serialize};

use crate::error::{EvalError, Result};
use crate::population::{Participant, derive_seed};
use crate::study::{Chain, StudyConfig, StudyScene};

/// One row of `trials.csv`: the trial's coordinates, the participant's parameters and every
/// metric. Nothing in it depends on the machine or the order trials ran in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRow {
    /// The study's seed.
    pub study_seed: u64,
    /// Participant index (0-based), and its id as in scenario files (`p01`, …).
    pub participant: usize,
    /// `p01`, `p02`, ….
    pub participant_id: String,
    /// The participant's top speed, m/s.
    pub speed_m_per_s: f64,
    /// Direction noise relative to speed.
    pub noise: f64,
    /// Reaction delay, s.
    pub reaction_s: f64,
    /// Pauses per second of driving.
    pub pause_rate_per_s: f64,
    /// Drives one axis at a time.
    pub one_axis: bool,
    /// Lets go in the fine phase this often, per second.
    pub fine_trust_rate_per_s: f64,
    /// Watches at most this long, s.
    pub patience_s: f64,
    /// Changes its mind this often, per second of driving.
    pub switch_rate_per_s: f64,
    /// Follows the other goal this long, s.
    pub switch_for_s: f64,
    /// The condition's name.
    pub condition: String,
    /// Where the participant met the condition in its order (0-based).
    pub order: usize,
    /// The scene's name.
    pub scene: String,
    /// The scene is out of distribution.
    pub ood: bool,
    /// 1-based.
    pub repetition: usize,
    /// Index of the task in the scenario.
    pub task_index: usize,
    /// The task's name.
    pub task: String,
    /// Seed of the participant's noise and of the transitions in this trial (the same under
    /// every condition).
    pub trial_seed: u64,
    /// Goals in the task.
    pub goals: usize,
    /// Goals the participant got done.
    pub goals_done: usize,
    /// Times the participant changed its mind in this trial.
    pub switches: usize,
    /// Every goal done within the limit.
    pub success: bool,
    /// Until done or the limit, s.
    pub total_time_s: f64,
    /// With non-idle input, s.
    pub control_time_s: f64,
    /// With assistance blended in, s.
    pub assisted_time_s: f64,
    /// Fraction of assisted-or-inferring time with the MAP goal right (conditions that infer
    /// only).
    pub goal_accuracy: Option<f64>,
    /// Assisted time over inferring time (conditions that infer by transition only).
    pub assist_inference_ratio: Option<f64>,
    /// Goals rejected.
    pub rejected: u64,
    /// Plans the participant corrected (worked against while their goal was confident).
    pub corrected: u64,
    /// Transitions answered.
    pub transitions: u64,
    /// Skill versions learnt.
    pub skills_learnt: u64,
    /// Skills that failed while planning.
    pub skill_failures: u64,
    /// Of the goals the participant pursued, the share recognised: the true goal the MAP goal
    /// above the assistance threshold while it was pursued (conditions that infer only).
    pub goal_recognition: Option<f64>,
    /// Mean time from a goal's start until it was recognised, s.
    pub recognition_time_s: Option<f64>,
    /// Time with assistance blended in while the MAP goal was wrong, s.
    pub confident_wrong_time_s: Option<f64>,
    /// Changes of the MAP goal per goal pursued.
    pub map_changes_per_goal: Option<f64>,
    /// The reliability table of the MAP weight (`steps/right/weight_sum` per tenth of weight,
    /// `;` between; empty for conditions that do not infer), pooled over trials for the
    /// calibration error and the threshold's precision.
    pub calibration: String,
    /// Over the steps whose goal set held the true goal, the mean natural log of its weight
    /// (conditions that infer only).
    pub log_score: Option<f64>,
    /// Share of the steps with a goal set whose set held the true goal.
    pub truth_in_set: Option<f64>,
    /// The participant's trust in the arm when the trial began (0–1; carried from the
    /// condition's trial before).
    #[serde(default)]
    pub reliance: f64,
    /// Its trust when the trial ended.
    #[serde(default)]
    pub trust_end: f64,
    /// Control time travelling (farther than the fine radius from where it heads), s.
    #[serde(default)]
    pub control_travel_s: f64,
    /// Control time in fine alignment near a place, s.
    #[serde(default)]
    pub control_fine_s: f64,
    /// Control time moving a door or drawer by its handle, s.
    #[serde(default)]
    pub control_articulated_s: f64,
    /// Control time correcting the arm after seeing it go astray, s.
    #[serde(default)]
    pub control_correction_s: f64,
    /// Control time while the arm already knew the goal (its MAP goal right and above the
    /// assistance threshold), s (conditions that infer only): what an arbitration could still
    /// take off the participant with the inference it had.
    #[serde(default)]
    pub control_known_s: Option<f64>,
}

/// The ordering of rows in `trials.csv`: by participant, condition order, scene, repetition,
/// task — the order one participant would do them in.
pub fn row_key(r: &TrialRow) -> (usize, usize, String, usize, usize) {
    (
        r.participant,
        r.order,
        r.scene.clone(),
        r.repetition,
        r.task_index,
    )
}

/// One sample of the belief over time, for the belief plot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeliefSample {
    /// Session time, s.
    pub t_s: f64,
    /// The goal.
    pub goal: String,
    /// Its weight.
    pub weight: f64,
    /// α at that step.
    pub alpha: f64,
    /// The participant's true goal at that step.
    pub true_goal: String,
}

/// Which trial's belief to trace: participant 0's first task of the first scene, repetition 1,
/// under `ours` (or the first condition that infers, else the first): (participant, condition,
/// scene index, repetition, task index).
pub fn traced(conditions: &[Condition]) -> (usize, Condition, usize, usize, usize) {
    let condition = [Condition::Ours]
        .into_iter()
        .chain(conditions.iter().copied().filter(|c| c.infers()))
        .chain(conditions.first().copied())
        .find(|c| conditions.contains(c))
        .unwrap_or(Condition::Ours);
    (0, condition, 0, 1, 0)
}

/// [`traced`] for a study's description, in words: participant id, condition, scene,
/// repetition, task number.
pub fn traced_names(
    info: &crate::report::StudyInfo,
) -> (String, &'static str, String, usize, usize) {
    let conditions: Vec<Condition> = info
        .conditions
        .iter()
        .filter_map(|c| Condition::from_name(c))
        .collect();
    let (p, c, s, r, t) = traced(&conditions);
    let scene = info.scenes.get(s).map_or_else(String::new, |s| s.0.clone());
    (format!("p{:02}", p + 1), c.name(), scene, r, t + 1)
}

fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A temporary library file for an out-of-distribution chain, removed when dropped.
struct TempLibrary(PathBuf);

impl TempLibrary {
    /// Removes the file and its journal companions, if there are any.
    fn remove(&self) {
        for suffix in ["", "-wal", "-shm", "-journal"] {
            let mut p = self.0.clone().into_os_string();
            p.push(suffix);
            let _ = std::fs::remove_file(p);
        }
    }
}

impl Drop for TempLibrary {
    fn drop(&mut self) {
        self.remove();
    }
}

struct TrialSpec<'a> {
    participant: &'a Participant,
    chain: Chain,
    scene: &'a StudyScene,
    repetition: usize,
    task_index: usize,
}

impl TrialSpec<'_> {
    fn label(&self) -> String {
        format!(
            "p{:02} {} {} rep {} task {}",
            self.participant.index + 1,
            self.chain.condition.name(),
            self.scene.name(),
            self.repetition,
            self.task_index + 1
        )
    }

    fn seed(&self) -> u64 {
        let coordinates = fnv1a(self.scene.name())
            ^ ((self.repetition as u64) << 48)
            ^ ((self.task_index as u64) << 32);
        derive_seed(self.participant.seed, coordinates)
    }
}

/// Runs a chain: the participant's tasks of the scene, in its order, repetition after
/// repetition. In distribution every trial starts from the starter library; out of
/// distribution from an empty one that the chain's trials share (a temporary file).
/// `trace` collects the belief of the trial [`traced`] names, if it is in this chain.
///
/// # Errors
/// [`EvalError::Session`] or [`EvalError::Library`], naming the trial.
pub fn run_chain(
    cfg: &StudyConfig,
    scenes: &[StudyScene],
    participant: &Participant,
    chain: Chain,
    mut trace: Option<&mut Vec<BeliefSample>>,
) -> Result<Vec<TrialRow>> {
    let scene = &scenes[chain.scene];
    let id = format!("p{:02}", participant.index + 1);
    let order: Vec<usize> = scene
        .scenario
        .tasks_for(&id)
        .iter()
        .filter_map(|t| scene.scenario.tasks.iter().position(|u| u == *t))
        .collect();
    let carried = scene.ood().then(|| {
        TempLibrary(std::env::temp_dir().join(format!(
            "goalfilter-eval-{}-{}-{}-{}-{}.sqlite",
            std::process::id(),
            cfg.seed,
            participant.index,
            chain.condition.name(),
            scene.name()
        )))
    });
    // A file left by a run that was killed starts no chain with its skills.
    if let Some(t) = &carried {
        t.remove();
    }
    let mut rows = Vec::with_capacity(order.len() * scene.repetitions);
    // Trust in the arm follows what the participant saw of it, trial after trial.
    let mut trust = participant.operator.reliance;
    for repetition in 1..=scene.repetitions {
        for &task_index in &order {
            let spec = TrialSpec {
                participant,
                chain,
                scene,
                repetition,
                task_index,
            };
            let library_error = |source| EvalError::Library {
                trial: spec.label(),
                source,
            };
            let library = if let Some(t) = &carried {
                SkillLibrary::open_scratch(&t.0).map_err(library_error)?
            } else {
                let mut l = SkillLibrary::in_memory().map_err(library_error)?;
                load_starter_skills(&mut l, 0).map_err(library_error)?;
                l
            };
            let here = (
                participant.index,
                chain.condition,
                chain.scene,
                repetition,
                task_index,
            );
            let tracing = traced(&cfg.conditions) == here;
            let sink = if tracing { trace.as_deref_mut() } else { None };
            let row = run_trial(cfg, &spec, library, trust, sink)?;
            trust = row.trust_end;
            rows.push(row);
        }
    }
    Ok(rows)
}

#[allow(
    clippy::too_many_lines,
    reason = "one line per column of trials.csv, in its order"
)]
fn run_trial(
    cfg: &StudyConfig,
    spec: &TrialSpec<'_>,
    library: SkillLibrary,
    trust: f64,
    mut trace: Option<&mut Vec<BeliefSample>>,
) -> Result<TrialRow> {
    let session_error = |source| EvalError::Session {
        trial: spec.label(),
        source,
    };
    let seed = spec.seed();
    let task = &spec.scene.scenario.tasks[spec.task_index];
    let condition = spec.chain.condition;
    let session_cfg = SessionConfig {
        seed,
        ..cfg.session.clone()
    };
    let mut session = virtual_session(
        spec.scene.scene.clone(),
        condition,
        session_cfg,
        library,
        cfg.transition_latency,
    )
    .map_err(session_error)?;
    let operator_cfg = OperatorConfig {
        seed,
        reliance: trust,
        ..spec.participant.operator
    };
    let mut operator = SimulatedOperator::new(task.goals.clone(), operator_cfg);
    let traced_from = trace.as_ref().map_or(0, |t| t.len());
    // Every 200 ms: a few pixels apart in the plot, whose bitmap backend draws thick lines
    // between points in the same pixel column across the whole picture.
    let every = (Duration::from_millis(200).as_nanos() / cfg.period.as_nanos().max(1)).max(1);
    let mut step = 0u128;
    let mut on_step = |timing: StepTiming, report: &StepReport, session: &Session| {
        step += 1;
        if let Some(t) = trace.as_deref_mut()
            && step % every == 1
        {
            push_belief(t, timing.now, report, session);
        }
    };
    let summary = run(
        &mut session,
        &mut operator,
        cfg.period,
        cfg.trial_limit,
        &mut goalfilter_session::CountingClock::default(),
        &mut on_step,
    )
    .map_err(session_error)?;
    if let Some(t) = trace {
        annotate_truth(&mut t[traced_from..], &operator, &task.goals);
    }
    let p = &spec.participant.operator;
    let (i, infers) = (&summary.inference, condition.infers());
    let phases = summary.control_by_phase.unwrap_or_default();
    Ok(TrialRow {
        study_seed: cfg.seed,
        participant: spec.participant.index,
        participant_id: format!("p{:02}", spec.participant.index + 1),
        speed_m_per_s: p.speed_m_per_s,
        noise: p.noise,
        reaction_s: p.perception_delay.as_secs_f64(),
        pause_rate_per_s: p.pause_rate_per_s,
        one_axis: p.one_axis,
        fine_trust_rate_per_s: p.fine_trust_rate_per_s,
        patience_s: p.patience.as_secs_f64(),
        switch_rate_per_s: p.switch_rate_per_s,
        switch_for_s: p.switch_for.as_secs_f64(),
        condition: condition.name().to_owned(),
        order: spec.chain.order,
        scene: spec.scene.name().to_owned(),
        ood: spec.scene.ood(),
        repetition: spec.repetition,
        task_index: spec.task_index,
        task: task.name.clone(),
        trial_seed: seed,
        goals: task.goals.len(),
        goals_done: summary.goals_completed,
        switches: operator.switches,
        success: summary.success,
        total_time_s: summary.total_time_s,
        control_time_s: summary.control_time_s,
        assisted_time_s: summary.assisted_time_s,
        goal_accuracy: summary.goal_accuracy.filter(|_| condition.infers()),
        assist_inference_ratio: summary
            .assist_inference_ratio
            .filter(|_| condition.infers()),
        rejected: summary.goals_rejected,
        corrected: summary.plans_corrected,
        transitions: summary.transitions,
        skills_learnt: summary.skills_learnt,
        skill_failures: summary.skill_failures,
        goal_recognition: i.goal_recognition.filter(|_| infers),
        recognition_time_s: i.recognition_time_s.filter(|_| infers),
        confident_wrong_time_s: Some(i.confident_wrong_time_s).filter(|_| infers),
        map_changes_per_goal: i.map_changes_per_goal.filter(|_| infers),
        log_score: i.log_score.filter(|_| infers),
        truth_in_set: i.truth_in_set.filter(|_| infers),
        reliance: trust,
        trust_end: operator.trust(),
        control_travel_s: phases.travel_s,
        control_fine_s: phases.fine_s,
        control_articulated_s: phases.articulated_s,
        control_correction_s: phases.correction_s,
        control_known_s: Some(i.known_control_time_s).filter(|_| infers),
        calibration: if infers {
            i.calibration.to_cell()
        } else {
            String::new()
        },
    })
}

fn push_belief(out: &mut Vec<BeliefSample>, now: Duration, report: &StepReport, session: &Session) {
    for (goal, weight) in session.controller().belief().iter() {
        out.push(BeliefSample {
            t_s: now.as_secs_f64(),
            goal: goal.to_string(),
            weight,
            alpha: report.alpha,
            true_goal: String::new(),
        });
    }
}

/// The participant's goal at each sample: the first of its goals not yet done by then.
fn annotate_truth(samples: &mut [BeliefSample], operator: &SimulatedOperator, goals: &[Goal]) {
    for s in samples {
        let t = Duration::from_secs_f64(s.t_s);
        let done_by = |g: &Goal| operator.done.iter().any(|(d, at)| d == g && *at <= t);
        if let Some(g) = goals.iter().find(|g| !done_by(g)) {
            s.true_goal = g.to_string();
        }
    }
}
