//! The human's input over the network: one JSON object per UDP datagram, so that any program
//! that reads a device we do not (a space mouse, a ROS teleop node, a phone, a haptic handle)
//! can drive the arm. `--user udp[:ADDR]`, loopback (`127.0.0.1:9870`) unless another address
//! is named, since whoever can send to it moves the robot.
//!
//! A datagram:
//!
//! ```json
//! {"seq": 17, "linear_m_per_s": [0.05, 0, 0], "angular_rad_per_s": [0, 0, 0], "gripper": "open"}
//! ```
//!
//! `linear_m_per_s` and `gripper` (`"open"` or `"closed"`) are required; `angular_rad_per_s`
//! defaults to zero; `seq`, when given, drops a datagram that arrives after a later one (or
//! twice); `"quit": true` ends the session, and a quit datagram needs nothing else
//! (`{"quit": true}`; when it carries a sample too, the sample is used). Unknown fields are errors (a misspelt field must not
//! be silently zero). Input is stamped with the session time it was polled at: a sender that
//! stops is stale input to the safety layer (decelerate after 100 ms, zero after 200 ms), and
//! speeds are limited there, as for every device.
//!
//! A reader thread receives and parses; the device's poll only drains a bounded channel, so the
//! control thread never waits for the network. A datagram that does not parse is counted and
//! the reason is printed (at most once a second, naming the sender and the field).

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use goalfilter_core::{DeviceView, Gripper, HumanInput, InputDevice, Twist};
use nalgebra::Vector3;
use serde::Deserialize;

/// Where the device listens unless told otherwise.
pub(crate) const DEFAULT_ADDR: &str = "127.0.0.1:9870";

/// Datagrams parsed but not yet polled; a full queue drops the newest (the session is behind
/// by this many already, and the next one supersedes it).
const QUEUE: usize = 64;

/// One datagram, as sent.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct Wire {
    #[serde(default)]
    seq: Option<u64>,
    #[serde(default)]
    linear_m_per_s: Option<[f64; 3]>,
    #[serde(default)]
    angular_rad_per_s: Option<[f64; 3]>,
    #[serde(default)]
    gripper: Option<Gripper>,
    #[serde(default)]
    quit: bool,
}

/// One sample of the person's input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sample {
    pub linear_m_per_s: [f64; 3],
    pub angular_rad_per_s: [f64; 3],
    pub gripper: Gripper,
}

/// One datagram, checked.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Datagram {
    /// Increasing per sender; a datagram not above the last one accepted is dropped.
    pub seq: Option<u64>,
    /// The input it carries; `None` only for a bare quit.
    pub sample: Option<Sample>,
    /// The person is done.
    pub quit: bool,
}

/// A datagram's text as a [`Datagram`], or what is wrong with it (serde names the field and
/// what it expected, e.g. "unknown variant `shut`"; a sample without `linear_m_per_s` or
/// `gripper` is "missing field `gripper`"). A quit datagram needs no sample.
pub(crate) fn parse(bytes: &[u8]) -> Result<Datagram, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "not UTF-8 text".to_owned())?;
    let wire: Wire = serde_json::from_str(text.trim()).map_err(|e| e.to_string())?;
    let sample = match (wire.linear_m_per_s, wire.gripper) {
        (Some(linear_m_per_s), Some(gripper)) => Some(Sample {
            linear_m_per_s,
            angular_rad_per_s: wire.angular_rad_per_s.unwrap_or([0.0; 3]),
            gripper,
        }),
        (None, None) if wire.quit && wire.angular_rad_per_s.is_none() => None,
        (None, _) => return Err("missing field `linear_m_per_s`".to_owned()),
        (Some(_), None) => return Err("missing field `gripper`".to_owned()),
    };
    Ok(Datagram {
        seq: wire.seq,
        sample,
        quit: wire.quit,
    })
}

/// The network as an input device.
#[derive(Debug)]
pub(crate) struct UdpInput {
    packets: Receiver<Datagram>,
    last_seq: Option<u64>,
    quit: bool,
    stop: Arc<AtomicBool>,
    /// Datagrams that did not parse.
    rejected: Arc<AtomicU64>,
    /// Datagrams dropped as late or repeated (by `seq`).
    reordered: u64,
}

impl UdpInput {
    /// Listens on `addr`.
    ///
    /// # Errors
    /// When the address cannot be bound, named in the message.
    pub(crate) fn open(addr: SocketAddr) -> Result<Self> {
        let socket = UdpSocket::bind(addr)
            .with_context(|| format!("--user udp:{addr}: cannot listen there"))?;
        // The reader wakes this often to see whether the session is over.
        socket.set_read_timeout(Some(Duration::from_millis(50)))?;
        let (tx, rx) = sync_channel(QUEUE);
        let stop = Arc::new(AtomicBool::new(false));
        let rejected = Arc::new(AtomicU64::new(0));
        let (stop_r, rejected_r) = (Arc::clone(&stop), Arc::clone(&rejected));
        std::thread::Builder::new()
            .name("goalfilter-udp".to_owned())
            .spawn(move || receive(&socket, &tx, &stop_r, &rejected_r))
            .context("cannot start the UDP reader")?;
        Ok(Self {
            packets: rx,
            last_seq: None,
            quit: false,
            stop,
            rejected,
            reordered: 0,
        })
    }

    /// Datagrams that did not parse, and those dropped as late or repeated.
    pub(crate) fn dropped(&self) -> (u64, u64) {
        (self.rejected.load(Ordering::Relaxed), self.reordered)
    }
}

impl Drop for UdpInput {
    /// Stops the reader, and says how many datagrams were not used, if any.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        let (rejected, reordered) = self.dropped();
        if rejected + reordered > 0 {
            eprint!(
                "\r\n--user udp: datagrams not used (they did not move the arm): {rejected} \
                 that did not parse, {reordered} late or repeated by seq\r\n"
            );
        }
    }
}

fn receive(socket: &UdpSocket, tx: &SyncSender<Datagram>, stop: &AtomicBool, rejected: &AtomicU64) {
    let mut buffer = [0u8; 2048];
    let mut last_complaint: Option<Instant> = None;
    while !stop.load(Ordering::Relaxed) {
        let (n, from) = match socket.recv_from(&mut buffer) {
            Ok(got) => got,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue;
            }
            Err(_) => return,
        };
        match parse(&buffer[..n]) {
            Ok(datagram) => match tx.try_send(datagram) {
                Ok(()) | Err(TrySendError::Full(_)) => {}
                Err(TrySendError::Disconnected(_)) => return,
            },
            Err(why) => {
                let count = rejected.fetch_add(1, Ordering::Relaxed) + 1;
                if last_complaint.is_none_or(|t| t.elapsed() >= Duration::from_secs(1)) {
                    last_complaint = Some(Instant::now());
                    // Carriage return and line feed: the terminal may be raw.
                    eprint!(
                        "\r\n--user udp: a datagram from {from} was ignored ({count} so far): \
                         {why}\r\n"
                    );
                }
            }
        }
    }
}

impl<W: ?Sized> InputDevice<W> for UdpInput {
    fn name(&self) -> &'static str {
        "udp"
    }

    fn poll(&mut self, view: &DeviceView<'_, W>) -> Option<HumanInput> {
        let mut latest = None;
        // Until nothing more is waiting. When the reader is gone (the socket failed) nothing
        // ever comes again, and the safety layer stops the arm.
        while let Ok(d) = self.packets.try_recv() {
            if let (Some(seq), Some(last)) = (d.seq, self.last_seq)
                && seq <= last
            {
                self.reordered += 1;
                continue;
            }
            self.last_seq = d.seq.or(self.last_seq);
            self.quit |= d.quit;
            latest = d.sample.or(latest);
        }
        latest.map(|d| HumanInput {
            t: view.now,
            twist: Twist {
                linear_m_per_s: Vector3::from(d.linear_m_per_s),
                angular_rad_per_s: Vector3::from(d.angular_rad_per_s),
            },
            gripper: d.gripper,
        })
    }

    fn finished(&self) -> bool {
        self.quit
    }
}

#[cfg(test)]
mod tests {
    use goalfilter_sim::{SimConfig, World, builtin_scene};

    use super::*;

    #[test]
    fn a_datagram_parses_and_a_bad_one_names_what_is_wrong() {
        let d = parse(br#"{"seq": 3, "linear_m_per_s": [0.1, 0, -0.05], "gripper": "closed"}"#)
            .unwrap();
        assert_eq!(d.seq, Some(3));
        assert!(!d.quit);
        let s = d.sample.unwrap();
        assert_eq!(s.linear_m_per_s, [0.1, 0.0, -0.05]);
        assert_eq!(s.angular_rad_per_s, [0.0; 3]);
        assert_eq!(s.gripper, Gripper::Closed);
        // Issue 15: a quit needs nothing else (before: "missing field `linear_m_per_s`").
        for bare in [r#"{"seq": 7, "quit": true}"#, r#"{"quit": true}"#] {
            let d = parse(bare.as_bytes()).unwrap_or_else(|e| panic!("{bare}: {e}"));
            assert!(d.quit && d.sample.is_none(), "{bare}");
        }
        // Half a sample is still an error, quit or not.
        for half in [
            r#"{"quit": true, "gripper": "open"}"#,
            r#"{"quit": true, "linear_m_per_s": [0, 0, 0]}"#,
            r#"{"quit": false}"#,
            r#"{"seq": 2}"#,
        ] {
            assert!(parse(half.as_bytes()).is_err(), "{half}");
        }
        for (text, names) in [
            (r#"{"linear_m_per_s": [0, 0, 0]}"#, "gripper"),
            (r#"{"linear_m_per_s": [0, 0], "gripper": "open"}"#, "3"),
            (
                r#"{"linear_m_per_s": [0, 0, 0], "gripper": "shut"}"#,
                "shut",
            ),
            (r#"{"linear": [0, 0, 0], "gripper": "open"}"#, "linear"),
            (r#"{"linear_m_per_s": ["a", 0, 0], "gripper": "open"}"#, "a"),
            ("not json", "expected"),
        ] {
            let why = parse(text.as_bytes()).unwrap_err();
            assert!(why.contains(names), "{text}: {why}");
        }
        assert_eq!(parse(&[0xff, 0xfe]).unwrap_err(), "not UTF-8 text");
    }

    /// Polls `device` until it gives input (the reader thread is in between), at most 5 s.
    fn next_input(device: &mut UdpInput, world: &World) -> Option<HumanInput> {
        let started = Instant::now();
        while started.elapsed() < Duration::from_secs(5) {
            let view = DeviceView {
                now: Duration::from_secs(1),
                world,
                arm_twist: Twist::ZERO,
                offer: None,
            };
            if let Some(input) = device.poll(&view) {
                return Some(input);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        None
    }

    #[test]
    fn datagrams_become_input_late_ones_are_dropped_and_quit_ends_it() {
        let world = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
        // A free port: bound, read and released (another process could take it in between).
        let addr = UdpSocket::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap();
        let mut device = UdpInput::open(addr).unwrap();
        let sender = UdpSocket::bind("127.0.0.1:0").unwrap();
        let send = |text: &str| {
            sender.send_to(text.as_bytes(), addr).unwrap();
        };
        send(r#"{"seq": 5, "linear_m_per_s": [0.1, 0, 0], "gripper": "open"}"#);
        let input = next_input(&mut device, &world).expect("the datagram arrives");
        assert_eq!(input.t, Duration::from_secs(1), "stamped when polled");
        assert_eq!(input.twist.linear_m_per_s, Vector3::new(0.1, 0.0, 0.0));
        assert_eq!(input.gripper, Gripper::Open);
        assert!(!InputDevice::<World>::finished(&device));

        // Broken, late and repeated datagrams change nothing; the next good one comes through.
        send("{\"linear_m_per_s\": [1, 1, 1]}");
        send(r#"{"seq": 4, "linear_m_per_s": [0, 0.2, 0], "gripper": "open"}"#);
        send(r#"{"seq": 5, "linear_m_per_s": [0, 0.2, 0], "gripper": "open"}"#);
        send(r#"{"seq": 6, "linear_m_per_s": [0, 0, 0.03], "gripper": "closed", "quit": true}"#);
        let input = next_input(&mut device, &world).expect("the good datagram arrives");
        assert_eq!(input.twist.linear_m_per_s, Vector3::new(0.0, 0.0, 0.03));
        assert_eq!(input.gripper, Gripper::Closed);
        assert!(
            InputDevice::<World>::finished(&device),
            "quit ends the session"
        );
        assert_eq!(device.dropped(), (1, 2));
        // A bare quit after a sample leaves the sample as the last input.
        send(r#"{"seq": 7, "linear_m_per_s": [0.02, 0, 0], "gripper": "open"}"#);
        send(r#"{"seq": 8, "quit": true}"#);
        let input = next_input(&mut device, &world).expect("the sample before the quit");
        assert_eq!(input.twist.linear_m_per_s, Vector3::new(0.02, 0.0, 0.0));
    }

    #[test]
    fn an_address_in_use_is_named() {
        let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
        let addr = taken.local_addr().unwrap();
        let e = UdpInput::open(addr).unwrap_err();
        assert!(
            format!("{e:#}").contains(&format!("--user udp:{addr}")),
            "{e:#}"
        );
    }
}
