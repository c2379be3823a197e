//! The record as MCAP: one channel per message kind, JSON messages with JSON Schemas, so that
//! Foxglove and other MCAP tools open an episode and plot its fields.
//!
//! | topic | schema | one message per |
//! |---|---|---|
//! | `/step` | `tracking.Step` | step: scores, missing robots, team latency, executed actions |
//! | `/robot` | `tracking.RobotDecision` | robot that answered in a step: its timings and versions |
//! | `/world` | `tracking.World` | step that recorded its world: geometry, robot and target cells |
//!
//! The schemas are in `world-sim/schemas/` (and `docs/recording.md`). A message's log and
//! publish time is the step's `time_unix_ns`, or `step x 100 ms` for a record without times.
//! Reading gives back exactly the JSON-lines steps the file was written from.

use super::RecordingError;
use crate::serve::{RobotRecord, StepRecord, WorldSnapshot};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// One channel of the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChannelSpec {
    pub topic: &'static str,
    /// The JSON Schema's name, as MCAP tools show it.
    pub schema_name: &'static str,
    /// The JSON Schema document.
    pub schema: &'static str,
}

/// The channels, in the order they are written.
pub const CHANNELS: [ChannelSpec; 3] = [
    ChannelSpec {
        topic: STEP_TOPIC,
        schema_name: "tracking.Step",
        schema: include_str!("../../schemas/step.schema.json"),
    },
    ChannelSpec {
        topic: ROBOT_TOPIC,
        schema_name: "tracking.RobotDecision",
        schema: include_str!("../../schemas/robot.schema.json"),
    },
    ChannelSpec {
        topic: WORLD_TOPIC,
        schema_name: "tracking.World",
        schema: include_str!("../../schemas/world.schema.json"),
    },
];

const STEP_TOPIC: &str = "/step";
const ROBOT_TOPIC: &str = "/robot";
const WORLD_TOPIC: &str = "/world";

/// Nominal time between steps of a record without times, in nanoseconds.
const NOMINAL_STEP_NS: u64 = 100_000_000;

/// A `/step` message.
#[derive(Serialize, Deserialize)]
struct StepMessage {
    step: u64,
    #[serde(default)]
    time_unix_ns: u64,
    covered: usize,
    greedy_covered: usize,
    /// `covered / greedy_covered` (absent when greedy covered nothing); not read back.
    #[serde(default, skip_deserializing, skip_serializing_if = "Option::is_none")]
    coverage_ratio: Option<f64>,
    missing: Vec<u32>,
    late: u32,
    team_latency_us: f64,
    #[serde(default)]
    weights_version: u32,
    #[serde(default)]
    messages: tracking::MessagesSent,
    actions: Vec<u8>,
}

/// A `/robot` message.
#[derive(Serialize, Deserialize)]
struct RobotMessage {
    step: u64,
    #[serde(flatten)]
    robot: RobotRecord,
}

/// A `/world` message.
#[derive(Serialize, Deserialize)]
struct WorldMessage {
    step: u64,
    #[serde(flatten)]
    world: WorldSnapshot,
}

/// Writes `steps` as an MCAP file at `path`, through a temporary file and a rename so that a
/// failure never leaves half a file over an existing one.
pub fn write_mcap(steps: &[StepRecord], path: &Path) -> Result<(), RecordingError> {
    let fail = |message: String| RecordingError::Write {
        path: path.display().to_string(),
        message,
    };
    let mut bytes = std::io::Cursor::new(Vec::new());
    write_to(steps, &mut bytes).map_err(|e| fail(e.to_string()))?;
    support::write_atomically(path, bytes.get_ref()).map_err(|e| fail(e.to_string()))
}

#[derive(Debug, thiserror::Error)]
enum WriteError {
    #[error(transparent)]
    Mcap(#[from] mcap::McapError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

fn write_to<W: Write + std::io::Seek>(steps: &[StepRecord], out: W) -> Result<(), WriteError> {
    let mut writer = mcap::WriteOptions::new()
        .profile("")
        .compression(None)
        .create(out)?;
    let mut channel = [0u16; CHANNELS.len()];
    for (id, spec) in channel.iter_mut().zip(&CHANNELS) {
        let schema = writer.add_schema(spec.schema_name, "jsonschema", spec.schema.as_bytes())?;
        *id = writer.add_channel(schema, spec.topic, "json", &BTreeMap::new())?;
    }
    let mut sequence = [0u32; CHANNELS.len()];
    let mut put = |writer: &mut mcap::Writer<W>, kind: usize, time: u64, data: &[u8]| {
        sequence[kind] += 1;
        writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: channel[kind],
                sequence: sequence[kind],
                log_time: time,
                publish_time: time,
            },
            data,
        )
    };
    for s in steps {
        let time = if s.time_unix_ns > 0 {
            s.time_unix_ns
        } else {
            s.step * NOMINAL_STEP_NS
        };
        let message = StepMessage {
            step: s.step,
            time_unix_ns: s.time_unix_ns,
            covered: s.covered,
            greedy_covered: s.greedy_covered,
            coverage_ratio: (s.greedy_covered > 0)
                .then(|| s.covered as f64 / s.greedy_covered as f64),
            missing: s.missing.clone(),
            late: s.late,
            team_latency_us: s.team_latency_us,
            weights_version: s.weights_version,
            messages: s.messages,
            actions: s.actions.clone(),
        };
        put(&mut writer, 0, time, &serde_json::to_vec(&message)?)?;
        for robot in &s.robots {
            let message = RobotMessage {
                step: s.step,
                robot: robot.clone(),
            };
            put(&mut writer, 1, time, &serde_json::to_vec(&message)?)?;
        }
        if let Some(world) = &s.world {
            let message = WorldMessage {
                step: s.step,
                world: world.clone(),
            };
            put(&mut writer, 2, time, &serde_json::to_vec(&message)?)?;
        }
    }
    writer.finish()?;
    Ok(())
}

/// The messages of one step, as they are read.
#[derive(Default)]
struct Parts {
    step: Option<StepMessage>,
    robots: Vec<RobotRecord>,
    world: Option<WorldSnapshot>,
}

/// The steps of an MCAP record; `origin` names it in errors. Topics other than the three
/// are ignored, so a file with more channels still reads.
pub(super) fn read_mcap(bytes: &[u8], origin: &str) -> Result<Vec<StepRecord>, RecordingError> {
    let fail = |message: String| RecordingError::Mcap {
        path: origin.to_owned(),
        message,
    };
    let mut parts: BTreeMap<u64, Parts> = BTreeMap::new();
    let stream = mcap::MessageStream::new(bytes).map_err(|e| fail(e.to_string()))?;
    for message in stream {
        let message = message.map_err(|e| fail(e.to_string()))?;
        add_message(&mut parts, &message).map_err(fail)?;
    }
    parts
        .into_iter()
        .map(|(number, p)| step_record(number, p).map_err(fail))
        .collect()
}

/// Files `message` under its step, or says why it cannot be.
fn add_message(parts: &mut BTreeMap<u64, Parts>, message: &mcap::Message) -> Result<(), String> {
    let topic = message.channel.topic.as_str();
    if !CHANNELS.iter().any(|c| c.topic == topic) {
        return Ok(());
    }
    if message.channel.message_encoding != "json" {
        return Err(format!(
            "channel {topic} is encoded as `{}`, not json",
            message.channel.message_encoding
        ));
    }
    let bad = |e: serde_json::Error| {
        format!(
            "message {} on {topic} is not a {topic} message: {e}",
            message.sequence
        )
    };
    match topic {
        STEP_TOPIC => {
            let m: StepMessage = serde_json::from_slice(&message.data).map_err(bad)?;
            let step = m.step;
            if parts.entry(step).or_default().step.replace(m).is_some() {
                return Err(format!("step {step} has two {STEP_TOPIC} messages"));
            }
        }
        ROBOT_TOPIC => {
            let m: RobotMessage = serde_json::from_slice(&message.data).map_err(bad)?;
            parts.entry(m.step).or_default().robots.push(m.robot);
        }
        _ => {
            let m: WorldMessage = serde_json::from_slice(&message.data).map_err(bad)?;
            let step = m.step;
            let world = &mut parts.entry(step).or_default().world;
            if world.replace(m.world).is_some() {
                return Err(format!("step {step} has two {WORLD_TOPIC} messages"));
            }
        }
    }
    Ok(())
}

/// Step `number`'s record from its messages, checked like a JSON line.
fn step_record(number: u64, mut p: Parts) -> Result<StepRecord, String> {
    let s = p.step.ok_or_else(|| {
        format!(
            "step {number} has {ROBOT_TOPIC} or {WORLD_TOPIC} messages but no {STEP_TOPIC} message"
        )
    })?;
    p.robots.sort_by_key(|r| r.id);
    let record = StepRecord {
        step: s.step,
        covered: s.covered,
        greedy_covered: s.greedy_covered,
        missing: s.missing,
        late: s.late,
        team_latency_us: s.team_latency_us,
        weights_version: s.weights_version,
        messages: s.messages,
        robots: p.robots,
        actions: s.actions,
        time_unix_ns: s.time_unix_ns,
        world: p.world,
    };
    record
        .check()
        .map_err(|message| format!("step {number}: {message}"))?;
    Ok(record)
}
