//! The team over zenoh, between hosts: key expressions isolated per run, sessions that listen
//! where the OS lets them and say where, and the bytes of a neighbour message.
//!
//! Every key of run `R` starts with `tt/R/v<FORMAT_VERSION>/`: two runs never see each
//! other, and a process built for another message format subscribes to other keys instead of
//! misreading bytes. Robot `i`'s inbox is `tt/R/v1/robot/i/inbox`; a neighbour puts a message
//! there, tagged with its kind (see [`encode_message`]).

mod bytes;
mod session;

pub use bytes::{decode_message, encode_message};
pub use session::{ZenohEndpoints, listening_on, open_session};

use crate::RunName;
use tracking::RobotId;

/// The version of the bytes on zenoh; part of every key.
pub const FORMAT_VERSION: u32 = 1;

/// The key prefix of run `run`.
pub fn run_prefix(run: &RunName) -> String {
    format!("tt/{run}/v{FORMAT_VERSION}")
}

/// Robot `robot`'s inbox in run `run`: where its neighbours put their messages.
pub fn inbox_key(run: &RunName, robot: RobotId) -> String {
    format!("{}/robot/{robot}/inbox", run_prefix(run))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_isolated_per_run_and_format() {
        let a = RunName::new("a").unwrap();
        let ab = RunName::new("a_b").unwrap();
        assert_eq!(inbox_key(&a, 3), "tt/a/v1/robot/3/inbox");
        assert!(!inbox_key(&ab, 3).starts_with(&run_prefix(&a)));
    }
}
