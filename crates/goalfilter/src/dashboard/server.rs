//! The dashboard's web side: one page at `/` and a WebSocket at `/ws` that pushes snapshots, on
//! plain threads over `std::net` and `tungstenite` (no async runtime, as elsewhere in the
//! binary).
//!
//! The control thread only ever puts a snapshot into a latest-value slot ([`Publisher`]),
//! with a `try_lock` that no other thread ever waits on, so handing over takes no system call
//! and cannot block; a broadcaster thread looks into the slot every [`POLL`], turns what it
//! finds into JSON once and offers it to every client's own bounded queue, dropping it for a
//! client that is behind. It also keeps the JSON of the last [`KEPT`] snapshots: when the
//! session ends, every open page and every page opened later gets them as one timeline, to
//! replay. The page is read-only: what a browser sends is read and
//! ignored.

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

use anyhow::{Context, Result};
use tungstenite::Message;

use goalfilter_session::StepTiming;

use super::Sampler;
use super::snapshot::{Snapshot, TickView};

/// The page, with its script and styles inline (no network, no build step).
const PAGE: &str = include_str!("page.html");

/// How often the broadcaster looks for a new snapshot (a quarter of the 50 ms between them).
const POLL: Duration = Duration::from_millis(12);
/// Messages waiting for one browser; a slow browser loses the oldest moments, not the session.
const CLIENT_QUEUE: usize = 16;
/// Snapshots of a live session kept for the replay after its end: ten minutes at 20 Hz (a few
/// kilobytes each); a longer session keeps its last ten minutes.
const KEPT: usize = 12_000;

/// Where the control thread leaves the newest snapshot for the broadcaster, and where the
/// broadcaster gives a sent one back to be filled again.
#[derive(Debug, Default)]
struct Slot {
    latest: Mutex<Option<Snapshot>>,
    returned: Mutex<Option<Snapshot>>,
    /// The publisher is gone: the session is over.
    ended: AtomicBool,
}

/// The control thread's end: hands over a snapshot at most every `every` of session time.
///
/// Snapshots go round (filled here, sent by the broadcaster, given back), so once the few in
/// circulation have grown to the session's sizes, publishing allocates nothing.
#[derive(Debug)]
pub(crate) struct Publisher {
    slot: Arc<Slot>,
    sampler: Sampler,
    /// A snapshot to fill next.
    spare: Option<Snapshot>,
}

impl Publisher {
    /// Counts the step `timing` describes; when a snapshot is due, has `fill` write it (given
    /// the step costs since the last one) and leaves it in the slot without waiting. A snapshot
    /// the broadcaster has not taken yet is replaced (and filled next time); in the rare moment
    /// the broadcaster holds the slot, this moment is not sent.
    pub(crate) fn offer(
        &mut self,
        timing: &StepTiming,
        fill: impl FnOnce(&mut Snapshot, TickView),
    ) {
        let Some(ticks) = self.sampler.due(timing) else {
            return;
        };
        let mut snapshot = self
            .spare
            .take()
            .or_else(|| self.slot.returned.try_lock().ok()?.take())
            .unwrap_or_default();
        fill(&mut snapshot, ticks);
        self.spare = match self.slot.latest.try_lock() {
            Ok(mut latest) => latest.replace(snapshot),
            Err(_) => Some(snapshot),
        };
    }
}

impl Drop for Publisher {
    fn drop(&mut self) {
        self.slot.ended.store(true, Ordering::Release);
    }
}

type Clients = Arc<Mutex<Vec<SyncSender<Arc<str>>>>>;

/// What the connections share: the queues of the live clients, and, once there is one, the
/// whole timeline every socket is sent (a replay, or a live session that has ended). The
/// timeline is set while the clients' lock is held, so a socket either registers before it and
/// is sent it when its queue closes, or finds it.
#[derive(Clone)]
struct Shared {
    clients: Clients,
    timeline: Arc<OnceLock<Arc<str>>>,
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

/// Starts a live dashboard on `addr` for a run stepped every `period`; snapshots go out at most
/// every `every` of session time.
///
/// # Errors
/// When the address cannot be bound (in use, not ours), named in the message.
pub(crate) fn start(
    addr: SocketAddr,
    every: Duration,
    period: Duration,
) -> Result<(Dashboard, Publisher)> {
    let shared = Shared {
        clients: Arc::default(),
        timeline: Arc::default(),
    };
    let dashboard = listen(addr, shared.clone())?;
    let slot = Arc::new(Slot::default());
    let taken = Arc::clone(&slot);
    std::thread::Builder::new()
        .name("goalfilter-dashboard".to_owned())
        .spawn(move || broadcast(&taken, &shared))?;
    Ok((
        dashboard,
        Publisher {
            slot,
            sampler: Sampler::new(every, period),
            spare: None,
        },
    ))
}

/// Serves a recorded session on `addr`: every socket is sent the whole `timeline` at once, and
/// the page plays it with play, pause and a time slider.
///
/// # Errors
/// As [`start`].
pub(crate) fn serve_timeline(addr: SocketAddr, timeline: &[Snapshot]) -> Result<Dashboard> {
    let shared = Shared {
        clients: Arc::default(),
        timeline: Arc::new(OnceLock::from(timeline_json(
            timeline.iter().map(Snapshot::to_json),
        ))),
    };
    listen(addr, shared)
}

/// `{"timeline": [...]}` from snapshots already in JSON.
fn timeline_json<S: AsRef<str>>(texts: impl Iterator<Item = S>) -> Arc<str> {
    let mut out = String::from("{\"timeline\":[");
    for (k, t) in texts.enumerate() {
        if k > 0 {
            out.push(',');
        }
        out.push_str(t.as_ref());
    }
    out.push_str("]}");
    out.into()
}

/// Turns snapshots into JSON once and offers them to every client; when the session ends,
/// hands every socket the kept snapshots as a timeline.
fn broadcast(slot: &Slot, shared: &Shared) {
    let mut kept: VecDeque<Arc<str>> = VecDeque::new();
    loop {
        // Read "ended" first: a snapshot left just before the end is still in the slot.
        let ended = slot.ended.load(Ordering::Acquire);
        // Never wait for the slot: the control thread must never find a waiter to wake.
        let taken = slot.latest.try_lock().ok().and_then(|mut l| l.take());
        let Some(snapshot) = taken else {
            if ended {
                break;
            }
            std::thread::sleep(POLL);
            continue;
        };
        let text: Arc<str> = snapshot.to_json().into();
        // Back to the control thread to be filled again (dropped here if one is waiting).
        if let Ok(mut returned) = slot.returned.try_lock()
            && returned.is_none()
        {
            *returned = Some(snapshot);
        }
        if kept.len() == KEPT {
            kept.pop_front();
        }
        kept.push_back(Arc::clone(&text));
        let Ok(mut list) = shared.clients.lock() else {
            return;
        };
        list.retain(|c| match c.try_send(Arc::clone(&text)) {
            Ok(()) | Err(TrySendError::Full(_)) => true,
            Err(TrySendError::Disconnected(_)) => false,
        });
    }
    // The session is over: the timeline, then closing the queues, which sends it to the
    // open sockets.
    let timeline = timeline_json(kept.iter());
    if let Ok(mut list) = shared.clients.lock() {
        let _ = shared.timeline.set(timeline);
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
    let rx = {
        let Ok(mut list) = shared.clients.lock() else {
            return;
        };
        if shared.timeline.get().is_some() {
            None
        } else {
            let (tx, rx) = sync_channel::<Arc<str>>(CLIENT_QUEUE);
            list.push(tx);
            Some(rx)
        }
    };
    if let Some(rx) = rx {
        while let Ok(text) = rx.recv() {
            if ws.send(Message::text(text.as_ref())).is_err() {
                return;
            }
        }
    }
    // The session is over (or was a recording): the whole timeline, and the socket stays open
    // (the page knows it has everything) until the browser goes away.
    if let Some(timeline) = shared.timeline.get() {
        if ws.send(Message::text(timeline.as_ref())).is_err() {
            return;
        }
        while ws.read().is_ok() {}
    } else {
        let _ = ws.close(None);
        let _ = ws.flush();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(now: Duration) -> StepTiming {
        StepTiming {
            now,
            cost: Duration::from_micros(20),
            deadline_misses: 0,
            inference: goalfilter_session::inference::InferenceSoFar::default(),
        }
    }

    /// A live dashboard on a free loopback port: 20 snapshots a second of a 100 Hz run.
    fn live() -> (Dashboard, Publisher) {
        let any_port: SocketAddr = "127.0.0.1:0".parse().unwrap();
        start(
            any_port,
            Duration::from_millis(50),
            Duration::from_millis(10),
        )
        .unwrap()
    }

    /// Reads text messages until one is the timeline; its snapshots' times.
    fn timeline_from(ws: &mut tungstenite::WebSocket<TcpStream>) -> Vec<f64> {
        ws.get_mut()
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        loop {
            match ws.read() {
                Ok(Message::Text(text)) => {
                    let json: serde_json::Value = serde_json::from_str(text.as_str()).unwrap();
                    if let Some(list) = json["timeline"].as_array() {
                        return list.iter().map(|s| s["t_s"].as_f64().unwrap()).collect();
                    }
                }
                Ok(_) => {}
                Err(e) => panic!("the socket ended without a timeline: {e}"),
            }
        }
    }

    #[test]
    fn the_page_is_served_and_a_socket_receives_the_published_snapshots() {
        let (dashboard, mut publisher) = live();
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
            publisher.offer(&timing(now), |snapshot, _| {
                built += 1;
                *snapshot = Snapshot::sample(now.as_secs_f64());
            });
            // Not again within 50 ms.
            publisher.offer(&timing(now + Duration::from_millis(10)), |_, _| {
                unreachable!("too soon")
            });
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
        // The session ends: the open socket, and one opened later, get every snapshot built
        // (the queues are far from full here) as a timeline.
        drop(publisher);
        let times = timeline_from(&mut ws);
        assert_eq!(times.len(), built);
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
        let stream = TcpStream::connect(&addr).unwrap();
        let (mut late, _) = tungstenite::client(format!("ws://{addr}/ws"), stream).unwrap();
        assert_eq!(timeline_from(&mut late), times);
    }

    #[test]
    fn publishing_allocates_nothing_once_warm() {
        use goalfilter_core::alloc_counter::allocations_on_this_thread;
        let (session, report) = crate::dashboard::snapshot::tests::stepped(3);
        let (_dashboard, mut publisher) = live();
        let mut publish = |k: u64| {
            let now = Duration::from_millis(50 * k);
            let before = allocations_on_this_thread();
            publisher.offer(&timing(now), |snapshot, ticks| {
                snapshot.fill(now, &report, &session, 0.01, ticks);
            });
            let made = allocations_on_this_thread() - before;
            // Until the broadcaster has sent the snapshot and given it back (or not taken it).
            for _ in 0..5000 {
                let back = publisher.spare.is_some()
                    || publisher
                        .slot
                        .returned
                        .try_lock()
                        .is_ok_and(|r| r.is_some());
                if back {
                    break;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            made
        };
        let warming: u64 = (0..5).map(&mut publish).sum();
        assert!(warming > 0, "the first snapshot is made");
        let warm: Vec<u64> = (5..30).map(&mut publish).collect();
        assert!(
            warm.iter().all(|&n| n == 0),
            "allocations per publish: {warm:?}"
        );
    }

    #[test]
    fn an_address_in_use_is_named_in_the_error() {
        let taken = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = taken.local_addr().unwrap();
        let e = start(addr, Duration::from_millis(50), Duration::from_millis(10)).unwrap_err();
        let message = format!("{e:#}");
        assert!(
            message.contains(&format!("--dashboard {addr}")) && message.contains("cannot listen"),
            "{message}"
        );
        assert!(serve_timeline(addr, &[]).is_err());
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
            let (mut ws, _) = tungstenite::client(format!("ws://{addr}/ws"), stream).unwrap();
            assert_eq!(timeline_from(&mut ws), [0.0, 1.0, 2.0]);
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
