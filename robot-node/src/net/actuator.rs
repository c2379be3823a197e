//! Actions to world-sim on another host: one put on the run's action key.

use crate::actuator::{Actuator, ActuatorError};
use tracking::ActionReport;
use wire::RunName;
use wire::zenoh::{action_key, encode};
use wire::zenoh_error;
use zenoh::Wait;
use zenoh::pubsub::Publisher;

pub struct ZenohActuator {
    run_id: u64,
    publisher: Publisher<'static>,
}

impl ZenohActuator {
    pub(crate) fn new(
        session: &zenoh::Session,
        run: &RunName,
    ) -> Result<ZenohActuator, ActuatorError> {
        let publisher = session
            .declare_publisher(action_key(run))
            .wait()
            .map_err(|e| zenoh_error("declare the action publisher", e))?;
        Ok(ZenohActuator {
            run_id: run.id(),
            publisher,
        })
    }
}

impl Actuator for ZenohActuator {
    fn act(&mut self, r: &ActionReport) -> Result<(), ActuatorError> {
        self.publisher
            .put(encode(r, self.run_id).0)
            .wait()
            .map_err(|e| zenoh_error("put the action", e).into())
    }
}
