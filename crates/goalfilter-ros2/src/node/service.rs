//! Services over Zenoh queries, as `rmw_zenoh` maps them: a server is a queryable whose
//! requests wait for the control loop, a client sends a query and finds the answer later.

use std::marker::PhantomData;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use zenoh::Wait as _;
use zenoh::bytes::ZBytes;
use zenoh::liveliness::LivelinessToken;

use super::{Inbox, Node, Troubles, zerr};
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
        let key = self.key(name, service_type)?;
        let (_, declared) = self.announce(EntityKind::ServiceServer, name, service_type, depth)?;
        let inbox = Arc::new(Inbox::new(depth as usize));
        let sink = Arc::clone(&inbox);
        let queryable = self
            .session
            .declare_queryable(key)
            .callback(move |query| {
                let request = match query.payload() {
                    Some(p) => Req::decode(&p.to_bytes()),
                    None => Req::decode(&[]),
                };
                sink.push(request.map(|r| (r, query)));
            })
            .wait()
            .map_err(zerr("declaring a service"))?;
        Ok(ServiceServer {
            inbox,
            writer: CdrWriter::with_capacity(64),
            _queryable: queryable,
            _token: declared,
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
        let key = self.key(name, service_type)?;
        let (token, declared) = self.announce(EntityKind::ServiceClient, name, service_type, 10)?;
        Ok(ServiceClient {
            session: self.session.clone(),
            key,
            writer: CdrWriter::with_capacity(64),
            sender: wire::Sender::of(&token),
            answers: Arc::new(Inbox::new(16)),
            calls: 0,
            _token: declared,
            _m: PhantomData,
        })
    }
}

/// Serves one service: requests wait until [`ServiceServer::take`], and are answered with
/// [`ServiceServer::reply`].
pub struct ServiceServer<Req> {
    inbox: Arc<Inbox<(Req, zenoh::query::Query)>>,
    writer: CdrWriter,
    _queryable: zenoh::query::Queryable<()>,
    _token: LivelinessToken,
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
    query: zenoh::query::Query,
}

impl<Req> std::fmt::Debug for Request<Req> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Request").finish_non_exhaustive()
    }
}

impl<Req> ServiceServer<Req> {
    /// The oldest request waiting, if any.
    pub fn take(&self) -> Option<Request<Req>> {
        self.inbox
            .take()
            .map(|(request, query)| Request { request, query })
    }

    /// Answers `request` with `response`; the reply carries the request's attachment back, as
    /// `rmw_zenoh`'s clients match replies by its sequence number.
    ///
    /// # Errors
    /// [`Ros2Error::Zenoh`] when the reply cannot be sent.
    pub fn reply<Resp: Message>(&mut self, request: Request<Req>, response: &Resp) -> Result<()> {
        let payload = response.encode(&mut self.writer).to_vec();
        let q = request.query;
        let reply = q.reply(q.key_expr().clone(), payload);
        let reply = match q.attachment() {
            Some(a) => reply.attachment(a.clone()),
            None => reply,
        };
        reply.wait().map_err(zerr("replying"))
    }

    /// What went wrong so far.
    pub fn troubles(&self) -> Troubles {
        self.inbox.troubles()
    }
}

/// A call in flight. Zenoh drops a query's callback when the query is over; if no reply came
/// by then, no server answered within the timeout, and that is a failure of the call.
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

/// Calls one service without waiting: [`ServiceClient::call`] sends and numbers the call, and
/// the answers arrive for [`ServiceClient::answer`] with their call's number (or a failure,
/// when no server answers in time).
pub struct ServiceClient<Resp> {
    session: zenoh::Session,
    key: String,
    writer: CdrWriter,
    sender: wire::Sender,
    answers: Arc<Inbox<(u64, Resp)>>,
    /// Calls made so far.
    calls: u64,
    _token: LivelinessToken,
    _m: PhantomData<fn() -> Resp>,
}

impl<Resp> std::fmt::Debug for ServiceClient<Resp> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServiceClient")
            .field("key", &self.key)
            .finish_non_exhaustive()
    }
}

impl<Resp: Message + Send + 'static> ServiceClient<Resp> {
    /// Sends `request`; its answer (or, after `timeout` without one, a failure) arrives later,
    /// with the number this returns (1 for the first call).
    ///
    /// # Errors
    /// [`Ros2Error::Zenoh`] when the query cannot be sent.
    pub fn call<Req: Message>(
        &mut self,
        request: &Req,
        now_unix_ns: i64,
        timeout: Duration,
    ) -> Result<u64> {
        self.calls += 1;
        let number = self.calls;
        let attachment = self.sender.next(now_unix_ns);
        let payload = request.encode(&mut self.writer).to_vec();
        let watch = CallWatch {
            sink: Arc::clone(&self.answers),
            key: self.key.clone(),
            timeout,
            answered: AtomicBool::new(false),
        };
        self.session
            .get(&self.key)
            .payload(payload)
            .attachment(ZBytes::from(attachment.to_bytes().to_vec()))
            .timeout(timeout)
            .callback(move |reply| {
                watch.answered.store(true, Ordering::Relaxed);
                match reply.result() {
                    Ok(sample) => watch.sink.push(
                        Resp::decode(&sample.payload().to_bytes()).map(|answer| (number, answer)),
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
        Ok(number)
    }

    /// The oldest answer waiting, and the number of the call it answers.
    pub fn answer(&self) -> Option<(u64, Resp)> {
        self.answers.take()
    }

    /// Calls that failed (no server, a timeout, an answer that did not decode), and the first
    /// reason.
    pub fn failures(&self) -> (u64, Option<String>) {
        let s = self.answers.lock();
        (s.bad, s.first_bad.clone())
    }
}
