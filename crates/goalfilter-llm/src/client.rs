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

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use goalfilter_core::{Error, GoalProposer, ProposalContext, Result};
use serde_json::{Value, json};

use crate::parse::goal_text;
use crate::prompt::{SYSTEM, answer_schema, user_message};

/// Whether to ask for schema-constrained output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StructuredOutput {
    /// Ask for it; fall back to free text if the server refuses.
    Auto,
    /// Always ask for it.
    JsonSchema,
    /// Never ask; parse free text.
    Text,
}

/// Where the server is and how to talk to it. Defaults suit a local llama.cpp or vLLM server.
#[derive(Debug, Clone, PartialEq)]
pub struct LlmConfig {
    /// Base URL up to and including `/v1`, e.g. `http://127.0.0.1:8080/v1`.
    pub base_url: String,
    /// Model name the server knows.
    pub model: String,
    /// Bearer token, if the server wants one (the binary reads it from an environment variable).
    pub api_key: Option<String>,
    /// Sampling temperature: proposals must be stochastic. Default 1.0.
    pub temperature: f64,
    /// Completions per request (`n`). Default 5. llama.cpp's server refuses `n` above its
    /// `--parallel` slots.
    pub samples_per_request: usize,
    /// Requests in flight at once. Default 4.
    pub max_concurrent_requests: usize,
    /// The whole transition's time budget. Default 30 s.
    pub deadline: Duration,
    /// One request's time budget. Default 15 s.
    pub request_timeout: Duration,
    /// Retries of one request after the first try. Default 3.
    pub max_retries: u32,
    /// First backoff; it doubles on every retry. Default 0.5 s.
    pub backoff_initial: Duration,
    /// Longest backoff, and longest `Retry-After` honoured. Default 8 s.
    pub backoff_max: Duration,
    /// Whether to ask for JSON-schema output. Default: auto.
    pub structured_output: StructuredOutput,
    /// Longest answer, in tokens. Default 64.
    pub max_tokens: u32,
}

impl Default for LlmConfig {
    fn default() -> Self {
        Self {
            base_url: "http://127.0.0.1:8080/v1".to_owned(),
            model: "default".to_owned(),
            api_key: None,
            temperature: 1.0,
            samples_per_request: 5,
            max_concurrent_requests: 4,
            deadline: Duration::from_secs(30),
            request_timeout: Duration::from_secs(15),
            max_retries: 3,
            backoff_initial: Duration::from_millis(500),
            backoff_max: Duration::from_secs(8),
            structured_output: StructuredOutput::Auto,
            max_tokens: 64,
        }
    }
}

/// The LLM backend of [`GoalProposer`].
#[derive(Debug)]
pub struct LlmProposer {
    config: LlmConfig,
    agent: ureq::Agent,
    schema_refused: bool,
    transition_started: Option<Instant>,
    calls: AtomicUsize,
    /// Answers that held no goal at all, with why (for reports).
    pub unreadable: Vec<String>,
}

fn backend(message: impl Into<String>) -> Error {
    Error::Backend {
        backend: "llm",
        message: message.into(),
    }
}

/// One request's outcome.
enum Reply {
    Answers(Vec<Value>),
    Retry {
        why: String,
        after: Option<Duration>,
    },
    SchemaRefused,
    Fail(String),
}

impl LlmProposer {
    /// A proposer for the server in `config`.
    ///
    /// # Errors
    /// [`Error::Backend`] for a base URL that is not http(s), an https URL without the `tls`
    /// feature, or limits that are zero.
    pub fn new(config: LlmConfig) -> Result<Self> {
        let url = config.base_url.trim_end_matches('/');
        if !(url.starts_with("http://") || url.starts_with("https://")) {
            return Err(backend(format!(
                "base URL {url:?}: expected http://HOST:PORT/v1 or https://…"
            )));
        }
        if url.starts_with("https://") && !cfg!(feature = "tls") {
            return Err(backend(format!(
                "base URL {url:?}: https needs goalfilter built with the `tls` feature"
            )));
        }
        if config.samples_per_request == 0 || config.max_concurrent_requests == 0 {
            return Err(backend(
                "samples_per_request and max_concurrent_requests must be at least 1",
            ));
        }
        let agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(config.request_timeout))
            .build()
            .new_agent();
        Ok(Self {
            config,
            agent,
            schema_refused: false,
            transition_started: None,
            calls: AtomicUsize::new(0),
            unreadable: Vec::new(),
        })
    }

    /// HTTP requests made so far, retries included.
    pub fn calls(&self) -> usize {
        self.calls.load(Ordering::Relaxed)
    }

    fn use_schema(&self) -> bool {
        match self.config.structured_output {
            StructuredOutput::Auto => !self.schema_refused,
            StructuredOutput::JsonSchema => true,
            StructuredOutput::Text => false,
        }
    }

    fn body(&self, context: &ProposalContext<'_>, n: usize, seed: u64, schema: bool) -> Value {
        let mut body = json!({
            "model": self.config.model,
            "messages": [
                { "role": "system", "content": SYSTEM },
                { "role": "user", "content": user_message(context) },
            ],
            "temperature": self.config.temperature,
            "n": n,
            "max_tokens": self.config.max_tokens,
            "seed": seed,
        });
        if schema {
            body["response_format"] = json!({
                "type": "json_schema",
                "json_schema": { "name": "goal", "strict": true, "schema": answer_schema(context) },
            });
        }
        body
    }

    /// One HTTP request, classified.
    fn request(&self, body: &Value) -> Reply {
        self.calls.fetch_add(1, Ordering::Relaxed);
        let url = format!(
            "{}/chat/completions",
            self.config.base_url.trim_end_matches('/')
        );
        let mut request = self
            .agent
            .post(&url)
            .header("Content-Type", "application/json");
        if let Some(key) = &self.config.api_key {
            request = request.header("Authorization", &format!("Bearer {key}"));
        }
        let mut response = match request.send(body.to_string().as_bytes()) {
            Ok(r) => r,
            Err(e) => {
                return Reply::Retry {
                    why: format!("{url}: {e}"),
                    after: None,
                };
            }
        };
        let status = response.status().as_u16();
        let retry_after = response
            .headers()
            .get("retry-after")
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.trim().parse::<f64>().ok())
            .filter(|s| s.is_finite() && *s >= 0.0)
            .map(Duration::from_secs_f64);
        let text = match response.body_mut().read_to_string() {
            Ok(t) => t,
            Err(e) => {
                return Reply::Retry {
                    why: format!("{url}: reading the answer: {e}"),
                    after: None,
                };
            }
        };
        match status {
            200..=299 => {}
            429 | 500..=599 => {
                return Reply::Retry {
                    why: format!("{url}: HTTP {status}: {}", snippet(&text)),
                    after: retry_after,
                };
            }
            400 | 422
                if body.get("response_format").is_some()
                    && (text.contains("response_format") || text.contains("schema")) =>
            {
                return Reply::SchemaRefused;
            }
            _ => return Reply::Fail(format!("{url}: HTTP {status}: {}", snippet(&text))),
        }
        let Ok(value) = serde_json::from_str::<Value>(&text) else {
            return Reply::Fail(format!("{url}: the answer is not JSON: {}", snippet(&text)));
        };
        match value.get("choices").and_then(Value::as_array) {
            Some(choices) => Reply::Answers(choices.clone()),
            None => Reply::Fail(format!(
                "{url}: the answer has no choices: {}",
                snippet(&text)
            )),
        }
    }

    /// One request with retries, within the deadline.
    fn request_with_retries(
        &self,
        context: &ProposalContext<'_>,
        n: usize,
        seed: u64,
        deadline: Instant,
    ) -> (Result<Vec<Value>>, bool) {
        let mut schema = self.use_schema();
        let mut refused = false;
        let mut backoff = self.config.backoff_initial;
        let mut attempt = 0;
        loop {
            if Instant::now() >= deadline {
                return (
                    Err(backend(format!(
                        "the transition's deadline of {:?} passed",
                        self.config.deadline
                    ))),
                    refused,
                );
            }
            match self.request(&self.body(
                context,
                n,
                seed.wrapping_add(u64::from(attempt)),
                schema,
            )) {
                Reply::Answers(choices) => return (Ok(choices), refused),
                Reply::SchemaRefused if self.config.structured_output == StructuredOutput::Auto => {
                    schema = false;
                    refused = true;
                }
                Reply::SchemaRefused => {
                    return (
                        Err(backend("the server refuses JSON-schema output")),
                        refused,
                    );
                }
                Reply::Fail(why) => return (Err(backend(why)), refused),
                Reply::Retry { why, after } => {
                    if attempt >= self.config.max_retries {
                        return (
                            Err(backend(format!(
                                "{why} (gave up after {} tries)",
                                attempt + 1
                            ))),
                            refused,
                        );
                    }
                    let wait = after.unwrap_or(backoff).min(self.config.backoff_max);
                    let left = deadline.saturating_duration_since(Instant::now());
                    if wait >= left {
                        return (
                            Err(backend(format!("{why}; retrying would pass the deadline"))),
                            refused,
                        );
                    }
                    std::thread::sleep(wait);
                    backoff = (backoff * 2).min(self.config.backoff_max);
                    attempt += 1;
                }
            }
        }
    }
}

fn snippet(text: &str) -> String {
    let one_line: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .take(160)
        .collect();
    one_line.trim().to_owned()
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
        let deadline = self.transition_started.unwrap_or_else(Instant::now) + self.config.deadline;
        let per_request = self.config.samples_per_request;
        let sizes: Vec<usize> = (0..n.div_ceil(per_request))
            .map(|i| per_request.min(n - i * per_request))
            .collect();
        let mut answers: Vec<Value> = Vec::with_capacity(n);
        let mut errors: Vec<Error> = Vec::new();
        let mut refused = false;
        for (wave, chunk) in sizes
            .chunks(self.config.max_concurrent_requests)
            .enumerate()
        {
            let this = &*self;
            let results: Vec<(Result<Vec<Value>>, bool)> = std::thread::scope(|scope| {
                let handles: Vec<_> = chunk
                    .iter()
                    .enumerate()
                    .map(|(k, &size)| {
                        let seed = context.seed
                            ^ ((batch * 1000 + wave * 100 + k) as u64)
                                .wrapping_mul(0x9E37_79B9_7F4A_7C15);
                        scope
                            .spawn(move || this.request_with_retries(context, size, seed, deadline))
                    })
                    .collect();
                handles
                    .into_iter()
                    .map(|h| {
                        h.join()
                            .unwrap_or_else(|_| (Err(backend("a request thread panicked")), false))
                    })
                    .collect()
            });
            for (result, schema_refused) in results {
                refused |= schema_refused;
                match result {
                    Ok(choices) => answers.extend(choices),
                    Err(e) => errors.push(e),
                }
            }
        }
        if refused {
            self.schema_refused = true;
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
