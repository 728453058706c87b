//! The belief: goal particles with normalised weights, and the paper's weight update.

use crate::error::{Error, Result};
use crate::goal::Goal;

/// Index of a particle in the current [`Belief`]. Valid until the goal set is replaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParticleIndex(pub usize);

/// One hypothesis about the human's goal.
#[derive(Debug, Clone, PartialEq)]
pub struct Particle {
    /// The goal this particle stands for.
    pub goal: Goal,
    /// Its probability; the weights of a belief sum to one.
    pub weight: f64,
}

/// The particle set `G_t` with weights `w_t`. Goals are distinct; weights are finite, non-negative
/// and sum to one (an empty belief has no weights at all).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Belief {
    particles: Vec<Particle>,
}

impl Belief {
    /// Builds a belief from goals and unnormalised non-negative weights (e.g. bin counts).
    ///
    /// # Errors
    /// [`Error::Invalid`] when a goal repeats, a weight is negative or not finite, or all weights
    /// are zero while there are goals.
    pub fn from_weights(goals: impl IntoIterator<Item = (Goal, f64)>) -> Result<Self> {
        let particles: Vec<Particle> = goals
            .into_iter()
            .map(|(goal, weight)| Particle { goal, weight })
            .collect();
        for (i, p) in particles.iter().enumerate() {
            if !(p.weight.is_finite() && p.weight >= 0.0) {
                return Err(Error::Invalid {
                    what: "goal set",
                    reason: format!(
                        "weight of {} is {}: expected a finite number ≥ 0",
                        p.goal, p.weight
                    ),
                });
            }
            if particles[..i].iter().any(|q| q.goal == p.goal) {
                return Err(Error::Invalid {
                    what: "goal set",
                    reason: format!("{} appears twice", p.goal),
                });
            }
        }
        let total: f64 = particles.iter().map(|p| p.weight).sum();
        if !particles.is_empty() && total <= 0.0 {
            return Err(Error::Invalid {
                what: "goal set",
                reason: "every weight is zero".to_owned(),
            });
        }
        let mut belief = Self { particles };
        belief.normalise();
        Ok(belief)
    }

    /// Equal weights over distinct goals.
    ///
    /// # Errors
    /// [`Error::Invalid`] when a goal repeats.
    pub fn uniform(goals: impl IntoIterator<Item = Goal>) -> Result<Self> {
        Self::from_weights(goals.into_iter().map(|g| (g, 1.0)))
    }

    /// The particles in order.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// Number of particles `N_t`.
    pub fn len(&self) -> usize {
        self.particles.len()
    }

    /// True when there is no goal to believe in.
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    /// Where a goal sits in this belief, if it does.
    pub fn position(&self, goal: &Goal) -> Option<ParticleIndex> {
        self.particles
            .iter()
            .position(|p| &p.goal == goal)
            .map(ParticleIndex)
    }

    /// The maximum a-posteriori particle and its weight (the first of equals).
    pub fn map(&self) -> Option<(ParticleIndex, f64)> {
        let mut best: Option<(ParticleIndex, f64)> = None;
        for (i, p) in self.particles.iter().enumerate() {
            if best.is_none_or(|(_, w)| p.weight > w) {
                best = Some((ParticleIndex(i), p.weight));
            }
        }
        best
    }

    /// The paper's update, `w_i ∝ w_i·exp(β·(cos_i + 1))`, then a floor and the cap.
    ///
    /// `cos[i]` is particle `i`'s cosine alignment, or `None` when it is undefined (a zero or
    /// broken assistive action); an undefined alignment counts as 0, neither for nor against.
    /// The exponent is shifted by its maximum before `exp`, which changes nothing after
    /// normalisation but cannot overflow. `floor` (≥ 0) keeps every weight at least that large
    /// so a goal can recover; `cap` (in [0.5, 1]) is the paper's upper bound, the excess going to
    /// the other particles in proportion to their weights. Extra entries of `cos` are ignored,
    /// missing ones count as undefined. Allocates nothing.
    pub fn update(&mut self, cos: &[Option<f64>], beta: f64, floor: f64, cap: f64) {
        let alignment = |i: usize| match cos.get(i) {
            Some(Some(c)) => *c,
            _ => 0.0,
        };
        let max_alignment = (0..self.particles.len())
            .map(alignment)
            .fold(f64::NEG_INFINITY, f64::max);
        if !(beta.is_finite() && max_alignment.is_finite()) {
            return;
        }
        // exp(β(c_i + 1)) / exp(β(c_max + 1)) = exp(β(c_i − c_max)) ≤ 1.
        let mut total = 0.0;
        for (i, p) in self.particles.iter_mut().enumerate() {
            p.weight *= (beta * (alignment(i) - max_alignment)).exp();
            total += p.weight;
        }
        self.scale_to_one(total, floor);
        self.apply_cap(cap);
    }

    /// Enforces `w_i ≤ cap` by giving the excess of the largest weight to the others, in
    /// proportion to their weights (evenly if they are all zero). With `cap ≥ 0.5` only one weight
    /// can exceed it, so one pass is exact. A single particle keeps weight 1.
    pub fn apply_cap(&mut self, cap: f64) {
        let Some((ParticleIndex(m), w_max)) = self.map() else {
            return;
        };
        let n = self.particles.len();
        if n < 2 || w_max <= cap {
            return;
        }
        // Summed, not `1 − w_max`: near the cap that subtraction would cancel catastrophically.
        let rest: f64 = (self.particles.iter().enumerate())
            .filter(|&(i, _)| i != m)
            .map(|(_, p)| p.weight)
            .sum();
        let others_total = 1.0 - cap;
        for (i, p) in self.particles.iter_mut().enumerate() {
            if i == m {
                p.weight = cap;
            } else if rest > 0.0 {
                p.weight *= others_total / rest;
            } else {
                p.weight = others_total / (n - 1) as f64;
            }
        }
    }

    /// Rescales the weights to sum to one.
    fn normalise(&mut self) {
        let total = self.particles.iter().map(|p| p.weight).sum();
        self.scale_to_one(total, 0.0);
    }

    /// Divides by `total` (the weights' sum), raises each weight to at least `floor` and
    /// renormalises. A degenerate sum (zero or not finite) resets the weights to uniform, which
    /// is all the filter knows when its numbers have gone bad.
    fn scale_to_one(&mut self, total: f64, floor: f64) {
        if !(total.is_finite() && total > 0.0) {
            let uniform = 1.0 / self.particles.len() as f64;
            for p in &mut self.particles {
                p.weight = uniform;
            }
            return;
        }
        let inverse = 1.0 / total;
        let mut lowest = f64::INFINITY;
        for p in &mut self.particles {
            p.weight *= inverse;
            lowest = lowest.min(p.weight);
        }
        if lowest >= floor {
            return;
        }
        let mut floored_total = 0.0;
        for p in &mut self.particles {
            p.weight = p.weight.max(floor);
            floored_total += p.weight;
        }
        let inverse = 1.0 / floored_total;
        for p in &mut self.particles {
            p.weight *= inverse;
        }
    }

    /// Mutable weights for the merge policies; callers must renormalise via [`Belief::from_weights`].
    pub(crate) fn particles_mut(&mut self) -> &mut [Particle] {
        &mut self.particles
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goals(names: &[&str]) -> Vec<Goal> {
        names.iter().map(|n| Goal::new("reach", n)).collect()
    }

    fn weights(b: &Belief) -> Vec<f64> {
        b.particles().iter().map(|p| p.weight).collect()
    }

    fn assert_close(got: &[f64], want: &[f64], tol: f64) {
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < tol, "got {got:?}, want {want:?}");
        }
    }

    #[test]
    fn two_goals_by_hand() {
        // Uniform prior, cos = (1, 0), β = 1: w ∝ (0.5·e², 0.5·e¹) → (e/(e+1), 1/(e+1)).
        let mut b = Belief::uniform(goals(&["a", "b"])).unwrap();
        b.update(&[Some(1.0), Some(0.0)], 1.0, 0.0, 1.0);
        assert_close(&weights(&b), &[0.731_058_578_6, 0.268_941_421_4], 1e-9);
    }

    #[test]
    fn three_goals_by_hand() {
        // Prior (0.5, 0.3, 0.2), cos = (1, 0, -1), β = 0.5: factors e¹, e^0.5, e⁰.
        // 0.5·2.718281828 = 1.359140914, 0.3·1.648721271 = 0.494616381, 0.2·1 = 0.2;
        // sum 2.053757295 → (0.661783, 0.240835, 0.097382).
        let mut b =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([5.0, 3.0, 2.0])).unwrap();
        b.update(&[Some(1.0), Some(0.0), Some(-1.0)], 0.5, 0.0, 1.0);
        assert_close(&weights(&b), &[0.661_783, 0.240_835, 0.097_382], 1e-6);
        // An undefined alignment counts as cos = 0: the same update with b undefined.
        let mut c =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([5.0, 3.0, 2.0])).unwrap();
        c.update(&[Some(1.0), None, Some(-1.0)], 0.5, 0.0, 1.0);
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
            b.update(&[Some(1.0), Some(-1.0), Some(-1.0)], 5.0, 0.0, 0.95);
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
            b.update(&[Some(1.0), Some(-1.0)], 2.0, 1e-6, 1.0);
        }
        assert!(weights(&b)[1] >= 0.999e-6);
        // Without a floor it underflows to zero and can never come back.
        let mut c = Belief::uniform(goals(&["a", "b"])).unwrap();
        for _ in 0..10_000 {
            c.update(&[Some(1.0), Some(-1.0)], 2.0, 0.0, 1.0);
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
    fn map_picks_the_heaviest() {
        let b =
            Belief::from_weights(goals(&["a", "b", "c"]).into_iter().zip([1.0, 3.0, 2.0])).unwrap();
        assert_eq!(b.map().unwrap().0, ParticleIndex(1));
        assert!(Belief::default().map().is_none());
    }
}
