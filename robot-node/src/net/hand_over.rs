//! The team's weights handed over from robot to robot, for a team spread over hosts.
//!
//! A push reaches the robots running when it is sent; a robot that starts later (respawned,
//! or a host that joins) must still decide with the team's bundle. On world-sim's host,
//! world-sim holds it. Across hosts, and without a simulator, the robots hold it themselves:
//! once a robot switches to a pushed bundle it answers queries on its
//! [`team_weights_key`], and a robot joining asks every teammate ([`team_weights_query`])
//! before its first decision and stages the newest bundle it is given. The bundle keeps its
//! signature and switch step, so the joiner validates it as it would any push.

use crate::weights::{PushedWeights, WeightsInbox, WeightsInboxError};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tracking::RobotId;
use wire::RunName;
use wire::zenoh::{decode_slice, encode_slice, team_weights_key, team_weights_query};
use zenoh::Wait;
use zenoh::bytes::ZBytes;
use zenoh::query::{ConsolidationMode, QueryTarget, Queryable};

/// How long a joining robot waits for its teammates' answers; teammates answer at once, so
/// this bounds only a network that drops the query.
const ASK_WAIT: Duration = Duration::from_secs(2);

/// A weights inbox that also answers late joiners with the bundle the team decides with.
pub struct HandOver {
    inner: Box<dyn WeightsInbox>,
    session: zenoh::Session,
    key: String,
    run_id: u64,
    /// The team's bundle as its zenoh bytes, shared with the queryable's callback.
    team: Arc<Mutex<Option<ZBytes>>>,
    /// Declared at the first switch: a team that was never pushed to answers nothing.
    queryable: Option<Queryable<()>>,
}

impl HandOver {
    /// Wraps `inner`, the robot's inbox of pushes, for robot `id` of `run` on `session`.
    pub fn new(
        inner: Box<dyn WeightsInbox>,
        session: zenoh::Session,
        run: &RunName,
        id: RobotId,
    ) -> HandOver {
        HandOver {
            inner,
            session,
            key: team_weights_key(run, id),
            run_id: run.id(),
            team: Arc::new(Mutex::new(None)),
            queryable: None,
        }
    }

    fn declare(&mut self) -> Result<(), zenoh::Error> {
        if self.queryable.is_some() {
            return Ok(());
        }
        let (team, key) = (Arc::clone(&self.team), self.key.clone());
        let queryable = self
            .session
            .declare_queryable(self.key.clone())
            .callback(move |query| {
                let bundle = team.lock().ok().and_then(|t| t.clone());
                if let Some(bytes) = bundle
                    && let Err(e) = query.reply(key.clone(), bytes).wait()
                {
                    tracing::debug!("team weights not handed over: {e}");
                }
            })
            .wait()?;
        self.queryable = Some(queryable);
        Ok(())
    }
}

impl WeightsInbox for HandOver {
    fn poll(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        self.inner.poll()
    }

    fn poll_joining(&mut self) -> Result<Option<PushedWeights>, WeightsInboxError> {
        self.inner.poll_joining()
    }

    fn adopted(&mut self, team: &PushedWeights) {
        self.inner.adopted(team);
        if let Ok(mut held) = self.team.lock() {
            *held = Some(ZBytes::from(encode_slice(team, self.run_id)));
        }
        if let Err(e) = self.declare() {
            tracing::warn!(
                version = team.version,
                "robots joining later will not get the team's weights from this one: {e}"
            );
        }
    }
}

/// The newest bundle any teammate of `run` decides with, asked for by a robot joining it;
/// `None` when no teammate answers (no push yet, or nobody is there).
pub fn ask_team(session: &zenoh::Session, run: &RunName) -> Option<PushedWeights> {
    let replies = match session
        .get(team_weights_query(run))
        .target(QueryTarget::All)
        .consolidation(ConsolidationMode::None)
        .timeout(ASK_WAIT)
        .wait()
    {
        Ok(replies) => replies,
        Err(e) => {
            tracing::warn!("could not ask the team for its weights: {e}");
            return None;
        }
    };
    let mut newest: Option<PushedWeights> = None;
    while let Ok(reply) = replies.recv() {
        let Ok(sample) = reply.result() else {
            continue;
        };
        match decode_slice::<PushedWeights>(&sample.payload().to_bytes(), run.id()) {
            Ok(pushed) if newest.as_ref().is_none_or(|n| pushed.version > n.version) => {
                newest = Some(pushed);
            }
            Ok(_) => {}
            Err(why) => tracing::warn!("team weights from {} ignored: {why}", sample.key_expr()),
        }
    }
    newest
}
