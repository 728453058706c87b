//! The dashboard's web side: one page at `/` and a WebSocket at `/ws` that pushes snapshots, on
//! plain threads over `std::net` and `tungstenite` (no async runtime, as elsewhere in the
//! binary).
//!
//! The control thread only ever `try_send`s a snapshot into a bounded channel ([`Publisher`]);
//! a broadcaster thread turns each into JSON once and offers it to every client's own bounded
//! queue, dropping it for a client that is behind. The page is read-only: what a browser sends
//! is read and ignored.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::{Context, Result};
use tungstenite::Message;

use super::Cadence;
use super::snapshot::Snapshot;

/// The page, with its script and styles inline (no network, no build step).
const PAGE: &str = include_str!("page.html");

/// Snapshots waiting for the broadcaster; the control thread drops one when it is full.
const SNAPSHOT_QUEUE: usize = 4;
/// Messages waiting for one browser; a slow browser loses the oldest moments, not the session.
const CLIENT_QUEUE: usize = 16;

/// The control thread's end: hands over a snapshot at most every `every` of session time.
#[derive(Debug)]
pub(crate) struct Publisher {
    tx: SyncSender<Snapshot>,
    cadence: Cadence,
}

impl Publisher {
    /// When a snapshot is due at `now`, builds it with `make` and offers it without waiting (a
    /// full queue drops it: the broadcaster is behind, not the session).
    pub(crate) fn offer(&mut self, now: Duration, make: impl FnOnce() -> Snapshot) {
        if self.cadence.due(now) {
            let _ = self.tx.try_send(make());
        }
    }
}

type Clients = Arc<Mutex<Vec<SyncSender<Arc<str>>>>>;

/// What the connections share: the queues of the live clients, and what every new socket is
/// sent first (a replay's whole timeline).
#[derive(Clone)]
struct Shared {
    clients: Clients,
    greeting: Option<Arc<str>>,
}

/// A running dashboard.
#[derive(Debug)]
pub(crate) struct Dashboard {
    /// Where a browser finds it.
    pub url: String,
}

/// Listens on `addr` and serves the page and sockets on threads of their own.
fn listen(addr: SocketAddr, shared: Shared) -> Result<Dashboard> {
    let listener = TcpListener::bind(addr)
        .with_context(|| format!("--dashboard {addr}: cannot listen there"))?;
    let bound = listener.local_addr()?;
    std::thread::Builder::new()
        .name("goalfilter-http".to_owned())
        .spawn(move || {
            for stream in listener.incoming().flatten() {
                let shared = shared.clone();
                // One thread per connection: a page load or a socket, a handful at a time.
                let _ = std::thread::Builder::new()
                    .name("goalfilter-http-conn".to_owned())
                    .spawn(move || serve(stream, &shared));
            }
        })?;
    Ok(Dashboard {
        url: format!("http://{bound}/"),
    })
}

/// Starts a live dashboard on `addr`; snapshots go out at most every `every` of session time.
///
/// # Errors
/// When the address cannot be bound (in use, not ours), named in the message.
pub(crate) fn start(addr: SocketAddr, every: Duration) -> Result<(Dashboard, Publisher)> {
    let clients: Clients = Arc::default();
    let dashboard = listen(
        addr,
        Shared {
            clients: Arc::clone(&clients),
            greeting: None,
        },
    )?;
    let (tx, rx) = sync_channel::<Snapshot>(SNAPSHOT_QUEUE);
    std::thread::Builder::new()
        .name("goalfilter-dashboard".to_owned())
        .spawn(move || broadcast(&rx, &clients))?;
    Ok((
        dashboard,
        Publisher {
            tx,
            cadence: Cadence::new(every),
        },
    ))
}

/// Serves a recorded session on `addr`: every socket is sent the whole `timeline` at once, and
/// the page plays it with play, pause and a time slider.
///
/// # Errors
/// As [`start`].
pub(crate) fn serve_timeline(addr: SocketAddr, timeline: &[Snapshot]) -> Result<Dashboard> {
    #[derive(serde::Serialize)]
    struct Timeline<'a> {
        timeline: &'a [Snapshot],
    }
    let text = serde_json::to_string(&Timeline { timeline })?;
    listen(
        addr,
        Shared {
            clients: Arc::default(),
            greeting: Some(text.into()),
        },
    )
}

/// Turns snapshots into JSON once and offers them to every client; ends when the session does.
fn broadcast(rx: &Receiver<Snapshot>, clients: &Clients) {
    while let Ok(snapshot) = rx.recv() {
        let text: Arc<str> = snapshot.to_json().into();
        let Ok(mut list) = clients.lock() else { return };
        list.retain(|c| match c.try_send(Arc::clone(&text)) {
            Ok(()) | Err(TrySendError::Full(_)) => true,
            Err(TrySendError::Disconnected(_)) => false,
        });
    }
    // The session is over: closing the queues ends the client threads.
    if let Ok(mut list) = clients.lock() {
        list.clear();
    }
}

/// What a request asks for, from its head.
#[derive(Debug, PartialEq, Eq)]
enum Wanted {
    Page,
    Socket,
    NotFound,
}

fn wanted(head: &str) -> Wanted {
    let path = head
        .lines()
        .next()
        .and_then(|l| l.split_whitespace().nth(1))
        .unwrap_or("");
    let upgrade = head.lines().any(|l| {
        let l = l.to_ascii_lowercase();
        l.starts_with("upgrade:") && l.contains("websocket")
    });
    match (path, upgrade) {
        ("/ws", true) => Wanted::Socket,
        ("/" | "/index.html", false) => Wanted::Page,
        _ => Wanted::NotFound,
    }
}

fn serve(stream: TcpStream, shared: &Shared) {
    let _ = stream.set_read_timeout(Some(Duration::from_secs(5)));
    let mut head = [0u8; 2048];
    let Ok(n) = stream.peek(&mut head) else {
        return;
    };
    let head = String::from_utf8_lossy(&head[..n]).into_owned();
    match wanted(&head) {
        Wanted::Socket => socket(stream, shared),
        Wanted::Page => respond(stream, "200 OK", "text/html; charset=utf-8", PAGE),
        Wanted::NotFound => respond(stream, "404 Not Found", "text/plain", "not found\n"),
    }
}

fn respond(mut stream: TcpStream, status: &str, kind: &str, body: &str) {
    // Read the request (we answer the same thing whatever its headers say).
    let mut request = [0u8; 4096];
    let _ = stream.read(&mut request);
    let reply = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = stream.write_all(reply.as_bytes());
}

fn socket(stream: TcpStream, shared: &Shared) {
    let Ok(mut ws) = tungstenite::accept(stream) else {
        return;
    };
    let _ = ws.get_mut().set_read_timeout(None);
    if let Some(greeting) = &shared.greeting {
        if ws.send(Message::text(greeting.as_ref())).is_err() {
            return;
        }
        // A replay's socket stays open (the page knows it has everything) until the browser
        // goes away.
        while ws.read().is_ok() {}
        return;
    }
    let (tx, rx) = sync_channel::<Arc<str>>(CLIENT_QUEUE);
    match shared.clients.lock() {
        Ok(mut list) => list.push(tx),
        Err(_) => return,
    }
    while let Ok(text) = rx.recv() {
        if ws.send(Message::text(text.as_ref())).is_err() {
            return;
        }
    }
    let _ = ws.close(None);
    let _ = ws.flush();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_is_served_and_a_socket_receives_the_published_snapshots() {
        let any_port: SocketAddr = "127.0.0.1:0".parse().unwrap();
        let (dashboard, mut publisher) = start(any_port, Duration::from_millis(50)).unwrap();
        let addr = dashboard
            .url
            .trim_start_matches("http://")
            .trim_end_matches('/')
            .to_owned();
        let mut page = TcpStream::connect(&addr).unwrap();
        page.write_all(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n")
            .unwrap();
        let mut body = String::new();
        page.read_to_string(&mut body).unwrap();
        assert!(body.starts_with("HTTP/1.1 200 OK"), "{body}");
        assert!(body.contains("<title>goalfilter dashboard</title>"));

        let stream = TcpStream::connect(&addr).unwrap();
        let (mut ws, _) = tungstenite::client(format!("ws://{addr}/ws"), stream).unwrap();
        // The socket registers on its own thread: publish until a snapshot comes through.
        let mut now = Duration::ZERO;
        let mut built = 0;
        let text = loop {
            now += Duration::from_millis(100);
            publisher.offer(now, || {
                built += 1;
                Snapshot::sample(now.as_secs_f64())
            });
            // Not again within 50 ms.
            publisher.offer(now + Duration::from_millis(10), || unreachable!("too soon"));
            ws.get_mut()
                .set_read_timeout(Some(Duration::from_millis(100)))
                .unwrap();
            if let Ok(Message::Text(text)) = ws.read() {
                break text;
            }
            assert!(now < Duration::from_secs(20), "no snapshot arrived");
        };
        assert!(built >= 1);
        let json: serde_json::Value = serde_json::from_str(text.as_str()).unwrap();
        assert_eq!(json["goals"][0]["goal"], "open(oven)");
        assert_eq!(json["map"], 0);
        // The session ends: the socket is closed.
        drop(publisher);
        ws.get_mut()
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        let ended = loop {
            match ws.read() {
                Ok(Message::Close(_)) | Err(_) => break true,
                Ok(_) => {}
            }
        };
        assert!(ended);
    }

    #[test]
    fn a_replay_sends_every_socket_the_whole_timeline() {
        let timeline: Vec<Snapshot> = (0..3).map(|k| Snapshot::sample(f64::from(k))).collect();
        let any_port: SocketAddr = "127.0.0.1:0".parse().unwrap();
        let dashboard = serve_timeline(any_port, &timeline).unwrap();
        let addr = dashboard
            .url
            .trim_start_matches("http://")
            .trim_end_matches('/')
            .to_owned();
        for _ in 0..2 {
            let stream = TcpStream::connect(&addr).unwrap();
            stream
                .set_read_timeout(Some(Duration::from_secs(10)))
                .unwrap();
            let (mut ws, _) = tungstenite::client(format!("ws://{addr}/ws"), stream).unwrap();
            let Message::Text(text) = ws.read().unwrap() else {
                panic!("expected the timeline as text");
            };
            let json: serde_json::Value = serde_json::from_str(text.as_str()).unwrap();
            let times: Vec<f64> = json["timeline"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s["t_s"].as_f64().unwrap())
                .collect();
            assert_eq!(times, [0.0, 1.0, 2.0]);
        }
    }

    #[test]
    fn requests_are_told_apart_by_path_and_upgrade() {
        let get = |path: &str, upgrade: bool| {
            let extra = if upgrade {
                "Upgrade: websocket\r\n"
            } else {
                ""
            };
            format!("GET {path} HTTP/1.1\r\nHost: x\r\n{extra}\r\n")
        };
        assert_eq!(wanted(&get("/", false)), Wanted::Page);
        assert_eq!(wanted(&get("/ws", true)), Wanted::Socket);
        assert_eq!(wanted(&get("/ws", false)), Wanted::NotFound);
        assert_eq!(wanted(&get("/../etc/passwd", false)), Wanted::NotFound);
        assert_eq!(wanted(""), Wanted::NotFound);
    }
}
