//! Services on DDS: requests on `rq/<name>Request`, replies on `rr/<name>Reply`, every
//! client's replies on the one reply topic, each matched to its call by the request's identity
//! as the middleware of the other side writes it ([`ServiceMapping`]).

use std::hash::{Hash as _, Hasher as _};
use std::sync::{Mutex, PoisonError};
use std::time::{Duration, Instant};

use rustdds::{RTPSEntity as _, SampleIdentity, SequenceNumber, WriteOptionsBuilder};

use super::Inbox;
use super::dds::{self, DdsNode, DdsReader, DdsWriter, ServiceMapping};
use crate::error::{Result, Ros2Error};
use crate::msgs::Message;

/// How many calls may wait for their answers at once; older ones are given up as unanswered.
const PENDING_MAX: usize = 64;

/// The size of `rmw_cyclonedds_cpp`'s request header: the client's 8-byte id, then the call's
/// 8-byte sequence number.
const CYCLONE_HEADER_LEN: usize = 16;

/// Which request a reply answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum DdsRequestId {
    /// The request sample's identity (the `fastdds` mapping).
    Sample(SampleIdentity),
    /// The 16-byte header the request began with (the `cyclonedds` mapping), given back as it
    /// came.
    Header([u8; CYCLONE_HEADER_LEN]),
}

/// The endpoints of one service: a reader and a writer, on the request and reply topics or
/// the other way round.
fn endpoints(
    node: &DdsNode,
    name: &str,
    service_type: &str,
    depth: u32,
    server: bool,
) -> Result<(DdsReader, DdsWriter)> {
    let (rq, rr) = dds::service_topic_names(name);
    let (rq_type, rr_type) = dds::service_type_names(service_type);
    let qos = dds::reliable(depth);
    let ((read, read_type), (write, write_type)) = if server {
        ((rq, rq_type), (rr, rr_type))
    } else {
        ((rr, rr_type), (rq, rq_type))
    };
    let reader = DdsReader::new(node.reader(&read, &read_type, &qos)?, read);
    let writer = DdsWriter {
        writer: node.writer(&write, &write_type, &qos)?,
        topic: write,
    };
    Ok((reader, writer))
}

/// The payload after a Cyclone header, as a whole payload again (header and fields), and the
/// header; `None` when the payload is too short to hold one.
fn split_header(whole: &[u8]) -> Option<([u8; CYCLONE_HEADER_LEN], Vec<u8>)> {
    let header: [u8; CYCLONE_HEADER_LEN] = whole.get(4..4 + CYCLONE_HEADER_LEN)?.try_into().ok()?;
    let mut rest = Vec::with_capacity(whole.len() - CYCLONE_HEADER_LEN);
    rest.extend_from_slice(&whole[..4]);
    rest.extend_from_slice(&whole[4 + CYCLONE_HEADER_LEN..]);
    Some((header, rest))
}

/// A whole payload with a Cyclone header put before its fields. The header is 16 bytes, so
/// every field keeps its CDR alignment.
fn with_header(header: &[u8; CYCLONE_HEADER_LEN], whole: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(whole.len() + CYCLONE_HEADER_LEN);
    out.extend_from_slice(&whole[..4.min(whole.len())]);
    out.extend_from_slice(header);
    out.extend_from_slice(whole.get(4..).unwrap_or_default());
    out
}

fn short(topic: &str) -> Ros2Error {
    Ros2Error::Dds(format!(
        "{topic}: a sample shorter than rmw_cyclonedds_cpp's {CYCLONE_HEADER_LEN}-byte request \
         header (does the other side use the fastdds service mapping?)"
    ))
}

/// Serves one service on DDS.
pub(crate) struct DdsServer {
    requests: DdsReader,
    replies: DdsWriter,
    mapping: ServiceMapping,
}

impl DdsServer {
    pub(crate) fn new(node: &DdsNode, name: &str, service_type: &str, depth: u32) -> Result<Self> {
        let (requests, replies) = endpoints(node, name, service_type, depth, true)?;
        Ok(Self {
            requests,
            replies,
            mapping: node.services,
        })
    }

    /// Moves the requests waiting into `inbox`, each with what its reply must name.
    pub(crate) fn pull_into<Req: Message, T>(
        &self,
        inbox: &Inbox<(Req, T)>,
        wrap: fn(DdsRequestId) -> T,
    ) {
        while let Some(sample) = self.requests.take() {
            let request = sample.and_then(|s| {
                let whole = s.sample.whole();
                match self.mapping {
                    ServiceMapping::FastDds => {
                        let mut id = s.related_sample_identity().unwrap_or(SampleIdentity {
                            writer_guid: s.writer_guid(),
                            sequence_number: s.sequence_number,
                        });
                        // Fast DDS has been seen to name an unknown sequence number here; the
                        // sample's own is the one its client waits for.
                        if id.sequence_number == SequenceNumber::UNKNOWN {
                            id.sequence_number = s.sequence_number;
                        }
                        Ok((Req::decode(&whole)?, DdsRequestId::Sample(id)))
                    }
                    ServiceMapping::CycloneDds => {
                        let (header, rest) =
                            split_header(&whole).ok_or_else(|| short(&self.requests.topic))?;
                        Ok((Req::decode(&rest)?, DdsRequestId::Header(header)))
                    }
                }
            });
            inbox.push(request.map(|(r, id)| (r, wrap(id))));
        }
    }

    /// Sends the reply `whole` (a whole payload) to the request `id`.
    pub(crate) fn reply(&self, id: DdsRequestId, whole: &[u8], now_unix_ns: i64) -> Result<()> {
        match id {
            DdsRequestId::Sample(sample) => self.replies.write(
                whole,
                WriteOptionsBuilder::new().related_sample_identity(sample),
                now_unix_ns,
            ),
            DdsRequestId::Header(header) => self.replies.write(
                &with_header(&header, whole),
                WriteOptionsBuilder::new(),
                now_unix_ns,
            ),
        }
        .map(drop)
    }
}

/// A call waiting for its answer.
#[derive(Debug)]
struct Pending {
    number: u64,
    id: DdsRequestId,
    deadline: Instant,
    timeout: Duration,
}

/// Calls one service on DDS.
pub(crate) struct DdsClient {
    requests: DdsWriter,
    replies: DdsReader,
    mapping: ServiceMapping,
    /// The client's id in Cyclone headers, from its request writer's GUID.
    id: [u8; 8],
    pending: Mutex<Vec<Pending>>,
}

impl DdsClient {
    pub(crate) fn new(node: &DdsNode, name: &str, service_type: &str) -> Result<Self> {
        let (replies, requests) = endpoints(node, name, service_type, 10, false)?;
        // rustdds's GUIDs are random, and so is a hash of one.
        let mut hasher = std::collections::hash_map::DefaultHasher::new();
        requests.writer.guid().hash(&mut hasher);
        let id = hasher.finish().to_le_bytes();
        Ok(Self {
            requests,
            replies,
            mapping: node.services,
            id,
            pending: Mutex::new(Vec::with_capacity(PENDING_MAX)),
        })
    }

    fn pending(&self) -> std::sync::MutexGuard<'_, Vec<Pending>> {
        self.pending.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Sends the request `whole` as call `number`, to be answered within `timeout`.
    pub(crate) fn call<T>(
        &self,
        number: u64,
        whole: &[u8],
        now_unix_ns: i64,
        timeout: Duration,
        answers: &Inbox<(u64, T)>,
    ) -> Result<()> {
        let id = match self.mapping {
            ServiceMapping::FastDds => DdsRequestId::Sample(self.requests.write(
                whole,
                WriteOptionsBuilder::new(),
                now_unix_ns,
            )?),
            ServiceMapping::CycloneDds => {
                let mut header = [0; CYCLONE_HEADER_LEN];
                header[..8].copy_from_slice(&self.id);
                header[8..]
                    .copy_from_slice(&i64::try_from(number).unwrap_or(i64::MAX).to_le_bytes());
                self.requests.write(
                    &with_header(&header, whole),
                    WriteOptionsBuilder::new(),
                    now_unix_ns,
                )?;
                DdsRequestId::Header(header)
            }
        };
        let mut pending = self.pending();
        if pending.len() == PENDING_MAX {
            let oldest = pending.remove(0);
            answers.push(Err(self.unanswered(&oldest)));
        }
        pending.push(Pending {
            number,
            id,
            deadline: Instant::now() + timeout,
            timeout,
        });
        Ok(())
    }

    fn unanswered(&self, p: &Pending) -> Ros2Error {
        Ros2Error::NoAnswer {
            service: self.requests.topic.clone(),
            timeout: p.timeout,
        }
    }

    /// Moves the answers to this client's calls into `answers`, and gives up the calls whose
    /// time is over. Replies to other clients are passed over.
    pub(crate) fn pull_into<Resp: Message>(&self, answers: &Inbox<(u64, Resp)>) {
        let mut pending = self.pending();
        while let Some(sample) = self.replies.take() {
            let sample = match sample {
                Ok(s) => s,
                Err(e) => {
                    answers.push(Err(e));
                    continue;
                }
            };
            let whole = sample.sample.whole();
            let (id, body) = match self.mapping {
                ServiceMapping::FastDds => match sample.related_sample_identity() {
                    Some(sid) => (DdsRequestId::Sample(sid), whole),
                    None => continue,
                },
                ServiceMapping::CycloneDds => match split_header(&whole) {
                    Some((header, rest)) => (DdsRequestId::Header(header), rest),
                    None => continue,
                },
            };
            if let Some(at) = pending.iter().position(|p| p.id == id) {
                let p = pending.remove(at);
                answers.push(Resp::decode(&body).map(|r| (p.number, r)));
            }
        }
        let now = Instant::now();
        pending.retain(|p| {
            let waiting = p.deadline > now;
            if !waiting {
                answers.push(Err(self.unanswered(p)));
            }
            waiting
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cyclone_headers_go_before_the_fields_and_come_off_again() {
        let whole = [0, 1, 0, 0, 9, 8, 7, 6];
        let header = [5; CYCLONE_HEADER_LEN];
        let framed = with_header(&header, &whole);
        assert_eq!(framed.len(), whole.len() + CYCLONE_HEADER_LEN);
        assert_eq!(&framed[..4], &whole[..4]);
        assert_eq!(&framed[4..20], &header);
        let (back, rest) = split_header(&framed).unwrap();
        assert_eq!(back, header);
        assert_eq!(rest, whole);
        assert!(split_header(&whole).is_none());
    }
}
