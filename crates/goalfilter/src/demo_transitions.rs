//! Where a demo's transition model lives (the built-in proposer or an LLM server, in real or
//! virtual time), and the second lane of it that asks ahead.

use std::time::Duration;

use anyhow::Result;
use goalfilter_llm::{
    BuiltinProposer, LlmConfig, LlmProposer, ThreadedTransitions, TransitionJobs,
    VirtualTransitions,
};

use crate::config::FileConfig;
use crate::demo_cmd::{DemoArgs, DemoProposer};

/// One lane of transition jobs.
type Lane = Box<dyn TransitionJobs>;

/// `session` with `ahead` as its lane for asking ahead, if there is one.
pub(crate) fn with_lane<W: goalfilter_session::Workcell>(
    session: goalfilter_session::Session<W>,
    ahead: Option<Lane>,
) -> goalfilter_session::Session<W> {
    match ahead {
        Some(lane) => session.with_anticipation(lane),
        None => session,
    }
}

/// Where the transition model lives, sent to the control thread that builds the jobs.
#[derive(Debug, Clone)]
pub(crate) struct TransitionSpec {
    proposer: DemoProposer,
    llm: LlmConfig,
    fast: bool,
    /// The simulated latency of a transition (virtual time).
    pub(crate) latency: Duration,
}

impl TransitionSpec {
    pub(crate) fn of(args: &DemoArgs, file: &FileConfig) -> Result<Self> {
        let mut llm = file.llm_config();
        if let Some(url) = &args.llm_url {
            llm.base_url.clone_from(url);
        }
        if let Some(model) = &args.model {
            llm.model.clone_from(model);
        }
        Ok(Self {
            proposer: args.proposer,
            llm,
            fast: args.fast,
            latency: Duration::try_from_secs_f64(file.runtime.virtual_transition_latency_s)?,
        })
    }

    /// The transition jobs, and with `ahead` a second lane of the same backend for asking
    /// ahead (`session.anticipate`). Not while recording: a recording holds one lane of
    /// answers, and its replay has none ahead either.
    pub(crate) fn lanes(self, ahead: bool) -> Result<(Lane, Option<Lane>)> {
        let second = if ahead {
            Some(self.clone().jobs()?)
        } else {
            None
        };
        Ok((self.jobs()?, second))
    }

    fn jobs(self) -> Result<Box<dyn TransitionJobs>> {
        let latency = self.latency;
        Ok(match (self.proposer, self.fast) {
            (DemoProposer::Builtin, true) => Box::new(VirtualTransitions::new(
                Box::new(BuiltinProposer::default()),
                latency,
            )),
            (DemoProposer::Builtin, false) => Box::new(ThreadedTransitions::new(Box::new(
                BuiltinProposer::default(),
            ))),
            (DemoProposer::Llm, true) => Box::new(VirtualTransitions::new(
                Box::new(LlmProposer::new(self.llm)?),
                latency,
            )),
            (DemoProposer::Llm, false) => Box::new(ThreadedTransitions::new(Box::new(
                LlmProposer::new(self.llm)?,
            ))),
        })
    }
}
