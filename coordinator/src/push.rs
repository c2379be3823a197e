//! `coordinator push`: sends a weights bundle to a running team and reports what it did.
//!
//! The coordinator publishes the bundle on the run's weights service, then watches the run's
//! actions (as a second subscriber beside world-sim) until the outcome is known: every robot
//! decided with the new version (the switch), or some robot rejected it (the old weights stay
//! in use). Robots validate the bytes themselves and world-sim switches the whole team at one
//! step boundary; the coordinator only delivers and observes. The publisher lives until the
//! outcome is known, so no robot misses the bundle.
//!
//! A team spread over hosts is reached on the zenoh network too: the bundle is also put on
//! the run's weights key, and the actions of the other hosts' robots are read off the run's
//! action key.

use iceoryx2::port::update_connections::UpdateConnections;
use models::signing::TeamKey;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use tracking::ActionReport;
pub use tracking::rollout::PushOutcome;
use tracking::rollout::{PushedWeights, holding, next_version, push_outcome};
use wire::zenoh::{Mailbox, action_key, encode_slice, weights_key};
use wire::{
    COORDINATOR_NODE, Ipc, Message, RunName, SliceMessage, Topic, WireAction, WireError,
    open_topic, open_weights, run_is_active,
};
use zenoh::Wait;

/// How often the coordinator looks at the team's actions while it waits.
const POLL: Duration = Duration::from_millis(5);

/// Why a push could not be delivered.
#[derive(Debug, thiserror::Error)]
pub enum PushError {
    #[error(transparent)]
    Wire(#[from] WireError),
    #[error("no run named `{0}` is active (is the team running?)")]
    NoRun(String),
    #[error("the team of run `{run}` acted no step within {waited:?}")]
    NoActions { run: String, waited: Duration },
    #[error(
        "no outcome within {waited:?}: {holding} of {robots} robots hold version {version}, none rejected it"
    )]
    Timeout {
        version: u32,
        holding: usize,
        robots: usize,
        waited: Duration,
    },
    #[error("the bundle is {0} bytes, more than the wire carries (4 GiB)")]
    TooLarge(usize),
}

fn port(what: &str, e: impl std::fmt::Debug) -> PushError {
    PushError::Wire(wire::iceoryx(what, e))
}

/// The latest action of every robot seen so far.
struct TeamView {
    subscriber: iceoryx2::port::subscriber::Subscriber<Ipc, WireAction, ()>,
    /// The actions of the robots on other hosts, when the team spans hosts.
    network: Option<Mailbox>,
    run_id: u64,
    latest: BTreeMap<u32, ActionReport>,
}

impl TeamView {
    /// Watches `run`'s actions on `node`'s host and, with `network`, on zenoh.
    fn open(
        node: &iceoryx2::node::Node<Ipc>,
        run: &RunName,
        network: Option<&zenoh::Session>,
    ) -> Result<TeamView, PushError> {
        Ok(TeamView {
            subscriber: open_topic(node, run, Topic::ACTION)?
                .subscriber_builder()
                .create()
                .map_err(|e| port("subscribe to actions", e))?,
            network: network
                .map(|session| Mailbox::new(session, &action_key(run), ACTION_QUEUE))
                .transpose()?,
            run_id: run.id(),
            latest: BTreeMap::new(),
        })
    }

    /// Waits up to `timeout` for the first actions of the team.
    fn wait_for_actions(&mut self, run: &RunName, timeout: Duration) -> Result<(), PushError> {
        let start = Instant::now();
        while self.latest.is_empty() {
            if start.elapsed() >= timeout {
                return Err(PushError::NoActions {
                    run: run.to_string(),
                    waited: timeout,
                });
            }
            std::thread::sleep(POLL);
            self.drain()?;
        }
        Ok(())
    }

    fn drain(&mut self) -> Result<(), PushError> {
        while let Some(sample) = self
            .subscriber
            .receive()
            .map_err(|e| port("receive actions", e))?
        {
            if let Ok(a) = ActionReport::from_payload(&sample, self.run_id) {
                self.see(a);
            }
        }
        let mut arrived = Vec::new();
        if let Some(mailbox) = &self.network {
            mailbox.take(&mut arrived);
        }
        for bytes in arrived {
            if let Ok(a) = wire::zenoh::decode::<ActionReport>(&bytes.to_bytes(), self.run_id) {
                self.see(a);
            }
        }
        Ok(())
    }

    fn see(&mut self, a: ActionReport) {
        let newer = self
            .latest
            .get(&a.robot)
            .is_none_or(|old| a.step >= old.step);
        if newer {
            self.latest.insert(a.robot, a);
        }
    }
}

/// Puts the bundle on the run's weights key once a robot of another host subscribes to it;
/// the publisher is kept until the outcome is known.
fn put_weights(
    session: &zenoh::Session,
    run: &RunName,
    payload: Vec<u8>,
) -> Result<zenoh::pubsub::Publisher<'static>, PushError> {
    let zenoh_error = |what: &str, e: zenoh::Error| {
        PushError::Wire(WireError::Zenoh {
            what: what.to_owned(),
            detail: e.to_string(),
        })
    };
    let publisher = session
        .declare_publisher(weights_key(run))
        .wait()
        .map_err(|e| zenoh_error("declare the weights publisher", e))?;
    let start = Instant::now();
    while !publisher
        .matching_status()
        .wait()
        .is_ok_and(|s| s.matching())
    {
        if start.elapsed() >= MATCH_WAIT {
            tracing::warn!(%run, "no robot of another host subscribes to the weights");
            break;
        }
        std::thread::sleep(POLL);
    }
    publisher
        .put(payload)
        .wait()
        .map_err(|e| zenoh_error("put the weights", e))?;
    Ok(publisher)
}

/// How often a push puts its bundle on the network again while robots do not hold it.
const REPUT: Duration = Duration::from_millis(500);

/// How long a push waits for a subscriber of another host to be known.
const MATCH_WAIT: Duration = Duration::from_secs(2);

/// Actions queued at most between two looks.
const ACTION_QUEUE: usize = 4096;

/// A bundle to push into a running team.
pub struct Push<'a> {
    pub run: &'a RunName,
    pub bundle: &'a [u8],
    /// The version to announce (default: one above the newest the team uses or holds).
    pub version: Option<u32>,
    /// The team key to sign the bundle with; a team given its public half rejects an
    /// unsigned bundle.
    pub key: Option<&'a TeamKey>,
    /// The step from which the team switches, for a team on a team clock (no world-sim to
    /// announce the switch): a future slot.
    pub switch_at: Option<u64>,
    /// How long to wait for the outcome.
    pub timeout: Duration,
    /// The zenoh session that reaches the team's other hosts, if it spans hosts.
    pub network: Option<&'a zenoh::Session>,
}

/// Pushes `push.bundle` into the team and waits for the outcome: the step from which every
/// robot uses it, or the robots that rejected it.
pub fn push(push: &Push<'_>) -> Result<PushOutcome, PushError> {
    let Push {
        run,
        bundle: bytes,
        version,
        key,
        switch_at,
        timeout,
        network,
    } = *push;
    let on_network = || {
        network
            .is_some_and(|session| wire::zenoh::members(session, run).is_ok_and(|m| !m.is_empty()))
    };
    if !run_is_active(run)? && !on_network() {
        return Err(PushError::NoRun(run.to_string()));
    }
    // zenoh counts a bundle's bytes in 32 bits.
    u32::try_from(bytes.len()).map_err(|_| PushError::TooLarge(bytes.len()))?;
    let node = run.node(COORDINATOR_NODE)?;
    let mut team = TeamView::open(&node, run, network)?;
    let start = Instant::now();
    team.wait_for_actions(run, timeout)?;
    let mut pushed = PushedWeights {
        version: version.unwrap_or_else(|| next_version(team.latest.values())),
        bytes: bytes.to_vec(),
        signature: None,
        switch_at,
    };
    pushed.signature = key.map(|k| k.sign(&pushed.signed_message()));
    let version = pushed.version;
    let (header, values) = pushed.to_parts(run.id());
    let publisher = wire::publish_weights(&open_weights(&node, run)?, header, &values)?;
    let network_payload = network.map(|_| encode_slice(&pushed, run.id()));
    let network_publisher = match (network, &network_payload) {
        (Some(session), Some(payload)) => Some(put_weights(session, run, payload.clone())?),
        _ => None,
    };
    tracing::info!(%run, version, bytes = bytes.len(), "weights pushed");
    let mut put_at = Instant::now();
    loop {
        std::thread::sleep(POLL);
        team.drain()?;
        if let Some(outcome) = push_outcome(version, team.latest.values()) {
            return Ok(outcome);
        }
        // Let subscribers that connected after the send (a respawned robot) have it too.
        if let Err(e) = publisher.update_connections() {
            tracing::debug!("weights publisher connections: {e:?}");
        }
        // Over zenoh the same: a session learns of the other hosts' subscribers one by one,
        // so a put made once the first was known misses those it learns of later. A robot
        // that holds the version already takes it again without loading it.
        if let (Some(publisher), Some(payload)) = (&network_publisher, &network_payload)
            && put_at.elapsed() >= REPUT
        {
            put_at = Instant::now();
            if let Err(e) = publisher.put(payload.clone()).wait() {
                tracing::debug!("weights put again: {e}");
            }
        }
        if start.elapsed() >= timeout {
            return Err(PushError::Timeout {
                version,
                holding: holding(version, team.latest.values()),
                robots: team.latest.len(),
                waited: timeout,
            });
        }
    }
}
