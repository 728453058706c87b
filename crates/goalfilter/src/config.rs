//! The one TOML configuration: every parameter of the algorithm (the paper's, with its
//! defaults), the session, the safety limits, the LLM endpoint, the runtime and a ROS 2 arm. Each section is the library crate's own
//! config struct, read with `deny_unknown_fields`, so a misspelt key is an error naming the file,
//! the line and the key. `goalfilter config default` prints `default_config.toml`, the complete
//! default with a comment on every field; a test keeps that file equal to the `Default`s.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use goalfilter_core::Config;
use goalfilter_core::arbitration::Arbitration;
use goalfilter_core::compress::CompressionConfig;
use goalfilter_core::observation::ObservationConfig;
use goalfilter_core::plan::TrackerConfig;
use goalfilter_core::transition::{CoverageConfig, MergePolicy};
use goalfilter_llm::LlmConfig;
use goalfilter_session::SessionConfig;
use goalfilter_session::safety::SafetyLimits;
use serde::{Deserialize, Serialize};

/// The commented default configuration.
pub(crate) const DEFAULT_CONFIG: &str = include_str!("default_config.toml");

/// The environment variable an LLM API key is read from.
pub(crate) const API_KEY_VAR: &str = "OPENAI_API_KEY";

/// The `[runtime]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct RuntimeConfig {
    /// Control rate, Hz. Default 100.
    pub rate_hz: f64,
    /// Time limit of a session, seconds. Default 90 (the paper's trials).
    pub seconds: f64,
    /// A transition's simulated latency in virtual time, seconds. Default 2 (our assumption).
    pub virtual_transition_latency_s: f64,
    /// The skill library; empty for a fresh temporary starter library.
    pub library: PathBuf,
    /// The arm `demo` drives: `sim` (the built-in simulator) or `ros2`. Default `sim`.
    pub robot: String,
}

impl Default for RuntimeConfig {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            seconds: 90.0,
            virtual_transition_latency_s: 2.0,
            library: PathBuf::new(),
            robot: "sim".into(),
        }
    }
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct FileConfig {
    pub observation: ObservationConfig,
    pub arbitration: Arbitration,
    pub tracker: TrackerConfig,
    pub coverage: CoverageConfig,
    pub merge: MergePolicy,
    pub compression: CompressionConfig,
    pub session: SessionConfig,
    pub safety: SafetyLimits,
    pub llm: LlmConfig,
    pub runtime: RuntimeConfig,
    pub ros2: crate::ros2_config::Ros2Section,
}

impl FileConfig {
    /// Reads `text` (from `origin`, for the messages) and checks every range.
    ///
    /// # Errors
    /// Naming `origin`, the line and the key for a syntax error, an unknown key or a wrong
    /// type; naming the field for a value out of range.
    pub(crate) fn parse(origin: &str, text: &str) -> Result<Self> {
        let cfg: Self =
            toml::from_str(text).with_context(|| format!("{origin}: not a goalfilter config"))?;
        cfg.validate()
            .with_context(|| format!("{origin}: a value is out of range"))?;
        Ok(cfg)
    }

    /// Reads the file at `path`.
    ///
    /// # Errors
    /// As [`Self::parse`], or when the file cannot be read.
    pub(crate) fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the config file {}", path.display()))?;
        Self::parse(&path.display().to_string(), &text)
    }

    fn validate(&self) -> Result<()> {
        self.core().validate()?;
        self.safety.validate()?;
        self.ros2.validate()?;
        let r = &self.runtime;
        if !(r.rate_hz.is_finite() && (1.0..=10_000.0).contains(&r.rate_hz)) {
            bail!("runtime.rate_hz = {}: expected 1 to 10000", r.rate_hz);
        }
        if !(r.seconds.is_finite() && r.seconds > 0.0) {
            bail!(
                "runtime.seconds = {}: expected a positive number",
                r.seconds
            );
        }
        if !matches!(r.robot.as_str(), "sim" | "ros2") {
            bail!("runtime.robot = {:?}: expected sim or ros2", r.robot);
        }
        if !(r.virtual_transition_latency_s.is_finite() && r.virtual_transition_latency_s >= 0.0) {
            bail!(
                "runtime.virtual_transition_latency_s = {}: expected seconds ≥ 0",
                r.virtual_transition_latency_s
            );
        }
        for (field, weight) in [
            ("confident_weight", self.session.confident_weight),
            ("anticipate_weight", self.session.anticipate_weight),
            ("keep_weight", self.session.keep_weight),
        ] {
            if !(0.0..=1.0).contains(&weight) {
                bail!("session.{field} = {weight}: expected a weight in [0, 1]");
            }
        }
        Ok(())
    }

    /// The core's part.
    pub(crate) fn core(&self) -> Config {
        Config {
            observation: self.observation.clone(),
            arbitration: self.arbitration,
            tracker: self.tracker.clone(),
            coverage: self.coverage.clone(),
            merge: self.merge,
            compression: self.compression,
        }
    }

    /// The session's settings, with the core and safety sections in place.
    pub(crate) fn session_config(&self) -> SessionConfig {
        SessionConfig {
            core: self.core(),
            safety: self.safety,
            ..self.session.clone()
        }
    }

    /// The LLM settings, with the API key from the environment.
    pub(crate) fn llm_config(&self) -> LlmConfig {
        LlmConfig {
            api_key: std::env::var(API_KEY_VAR).ok().filter(|k| !k.is_empty()),
            ..self.llm.clone()
        }
    }
}

/// Reads `--config FILE`, or the defaults without one.
///
/// # Errors
/// As [`FileConfig::load`].
pub(crate) fn load_or_default(path: Option<&Path>) -> Result<FileConfig> {
    path.map_or_else(|| Ok(FileConfig::default()), FileConfig::load)
}

#[derive(Debug, Subcommand)]
pub(crate) enum ConfigCommand {
    /// Print the complete default configuration, a comment on every field.
    Default,
    /// Check configuration files: unknown keys, wrong types and values out of range.
    Check {
        /// The files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

pub(crate) fn run(cmd: &ConfigCommand) -> Result<()> {
    match cmd {
        ConfigCommand::Default => {
            print!("{DEFAULT_CONFIG}");
            Ok(())
        }
        ConfigCommand::Check { files } => {
            for f in files {
                FileConfig::load(f)?;
                println!("{}: ok", f.display());
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_printed_default_is_the_default() {
        assert_eq!(
            FileConfig::parse("default", DEFAULT_CONFIG).unwrap(),
            FileConfig::default()
        );
    }

    /// Every key the defaults serialise to is in the file and the file has no other keys, so a
    /// field added to a struct without its line (where it would silently default) fails here.
    #[test]
    fn the_printed_default_has_every_key_and_no_other() {
        fn keys(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
            if let toml::Value::Table(t) = v {
                for (k, v) in t {
                    let path = format!("{prefix}{k}");
                    keys(&format!("{path}."), v, out);
                    out.push(path);
                }
            }
        }
        let (mut file, mut defaults) = (Vec::new(), Vec::new());
        keys("", &toml::from_str(DEFAULT_CONFIG).unwrap(), &mut file);
        let serialised = toml::to_string(&FileConfig::default()).unwrap();
        keys("", &toml::from_str(&serialised).unwrap(), &mut defaults);
        file.sort();
        defaults.sort();
        assert_eq!(file, defaults);
    }

    #[test]
    fn every_field_and_section_of_the_printed_default_has_a_comment() {
        let lines: Vec<&str> = DEFAULT_CONFIG.lines().collect();
        for (i, line) in lines.iter().enumerate().skip(1) {
            if line.starts_with('[') || (line.contains(" = ") && !line.starts_with('#')) {
                assert!(
                    lines[i - 1].starts_with('#'),
                    "line {}: {line} has no comment above it",
                    i + 1
                );
            }
        }
    }

    #[test]
    fn a_file_that_still_calls_the_override_time_reject_after_loads() {
        let old = FileConfig::parse("old.toml", "[session]\nreject_after_s = 0.8\n").unwrap();
        assert_eq!(
            old.session.override_after,
            std::time::Duration::from_millis(800)
        );
    }

    #[test]
    fn an_unknown_key_is_named_with_its_file_and_line() {
        let err = FileConfig::parse("my.toml", "[observation]\nbeta_per_s = 5.0\nbetta = 1.0\n")
            .unwrap_err();
        let msg = format!("{err:#}");
        assert!(msg.contains("my.toml"), "{msg}");
        assert!(msg.contains("unknown field `betta`"), "{msg}");
        assert!(msg.contains("line 3"), "{msg}");
        let err = FileConfig::parse("my.toml", "[telemetry]\nx = 1\n").unwrap_err();
        assert!(
            format!("{err:#}").contains("unknown field `telemetry`"),
            "{err:#}"
        );
    }

    #[test]
    fn wrong_types_and_values_out_of_range_are_named() {
        let err =
            FileConfig::parse("a.toml", "[session]\ntransition_period_s = \"5\"\n").unwrap_err();
        let msg = format!("{err:#}");
        assert!(
            msg.contains("a.toml") && msg.contains("transition_period_s"),
            "{msg}"
        );
        let err = FileConfig::parse("b.toml", "[session]\noverride_after_s = -1.0\n").unwrap_err();
        assert!(
            format!("{err:#}").contains("expected a number of seconds"),
            "{err:#}"
        );
        let err = FileConfig::parse("c.toml", "[runtime]\nrate_hz = 0.0\n").unwrap_err();
        assert!(format!("{err:#}").contains("runtime.rate_hz"), "{err:#}");
        let err = FileConfig::parse("d.toml", "[observation]\nweight_cap = 2.0\n").unwrap_err();
        assert!(format!("{err:#}").contains("weight_cap"), "{err:#}");
        let err = FileConfig::parse("e.toml", "[safety]\nmax_speed_m_per_s = -1.0\n").unwrap_err();
        assert!(
            format!("{err:#}").contains("safety.max_speed_m_per_s"),
            "{err:#}"
        );
        let err = FileConfig::parse("f.toml", "[session]\nanticipate_weight = 1.5\n").unwrap_err();
        let text = format!("{err:#}");
        assert!(
            text.contains("f.toml") && text.contains("session.anticipate_weight = 1.5"),
            "{text}"
        );
        let err = FileConfig::parse("f.toml", "[session]\nkeep_weight = -0.1\n").unwrap_err();
        let text = format!("{err:#}");
        assert!(
            text.contains("f.toml") && text.contains("session.keep_weight = -0.1"),
            "{text}"
        );
    }

    /// The file with only `section` holding `key = value` (dotted sections as nested tables).
    fn alone(section: &str, entries: &[(&str, toml::Value)]) -> String {
        let mut table = toml::Table::new();
        for (k, v) in entries {
            table.insert((*k).to_owned(), v.clone());
        }
        let mut value = toml::Value::Table(table);
        for part in section.rsplit('.') {
            let mut outer = toml::Table::new();
            outer.insert(part.to_owned(), value);
            value = toml::Value::Table(outer);
        }
        toml::to_string(&value).unwrap()
    }

    /// The value at `path` of the configuration as it serialises.
    fn lookup(cfg: &FileConfig, path: &str) -> Option<toml::Value> {
        let mut v: toml::Value = toml::Value::try_from(cfg).unwrap();
        for part in path.split('.') {
            v = v.as_table()?.get(part)?.clone();
        }
        Some(v)
    }

    /// Issue 15: every key of the printed default, set alone in its section, reads and leaves
    /// every other key at its default (before, `[arbitration] alpha = 0.2` alone was refused:
    /// `missing field rule`).
    #[test]
    fn every_key_of_the_printed_default_can_be_set_alone() {
        fn leaves(prefix: &str, t: &toml::Table, out: &mut Vec<(String, String, toml::Value)>) {
            for (k, v) in t {
                match v {
                    toml::Value::Table(inner) => leaves(&format!("{prefix}{k}."), inner, out),
                    _ => out.push((
                        prefix.trim_end_matches('.').to_owned(),
                        k.clone(),
                        v.clone(),
                    )),
                }
            }
        }
        let mut all = Vec::new();
        leaves("", &toml::from_str(DEFAULT_CONFIG).unwrap(), &mut all);
        assert!(all.len() > 50, "{} keys", all.len());
        for (section, key, value) in &all {
            let text = alone(section, &[(key, value.clone())]);
            let cfg = FileConfig::parse("alone.toml", &text)
                .unwrap_or_else(|e| panic!("[{section}] {key} alone: {e:#}"));
            assert_eq!(cfg, FileConfig::default(), "[{section}] {key} alone");
        }
    }

    /// Every key of every rule that is not its section's default, with a value not its default.
    fn tagged_cases() -> Vec<(
        &'static str,
        &'static str,
        &'static str,
        &'static str,
        toml::Value,
    )> {
        use toml::Value::{Float, Integer};
        vec![
            ("arbitration", "rule", "threshold", "alpha", Float(0.2)),
            ("arbitration", "rule", "threshold", "confidence", Float(0.7)),
            (
                "arbitration",
                "rule",
                "linear_ramp",
                "confidence_low",
                Float(0.3),
            ),
            (
                "arbitration",
                "rule",
                "linear_ramp",
                "confidence_high",
                Float(0.95),
            ),
            (
                "arbitration",
                "rule",
                "linear_ramp",
                "max_alpha",
                Float(0.4),
            ),
            (
                "arbitration",
                "rule",
                "cosine_sigmoid",
                "steepness",
                Float(5.0),
            ),
            (
                "arbitration",
                "rule",
                "cosine_sigmoid",
                "midpoint_cos",
                Float(0.2),
            ),
            (
                "arbitration",
                "rule",
                "cosine_sigmoid",
                "max_alpha",
                Float(0.3),
            ),
            (
                "arbitration",
                "rule",
                "full_autonomy",
                "commit_confidence",
                Float(0.7),
            ),
            (
                "arbitration",
                "rule",
                "full_autonomy",
                "override_cos",
                Float(-0.2),
            ),
            (
                "arbitration",
                "rule",
                "agree_and_carry",
                "agree_cos",
                Float(0.3),
            ),
            (
                "arbitration",
                "rule",
                "agree_and_carry",
                "carry_cos",
                Float(0.7),
            ),
            ("merge", "rule", "carry_over", "posterior_share", Float(0.3)),
            (
                "coverage.stopping",
                "rule",
                "good_turing",
                "target",
                Float(0.9),
            ),
            (
                "coverage.stopping",
                "rule",
                "good_turing",
                "min_samples",
                Integer(4),
            ),
            ("coverage.stopping", "rule", "fixed", "samples", Integer(30)),
            (
                "observation.subspace",
                "kind",
                "linear_angular",
                "length_scale_m",
                Float(0.2),
            ),
        ]
    }

    /// Each key of a rule that is not the default one, set with only its rule, is read and the
    /// rule's other keys take their documented defaults.
    #[test]
    fn each_key_of_every_tagged_rule_can_be_set_with_only_its_rule() {
        use toml::Value::String as Str;
        for (section, tag, rule, key, value) in tagged_cases() {
            let text = alone(
                section,
                &[(tag, Str(rule.to_owned())), (key, value.clone())],
            );
            let cfg = FileConfig::parse("rule.toml", &text)
                .unwrap_or_else(|e| panic!("[{section}] {tag} = {rule}, {key}: {e:#}"));
            assert_eq!(
                lookup(&cfg, &format!("{section}.{key}")).as_ref(),
                Some(&value)
            );
            assert_eq!(
                lookup(&cfg, &format!("{section}.{tag}")),
                Some(Str(rule.to_owned()))
            );
        }
    }

    /// The issue's own examples, with the other keys at their defaults.
    #[test]
    fn one_value_changes_and_the_rest_keep_their_defaults() {
        let cfg = FileConfig::parse("a.toml", "[arbitration]\nalpha = 0.2\n").unwrap();
        assert_eq!(
            cfg.arbitration,
            Arbitration::Threshold {
                alpha: 0.2,
                confidence: 0.8
            }
        );
        let cfg = FileConfig::parse("m.toml", "[merge]\nposterior_share = 0.5\n").unwrap();
        assert_eq!(
            cfg.merge,
            MergePolicy::CarryOver {
                posterior_share: 0.5
            }
        );
        let cfg = FileConfig::parse("r.toml", "[merge]\nrule = \"replace\"\n").unwrap();
        assert_eq!(cfg.merge, MergePolicy::Replace);
        let cfg = FileConfig::parse("s.toml", "[coverage.stopping]\ntarget = 0.9\n").unwrap();
        assert_eq!(
            cfg.coverage.stopping,
            goalfilter_core::transition::Stopping::GoodTuring {
                target: 0.9,
                min_samples: 10
            }
        );
    }

    #[test]
    fn a_key_of_another_rule_is_named_with_the_rules_it_belongs_to() {
        let err = FileConfig::parse("x.toml", "[arbitration]\nmax_alpha = 0.3\n").unwrap_err();
        let msg = format!("{err:#}");
        assert!(msg.contains("x.toml"), "{msg}");
        assert!(
            msg.contains("max_alpha is not a key of rule = \"threshold\""),
            "{msg}"
        );
        assert!(
            msg.contains("\"linear_ramp\" or \"cosine_sigmoid\""),
            "{msg}"
        );
        let err = FileConfig::parse("y.toml", "[merge]\nrule = \"keep\"\n").unwrap_err();
        assert!(format!("{err:#}").contains("expected one of \"replace\", \"carry_over\""));
        let err = FileConfig::parse("z.toml", "[arbitration]\nalpah = 0.3\n").unwrap_err();
        assert!(format!("{err:#}").contains("alpah"), "{err:#}");
    }

    #[test]
    fn a_partial_file_changes_only_what_it_names() {
        let cfg = FileConfig::parse(
            "p.toml",
            "[arbitration]\nrule = \"teleop\"\n[coverage.stopping]\nrule = \"fixed\"\nsamples = 30\n\
             [runtime]\nrate_hz = 1000.0\n",
        )
        .unwrap();
        let want = FileConfig {
            arbitration: Arbitration::Teleop,
            coverage: CoverageConfig {
                stopping: goalfilter_core::transition::Stopping::Fixed { samples: 30 },
                ..CoverageConfig::default()
            },
            runtime: RuntimeConfig {
                rate_hz: 1000.0,
                ..RuntimeConfig::default()
            },
            ..FileConfig::default()
        };
        assert_eq!(cfg, want);
        assert_eq!(cfg.session_config().core.arbitration, Arbitration::Teleop);
    }
}
