//! `rmw_zenoh`'s names for things: the key expression of a topic or service, the liveliness
//! tokens through which `ros2 node list` and `ros2 topic info` see a node and its endpoints,
//! the quality-of-service string in those tokens, and the attachment every sample carries
//! (sequence number, source time, source GID). All pure functions; [`crate::node`] puts them
//! on a Zenoh session.

use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use crate::types::{dds_name, rihs01};

/// What an endpoint is, as a liveliness token says it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntityKind {
    /// A node.
    Node,
    /// A publisher.
    Publisher,
    /// A subscription.
    Subscription,
    /// A service server.
    ServiceServer,
    /// A service client.
    ServiceClient,
}

impl EntityKind {
    fn code(self) -> &'static str {
        match self {
            Self::Node => "NN",
            Self::Publisher => "MP",
            Self::Subscription => "MS",
            Self::ServiceServer => "SS",
            Self::ServiceClient => "SC",
        }
    }
}

/// `/a/b` → `%a%b` (how tokens write a name, whose slashes would be key separators).
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// Whether `name` is a topic or service name ROS accepts (ROS 2's "Topic and Service name
/// design"): tokens of ASCII letters, digits and underscores, none starting with a digit,
/// separated by single slashes, optionally one leading slash, no trailing one. Anything else —
/// spaces, `*`, `$`, `#`, `?` — could not be a ROS name, and some would be Zenoh wildcards.
///
/// # Errors
/// What is wrong, in words.
pub fn check_name(name: &str) -> Result<(), String> {
    let body = name.strip_prefix('/').unwrap_or(name);
    if body.is_empty() {
        return Err("expected a ROS name such as /servo_node/delta_twist_cmds".into());
    }
    for token in body.split('/') {
        let Some(first) = token.chars().next() else {
            return Err("empty token (a double or trailing slash)".into());
        };
        if first.is_ascii_digit() {
            return Err(format!("the token {token:?} starts with a digit"));
        }
        if let Some(c) = token
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
        {
            return Err(format!(
                "{c:?} is not allowed (letters, digits, underscores and slashes only)"
            ));
        }
    }
    Ok(())
}

/// A fully qualified ROS name (`/servo_node/delta_twist_cmds`) from a name as given: relative
/// names are taken from the root.
pub fn qualify(name: &str) -> String {
    if name.starts_with('/') {
        name.to_owned()
    } else {
        format!("/{name}")
    }
}

/// The key a topic's or service's samples go on: `<domain>/<name>/<dds type>/<hash>`, or `None`
/// for a type whose hash the bridge does not know.
pub fn data_key(domain: u32, name: &str, type_name: &str) -> Option<String> {
    let hash = rihs01(type_name)?;
    Some(format!(
        "{domain}/{}/{}/{hash}",
        qualify(name).trim_start_matches('/'),
        dds_name(type_name)
    ))
}

/// The liveliness-token quality of service of a reliable, volatile, keep-last endpoint of
/// `depth` (every field but the depth is the default, and so empty).
pub fn qos(depth: u32) -> String {
    format!("::,{depth}:,:,:,,")
}

/// Who a token speaks for: the session, the node's id in it and the endpoint's id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TokenIds {
    /// The Zenoh session's id, in hex.
    pub zid: String,
    /// The node's id in the session.
    pub node_id: u32,
    /// The endpoint's id in the session (0 for the node itself).
    pub entity_id: u32,
}

/// A node's liveliness token: `@ros2_lv/<domain>/<zid>/<nid>/<eid>/NN/%/<ns>/<node>`.
pub fn node_token(domain: u32, ids: &TokenIds, namespace: &str, node: &str) -> String {
    let ns = if namespace == "/" || namespace.is_empty() {
        "%".to_owned()
    } else {
        mangle(&qualify(namespace))
    };
    format!(
        "@ros2_lv/{domain}/{}/{}/{}/{}/%/{ns}/{node}",
        ids.zid,
        ids.node_id,
        ids.entity_id,
        EntityKind::Node.code()
    )
}

/// An endpoint's token: the node's, with its kind, and then the mangled topic or service name,
/// its DDS type, its hash and its quality of service. `None` for an unknown type.
pub fn endpoint_token(
    domain: u32,
    ids: &TokenIds,
    (namespace, node): (&str, &str),
    kind: EntityKind,
    (name, type_name): (&str, &str),
    depth: u32,
) -> Option<String> {
    let base =
        node_token(domain, ids, namespace, node).replacen("/NN/", &format!("/{}/", kind.code()), 1);
    Some(format!(
        "{base}/{}/{}/{}/{}",
        mangle(&qualify(name)),
        dds_name(type_name),
        rihs01(type_name)?,
        qos(depth)
    ))
}

/// An endpoint's GID: the first 16 bytes of the SHA-256 of its token (`rmw_zenoh` hashes the
/// token too, with XXH3; a GID only has to be unique, and nothing matches on its bytes).
pub fn gid(token: &str) -> [u8; 16] {
    let digest = Sha256::digest(token.as_bytes());
    let mut out = [0u8; 16];
    out.copy_from_slice(&digest[..16]);
    out
}

/// The attachment of every sample, request and reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// The endpoint's own count of what it sent.
    pub sequence_number: i64,
    /// When it was sent, ns since the Unix epoch.
    pub source_timestamp_ns: i64,
    /// The sender's GID.
    pub source_gid: [u8; 16],
}

/// An endpoint's count of what it sent, and its GID: what each attachment it sends says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sender {
    /// Samples or requests sent so far.
    pub sequence: i64,
    /// The endpoint's GID.
    pub gid: [u8; 16],
}

impl Sender {
    /// One for the endpoint whose liveliness token is `token`.
    pub fn of(token: &str) -> Self {
        Self {
            sequence: 0,
            gid: gid(token),
        }
    }

    /// The attachment of the next thing sent at `now_unix_ns`.
    pub fn next(&mut self, now_unix_ns: i64) -> Attachment {
        self.sequence += 1;
        Attachment {
            sequence_number: self.sequence,
            source_timestamp_ns: now_unix_ns,
            source_gid: self.gid,
        }
    }
}

/// The attachment's size on the wire.
pub const ATTACHMENT_BYTES: usize = 33;

impl Attachment {
    /// The bytes as `rmw_zenoh` writes them (Zenoh's serialisation: two little-endian `i64`s,
    /// then the GID as a byte array with its length, 16, as a one-byte varint).
    pub fn to_bytes(&self) -> [u8; ATTACHMENT_BYTES] {
        let mut out = [0u8; ATTACHMENT_BYTES];
        out[..8].copy_from_slice(&self.sequence_number.to_le_bytes());
        out[8..16].copy_from_slice(&self.source_timestamp_ns.to_le_bytes());
        out[16] = 16;
        out[17..].copy_from_slice(&self.source_gid);
        out
    }

    /// An attachment from its bytes; `None` when they are not one.
    pub fn from_bytes(b: &[u8]) -> Option<Self> {
        if b.len() != ATTACHMENT_BYTES || b[16] != 16 {
            return None;
        }
        let mut gid = [0u8; 16];
        gid.copy_from_slice(&b[17..]);
        Some(Self {
            sequence_number: i64::from_le_bytes(b[..8].try_into().ok()?),
            source_timestamp_ns: i64::from_le_bytes(b[8..16].try_into().ok()?),
            source_gid: gid,
        })
    }
}

/// A GID in hex, for messages.
pub fn hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        let _ = write!(s, "{b:02x}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWIST_HASH: &str =
        "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64";

    #[test]
    fn names_are_checked_as_ros_checks_them() {
        for good in [
            "/servo_node/delta_twist_cmds",
            "joy",
            "/gripper_controller/gripper_cmd/_action/send_goal",
            "/arm_1/tf",
        ] {
            assert_eq!(check_name(good), Ok(()), "{good}");
        }
        for (bad, why) in [
            ("", "expected a ROS name"),
            ("/", "expected a ROS name"),
            ("/a//b", "empty token"),
            ("/a/", "empty token"),
            ("/2arm/tf", "starts with a digit"),
            ("/a b", "' '"),
            ("/tf/*", "'*'"),
            ("/tf/**", "'*'"),
            ("/x$y", "'$'"),
        ] {
            let err = check_name(bad).unwrap_err();
            assert!(err.contains(why), "{bad:?}: {err}");
        }
    }

    #[test]
    fn keys_and_tokens_are_the_ones_rmw_zenoh_declares() {
        assert_eq!(
            data_key(0, "/cmd_vel", "geometry_msgs/msg/TwistStamped").unwrap(),
            format!("0/cmd_vel/geometry_msgs::msg::dds_::TwistStamped_/{TWIST_HASH}")
        );
        // A subscription token as `ros2 topic echo` on Jazzy declares it (its QoS aside).
        let ids = TokenIds {
            zid: "943f9ebc32acd3e072bfda12ce8c7ed2".into(),
            node_id: 0,
            entity_id: 4,
        };
        assert_eq!(
            endpoint_token(
                0,
                &ids,
                ("/", "_ros2cli_31"),
                EntityKind::Subscription,
                ("cmd_vel", "geometry_msgs/msg/TwistStamped"),
                10
            )
            .unwrap(),
            format!(
                "@ros2_lv/0/943f9ebc32acd3e072bfda12ce8c7ed2/0/4/MS/%/%/_ros2cli_31/%cmd_vel/\
                 geometry_msgs::msg::dds_::TwistStamped_/{TWIST_HASH}/::,10:,:,:,,"
            )
        );
        let node = TokenIds {
            entity_id: 0,
            ..ids
        };
        assert_eq!(
            node_token(0, &node, "/", "_ros2cli_31"),
            "@ros2_lv/0/943f9ebc32acd3e072bfda12ce8c7ed2/0/0/NN/%/%/_ros2cli_31"
        );
        assert_eq!(data_key(0, "x", "nobody/msg/Knows"), None);
    }

    #[test]
    fn attachments_round_trip_in_33_bytes() {
        let a = Attachment {
            sequence_number: 7,
            source_timestamp_ns: 0x0102_0304_0506_0708,
            source_gid: [0xab; 16],
        };
        let b = a.to_bytes();
        assert_eq!(&b[..8], &7i64.to_le_bytes());
        assert_eq!(b[16], 0x10);
        assert_eq!(Attachment::from_bytes(&b), Some(a));
        assert_eq!(Attachment::from_bytes(&b[..32]), None);
    }
}
