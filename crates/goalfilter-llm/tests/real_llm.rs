//! Against a real local LLM (llama.cpp's server with SmolLM2-135M, started by
//! `scripts/llm-smoke.sh`): with JSON-schema constrained output even this tiny model yields
//! parseable proposals over the scene's real object ids. Ignored by `cargo test`: the script
//! runs it with `--ignored` and `GOALFILTER_LLM_URL` naming the server (without it, it fails).

use std::time::Duration;

use goalfilter_core::facts::{Affordances, JointKind, ObjectFacts, ObjectKind, SceneFacts};
use goalfilter_core::{Belief, CoverageConfig, History, ObjectId, ProposalContext, run_transition};
use goalfilter_llm::{LlmConfig, LlmProposer, SceneCanonicaliser};

fn object(
    id: &str,
    label: &str,
    kind: ObjectKind,
    affordances: Affordances,
    joint: Option<(JointKind, f64)>,
) -> ObjectFacts {
    ObjectFacts {
        id: ObjectId::new(id),
        label: label.to_owned(),
        aliases: vec![],
        kind,
        affordances,
        joint,
        relation: None,
    }
}

#[test]
#[ignore = "needs a local LLM server: scripts/llm-smoke.sh runs it"]
fn a_tiny_local_model_proposes_goals_over_real_ids() {
    let url = std::env::var("GOALFILTER_LLM_URL")
        .expect("GOALFILTER_LLM_URL names the server (scripts/llm-smoke.sh sets it)");
    let grasp = Affordances {
        graspable: true,
        ..Affordances::default()
    };
    let facts = SceneFacts {
        objects: vec![
            object(
                "oven",
                "oven",
                ObjectKind::Articulated,
                Affordances {
                    container: true,
                    ..Affordances::default()
                },
                Some((JointKind::Revolute, 0.0)),
            ),
            object("bread", "slice of bread", ObjectKind::Rigid, grasp, None),
            object(
                "sponge",
                "sponge",
                ObjectKind::Rigid,
                Affordances {
                    wiper: true,
                    ..grasp
                },
                None,
            ),
            object(
                "plate",
                "plate",
                ObjectKind::Rigid,
                Affordances {
                    surface: true,
                    ..grasp
                },
                None,
            ),
        ],
        held: None,
    };
    let description = "There is an \"oven\" (id oven). Its door is closed.\nThere is a \"slice of bread\" (id bread).\nThere is a \"sponge\" (id sponge).\nThere is a \"plate\" (id plate).";
    let (history, current) = (History::default(), Belief::default());
    let context = ProposalContext {
        description,
        facts: &facts,
        history: &history,
        current: &current,
        none_aligned: false,
        now: Duration::ZERO,
        seed: 11,
    };
    let config = LlmConfig {
        base_url: url,
        samples_per_request: 4,
        max_concurrent_requests: 2,
        deadline: Duration::from_mins(2),
        request_timeout: Duration::from_mins(1),
        ..LlmConfig::default()
    };
    let mut proposer = LlmProposer::new(config).unwrap();
    let outcome = run_transition(
        &mut proposer,
        &context,
        &CoverageConfig::default(),
        &SceneCanonicaliser::new(&facts),
    );
    assert!(outcome.error.is_none(), "{:?}", outcome.error);
    let parsed = outcome
        .proposals
        .iter()
        .filter(|p| p.goal.is_some())
        .count();
    let ids: Vec<&str> = facts.objects.iter().map(|o| o.id.as_str()).collect();
    for fate in outcome.proposals.iter().filter(|p| p.processed) {
        eprintln!("{:<32} {:?}", fate.raw, fate.refused);
    }
    assert!(
        parsed * 2 >= outcome.proposals.iter().filter(|p| p.processed).count(),
        "most answers parse"
    );
    for goal in outcome.proposals.iter().filter_map(|p| p.goal.as_ref()) {
        assert!(
            ids.contains(&goal.object.as_str()),
            "{goal} names a real object"
        );
    }
    eprintln!(
        "calls: {}, goal set: {:?}",
        proposer.calls(),
        outcome.set.prior.goals()
    );
}
