//! A process as a ROS 2 participant over zenoh: a node whose publishers and subscriptions
//! speak rmw_zenoh's keys, attachments and liveliness tokens, on the session the team
//! already uses.

use super::RosMessage;
use super::cdr::{self, CdrError};
use super::graph::{self, Attachment, EntityKind, NodeName};
use crate::WireError;
use crate::error::zenoh as zenoh_error;
use std::cell::Cell;
use std::marker::PhantomData;
use std::sync::mpsc::SyncSender;
use zenoh::Wait;
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};

/// The largest payload a subscription copies: far above a robot's pose and detections (a
/// Detection3D is under 500 bytes).
pub const MAX_PAYLOAD: usize = 1 << 20;

/// A ROS 2 node on a zenoh session: `ros2 node list` sees it while it lives.
pub struct Participant {
    session: zenoh::Session,
    node: NodeName,
    zid: String,
    node_id: u64,
    next_entity: Cell<u64>,
    _token: LivelinessToken,
}

impl Participant {
    /// Declares `node` on `session`.
    pub fn join(session: zenoh::Session, node: NodeName) -> Result<Participant, WireError> {
        let zid = session.zid().to_string();
        let node_id = 0;
        let token = graph::token(&node, &zid, node_id, node_id, EntityKind::Node, None);
        let token = declare_token(&session, &token)?;
        Ok(Participant {
            session,
            node,
            zid,
            node_id,
            next_entity: Cell::new(node_id + 1),
            _token: token,
        })
    }

    pub fn node(&self) -> &NodeName {
        &self.node
    }

    /// The session, for the team's own keys beside ROS's.
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }

    /// The token of a new publisher or subscription of `M` on `topic` (fully qualified).
    fn entity_token<M: RosMessage>(&self, kind: EntityKind, topic: &str) -> String {
        let id = self.next_entity.get();
        self.next_entity.set(id + 1);
        let type_name = M::dds_name();
        graph::token(
            &self.node,
            &self.zid,
            self.node_id,
            id,
            kind,
            Some((topic, &type_name, M::HASH)),
        )
    }

    /// A publisher of `M` on `topic` (relative to the node's namespace, or absolute).
    pub fn publisher<M: RosMessage>(&self, topic: &str) -> Result<RosPublisher<M>, WireError> {
        let topic = self.node.resolve(topic);
        let token = self.entity_token::<M>(EntityKind::Publisher, &topic);
        let key = graph::topic_key::<M>(self.node.domain, &topic);
        let publisher = self
            .session
            .declare_publisher(key.clone())
            .wait()
            .map_err(|e| zenoh_error(format!("declare a publisher on `{key}`"), e))?;
        Ok(RosPublisher {
            publisher,
            gid: graph::gid(&token),
            sequence: 0,
            _token: declare_token(&self.session, &token)?,
            _message: PhantomData,
        })
    }

    /// A subscription to `topic` for `M`: every sample on the topic, of any type, goes to
    /// `sink` (so that one of another type is noticed, see [`RosSample::decode`]), unless
    /// `sink` is full: a flooding publisher loses samples, the robot no memory. A payload
    /// past [`MAX_PAYLOAD`] goes on empty (and reads as malformed).
    pub fn subscribe<M: RosMessage>(
        &self,
        topic: &str,
        sink: SyncSender<RosSample>,
    ) -> Result<RosSubscription, WireError> {
        let topic = self.node.resolve(topic);
        let token = self.entity_token::<M>(EntityKind::Subscription, &topic);
        let key = graph::any_type_key(self.node.domain, &topic);
        let named: std::sync::Arc<str> = topic.into();
        let subscriber = self
            .session
            .declare_subscriber(key.clone())
            .callback(move |sample| {
                let payload = match sample.payload().len() <= MAX_PAYLOAD {
                    true => sample.payload().to_bytes().into_owned(),
                    false => Vec::new(),
                };
                let _ = sink.try_send(RosSample {
                    topic: std::sync::Arc::clone(&named),
                    key: sample.key_expr().as_str().to_owned(),
                    payload,
                    attachment: sample.attachment().map(|a| a.to_bytes().into_owned()),
                });
            })
            .wait()
            .map_err(|e| zenoh_error(format!("subscribe to `{key}`"), e))?;
        Ok(RosSubscription {
            _subscriber: subscriber,
            _token: declare_token(&self.session, &token)?,
        })
    }
}

fn declare_token(session: &zenoh::Session, token: &str) -> Result<LivelinessToken, WireError> {
    session
        .liveliness()
        .declare_token(token.to_owned())
        .wait()
        .map_err(|e| zenoh_error(format!("declare the liveliness token `{token}`"), e))
}

/// Publishes `M` as an rmw_zenoh publisher does: CDR, with a sequence number, the source
/// timestamp and the publisher's GID attached.
pub struct RosPublisher<M> {
    publisher: Publisher<'static>,
    gid: [u8; 16],
    sequence: i64,
    _token: LivelinessToken,
    _message: PhantomData<fn(M)>,
}

impl<M: RosMessage> RosPublisher<M> {
    pub fn put(&mut self, message: &M) -> Result<(), WireError> {
        self.sequence += 1;
        let attachment = Attachment {
            sequence: self.sequence,
            source_timestamp_ns: i64::try_from(support::unix_time_ns()).unwrap_or(i64::MAX),
            gid: self.gid,
        };
        self.publisher
            .put(cdr::encode(message))
            .attachment(attachment.encode().to_vec())
            .wait()
            .map_err(|e| zenoh_error(format!("publish on `{}`", self.publisher.key_expr()), e))
    }
}

/// A subscription; dropped, it ends and its token goes.
pub struct RosSubscription {
    _subscriber: Subscriber<()>,
    _token: LivelinessToken,
}

/// One sample received on a subscribed topic, not yet checked.
#[derive(Clone, Debug)]
pub struct RosSample {
    /// The topic subscribed to, fully qualified.
    pub topic: std::sync::Arc<str>,
    pub key: String,
    pub payload: Vec<u8>,
    pub attachment: Option<Vec<u8>>,
}

/// A sample that is not a usable `M`.
#[derive(Debug, thiserror::Error)]
pub enum RosInputError {
    #[error("a publisher of {found} (expected {expected})")]
    WrongType {
        found: String,
        expected: &'static str,
    },
    #[error("type {expected} with hash {found}, not ROS 2 Jazzy's")]
    WrongHash {
        found: String,
        expected: &'static str,
    },
    #[error("malformed CDR: {0}")]
    Cdr(#[from] CdrError),
}

impl RosInputError {
    /// The kind of problem, to say once per topic.
    pub fn kind(&self) -> &'static str {
        match self {
            RosInputError::WrongType { .. } => "samples of another type",
            RosInputError::WrongHash { .. } => "samples of another type hash",
            RosInputError::Cdr(_) => "malformed samples",
        }
    }
}

/// What Humble's rmw_zenoh writes where later distributions put the type hash.
pub const NO_TYPE_HASH: &str = "TypeHashNotSupported";

impl RosSample {
    /// The message, if the sample's key names `M` (Jazzy's hash, or Humble's none) and its
    /// payload is one.
    pub fn decode<M: RosMessage>(&self) -> Result<M, RosInputError> {
        let mut parts = self.key.rsplit('/');
        let hash = parts.next().unwrap_or_default();
        let type_name = parts.next().unwrap_or_default();
        if type_name != M::dds_name() {
            return Err(RosInputError::WrongType {
                found: type_name.to_owned(),
                expected: M::NAME,
            });
        }
        if hash != M::HASH && hash != NO_TYPE_HASH {
            return Err(RosInputError::WrongHash {
                found: hash.to_owned(),
                expected: M::NAME,
            });
        }
        Ok(cdr::decode(&self.payload)?)
    }

    /// The rmw_zenoh attachment, if the sample has a well-formed one.
    pub fn attachment(&self) -> Option<Attachment> {
        Attachment::decode(self.attachment.as_deref()?).ok()
    }
}
