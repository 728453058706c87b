//! A simple goal-directed simulated operator with a task list (the evaluation brings the full
//! population of simulated participants).
//!
//! For each goal it first works out *how* it would do it on its own: the simulator's scripted
//! operator carries the goal out in a copy of the world, travelling straight between places as a
//! person at a joystick does, and the trace is compressed into waypoints (positions,
//! orientations, gripper changes). Then it steers the arm toward one waypoint after another with
//! a speed-limited P law on what it saw a reaction time ago, with seeded direction noise and a
//! smallest push it gives the stick (fine corrections are nudges), closing or opening the gripper
//! where its plan changes it — once it sees the hand at rest on the spot, never on the fly. It
//! trusts the robot: now and then, and often in the fine phase near where it is heading, it
//! lets go of the stick and watches; while the arm carries on its way without it, it keeps
//! watching, until its patience for an arm slower than itself ends. It may drive one axis at a time
//! (a joystick with mode switching, each switch costing a moment) and stop now and then to
//! think. A goal it cannot finish within a time limit is given up (the trial then fails). Once a
//! goal holds and its last grasp or release is made it moves on to the next, from where the hand
//! is, without first driving the rest of its way (the withdrawal after the effect). A goal that
//! needs its object in hand (place, stack, pour) when the object is not — it fell, or was let
//! go short of the spot — starts with picking it up again.
//!
//! It knows what it is doing while it drives ([`ControlPhase`], for the measures only):
//! travelling, the fine alignment within the fine radius of the waypoint it heads for, moving a
//! door or drawer by its handle, or correcting — from when it takes over because the arm, let
//! go, moved somewhere other than its way (an arm that merely stopped is driven on, not
//! corrected) until the arm moves its way again.
//!
//! Every number here is our assumption, not a measurement of people; the evaluation samples them.

use std::collections::VecDeque;
use std::time::Duration;

use goalfilter_core::compress::{CompressionConfig, TrajectorySample, compress, compress_indices};
use goalfilter_core::{Goal, Gripper, HumanInput, Pose, Twist, Waypoint};
use goalfilter_sim::{Held, ScriptedOperator, Travel, Truth, World, evaluate};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::device::{ControlPhase, DeviceView, InputDevice};

/// How the simulated operator behaves.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(
    clippy::struct_excessive_bools,
    reason = "independent switches of behaviour, each documented, that the evaluation sweeps"
)]
pub struct OperatorConfig {
    /// Top speed it drives at. Default 0.15 m/s.
    pub speed_m_per_s: f64,
    /// Proportional gain toward the next waypoint. Default 4 /s.
    pub gain_per_s: f64,
    /// Size of the direction noise, relative to the commanded speed. Default 0.3.
    pub noise: f64,
    /// It acts on what it saw this long ago (seeing, deciding, moving the thumb). Default 0.2 s.
    pub perception_delay: Duration,
    /// The gentlest push it gives the stick when it moves at all; finer corrections are nudges
    /// of this size. Default 0.03 m/s.
    pub min_speed_m_per_s: f64,
    /// Lets go of the stick while the arm moves its way. Default on.
    pub trusts: bool,
    /// How well the arm's motion must agree with its intent to be trusted (cosine). Default 0.8.
    pub trust_cos: f64,
    /// How long it watches before checking again. Default 0.5 s.
    pub trust_hold: Duration,
    /// How much time it lets an arm slower than itself cost it before it drives again: while
    /// it watches, each second counts by how much slower than it would go itself the arm
    /// covers its way (a second in full while the arm creeps, nothing while it goes as fast as
    /// it would): a person relies on the automation while it does at least as well as they
    /// would do themselves (Lee & Moray 1994, "Trust, self-confidence, and operators'
    /// adaptation to automation", Int. J. Human-Computer Studies 40:153–184: control is left
    /// to the automation when trust exceeds self-confidence; Dzindolet et al. 2002, "The
    /// perceived utility of human and automated aids in a visual detection task", Human
    /// Factors 44:79–94). An arm as quick as itself is watched until it stops or goes astray.
    /// Default 2 s.
    pub patience: Duration,
    /// How often it tries letting go while it drives, per second. Default 0.5.
    pub trust_rate_per_s: f64,
    /// Within this distance of where it is heading it is in the fine phase of the motion, the
    /// slow part at a joystick (Fitts's law). Default 0.06 m.
    pub fine_radius_m: f64,
    /// How often it tries letting go in the fine phase, per second: seeing the hand drawn onto
    /// the spot, a person tends to let it. Default 3.
    pub fine_trust_rate_per_s: f64,
    /// How long it takes to see that the arm does not carry on without it. Default 0.2 s.
    pub reaction: Duration,
    /// Gives a goal up after this long. Default 40 s.
    pub give_up_after: Duration,
    /// How it travels between places. Default [`Travel::Direct`]: a person at a joystick heads
    /// for where they want to be rather than up, across and down.
    pub travel: Travel,
    /// A joystick with mode switching: it moves along one axis at a time (of x, y, z and the
    /// three rotations, rotations counted at 0.1 m per radian), the one with most to go, and a
    /// change of axis costs `mode_switch` without input. Default off (free 3-D).
    pub one_axis: bool,
    /// What a change of axis costs with `one_axis`. Default 0.3 s.
    pub mode_switch: Duration,
    /// How often it stops to think, per second of driving. Default 0 (never).
    pub pause_rate_per_s: f64,
    /// How long such a pause lasts. Default 1 s.
    pub pause: Duration,
    /// How often it changes its mind mid-goal, per second of driving: it starts on the task's
    /// next goal instead, heads that way for `switch_for`, then thinks better of it and goes
    /// back to the goal at hand. Default 0 (never).
    pub switch_rate_per_s: f64,
    /// How long it follows the other goal before it changes its mind back. Default 2 s.
    pub switch_for: Duration,
    /// It moves on to its next goal as soon as the goal at hand holds and its last grasp or
    /// release is made, rather than first withdrawing to where its own way ended: people run
    /// the moves of a sequence into one another (co-articulation; Sosnik, Hauptmann, Karni &
    /// Flash 2004, "When practice leads to co-articulation", Exp. Brain Res. 156:422–438), and
    /// what a person does after the effect is the next thing they want. Default on; off, the
    /// goal lasts until the whole way is driven (its true goal then lags what it does).
    pub moves_on: bool,
    /// It closes or opens the gripper only once it sees the hand at rest on the spot, not
    /// while the hand still moves: the grasp closes as the hand's transport ends (Jeannerod
    /// 1984, "The timing of natural prehension movements", J. Motor Behav. 16:235–254), and a
    /// release made on the fly drops the object short of or past where it should go. Near
    /// such a spot it stops and looks; what it sees a reaction time later is where the hand
    /// came to rest, and it corrects from there if that is off. Default on.
    pub grips_at_rest: bool,
    /// Its trust in the arm when it starts, from 0 (sceptical: it never lets go) to 1
    /// (trusting): it lets go `2·trust` times as often as `trust_rate_per_s` and
    /// `fine_trust_rate_per_s` say, and watches at most `2·trust` times `patience`, so at 0.5
    /// it behaves as those say. Trust then follows what it sees (Lee & See 2004, "Trust in
    /// automation: designing for appropriate reliance", Human Factors 46:50–80: reliance is
    /// calibrated by the automation's observed performance): see `trust_gain` and
    /// `trust_loss`. Default 0.5.
    pub reliance: f64,
    /// Each hold the arm carries on its way without it, trust moves this share of the way to
    /// the arm's pace over the hold (its speed along the way against what it would drive at
    /// itself, at most 1): an arm as quick as itself earns trust, a crawling one loses it —
    /// reliance calibrated by observed performance (Lee & See 2004). Default 0.05.
    pub trust_gain: f64,
    /// Each time it sees the arm go astray and takes over, trust loses this share: faults cut
    /// trust more than as much good performance builds it, and it recovers slowly (Lee & Moray
    /// 1992, "Trust, control strategies and allocation of function in human-machine systems",
    /// Ergonomics 35:1243–1270; Desai et al. 2013, "Impact of robot failures and feedback on
    /// real-time trust", HRI). An arm that merely stops when let go changes nothing. Default
    /// 0.3.
    pub trust_loss: f64,
    /// How often it lets go, per second, while the arm announces that it would carry on toward
    /// the goal it is pursuing ([`DeviceView::offer`]), on top of its other let-go rates and
    /// scaled by `2·trust` as they are; an announcement of another goal changes nothing. Telling
    /// the operator what the automation intends lets them rely on it when it is right and not
    /// when it is not (agent transparency: Mercado et al. 2016, "Intelligent agent transparency
    /// in human–agent teaming for multi-UxV management", Human Factors 58:401–415). Default 2
    /// (about half a second to read the announcement and decide; our assumption).
    pub offer_rate_per_s: f64,
    /// How often it picks an object up again that a goal needs in hand (place, stack, pour)
    /// when the object is not in hand (it fell, or was let go short of the spot), before it
    /// gives the goal up: a person who drops a block picks it up again. Default 2.
    pub repicks: usize,
    /// Seed of its noise.
    pub seed: u64,
}

impl Default for OperatorConfig {
    fn default() -> Self {
        Self {
            speed_m_per_s: 0.15,
            gain_per_s: 4.0,
            noise: 0.3,
            perception_delay: Duration::from_millis(200),
            min_speed_m_per_s: 0.03,
            trusts: true,
            trust_cos: 0.8,
            trust_hold: Duration::from_millis(500),
            patience: Duration::from_secs(2),
            trust_rate_per_s: 0.5,
            fine_radius_m: 0.06,
            fine_trust_rate_per_s: 3.0,
            reaction: Duration::from_millis(200),
            give_up_after: Duration::from_secs(40),
            travel: Travel::Direct,
            one_axis: false,
            mode_switch: Duration::from_millis(300),
            pause_rate_per_s: 0.0,
            pause: Duration::from_secs(1),
            switch_rate_per_s: 0.0,
            switch_for: Duration::from_secs(2),
            moves_on: true,
            grips_at_rest: true,
            repicks: 2,
            offer_rate_per_s: 2.0,
            reliance: 0.5,
            trust_gain: 0.05,
            trust_loss: 0.3,
            seed: 1,
        }
    }
}

#[derive(Debug, Clone)]
struct Attempt {
    goal: Goal,
    waypoints: Vec<(Waypoint, Duration)>,
    next: usize,
    started: Duration,
    /// Closest it has come to the next waypoint, and when it last came closer.
    best: (f64, Duration),
    /// When it arrived at the next waypoint (it may have to stay a while).
    arrived: Option<Duration>,
    /// It has already started over once.
    retried: bool,
}

impl Attempt {
    /// Moves past the waypoints it has reached (and stayed at as long as it would): within
    /// 1 cm, or as close as it gets when something holds the hand (a door's handle keeps it on
    /// the door's arc): no progress for a second. `gripper` becomes what the waypoints passed
    /// set. Where the gripper changes, it first stops until it sees the hand at rest there
    /// (`at_rest`, with `grips_at_rest`): true while it waits for that.
    fn advance(&mut self, ee: &Pose, now: Duration, gripper: &mut Gripper, at_rest: bool) -> bool {
        while let Some((w, dwell)) = self.waypoints.get(self.next) {
            let distance = (w.position_m - ee.position_m).norm();
            if distance < self.best.0 - 1e-3 {
                self.best = (distance, now);
            }
            let turned = w
                .orientation
                .is_none_or(|q| q.angle_to(&ee.orientation) < 0.1);
            let stuck = now.saturating_sub(self.best.1) > Duration::from_secs(1);
            if !((distance < 0.01 && turned) || stuck) {
                return false;
            }
            if w.gripper.is_some_and(|g| g != *gripper) && !at_rest && !stuck {
                return true;
            }
            if let Some(g) = w.gripper {
                *gripper = g;
            }
            let arrived = *self.arrived.get_or_insert(now);
            if now.saturating_sub(arrived) < *dwell {
                return false;
            }
            self.next += 1;
            self.best = (f64::INFINITY, now);
            self.arrived = None;
        }
        false
    }
}

/// Letting the arm go on alone: since when, the end of the current hold, and the time lost
/// so far to an arm slower than it would be itself.
#[derive(Debug, Clone, Copy)]
struct Watch {
    started: Duration,
    until: Duration,
    lost_s: f64,
    /// `lost_s` when the current hold began.
    hold_lost_s: f64,
}

/// A change of mind: the goal it left for a while, and when it goes back to it.
#[derive(Debug, Clone)]
struct Detour {
    left: Attempt,
    until: Duration,
}

/// The simulated operator.
#[derive(Debug, Clone)]
pub struct SimulatedOperator {
    /// How it behaves.
    pub cfg: OperatorConfig,
    todo: VecDeque<Goal>,
    attempt: Option<Attempt>,
    gripper: Gripper,
    watching: Option<Watch>,
    last_poll: Option<Duration>,
    /// Paused, or switching the joystick's mode, until then.
    idle_until: Option<Duration>,
    /// The axis the joystick is in (`one_axis`).
    mode: Option<usize>,
    /// Following another goal for a while (`switch_rate_per_s`).
    detour: Option<Detour>,
    /// Changes of mind so far.
    pub switches: usize,
    /// What it has seen of the hand, oldest first, back to `perception_delay` ago.
    seen: VecDeque<(Duration, Pose)>,
    rng: ChaCha8Rng,
    /// Goals it completed, with when.
    pub done: Vec<(Goal, Duration)>,
    /// Goals it gave up.
    pub given_up: Vec<Goal>,
    /// Where it has seen the hand over the last [`REST_WINDOW`], oldest first.
    track: VecDeque<(Duration, Vector3<f64>)>,
    /// The goal it last picked an object up again for, and how often.
    repicked: Option<(Goal, usize)>,
    /// It took over after seeing the arm go astray, and the arm has not moved its way since.
    correcting: bool,
    /// What it was doing at its last sample.
    phase: ControlPhase,
    /// Its trust in the arm now, 0–1 (starts at `reliance`).
    trust: f64,
}

/// How long the hand must have been seen still to be at rest, and how still: 1 mm in 0.1 s
/// (1 cm/s, below the gentlest push the operator gives the stick).
const REST_WINDOW: Duration = Duration::from_millis(100);
const REST_M: f64 = 1e-3;

/// Whether `goal` needs its object in hand while it is done.
fn needs_in_hand(goal: &Goal) -> bool {
    matches!(goal.action.as_str(), "place" | "stack" | "pour")
}

/// Whether the hand holds `goal`'s object in `world`.
fn holds_object(world: &World, goal: &Goal) -> bool {
    let index = world.scene().index_of(&goal.object);
    matches!(world.held(), Held::Object { index: i, .. } if Some(i) == index)
}

/// How the operator would do `goal` from `world`'s state: the scripted operator's path,
/// compressed, with how long it stayed at each waypoint (pouring is holding a tilt).
fn own_way(world: &World, goal: &Goal, travel: Travel) -> Option<Vec<(Waypoint, Duration)>> {
    let mut op = ScriptedOperator::new(world.clone());
    op.travel = travel;
    op.start_trace(0);
    op.achieve(goal).ok()?;
    let trace: Vec<TrajectorySample> = op
        .take_trace()
        .iter()
        .map(|s| TrajectorySample {
            t: s.t,
            world_from_ee: s.world_from_ee,
            gripper: s.gripper,
        })
        .collect();
    let cfg = CompressionConfig::default();
    let kept = compress_indices(&trace, &cfg).ok()?;
    let waypoints = compress(&trace, &cfg).ok()?;
    let still = |a: usize, b: usize| {
        let (p, q) = (&trace[a].world_from_ee, &trace[b].world_from_ee);
        (p.position_m - q.position_m).norm() < 1e-3 && p.orientation.angle_to(&q.orientation) < 0.01
    };
    Some(
        waypoints
            .into_iter()
            .zip(kept)
            .map(|(w, i)| {
                let mut first = i;
                while first > 0 && still(first - 1, i) {
                    first -= 1;
                }
                let mut last = i;
                while last + 1 < trace.len() && still(last + 1, i) {
                    last += 1;
                }
                (w, trace[last].t.saturating_sub(trace[first].t))
            })
            .collect(),
    )
}

/// The index of the last waypoint that changes the gripper (waypoints also state it where
/// nothing changes: the first and the last).
fn last_grip_change(waypoints: &[(Waypoint, Duration)]) -> Option<usize> {
    let mut state = None;
    let mut last = None;
    for (i, (w, _)) in waypoints.iter().enumerate() {
        if let Some(g) = w.gripper {
            if state.is_some_and(|s| s != g) {
                last = Some(i);
            }
            state = Some(g);
        }
    }
    last
}

impl SimulatedOperator {
    /// An operator that will work through `goals` in order.
    pub fn new(goals: impl IntoIterator<Item = Goal>, cfg: OperatorConfig) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            cfg,
            todo: goals.into_iter().collect(),
            attempt: None,
            gripper: Gripper::Open,
            watching: None,
            correcting: false,
            phase: ControlPhase::Travel,
            trust: cfg.reliance.clamp(0.0, 1.0),
            last_poll: None,
            idle_until: None,
            mode: None,
            detour: None,
            switches: 0,
            seen: VecDeque::with_capacity(256),
            done: Vec::new(),
            given_up: Vec::new(),
            track: VecDeque::new(),
            repicked: None,
        }
    }

    /// Whether the hand, as it sees it, has stayed still over the last [`REST_WINDOW`].
    fn sees_at_rest(&self, now: Duration) -> bool {
        let (Some((first, _)), Some((_, last))) = (self.track.front(), self.track.back()) else {
            return false;
        };
        now.saturating_sub(*first) >= REST_WINDOW
            && self.track.iter().all(|(_, p)| (p - last).norm() < REST_M)
    }

    /// Puts `goal` back and picks its object up first, when the goal needs it in hand, the
    /// hand does not hold it, and it has not done so too often for this goal already. True
    /// when it did.
    fn pick_up_again(&mut self, world: &World, goal: &Goal) -> bool {
        if !needs_in_hand(goal) || holds_object(world, goal) {
            return false;
        }
        let count = match &self.repicked {
            Some((g, n)) if g == goal => *n,
            _ => 0,
        };
        if count >= self.cfg.repicks {
            return false;
        }
        self.repicked = Some((goal.clone(), count + 1));
        self.todo.push_front(goal.clone());
        self.todo
            .push_front(Goal::new("pick", goal.object.as_str()));
        true
    }

    /// The hand as it perceives it at `now`: as it was `perception_delay` ago.
    fn perceive(&mut self, now: Duration, world_from_ee: Pose) -> Pose {
        self.seen.push_back((now, world_from_ee));
        let delay = self.cfg.perception_delay;
        while self
            .seen
            .get(1)
            .is_some_and(|(t, _)| now.saturating_sub(*t) >= delay)
        {
            self.seen.pop_front();
        }
        let seen = self.seen.front().map_or(world_from_ee, |(_, p)| *p);
        self.track.push_back((now, seen.position_m));
        while self
            .track
            .get(1)
            .is_some_and(|(t, _)| now.saturating_sub(*t) >= REST_WINDOW)
        {
            self.track.pop_front();
        }
        seen
    }

    /// Paused, or switching the joystick's mode: no input (`Some`), and the time does not count
    /// as making no progress toward the next waypoint.
    fn resting(&mut self, now: Duration) -> Option<HumanInput> {
        let until = self.idle_until?;
        if now < until {
            self.last_poll = Some(now);
            return Some(HumanInput {
                t: now,
                twist: Twist::ZERO,
                gripper: self.gripper,
            });
        }
        self.idle_until = None;
        if let Some(a) = self.attempt.as_mut() {
            a.best.1 = now;
        }
        None
    }

    /// Trust: now and then it lets go of the stick; while the arm carries on its way (toward
    /// `error`, what is left to its next waypoint) without it, it keeps watching; once it sees
    /// the arm does not, or it has lost its patience's worth of time to an arm slower than it
    /// would be itself (`own_m_per_s`, what it would drive at), it takes over again. True while
    /// it watches.
    fn watches(
        &mut self,
        now: Duration,
        dt_s: f64,
        arm: Twist,
        error: &Vector3<f64>,
        own_m_per_s: f64,
        offered: bool,
    ) -> bool {
        let arm = arm.linear_m_per_s;
        let moves = arm.norm() > 0.005;
        // Within a centimetre of where it is heading (where it counts itself there) the arm's
        // direction is too fine to see: it does not go astray there.
        let there = error.norm() < 0.01;
        let agrees =
            moves && (there || arm.dot(error) / (arm.norm() * error.norm()) > self.cfg.trust_cos);
        let reliance = 2.0 * self.trust;
        if let Some(mut watch) = self.watching {
            // Time lost to waiting: all of it while the arm stands, none while it goes the way
            // as fast as it would itself.
            let along_m_per_s = arm.dot(error) / error.norm().max(1e-9);
            let pace = (along_m_per_s / own_m_per_s.max(1e-9)).clamp(0.0, 1.0);
            watch.lost_s += dt_s * (1.0 - pace);
            let watched = now.saturating_sub(watch.started);
            if (watched >= self.cfg.reaction && !agrees)
                || watch.lost_s >= self.cfg.patience.mul_f64(reliance).as_secs_f64()
            {
                self.watching = None;
                // An arm that stopped when let go needs driving on; one that moved elsewhere
                // needs correcting, and is trusted less.
                self.correcting = moves && !agrees;
                if self.correcting {
                    self.trust *= 1.0 - self.cfg.trust_loss;
                }
                return false;
            }
            if now >= watch.until {
                // A hold through which the arm carried on its way: trust moves toward how well
                // it did, its pace against its own (an arm as quick as it would be earns full
                // trust, a crawling one little).
                let hold_s = self.cfg.trust_hold.as_secs_f64().max(1e-9);
                let pace = (1.0 - (watch.lost_s - watch.hold_lost_s) / hold_s).clamp(0.0, 1.0);
                self.trust += self.cfg.trust_gain * (pace - self.trust);
                watch.until = now + self.cfg.trust_hold;
                watch.hold_lost_s = watch.lost_s;
            }
            self.watching = Some(watch);
            return true;
        }
        if agrees {
            self.correcting = false;
        }
        let rate = reliance
            * (if error.norm() < self.cfg.fine_radius_m {
                self.cfg.fine_trust_rate_per_s
            } else {
                self.cfg.trust_rate_per_s
            } + if offered {
                self.cfg.offer_rate_per_s
            } else {
                0.0
            });
        let try_now: f64 = self.rng.random();
        if try_now < rate * dt_s {
            self.watching = Some(Watch {
                started: now,
                until: now + self.cfg.trust_hold,
                lost_s: 0.0,
                hold_lost_s: 0.0,
            });
        }
        false
    }

    /// Keeps one component of the command (`v`, with its noise): the joystick's current axis
    /// while it still has a fair share of the way to go (judged on `clean`, the command without
    /// noise), else the axis with most to go, after the cost of switching to it; `None` while
    /// switching.
    fn one_axis(
        &mut self,
        now: Duration,
        clean: Vector3<f64>,
        v: Vector3<f64>,
        angular: Vector3<f64>,
    ) -> Option<(Vector3<f64>, Vector3<f64>)> {
        const M_PER_RAD: f64 = 0.1;
        let parts = [
            clean.x,
            clean.y,
            clean.z,
            angular.x * M_PER_RAD,
            angular.y * M_PER_RAD,
            angular.z * M_PER_RAD,
        ];
        let most = (0..6).max_by(|&a, &b| parts[a].abs().total_cmp(&parts[b].abs()))?;
        if parts[most].abs() < 1e-4 {
            return Some((Vector3::zeros(), Vector3::zeros()));
        }
        let keep = self
            .mode
            .filter(|&m| parts[m].abs() >= 0.3 * parts[most].abs() && parts[m].abs() > 2e-3);
        let k = keep.unwrap_or(most);
        if self.mode != Some(k) {
            let first = self.mode.is_none();
            self.mode = Some(k);
            if !first {
                self.idle_until = Some(now + self.cfg.mode_switch);
                return None;
            }
        }
        let (mut lin, mut ang) = (Vector3::zeros(), Vector3::zeros());
        if k < 3 {
            lin[k] = v[k];
        } else {
            ang[k - 3] = angular[k - 3];
        }
        Some((lin, ang))
    }

    /// Its trust in the arm now, 0–1: what the next trial with the same arm starts from.
    pub fn trust(&self) -> f64 {
        self.trust
    }

    /// True when every goal was completed.
    pub fn succeeded(&self) -> bool {
        self.todo.is_empty()
            && self.attempt.is_none()
            && self.detour.is_none()
            && self.given_up.is_empty()
    }

    fn noise(&mut self) -> Vector3<f64> {
        // Box–Muller, three normal numbers.
        let mut normal = || {
            let u: f64 = self.rng.random::<f64>().max(1e-12);
            let v: f64 = self.rng.random();
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        Vector3::new(normal(), normal(), normal())
    }

    /// Now and then (`switch_rate_per_s`) it starts on the task's next goal instead of the one
    /// at hand: it follows its own way there up to the first grasp or release (it changes its
    /// mind back before it acts).
    fn maybe_switch(&mut self, world: &World, now: Duration, dt_s: f64) {
        if self.cfg.switch_rate_per_s <= 0.0 || self.detour.is_some() || self.attempt.is_none() {
            return;
        }
        if self.rng.random::<f64>() >= self.cfg.switch_rate_per_s * dt_s {
            return;
        }
        let Some(next) = self.todo.front().cloned() else {
            return;
        };
        let Some(mut waypoints) = own_way(world, &next, self.cfg.travel) else {
            return;
        };
        let holding = self.gripper;
        if let Some(first_grip) = waypoints
            .iter()
            .position(|(w, _)| w.gripper.is_some_and(|g| g != holding))
        {
            waypoints.truncate(first_grip);
        }
        if waypoints.is_empty() {
            return;
        }
        let other = Attempt {
            goal: next,
            waypoints,
            next: 0,
            started: now,
            best: (f64::INFINITY, now),
            arrived: None,
            retried: true,
        };
        if let Some(left) = self.attempt.replace(other) {
            self.detour = Some(Detour {
                left,
                until: now + self.cfg.switch_for,
            });
            self.switches += 1;
        }
    }

    /// Back to the goal it left, by its own way from where the hand is now.
    fn end_detour(&mut self, world: &World, now: Duration) {
        let Some(detour) = self.detour.take_if(|d| now >= d.until) else {
            return;
        };
        let mut left = detour.left;
        if let Some(waypoints) = own_way(world, &left.goal, self.cfg.travel) {
            left.waypoints = waypoints;
            left.next = 0;
        }
        left.best = (f64::INFINITY, now);
        left.arrived = None;
        self.attempt = Some(left);
    }

    /// The current attempt, starting the next goal when needed.
    fn attempt(&mut self, world: &World, now: Duration) -> Option<&mut Attempt> {
        self.end_detour(world, now);
        if self.detour.is_some() {
            return self.attempt.as_mut();
        }
        loop {
            if let Some(a) = &self.attempt {
                let finished = a.next >= a.waypoints.len();
                // Its last grasp or release made (at once, not after it has stayed there), or
                // none to make.
                let gripper = self.gripper;
                let acted = last_grip_change(&a.waypoints).is_none_or(|i| {
                    a.next > i
                        || (a.next == i
                            && a.arrived.is_some()
                            && a.waypoints[i].0.gripper == Some(gripper))
                });
                let over = finished || (self.cfg.moves_on && acted);
                let (goal, started, retried) = (a.goal.clone(), a.started, a.retried);
                let holds = evaluate(world, &goal) == Truth::Holds;
                if over && holds {
                    self.done.push((goal, now));
                    self.attempt = None;
                } else if !holds && self.pick_up_again(world, &goal) {
                    // The object fell or was let go short of the spot: pick it up again.
                    self.attempt = None;
                } else if now.saturating_sub(started) > self.cfg.give_up_after {
                    self.given_up.push(goal);
                    self.attempt = None;
                } else if finished && !retried {
                    // Its way did not do it (the arm went elsewhere): once more from here.
                    if let Some(waypoints) = own_way(world, &goal, self.cfg.travel) {
                        let a = self.attempt.as_mut()?;
                        a.waypoints = waypoints;
                        a.next = 0;
                        a.retried = true;
                    }
                    break;
                } else {
                    break;
                }
            }
            let goal = self.todo.pop_front()?;
            if self.pick_up_again(world, &goal) {
                continue;
            }
            match own_way(world, &goal, self.cfg.travel) {
                Some(waypoints) => {
                    self.attempt = Some(Attempt {
                        goal,
                        waypoints,
                        next: 0,
                        started: now,
                        best: (f64::INFINITY, now),
                        arrived: None,
                        retried: false,
                    });
                }
                None => self.given_up.push(goal),
            }
        }
        self.attempt.as_mut()
    }
}

impl InputDevice for SimulatedOperator {
    fn name(&self) -> &'static str {
        "simulated"
    }

    fn poll(&mut self, view: &DeviceView<'_>) -> Option<HumanInput> {
        let now = view.now;
        let ee = self.perceive(now, view.world.world_from_ee());
        let at_rest = !self.cfg.grips_at_rest || self.sees_at_rest(now);
        if let Some(still) = self.resting(now) {
            return Some(still);
        }
        let (speed, gain, noise_size) =
            (self.cfg.speed_m_per_s, self.cfg.gain_per_s, self.cfg.noise);
        let mut gripper = self.gripper;
        let Some(a) = self.attempt(view.world, now) else {
            return Some(HumanInput {
                t: now,
                twist: Twist::ZERO,
                gripper,
            });
        };
        let settling = a.advance(&ee, now, &mut gripper, at_rest);
        if settling {
            self.gripper = gripper;
            self.last_poll = Some(now);
            return Some(HumanInput {
                t: now,
                twist: Twist::ZERO,
                gripper,
            });
        }
        let (w, _) = a.waypoints.get(a.next).or(a.waypoints.last())?;
        let w = w.clone();
        let error = w.position_m - ee.position_m;
        let mut v = error * gain;
        if v.norm() > speed {
            v *= speed / v.norm();
        } else if v.norm() < self.cfg.min_speed_m_per_s && error.norm() >= 0.01 {
            v *= self.cfg.min_speed_m_per_s / v.norm();
        }
        let angular = w.orientation.map_or(Vector3::zeros(), |q| {
            (q * ee.orientation.inverse()).scaled_axis() * 2.0
        });
        let angular = if angular.norm() > 0.8 {
            angular * (0.8 / angular.norm())
        } else {
            angular
        };
        self.gripper = gripper;
        let size = v.norm();
        let clean = v;
        let v = v + self.noise() * (noise_size * size / 3f64.sqrt());
        let dt_s = self
            .last_poll
            .map_or(0.0, |t| now.saturating_sub(t).as_secs_f64());
        self.last_poll = Some(now);
        self.maybe_switch(view.world, now, dt_s);
        let still = HumanInput {
            t: now,
            twist: Twist::ZERO,
            gripper,
        };
        if self.cfg.pause_rate_per_s > 0.0
            && self.rng.random::<f64>() < self.cfg.pause_rate_per_s * dt_s
        {
            self.idle_until = Some(now + self.cfg.pause);
            return Some(still);
        }
        let (v, angular) = if self.cfg.one_axis {
            let Some(one) = self.one_axis(now, clean, v, angular) else {
                return Some(still);
            };
            one
        } else {
            (v, angular)
        };
        let offered = view
            .offer
            .is_some_and(|g| self.attempt.as_ref().is_some_and(|a| a.goal == *g));
        if self.cfg.trusts
            && size > 1e-3
            && self.watches(now, dt_s, view.arm_twist, &error, size, offered)
        {
            return Some(still);
        }
        self.phase = if self.correcting {
            ControlPhase::Correction
        } else if matches!(view.world.held(), Held::Handle { .. }) {
            ControlPhase::Articulated
        } else if error.norm() < self.cfg.fine_radius_m {
            ControlPhase::Fine
        } else {
            ControlPhase::Travel
        };
        Some(HumanInput {
            t: now,
            twist: Twist {
                linear_m_per_s: v,
                angular_rad_per_s: angular,
            },
            gripper,
        })
    }

    fn finished(&self) -> bool {
        self.todo.is_empty() && self.attempt.is_none() && self.detour.is_none()
    }

    fn succeeded(&self) -> Option<bool> {
        Some(SimulatedOperator::succeeded(self))
    }

    fn goals_done(&self) -> Option<usize> {
        Some(self.done.len())
    }

    fn true_goal(&self) -> Option<&Goal> {
        self.attempt.as_ref().map(|a| &a.goal)
    }

    fn control_phase(&self) -> Option<ControlPhase> {
        Some(self.phase)
    }
}
