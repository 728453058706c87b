//! The observation model: how well the human's smoothed input agrees with each goal's assistance.
//!
//! `P(a_H | s, θ) ∝ exp(β·(cos(a_H, a_R(θ)) + 1))` (paper, eq. M2). The paper's β is per update;
//! we state it per second of input and scale by the time between updates, so that the filter
//! behaves the same at 100 Hz and at 1 kHz: with a fixed tick period `dt` the paper's β is
//! `beta_per_s · dt`.

use std::time::Duration;

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::geometry::Twist;

/// Which part of a twist the cosine compares.
///
/// Read from a table tagged by `kind`; keys left out keep their defaults: `kind` the paper's
/// `linear`; `linear_angular` 0.1 m per radian (ours).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CosineSubspace {
    /// Linear velocity only: the paper's joystick drives the end effector's position.
    Linear,
    /// Linear and angular velocity as one 6-vector; angular rates are multiplied by
    /// `length_scale_m` (the lever arm at which a rotation is worth a translation) so that both
    /// halves are in m/s.
    LinearAngular {
        /// Metres per radian, e.g. 0.1 m.
        length_scale_m: f64,
    },
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SubspaceKeys {
    kind: Option<String>,
    length_scale_m: Option<f64>,
}

impl<'de> serde::Deserialize<'de> for CosineSubspace {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let k = SubspaceKeys::deserialize(d)?;
        let kind = k.kind.as_deref().unwrap_or("linear");
        crate::tagged::check_keys(
            "observation.subspace",
            "kind",
            kind,
            &[("linear", &[]), ("linear_angular", &["length_scale_m"])],
            &[("length_scale_m", k.length_scale_m.is_some())],
        )
        .map_err(serde::de::Error::custom)?;
        Ok(if kind == "linear_angular" {
            Self::LinearAngular {
                length_scale_m: k.length_scale_m.unwrap_or(0.1),
            }
        } else {
            Self::Linear
        })
    }
}

/// The observation model's parameters.
#[allow(clippy::struct_excessive_bools)] // Independent switches, each with its ablation, as files write them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObservationConfig {
    /// Span over which `a_H` is averaged. Paper: 1 s.
    #[serde(rename = "smoothing_window_s", with = "crate::serde_secs")]
    pub smoothing_window: Duration,
    /// Samples the smoothing ring holds; at least `smoothing_window × input rate`. Default 2048
    /// (1 s at 1 kHz with room to spare).
    pub window_capacity: usize,
    /// Inference temperature per second of input. The paper gives no value. Fitted (issue 16)
    /// with the switching rate below, by the predictive log-likelihood of the true goal on the
    /// built-in scenes' simulated trials (`scripts/fit_belief.py`): first β = 3 /s (12
    /// participants, β ∈ {2, 3, 5, 8, 10} × rate ∈ {0, 0.2, 0.5, 1}); refitted at 5 /s with 0.5
    /// switches per second (24 participants, β ∈ {2, 3, 5} × rate ∈ {0.2, 0.5, 1}) once the
    /// simulated participants moved on when a goal held. The earlier 10 /s counted the same
    /// smoothed evidence about a hundred times a second: its weights reached the cap in half a
    /// second and were right only 65 % of the time above 0.8.
    pub beta_per_s: f64,
    /// Longest time step one update may use, so a stall does not turn into one huge jump.
    /// Default 50 ms.
    #[serde(rename = "max_update_dt_s", with = "crate::serde_secs")]
    pub max_update_dt: Duration,
    /// Upper bound on any weight. Paper: 0.95. 1.0 switches the cap off.
    pub weight_cap: f64,
    /// Lower bound on any weight, then renormalised. Not in the paper (which is 0.0): we default
    /// to 1e-9 so weights never become subnormal floats (slow on x86) and a goal the human
    /// switches to can recover in bounded time (about 2 s at the default β).
    pub weight_floor: f64,
    /// Goal persistence as a hidden Markov model over goals: while the human drives, the person
    /// switches to another goal of the set at this rate per second, so each update mixes the
    /// belief toward uniform by `1 − exp(−rate·dt)`. It bounds how sure a stretch of input can
    /// make the belief and how long a goal the person left keeps its weight. Not in the paper
    /// (0 there). Default 0.1 /s, fitted with β (see `beta_per_s`): 0.5 until a refit on
    /// held-out trials (seed 2, 24 participants, β ∈ {3, 4, 5, 6, 8} × rate ∈ {0, 0.1, 0.2,
    /// 0.3, 0.5}) found 0.1 best in both groups (log score −0.907 / −0.829 against −0.952 /
    /// −0.844, calibration error 0.029 / 0.041 against 0.085 / 0.093; 0 scored −1.150 / −0.843).
    pub switch_rate_per_s: f64,
    /// Evidence from progress (Dragan & Srinivasa 2013, goal prediction from trajectory cost
    /// with path length as the cost): each update also multiplies a goal's weight by
    /// `exp(progress_per_m · d)`, `d` the distance the smoothed input moves the hand toward
    /// where the goal next needs it ([`PlanTracker::anchor_m`](crate::PlanTracker::anchor_m):
    /// the next grasp or release of its plan, else where the goal is done). Unlike the cosine with `a_R`, it
    /// does not depend on the route the plan takes there, and fast travel says more than a
    /// nudge. Not in the paper: 0 (off) in `ours`, on in the `ours-progress` condition.
    pub progress_per_m: f64,
    /// Evidence from rest: while the human's input is idle and no assistance moves the arm, each
    /// update multiplies the weight of every goal that needs the hand where it is — its next grasp
    /// or release, or for work along a way (a wipe's strokes) a waypoint of it, within
    /// `rest_radius_m` ([`PlanTracker::rest_distance_m`](crate::PlanTracker::rest_distance_m)) — by
    /// `exp(rest_evidence_per_s · dt)` against the others and the goal outside the set. A hand
    /// comes to rest where its goal needs it: the transport ends and then the grasp closes
    /// (Jeannerod 1984, "The timing of natural prehension movements", J. Motor Behav. 16:235–254),
    /// the release opens, the button is pressed; in the Boltzmann-rational user of Javdani et al.
    /// 2018, waiting costs nothing only where the goal is reached. A rest anywhere else — a pause
    /// to think or to look — says nothing about which goal: with no anchor near, every weight is
    /// multiplied alike and nothing changes. The paper skips the update while the human is idle (0
    /// here switches this off). Default 10 per second within 3 cm (issue 16, ARCHITECTURE.md): on
    /// held-out simulated trials (seed 2, 24 participants) the predictive log score of the true
    /// goal was best at 30 /s within 8 cm (−1.34 against −1.45 here), but that belief, surer at
    /// rest, cost `ours-plus` a second of control time (its rejections doubled) and `ours` half of
    /// one; 10 /s within 3 cm keeps most of the gain in per-goal recognition and costs `ours-plus`
    /// nothing.
    pub rest_evidence_per_s: f64,
    /// How near where a goal needs it the resting hand counts as there. Default 0.03 m (with
    /// `rest_evidence_per_s`).
    pub rest_radius_m: f64,
    /// The MAP goal is held: another goal becomes the MAP goal only when its weight exceeds the
    /// held one's by this factor (`w > (1 + map_margin)·w_held`). Near-equal weights — a new
    /// set's prior, two goals the input cannot yet tell apart — otherwise hand the MAP goal to
    /// and fro with every tick's noise: a switch the person would see in the view and the
    /// assistance would follow, made on no evidence. A goal confident enough to be helped
    /// toward (above `arbitration.confidence`, 0.8) exceeds any other by a factor of 4, so
    /// no margin below 3 delays help. 0 is the plain argmax (the paper's). Default 2 (a rival
    /// must weigh three times the held goal), chosen on held-out trials (seed 2, 24
    /// participants; margins 0.5, 1, 1.5, 2, 3): the margins from 1.5 up bring a trial's median
    /// MAP changes per goal from 2.5 / 2.3 to 2 in and out of distribution, and 2 has the best
    /// pooled accuracy of those (0.685 / 0.590, against 0.696 / 0.590 at 0.5).
    pub map_margin: f64,
    /// Goals that one gripper cannot pursue from the state now (pick with the hand full of another
    /// object, place with it empty) or that their object does not afford (pick a fixture, open what
    /// has no joint, push with the hand full, press what is no button: `SceneFacts::feasible`) get
    /// no weight. Not in the paper (off there). On by default: with the fitted β it raised the
    /// accuracy (0.44 → 0.48 in distribution) and the per-goal recognition (0.42 → 0.66) and cut
    /// the MAP changes per goal (8.7 → 7.6); the affordances raised the accuracy out of
    /// distribution (0.38 → 0.45).
    pub feasibility: bool,
    /// The goal set may not hold the person's goal: a new set puts `1 − coverage` (the
    /// Good–Turing estimate of the proposals not yet seen) outside it, and a goal that becomes
    /// impossible gives its weight to the outside rather than to the goals left
    /// ([`Belief::outside`](crate::Belief::outside)). Not in the paper (a closed world there).
    /// Default on.
    pub open_world: bool,
    /// The belief's update compares the smoothed input with each goal's assistive action
    /// smoothed alike: `a_R` averaged exponentially with a time constant of half the smoothing
    /// window, which lags by as much on average as the window's mean of `a_H` does. The paper
    /// averages only `a_H` (over 1 s) and is silent on `a_R`; against the `a_R` of the moment,
    /// the input's average still says where the person was heading half a second ago, and near
    /// an object, where the plan turns within centimetres, the true goal's cosine turned
    /// against it. The no-match gate and the arbitration still judge the `a_R` of the moment,
    /// so help toward a goal the hand has left stops as soon as before. On by default (issue
    /// 16, 12 participants, seed 1, in / out of distribution): per-goal recognition 0.58 → 0.64
    /// / 0.49 → 0.54, accuracy 0.52 → 0.57 / 0.43 → 0.45, log score −1.97 → −1.62 /
    /// −1.87 → −1.71.
    pub average_assistance: bool,
    /// What part of the twist the cosine compares. Default: linear only.
    pub subspace: CosineSubspace,
    /// Below this linear speed (and the angular one below) the human counts as idle and the
    /// belief is not updated. Default 1 mm/s.
    pub idle_linear_m_per_s: f64,
    /// Angular idle threshold. Default 1 mrad/s.
    pub idle_angular_rad_per_s: f64,
    /// The paper's no-match gate: when every alignment is negative no particle is selected.
    /// `false` is an ablation.
    pub no_match_gate: bool,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self {
            smoothing_window: Duration::from_secs(1),
            window_capacity: 2048,
            beta_per_s: 5.0,
            max_update_dt: Duration::from_millis(50),
            weight_cap: 0.95,
            weight_floor: 1e-9,
            switch_rate_per_s: 0.1,
            progress_per_m: 0.0,
            rest_evidence_per_s: 10.0,
            rest_radius_m: 0.03,
            map_margin: 2.0,
            feasibility: true,
            open_world: true,
            average_assistance: true,
            subspace: CosineSubspace::Linear,
            idle_linear_m_per_s: 1e-3,
            idle_angular_rad_per_s: 1e-3,
            no_match_gate: true,
        }
    }
}

/// `Ok` when `ok`, else the error naming `field`, its `value` and what was `expected`.
fn check(ok: bool, field: &'static str, value: String, expected: &'static str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(Error::Config {
            field,
            value,
            expected,
        })
    }
}

impl ObservationConfig {
    /// Checks every field's range.
    ///
    /// # Errors
    /// [`Error::Config`] naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        check(
            !self.smoothing_window.is_zero(),
            "observation.smoothing_window",
            format!("{:?}", self.smoothing_window),
            "a positive duration",
        )?;
        check(
            self.window_capacity >= 1,
            "observation.window_capacity",
            self.window_capacity.to_string(),
            "at least 1",
        )?;
        check(
            (0.0..=1000.0).contains(&self.beta_per_s),
            "observation.beta_per_s",
            self.beta_per_s.to_string(),
            "a number in [0, 1000]",
        )?;
        check(
            (0.0..=100.0).contains(&self.switch_rate_per_s),
            "observation.switch_rate_per_s",
            self.switch_rate_per_s.to_string(),
            "a rate in [0, 100] per second",
        )?;
        self.validate_evidence()?;
        check(
            !self.max_update_dt.is_zero() && self.max_update_dt <= Duration::from_secs(1),
            "observation.max_update_dt",
            format!("{:?}", self.max_update_dt),
            "a duration in (0, 1 s]",
        )?;
        check(
            (0.5..=1.0).contains(&self.weight_cap),
            "observation.weight_cap",
            self.weight_cap.to_string(),
            "a number in [0.5, 1]",
        )?;
        check(
            (0.0..1e-3).contains(&self.weight_floor),
            "observation.weight_floor",
            self.weight_floor.to_string(),
            "a number in [0, 0.001)",
        )?;
        if let CosineSubspace::LinearAngular { length_scale_m } = self.subspace {
            check(
                length_scale_m.is_finite() && length_scale_m > 0.0,
                "observation.subspace.length_scale_m",
                length_scale_m.to_string(),
                "a positive length in metres",
            )?;
        }
        check(
            self.idle_linear_m_per_s.is_finite() && self.idle_linear_m_per_s >= 0.0,
            "observation.idle_linear_m_per_s",
            self.idle_linear_m_per_s.to_string(),
            "a speed ≥ 0",
        )?;
        check(
            self.idle_angular_rad_per_s.is_finite() && self.idle_angular_rad_per_s >= 0.0,
            "observation.idle_angular_rad_per_s",
            self.idle_angular_rad_per_s.to_string(),
            "a rate ≥ 0",
        )
    }

    /// [`Self::validate`] for the evidence beyond the cosine and the MAP goal's margin.
    fn validate_evidence(&self) -> Result<()> {
        check(
            (0.0..=10_000.0).contains(&self.progress_per_m),
            "observation.progress_per_m",
            self.progress_per_m.to_string(),
            "a number in [0, 10000] per metre",
        )?;
        check(
            (0.0..=1000.0).contains(&self.rest_evidence_per_s),
            "observation.rest_evidence_per_s",
            self.rest_evidence_per_s.to_string(),
            "a rate in [0, 1000] per second",
        )?;
        check(
            self.rest_radius_m > 0.0 && self.rest_radius_m <= 1.0,
            "observation.rest_radius_m",
            self.rest_radius_m.to_string(),
            "a distance in (0, 1] metres",
        )?;
        check(
            (0.0..=10.0).contains(&self.map_margin),
            "observation.map_margin",
            self.map_margin.to_string(),
            "a number in [0, 10]",
        )
    }

    /// The share of the way an average of the assistive action moves toward a new sample after
    /// `dt` ([`Self::average_assistance`]): `1 − exp(−dt/τ)` with τ half the smoothing window;
    /// 1 (no averaging) when switched off.
    pub fn assistance_step(&self, dt: Duration) -> f64 {
        if !self.average_assistance {
            return 1.0;
        }
        let tau_s = 0.5 * self.smoothing_window.as_secs_f64();
        -(-dt.as_secs_f64() / tau_s).exp_m1()
    }

    /// True when the human's raw input is below both idle thresholds.
    pub fn is_idle(&self, twist: &Twist) -> bool {
        below(&twist.linear_m_per_s, self.idle_linear_m_per_s)
            && below(&twist.angular_rad_per_s, self.idle_angular_rad_per_s)
    }

    /// True when the human's raw input drives the part of the twist the cosine is taken on:
    /// on the linear sub-space, its linear part above the idle threshold. A person only
    /// turning the hand (tilting a pot over a mug) says nothing about where it should go,
    /// and the smoothed input's linear part then is the fading tail of the motion before —
    /// millimetres per second whose direction is noise, which the cosine would count in
    /// full. On the linear and angular sub-space, any input above idle.
    pub fn drives_subspace(&self, twist: &Twist) -> bool {
        match self.subspace {
            CosineSubspace::Linear => !below(&twist.linear_m_per_s, self.idle_linear_m_per_s),
            CosineSubspace::LinearAngular { .. } => !self.is_idle(twist),
        }
    }
}

/// True when `v` is shorter than `threshold` (a threshold of 0 counts only exact zeros).
fn below(v: &Vector3<f64>, threshold: f64) -> bool {
    let threshold = threshold.max(f64::MIN_POSITIVE);
    v.norm_squared() < threshold * threshold
}

/// Vectors shorter than this (squared: 1e-24) have no direction.
const MIN_NORM_SQUARED: f64 = 1e-24;

/// The human's smoothed input as a unit vector on the chosen sub-space, prepared once per tick
/// so that scoring each particle costs one square root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputDirection {
    linear_unit: Vector3<f64>,
    angular_unit: Vector3<f64>,
    /// Metres per radian; 0 on the linear sub-space.
    length_scale_m: f64,
}

impl InputDirection {
    /// No direction at all: every cosine with it is 0 (a placeholder where none is scored).
    pub(crate) const NONE: Self = Self {
        linear_unit: Vector3::new(0.0, 0.0, 0.0),
        angular_unit: Vector3::new(0.0, 0.0, 0.0),
        length_scale_m: 0.0,
    };

    /// The linear part of the unit direction (on the linear and angular sub-space, a 6-vector's).
    #[inline]
    pub(crate) fn linear_unit(&self) -> (f64, f64, f64) {
        (self.linear_unit.x, self.linear_unit.y, self.linear_unit.z)
    }

    /// The angular part of the unit direction, in m/s per the length scale (zero on the linear
    /// sub-space).
    #[inline]
    pub(crate) fn angular_unit(&self) -> (f64, f64, f64) {
        (
            self.angular_unit.x,
            self.angular_unit.y,
            self.angular_unit.z,
        )
    }

    /// Metres per radian at which rotations count (0: the linear sub-space).
    #[inline]
    pub(crate) fn angular_scale_m(&self) -> f64 {
        self.length_scale_m
    }

    /// The direction of `a_h`, or `None` when it has none (zero or not finite).
    pub fn new(a_h: &Twist, subspace: CosineSubspace) -> Option<Self> {
        let length_scale_m = match subspace {
            CosineSubspace::Linear => 0.0,
            CosineSubspace::LinearAngular { length_scale_m } => length_scale_m,
        };
        let angular = a_h.angular_rad_per_s * length_scale_m;
        let norm_squared = a_h.linear_m_per_s.norm_squared() + angular.norm_squared();
        if !(norm_squared.is_finite() && norm_squared >= MIN_NORM_SQUARED) {
            return None;
        }
        let inverse_norm = 1.0 / norm_squared.sqrt();
        Some(Self {
            linear_unit: a_h.linear_m_per_s * inverse_norm,
            angular_unit: angular * inverse_norm,
            length_scale_m,
        })
    }

    /// Cosine between this direction and `a_r` on the same sub-space, or `None` when `a_r` has
    /// no direction.
    #[inline]
    pub fn cosine(&self, a_r: &Twist) -> Option<f64> {
        let s = self.length_scale_m;
        let mut dot = self.linear_unit.dot(&a_r.linear_m_per_s);
        let mut norm_squared = a_r.linear_m_per_s.norm_squared();
        if s > 0.0 {
            let angular = a_r.angular_rad_per_s * s;
            dot += self.angular_unit.dot(&angular);
            norm_squared += angular.norm_squared();
        }
        if !(norm_squared.is_finite() && dot.is_finite() && norm_squared >= MIN_NORM_SQUARED) {
            return None;
        }
        Some((dot / norm_squared.sqrt()).clamp(-1.0, 1.0))
    }
}

/// Cosine similarity of two twists on a sub-space, or `None` when either has no direction
/// (zero or not finite, or so large that its square overflows).
pub fn cosine(a_h: &Twist, a_r: &Twist, subspace: CosineSubspace) -> Option<f64> {
    InputDirection::new(a_h, subspace)?.cosine(a_r)
}

/// What the last update said about the goal set as a whole.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Alignment {
    /// No evidence yet for this goal set (the human has not moved since it was installed).
    #[default]
    Unknown,
    /// Some particle's assistance agrees with the input (cos ≥ 0).
    Aligned,
    /// Every particle's assistance disagrees with the input (all cos < 0, or none defined): the
    /// paper's "none aligned", which the transition model is told about.
    NoneAligned,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_on_the_linear_subspace_ignores_rotation() {
        let h = Twist {
            linear_m_per_s: Vector3::new(1.0, 0.0, 0.0),
            angular_rad_per_s: Vector3::new(0.0, 0.0, 5.0),
        };
        let r = Twist::linear(1.0, 1.0, 0.0);
        let c = cosine(&h, &r, CosineSubspace::Linear).unwrap();
        assert!((c - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        // With rotation counted at 0.1 m/rad: dot = 1, |h|² = 1 + 0.25, |r|² = 2.
        let c = cosine(
            &h,
            &r,
            CosineSubspace::LinearAngular {
                length_scale_m: 0.1,
            },
        )
        .unwrap();
        assert!((c - 1.0 / (1.25_f64 * 2.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn cosine_is_undefined_for_zero_and_broken_vectors() {
        let h = Twist::linear(1.0, 0.0, 0.0);
        assert!(cosine(&h, &Twist::ZERO, CosineSubspace::Linear).is_none());
        assert!(
            cosine(
                &Twist::linear(f64::NAN, 0.0, 0.0),
                &h,
                CosineSubspace::Linear
            )
            .is_none()
        );
        assert!(
            cosine(
                &Twist::linear(f64::INFINITY, 0.0, 0.0),
                &h,
                CosineSubspace::Linear
            )
            .is_none()
        );
        let huge = Twist::linear(1e300, 1e300, 0.0);
        assert!(cosine(&huge, &h, CosineSubspace::Linear).is_none());
    }

    #[test]
    fn validate_names_the_field() {
        type Set = fn(&mut ObservationConfig, f64);
        let cfg = ObservationConfig {
            weight_cap: 0.3,
            ..ObservationConfig::default()
        };
        let msg = cfg.validate().unwrap_err().to_string();
        assert!(
            msg.contains("observation.weight_cap") && msg.contains("0.3"),
            "{msg}"
        );
        assert!(ObservationConfig::default().validate().is_ok());
        // Not a number, and infinity, are out of every range.
        let fields: [(&str, Set); 6] = [
            ("observation.map_margin", |c, v| c.map_margin = v),
            ("observation.beta_per_s", |c, v| c.beta_per_s = v),
            ("observation.switch_rate_per_s", |c, v| {
                c.switch_rate_per_s = v;
            }),
            ("observation.progress_per_m", |c, v| c.progress_per_m = v),
            ("observation.rest_evidence_per_s", |c, v| {
                c.rest_evidence_per_s = v;
            }),
            ("observation.rest_radius_m", |c, v| c.rest_radius_m = v),
        ];
        for (field, set) in fields {
            for bad in [f64::NAN, f64::INFINITY, -1.0] {
                let mut cfg = ObservationConfig::default();
                set(&mut cfg, bad);
                let msg = cfg.validate().unwrap_err().to_string();
                assert!(msg.contains(field), "{field} = {bad}: {msg}");
            }
        }
    }
}
