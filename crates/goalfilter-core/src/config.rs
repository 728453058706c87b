//! The one configuration of the core, with the paper's values as defaults.

use crate::arbitration::Arbitration;
use crate::compress::CompressionConfig;
use crate::error::Result;
use crate::observation::ObservationConfig;
use crate::plan::TrackerConfig;
use crate::transition::{CoverageConfig, MergePolicy};

/// Every parameter of the algorithm (DESIGN.md §3). `Config::default()` is the paper's method;
/// the ablations switch one part off by changing one field.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Smoothing, β, cap, floor, idle detection, the no-match gate.
    pub observation: ObservationConfig,
    /// How much assistance is blended in. Default: the paper's α = 0.1 above 0.8.
    pub arbitration: Arbitration,
    /// Gains and limits for turning plans into `a_R`.
    pub tracker: TrackerConfig,
    /// Binning and the Good–Turing stop for transitions.
    pub coverage: CoverageConfig,
    /// How a new goal set enters the belief. Default: the paper's replace.
    pub merge: MergePolicy,
    /// Tolerances for compressing the human's trajectories.
    pub compression: CompressionConfig,
}

impl Config {
    /// Checks every part.
    ///
    /// # Errors
    /// [`Error::Config`](crate::Error::Config) naming the first field out of range.
    pub fn validate(&self) -> Result<()> {
        self.observation.validate()?;
        self.arbitration.validate()?;
        self.tracker.validate()?;
        self.coverage.validate()?;
        self.merge.validate()?;
        self.compression.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transition::Stopping;
    use std::time::Duration;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let c = Config::default();
        c.validate().unwrap();
        assert_eq!(c.observation.smoothing_window, Duration::from_secs(1));
        assert_eq!(c.observation.weight_cap, 0.95);
        assert!(c.observation.no_match_gate);
        assert_eq!(
            c.arbitration,
            Arbitration::Threshold {
                alpha: 0.1,
                confidence: 0.8
            }
        );
        assert!(
            matches!(c.coverage.stopping, Stopping::GoodTuring { target, .. } if target == 0.95)
        );
        assert!(c.coverage.drop_singletons);
        assert_eq!(
            c.merge,
            MergePolicy::CarryOver {
                posterior_share: 0.75
            }
        );
    }
}
