//! The fake beside the [`ChatClient`](crate::ChatClient) seam: an OpenAI-compatible server on
//! loopback (`127.0.0.1`, a port of the system's choosing) that answers with scripted responses
//! in order, repeating the last, and keeps every request body it got. For tests of anything
//! that talks to a language model; it serves at most 200 connections and never listens on
//! another address.

use std::collections::VecDeque;
use std::fmt::Write as _;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use serde_json::{Value, json};

/// One scripted HTTP response.
#[derive(Debug, Clone)]
pub struct Response {
    /// HTTP status code.
    pub status: u16,
    /// Extra headers.
    pub headers: Vec<(&'static str, String)>,
    /// The body, sent as JSON.
    pub body: String,
    /// How long the server waits before answering.
    pub delay: Duration,
}

/// A 200 chat completion with one choice per entry of `contents`, each finished by `finish`.
pub fn ok(contents: &[&str], finish: &str) -> Response {
    let choices: Vec<Value> = contents
        .iter()
        .enumerate()
        .map(|(i, c)| {
            json!({
                "index": i,
                "message": { "role": "assistant", "content": c },
                "finish_reason": finish
            })
        })
        .collect();
    Response {
        status: 200,
        headers: vec![],
        body: json!({ "choices": choices }).to_string(),
        delay: Duration::ZERO,
    }
}

/// A response with status `code` and `body`.
pub fn status(code: u16, body: &str) -> Response {
    Response {
        status: code,
        headers: vec![],
        body: body.to_owned(),
        delay: Duration::ZERO,
    }
}

/// A running fake server.
#[derive(Debug)]
pub struct FakeServer {
    /// Its base URL, up to and including `/v1`.
    pub url: String,
    /// The request bodies it received, in order (`null` for one that was not JSON).
    pub requests: Arc<Mutex<Vec<Value>>>,
}

impl FakeServer {
    /// The request bodies received so far.
    pub fn received(&self) -> Vec<Value> {
        self.requests
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }
}

/// Starts a server that answers with `script` in order, repeating its last response.
///
/// # Errors
/// The I/O error when no loopback port can be bound.
pub fn serve(script: Vec<Response>) -> std::io::Result<FakeServer> {
    let listener = TcpListener::bind("127.0.0.1:0")?;
    let url = format!("http://{}/v1", listener.local_addr()?);
    let script = Arc::new(Mutex::new(VecDeque::from(script)));
    let requests = Arc::new(Mutex::new(Vec::new()));
    let seen = Arc::clone(&requests);
    std::thread::spawn(move || {
        for stream in listener.incoming().take(200) {
            let Ok(stream) = stream else { continue };
            let script = Arc::clone(&script);
            let seen = Arc::clone(&seen);
            std::thread::spawn(move || answer(stream, &script, &seen));
        }
    });
    Ok(FakeServer { url, requests })
}

/// Reads one request from `stream`, records its body and writes the next scripted response.
fn answer(mut stream: TcpStream, script: &Mutex<VecDeque<Response>>, seen: &Mutex<Vec<Value>>) {
    let Ok(read_half) = stream.try_clone() else {
        return;
    };
    let mut reader = BufReader::new(read_half);
    let mut length = 0usize;
    let mut line = String::new();
    while reader.read_line(&mut line).unwrap_or(0) > 0 {
        if line == "\r\n" {
            break;
        }
        if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-length:") {
            length = v.trim().parse().unwrap_or(0);
        }
        line.clear();
    }
    let mut body = vec![0; length];
    let _ = reader.read_exact(&mut body);
    seen.lock()
        .unwrap_or_else(PoisonError::into_inner)
        .push(serde_json::from_slice(&body).unwrap_or(Value::Null));
    let response = {
        let mut s = script.lock().unwrap_or_else(PoisonError::into_inner);
        if s.len() > 1 {
            s.pop_front()
        } else {
            s.front().cloned()
        }
    };
    let Some(response) = response else {
        return;
    };
    std::thread::sleep(response.delay);
    let mut head = format!(
        "HTTP/1.1 {} X\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n",
        response.status,
        response.body.len()
    );
    for (k, v) in &response.headers {
        let _ = write!(head, "{k}: {v}\r\n");
    }
    head.push_str("\r\n");
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(response.body.as_bytes());
}
