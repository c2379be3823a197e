//! The team over zenoh, between hosts: key expressions isolated per run, sessions that listen
//! where the OS lets them and say where, who is in a run, a subscription that waits with
//! iceoryx2, and the bytes of every message.
//!
//! Every data key of run `R` starts with `tt/R/v<FORMAT_VERSION>/`: two runs never see each
//! other, and a process built for another message format subscribes to other keys instead of
//! misreading bytes (and is refused by name, see [`announce`]). The keys (`i` a robot id):
//!
//! | key | bytes | from -> to |
//! |---|---|---|
//! | `tt/R/v8/robot/i/inbox` | [`encode_message`] | neighbours on other hosts -> robot i |
//! | `tt/R/v8/robot/i/observation` | [`encode`] of a `tracking::Reading` | world-sim -> robot i |
//! | `tt/R/v8/action` | [`encode`] of a `tracking::ActionReport` | robots on other hosts -> world-sim |
//! | `tt/R/v8/control` | [`encode`] of a `tracking::Control` | world-sim -> robots on other hosts |
//! | `tt/R/v8/weights` | [`encode_slice`] of a `tracking::rollout::PushedWeights` | a coordinator -> robots on other hosts |
//! | `tt/R/v8/robot/i/team-weights` | [`encode_slice`] of a `tracking::rollout::PushedWeights`, queried | robot i -> a robot joining late |
//! | `tt/R/alive/<node>/v8` | liveliness token | every process, while it lives |

mod bytes;
mod mailbox;
mod presence;
mod session;

pub use bytes::{
    decode, decode_message, decode_slice, encode, encode_message, encode_slice, payload_bytes,
};
pub use mailbox::Mailbox;
pub use presence::{Presence, announce, members};
pub use session::{ZenohEndpoints, listening_on, open_router, open_session};

use crate::RunName;
use tracking::RobotId;

/// The version of the bytes on zenoh; part of every key.
pub const FORMAT_VERSION: u32 = 8;

/// The key prefix of run `run`.
pub fn run_prefix(run: &RunName) -> String {
    format!("tt/{run}/v{FORMAT_VERSION}")
}

/// Robot `robot`'s inbox in run `run`: where its neighbours put their messages.
pub fn inbox_key(run: &RunName, robot: RobotId) -> String {
    format!("{}/robot/{robot}/inbox", run_prefix(run))
}

/// Where world-sim puts robot `robot`'s observations.
pub fn observation_key(run: &RunName, robot: RobotId) -> String {
    format!("{}/robot/{robot}/observation", run_prefix(run))
}

/// Where robots on other hosts than world-sim's put their actions.
pub fn action_key(run: &RunName) -> String {
    format!("{}/action", run_prefix(run))
}

/// Where world-sim puts commands to every robot (stop).
pub fn control_key(run: &RunName) -> String {
    format!("{}/control", run_prefix(run))
}

/// Where a coordinator puts weights bundles.
pub fn weights_key(run: &RunName) -> String {
    format!("{}/weights", run_prefix(run))
}

/// Where robot `robot` answers a robot joining late with the bundle the team decides with:
/// a queryable, declared once the robot has switched to a pushed bundle.
pub fn team_weights_key(run: &RunName, robot: RobotId) -> String {
    format!("{}/robot/{robot}/team-weights", run_prefix(run))
}

/// What a robot joining late asks: every teammate's [`team_weights_key`].
pub fn team_weights_query(run: &RunName) -> String {
    format!("{}/robot/*/team-weights", run_prefix(run))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_isolated_per_run_and_format() {
        let a = RunName::new("a").unwrap();
        let ab = RunName::new("a_b").unwrap();
        assert_eq!(inbox_key(&a, 3), "tt/a/v8/robot/3/inbox");
        assert_eq!(observation_key(&a, 3), "tt/a/v8/robot/3/observation");
        for key in [
            inbox_key(&ab, 3),
            observation_key(&ab, 3),
            action_key(&ab),
            control_key(&ab),
            weights_key(&ab),
            team_weights_key(&ab, 3),
            team_weights_query(&ab),
        ] {
            assert!(!key.starts_with(&run_prefix(&a)), "{key}");
        }
        assert_eq!(inbox_key(&a.on_host(2), 3), inbox_key(&a, 3));
    }
}
