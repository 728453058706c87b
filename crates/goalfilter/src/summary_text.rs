//! The summary of a run as a person reads it (`demo`, `replay`): how it ended, the study's
//! figures with what they mean, and what failed — the first failure of each kind with its
//! reason — so a dead LLM server or a broken skill is never silent.

use goalfilter_session::{Ending, Summary};

/// Where the transitions' latency came from, for the assistance/inference ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Latency {
    /// Virtual time: each transition took this simulated latency, seconds.
    Simulated(f64),
    /// Real time: measured on the wall clock.
    Measured,
    /// A replay: the latencies the record holds.
    Recorded,
}

impl Latency {
    /// The name the JSON summary gives it.
    pub(crate) fn kind(self) -> &'static str {
        match self {
            Self::Simulated(_) => "simulated",
            Self::Measured => "measured",
            Self::Recorded => "recorded",
        }
    }
}

/// `n` things: `1 thing`, `2 things`.
pub(crate) fn plural(n: impl Into<u64>, thing: &str) -> String {
    let n = n.into();
    if n == 1 {
        format!("1 {thing}")
    } else {
        format!("{n} {thing}s")
    }
}

fn count(n: usize, thing: &str) -> String {
    plural(u64::try_from(n).unwrap_or(u64::MAX), thing)
}

fn ending(s: &Summary) -> &'static str {
    match s.ended {
        Ending::TasksDone => "success",
        Ending::DeviceFinished => {
            "ended by the person (the device cannot tell whether the tasks were done)"
        }
        Ending::TimeLimit => "not finished (the time limit passed)",
        Ending::Interrupted => "interrupted (Ctrl-C or SIGTERM)",
    }
}

/// The lines of the summary.
pub(crate) fn lines(s: &Summary, latency: Latency) -> Vec<String> {
    let pct = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{:.0} %", v * 100.0));
    let mut out = vec![format!(
        "{} — {} completed in {:.1} s; the human was in control {:.1} s",
        ending(s),
        count(s.goals_completed, "goal"),
        s.total_time_s,
        s.control_time_s,
    )];
    let took = match (latency, s.transition_latency_mean_s) {
        (Latency::Simulated(l), _) => format!("a simulated {l:.2} s each (virtual time)"),
        (Latency::Measured, Some(m)) => format!("{:.1} ms each on average, measured", m * 1e3),
        (Latency::Recorded, Some(m)) => format!("{:.1} ms each on average, as recorded", m * 1e3),
        (Latency::Measured | Latency::Recorded, None) => "none answered".to_owned(),
    };
    out.push(format!(
        "assistance blended in for {:.1} s; a transition in flight for {:.1} s (transitions took \
         {took}); assistance/inference {} — the ratio follows the latency, so compare it only \
         between runs with like latencies",
        s.assisted_time_s,
        s.inferring_time_s,
        s.assist_inference_ratio
            .map_or("-".to_owned(), |r| format!("{r:.2}")),
    ));
    let ahead = if s.transitions_ahead > 0 {
        format!(
            "; {} more asked ahead, {} of them used",
            s.transitions_ahead, s.transitions_ahead_used
        )
    } else {
        String::new()
    };
    out.push(format!(
        "goal prediction {} of the assisted-or-inferring time; {} ({} failed{ahead}), {} \
         rejected, {} corrected, {} learnt, {} failed",
        pct(s.goal_accuracy),
        plural(s.transitions, "transition"),
        s.transitions_failed,
        plural(s.goals_rejected, "goal"),
        plural(s.plans_corrected, "plan"),
        plural(s.skills_learnt, "skill version"),
        plural(s.skill_failures, "skill run"),
    ));
    let i = &s.inference;
    if let Some(recognised) = i.goal_recognition {
        out.push(format!(
            "inference: {} of the goals pursued recognised (the true goal the MAP goal above the \
             threshold{}); assistance toward a wrong goal {:.1} s; {:.1} s of control while \
             the arm knew the goal; {} MAP changes per goal; calibration error {}, right above \
             the threshold {}",
            pct(Some(recognised)),
            i.recognition_time_s
                .map_or(String::new(), |t| format!(", after {t:.1} s on average")),
            i.confident_wrong_time_s,
            i.known_control_time_s,
            i.map_changes_per_goal
                .map_or("-".to_owned(), |m| format!("{m:.1}")),
            i.calibration_error
                .map_or("-".to_owned(), |e| format!("{e:.2}")),
            pct(i.threshold_precision),
        ));
    }
    if let Some(why) = &s.first_transition_failure {
        out.push(format!("first failed transition: {why}"));
    }
    if let Some(why) = &s.first_skill_failure {
        out.push(format!("first failed skill run: {why}"));
    }
    if let Some(why) = &s.first_command_failure {
        out.push(format!(
            "{} commands not delivered to the robot; the first: {why}",
            s.command_failures
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary() -> Summary {
        Summary {
            success: false,
            ended: Ending::TimeLimit,
            total_time_s: 10.0,
            control_time_s: 8.0,
            control_by_phase: None,
            goal_accuracy: None,
            assist_inference_ratio: None,
            assisted_time_s: 0.0,
            inferring_time_s: 10.0,
            transition_latency_mean_s: Some(2.5),
            inference: goalfilter_session::inference::InferenceMeasures::default(),
            goals_completed: 0,
            goals_recognised: 0,
            goals_rejected: 0,
            plans_corrected: 0,
            transitions: 4,
            transitions_ahead: 0,
            transitions_ahead_used: 0,
            transitions_failed: 4,
            first_transition_failure: Some(
                "llm: http://127.0.0.1:9/v1: connection refused".to_owned(),
            ),
            command_failures: 0,
            first_command_failure: None,
            scene_changes: 0,
            skills_learnt: 0,
            skill_failures: 2,
            first_skill_failure: Some("wipe(wiper) v1 for wipe(sponge): failed".to_owned()),
            tick_p50_us: 0.0,
            tick_p99_us: 0.0,
            tick_max_us: 0.0,
            watch_p99_us: 0.0,
            watch_max_us: 0.0,
            deadline_misses: 0,
            device_poll_max_us: 0.0,
            steps: 1000,
        }
    }

    /// Issue 15: failures are counted and the first of each kind is shown with its reason.
    #[test]
    fn failures_and_the_latency_behind_the_ratio_are_shown() {
        let text = lines(&summary(), Latency::Measured).join("\n");
        for part in [
            "not finished (the time limit passed)",
            "4 transitions (4 failed)",
            "2 skill runs failed",
            "0 goals completed",
            "first failed transition: llm: http://127.0.0.1:9/v1: connection refused",
            "first failed skill run: wipe(wiper) v1",
            "2500.0 ms each on average, measured",
        ] {
            assert!(text.contains(part), "{part:?} not in:\n{text}");
        }
        let text = lines(&summary(), Latency::Simulated(2.0)).join("\n");
        assert!(
            text.contains("a simulated 2.00 s each (virtual time)"),
            "{text}"
        );
        let clean = Summary {
            first_transition_failure: None,
            first_skill_failure: None,
            ..summary()
        };
        assert!(
            !lines(&clean, Latency::Measured)
                .join("\n")
                .contains("first failed")
        );
        // Transitions asked ahead are counted beside the others (with an LLM, each costs calls).
        let ahead = Summary {
            transitions_ahead: 3,
            transitions_ahead_used: 2,
            ..summary()
        };
        let text = lines(&ahead, Latency::Measured).join("\n");
        assert!(
            text.contains("4 transitions (4 failed; 3 more asked ahead, 2 of them used)"),
            "{text}"
        );
    }
}
