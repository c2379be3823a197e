//! Names in rmw_zenoh's ROS 2 graph: the data key of a topic, the liveliness token by which
//! `ros2 node list` and `ros2 topic list` see a node and its topics, the entity's GID, and
//! the attachment every sample carries (ros2/rmw_zenoh, `docs/design.md` and
//! `liveliness_utils.cpp`, which non-ROS applications are told to copy exactly).

use super::RosMessage;

/// Where liveliness tokens live.
pub const ADMIN_SPACE: &str = "@ros2_lv";

/// The QoS in a token of an endpoint with rclcpp's default profile (`QoS(10)`: reliable,
/// volatile, keep last 10): rmw_zenoh writes only what differs from its own defaults
/// (depth 42), fields `:`-separated, parts `,`-separated.
pub const DEFAULT_QOS: &str = "::,10:,:,:,,";

/// A node's place in the graph: its domain, namespace (`/` or `/robot_3`) and name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NodeName {
    pub domain: u32,
    pub namespace: String,
    pub name: String,
}

impl NodeName {
    /// The fully qualified name of `topic`: itself if absolute (`/diagnostics`), else under
    /// the node's namespace (`pose` -> `/robot_3/pose`).
    pub fn resolve(&self, topic: &str) -> String {
        match topic.strip_prefix('/') {
            Some(_) => topic.to_owned(),
            None => format!("{}/{topic}", self.namespace.trim_end_matches('/')),
        }
    }

    /// The node's fully qualified name, as `ros2 node list` prints it.
    pub fn fully_qualified(&self) -> String {
        self.resolve(&self.name)
    }
}

/// What an entity of the graph is, as its token says.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EntityKind {
    Node,
    Publisher,
    Subscription,
}

impl EntityKind {
    fn code(self) -> &'static str {
        match self {
            EntityKind::Node => "NN",
            EntityKind::Publisher => "MP",
            EntityKind::Subscription => "MS",
        }
    }
}

/// The data key of topic `topic` (fully qualified) carrying `M`:
/// `<domain>/<topic without its outer slashes>/<DDS type>/<type hash>`.
pub fn topic_key<M: RosMessage>(domain: u32, topic: &str) -> String {
    format!(
        "{domain}/{}/{}/{}",
        topic.trim_matches('/'),
        M::dds_name(),
        M::HASH
    )
}

/// Every key topic `topic` could be published on, whatever its type: what a subscription
/// listens to, so that a publisher of another type is noticed rather than unheard.
pub fn any_type_key(domain: u32, topic: &str) -> String {
    format!("{domain}/{}/*/*", topic.trim_matches('/'))
}

/// A name inside a token: every `/` written as `%`.
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// The liveliness token of an entity: `@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<kind>/
/// <enclave>/<namespace>/<node>`, and for a publisher or subscription
/// `/<topic>/<type>/<hash>/<qos>`, names mangled.
pub fn token(
    node: &NodeName,
    zid: &str,
    node_id: u64,
    entity_id: u64,
    kind: EntityKind,
    topic: Option<(&str, &str, &str)>,
) -> String {
    let mut token = format!(
        "{ADMIN_SPACE}/{}/{zid}/{node_id}/{entity_id}/{}/%/{}/{}",
        node.domain,
        kind.code(),
        mangle(&node.namespace),
        mangle(&node.name)
    );
    if let Some((topic, type_name, hash)) = topic {
        token += &format!(
            "/{}/{}/{}/{DEFAULT_QOS}",
            mangle(topic),
            mangle(type_name),
            mangle(hash)
        );
    }
    token
}

/// An entity's GID, as rmw_zenoh derives it: the XXH3 128-bit hash of its token, low 64 bits
/// then high, little-endian.
pub fn gid(token: &str) -> [u8; 16] {
    let hash = xxhash_rust::xxh3::xxh3_128(token.as_bytes());
    let mut gid = [0u8; 16];
    gid[..8].copy_from_slice(&(hash as u64).to_le_bytes());
    gid[8..].copy_from_slice(&((hash >> 64) as u64).to_le_bytes());
    gid
}

/// What rmw_zenoh attaches to every sample: the publisher's sequence number, the source
/// timestamp (Unix nanoseconds) and its GID, serialized as zenoh-ext does (two `i64` LE, then
/// the GID as a sequence: its length 16 as one LEB128 byte and the bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Attachment {
    pub sequence: i64,
    pub source_timestamp_ns: i64,
    pub gid: [u8; 16],
}

/// An attachment of another layout.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
#[error("an rmw_zenoh attachment is 33 bytes (sequence, timestamp, GID); this one has {0}")]
pub struct BadAttachment(pub usize);

impl Attachment {
    pub const LEN: usize = 33;

    pub fn encode(&self) -> [u8; Self::LEN] {
        let mut out = [0u8; Self::LEN];
        out[..8].copy_from_slice(&self.sequence.to_le_bytes());
        out[8..16].copy_from_slice(&self.source_timestamp_ns.to_le_bytes());
        out[16] = 16;
        out[17..].copy_from_slice(&self.gid);
        out
    }

    pub fn decode(bytes: &[u8]) -> Result<Attachment, BadAttachment> {
        let bytes: &[u8; Self::LEN] = bytes.try_into().map_err(|_| BadAttachment(bytes.len()))?;
        if bytes[16] != 16 {
            return Err(BadAttachment(bytes.len()));
        }
        let i64_at = |at: usize| i64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
        Ok(Attachment {
            sequence: i64_at(0),
            source_timestamp_ns: i64_at(8),
            gid: bytes[17..].try_into().expect("16 bytes"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::message::{PoseStamped, UInt8};
    use super::*;

    fn robot_3() -> NodeName {
        NodeName {
            domain: 0,
            namespace: "/robot_3".to_owned(),
            name: "target_tracker".to_owned(),
        }
    }

    #[test]
    fn keys_and_tokens_follow_rmw_zenoh() {
        let node = robot_3();
        assert_eq!(node.resolve("pose"), "/robot_3/pose");
        assert_eq!(node.resolve("/diagnostics"), "/diagnostics");
        assert_eq!(node.fully_qualified(), "/robot_3/target_tracker");
        assert_eq!(
            topic_key::<PoseStamped>(0, "/robot_3/pose"),
            "0/robot_3/pose/geometry_msgs::msg::dds_::PoseStamped_/RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
        );
        assert_eq!(
            token(&node, "ab12", 0, 0, EntityKind::Node, None),
            "@ros2_lv/0/ab12/0/0/NN/%/%robot_3/target_tracker"
        );
        let root = NodeName {
            namespace: "/".to_owned(),
            ..node.clone()
        };
        assert_eq!(
            token(
                &root,
                "ab12",
                0,
                4,
                EntityKind::Publisher,
                Some(("/robot_3/primitive", &UInt8::dds_name(), UInt8::HASH))
            ),
            format!(
                "@ros2_lv/0/ab12/0/4/MP/%/%/target_tracker/%robot_3%primitive/std_msgs::msg::dds_::UInt8_/{}/::,10:,:,:,,",
                UInt8::HASH
            )
        );
    }

    #[test]
    fn an_attachment_round_trips_and_bad_ones_are_refused() {
        let a = Attachment {
            sequence: 5,
            source_timestamp_ns: 1_700_000_000_000_000_000,
            gid: gid("@ros2_lv/0/ab12/0/4/MP"),
        };
        let bytes = a.encode();
        assert_eq!(&bytes[..8], &5i64.to_le_bytes());
        assert_eq!(Attachment::decode(&bytes), Ok(a));
        assert_eq!(Attachment::decode(&bytes[..20]), Err(BadAttachment(20)));
        // XXH3-128 of "a" as Python's `xxhash` (the C reference) gives it, low half first.
        assert_eq!(hex::encode(gid("a")), "1f4e961eb632c6e63468f15a70af6fa9");
    }
}
