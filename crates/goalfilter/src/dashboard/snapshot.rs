//! What the dashboard shows of one moment of a session, as the JSON the page reads: the
//! scene's objects and joints, the hand, the goal set with its weights and the MAP goal's plan,
//! α, the transition job, the recent history and the human's input.
//!
//! A snapshot is filled in place ([`Snapshot::fill`]): its lists and strings keep their storage
//! from one moment to the next (elements a shorter list no longer needs wait in a spare list), so
//! once it has seen the session's sizes, filling it on the control thread allocates nothing.

use std::fmt::Write as _;

use goalfilter_core::{HistoryEvent, PerceivedState};
use goalfilter_session::{Session, StepReport, TransitionStats, Workcell};
use serde::{Serialize, Serializer};

/// Events of the history a snapshot carries at most (the newest).
const HISTORY: usize = 12;

/// One object as drawn: where it is, how big, and its joint's state.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub(crate) struct ObjectView {
    pub id: String,
    /// World position of its centre.
    pub position_m: [f64; 3],
    /// Full extent along the object's own axes.
    pub size_m: [f64; 3],
    /// Rotation about the world's z axis, radians (the top view turns the box by it).
    pub yaw_rad: f64,
    /// Fraction of the joint's range it is open (doors, drawers).
    pub open: Option<f64>,
    /// In the gripper.
    pub held: bool,
}

/// One goal of the set.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub(crate) struct GoalView {
    pub goal: String,
    pub weight: f64,
}

/// One event of the history.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub(crate) struct EventView {
    pub t_s: f64,
    /// `completed`, `rejected` or `none aligned`.
    pub kind: &'static str,
    /// The goal, empty for `none aligned` (sent as `null`).
    #[serde(serialize_with = "null_if_empty")]
    pub goal: String,
}

fn null_if_empty<S: Serializer>(text: &str, s: S) -> Result<S::Ok, S::Error> {
    if text.is_empty() {
        s.serialize_none()
    } else {
        s.serialize_str(text)
    }
}

/// The step costs since the previous snapshot, as the page shows them (what the control thread
/// spent in `Session::step`, on its own clock).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub(crate) struct TickView {
    pub step_mean_us: f64,
    pub step_max_us: f64,
    /// The largest step cost of the whole run so far.
    pub step_worst_us: f64,
    /// Steps since the previous snapshot.
    pub steps_since: u64,
    /// Steps that started after the next one was due, since the run began.
    pub deadline_misses: u64,
    /// The control rate.
    pub rate_hz: f64,
}

impl TickView {
    /// Made-up step costs, for tests.
    #[cfg(test)]
    pub(crate) fn sample() -> Self {
        Self {
            step_mean_us: 10.0,
            step_max_us: 20.0,
            step_worst_us: 30.0,
            steps_since: 5,
            deadline_misses: 0,
            rate_hz: 100.0,
        }
    }
}

/// A moment of a session.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
#[allow(
    clippy::struct_excessive_bools,
    reason = "independent facts of one moment, each a field of the page's JSON"
)]
pub(crate) struct Snapshot {
    /// Session time.
    pub t_s: f64,
    pub scene: String,
    /// The workspace's corners (min, max).
    pub workspace_m: [[f64; 3]; 2],
    pub objects: Vec<ObjectView>,
    /// The end effector.
    pub ee_m: [f64; 3],
    pub gripper_closed: bool,
    pub goals: Vec<GoalView>,
    /// Index of the MAP goal in `goals`.
    pub map: Option<usize>,
    /// The probability that the person's goal is none of `goals` (0 in a closed world).
    pub outside: f64,
    /// The weight above which the robot helps.
    pub confident_weight: f64,
    /// The MAP goal's remaining waypoints, in the world frame.
    pub plan_m: Vec<[f64; 3]>,
    pub alpha: f64,
    /// The arm moves on its own: the human let go and the arbitration still blends in a
    /// goal's action (`ours-plus` carrying on along the plan the human was following, or
    /// `casper`'s autonomy), so α is that goal's alone.
    pub carrying: bool,
    /// The goal the session announces it would carry on toward if the human let go
    /// (`ours-plus`); empty when it announces nothing.
    pub offer: String,
    pub inferring: bool,
    /// Transitions requested and answered (a new answer is a new goal set).
    pub transitions: [u64; 2],
    /// How the last answered transition reached its goal set (zeros before the first).
    pub last_set: TransitionStats,
    pub history: Vec<EventView>,
    /// The human's input this step.
    pub human_m_per_s: [f64; 3],
    pub human_active: bool,
    /// The command sent to the robot.
    pub sent_m_per_s: [f64; 3],
    pub steps: u64,
    pub control_time_s: f64,
    pub assisted_time_s: f64,
    pub ticks: TickView,
    /// The run's inference measures so far (a simulated person only: zeros otherwise).
    pub inference: InferenceView,
    /// Elements the lists above no longer need, kept with their storage.
    #[serde(skip)]
    spare: Spare,
}

/// The inference measures so far, as `run` hands them to its watcher with each step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub(crate) struct InferenceView {
    /// Goals the person has pursued so far.
    pub goals: u32,
    /// Of those, the ones whose true goal became the MAP goal above the threshold.
    pub recognised: u32,
    /// Changes of the MAP goal so far.
    pub map_changes: u32,
    /// Time assistance was blended in toward a wrong goal, s.
    pub confident_wrong_s: f64,
}

impl From<goalfilter_session::inference::InferenceSoFar> for InferenceView {
    fn from(i: goalfilter_session::inference::InferenceSoFar) -> Self {
        Self {
            goals: i.goals,
            recognised: i.recognised,
            map_changes: i.map_changes,
            confident_wrong_s: i.confident_wrong.as_secs_f64(),
        }
    }
}

/// What a shorter list gave back, for a longer one to take again.
#[derive(Debug, Clone, Default, PartialEq)]
struct Spare {
    objects: Vec<ObjectView>,
    goals: Vec<GoalView>,
    history: Vec<EventView>,
    /// The MAP goal's plan as the session gives it, before it becomes `plan_m`.
    plan_m: Vec<nalgebra::Vector3<f64>>,
}

/// Makes `list` `n` long, moving what it drops into `spare` and taking what it needs from there
/// first.
fn resize_kept<T: Default>(list: &mut Vec<T>, spare: &mut Vec<T>, n: usize) {
    while list.len() > n {
        if let Some(x) = list.pop() {
            spare.push(x);
        }
    }
    while list.len() < n {
        list.push(spare.pop().unwrap_or_default());
    }
}

/// `text` becomes what `value` displays as, in the storage it has.
fn set_text(text: &mut String, value: impl std::fmt::Display) {
    text.clear();
    let _ = write!(text, "{value}");
}

fn xyz(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn fill_objects(out: &mut Vec<ObjectView>, spare: &mut Vec<ObjectView>, seen: &PerceivedState) {
    resize_kept(out, spare, seen.objects.len());
    for (view, o) in out.iter_mut().zip(&seen.objects) {
        let (_, _, yaw) = o.world_from_object.orientation.euler_angles();
        set_text(&mut view.id, o.id.as_str());
        view.position_m = xyz(&o.world_from_object.position_m);
        view.size_m = xyz(&o.size_m);
        view.yaw_rad = yaw;
        view.open = o
            .joint
            .as_ref()
            .map(|j| ((j.value - j.lower) / (j.upper - j.lower)).clamp(0.0, 1.0));
        view.held = seen.held.as_ref() == Some(&o.id);
    }
}

/// The newest [`HISTORY`] events, oldest first.
fn fill_history(
    out: &mut Vec<EventView>,
    spare: &mut Vec<EventView>,
    history: &goalfilter_core::History,
) {
    let n = history.len().min(HISTORY);
    resize_kept(out, spare, n);
    let newest = history.events().rev().take(n);
    for (view, e) in out.iter_mut().rev().zip(newest) {
        view.t_s = e.t().as_secs_f64();
        match e {
            HistoryEvent::Completed { goal, .. } => {
                view.kind = "completed";
                set_text(&mut view.goal, goal);
            }
            HistoryEvent::Rejected { goal, .. } => {
                view.kind = "rejected";
                set_text(&mut view.goal, goal);
            }
            HistoryEvent::NoneAligned { .. } => {
                view.kind = "none aligned";
                view.goal.clear();
            }
        }
    }
}

impl Snapshot {
    /// The session as it is after the step at `now` that `report` describes.
    pub(crate) fn of<W: Workcell>(
        now: std::time::Duration,
        report: &StepReport,
        session: &Session<W>,
        period_s: f64,
        ticks: TickView,
    ) -> Self {
        let mut snapshot = Self::default();
        snapshot.fill(now, report, session, period_s, ticks);
        snapshot
    }

    /// [`Snapshot::of`] into this snapshot's storage.
    pub(crate) fn fill<W: Workcell>(
        &mut self,
        now: std::time::Duration,
        report: &StepReport,
        session: &Session<W>,
        period_s: f64,
        ticks: TickView,
    ) {
        let seen = session.perceived();
        let scene = session.workcell().scene();
        let belief = session.controller().belief();
        let map = session.controller().map().map(|(i, _)| i);
        let ws = &scene.workspace;
        let stats = &session.stats;
        self.t_s = now.as_secs_f64();
        set_text(&mut self.scene, &scene.name);
        self.workspace_m = [xyz(&ws.min_m), xyz(&ws.max_m)];
        fill_objects(&mut self.objects, &mut self.spare.objects, seen);
        self.ee_m = xyz(&seen.robot.world_from_ee.position_m);
        self.gripper_closed = seen.robot.gripper == goalfilter_core::Gripper::Closed;
        resize_kept(&mut self.goals, &mut self.spare.goals, belief.len());
        for (view, (g, w)) in self.goals.iter_mut().zip(belief.iter()) {
            set_text(&mut view.goal, g);
            view.weight = w;
        }
        self.map = map.map(|i| i.0);
        self.outside = belief.outside();
        self.confident_weight = session.cfg.confident_weight;
        session.map_plan_m(&mut self.spare.plan_m);
        self.plan_m.clear();
        self.plan_m.extend(self.spare.plan_m.iter().map(xyz));
        self.alpha = report.alpha;
        self.carrying = !report.human_active && report.alpha > 0.0;
        match &report.offer {
            Some(goal) => set_text(&mut self.offer, goal),
            None => self.offer.clear(),
        }
        self.inferring = report.inferring;
        self.transitions = [stats.transitions.0, stats.transitions.1];
        self.last_set = stats.last_transition;
        fill_history(
            &mut self.history,
            &mut self.spare.history,
            session.history(),
        );
        self.human_m_per_s = xyz(&report.human.linear_m_per_s);
        self.human_active = report.human_active;
        self.sent_m_per_s = xyz(&report.sent.twist.linear_m_per_s);
        self.steps = stats.steps;
        #[allow(clippy::cast_precision_loss)] // step counts far below 2^52
        {
            self.control_time_s = stats.control_steps as f64 * period_s;
            self.assisted_time_s = stats.assisted_steps as f64 * period_s;
        }
        self.ticks = ticks;
        // The caller sets what the run's measures say, when it has them.
        self.inference = InferenceView::default();
    }

    /// A small made-up snapshot at `t_s` (two goals), for tests of the web side.
    #[cfg(test)]
    pub(crate) fn sample(t_s: f64) -> Self {
        Self {
            t_s,
            scene: "test".to_owned(),
            workspace_m: [[-1.0, -1.0, 0.0], [1.0, 1.0, 1.0]],
            objects: Vec::new(),
            ee_m: [0.0, 0.0, 0.5],
            gripper_closed: false,
            goals: vec![
                GoalView {
                    goal: "open(oven)".to_owned(),
                    weight: 0.7,
                },
                GoalView {
                    goal: "pick(mug)".to_owned(),
                    weight: 0.3,
                },
            ],
            map: Some(0),
            outside: 0.0,
            confident_weight: 0.8,
            plan_m: Vec::new(),
            alpha: 0.0,
            carrying: false,
            offer: String::new(),
            inferring: false,
            transitions: [1, 1],
            last_set: TransitionStats {
                latency: std::time::Duration::from_secs(2),
                batches: 3,
                counted: 58,
                refused: 2,
                bins: 11,
                goals: 8,
                coverage: 0.97,
                stop: Some(goalfilter_core::StopReason::Covered),
            },
            history: Vec::new(),
            human_m_per_s: [0.0; 3],
            human_active: false,
            sent_m_per_s: [0.0; 3],
            steps: 1,
            control_time_s: 0.0,
            assisted_time_s: 0.0,
            ticks: TickView::sample(),
            inference: InferenceView {
                goals: 2,
                recognised: 1,
                map_changes: 3,
                confident_wrong_s: 0.4,
            },
            spare: Spare::default(),
        }
    }

    /// The snapshot as the JSON text the page receives.
    pub(crate) fn to_json(&self) -> String {
        // Every field is a plain number, string, bool or list of them; non-finite numbers
        // (there should be none) become null.
        serde_json::to_string(self).unwrap_or_else(|_| "{}".to_owned())
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use std::time::Duration;

    use goalfilter_core::{Goal, Gripper, HumanInput, StopReason, Twist};
    use goalfilter_session::{Condition, SessionConfig, virtual_session};
    use goalfilter_sim::builtin_scene;
    use goalfilter_skills::{SkillLibrary, load_starter_skills};

    use super::*;

    /// A kitchen session after `seconds` of the human pushing toward the oven.
    pub(crate) fn stepped(seconds: u64) -> (Session, StepReport) {
        let mut library = SkillLibrary::in_memory().unwrap();
        load_starter_skills(&mut library, 0).unwrap();
        let mut session = virtual_session(
            builtin_scene("kitchen").unwrap(),
            Condition::Ours,
            SessionConfig::default(),
            library,
            Duration::from_millis(100),
        )
        .unwrap();
        let mut last = None;
        for k in 0..seconds * 100 {
            let t = Duration::from_millis(10 * k);
            let input = HumanInput {
                t,
                twist: Twist::linear(0.1, 0.0, 0.0),
                gripper: Gripper::Open,
            };
            last = Some(session.step(t, Some(input)).unwrap());
        }
        (session, last.unwrap())
    }

    #[test]
    fn a_snapshot_carries_the_scene_the_goal_set_and_the_human() {
        let (session, report) = stepped(3);
        let s = Snapshot::of(
            Duration::from_secs(3),
            &report,
            &session,
            0.01,
            TickView::sample(),
        );
        assert_eq!(s.scene, "kitchen");
        assert_eq!(s.objects.len(), session.world().objects().len());
        let oven = s.objects.iter().find(|o| o.id == "oven").unwrap();
        assert_eq!(oven.open, Some(0.0), "the oven starts closed");
        assert!(!s.goals.is_empty(), "a goal set arrived");
        let total: f64 = s.goals.iter().map(|g| g.weight).sum();
        assert!(s.outside > 0.0, "a sampled set leaves a share outside");
        assert!((total + s.outside - 1.0).abs() < 1e-9);
        // The controller's MAP goal: the heaviest, or one held within the margin of it.
        let map = s.map.unwrap();
        let best = s.goals.iter().map(|g| g.weight).fold(0.0, f64::max);
        let margin = 1.0 + session.controller().config().observation.map_margin;
        assert!(s.goals[map].weight * margin >= best, "{:?}", s.goals);
        assert_eq!(Some(map), session.controller().map().map(|(i, _)| i.0));
        assert_eq!(s.human_m_per_s, [0.1, 0.0, 0.0]);
        assert!(s.human_active);
        assert!(!s.carrying, "the human drives");
        assert_eq!(s.transitions[1], session.stats.transitions.1);
        assert_eq!(s.confident_weight, 0.8);
        // The first goal set: the Good–Turing stop reached, or the sample budget spent first.
        let set = s.last_set;
        assert!(
            (set.stop == Some(StopReason::Covered) && set.coverage >= 0.95)
                || (set.stop == Some(StopReason::Budget) && set.coverage < 0.95),
            "{set:?}"
        );
        assert!(set.goals >= 1 && set.goals <= set.bins, "{set:?}");
        assert!(
            set.counted >= 2 * set.goals,
            "each goal was proposed twice or more: {set:?}"
        );
        assert_eq!(
            set.latency,
            Duration::from_millis(100),
            "the virtual latency"
        );
        // The plan, when there is one, is in the world frame: inside the workspace.
        let [lo, hi] = s.workspace_m;
        for p in &s.plan_m {
            for ((v, lo), hi) in p.iter().zip(lo).zip(hi) {
                assert!(*v >= lo - 0.5 && *v <= hi + 0.5, "{p:?}");
            }
        }
    }

    #[test]
    fn the_arm_carries_on_alone_only_while_the_human_is_idle_and_alpha_is_above_zero() {
        let (session, report) = stepped(1);
        let carrying = |human_active: bool, alpha: f64| {
            let r = StepReport {
                human_active,
                alpha,
                ..report.clone()
            };
            Snapshot::of(
                Duration::from_secs(1),
                &r,
                &session,
                0.01,
                TickView::sample(),
            )
            .carrying
        };
        assert!(carrying(false, 1.0));
        assert!(
            !carrying(true, 1.0),
            "blending into the human's input is not carrying"
        );
        assert!(
            !carrying(false, 0.0),
            "let go and not helped, the arm stops"
        );
    }

    #[test]
    fn the_json_names_every_field_the_page_reads() {
        let (session, report) = stepped(2);
        let json: serde_json::Value = serde_json::from_str(
            &Snapshot::of(
                Duration::from_secs(2),
                &report,
                &session,
                0.01,
                TickView::sample(),
            )
            .to_json(),
        )
        .unwrap();
        for key in [
            "t_s",
            "scene",
            "workspace_m",
            "objects",
            "ee_m",
            "gripper_closed",
            "goals",
            "map",
            "outside",
            "confident_weight",
            "plan_m",
            "alpha",
            "carrying",
            "offer",
            "inferring",
            "transitions",
            "history",
            "human_m_per_s",
            "human_active",
            "sent_m_per_s",
            "steps",
            "control_time_s",
            "assisted_time_s",
            "last_set",
            "ticks",
            "inference",
        ] {
            assert!(json.get(key).is_some(), "no {key}");
        }
        for key in ["goals", "recognised", "map_changes", "confident_wrong_s"] {
            assert!(json["inference"][key].is_number(), "inference has no {key}");
        }
        let goal = &json["goals"][0];
        assert!(goal["goal"].is_string() && goal["weight"].is_number());
        let object = &json["objects"][0];
        for key in ["id", "position_m", "size_m", "yaw_rad", "open", "held"] {
            assert!(object.get(key).is_some(), "object has no {key}");
        }
        for key in [
            "step_mean_us",
            "step_max_us",
            "step_worst_us",
            "steps_since",
            "deadline_misses",
            "rate_hz",
        ] {
            assert!(json["ticks"][key].is_number(), "ticks has no {key}");
        }
        for key in [
            "latency_s",
            "batches",
            "counted",
            "refused",
            "bins",
            "goals",
            "coverage",
        ] {
            assert!(json["last_set"][key].is_number(), "last_set has no {key}");
        }
        assert!(
            ["covered", "budget"].contains(&json["last_set"]["stop"].as_str().unwrap()),
            "{}",
            json["last_set"]
        );
    }

    #[test]
    fn the_history_keeps_the_newest_events_in_order() {
        let mut h = goalfilter_core::History::default();
        for k in 0..20u64 {
            let t = Duration::from_secs(k);
            h.push(match k % 3 {
                0 => HistoryEvent::Completed {
                    goal: Goal::new("open", "oven"),
                    t,
                },
                1 => HistoryEvent::Rejected {
                    goal: Goal::new("pick", "mug"),
                    t,
                },
                _ => HistoryEvent::NoneAligned {
                    t,
                    duration: Duration::from_secs(1),
                },
            });
        }
        let (mut events, mut spare) = (Vec::new(), Vec::new());
        // A short history first: the events it had are reused for the longer one.
        let mut short = goalfilter_core::History::default();
        short.push(HistoryEvent::NoneAligned {
            t: Duration::ZERO,
            duration: Duration::from_secs(1),
        });
        fill_history(&mut events, &mut spare, &short);
        assert_eq!(events.len(), 1);
        fill_history(&mut events, &mut spare, &h);
        assert_eq!(events.len(), HISTORY);
        let times: Vec<f64> = events.iter().map(|e| e.t_s).collect();
        let want: Vec<f64> = (20 - HISTORY as u64..20).map(|k| k as f64).collect();
        assert_eq!(times, want, "the newest, oldest first");
        assert_eq!(events.last().unwrap().kind, "rejected");
        assert_eq!(events.last().unwrap().goal, "pick(mug)");
        let none = events.iter().find(|e| e.kind == "none aligned").unwrap();
        let json = serde_json::to_value(none).unwrap();
        assert!(json["goal"].is_null(), "no goal is sent as null: {json}");
        // Shorter again: what it drops waits in the spare list.
        fill_history(&mut events, &mut spare, &short);
        assert_eq!(events.len(), 1);
        assert_eq!(spare.len(), HISTORY - 1);
    }

    #[test]
    fn filling_again_gives_what_a_fresh_snapshot_gives() {
        let (session, report) = stepped(3);
        let now = Duration::from_secs(3);
        let fresh = Snapshot::of(now, &report, &session, 0.01, TickView::sample());
        let mut reused = Snapshot::sample(0.0);
        for _ in 0..2 {
            reused.fill(now, &report, &session, 0.01, TickView::sample());
        }
        assert_eq!(reused.to_json(), fresh.to_json());
    }
}
