//! `goalfilter propose`: one transition of the transition model on a scene, with its workings.

use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use goalfilter_core::{
    Belief, CoverageConfig, Goal, GoalProposer, History, HistoryEvent, ProposalContext,
    TransitionOutcome, run_transition,
};
use goalfilter_llm::prompt::looks_like_injection;
use goalfilter_llm::{
    BuiltinProposer, ChatClient, LlmConfig, LlmFilter, LlmProposer, SceneCanonicaliser,
};
use goalfilter_sim::{ScriptedOperator, SimConfig, World, describe, facts};
use serde_json::json;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum ProposerKind {
    /// The offline commonsense table, sampled with the seed.
    Builtin,
    /// An OpenAI-compatible chat-completions server (--llm-url, --model).
    Llm,
}

#[derive(Debug, Args)]
pub(crate) struct ProposeArgs {
    /// A scene file, or the name of a built-in scene.
    #[arg(long)]
    scene: String,
    /// What happened so far, oldest first: GOAL=done or GOAL=rejected, comma-separated, e.g.
    /// "open(oven)=done,pick(sponge)=rejected". Done goals are carried out in the simulator first,
    /// so the state matches.
    #[arg(long, default_value = "")]
    history: String,
    /// Which transition model.
    #[arg(long, value_enum, default_value_t = ProposerKind::Builtin)]
    proposer: ProposerKind,
    /// Base URL of the OpenAI-compatible server, up to and including /v1.
    #[arg(long, default_value = "http://127.0.0.1:8080/v1")]
    llm_url: String,
    /// Model name the server knows.
    #[arg(long, default_value = "default")]
    model: String,
    /// Environment variable holding the server's API key, if it needs one.
    #[arg(long, default_value = "OPENAI_API_KEY")]
    api_key_env: String,
    /// Time budget of the whole transition, seconds (LLM only).
    #[arg(long, default_value_t = 30.0)]
    deadline_s: f64,
    /// Completions per request (n); llama.cpp's server allows at most its --parallel slots.
    #[arg(long, default_value_t = 4)]
    per_request: usize,
    /// Ask the LLM at --llm-url what verbs the tables do not know mean (the paper's "same
    /// goal?" filtering); each new wording costs one call.
    #[arg(long)]
    llm_filter: bool,
    /// Proposals per batch (K).
    #[arg(long, default_value_t = 20)]
    samples: usize,
    /// Seed of the transition's randomness.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Tell the model that no goal explained the human's input lately.
    #[arg(long)]
    none_aligned: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// One `--history` entry.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    goal: Goal,
    done: bool,
}

/// Splits on commas outside parentheses and reads each `GOAL=done|rejected`.
pub(crate) fn parse_history(text: &str) -> Result<Vec<Entry>> {
    let mut entries = Vec::new();
    let (mut depth, mut start) = (0i32, 0usize);
    let mut pieces = Vec::new();
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' if depth == 0 => {
                pieces.push(&text[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    pieces.push(&text[start..]);
    for piece in pieces.into_iter().map(str::trim).filter(|p| !p.is_empty()) {
        let Some((goal, fate)) = piece.rsplit_once('=') else {
            bail!("--history entry {piece:?}: expected GOAL=done or GOAL=rejected");
        };
        let goal: Goal = goal
            .parse()
            .with_context(|| format!("--history entry {piece:?}"))?;
        let done = match fate.trim() {
            "done" | "completed" => true,
            "rejected" => false,
            other => bail!("--history entry {piece:?}: {other:?} is neither done nor rejected"),
        };
        entries.push(Entry { goal, done });
    }
    Ok(entries)
}

/// The scene after the history's completed goals, carried out by the scripted operator, with
/// the history itself.
///
/// # Errors
/// Naming the entry, its goal and why, when a completed goal cannot be carried out.
pub(crate) fn replay_history(
    scene: goalfilter_sim::Scene,
    entries: &[Entry],
) -> Result<(ScriptedOperator, History)> {
    let mut operator = ScriptedOperator::new(World::new(scene, SimConfig::default()));
    let mut history = History::default();
    for (k, entry) in entries.iter().enumerate() {
        let t = Duration::from_secs(u64::try_from(k).unwrap_or(u64::MAX));
        if entry.done {
            operator.carry_out(&entry.goal).with_context(|| {
                format!(
                    "--history entry {} ({}=done): carrying it out in the simulator",
                    k + 1,
                    entry.goal
                )
            })?;
            history.push(HistoryEvent::Completed {
                goal: entry.goal.clone(),
                t,
            });
        } else {
            history.push(HistoryEvent::Rejected {
                goal: entry.goal.clone(),
                t,
            });
        }
    }
    Ok((operator, history))
}

pub(crate) fn run(args: &ProposeArgs) -> Result<()> {
    let entries = parse_history(&args.history)?;
    let scene = crate::scene_cmd::load_scene(&args.scene)?;
    let (operator, history) = replay_history(scene, &entries)?;
    let world = &operator.world;
    let facts = facts(world);
    let description = describe(world);
    let current = Belief::default();
    let context = ProposalContext {
        description: &description,
        facts: &facts,
        history: &history,
        current: &current,
        none_aligned: args.none_aligned,
        now: Duration::from_secs(u64::try_from(entries.len()).unwrap_or(u64::MAX)),
        seed: args.seed,
    };
    anyhow::ensure!(args.samples >= 1, "--samples must be at least 1");
    let cfg = CoverageConfig {
        samples_per_batch: args.samples,
        max_samples: (5 * args.samples).max(CoverageConfig::default().max_samples),
        ..CoverageConfig::default()
    };
    let mut proposer: Box<dyn GoalProposer> = match args.proposer {
        ProposerKind::Builtin => Box::new(BuiltinProposer::default()),
        ProposerKind::Llm => Box::new(LlmProposer::new(llm_config(args))?),
    };
    let canonicaliser = SceneCanonicaliser::new(&facts);
    let filter_client = if args.llm_filter {
        Some(ChatClient::new(llm_config(args))?)
    } else {
        None
    };
    let filter = filter_client.as_ref().map(|client| {
        LlmFilter::new(
            &canonicaliser,
            client,
            Instant::now() + client.config.deadline,
        )
    });
    let outcome = match &filter {
        Some(filter) => run_transition(proposer.as_mut(), &context, &cfg, filter),
        None => run_transition(proposer.as_mut(), &context, &cfg, &canonicaliser),
    };
    let filter_calls = filter_client.as_ref().map_or(0, ChatClient::calls);
    let mut report = report(
        &outcome,
        proposer.as_ref(),
        filter_calls,
        &world.scene().name,
        args.seed,
        &description,
    );
    // Labels that read like instructions travelled as quoted data; say which, for the record.
    let suspicious: Vec<&str> = facts
        .objects
        .iter()
        .filter(|o| looks_like_injection(&o.label))
        .map(|o| o.id.as_str())
        .collect();
    report["suspicious_labels"] = json!(suspicious);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_report(&report);
    }
    if let Some(e) = &outcome.error {
        bail!("the transition stopped early: {e}");
    }
    Ok(())
}

fn llm_config(args: &ProposeArgs) -> LlmConfig {
    LlmConfig {
        base_url: args.llm_url.clone(),
        model: args.model.clone(),
        api_key: std::env::var(&args.api_key_env)
            .ok()
            .filter(|k| !k.is_empty()),
        samples_per_request: args.per_request,
        deadline: Duration::try_from_secs_f64(args.deadline_s.max(0.0))
            .unwrap_or(Duration::from_secs(30)),
        ..LlmConfig::default()
    }
}

fn fate(outcome: &TransitionOutcome, i: usize) -> (&'static str, Option<String>) {
    let f = &outcome.proposals[i];
    if !f.processed {
        return ("not processed (coverage was reached)", None);
    }
    if let Some(reason) = &f.refused {
        return ("rejected", Some(reason.clone()));
    }
    let kept = f
        .goal
        .as_ref()
        .is_some_and(|g| outcome.set.prior.position(g).is_some());
    if kept {
        ("binned", None)
    } else {
        ("dropped as singleton", None)
    }
}

fn report(
    outcome: &TransitionOutcome,
    proposer: &dyn GoalProposer,
    filter_calls: usize,
    scene: &str,
    seed: u64,
    description: &str,
) -> serde_json::Value {
    let set = &outcome.set;
    let goals: Vec<serde_json::Value> = set
        .prior
        .iter()
        .map(|(goal, weight)| {
            let count = set
                .bins
                .iter()
                .find(|b| &b.goal == goal)
                .map_or(0, |b| b.count);
            json!({ "goal": goal.to_string(), "weight": weight, "count": count })
        })
        .collect();
    let proposals: Vec<serde_json::Value> = (0..outcome.proposals.len())
        .map(|i| {
            let (fate, reason) = fate(outcome, i);
            let p = &outcome.proposals[i];
            json!({
                "raw": p.raw,
                "goal": p.goal.as_ref().map(ToString::to_string),
                "fate": fate,
                "reason": reason,
            })
        })
        .collect();
    json!({
        "scene": scene,
        "proposer": proposer.name(),
        "seed": seed,
        "goals": goals,
        "coverage": set.coverage,
        "samples": set.counted,
        "stop": format!("{:?}", set.stop).to_lowercase(),
        "requests": outcome.batches,
        "llm_calls": proposer.calls() + filter_calls,
        "error": outcome.error.as_ref().map(ToString::to_string),
        "proposals": proposals,
        "description": description,
    })
}

fn print_report(r: &serde_json::Value) {
    println!("{}", r["description"].as_str().unwrap_or_default());
    println!(
        "goal set from {} (seed {}): {} samples in {} requests, coverage {:.3} ({}), {} LLM calls",
        r["proposer"].as_str().unwrap_or_default(),
        r["seed"],
        r["samples"],
        r["requests"],
        r["coverage"].as_f64().unwrap_or(0.0),
        r["stop"].as_str().unwrap_or_default(),
        r["llm_calls"],
    );
    for g in r["goals"].as_array().into_iter().flatten() {
        println!(
            "  {:<32} {:>6.3}  ({}×)",
            g["goal"].as_str().unwrap_or_default(),
            g["weight"].as_f64().unwrap_or(0.0),
            g["count"]
        );
    }
    println!("proposals:");
    for p in r["proposals"].as_array().into_iter().flatten() {
        let reason = p["reason"]
            .as_str()
            .map(|r| format!(": {r}"))
            .unwrap_or_default();
        println!(
            "  {:<36} {}{reason}",
            p["raw"].as_str().unwrap_or_default(),
            p["fate"].as_str().unwrap_or_default()
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_entries_split_outside_parentheses() {
        let entries =
            parse_history("open(oven)=done, place(bread, oven)=done,pick(sponge)=rejected")
                .unwrap();
        assert_eq!(entries.len(), 3);
        assert_eq!(entries[1].goal.to_string(), "place(bread, oven)");
        assert!(!entries[2].done);
        assert!(parse_history("").unwrap().is_empty());
    }

    /// Issue 15: a history goal that cannot be carried out is an error naming it and why.
    #[test]
    fn an_impossible_history_is_refused_with_the_goal_and_why() {
        let kitchen = || goalfilter_sim::builtin_scene("kitchen").unwrap();
        for (text, want) in [
            (
                "pick(bread)=done,place(bread, oven)=done",
                "entry 2 (place(bread, oven)=done)",
            ),
            ("pick(mug)=done,pick(bread)=done", "already holds mug"),
        ] {
            let entries = parse_history(text).unwrap();
            let e = format!("{:#}", replay_history(kitchen(), &entries).unwrap_err());
            assert!(e.contains(want), "{text}: {e}");
        }
        let fine = parse_history("open(oven)=done,pick(bread)=done,place(bread, oven)=done");
        assert!(replay_history(kitchen(), &fine.unwrap()).is_ok());
    }

    #[test]
    fn a_bad_history_entry_is_named() {
        for (text, want) in [
            (
                "open(oven)=done,pick(sponge)",
                "\"pick(sponge)\": expected GOAL=done",
            ),
            (
                "open(oven)=maybe",
                "\"open(oven)=maybe\": \"maybe\" is neither",
            ),
            ("open oven=done", "\"open oven=done\""),
        ] {
            let e = format!("{:#}", parse_history(text).unwrap_err());
            assert!(e.contains(want), "{text}: {e}");
        }
    }
}
