//! Simulated participants: operator parameters sampled from ranges, deterministically from the
//! study seed and the participant's index.

use std::ops::RangeInclusive;
use std::time::Duration;

use goalfilter_sim::OperatorConfig;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// The ranges participants are drawn from (uniformly). Our assumptions: the paper reports no
/// such parameters of its 12 participants.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticipantModel {
    /// Top speed at the stick. Default 0.10–0.20 m/s.
    pub speed_m_per_s: RangeInclusive<f64>,
    /// Direction noise relative to speed (precision). Default 0.1–0.5.
    pub noise: RangeInclusive<f64>,
    /// Reaction (perception) delay. Default 0.15–0.35 s.
    pub reaction_s: RangeInclusive<f64>,
    /// Pauses to think, per second of driving. Default 0–0.1.
    pub pause_rate_per_s: RangeInclusive<f64>,
    /// Share of participants who drive one axis at a time (mode switching). Default 0.25.
    pub one_axis_share: f64,
    /// How often they let go in the fine phase of a motion, per second (trust). Default 0.5–4.
    pub fine_trust_rate_per_s: RangeInclusive<f64>,
    /// How much time they let an arm slower than themselves cost them while they watch it
    /// (patience; `OperatorConfig::patience`). Default 1–3 s.
    pub patience_s: RangeInclusive<f64>,
    /// How often they change their mind mid-goal (start on the next goal, then go back), per
    /// second of driving. Default 0–0.03 (about one change in 30 s of driving at most).
    pub switch_rate_per_s: RangeInclusive<f64>,
    /// How long they follow the other goal before going back. Default 1–3 s.
    pub switch_for_s: RangeInclusive<f64>,
    /// Their trust in the arm at the start of a condition, 0 (sceptical) to 1 (trusting); it
    /// then follows what they see of the arm, from trial to trial of the condition
    /// (`OperatorConfig::reliance`). Default 0.5 for everyone (neutral: the let-go rates and
    /// patience as drawn); `eval --sweep reliance=…` varies it.
    pub reliance: RangeInclusive<f64>,
    /// How often they let go, per second, while the arm announces it would carry on toward
    /// their goal (`OperatorConfig::offer_rate_per_s`; only `ours-plus` announces). Default
    /// 1–3 (drawn after every other parameter, so the others are as they were without it).
    pub offer_rate_per_s: RangeInclusive<f64>,
    /// How well the arm's motion must agree with where they head, as a cosine, for them to go
    /// on watching rather than take over and trust it less (`OperatorConfig::trust_cos`). The
    /// same for everyone, and not drawn (so the other draws are as they were without it).
    /// Default 0.8, our assumption: we found no measured threshold for when a person watching
    /// an arm judges it astray; `eval --sweep trust_cos=…` shows what the findings owe to it.
    pub trust_cos: f64,
    /// The share of their trust they lose each time they see the arm go astray
    /// (`OperatorConfig::trust_loss`). The same for everyone, not drawn. Default 0.3.
    pub trust_loss: f64,
}

impl Default for ParticipantModel {
    fn default() -> Self {
        Self {
            speed_m_per_s: 0.10..=0.20,
            noise: 0.1..=0.5,
            reaction_s: 0.15..=0.35,
            pause_rate_per_s: 0.0..=0.1,
            one_axis_share: 0.25,
            fine_trust_rate_per_s: 0.5..=4.0,
            patience_s: 1.0..=3.0,
            switch_rate_per_s: 0.0..=0.03,
            switch_for_s: 1.0..=3.0,
            reliance: 0.5..=0.5,
            offer_rate_per_s: 1.0..=3.0,
            trust_cos: OperatorConfig::default().trust_cos,
            trust_loss: OperatorConfig::default().trust_loss,
        }
    }
}

/// One simulated participant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Participant {
    /// Numbered from 0.
    pub index: usize,
    /// Seed of its noise (the same in every condition, as a person is the same person).
    pub seed: u64,
    /// Its parameters.
    #[serde(skip)]
    pub operator: OperatorConfig,
}

/// A seed for `index` under `study_seed` (the `SplitMix64` finaliser of both: nearby seeds give unrelated
/// streams).
pub fn derive_seed(study_seed: u64, index: u64) -> u64 {
    let mut z = study_seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn draw(rng: &mut ChaCha8Rng, range: &RangeInclusive<f64>) -> f64 {
    let (lo, hi) = (*range.start(), *range.end());
    if hi > lo {
        lo + (hi - lo) * rng.random::<f64>()
    } else {
        lo
    }
}

/// `n` participants drawn from `model` under `study_seed`; participant `i` is the same whatever
/// `n` is.
pub fn population(n: usize, study_seed: u64, model: &ParticipantModel) -> Vec<Participant> {
    (0..n)
        .map(|index| {
            let seed = derive_seed(study_seed, index as u64);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let secs = |rng: &mut ChaCha8Rng, r: &RangeInclusive<f64>| {
                Duration::from_secs_f64(draw(rng, r).max(0.0))
            };
            let operator = OperatorConfig {
                speed_m_per_s: draw(&mut rng, &model.speed_m_per_s),
                noise: draw(&mut rng, &model.noise),
                perception_delay: secs(&mut rng, &model.reaction_s),
                pause_rate_per_s: draw(&mut rng, &model.pause_rate_per_s),
                one_axis: rng.random::<f64>() < model.one_axis_share,
                fine_trust_rate_per_s: draw(&mut rng, &model.fine_trust_rate_per_s),
                patience: secs(&mut rng, &model.patience_s),
                switch_rate_per_s: draw(&mut rng, &model.switch_rate_per_s),
                switch_for: secs(&mut rng, &model.switch_for_s),
                reliance: draw(&mut rng, &model.reliance),
                trust_cos: model.trust_cos,
                trust_loss: model.trust_loss,
                seed,
                ..OperatorConfig::default()
            };
            let operator = OperatorConfig {
                offer_rate_per_s: draw(&mut rng, &model.offer_rate_per_s),
                ..operator
            };
            Participant {
                index,
                seed,
                operator,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_people_and_a_participant_does_not_depend_on_n() {
        let m = ParticipantModel::default();
        assert_eq!(population(12, 7, &m), population(12, 7, &m));
        assert_eq!(population(12, 7, &m)[..5], population(5, 7, &m)[..]);
        assert_ne!(population(3, 7, &m), population(3, 8, &m));
    }

    #[test]
    fn parameters_stay_in_their_ranges_and_styles_mix() {
        let m = ParticipantModel::default();
        let people = population(200, 1, &m);
        for p in &people {
            let o = &p.operator;
            assert!(m.speed_m_per_s.contains(&o.speed_m_per_s));
            assert!(m.noise.contains(&o.noise));
            assert!(m.reaction_s.contains(&o.perception_delay.as_secs_f64()));
            assert!(m.patience_s.contains(&o.patience.as_secs_f64()));
            assert!(m.switch_rate_per_s.contains(&o.switch_rate_per_s));
            assert!(m.switch_for_s.contains(&o.switch_for.as_secs_f64()));
        }
        let one_axis = people.iter().filter(|p| p.operator.one_axis).count();
        assert!(
            (25..=75).contains(&one_axis),
            "{one_axis} of 200 drive one axis at a time"
        );
    }
}
