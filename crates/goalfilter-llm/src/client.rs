//! The LLM proposer: any OpenAI-compatible chat-completions server (vLLM, llama.cpp's server,
//! `Ollama`, `OpenAI`).
//!
//! Each batch of K samples goes out as ⌈K / n⌉ requests of `n` completions each, at most
//! `max_concurrent_requests` at a time. Every request has its own timeout; the whole transition
//! has a deadline, counted from its first batch. Failures that may pass (connection errors,
//! timeouts, 5xx, 429) are retried with exponential backoff, honouring `Retry-After` up to a cap
//! and never past the deadline; other 4xx are final. The JSON-schema `response_format` is tried
//! first and, if the server refuses it (400/422 naming it), dropped for the rest of the
//! proposer's life, answers then being read by the tolerant parser.

use std::time::Instant;

use goalfilter_core::{Error, GoalProposer, ProposalContext, Result};
use serde_json::Value;

use crate::chat::{ChatClient, LlmConfig, backend, snippet};
use crate::parse::goal_text;
use crate::prompt::{SYSTEM, answer_schema, user_message};

/// The LLM backend of [`GoalProposer`].
#[derive(Debug)]
pub struct LlmProposer {
    client: ChatClient,
    transition_started: Option<Instant>,
    /// Answers that held no goal at all, with why (for reports).
    pub unreadable: Vec<String>,
}

impl LlmProposer {
    /// A proposer for the server in `config`.
    ///
    /// # Errors
    /// As [`ChatClient::new`].
    pub fn new(config: LlmConfig) -> Result<Self> {
        Ok(Self {
            client: ChatClient::new(config)?,
            transition_started: None,
            unreadable: Vec::new(),
        })
    }

    /// HTTP requests made so far, retries included.
    pub fn calls(&self) -> usize {
        self.client.calls()
    }
}

impl GoalProposer for LlmProposer {
    fn name(&self) -> &'static str {
        "llm"
    }

    fn sample(
        &mut self,
        context: &ProposalContext<'_>,
        n: usize,
        batch: usize,
    ) -> Result<Vec<String>> {
        if batch == 0 || self.transition_started.is_none() {
            self.transition_started = Some(Instant::now());
        }
        let config = &self.client.config;
        let deadline = self.transition_started.unwrap_or_else(Instant::now) + config.deadline;
        let per_request = config.samples_per_request;
        let sizes: Vec<usize> = (0..n.div_ceil(per_request))
            .map(|i| per_request.min(n - i * per_request))
            .collect();
        let user = user_message(context);
        let schema = answer_schema(context);
        let mut answers: Vec<Value> = Vec::with_capacity(n);
        let mut errors: Vec<Error> = Vec::new();
        for (wave, chunk) in sizes.chunks(config.max_concurrent_requests).enumerate() {
            let (client, user, schema) = (&self.client, &user, &schema);
            let results: Vec<Result<Vec<Value>>> = std::thread::scope(|scope| {
                let handles: Vec<_> = chunk
                    .iter()
                    .enumerate()
                    .map(|(k, &size)| {
                        let seed = context.seed
                            ^ ((batch * 1000 + wave * 100 + k) as u64)
                                .wrapping_mul(0x9E37_79B9_7F4A_7C15);
                        scope.spawn(move || {
                            client.complete(SYSTEM, user, Some(schema), size, seed, deadline)
                        })
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| {
                        h.join()
                            .unwrap_or_else(|_| Err(backend("a request thread panicked")))
                    })
                    .collect()
            });
            for result in results {
                match result {
                    Ok(choices) => answers.extend(choices),
                    Err(e) => errors.push(e),
                }
            }
        }
        if answers.is_empty() {
            return Err(errors
                .into_iter()
                .next()
                .unwrap_or_else(|| backend("the server returned no choices")));
        }
        let mut out = Vec::with_capacity(answers.len());
        for choice in &answers {
            let content = choice
                .pointer("/message/content")
                .and_then(Value::as_str)
                .unwrap_or_default();
            let finish = choice
                .get("finish_reason")
                .and_then(Value::as_str)
                .unwrap_or_default();
            if let Some(text) = goal_text(content) {
                out.push(text);
            } else {
                let why = if finish == "length" {
                    "cut off (finish_reason: length)"
                } else {
                    "no goal in it"
                };
                self.unreadable.push(format!("{}: {why}", snippet(content)));
                // Still one proposal: the core counts it as unparsable.
                out.push(snippet(content));
            }
        }
        Ok(out)
    }

    fn calls(&self) -> usize {
        LlmProposer::calls(self)
    }
}
