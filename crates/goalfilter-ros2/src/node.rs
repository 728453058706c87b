//! A ROS 2 node on either of ROS 2's wires: `rmw_zenoh`'s (a Zenoh session, the tested
//! default) or DDS's (`rmw_fastrtps_cpp` and `rmw_cyclonedds_cpp`, ROS 2's default
//! middlewares). Publishers, subscriptions, service servers and clients look the same on both;
//! the messages' bytes are the same on both. Nothing the control loop calls waits for the
//! network: on Zenoh, samples arrive on Zenoh's threads and wait in a bounded inbox; on DDS,
//! `rustdds` keeps them in its cache, and taking one moves what is there into the same inbox.

use std::marker::PhantomData;
use std::sync::Arc;

use zenoh::Wait as _;

use crate::cdr::CdrWriter;
use crate::error::{Result, Ros2Error};
use crate::msgs::Message;
use crate::wire;

pub mod dds;
mod dds_service;
mod inbox;
mod service;
mod zenoh_link;

pub use dds::{DdsConfig, ServiceMapping};
pub(crate) use inbox::Inbox;
pub use inbox::Troubles;
pub use service::{Request, ServiceClient, ServiceServer};
pub use zenoh_link::ZenohConfig;

use dds::{DdsNode, DdsReader, DdsWriter};
use zenoh_link::{ZenohFeed, ZenohLink, ZenohOutlet, zerr};

/// Which wire a node speaks, and how it reaches the others on it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Transport {
    /// `rmw_zenoh`'s (ROS 2 Jazzy and later): through a Zenoh router.
    Zenoh(ZenohConfig),
    /// DDS's, as ROS 2's default middlewares speak it: discovery by multicast on the
    /// interfaces given (or by unicast on this host).
    Dds(DdsConfig),
}

impl From<ZenohConfig> for Transport {
    fn from(z: ZenohConfig) -> Self {
        Self::Zenoh(z)
    }
}

impl From<DdsConfig> for Transport {
    fn from(d: DdsConfig) -> Self {
        Self::Dds(d)
    }
}

/// A node's name, namespace and ROS domain.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeConfig {
    /// The node's name.
    pub name: String,
    /// Its namespace (`/` for none).
    pub namespace: String,
    /// The ROS domain (`ROS_DOMAIN_ID`). Default 0.
    pub domain: u32,
    /// The wire it speaks and how it reaches the others.
    pub transport: Transport,
}

impl NodeConfig {
    /// A node called `name` in the root namespace of domain 0, reaching the others by
    /// `transport`.
    pub fn named(name: &str, transport: impl Into<Transport>) -> Self {
        Self {
            name: name.into(),
            namespace: "/".into(),
            domain: 0,
            transport: transport.into(),
        }
    }
}

/// A Zenoh endpoint on loopback at a port free now (bound, read and released, so another
/// process could take it in between): for tests, benchmarks and routers of one's own.
///
/// # Errors
/// When no port can be bound on 127.0.0.1.
pub fn free_loopback_endpoint() -> std::io::Result<String> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    Ok(format!("tcp/127.0.0.1:{port}"))
}

/// A node: its configuration and its link to the others.
pub struct Node {
    cfg: NodeConfig,
    link: Link,
}

enum Link {
    Zenoh(ZenohLink),
    Dds(DdsNode),
}

impl std::fmt::Debug for Node {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Node")
            .field("name", &self.cfg.name)
            .field("transport", &self.cfg.transport)
            .finish_non_exhaustive()
    }
}

impl Node {
    /// Opens the session (or the DDS participant) and announces the node.
    ///
    /// # Errors
    /// [`Ros2Error::Config`] for a configuration Zenoh refuses (a malformed endpoint),
    /// [`Ros2Error::Zenoh`] when the session cannot open (a listen port taken),
    /// [`Ros2Error::Dds`] when the participant cannot be created, and
    /// [`Ros2Error::OutOfRange`] for a DDS domain above 232.
    pub fn open(cfg: NodeConfig) -> Result<Self> {
        let link = match &cfg.transport {
            Transport::Zenoh(z) => Link::Zenoh(ZenohLink::open(&cfg, z)?),
            Transport::Dds(d) => Link::Dds(DdsNode::open(cfg.domain, d)?),
        };
        Ok(Self { cfg, link })
    }

    /// Whether it reaches another node now: on Zenoh, a router or a peer; on DDS, another
    /// participant's endpoint (which DDS forgets only when the participant's lease ends).
    pub fn connected(&self) -> bool {
        match &self.link {
            Link::Zenoh(z) => z.connected(),
            Link::Dds(d) => d.connected(),
        }
    }

    fn check(name: &str, type_name: &'static str) -> Result<()> {
        wire::check_name(name).map_err(|problem| Ros2Error::BadName {
            field: "topic or service",
            name: name.to_owned(),
            problem,
        })?;
        crate::types::rihs01(type_name)
            .map(drop)
            .ok_or_else(|| Ros2Error::UnknownType(type_name.into()))
    }

    /// A publisher of `M` on `topic`.
    ///
    /// # Errors
    /// [`Ros2Error::BadName`] for a name ROS would refuse, [`Ros2Error::UnknownType`] for a
    /// type without a known hash, [`Ros2Error::Zenoh`] or [`Ros2Error::Dds`] when the
    /// middleware refuses the declaration.
    pub fn publisher<M: Message>(&mut self, topic: &str, depth: u32) -> Result<Publisher<M>> {
        Self::check(topic, M::TYPE_NAME)?;
        let out = match &mut self.link {
            Link::Zenoh(z) => Outlet::Zenoh(z.publisher(&self.cfg, topic, M::TYPE_NAME, depth)?),
            Link::Dds(d) => {
                let name = dds::topic_name(topic);
                let writer = d.writer(
                    &name,
                    &crate::types::dds_name(M::TYPE_NAME),
                    &dds::reliable(depth),
                )?;
                Outlet::Dds(Box::new(DdsWriter {
                    writer,
                    topic: name,
                }))
            }
        };
        Ok(Publisher {
            writer: CdrWriter::with_capacity(256),
            out,
            _m: PhantomData,
        })
    }

    /// A subscription to `M` on `topic` keeping the last `depth` samples.
    ///
    /// # Errors
    /// As [`Node::publisher`].
    pub fn subscription<M: Message + Send + 'static>(
        &mut self,
        topic: &str,
        depth: u32,
    ) -> Result<Subscription<M>> {
        Self::check(topic, M::TYPE_NAME)?;
        let inbox = Arc::new(Inbox::new(depth as usize));
        let feed = match &mut self.link {
            Link::Zenoh(z) => Feed::Zenoh {
                _alive: z.subscription(&self.cfg, topic, depth, &inbox)?,
            },
            Link::Dds(d) => {
                let name = dds::topic_name(topic);
                let reader = d.reader(
                    &name,
                    &crate::types::dds_name(M::TYPE_NAME),
                    &dds::best_effort(depth),
                )?;
                Feed::Dds(Box::new(DdsReader::new(reader, name)))
            }
        };
        Ok(Subscription { inbox, feed })
    }
}

/// Where a publisher's bytes go.
enum Outlet {
    Zenoh(ZenohOutlet),
    Dds(Box<DdsWriter>),
}

/// Publishes `M` on one topic.
pub struct Publisher<M> {
    writer: CdrWriter,
    out: Outlet,
    _m: PhantomData<fn(&M)>,
}

impl<M> std::fmt::Debug for Publisher<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Publisher")
            .field("key", &self.key())
            .finish_non_exhaustive()
    }
}

impl<M> Publisher<M> {
    /// Where it publishes: the Zenoh key expression, or the DDS topic.
    pub fn key(&self) -> &str {
        match &self.out {
            Outlet::Zenoh(z) => z.publisher.key_expr().as_str(),
            Outlet::Dds(d) => &d.topic,
        }
    }
}

impl<M: Message> Publisher<M> {
    /// Sends `msg`, stamped `now_unix_ns` (in the attachment on Zenoh, as the source
    /// timestamp on DDS).
    ///
    /// # Errors
    /// [`Ros2Error::Zenoh`] when the session is closed, [`Ros2Error::Dds`] when the writer
    /// refuses the sample.
    pub fn publish(&mut self, msg: &M, now_unix_ns: i64) -> Result<()> {
        let payload = msg.encode(&mut self.writer);
        match &mut self.out {
            Outlet::Zenoh(z) => {
                let attachment = z.sender.next(now_unix_ns);
                z.publisher
                    .put(payload.to_vec())
                    .attachment(attachment.to_bytes().to_vec())
                    .wait()
                    .map_err(zerr("publishing"))
            }
            Outlet::Dds(d) => d
                .write(payload, rustdds::WriteOptionsBuilder::new(), now_unix_ns)
                .map(drop),
        }
    }
}

/// Where a subscription's samples come from.
enum Feed {
    /// Zenoh's threads push them into the inbox.
    Zenoh { _alive: ZenohFeed },
    /// They wait in `rustdds`'s cache until pulled.
    Dds(Box<DdsReader>),
}

/// Receives `M` from one topic.
pub struct Subscription<M> {
    inbox: Arc<Inbox<M>>,
    feed: Feed,
}

impl<M> std::fmt::Debug for Subscription<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Subscription").finish_non_exhaustive()
    }
}

impl<M: Message> Subscription<M> {
    /// Moves what DDS holds into the inbox (on Zenoh it is there already).
    fn pull(&self) {
        if let Feed::Dds(reader) = &self.feed {
            reader.pull_into(&self.inbox, M::decode);
        }
    }

    /// The oldest sample waiting, if any. Never waits.
    pub fn take(&self) -> Option<M> {
        self.pull();
        self.inbox.take()
    }

    /// The newest sample waiting, the others dropped.
    pub fn latest(&self) -> Option<M> {
        self.pull();
        let mut s = self.inbox.lock();
        let last = s.items.pop_back();
        s.items.clear();
        last
    }

    /// What went wrong so far.
    pub fn troubles(&self) -> Troubles {
        self.pull();
        self.inbox.troubles()
    }
}
