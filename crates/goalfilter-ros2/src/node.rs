//! A ROS 2 node on a Zenoh session, speaking `rmw_zenoh`'s wire: publishers, subscriptions,
//! service servers and clients, each announced with its liveliness token so ROS's tools see
//! it. Samples arrive on Zenoh's threads and wait in a bounded inbox (the oldest dropped when
//! it is full, as a keep-last history does) until the control loop takes them: nothing the
//! loop calls waits for the network.

use std::collections::VecDeque;
use std::marker::PhantomData;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use zenoh::Wait as _;
use zenoh::liveliness::LivelinessToken;

use crate::cdr::CdrWriter;
use crate::error::{Result, Ros2Error};
use crate::msgs::Message;
use crate::wire::{self, EntityKind, TokenIds};

mod service;

pub use service::{Request, ServiceClient, ServiceServer};

/// How a node reaches the others.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ZenohConfig {
    /// `peer` (as `rmw_zenoh`'s nodes), `client`, or `router` (as `rmw_zenohd`).
    pub mode: String,
    /// Endpoints to connect to. Default: `tcp/127.0.0.1:7447`, where `rmw_zenohd` listens.
    pub connect: Vec<String>,
    /// Endpoints to listen on. Default: `tcp/127.0.0.1:0` (any free port on loopback), so
    /// peers that learn of it from the router can connect directly.
    pub listen: Vec<String>,
}

impl Default for ZenohConfig {
    fn default() -> Self {
        Self {
            mode: "peer".into(),
            connect: vec!["tcp/127.0.0.1:7447".into()],
            listen: vec!["tcp/127.0.0.1:0".into()],
        }
    }
}

impl ZenohConfig {
    /// A peer connected to the router at `endpoint`, as `rmw_zenoh`'s nodes are (listening on
    /// a free loopback port for the peers the router tells it of).
    pub fn peer_of(endpoint: &str) -> Self {
        Self {
            connect: vec![endpoint.into()],
            ..Self::default()
        }
    }

    /// A router listening on `endpoint` (what `sim-node --zenoh-router` is).
    pub fn router(endpoint: &str) -> Self {
        Self {
            mode: "router".into(),
            connect: Vec::new(),
            listen: vec![endpoint.into()],
        }
    }

    fn to_zenoh(&self) -> Result<zenoh::Config> {
        let fail = |e: zenoh::Error| Ros2Error::Config(e.to_string());
        let list = |v: &[String]| {
            let quoted: Vec<String> = v.iter().map(|e| format!("\"{e}\"")).collect();
            format!("[{}]", quoted.join(","))
        };
        let mut c = zenoh::Config::default();
        c.insert_json5("mode", &format!("\"{}\"", self.mode))
            .map_err(fail)?;
        // Never multicast: discovery is through the router, as rmw_zenoh's default is.
        c.insert_json5("scouting/multicast/enabled", "false")
            .map_err(fail)?;
        c.insert_json5("connect/endpoints", &list(&self.connect))
            .map_err(fail)?;
        c.insert_json5("listen/endpoints", &list(&self.listen))
            .map_err(fail)?;
        Ok(c)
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
    /// How it reaches the others.
    pub zenoh: ZenohConfig,
}

impl NodeConfig {
    /// A node called `name` in the root namespace of domain 0, reaching the others by `zenoh`.
    pub fn named(name: &str, zenoh: ZenohConfig) -> Self {
        Self {
            name: name.into(),
            namespace: "/".into(),
            domain: 0,
            zenoh,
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

/// A node: a Zenoh session and the tokens that announce it and its endpoints.
pub struct Node {
    session: zenoh::Session,
    cfg: NodeConfig,
    zid: String,
    next_entity: u32,
    _token: LivelinessToken,
}

impl std::fmt::Debug for Node {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Node")
            .field("name", &self.cfg.name)
            .field("zid", &self.zid)
            .finish_non_exhaustive()
    }
}

pub(crate) fn zerr(what: &str) -> impl Fn(zenoh::Error) -> Ros2Error + '_ {
    move |e| Ros2Error::Zenoh(format!("{what}: {e}"))
}

impl Node {
    /// Opens the session and announces the node.
    ///
    /// # Errors
    /// [`Ros2Error::Config`] for a configuration Zenoh refuses (a malformed endpoint),
    /// [`Ros2Error::Zenoh`] when the session cannot open (a listen port taken).
    pub fn open(cfg: NodeConfig) -> Result<Self> {
        let session = zenoh::open(cfg.zenoh.to_zenoh()?)
            .wait()
            .map_err(zerr("opening the Zenoh session"))?;
        let zid = session.zid().to_string();
        let ids = TokenIds {
            zid: zid.clone(),
            node_id: 0,
            entity_id: 0,
        };
        let key = wire::node_token(cfg.domain, &ids, &cfg.namespace, &cfg.name);
        let token = session
            .liveliness()
            .declare_token(key)
            .wait()
            .map_err(zerr("announcing the node"))?;
        Ok(Self {
            session,
            cfg,
            zid,
            next_entity: 1,
            _token: token,
        })
    }

    /// Whether the session is connected to a router or another peer now.
    pub fn connected(&self) -> bool {
        let info = self.session.info();
        info.routers_zid().wait().next().is_some() || info.peers_zid().wait().next().is_some()
    }

    fn announce(
        &mut self,
        kind: EntityKind,
        name: &str,
        type_name: &'static str,
        depth: u32,
    ) -> Result<(String, LivelinessToken)> {
        let ids = TokenIds {
            zid: self.zid.clone(),
            node_id: 0,
            entity_id: self.next_entity,
        };
        self.next_entity += 1;
        let token = wire::endpoint_token(
            self.cfg.domain,
            &ids,
            (&self.cfg.namespace, &self.cfg.name),
            kind,
            (name, type_name),
            depth,
        )
        .ok_or_else(|| Ros2Error::UnknownType(type_name.into()))?;
        let declared = self
            .session
            .liveliness()
            .declare_token(token.clone())
            .wait()
            .map_err(zerr("announcing an endpoint"))?;
        Ok((token, declared))
    }

    fn key(&self, name: &str, type_name: &'static str) -> Result<String> {
        wire::check_name(name).map_err(|problem| Ros2Error::BadName {
            field: "topic or service",
            name: name.to_owned(),
            problem,
        })?;
        wire::data_key(self.cfg.domain, name, type_name)
            .ok_or_else(|| Ros2Error::UnknownType(type_name.into()))
    }

    /// A publisher of `M` on `topic`.
    ///
    /// # Errors
    /// [`Ros2Error::UnknownType`] for a type without a known hash, [`Ros2Error::Zenoh`] when
    /// Zenoh refuses the declaration.
    pub fn publisher<M: Message>(&mut self, topic: &str, depth: u32) -> Result<Publisher<M>> {
        let key = self.key(topic, M::TYPE_NAME)?;
        let (token, declared) = self.announce(EntityKind::Publisher, topic, M::TYPE_NAME, depth)?;
        let publisher = self
            .session
            .declare_publisher(key)
            // Sent at once, not batched: a twist or a stick's position is stale in milliseconds.
            .express(true)
            .wait()
            .map_err(zerr("declaring a publisher"))?;
        Ok(Publisher {
            zenoh: publisher,
            writer: CdrWriter::with_capacity(256),
            sender: wire::Sender::of(&token),
            _token: declared,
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
        let key = self.key(topic, M::TYPE_NAME)?;
        let (_, declared) = self.announce(EntityKind::Subscription, topic, M::TYPE_NAME, depth)?;
        let inbox = Arc::new(Inbox::new(depth as usize));
        let sink = Arc::clone(&inbox);
        let subscriber = self
            .session
            .declare_subscriber(key)
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                sink.push(M::decode(&bytes));
            })
            .wait()
            .map_err(zerr("declaring a subscription"))?;
        Ok(Subscription {
            inbox,
            _subscriber: subscriber,
            _token: declared,
        })
    }
}

/// Samples waiting for the control loop, the newest `capacity` kept, and what failed to decode.
#[derive(Debug)]
pub(crate) struct Inbox<T> {
    state: Mutex<InboxState<T>>,
    capacity: usize,
}

#[derive(Debug)]
pub(crate) struct InboxState<T> {
    pub(crate) items: VecDeque<T>,
    pub(crate) dropped: u64,
    pub(crate) bad: u64,
    pub(crate) first_bad: Option<String>,
}

impl<T> Inbox<T> {
    pub(crate) fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            state: Mutex::new(InboxState {
                items: VecDeque::with_capacity(capacity),
                dropped: 0,
                bad: 0,
                first_bad: None,
            }),
            capacity,
        }
    }

    pub(crate) fn lock(&self) -> MutexGuard<'_, InboxState<T>> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    pub(crate) fn push(&self, item: Result<T>) {
        let mut s = self.lock();
        match item {
            Ok(item) => {
                if s.items.len() == self.capacity {
                    s.items.pop_front();
                    s.dropped += 1;
                }
                s.items.push_back(item);
            }
            Err(e) => {
                s.bad += 1;
                if s.first_bad.is_none() {
                    s.first_bad = Some(e.to_string());
                }
            }
        }
    }

    pub(crate) fn take(&self) -> Option<T> {
        self.lock().items.pop_front()
    }

    pub(crate) fn troubles(&self) -> Troubles {
        let s = self.lock();
        Troubles {
            dropped: s.dropped,
            undecodable: s.bad,
            first_undecodable: s.first_bad.clone(),
        }
    }
}

/// What a subscription has seen go wrong.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Troubles {
    /// Samples dropped because the inbox was full.
    pub dropped: u64,
    /// Samples that did not decode.
    pub undecodable: u64,
    /// The first of those, with its reason.
    pub first_undecodable: Option<String>,
}

/// Publishes `M` on one topic.
pub struct Publisher<M> {
    zenoh: zenoh::pubsub::Publisher<'static>,
    writer: CdrWriter,
    sender: wire::Sender,
    _token: LivelinessToken,
    _m: PhantomData<fn(&M)>,
}

impl<M> std::fmt::Debug for Publisher<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Publisher")
            .field("key", &self.zenoh.key_expr().as_str())
            .finish_non_exhaustive()
    }
}

impl<M: Message> Publisher<M> {
    /// Sends `msg`, stamped `now_unix_ns` in its attachment.
    ///
    /// # Errors
    /// [`Ros2Error::Zenoh`] when the session is closed.
    pub fn publish(&mut self, msg: &M, now_unix_ns: i64) -> Result<()> {
        let attachment = self.sender.next(now_unix_ns);
        let payload = msg.encode(&mut self.writer).to_vec();
        self.zenoh
            .put(payload)
            .attachment(attachment.to_bytes().to_vec())
            .wait()
            .map_err(zerr("publishing"))
    }

    /// The key expression it publishes on.
    pub fn key(&self) -> &str {
        self.zenoh.key_expr().as_str()
    }
}

/// Receives `M` from one topic.
pub struct Subscription<M> {
    inbox: Arc<Inbox<M>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    _token: LivelinessToken,
}

impl<M> std::fmt::Debug for Subscription<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Subscription").finish_non_exhaustive()
    }
}

impl<M> Subscription<M> {
    /// The oldest sample waiting, if any. Never waits.
    pub fn take(&self) -> Option<M> {
        self.inbox.take()
    }

    /// The newest sample waiting, the others dropped.
    pub fn latest(&self) -> Option<M> {
        let mut s = self.inbox.lock();
        let last = s.items.pop_back();
        s.items.clear();
        last
    }

    /// What went wrong so far.
    pub fn troubles(&self) -> Troubles {
        self.inbox.troubles()
    }
}
