//! The node's Zenoh side: a session speaking `rmw_zenoh`'s wire, each node and endpoint
//! announced with its liveliness token so ROS's tools see it. Samples arrive on Zenoh's
//! threads and wait in an [`Inbox`] until the control loop takes them.

use std::sync::Arc;

use zenoh::Wait as _;
use zenoh::liveliness::LivelinessToken;

use super::{Inbox, NodeConfig};
use crate::error::{Result, Ros2Error};
use crate::msgs::Message;
use crate::wire::{self, EntityKind, TokenIds};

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

    /// The router at `endpoint` if `router`, else a peer of it.
    pub fn at(endpoint: &str, router: bool) -> Self {
        if router {
            Self::router(endpoint)
        } else {
            Self::peer_of(endpoint)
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

pub(crate) fn zerr(what: &str) -> impl Fn(zenoh::Error) -> Ros2Error + '_ {
    move |e| Ros2Error::Zenoh(format!("{what}: {e}"))
}

/// A Zenoh session and the token that announces the node in it.
pub(crate) struct ZenohLink {
    pub(crate) session: zenoh::Session,
    zid: String,
    next_entity: u32,
    _token: LivelinessToken,
}

/// What publishes on Zenoh: the publisher, the attachment's sender and its token.
pub(crate) struct ZenohOutlet {
    pub(crate) publisher: zenoh::pubsub::Publisher<'static>,
    pub(crate) sender: wire::Sender,
    _token: LivelinessToken,
}

/// What keeps a Zenoh subscription alive.
pub(crate) struct ZenohFeed {
    _subscriber: zenoh::pubsub::Subscriber<()>,
    _token: LivelinessToken,
}

impl ZenohLink {
    pub(crate) fn open(cfg: &NodeConfig, zenoh: &ZenohConfig) -> Result<Self> {
        let session = zenoh::open(zenoh.to_zenoh()?)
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
            zid,
            next_entity: 1,
            _token: token,
        })
    }

    pub(crate) fn connected(&self) -> bool {
        let info = self.session.info();
        info.routers_zid().wait().next().is_some() || info.peers_zid().wait().next().is_some()
    }

    pub(crate) fn announce(
        &mut self,
        cfg: &NodeConfig,
        kind: EntityKind,
        (name, type_name): (&str, &'static str),
        depth: u32,
    ) -> Result<(String, LivelinessToken)> {
        let ids = TokenIds {
            zid: self.zid.clone(),
            node_id: 0,
            entity_id: self.next_entity,
        };
        self.next_entity += 1;
        let token = wire::endpoint_token(
            cfg.domain,
            &ids,
            (&cfg.namespace, &cfg.name),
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

    pub(crate) fn key(cfg: &NodeConfig, name: &str, type_name: &'static str) -> Result<String> {
        wire::data_key(cfg.domain, name, type_name)
            .ok_or_else(|| Ros2Error::UnknownType(type_name.into()))
    }

    pub(crate) fn publisher(
        &mut self,
        cfg: &NodeConfig,
        topic: &str,
        type_name: &'static str,
        depth: u32,
    ) -> Result<ZenohOutlet> {
        let key = Self::key(cfg, topic, type_name)?;
        let (token, declared) =
            self.announce(cfg, EntityKind::Publisher, (topic, type_name), depth)?;
        let publisher = self
            .session
            .declare_publisher(key)
            // Sent at once, not batched: a twist or a stick's position is stale in milliseconds.
            .express(true)
            .wait()
            .map_err(zerr("declaring a publisher"))?;
        Ok(ZenohOutlet {
            publisher,
            sender: wire::Sender::of(&token),
            _token: declared,
        })
    }

    pub(crate) fn subscription<M: Message + Send + 'static>(
        &mut self,
        cfg: &NodeConfig,
        topic: &str,
        depth: u32,
        inbox: &Arc<Inbox<M>>,
    ) -> Result<ZenohFeed> {
        let key = Self::key(cfg, topic, M::TYPE_NAME)?;
        let (_, declared) =
            self.announce(cfg, EntityKind::Subscription, (topic, M::TYPE_NAME), depth)?;
        let sink = Arc::clone(inbox);
        let subscriber = self
            .session
            .declare_subscriber(key)
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                sink.push(M::decode(&bytes));
            })
            .wait()
            .map_err(zerr("declaring a subscription"))?;
        Ok(ZenohFeed {
            _subscriber: subscriber,
            _token: declared,
        })
    }
}
