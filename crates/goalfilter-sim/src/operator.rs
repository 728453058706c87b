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
//! think. A way that did not do its goal (a press stopped short, the arm led it elsewhere) is
//! worked out again from where the hand is and driven again, as often as it takes; a goal it
//! cannot finish within a time limit is given up (the trial then fails). Once a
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

use goalfilter_core::{
    ControlPhase, DeviceView, Goal, Gripper, GroundTruth, HumanInput, InputDevice, Pose, Twist,
};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{Held, Truth, World, evaluate};

mod config;
mod way;

pub use config::OperatorConfig;
use way::{Attempt, holds_object, last_grip_change, needs_in_hand, own_way};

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
    /// Since when it has waited to see the gripper do what it asked before its next goal.
    gripper_wait: Option<Duration>,
}

/// How long the hand must have been seen still to be at rest, and how still: 1 mm in 0.1 s
/// (1 cm/s, below the gentlest push the operator gives the stick).
const REST_WINDOW: Duration = Duration::from_millis(100);
const REST_M: f64 = 1e-3;

/// The longest it waits, before starting its next goal, to see the gripper do what it last
/// asked (the grasp or release that ended the goal before). Past this it plans from the world
/// as it is, as before there was a wait.
const GRIPPER_WAIT: Duration = Duration::from_secs(2);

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
            gripper_wait: None,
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
            restarts: false,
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

    /// Whether it holds still before its next goal because the gripper has not yet done what
    /// it asked: a person goes on to the next phase of a manipulation when they see the event
    /// that ends this one, the release or the grasp (Johansson and Flanagan 2009). Where the
    /// command reaches the arm a step later, as in the simulator, it never waits; over a link
    /// with latency it would otherwise plan its next way from a hand that still holds a handle.
    fn awaits_gripper(&mut self, world: &World, now: Duration) -> bool {
        if world.gripper() == self.gripper || self.todo.is_empty() {
            self.gripper_wait = None;
            return false;
        }
        let since = *self.gripper_wait.get_or_insert(now);
        now.saturating_sub(since) < GRIPPER_WAIT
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
                let (goal, started, restarts) = (a.goal.clone(), a.started, a.restarts);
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
                } else if finished && restarts {
                    // Its way did not do it (the arm went elsewhere, the press stopped short):
                    // once more from here, as often as it takes until it gives up. Until a
                    // later version it tried once more only, then stood still until it gave up.
                    if let Some(waypoints) = own_way(world, &goal, self.cfg.travel) {
                        let a = self.attempt.as_mut()?;
                        a.waypoints = waypoints;
                        a.next = 0;
                        a.best = (f64::INFINITY, now);
                        a.arrived = None;
                    }
                    break;
                } else {
                    break;
                }
            }
            if self.awaits_gripper(world, now) {
                return None;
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
                        restarts: true,
                    });
                }
                None => self.given_up.push(goal),
            }
        }
        self.attempt.as_mut()
    }
}

impl InputDevice<World> for SimulatedOperator {
    fn name(&self) -> &'static str {
        "simulated"
    }

    fn poll(&mut self, view: &DeviceView<'_, World>) -> Option<HumanInput> {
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
            // Watching, it is not trying to get there: an arm that stops short of the spot
            // is no hand stuck on a hinge, and the time does not count toward taking the spot
            // as reached (it would let a block go where the arm stopped).
            if let Some(a) = self.attempt.as_mut() {
                a.best.1 = now;
            }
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
}

impl GroundTruth for SimulatedOperator {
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
