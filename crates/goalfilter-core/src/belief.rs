//! The belief: goal particles with normalised weights, and the paper's weight update.

use crate::error::{Error, Result};
use crate::goal::Goal;
use crate::simd::dispatched;

/// Index of a particle in the current [`Belief`]. Valid until the goal set is replaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParticleIndex(pub usize);

/// The particle set `G_t` with weights `w_t`. Goals are distinct; weights are finite, non-negative
/// and sum, with [`Belief::outside`], to one (an empty belief has no weights at all). Goals and
/// weights are kept in two parallel vectors so the per-tick update runs over a dense slice of
/// `f64`.
///
/// `outside` is the probability that the person's goal is none of the set's — the open world of
/// a goal set that was sampled, not enumerated. It is 0 in the paper's closed world (every
/// constructor starts there; [`Belief::with_outside`] opens it). In the update it is a goal
/// whose alignment is always 0, as an unknown goal's is on average.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Belief {
    goals: Vec<Goal>,
    weights: Vec<f64>,
    outside: f64,
}

/// Largest exponent step one update may take; keeps `exp` far inside f64's range.
const MAX_BETA_PER_UPDATE: f64 = 300.0;

/// `w_i *= exp(β·(cos_i − 1))` for every weight (undefined — NaN or ±∞ — or missing alignments
/// count as 0); returns the new sum. Generic over `exp` so that each variant is compiled with it
/// inlined.
#[inline]
fn multiply_by_likelihoods(
    weights: &mut [f64],
    cos: &[f64],
    beta: f64,
    exp: impl Fn(f64) -> f64,
) -> f64 {
    let factor = |c: f64| {
        let c = if c.is_finite() {
            c.clamp(-1.0, 1.0)
        } else {
            0.0
        };
        exp(beta * (c - 1.0))
    };
    let scored_len = cos.len().min(weights.len());
    let (scored, unscored) = weights.split_at_mut(scored_len);
    for (w, &c) in scored.iter_mut().zip(&cos[..scored_len]) {
        *w *= factor(c);
    }
    let undefined = factor(f64::NAN);
    for w in unscored {
        *w *= undefined;
    }
    sum(weights)
}

/// The sum of `xs` in four running sums (the loop vectorises; the order, and so the result,
/// is the same on every machine).
#[inline]
fn sum(xs: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let chunks = xs.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x;
        }
    }
    rest.iter()
        .fold((acc[0] + acc[1]) + (acc[2] + acc[3]), |t, x| t + x)
}

/// The first largest of `xs` and where it is (`None` when empty; NaN is never largest).
#[inline]
fn argmax(xs: &[f64]) -> Option<(ParticleIndex, f64)> {
    let largest = largest(xs);
    let i = xs.iter().position(|&x| x == largest)?;
    Some((ParticleIndex(i), largest))
}

/// The largest of `xs` (−∞ when empty; NaN is never largest), in four running maxima: one
/// chain of `max` would wait on each step, and the largest does not depend on the order.
#[inline]
fn largest(xs: &[f64]) -> f64 {
    let mut acc = [f64::NEG_INFINITY; 4];
    let chunks = xs.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a = a.max(x);
        }
    }
    let four = acc[0].max(acc[1]).max(acc[2].max(acc[3]));
    rest.iter().copied().fold(four, f64::max)
}

/// Replaces every `x` of `xs` by `f(x)` and returns the first largest of them and where it
/// is, as [`argmax`] would afterwards (the largest taken in the same pass).
#[inline]
fn map_argmax(xs: &mut [f64], mut f: impl FnMut(f64) -> f64) -> Option<(ParticleIndex, f64)> {
    let mut acc = [f64::NEG_INFINITY; 4];
    let mut chunks = xs.chunks_exact_mut(4);
    for c in &mut chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *x = f(*x);
            *a = a.max(*x);
        }
    }
    let four = acc[0].max(acc[1]).max(acc[2].max(acc[3]));
    let largest = chunks.into_remainder().iter_mut().fold(four, |m, x| {
        *x = f(*x);
        m.max(*x)
    });
    let i = xs.iter().position(|&x| x == largest)?;
    Some((ParticleIndex(i), largest))
}

dispatched! {
/// [`multiply_by_likelihoods`] with the degree-7 series, the update's loop at control rates,
/// built for AVX2 where the CPU has it.
fn taylor7_likelihoods(weights: &mut [f64], cos: &[f64], beta: f64) {
    for (w, &c) in weights.iter_mut().zip(cos) {
        let c = if c.is_finite() { c.clamp(-1.0, 1.0) } else { 0.0 };
        *w *= exp_taylor::<7>(beta * (c - 1.0));
    }
}
}

/// `1/k!` for k = 0..=13.
const INVERSE_FACTORIALS: [f64; 14] = [
    1.0,
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// `e^x` by its Taylor series to degree `DEGREE` (Horner form), for small `|x|`. Degree 7 is exact
/// to rounding for `|x| ≤ 1/32` (the first term left out is below (1/32)⁸/8! ≈ 2·10⁻¹⁷, under
/// f64's half-ulp of 1.1·10⁻¹⁶), degree 13 for `|x| ≤ 1/4` (0.25¹⁴/14! ≈ 4·10⁻²⁰).
#[inline]
fn exp_taylor<const DEGREE: usize>(x: f64) -> f64 {
    INVERSE_FACTORIALS[..=DEGREE]
        .iter()
        .rev()
        .fold(0.0, |acc, &k| acc * x + k)
}

impl Belief {
    /// Builds a belief from goals and unnormalised non-negative weights (e.g. bin counts).
    ///
    /// # Errors
    /// [`Error::Invalid`] when a goal repeats, a weight is negative or not finite, or all weights
    /// are zero while there are goals.
    pub fn from_weights(goals: impl IntoIterator<Item = (Goal, f64)>) -> Result<Self> {
        let (goals, weights): (Vec<Goal>, Vec<f64>) = goals.into_iter().unzip();
        for (i, (goal, &weight)) in goals.iter().zip(&weights).enumerate() {
            if !(weight.is_finite() && weight >= 0.0) {
                return Err(Error::Invalid {
                    what: "goal set",
                    reason: format!("weight of {goal} is {weight}: expected a finite number ≥ 0"),
                });
            }
            if goals[..i].contains(goal) {
                return Err(Error::Invalid {
                    what: "goal set",
                    reason: format!("{goal} appears twice"),
                });
            }
        }
        let total: f64 = weights.iter().sum();
        if !goals.is_empty() && total <= 0.0 {
            return Err(Error::Invalid {
                what: "goal set",
                reason: "every weight is zero".to_owned(),
            });
        }
        let mut belief = Self {
            goals,
            weights,
            outside: 0.0,
        };
        belief.scale_to_one(total, 0.0);
        Ok(belief)
    }

    /// This belief with `share` of the probability on a goal outside the set (clamped to
    /// [0, 1); not a finite number counts as 0), the goals keeping their proportions. An empty
    /// belief stays closed.
    #[must_use]
    pub fn with_outside(mut self, share: f64) -> Self {
        let share = if share.is_finite() {
            share.clamp(0.0, 1.0 - 1e-12)
        } else {
            0.0
        };
        let total: f64 = self.weights.iter().sum();
        if self.goals.is_empty() || !(total.is_finite() && total > 0.0) {
            return self;
        }
        let scale = (1.0 - share) / total;
        for w in &mut self.weights {
            *w *= scale;
        }
        self.outside = share;
        self
    }

    /// The probability that the person's goal is none of the set's (0 in a closed world).
    pub fn outside(&self) -> f64 {
        self.outside
    }

    /// Equal weights over distinct goals.
    ///
    /// # Errors
    /// [`Error::Invalid`] when a goal repeats.
    pub fn uniform(goals: impl IntoIterator<Item = Goal>) -> Result<Self> {
        Self::from_weights(goals.into_iter().map(|g| (g, 1.0)))
    }

    /// The goals, in particle order.
    pub fn goals(&self) -> &[Goal] {
        &self.goals
    }

    /// The weights, in particle order; with [`Belief::outside`] they sum to one.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Goals with their weights.
    pub fn iter(&self) -> impl Iterator<Item = (&Goal, f64)> {
        self.goals.iter().zip(self.weights.iter().copied())
    }

    /// Number of particles `N_t`.
    pub fn len(&self) -> usize {
        self.goals.len()
    }

    /// True when there is no goal to believe in.
    pub fn is_empty(&self) -> bool {
        self.goals.is_empty()
    }

    /// Where a goal sits in this belief, if it does.
    pub fn position(&self, goal: &Goal) -> Option<ParticleIndex> {
        self.goals.iter().position(|g| g == goal).map(ParticleIndex)
    }

    /// The goal of a particle.
    pub fn goal(&self, i: ParticleIndex) -> Option<&Goal> {
        self.goals.get(i.0)
    }

    /// The weight of a particle.
    pub fn weight(&self, i: ParticleIndex) -> Option<f64> {
        self.weights.get(i.0).copied()
    }

    /// The maximum a-posteriori particle and its weight (the first of equals).
    pub fn map(&self) -> Option<(ParticleIndex, f64)> {
        argmax(&self.weights)
    }

    /// The paper's update, `w_i ∝ w_i·exp(β·(cos_i + 1))`, then a floor and the cap.
    ///
    /// `cos[i]` is particle `i`'s cosine alignment, NaN when it is undefined (a zero or broken
    /// assistive action); an undefined alignment (NaN or ±∞) counts as 0, neither for nor
    /// against, and values are clamped to [-1, 1]. Each factor is computed as `exp(β·(cos_i − 1))`, which
    /// differs from the paper's by the constant `exp(2β)` (gone after normalisation) and cannot
    /// overflow; β above 300 per update is treated as 300 so it cannot underflow either. `floor`
    /// (≥ 0) keeps every weight at least that large so a goal can recover; `cap` (in [0.5, 1]) is
    /// the paper's upper bound, the excess going to the other particles in proportion to their
    /// weights. Extra entries of `cos` are ignored, missing ones count as undefined. Returns the
    /// MAP particle afterwards, as [`Belief::map`] would. Allocates nothing.
    pub fn update(
        &mut self,
        cos: &[f64],
        beta: f64,
        floor: f64,
        cap: f64,
    ) -> Option<(ParticleIndex, f64)> {
        if beta.is_nan() || beta < 0.0 || self.weights.is_empty() {
            return self.map();
        }
        let beta = beta.min(MAX_BETA_PER_UPDATE);
        // Exponents lie in [−2β, 0]. At control rates β per update is small (0.01 at 1 kHz with
        // the default 10 /s), where a short polynomial is exact to rounding and, unlike a libm
        // call, is inlined into the loop.
        let weights = &mut self.weights;
        let (mut total, neutral) = if 2.0 * beta <= 1.0 / 32.0 {
            let scored_len = cos.len().min(weights.len());
            let (scored, unscored) = weights.split_at_mut(scored_len);
            taylor7_likelihoods(scored, &cos[..scored_len], beta);
            let undefined = exp_taylor::<7>(-beta);
            for w in unscored {
                *w *= undefined;
            }
            (sum(weights), undefined)
        } else if 2.0 * beta <= 0.25 {
            let total = multiply_by_likelihoods(weights, cos, beta, exp_taylor::<13>);
            (total, exp_taylor::<13>(-beta))
        } else {
            (
                multiply_by_likelihoods(weights, cos, beta, f64::exp),
                (-beta).exp(),
            )
        };
        if self.outside > 0.0 {
            // A goal outside the set aligns with the input as a random direction does: cos 0.
            self.outside *= neutral;
            total += self.outside;
        }
        let map = self.scale_to_one(total, floor)?;
        Some(self.cap_at(map, cap))
    }

    /// Takes the weight of every particle `possible` says no to (it cannot be pursued from the
    /// state now) down to `floor`; `cap` is kept. In a closed world (`open` false) their weight
    /// goes to the others in proportion, and when no particle is possible nothing changes. In an
    /// open world it goes outside the set: a person whose goal has become impossible — often
    /// because they reached it — now pursues one the set was not proposed for. Returns the MAP
    /// particle. Allocates nothing.
    pub fn suppress(
        &mut self,
        possible: &[bool],
        floor: f64,
        cap: f64,
        open: bool,
    ) -> Option<(ParticleIndex, f64)> {
        let allowed = |i: usize| possible.get(i).copied().unwrap_or(true);
        let none = !(0..self.weights.len()).any(allowed);
        if (0..self.weights.len()).all(allowed) || (none && !open) {
            return self.map();
        }
        let mut total = self.outside;
        let mut removed = 0.0;
        for (i, w) in self.weights.iter_mut().enumerate() {
            if !allowed(i) {
                removed += *w;
                *w = 0.0;
            }
            total += *w;
        }
        if open {
            self.outside += removed;
            total += removed;
        }
        let map = self.scale_to_one(total, floor)?;
        Some(self.cap_at(map, cap))
    }

    /// One step of a hidden Markov model whose goal switches with probability `share` to any
    /// goal of the set alike: `w_i ← (1 − share)·w_i + share·(1 − outside)/N` (the share
    /// outside the set stays). Keeps the weights summing to one and under a cap they were
    /// under; returns the MAP particle. Allocates nothing.
    pub fn forget(&mut self, share: f64) -> Option<(ParticleIndex, f64)> {
        if share.is_finite() && share > 0.0 && !self.weights.is_empty() {
            let share = share.min(1.0);
            #[allow(clippy::cast_precision_loss)] // goal sets are small
            let even = share * (1.0 - self.outside) / self.weights.len() as f64;
            return map_argmax(&mut self.weights, |w| (1.0 - share) * w + even);
        }
        self.map()
    }

    /// Enforces `w_i ≤ cap` by giving the excess of the largest weight to the others, in
    /// proportion to their weights (evenly if they are all zero). With `cap ≥ 0.5` only one weight
    /// can exceed it, so one pass is exact. A single particle keeps weight 1.
    pub fn apply_cap(&mut self, cap: f64) {
        if let Some(map) = self.map() {
            self.cap_at(map, cap);
        }
    }

    /// [`Belief::apply_cap`] with the MAP particle already known; returns it after capping.
    fn cap_at(&mut self, map: (ParticleIndex, f64), cap: f64) -> (ParticleIndex, f64) {
        let (ParticleIndex(m), w_max) = map;
        let n = self.weights.len();
        if n < 2 || w_max <= cap {
            return map;
        }
        // Summed, not `1 − w_max`: near the cap that subtraction would cancel catastrophically.
        let rest = sum(&self.weights[..m]) + sum(&self.weights[m + 1..]) + self.outside;
        let others_total = 1.0 - cap;
        if rest > 0.0 {
            let scale = others_total / rest;
            for w in &mut self.weights {
                *w *= scale;
            }
            self.outside *= scale;
        } else {
            let even = others_total / (n - 1) as f64;
            for w in &mut self.weights {
                *w = even;
            }
        }
        self.weights[m] = cap;
        (ParticleIndex(m), cap)
    }

    /// Divides by `total` (the sum of the weights and `outside`), raises each weight to at least
    /// `floor` and renormalises; returns the MAP particle (`None` when empty). A degenerate sum (zero or not
    /// finite) resets the weights to uniform, which is all the filter knows when its numbers have
    /// gone bad.
    fn scale_to_one(&mut self, total: f64, floor: f64) -> Option<(ParticleIndex, f64)> {
        if !(total.is_finite() && total > 0.0) {
            let uniform = 1.0 / self.weights.len() as f64;
            self.weights.fill(uniform);
            self.outside = 0.0;
            return self.map();
        }
        let inverse = 1.0 / total;
        self.outside *= inverse;
        let mut raised = 0_usize;
        let best = map_argmax(&mut self.weights, |w| {
            let scaled = w * inverse;
            raised += usize::from(scaled < floor);
            scaled.max(floor)
        });
        if raised == 0 {
            return best;
        }
        let floored_total = sum(&self.weights) + self.outside;
        // Scaling by a positive number keeps the MAP where it is.
        let inverse = 1.0 / floored_total;
        for w in &mut self.weights {
            *w *= inverse;
        }
        self.outside *= inverse;
        best.map(|(i, w)| (i, w * inverse))
    }

    /// Mutable weights for the merge policies; callers renormalise through [`Belief::from_weights`].
    pub(crate) fn weights_mut(&mut self) -> &mut [f64] {
        &mut self.weights
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_maxima_in_four_lanes_find_what_one_chain_finds() {
        // Lengths 0 to 11 cover every remainder; ties, NaNs and infinities included.
        let pool = [
            0.5,
            0.25,
            f64::NAN,
            0.5,
            1e-9,
            f64::INFINITY,
            0.0,
            0.75,
            0.75,
            -1.0,
        ];
        for len in 0..12 {
            for start in 0..pool.len() {
                let xs: Vec<f64> = (0..len)
                    .map(|i| pool[(start + 3 * i) % pool.len()])
                    .collect();
                let chain = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let first = xs.iter().position(|&x| x == chain).map(ParticleIndex);
                assert_eq!(largest(&xs).to_bits(), chain.to_bits(), "{xs:?}");
                assert_eq!(argmax(&xs).map(|(i, _)| i), first, "{xs:?}");
                let mut doubled = xs.clone();
                let found = map_argmax(&mut doubled, |x| 2.0 * x);
                let expected: Vec<f64> = xs.iter().map(|x| 2.0 * x).collect();
                assert_eq!(found, argmax(&expected), "{xs:?}");
                assert_eq!(format!("{doubled:?}"), format!("{expected:?}"));
            }
        }
    }

    fn goals(names: &[&str]) -> Vec<Goal> {
        names.iter().map(|n| Goal::new("reach", n)).collect()
    }

    fn weights(b: &Belief) -> Vec<f64> {
        b.weights().to_vec()
    }

    #[test]
    fn forgetting_mixes_toward_uniform_and_suppressing_moves_weight_to_the_possible() {
        let mut b = Belief::from_weights(
            goals(&["a", "b", "c", "d"])
                .into_iter()
                .zip([0.7, 0.1, 0.1, 0.1]),
        )
        .unwrap();
        let (map, w) = b.forget(0.2).unwrap();
        // 0.8·0.7 + 0.2/4 = 0.61; 0.8·0.1 + 0.05 = 0.13.
        assert_eq!(map, ParticleIndex(0));
        assert!((w - 0.61).abs() < 1e-12);
        assert_close(&weights(&b), &[0.61, 0.13, 0.13, 0.13], 1e-12);
        assert_eq!(b.forget(f64::NAN), b.map());
        // a is impossible: its weight goes to the others in proportion (0.13 each of 0.39).
        let (map, w) = b
            .suppress(&[false, true, true, true], 0.0, 0.95, false)
            .unwrap();
        assert!(map.0 > 0 && (w - 1.0 / 3.0).abs() < 1e-12);
        assert_close(&weights(&b), &[0.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0], 1e-12);
        // Nothing possible: nothing changes. The cap holds after a suppression.
        let before = weights(&b);
        b.suppress(&[false; 4], 0.0, 0.95, false);
        assert_eq!(weights(&b), before);
        let mut two = Belief::uniform(goals(&["a", "b"])).unwrap();
        two.suppress(&[true, false], 1e-9, 0.95, false);
        assert_close(&weights(&two), &[0.95, 0.05], 1e-9);
    }

    #[test]
    fn an_open_world_keeps_a_share_outside_the_set_by_hand() {
        let sum = |b: &Belief| b.weights().iter().sum::<f64>() + b.outside();
        // Prior (0.5, 0.3, 0.2) with 0.1 outside: the goals keep their proportions.
        let mut b = Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([5.0, 3.0, 2.0]))
            .unwrap()
            .with_outside(0.1);
        assert_close(&weights(&b), &[0.45, 0.27, 0.18], 1e-12);
        assert!((b.outside() - 0.1).abs() < 1e-12);
        // cos = (1, 0, −1), β = 0.5: factors e⁰, e^−0.5, e^−1 and, for the outside, e^−0.5.
        // 0.45, 0.163763, 0.066218, 0.060653; sum 0.740635 → (0.607587, 0.221112, 0.089407,
        // 0.081893).
        b.update(&[1.0, 0.0, -1.0], 0.5, 0.0, 1.0);
        assert_close(&weights(&b), &[0.607_587, 0.221_112, 0.089_407], 2e-6);
        assert!((b.outside() - 0.081_893).abs() < 2e-6, "{b:?}");
        // Forgetting mixes the goals toward uniform and leaves the outside alone.
        let outside = b.outside();
        b.forget(0.3);
        assert!((b.outside() - outside).abs() < 1e-15 && (sum(&b) - 1.0).abs() < 1e-12);
        // A goal that became impossible gives its weight to the outside in an open world…
        let (before_a, before_b) = (weights(&b)[0], weights(&b)[1]);
        let (map, w) = b.suppress(&[false, true, true], 0.0, 0.95, true).unwrap();
        assert_eq!(map, ParticleIndex(1));
        assert!((w - before_b).abs() < 1e-12);
        assert!((b.outside() - (outside + before_a)).abs() < 1e-12);
        // …and the cap's excess goes, in proportion, to the other goals and the outside.
        let mut c = Belief::from_weights(goals(&["a", "b"]).into_iter().zip([0.97, 0.01]))
            .unwrap()
            .with_outside(0.02);
        c.apply_cap(0.5);
        assert!((weights(&c)[0] - 0.5).abs() < 1e-12);
        assert!(
            (c.outside() - 2.0 * weights(&c)[1]).abs() < 1e-12 && (sum(&c) - 1.0).abs() < 1e-12
        );
        // With nothing possible, everything is outside; a closed world stays closed.
        let mut d = Belief::uniform(goals(&["a", "b"]))
            .unwrap()
            .with_outside(0.5);
        d.suppress(&[false, false], 0.0, 0.95, true);
        assert_eq!((weights(&d), d.outside()), (vec![0.0, 0.0], 1.0));
        let mut e = Belief::uniform(goals(&["a", "b"])).unwrap();
        e.update(&[1.0, -1.0], 1.0, 0.0, 1.0);
        e.suppress(&[true, false], 0.0, 0.95, true);
        assert!(
            e.outside() > 0.0,
            "the impossible goal's weight went outside"
        );
        assert_eq!(Belief::uniform(goals(&["a"])).unwrap().outside(), 0.0);
        assert_eq!(Belief::default().with_outside(0.5).outside(), 0.0);
        assert_eq!(
            Belief::uniform(goals(&["a"]))
                .unwrap()
                .with_outside(f64::NAN)
                .outside(),
            0.0
        );
    }

    fn assert_close(got: &[f64], want: &[f64], tol: f64) {
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < tol, "got {got:?}, want {want:?}");
        }
    }

    #[test]
    fn the_short_exponentials_agree_with_libm_on_their_ranges() {
        for k in 0..=10_000 {
            let x = -0.25 * f64::from(k) / 10_000.0;
            let (ours, libm) = (exp_taylor::<13>(x), x.exp());
            assert!(
                (ours - libm).abs() <= 4.0 * f64::EPSILON * libm,
                "{x}: {ours} vs {libm}"
            );
            let x = x / 8.0;
            let (ours, libm) = (exp_taylor::<7>(x), x.exp());
            assert!(
                (ours - libm).abs() <= 4.0 * f64::EPSILON * libm,
                "{x}: {ours} vs {libm}"
            );
        }
        // Outside its range the short series is measurably off: the ranges are not slack.
        assert!((exp_taylor::<7>(-0.25) - (-0.25f64).exp()).abs() > 1e-10);
    }

    #[test]
    fn two_goals_by_hand() {
        // Uniform prior, cos = (1, 0), β = 1: w ∝ (0.5·e², 0.5·e¹) → (e/(e+1), 1/(e+1)).
        let mut b = Belief::uniform(goals(&["a", "b"])).unwrap();
        b.update(&[1.0, 0.0], 1.0, 0.0, 1.0);
        assert_close(&weights(&b), &[0.731_058_578_6, 0.268_941_421_4], 1e-9);
    }

    #[test]
    fn three_goals_by_hand() {
        // Prior (0.5, 0.3, 0.2), cos = (1, 0, -1), β = 0.5: factors e¹, e^0.5, e⁰.
        // 0.5·2.718281828 = 1.359140914, 0.3·1.648721271 = 0.494616381, 0.2·1 = 0.2;
        // sum 2.053757295 → (0.661783, 0.240835, 0.097382).
        let mut b =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([5.0, 3.0, 2.0])).unwrap();
        b.update(&[1.0, 0.0, -1.0], 0.5, 0.0, 1.0);
        assert_close(&weights(&b), &[0.661_783, 0.240_835, 0.097_382], 1e-6);
        // An undefined alignment counts as cos = 0: the same update with b undefined.
        let mut c =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([5.0, 3.0, 2.0])).unwrap();
        c.update(&[1.0, f64::NAN, -1.0], 0.5, 0.0, 1.0);
        assert_close(&weights(&c), &weights(&b), 1e-12);
    }

    #[test]
    fn the_cap_redistributes_the_excess_in_proportion() {
        // (0.97, 0.02, 0.01) capped at 0.95: others share 0.05 as 2:1.
        let mut b =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([0.97, 0.02, 0.01]))
                .unwrap();
        b.apply_cap(0.95);
        assert_close(&weights(&b), &[0.95, 0.05 * 2.0 / 3.0, 0.05 / 3.0], 1e-12);
        // Repeated strong evidence never pushes the leader past the cap.
        for _ in 0..1000 {
            b.update(&[1.0, -1.0, -1.0], 5.0, 0.0, 0.95);
        }
        let w = weights(&b);
        assert!((w[0] - 0.95).abs() < 1e-12, "{w:?}");
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_cap_spreads_evenly_when_the_others_are_zero() {
        let mut b =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([1.0, 0.0, 0.0])).unwrap();
        b.apply_cap(0.9);
        assert_close(&weights(&b), &[0.9, 0.05, 0.05], 1e-12);
    }

    #[test]
    fn the_floor_keeps_a_losing_goal_recoverable() {
        let mut b = Belief::uniform(goals(&["a", "b"])).unwrap();
        for _ in 0..10_000 {
            b.update(&[1.0, -1.0], 2.0, 1e-6, 1.0);
        }
        assert!(weights(&b)[1] >= 0.999e-6);
        // Without a floor it underflows to zero and can never come back.
        let mut c = Belief::uniform(goals(&["a", "b"])).unwrap();
        for _ in 0..10_000 {
            c.update(&[1.0, -1.0], 2.0, 0.0, 1.0);
        }
        assert_eq!(weights(&c)[1], 0.0);
    }

    #[test]
    fn bad_sets_are_refused_with_the_goal_named() {
        let err = Belief::uniform([Goal::new("open", "oven"), Goal::new("open", "oven")])
            .unwrap_err()
            .to_string();
        assert!(err.contains("open(oven) appears twice"), "{err}");
        let err = Belief::from_weights([(Goal::new("open", "oven"), f64::NAN)])
            .unwrap_err()
            .to_string();
        assert!(err.contains("weight of open(oven) is NaN"), "{err}");
    }

    #[test]
    fn update_returns_the_map_it_leaves() {
        let mut b =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([1.0, 3.0, 2.0])).unwrap();
        for cos in [[1.0, f64::NAN, -1.0], [-1.0, 1.0, 0.5]] {
            for _ in 0..40 {
                let returned = b.update(&cos, 0.3, 1e-9, 0.95);
                assert_eq!(returned, b.map());
            }
        }
        assert_eq!(b.map().map(|(i, _)| i), Some(ParticleIndex(1)));
    }

    #[test]
    fn map_picks_the_heaviest() {
        let b =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([1.0, 3.0, 2.0])).unwrap();
        assert_eq!(b.map().unwrap().0, ParticleIndex(1));
        assert!(Belief::default().map().is_none());
    }
}
