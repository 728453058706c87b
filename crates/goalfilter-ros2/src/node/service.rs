//! Services on both wires. On Zenoh, as `rmw_zenoh` maps them: a server is a queryable whose
//! requests wait for the control loop, a client sends a query and finds the answer later. On
//! DDS, as [`super::dds_service`] maps them. Either way, a call is numbered when it is sent
//! and its answer (or its failure) comes back with that number.

use std::marker::PhantomData;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use zenoh::Wait as _;
use zenoh::bytes::ZBytes;
use zenoh::liveliness::LivelinessToken;

use super::dds_service::{DdsClient, DdsRequestId, DdsServer};
use super::zenoh_link::{ZenohLink, zerr};
use super::{Inbox, Link, Node, Troubles};
use crate::cdr::CdrWriter;
use crate::error::{Result, Ros2Error};
use crate::msgs::Message;
use crate::wire::{self, EntityKind};

impl Node {
    /// A server of the service `name`, of the service type `service_type` (`pkg/srv/Name`, or
    /// an action's `pkg/action/Name_SendGoal`), whose requests are `Req`.
    ///
    /// # Errors
    /// As [`Node::publisher`].
    pub fn service_server<Req: Message + Send + 'static>(
        &mut self,
        name: &str,
        service_type: &'static str,
        depth: u32,
    ) -> Result<ServiceServer<Req>> {
        Self::check(name, service_type)?;
        let inbox = Arc::new(Inbox::new(depth as usize));
        let side = match &mut self.link {
            Link::Zenoh(z) => {
                let key = ZenohLink::key(&self.cfg, name, service_type)?;
                let (_, declared) = z.announce(
                    &self.cfg,
                    EntityKind::ServiceServer,
                    (name, service_type),
                    depth,
                )?;
                let sink = Arc::clone(&inbox);
                let queryable = z
                    .session
                    .declare_queryable(key)
                    .callback(move |query| {
                        let request = match query.payload() {
                            Some(p) => Req::decode(&p.to_bytes()),
                            None => Req::decode(&[]),
                        };
                        sink.push(request.map(|r| (r, ReplyTo::Zenoh(query))));
                    })
                    .wait()
                    .map_err(zerr("declaring a service"))?;
                ServerSide::Zenoh {
                    _queryable: queryable,
                    _token: declared,
                }
            }
            Link::Dds(d) => {
                ServerSide::Dds(Box::new(DdsServer::new(d, name, service_type, depth)?))
            }
        };
        Ok(ServiceServer {
            inbox,
            writer: CdrWriter::with_capacity(64),
            side,
        })
    }

    /// A client of the service `name` of type `service_type`.
    ///
    /// # Errors
    /// As [`Node::publisher`].
    pub fn service_client<Resp: Message + Send + 'static>(
        &mut self,
        name: &str,
        service_type: &'static str,
    ) -> Result<ServiceClient<Resp>> {
        Self::check(name, service_type)?;
        let side = match &mut self.link {
            Link::Zenoh(z) => {
                let key = ZenohLink::key(&self.cfg, name, service_type)?;
                let (token, declared) = z.announce(
                    &self.cfg,
                    EntityKind::ServiceClient,
                    (name, service_type),
                    10,
                )?;
                ClientSide::Zenoh {
                    session: z.session.clone(),
                    key,
                    sender: wire::Sender::of(&token),
                    _token: declared,
                }
            }
            Link::Dds(d) => ClientSide::Dds(Box::new(DdsClient::new(d, name, service_type)?)),
        };
        Ok(ServiceClient {
            side,
            writer: CdrWriter::with_capacity(64),
            answers: Arc::new(Inbox::new(16)),
            calls: 0,
            _m: PhantomData,
        })
    }
}

/// Where a request came from, so that its reply finds its way back.
enum ReplyTo {
    Zenoh(zenoh::query::Query),
    Dds(DdsRequestId),
}

enum ServerSide {
    Zenoh {
        _queryable: zenoh::query::Queryable<()>,
        _token: LivelinessToken,
    },
    Dds(Box<DdsServer>),
}

/// Serves one service: requests wait until [`ServiceServer::take`], and are answered with
/// [`ServiceServer::reply`].
pub struct ServiceServer<Req> {
    inbox: Arc<Inbox<(Req, ReplyTo)>>,
    writer: CdrWriter,
    side: ServerSide,
}

impl<Req> std::fmt::Debug for ServiceServer<Req> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServiceServer").finish_non_exhaustive()
    }
}

/// A request taken from a [`ServiceServer`], to be answered.
pub struct Request<Req> {
    /// What was asked.
    pub request: Req,
    reply_to: ReplyTo,
}

impl<Req> std::fmt::Debug for Request<Req> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Request").finish_non_exhaustive()
    }
}

impl<Req: Message> ServiceServer<Req> {
    fn pull(&self) {
        if let ServerSide::Dds(d) = &self.side {
            d.pull_into(&self.inbox, ReplyTo::Dds);
        }
    }

    /// The oldest request waiting, if any.
    pub fn take(&self) -> Option<Request<Req>> {
        self.pull();
        self.inbox
            .take()
            .map(|(request, reply_to)| Request { request, reply_to })
    }

    /// Answers `request` with `response`. On Zenoh the reply carries the request's attachment
    /// back, as `rmw_zenoh`'s clients match replies by its sequence number; on DDS it names
    /// the request as the service mapping does.
    ///
    /// # Errors
    /// [`Ros2Error::Zenoh`] or [`Ros2Error::Dds`] when the reply cannot be sent.
    pub fn reply<Resp: Message>(&mut self, request: Request<Req>, response: &Resp) -> Result<()> {
        let payload = response.encode(&mut self.writer);
        match (request.reply_to, &self.side) {
            (ReplyTo::Zenoh(q), _) => {
                let reply = q.reply(q.key_expr().clone(), payload.to_vec());
                let reply = match q.attachment() {
                    Some(a) => reply.attachment(a.clone()),
                    None => reply,
                };
                reply.wait().map_err(zerr("replying"))
            }
            (ReplyTo::Dds(id), ServerSide::Dds(d)) => d.reply(id, payload, crate::unix_ns()),
            (ReplyTo::Dds(_), ServerSide::Zenoh { .. }) => Err(Ros2Error::Dds(
                "a DDS request cannot be answered on Zenoh".into(),
            )),
        }
    }

    /// What went wrong so far.
    pub fn troubles(&self) -> Troubles {
        self.pull();
        self.inbox.troubles()
    }
}

/// A call in flight on Zenoh. Zenoh drops a query's callback when the query is over; if no
/// reply came by then, no server answered within the timeout, and that is a failure of the
/// call.
struct CallWatch<Resp> {
    sink: Arc<Inbox<(u64, Resp)>>,
    key: String,
    timeout: Duration,
    answered: AtomicBool,
}

impl<Resp> Drop for CallWatch<Resp> {
    fn drop(&mut self) {
        if !self.answered.load(Ordering::Relaxed) {
            self.sink.push(Err(Ros2Error::NoAnswer {
                service: self.key.clone(),
                timeout: self.timeout,
            }));
        }
    }
}

enum ClientSide {
    Zenoh {
        session: zenoh::Session,
        key: String,
        sender: wire::Sender,
        _token: LivelinessToken,
    },
    Dds(Box<DdsClient>),
}

/// Calls one service without waiting: [`ServiceClient::call`] sends and numbers the call, and
/// the answers arrive for [`ServiceClient::answer`] with their call's number (or a failure,
/// when no server answers in time).
pub struct ServiceClient<Resp> {
    side: ClientSide,
    writer: CdrWriter,
    answers: Arc<Inbox<(u64, Resp)>>,
    /// Calls made so far.
    calls: u64,
    _m: PhantomData<fn() -> Resp>,
}

impl<Resp> std::fmt::Debug for ServiceClient<Resp> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServiceClient")
            .field("calls", &self.calls)
            .finish_non_exhaustive()
    }
}

impl<Resp: Message + Send + 'static> ServiceClient<Resp> {
    /// Sends `request`; its answer (or, after `timeout` without one, a failure) arrives later,
    /// with the number this returns (1 for the first call).
    ///
    /// # Errors
    /// [`Ros2Error::Zenoh`] or [`Ros2Error::Dds`] when the request cannot be sent.
    pub fn call<Req: Message>(
        &mut self,
        request: &Req,
        now_unix_ns: i64,
        timeout: Duration,
    ) -> Result<u64> {
        self.calls += 1;
        let number = self.calls;
        let payload = request.encode(&mut self.writer);
        match &mut self.side {
            ClientSide::Zenoh {
                session,
                key,
                sender,
                ..
            } => {
                let attachment = sender.next(now_unix_ns);
                let watch = CallWatch {
                    sink: Arc::clone(&self.answers),
                    key: key.clone(),
                    timeout,
                    answered: AtomicBool::new(false),
                };
                session
                    .get(key.as_str())
                    .payload(payload.to_vec())
                    .attachment(ZBytes::from(attachment.to_bytes().to_vec()))
                    .timeout(timeout)
                    .callback(move |reply| {
                        watch.answered.store(true, Ordering::Relaxed);
                        match reply.result() {
                            Ok(sample) => watch.sink.push(
                                Resp::decode(&sample.payload().to_bytes())
                                    .map(|answer| (number, answer)),
                            ),
                            Err(e) => watch.sink.push(Err(Ros2Error::Zenoh(format!(
                                "{}: {}",
                                watch.key,
                                e.payload().try_to_string().unwrap_or_default()
                            )))),
                        }
                    })
                    .wait()
                    .map_err(zerr("calling a service"))?;
            }
            ClientSide::Dds(d) => d.call(number, payload, now_unix_ns, timeout, &self.answers)?,
        }
        Ok(number)
    }

    fn pull(&self) {
        if let ClientSide::Dds(d) = &self.side {
            d.pull_into(&self.answers);
        }
    }

    /// The oldest answer waiting, and the number of the call it answers.
    pub fn answer(&self) -> Option<(u64, Resp)> {
        self.pull();
        self.answers.take()
    }

    /// Calls that failed (no server, a timeout, an answer that did not decode), and the first
    /// reason.
    pub fn failures(&self) -> (u64, Option<String>) {
        self.pull();
        let s = self.answers.lock();
        (s.bad, s.first_bad.clone())
    }
}
