//! The numpy baseline (`bench/numpy_reference.py`) run beside the tick, and the check that it
//! computed the same belief: the Rust workload is run for as many ticks and the final weights
//! compared.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use anyhow::{Context, Result};
use goalfilter_core::Config;
use goalfilter_core::workload::Workload;
use serde::{Deserialize, Serialize};

use super::TickArgs;

/// The script's path in the source tree, for a binary run from elsewhere.
const SOURCE_SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../bench/numpy_reference.py"
);

/// What the baseline did, or why it did not run (no Python, no numpy, no script: a benchmark
/// that cannot compare says so and still reports the tick).
#[derive(Debug, Serialize, Default)]
pub(super) struct NumpyReport {
    pub(super) python: String,
    pub(super) script: Option<String>,
    /// Why there are no runs, when there are none.
    pub(super) skipped: Option<String>,
    pub(super) runs: Vec<NumpyRun>,
}

impl NumpyReport {
    /// The baseline's p50 at `n` particles, if it ran.
    pub(super) fn p50_ns(&self, n: usize) -> Option<f64> {
        self.runs
            .iter()
            .find(|r| r.particles == n)
            .map(|r| r.p50_ns as f64)
    }
}

#[derive(Debug, Serialize)]
pub(super) struct NumpyRun {
    particles: usize,
    ticks: usize,
    numpy: String,
    p50_ns: u64,
    p99_ns: u64,
    /// The largest difference between numpy's final weights and the Rust tick's on the same
    /// workload after as many ticks: rounding, when both did the same work.
    weights_max_abs_diff: f64,
}

/// What the script prints.
#[derive(Debug, Deserialize)]
struct ScriptOutput {
    numpy: String,
    p50_ns: u64,
    p99_ns: u64,
    weights: Vec<f64>,
}

/// Runs the baseline at every size of `args`, straight-line only, as `args` asks.
pub(super) fn run(args: &TickArgs, dt: Duration) -> Result<NumpyReport> {
    let mut report = NumpyReport {
        python: args.python.clone(),
        ..NumpyReport::default()
    };
    if args.numpy_ticks == 0 {
        report.skipped = Some("--numpy-ticks 0".to_owned());
        return Ok(report);
    }
    if dt != Duration::from_millis(1) {
        report.skipped = Some("the numpy baseline runs at 1000 Hz only".to_owned());
        return Ok(report);
    }
    let Some(script) = script(args) else {
        report.skipped = Some(format!(
            "no bench/numpy_reference.py here or at {SOURCE_SCRIPT}"
        ));
        return Ok(report);
    };
    report.script = Some(script.display().to_string());
    for &n in &args.particles {
        match run_script(&args.python, &script, n, args.numpy_ticks, args.warmup) {
            Ok(out) => {
                let weights = rust_weights(n, args.warmup + args.numpy_ticks)?;
                let diff = if weights.len() == out.weights.len() {
                    (weights.iter().zip(&out.weights))
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max)
                } else {
                    f64::INFINITY
                };
                report.runs.push(NumpyRun {
                    particles: n,
                    ticks: args.numpy_ticks,
                    numpy: out.numpy,
                    p50_ns: out.p50_ns,
                    p99_ns: out.p99_ns,
                    weights_max_abs_diff: diff,
                });
            }
            Err(why) => {
                report.skipped = Some(why);
                break;
            }
        }
    }
    Ok(report)
}

/// The script: `--numpy-script`, else `bench/numpy_reference.py` here, else in the source tree.
fn script(args: &TickArgs) -> Option<PathBuf> {
    if let Some(path) = &args.numpy_script {
        return Some(path.clone());
    }
    [
        Path::new("bench/numpy_reference.py"),
        Path::new(SOURCE_SCRIPT),
    ]
    .into_iter()
    .find(|p| p.is_file())
    .map(Path::to_path_buf)
}

/// Runs the script once; the error says why in one line (for `skipped`).
fn run_script(
    python: &str,
    script: &Path,
    n: usize,
    ticks: usize,
    warmup: usize,
) -> std::result::Result<ScriptOutput, String> {
    let out = Command::new(python)
        .arg(script)
        .args([n.to_string(), ticks.to_string(), warmup.to_string()])
        .output()
        .map_err(|e| format!("could not run {python}: {e}"))?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let last = stderr.lines().last().unwrap_or("no message");
        return Err(format!(
            "{python} {} exited with {}: {last}",
            script.display(),
            out.status
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| {
        format!(
            "{} printed no report the bench reads (p50_ns, p99_ns, numpy, weights): {e}",
            script.display()
        )
    })
}

/// The Rust tick's weights after `steps` steps of the straight-line workload with `n` goals.
fn rust_weights(n: usize, steps: usize) -> Result<Vec<f64>> {
    let mut w = Workload::ring(n, Duration::from_millis(1), Config::default())
        .context("building the synthetic workload")?
        .without_plans();
    for _ in 0..steps {
        w.step();
    }
    Ok(w.controller.belief().weights().to_vec())
}

pub(super) fn print_table(r: &NumpyReport) {
    if let Some(why) = &r.skipped {
        println!("  numpy baseline: not run ({why})");
    }
    for run in &r.runs {
        println!(
            "  numpy {} at N = {:>3}: p50 {} ns, p99 {} ns; its final weights differ from the tick's by {:.1e} at most",
            run.numpy, run.particles, run.p50_ns, run.p99_ns, run.weights_max_abs_diff
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_python_that_is_not_there_is_reported_not_fatal() {
        let args = TickArgs {
            particles: vec![4],
            ticks: 10,
            warmup: 10,
            rate_hz: 1000.0,
            no_plans: true,
            numpy_ticks: 10,
            python: "/nonexistent/python3".to_owned(),
            numpy_script: Some(PathBuf::from(SOURCE_SCRIPT)),
            json: true,
        };
        let report = run(&args, Duration::from_millis(1)).unwrap();
        assert!(report.runs.is_empty());
        let why = report.skipped.unwrap();
        assert!(why.contains("/nonexistent/python3"), "{why}");
    }
}
