//! A session's settings: where its goal set comes from, how inference and assistance take
//! turns, and [`SessionConfig`] with its documented defaults.

use std::time::Duration;

use goalfilter_core::Config;

use crate::safety::SafetyLimits;

/// Where a session's goal set comes from.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum GoalSource {
    /// The transition model proposes it (the paper's method).
    #[default]
    Proposed,
    /// A fixed set installed at the first step and never changed (the classical
    /// predict-and-blend setting). A prediction counts as right when the MAP goal's object is
    /// the one the true goal's motion heads for.
    Fixed(goalfilter_core::Belief),
    /// The person tells the robot their goal (as SAPS's users did, verbally): the set is that
    /// one goal, installed whenever the person names a new one ([`Session::tell`](super::Session::tell)).
    Told,
}

/// How inference and assistance take turns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Turns {
    /// Both at once (the paper's method): assistance goes on while a new goal set is inferred,
    /// and goal sets are asked for on the schedule whatever the robot is doing.
    #[default]
    Together,
    /// One after the other (the CASPER baseline): no assistance while a transition is in
    /// flight, and no scheduled transition while the robot assists (events — a completion, a
    /// rejection, a change in the scene — still ask).
    OneAtATime,
}

/// Everything a session needs besides its parts.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[allow(
    clippy::struct_excessive_bools,
    reason = "independent switches of the session, each documented, set by the conditions"
)]
pub struct SessionConfig {
    /// The algorithm (the paper's by default); in a configuration file, its own sections.
    #[serde(skip)]
    pub core: Config,
    /// Ask for a new goal set at least this often. Default 5 s.
    #[serde(rename = "transition_period_s", with = "goalfilter_core::serde_secs")]
    pub transition_period: Duration,
    /// "None aligned" for this long is reported and triggers a transition. Default 1 s.
    #[serde(rename = "none_aligned_after_s", with = "goalfilter_core::serde_secs")]
    pub none_aligned_after: Duration,
    /// The human working against a confident MAP goal's assistance for this long corrects its
    /// plan: the episode is learnt from as a correction. It does not reject the goal (issue 16,
    /// `session/watch.rs`). Default 0.5 s. Files written before it was renamed may still call
    /// it `reject_after_s`.
    #[serde(
        rename = "override_after_s",
        alias = "reject_after_s",
        with = "goalfilter_core::serde_secs"
    )]
    pub override_after: Duration,
    /// Weight above which the MAP goal counts as confident. Default 0.8 (the paper's threshold).
    pub confident_weight: f64,
    /// A goal that was confident and whose weight fell below this while the human kept
    /// driving is rejected (the human went elsewhere). Default 0.05.
    pub collapse_weight: f64,
    /// How often the scene's discrete state (what is held, on or in what, which joints are
    /// closed, part-way or open) is compared with the last; a change asks for a new goal set.
    /// Default 0.5 s.
    #[serde(rename = "scene_check_period_s", with = "goalfilter_core::serde_secs")]
    pub scene_check_period: Duration,
    /// Ask ahead which goals may follow the MAP goal once it is done
    /// (`session/anticipate.rs`), so the next goal set is there when it is done. Not in the
    /// paper. Default on (off for the `ours-no-anticipation` ablation and the baselines).
    pub anticipate: bool,
    /// The MAP goal's weight from which its aftermath is asked for. Default 0.5.
    pub anticipate_weight: f64,
    /// How long a goal must have been the MAP goal above `anticipate_weight` first.
    /// Default 0.3 s.
    #[serde(rename = "anticipate_after_s", with = "goalfilter_core::serde_secs")]
    pub anticipate_after: Duration,
    /// A goal of the current set that a new set does not hold stays in the belief when its
    /// weight is above this and it is still possible, not done and not rejected; under the
    /// `carry_over` merge it keeps its share of the old posterior (under `replace` it would
    /// keep nothing, and nothing is kept). A transition samples its set afresh, and a goal the
    /// person has been seen to pursue would otherwise go with the luck of one sample. Not in
    /// the paper (1, off). Default 0.1, chosen on held-out simulated trials (issue 16,
    /// ARCHITECTURE.md).
    pub keep_weight: f64,
    /// Before the person takes the stick, the session asks for its first goal set and waits
    /// for the answer, at most this long: the paper's particle filter holds its goals and
    /// their prior `w_0` "at the start of the interaction". The run counts its times from when
    /// the person starts ([`crate::run()`]). A session that needs no goal set from the
    /// transition model (teleop, a told or fixed set) starts at once; so does every session
    /// with 0 (the version before, whose first goal set came a transition's latency into
    /// the first goal). Default 30 s.
    #[serde(rename = "first_set_wait_s", with = "goalfilter_core::serde_secs")]
    pub first_set_wait: Duration,
    /// With the goal told ([`GoalSource::Told`]: `oracle`, `oracle-plus`), it is told this
    /// long after the person starts it; until then the belief holds the goal told before. A
    /// told goal with a delay is an inference that is always right and recognises each goal
    /// that late: `eval --conditions teleop,oracle-plus` over a few values shows how fast
    /// inference must be for an arbitration to save what it does told at once. Not in the
    /// paper. Default 0.
    #[serde(rename = "told_after_s", with = "goalfilter_core::serde_secs")]
    pub told_after: Duration,
    /// Learn from finished episodes (off for the `ours-no-correction` ablation). Default on.
    pub learn: bool,
    /// Episodes are recorded at most this often, whatever the control rate. Default 10 ms.
    #[serde(rename = "record_period_s", with = "goalfilter_core::serde_secs")]
    pub record_period: Duration,
    /// Ask the transition model at all (off for teleop; set by the condition).
    #[serde(skip)]
    pub transitions: bool,
    /// Ask again after the first goal set (off for the `ours-static-set` ablation; set by the
    /// condition).
    #[serde(skip)]
    pub repropose: bool,
    /// Where the goal set comes from (set by the condition).
    #[serde(skip)]
    pub goals: GoalSource,
    /// How inference and assistance take turns (set by the condition).
    #[serde(skip)]
    pub turns: Turns,
    /// Tell the human, with each step, the goal the arm would carry on toward alone if they
    /// let go now ([`StepReport::offer`](super::StepReport::offer); a line on a display, or a spoken "I can take it
    /// from here"), so they need not find out by letting go. Default off (the paper's
    /// robot says nothing); on in `ours-plus` (set by the condition).
    #[serde(skip)]
    pub announce: bool,
    /// The safety limits; the workspace is the scene's. In a configuration file, its own
    /// section.
    #[serde(skip)]
    pub safety: SafetyLimits,
    /// Wall-clock time of the session's start, for stamping skill versions (the session reads
    /// no clock).
    #[serde(skip)]
    pub epoch_unix_ms: i64,
    /// Seed of the transitions (from the command line).
    #[serde(skip)]
    pub seed: u64,
}

impl Default for SessionConfig {
    fn default() -> Self {
        Self {
            core: Config::default(),
            transition_period: Duration::from_secs(5),
            none_aligned_after: Duration::from_secs(1),
            override_after: Duration::from_millis(500),
            confident_weight: 0.8,
            collapse_weight: 0.05,
            scene_check_period: Duration::from_millis(500),
            anticipate: true,
            anticipate_weight: 0.5,
            anticipate_after: Duration::from_millis(300),
            keep_weight: 0.1,
            first_set_wait: Duration::from_secs(30),
            told_after: Duration::ZERO,
            learn: true,
            record_period: Duration::from_millis(10),
            transitions: true,
            repropose: true,
            goals: GoalSource::Proposed,
            turns: Turns::Together,
            announce: false,
            safety: SafetyLimits::default(),
            epoch_unix_ms: 0,
            seed: 0,
        }
    }
}
