//! The simulated operator's behaviour: every parameter, with its default and its source.

use std::time::Duration;

use crate::Travel;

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
    /// How well the arm's motion must agree with its intent to be trusted (cosine). Default 0.8:
    /// our assumption, as we found no measured threshold for when a person watching an arm
    /// judges it astray; `goalfilter eval --sweep trust_cos=…` shows what the study owes it.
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
    /// the goal it is pursuing ([`DeviceView::offer`](goalfilter_core::DeviceView::offer)), on top of its
    /// other let-go rates and scaled by `2·trust` as they are; an announcement of another goal
    /// changes nothing. Telling the operator what the automation intends lets them rely on it
    /// when it is right and not when it is not (agent transparency: Mercado et al. 2016,
    /// "Intelligent agent transparency in human–agent teaming for multi-UxV management", Human
    /// Factors 58:401–415). Default 2 (about half a second to read the announcement and
    /// decide; our assumption).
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
