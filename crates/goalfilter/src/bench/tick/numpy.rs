//! The numpy baseline (`bench/numpy_reference.py`) run beside the tick — as a process that
//! times blocks of ticks on request, so that its blocks take turns with the tick's — and the
//! check that it computed the same belief: the Rust workload is run for as many ticks and the
//! final weights compared.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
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

    /// The baseline's p50 of each block at `n` particles, if it ran.
    pub(super) fn block_p50_ns(&self, n: usize) -> Option<&[u64]> {
        self.runs
            .iter()
            .find(|r| r.particles == n)
            .map(|r| r.block_p50_ns.as_slice())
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
    /// Each block's p50, in the order the blocks ran.
    block_p50_ns: Vec<u64>,
}

/// What the script prints for `run K`, and for `weights`.
#[derive(Debug, Deserialize)]
struct Block {
    samples_ns: Vec<u64>,
}

#[derive(Debug, Deserialize)]
struct Belief {
    numpy: String,
    ticks: usize,
    weights: Vec<f64>,
}

/// The script serving blocks of ticks (`serve N WARMUP`), and its samples so far.
pub(super) struct Session {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    samples_ns: Vec<u64>,
    block_p50_ns: Vec<u64>,
}

impl Drop for Session {
    fn drop(&mut self) {
        // The script waits for its next request: stop it.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Session {
    /// Sends one request line and reads the one-line JSON answer.
    fn request<T: serde::de::DeserializeOwned>(
        &mut self,
        line: &str,
    ) -> std::result::Result<T, String> {
        writeln!(self.stdin, "{line}")
            .and_then(|()| self.stdin.flush())
            .map_err(|e| format!("the numpy baseline stopped reading: {e}"))?;
        let mut answer = String::new();
        let read = self
            .stdout
            .read_line(&mut answer)
            .map_err(|e| format!("the numpy baseline's answer could not be read: {e}"))?;
        if read == 0 {
            return Err(
                "the numpy baseline ended without answering (is numpy installed?)".to_owned(),
            );
        }
        serde_json::from_str(&answer)
            .map_err(|e| format!("the numpy baseline answered `{line}` with no report: {e}"))
    }
}

impl NumpyReport {
    /// A report with no runs yet, or skipped with the reason when the baseline cannot run.
    pub(super) fn new(args: &TickArgs, dt: Duration) -> Self {
        let mut report = Self {
            python: args.python.clone(),
            ..Self::default()
        };
        if args.numpy_ticks == 0 {
            report.skipped = Some("--numpy-ticks 0".to_owned());
        } else if dt != Duration::from_millis(1) {
            report.skipped = Some("the numpy baseline runs at 1000 Hz only".to_owned());
        } else if let Some(script) = script(args) {
            report.script = Some(script.display().to_string());
        } else {
            report.skipped = Some(format!(
                "no bench/numpy_reference.py here or at {SOURCE_SCRIPT}"
            ));
        }
        report
    }

    /// Starts the baseline with `n` goals, warmed up as the tick is; `None` when it is skipped
    /// or cannot start (the reason is kept).
    pub(super) fn start(&mut self, args: &TickArgs, n: usize) -> Option<Session> {
        if self.skipped.is_some() {
            return None;
        }
        let script = self.script.clone()?;
        let spawned = Command::new(&args.python)
            .arg(&script)
            .args(["serve".to_owned(), n.to_string(), args.warmup.to_string()])
            // numpy's BLAS stays on one core, as the tick does.
            .env("OPENBLAS_NUM_THREADS", "1")
            .env("OMP_NUM_THREADS", "1")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn();
        match spawned {
            Ok(mut child) => {
                let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
                    self.skipped =
                        Some("the numpy baseline's pipes could not be opened".to_owned());
                    return None;
                };
                Some(Session {
                    child,
                    stdin,
                    stdout: BufReader::new(stdout),
                    samples_ns: Vec::with_capacity(args.numpy_ticks),
                    block_p50_ns: Vec::with_capacity(args.rounds),
                })
            }
            Err(e) => {
                self.skipped = Some(format!("could not run {}: {e}", args.python));
                None
            }
        }
    }

    /// Times `ticks` more ticks of the baseline; a failure is kept as the reason it was skipped.
    pub(super) fn block(&mut self, session: &mut Session, ticks: usize) {
        if self.skipped.is_some() || ticks == 0 {
            return;
        }
        let settle_s = super::SETTLE.as_secs_f64();
        match session.request::<Block>(&format!("run {ticks} {settle_s}")) {
            Ok(block) => {
                let start = session.samples_ns.len();
                session.samples_ns.extend(block.samples_ns);
                let p50 = super::block_p50(&session.samples_ns, start);
                session.block_p50_ns.push(p50);
            }
            Err(why) => self.skipped = Some(why),
        }
    }

    /// The baseline's run at `n` goals, with the check that its belief is the tick's.
    pub(super) fn finish(&mut self, mut session: Session, n: usize) -> Result<()> {
        if self.skipped.is_some() {
            return Ok(());
        }
        let weights = match session.request::<Belief>("weights") {
            Ok(w) => w,
            Err(why) => {
                self.skipped = Some(why);
                return Ok(());
            }
        };
        let ours = rust_weights(n, weights.ticks)?;
        let diff = if ours.len() == weights.weights.len() {
            (ours.iter().zip(&weights.weights))
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        } else {
            f64::INFINITY
        };
        let samples = &mut session.samples_ns;
        samples.sort_unstable();
        let pct = |per_mille| super::percentile(samples, per_mille);
        self.runs.push(NumpyRun {
            particles: n,
            ticks: samples.len(),
            numpy: weights.numpy,
            p50_ns: pct(500),
            p99_ns: pct(990),
            weights_max_abs_diff: diff,
            block_p50_ns: std::mem::take(&mut session.block_p50_ns),
        });
        Ok(())
    }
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

    fn args_with(script: PathBuf) -> TickArgs {
        TickArgs {
            particles: vec![4],
            ticks: 10,
            rounds: 2,
            warmup: 3,
            rate_hz: 1000.0,
            no_plans: true,
            numpy_ticks: 6,
            python: "python3".to_owned(),
            numpy_script: Some(script),
            json: true,
        }
    }

    /// A stand-in for the baseline that speaks its protocol (no numpy needed): each `run K S`
    /// answers K samples of 100, 200, 300, … ns, `weights` the uniform belief; or, with
    /// `garbage`, a line that is no report.
    fn fake_script(name: &str, garbage: bool) -> PathBuf {
        let path = std::env::temp_dir().join(format!("{name}-{}.py", std::process::id()));
        let answer = if garbage {
            "print('not json', flush=True)"
        } else {
            "print(json.dumps({'samples_ns': [100 * (i + 1) for i in range(int(w[1]))]}) \
             if w[0] == 'run' else json.dumps({'numpy': 'fake', 'ticks': 9, \
             'weights': [1 / n] * n}), flush=True)"
        };
        let script = format!(
            "import json, sys\nn = int(sys.argv[2])\nfor line in sys.stdin:\n    w = line.split()\n    {answer}\n"
        );
        std::fs::write(&path, script).unwrap();
        path
    }

    #[test]
    fn blocks_are_served_and_read_and_a_bad_answer_is_named() {
        let script = fake_script("goalfilter-fake-numpy", false);
        let args = args_with(script.clone());
        let mut report = NumpyReport::new(&args, Duration::from_millis(1));
        let mut session = report.start(&args, 4).expect("the stand-in starts");
        report.block(&mut session, 3);
        report.block(&mut session, 3);
        report.finish(session, 4).unwrap();
        let _ = std::fs::remove_file(&script);
        assert_eq!(report.skipped, None);
        let run = &report.runs[0];
        // Samples 100, 200, 300 twice: the median of the six is 200.
        assert_eq!(
            (run.ticks, run.p50_ns, run.numpy.as_str()),
            (6, 200, "fake")
        );
        // The Rust tick's belief after 9 ticks is not uniform: the check sees the difference.
        assert!(run.weights_max_abs_diff > 1e-6, "{run:?}");

        let script = fake_script("goalfilter-garbage-numpy", true);
        let args = args_with(script.clone());
        let mut report = NumpyReport::new(&args, Duration::from_millis(1));
        let mut session = report.start(&args, 4).expect("the stand-in starts");
        report.block(&mut session, 3);
        drop(session);
        let _ = std::fs::remove_file(&script);
        let why = report.skipped.unwrap_or_default();
        assert!(why.contains("run 3") && why.contains("no report"), "{why}");
        assert!(report.runs.is_empty());
    }

    #[test]
    fn a_python_that_is_not_there_is_reported_not_fatal() {
        let args = TickArgs {
            particles: vec![4],
            ticks: 10,
            rounds: 1,
            warmup: 10,
            rate_hz: 1000.0,
            no_plans: true,
            numpy_ticks: 10,
            python: "/nonexistent/python3".to_owned(),
            numpy_script: Some(PathBuf::from(SOURCE_SCRIPT)),
            json: true,
        };
        let mut report = NumpyReport::new(&args, Duration::from_millis(1));
        assert!(report.start(&args, 4).is_none());
        assert!(report.runs.is_empty());
        let why = report.skipped.unwrap();
        assert!(why.contains("/nonexistent/python3"), "{why}");
    }
}
