//! The team as a robotics viewer shows it: each step as messages of Foxglove's standard
//! schemas (and two small JSON ones for the Plot panel), written into MCAP records beside the
//! record's own channels and served live over Foxglove's WebSocket protocol ([`LiveView`]).
//!
//! | topic | schema | encoding | one message per |
//! |---|---|---|---|
//! | `/scene` | `foxglove.SceneUpdate` | protobuf | step with its world: area, targets (covered or not), sweeps, links within r_c, robots |
//! | `/coverage` | `tracking.Coverage` | json | step: targets covered, greedy's, the step's and the episode's ratio |
//! | `/latency` | `tracking.Latency` | json | step: team latency, every robot's decision latency |
//! | `/log` | `foxglove.Log` | protobuf | event: robots that missed a step, a rejected bundle, a switch of weights |
//!
//! [`StepView`] builds all of them from a [`StepRecord`], so a record and the live view show
//! the same picture.

mod live;
mod scene;
mod subprotocol;

pub use live::{LiveView, LiveViewError};

/// Where the live view listens unless told otherwise: Foxglove's own default.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:8765";

use crate::StepRecord;
use crate::render::Scene;
use crate::schema;
use foxglove::messages::{Log, SceneUpdate, log::Level};
use foxglove::{Encode, Schema};
use schemars::JsonSchema;
use serde::Serialize;
use std::collections::BTreeMap;

/// A channel of the view.
#[derive(Clone, Debug)]
pub struct ViewChannel {
    pub topic: &'static str,
    pub schema: Schema,
    pub message_encoding: &'static str,
}

/// The view's topics, in channel order ([`channels`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topic {
    Scene = 0,
    Coverage = 1,
    Latency = 2,
    Log = 3,
}

impl Topic {
    pub const ALL: [Topic; 4] = [Topic::Scene, Topic::Coverage, Topic::Latency, Topic::Log];
}

/// The view's channels, indexed by [`Topic`].
pub fn channels() -> Vec<ViewChannel> {
    let [coverage, latency] = json_channels().map(json_channel);
    vec![
        protobuf_channel::<SceneUpdate>("/scene"),
        coverage,
        latency,
        protobuf_channel::<Log>("/log"),
    ]
}

/// The view's JSON channels, `/coverage` and `/latency`: each topic with its schema,
/// generated from its message type.
pub fn json_channels() -> [(&'static str, schemars::Schema); 2] {
    [
        (
            "/coverage",
            schema::of::<CoverageMessage>("tracking.Coverage"),
        ),
        ("/latency", schema::of::<LatencyMessage>("tracking.Latency")),
    ]
}

fn json_channel((topic, schema): (&'static str, schemars::Schema)) -> ViewChannel {
    let name = schema
        .get("title")
        .and_then(|t| t.as_str())
        .unwrap_or_default()
        .to_owned();
    ViewChannel {
        topic,
        schema: Schema::new(name, "jsonschema", json(&schema)),
        message_encoding: "json",
    }
}

fn protobuf_channel<T: Encode>(topic: &'static str) -> ViewChannel {
    ViewChannel {
        topic,
        schema: T::get_schema().expect("foxglove's standard schemas carry their descriptors"),
        message_encoding: "protobuf",
    }
}

/// One message of the view.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewMessage {
    pub topic: Topic,
    /// Nanoseconds since the Unix epoch (see [`StepRecord::log_time_ns`]).
    pub log_time: u64,
    pub data: Vec<u8>,
}

/// Builds the view of an episode's steps, given in order: the episode's ratio so far and the
/// events of the `/log` topic depend on the steps before.
#[derive(Debug, Default)]
pub struct StepView {
    covered: u64,
    greedy_covered: u64,
    /// The team's weights version at the step before (`None` before the first).
    weights_version: Option<u32>,
    /// Each robot's last rejected weights version.
    rejected: BTreeMap<u32, u32>,
}

/// One step's coverage, for plotting: what the team covered against what the centralized
/// greedy covers on the same state (a `/coverage` message).
#[derive(Serialize, JsonSchema)]
struct CoverageMessage {
    /// Step number, from 0.
    step: u64,
    /// Distinct targets covered by the executed actions, `f(U)`.
    covered: usize,
    /// Targets the centralized greedy covers on the same state.
    greedy_covered: usize,
    /// `covered / greedy_covered` of this step; absent when greedy covered nothing.
    #[serde(skip_serializing_if = "Option::is_none")]
    ratio_to_greedy: Option<f64>,
    /// The same ratio over the episode's steps up to and including this one.
    #[serde(skip_serializing_if = "Option::is_none")]
    episode_ratio_to_greedy: Option<f64>,
    /// Robots whose action missed the deadline.
    missing: usize,
}

/// One step's latencies, for plotting, in microseconds (a `/latency` message).
#[derive(Serialize, JsonSchema)]
struct LatencyMessage {
    /// Step number, from 0.
    step: u64,
    /// Observations published to the last action received.
    team_latency_us: f64,
    /// The slowest robot's decision latency; absent when no robot answered.
    #[serde(skip_serializing_if = "Option::is_none")]
    decision_max_us: Option<f64>,
    /// The robots that answered, ascending id.
    robots: Vec<RobotLatency>,
}

/// One robot's latencies in a step, in microseconds.
#[derive(Serialize, JsonSchema)]
struct RobotLatency {
    /// Robot id, 0..N.
    id: u32,
    /// Observation received to action sent.
    decision_us: f64,
    /// Time spent computing (features, network layers, planner).
    compute_us: f64,
    /// Time spent waiting for neighbours' messages.
    wait_us: f64,
}

impl StepView {
    /// Sets the episode's totals before the next step (targets covered, greedy's), for a
    /// view that does not see every step.
    pub fn set_totals(&mut self, (covered, greedy_covered): (u64, u64)) {
        self.covered = covered;
        self.greedy_covered = greedy_covered;
    }

    /// The messages of `step` on the topics `wanted` asks for, `/log` last. A step without
    /// its world (records from before it was recorded) has no scene.
    pub fn messages(
        &mut self,
        step: &StepRecord,
        wanted: impl Fn(Topic) -> bool,
    ) -> Vec<ViewMessage> {
        self.covered += step.covered as u64;
        self.greedy_covered += step.greedy_covered as u64;
        let log_time = step.log_time_ns();
        let message = |topic, data| ViewMessage {
            topic,
            log_time,
            data,
        };
        let mut out = Vec::new();
        if wanted(Topic::Scene) && step.world.is_some() {
            match Scene::of(step, (self.covered, self.greedy_covered)) {
                Ok(s) => out.push(message(
                    Topic::Scene,
                    protobuf(&scene::scene_update(&s, log_time)),
                )),
                Err(e) => tracing::warn!(step = step.step, "no scene for the view: {e}"),
            }
        }
        if wanted(Topic::Coverage) {
            let m = CoverageMessage {
                step: step.step,
                covered: step.covered,
                greedy_covered: step.greedy_covered,
                ratio_to_greedy: ratio(step.covered as u64, step.greedy_covered as u64),
                episode_ratio_to_greedy: ratio(self.covered, self.greedy_covered),
                missing: step.missing.len(),
            };
            out.push(message(Topic::Coverage, json(&m)));
        }
        if wanted(Topic::Latency) {
            let m = LatencyMessage {
                step: step.step,
                team_latency_us: step.team_latency_us,
                decision_max_us: step.robots.iter().map(|r| r.decision_us).reduce(f64::max),
                robots: step
                    .robots
                    .iter()
                    .map(|r| RobotLatency {
                        id: r.id,
                        decision_us: r.decision_us,
                        compute_us: r.compute_us,
                        wait_us: r.wait_us,
                    })
                    .collect(),
            };
            out.push(message(Topic::Latency, json(&m)));
        }
        for (level, text) in self.events(step) {
            if wanted(Topic::Log) {
                let log = Log {
                    timestamp: Some(scene::timestamp(log_time)),
                    level: level as i32,
                    message: text,
                    name: "world-sim".to_owned(),
                    ..Default::default()
                };
                out.push(message(Topic::Log, protobuf(&log)));
            }
        }
        out
    }

    /// What happened at `step` that a user watching should be told.
    fn events(&mut self, step: &StepRecord) -> Vec<(Level, String)> {
        let s = step.step;
        let mut events = Vec::new();
        if !step.missing.is_empty() {
            events.push((
                Level::Warning,
                format!(
                    "step {s}: robots {:?} missed the deadline and stayed in place",
                    step.missing
                ),
            ));
        }
        let overridden: Vec<String> = step
            .robots
            .iter()
            .filter(|r| !r.safety.is_empty())
            .map(|r| {
                let rules: Vec<&str> = r.safety.iter().map(|rule| rule.name()).collect();
                format!("robot {} ({})", r.id, rules.join(", "))
            })
            .collect();
        if !overridden.is_empty() {
            events.push((
                Level::Info,
                format!(
                    "step {s}: the safety layer chose for {}",
                    overridden.join("; ")
                ),
            ));
        }
        if step.too_close > 0 || step.outside > 0 {
            events.push((
                Level::Error,
                format!(
                    "step {s}: {} pairs of robots closer than the minimum separation, {} robots \
                     out of the geofence",
                    step.too_close, step.outside
                ),
            ));
        }
        let before = self.weights_version.replace(step.weights_version);
        if before.is_some_and(|v| v != step.weights_version) {
            events.push((
                Level::Info,
                format!(
                    "step {s}: the team decides with weights version {}",
                    step.weights_version
                ),
            ));
        }
        for r in step.robots.iter().filter(|r| r.rejected_version > 0) {
            if self.rejected.insert(r.id, r.rejected_version) != Some(r.rejected_version) {
                events.push((
                    Level::Warning,
                    format!(
                        "step {s}: robot {} rejected pushed weights version {}",
                        r.id, r.rejected_version
                    ),
                ));
            }
        }
        events
    }
}

fn ratio(covered: u64, greedy: u64) -> Option<f64> {
    (greedy > 0).then(|| covered as f64 / greedy as f64)
}

fn protobuf(message: &impl Encode) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(message.encoded_len().unwrap_or(256));
    message
        .encode(&mut bytes)
        .unwrap_or_else(|_| unreachable!("a Vec grows to fit"));
    bytes
}

fn json(message: &impl Serialize) -> Vec<u8> {
    serde_json::to_vec(message).unwrap_or_else(|_| unreachable!("plain structs serialize"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safety_overrides_and_violations_reach_the_log() {
        let step: StepRecord = serde_json::from_value(serde_json::json!({
            "step": 3, "covered": 1, "greedy_covered": 1, "missing": [], "late": 0,
            "team_latency_us": 1.0, "actions": [0, 0, 0], "too_close": 1,
            "robots": [
                {"id": 0, "decision_us": 1.0, "compute_us": 1.0, "wait_us": 0.0,
                 "weights_version": 1, "neighbours": 0, "missed": 0},
                {"id": 2, "decision_us": 1.0, "compute_us": 1.0, "wait_us": 0.0,
                 "weights_version": 1, "neighbours": 0, "missed": 0,
                 "safety": ["geofence", "separation"]}
            ]
        }))
        .unwrap();
        let events = StepView::default().events(&step);
        let texts: Vec<&str> = events.iter().map(|(_, t)| t.as_str()).collect();
        assert_eq!(
            texts,
            [
                "step 3: the safety layer chose for robot 2 (geofence, separation)",
                "step 3: 1 pairs of robots closer than the minimum separation, 0 robots out of \
                 the geofence"
            ]
        );
        assert_eq!(events[1].0, Level::Error);
    }
}
