//! The HTTP side of talking to an OpenAI-compatible chat-completions server: one client with
//! its timeouts, retries, backoff, `Retry-After`, deadline and JSON-schema fallback, shared by
//! the LLM proposer and the LLM "same goal?" filter.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use goalfilter_core::{Error, Result};
use serde_json::{Value, json};

/// Whether to ask for schema-constrained output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StructuredOutput {
    /// Ask for it; fall back to free text if the server refuses.
    Auto,
    /// Always ask for it.
    JsonSchema,
    /// Never ask; parse free text.
    Text,
}

/// Where the server is and how to talk to it. Defaults suit a local llama.cpp or vLLM server.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LlmConfig {
    /// Base URL up to and including `/v1`, e.g. `http://127.0.0.1:8080/v1`.
    pub base_url: String,
    /// Model name the server knows.
    pub model: String,
    /// Bearer token, if the server wants one (the binary reads it from an environment variable;
    /// it is never read from or written to a configuration file).
    #[serde(skip)]
    pub api_key: Option<String>,
    /// Sampling temperature: proposals must be stochastic. Default 1.0.
    pub temperature: f64,
    /// Completions per request (`n`). Default 4 (llama.cpp's server refuses `n` above its
    /// `--parallel` slots, 4 by default).
    pub samples_per_request: usize,
    /// Requests in flight at once. Default 5 (with `n` = 4, one batch of 20 in one wave).
    pub max_concurrent_requests: usize,
    /// The whole transition's time budget. Default 30 s.
    #[serde(rename = "deadline_s", with = "goalfilter_core::serde_secs")]
    pub deadline: Duration,
    /// One request's time budget. Default 15 s.
    #[serde(rename = "request_timeout_s", with = "goalfilter_core::serde_secs")]
    pub request_timeout: Duration,
    /// Retries of one request after the first try. Default 3.
    pub max_retries: u32,
    /// First backoff; it doubles on every retry. Default 0.5 s.
    #[serde(rename = "backoff_initial_s", with = "goalfilter_core::serde_secs")]
    pub backoff_initial: Duration,
    /// Longest backoff, and longest `Retry-After` honoured. Default 8 s.
    #[serde(rename = "backoff_max_s", with = "goalfilter_core::serde_secs")]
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
            samples_per_request: 4,
            max_concurrent_requests: 5,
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

/// A client for one server; safe to share between request threads.
#[derive(Debug)]
pub struct ChatClient {
    /// Where and how.
    pub config: LlmConfig,
    agent: ureq::Agent,
    schema_refused: AtomicBool,
    calls: AtomicUsize,
}

pub(crate) fn backend(message: impl Into<String>) -> Error {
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

/// A one-line, bounded excerpt of a text for error messages.
pub fn snippet(text: &str) -> String {
    let one_line: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .take(160)
        .collect();
    one_line.trim().to_owned()
}

impl ChatClient {
    /// A client for the server in `config`.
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
            schema_refused: AtomicBool::new(false),
            calls: AtomicUsize::new(0),
        })
    }

    /// HTTP requests made so far, retries included.
    pub fn calls(&self) -> usize {
        self.calls.load(Ordering::Relaxed)
    }

    fn use_schema(&self) -> bool {
        match self.config.structured_output {
            StructuredOutput::Auto => !self.schema_refused.load(Ordering::Relaxed),
            StructuredOutput::JsonSchema => true,
            StructuredOutput::Text => false,
        }
    }

    fn body(&self, system: &str, user: &str, schema: Option<&Value>, n: usize, seed: u64) -> Value {
        let mut body = json!({
            "model": self.config.model,
            "messages": [
                { "role": "system", "content": system },
                { "role": "user", "content": user },
            ],
            "temperature": self.config.temperature,
            "n": n,
            "max_tokens": self.config.max_tokens,
            "seed": seed,
        });
        if let Some(schema) = schema {
            body["response_format"] = json!({
                "type": "json_schema",
                "json_schema": { "name": "answer", "strict": true, "schema": schema },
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

    /// `n` completions of one system + user message, with retries, before `deadline`. The
    /// schema is asked for when the server takes it; a server that refuses it is asked without,
    /// from then on.
    ///
    /// # Errors
    /// [`Error::Backend`] when the server cannot be reached in time, refuses, or answers nonsense.
    pub fn complete(
        &self,
        system: &str,
        user: &str,
        schema: Option<&Value>,
        n: usize,
        seed: u64,
        deadline: Instant,
    ) -> Result<Vec<Value>> {
        let mut backoff = self.config.backoff_initial;
        let mut attempt = 0;
        loop {
            if Instant::now() >= deadline {
                return Err(backend(format!(
                    "the deadline of {:?} passed",
                    self.config.deadline
                )));
            }
            let schema = schema.filter(|_| self.use_schema());
            match self.request(&self.body(
                system,
                user,
                schema,
                n,
                seed.wrapping_add(u64::from(attempt)),
            )) {
                Reply::Answers(choices) => return Ok(choices),
                Reply::SchemaRefused if self.config.structured_output == StructuredOutput::Auto => {
                    self.schema_refused.store(true, Ordering::Relaxed);
                }
                Reply::SchemaRefused => {
                    return Err(backend("the server refuses JSON-schema output"));
                }
                Reply::Fail(why) => return Err(backend(why)),
                Reply::Retry { why, after } => {
                    if attempt >= self.config.max_retries {
                        return Err(backend(format!(
                            "{why} (gave up after {} tries)",
                            attempt + 1
                        )));
                    }
                    let wait = after.unwrap_or(backoff).min(self.config.backoff_max);
                    let left = deadline.saturating_duration_since(Instant::now());
                    if wait >= left {
                        return Err(backend(format!("{why}; retrying would pass the deadline")));
                    }
                    std::thread::sleep(wait);
                    backoff = (backoff * 2).min(self.config.backoff_max);
                    attempt += 1;
                }
            }
        }
    }
}
