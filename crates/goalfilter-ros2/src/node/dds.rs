//! ROS 2 over DDS, as ROS's DDS middlewares (`rmw_fastrtps_cpp`, the default, and
//! `rmw_cyclonedds_cpp`) map it, on `rustdds`: a topic `/a/b` is the DDS topic `rt/a/b`, a
//! service `/s` the pair `rq/sRequest` and `rr/sReply`, a type `pkg/msg/Name` the DDS type
//! `pkg::msg::dds_::Name_`. The payloads are the very bytes the Zenoh side sends: DDS writes
//! the 4-byte encapsulation header itself, so it is taken off before a write and put back
//! after a read, and the same codecs serve both wires.
//!
//! Readers are pulled, not pushed: `rustdds` keeps what arrived in its own cache (filled on its
//! own thread), and a subscription's `take` reads that cache without waiting.

use std::net::IpAddr;
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use rustdds::no_key::{self, DeserializedCacheChange};
use rustdds::{
    DomainParticipant, DomainParticipantBuilder, QosPolicies, QosPolicyBuilder, RTPSEntity as _,
    RepresentationIdentifier, Timestamp, TopicKind, policy,
};

use super::Inbox;
use crate::error::{Result, Ros2Error};
use crate::types::dds_name;
use crate::wire::qualify;

/// How a node on DDS reaches the others.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct DdsConfig {
    /// The addresses of the interfaces DDS may use: discovery's multicast is joined and sent
    /// on these only, and only these are advertised to peers. Empty (the default): every
    /// interface, as ROS 2's middlewares do. `[127.0.0.1]` keeps DDS on this machine, and as
    /// Linux's loopback carries no multicast, sends none: nodes on this host then find each
    /// other by unicast to the well-known discovery ports.
    pub interfaces: Vec<IpAddr>,
    /// How services carry a request's identity, which depends on the middleware the other
    /// nodes run.
    pub services: ServiceMapping,
}

impl DdsConfig {
    /// DDS on 127.0.0.1 only, with `services`: this machine's nodes, and no multicast (for
    /// tests, benchmarks and trying things out).
    pub fn loopback(services: ServiceMapping) -> Self {
        Self {
            interfaces: vec![std::net::Ipv4Addr::LOCALHOST.into()],
            services,
        }
    }
}

/// How a service request and its reply are matched on DDS: the middlewares differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ServiceMapping {
    /// `rmw_fastrtps_cpp`, ROS 2's default: the request is identified by its DDS sample's
    /// own identity (writer and sequence number), and the reply names that identity in its
    /// related-sample-identity parameter (RPC over DDS's "enhanced" mapping).
    #[default]
    FastDds,
    /// `rmw_cyclonedds_cpp`: a 16-byte header before the request's fields (the client's id
    /// and the call's sequence number), which the reply carries back before its own.
    CycloneDds,
}

impl ServiceMapping {
    /// Its name in configuration files: `fastdds` or `cyclonedds`.
    pub fn name(self) -> &'static str {
        match self {
            Self::FastDds => "fastdds",
            Self::CycloneDds => "cyclonedds",
        }
    }

    /// The mapping called `name` (as [`ServiceMapping::name`] writes it).
    pub fn from_name(name: &str) -> Option<Self> {
        [Self::FastDds, Self::CycloneDds]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

/// The DDS topic a ROS topic's samples travel on: `/servo_node/delta_twist_cmds` →
/// `rt/servo_node/delta_twist_cmds`.
pub fn topic_name(name: &str) -> String {
    format!("rt{}", qualify(name))
}

/// The DDS topics a ROS service's requests and replies travel on.
pub fn service_topic_names(name: &str) -> (String, String) {
    let q = qualify(name);
    (format!("rq{q}Request"), format!("rr{q}Reply"))
}

/// The DDS types of a service's request and reply: `control_msgs/action/GripperCommand_SendGoal`
/// → `control_msgs::action::dds_::GripperCommand_SendGoal_Request_` and `…_Response_`.
pub fn service_type_names(service_type: &str) -> (String, String) {
    (
        dds_name(&format!("{service_type}_Request")),
        dds_name(&format!("{service_type}_Response")),
    )
}

pub(crate) fn derr(what: &str) -> impl Fn(String) -> Ros2Error + '_ {
    move |e| Ros2Error::Dds(format!("{what}: {e}"))
}

/// A serialized message without its encapsulation header, as DDS carries it.
#[derive(Debug, Clone)]
pub(crate) struct Payload(rustdds::bytes::Bytes);

impl Payload {
    /// From a whole payload (header and fields), as a message's `encode` writes it.
    fn from_whole(whole: &[u8]) -> Self {
        Self(rustdds::bytes::Bytes::copy_from_slice(
            whole.get(ENCAPSULATION.len()..).unwrap_or_default(),
        ))
    }

    /// Header and fields again, as a message's `decode` reads them.
    pub(crate) fn to_whole(&self, encoding: RepresentationIdentifier) -> Vec<u8> {
        let mut whole = Vec::with_capacity(ENCAPSULATION.len() + self.0.len());
        whole.extend_from_slice(&encapsulation(encoding));
        whole.extend_from_slice(&self.0);
        whole
    }
}

/// The header of a little-endian plain-CDR payload, which is what the codecs write.
const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

fn encapsulation(encoding: RepresentationIdentifier) -> [u8; 4] {
    if encoding == RepresentationIdentifier::CDR_BE {
        [0x00, 0x00, 0x00, 0x00]
    } else {
        ENCAPSULATION
    }
}

/// A payload and how it was encoded, as read.
#[derive(Debug, Clone)]
pub(crate) struct Received {
    pub(crate) payload: Payload,
    pub(crate) encoding: RepresentationIdentifier,
}

impl Received {
    pub(crate) fn whole(&self) -> Vec<u8> {
        self.payload.to_whole(self.encoding)
    }
}

/// Passes payloads through: the codecs are the messages' own.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PassThrough;

impl no_key::SerializerAdapter<Payload> for PassThrough {
    type Error = std::convert::Infallible;

    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }

    fn to_bytes(value: &Payload) -> std::result::Result<rustdds::bytes::Bytes, Self::Error> {
        Ok(value.0.clone())
    }
}

impl no_key::DeserializerAdapter<Received> for PassThrough {
    type Error = std::convert::Infallible;
    type Decoded = Received;

    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[
            RepresentationIdentifier::CDR_LE,
            RepresentationIdentifier::CDR_BE,
        ]
    }

    fn transform_decoded(decoded: Received) -> Received {
        decoded
    }
}

impl no_key::DefaultDecoder<Received> for PassThrough {
    type Decoder = PassThrough;
    const DECODER: Self::Decoder = PassThrough;
}

impl<'de> no_key::Decode<'de, Received> for PassThrough {
    type Error = std::convert::Infallible;

    fn decode_bytes(
        self,
        input_bytes: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> std::result::Result<Received, Self::Error> {
        Ok(Received {
            payload: Payload(rustdds::bytes::Bytes::copy_from_slice(input_bytes)),
            encoding,
        })
    }
}

pub(crate) type Writer = no_key::DataWriter<Payload, PassThrough>;
pub(crate) type Reader = no_key::SimpleDataReader<Received, PassThrough>;

/// ROS 2's default quality of service for topics and services: reliable, volatile, keep the
/// last `depth`.
pub fn reliable(depth: u32) -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(policy::Reliability::Reliable {
            max_blocking_time: rustdds::Duration::from_millis(100),
        })
        .durability(policy::Durability::Volatile)
        .history(policy::History::KeepLast {
            depth: i32::try_from(depth.max(1)).unwrap_or(i32::MAX),
        })
        .build()
}

/// What the bridge's subscriptions ask for: best effort, so that they match reliable and
/// best-effort publishers alike (a reliable reader would not hear a best-effort sensor), and
/// the newest sample matters more than a resent old one.
pub fn best_effort(depth: u32) -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(policy::Reliability::BestEffort)
        .durability(policy::Durability::Volatile)
        .history(policy::History::KeepLast {
            depth: i32::try_from(depth.max(1)).unwrap_or(i32::MAX),
        })
        .build()
}

/// A node's DDS participant, with one publisher and one subscriber for all its endpoints.
pub(crate) struct DdsNode {
    participant: DomainParticipant,
    publisher: rustdds::Publisher,
    subscriber: rustdds::Subscriber,
    pub(crate) services: ServiceMapping,
    /// When [`DdsNode::connected`] last looked, and what it found.
    last_look: Mutex<Option<(Instant, bool)>>,
}

impl DdsNode {
    pub(crate) fn open(domain: u32, cfg: &DdsConfig) -> Result<Self> {
        let domain =
            u16::try_from(domain)
                .ok()
                .filter(|d| *d <= 232)
                .ok_or(Ros2Error::OutOfRange {
                    field: "domain",
                    value: domain.to_string(),
                    expected: "a ROS domain from 0 to 232",
                })?;
        let mut builder = DomainParticipantBuilder::new(domain);
        if !cfg.interfaces.is_empty() {
            builder = builder.with_only_networks(cfg.interfaces.iter().copied());
        }
        let participant = builder
            .build()
            .map_err(|e| derr("creating the DDS participant")(e.to_string()))?;
        let qos = QosPolicyBuilder::new().build();
        let publisher = participant
            .create_publisher(&qos)
            .map_err(|e| derr("creating a DDS publisher")(e.to_string()))?;
        let subscriber = participant
            .create_subscriber(&qos)
            .map_err(|e| derr("creating a DDS subscriber")(e.to_string()))?;
        Ok(Self {
            participant,
            publisher,
            subscriber,
            services: cfg.services,
            last_look: Mutex::new(None),
        })
    }

    /// Whether another participant's endpoint is known now (looked up at most every 100 ms:
    /// the discovery database is behind a lock the DDS thread takes too).
    pub(crate) fn connected(&self) -> bool {
        let mut last = self
            .last_look
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        if let Some((at, seen)) = *last
            && at.elapsed() < Duration::from_millis(100)
        {
            return seen;
        }
        let ours = self.participant.guid().prefix;
        let seen = self
            .participant
            .discovered_writers()
            .iter()
            .any(|w| w.writer_proxy.remote_writer_guid.prefix != ours)
            || self
                .participant
                .discovered_readers()
                .iter()
                .any(|r| r.reader_proxy.remote_reader_guid.prefix != ours);
        *last = Some((Instant::now(), seen));
        seen
    }

    fn topic(&self, name: &str, type_name: &str, qos: &QosPolicies) -> Result<rustdds::Topic> {
        self.participant
            .create_topic(name.to_owned(), type_name.to_owned(), qos, TopicKind::NoKey)
            .map_err(|e| derr(name)(e.to_string()))
    }

    pub(crate) fn writer(&self, name: &str, type_name: &str, qos: &QosPolicies) -> Result<Writer> {
        let topic = self.topic(name, type_name, qos)?;
        self.publisher
            .create_datawriter_no_key::<Payload, PassThrough>(&topic, Some(qos.clone()))
            .map_err(|e| derr(name)(e.to_string()))
    }

    pub(crate) fn reader(&self, name: &str, type_name: &str, qos: &QosPolicies) -> Result<Reader> {
        let topic = self.topic(name, type_name, qos)?;
        self.subscriber
            .create_simple_datareader_no_key::<Received, PassThrough>(&topic, Some(qos.clone()))
            .map_err(|e| derr(name)(e.to_string()))
    }
}

/// The DDS form of a time in nanoseconds since the Unix epoch (seconds and 2⁻³² fractions).
pub(crate) fn timestamp(unix_ns: i64) -> Timestamp {
    let ns = u64::try_from(unix_ns).unwrap_or(0);
    let seconds = ns / 1_000_000_000;
    let fraction = ((ns % 1_000_000_000) << 32) / 1_000_000_000;
    Timestamp::from_ticks((seconds << 32) | fraction)
}

/// Writes whole payloads (as the codecs produce them) to one DDS topic.
pub(crate) struct DdsWriter {
    pub(crate) writer: Writer,
    pub(crate) topic: String,
}

impl DdsWriter {
    pub(crate) fn write(
        &self,
        whole: &[u8],
        options: rustdds::WriteOptionsBuilder,
        now_unix_ns: i64,
    ) -> Result<rustdds::SampleIdentity> {
        let options = options.source_timestamp(timestamp(now_unix_ns)).build();
        self.writer
            .write_with_options(Payload::from_whole(whole), options)
            .map_err(|e| derr(&self.topic)(e.to_string()))
    }
}

/// At most this many samples are moved from DDS's cache at one pull, so that a flood cannot
/// hold the control loop.
const PULL_MAX: usize = 256;

/// Reads samples of one DDS topic.
pub(crate) struct DdsReader {
    reader: Mutex<Reader>,
    pub(crate) topic: String,
}

impl DdsReader {
    pub(crate) fn new(reader: Reader, topic: String) -> Self {
        Self {
            reader: Mutex::new(reader),
            topic,
        }
    }

    /// The oldest sample waiting, if any; never waits. A read that fails is given as an error.
    pub(crate) fn take(&self) -> Option<Result<DeserializedCacheChange<Received>>> {
        let reader = self.reader.lock().unwrap_or_else(PoisonError::into_inner);
        reader.drain_read_notifications();
        match reader.try_take_one() {
            Ok(Some(sample)) => Some(Ok(sample)),
            Ok(None) => None,
            Err(e) => Some(Err(derr(&self.topic)(e.to_string()))),
        }
    }

    /// Moves what waits (up to [`PULL_MAX`]) into `inbox`, decoded by `decode`.
    pub(crate) fn pull_into<M>(&self, inbox: &Inbox<M>, decode: fn(&[u8]) -> Result<M>) {
        for _ in 0..PULL_MAX {
            let Some(sample) = self.take() else { break };
            inbox.push(sample.and_then(|s| decode(&s.sample.whole())));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_ros_dds_mapping() {
        assert_eq!(
            topic_name("/servo_node/delta_twist_cmds"),
            "rt/servo_node/delta_twist_cmds"
        );
        assert_eq!(topic_name("tf"), "rt/tf");
        assert_eq!(
            service_topic_names("/gripper/gripper_cmd/_action/send_goal"),
            (
                "rq/gripper/gripper_cmd/_action/send_goalRequest".to_owned(),
                "rr/gripper/gripper_cmd/_action/send_goalReply".to_owned()
            )
        );
        assert_eq!(
            service_type_names("control_msgs/action/GripperCommand_SendGoal"),
            (
                "control_msgs::action::dds_::GripperCommand_SendGoal_Request_".to_owned(),
                "control_msgs::action::dds_::GripperCommand_SendGoal_Response_".to_owned()
            )
        );
    }

    #[test]
    fn payloads_lose_and_regain_their_header() {
        let whole = [0x00, 0x01, 0x00, 0x00, 7, 0, 0, 0];
        let p = Payload::from_whole(&whole);
        assert_eq!(&p.0[..], &[7, 0, 0, 0]);
        assert_eq!(p.to_whole(RepresentationIdentifier::CDR_LE), whole);
        assert_eq!(
            p.to_whole(RepresentationIdentifier::CDR_BE)[..4],
            [0, 0, 0, 0]
        );
        assert!(Payload::from_whole(&[0x00]).0.is_empty());
    }

    #[test]
    fn timestamps_are_seconds_and_fractions() {
        let t = timestamp(1_500_000_000);
        assert_eq!(t.to_ticks() >> 32, 1);
        assert_eq!(t.to_ticks() & 0xffff_ffff, 1 << 31);
        assert_eq!(timestamp(-5).to_ticks(), 0);
    }

    #[test]
    fn mappings_are_named() {
        for m in [ServiceMapping::FastDds, ServiceMapping::CycloneDds] {
            assert_eq!(ServiceMapping::from_name(m.name()), Some(m));
        }
        assert_eq!(ServiceMapping::from_name("connext"), None);
    }
}
