//! The record as MCAP: one channel per message kind, JSON messages with JSON Schemas, so that
//! Foxglove and other MCAP tools open an episode and plot its fields.
//!
//! | topic | schema | one message per |
//! |---|---|---|
//! | `/step` | `tracking.Step` | step: scores, missing robots, team latency, executed actions |
//! | `/robot` | `tracking.RobotDecision` | robot that answered in a step: its timings and versions |
//! | `/world` | `tracking.World` | step that recorded its world: geometry, robot and target cells |
//!
//! Beside them are the viewer's channels in Foxglove's standard schemas (`/scene`,
//! `/coverage`, `/latency`, `/log`; see [`crate::view`]), so that Foxglove draws the episode.
//!
//! The schemas are in `world-sim/schemas/` (and `docs/recording.md`). A message's log and
//! publish time is [`StepRecord::log_time_ns`]. Reading gives back exactly the JSON-lines
//! steps the file was written from; the viewer's channels are not read back.

use super::RecordingError;
use crate::serve::{RobotRecord, StepRecord, WorldSnapshot};
use crate::view::{self, StepView};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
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
    let fail = |e: &dyn std::fmt::Display| RecordingError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut record = McapRecord::new(std::io::Cursor::new(Vec::new())).map_err(|e| fail(&e))?;
    for s in steps {
        record.write_step(s).map_err(|e| fail(&e))?;
    }
    let bytes = record.finish().map_err(|e| fail(&e))?.into_inner();
    support::write_atomically(path, &bytes).map_err(|e| fail(&e))
}

/// Why a step could not be written.
#[derive(Debug, thiserror::Error)]
pub enum McapWriteError {
    #[error(transparent)]
    Mcap(#[from] mcap::McapError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// An MCAP record written step by step: the record's channels ([`CHANNELS`]) and the
/// viewer's ([`crate::view`]). Each step ends a chunk and is flushed to `W`, so a crash loses
/// the step in progress and the summary at the end (`mcap recover` rebuilds it), never the
/// steps before.
pub struct McapRecord<W: Write + Seek> {
    writer: mcap::Writer<W>,
    /// The record's channels, then the view's, as MCAP ids.
    channels: Vec<u16>,
    sequence: Vec<u32>,
    view: StepView,
}

impl<W: Write + Seek> McapRecord<W> {
    /// Starts a record on `out`: its header, schemas and channels.
    pub fn new(out: W) -> Result<McapRecord<W>, McapWriteError> {
        let mut writer = mcap::WriteOptions::new()
            .profile("")
            .compression(None)
            .create(out)?;
        let mut channels = Vec::new();
        for spec in &CHANNELS {
            let schema =
                writer.add_schema(spec.schema_name, "jsonschema", spec.schema.as_bytes())?;
            channels.push(writer.add_channel(schema, spec.topic, "json", &BTreeMap::new())?);
        }
        for c in view::channels() {
            let schema = writer.add_schema(&c.schema.name, &c.schema.encoding, &c.schema.data)?;
            channels.push(writer.add_channel(
                schema,
                c.topic,
                c.message_encoding,
                &BTreeMap::new(),
            )?);
        }
        Ok(McapRecord {
            writer,
            sequence: vec![0; channels.len()],
            channels,
            view: StepView::default(),
        })
    }

    /// Writes the messages of `s`, the episode's next step, and flushes them.
    pub fn write_step(&mut self, s: &StepRecord) -> Result<(), McapWriteError> {
        let time = s.log_time_ns();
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
        self.put(0, time, &serde_json::to_vec(&message)?)?;
        for robot in &s.robots {
            let message = RobotMessage {
                step: s.step,
                robot: robot.clone(),
            };
            self.put(1, time, &serde_json::to_vec(&message)?)?;
        }
        if let Some(world) = &s.world {
            let message = WorldMessage {
                step: s.step,
                world: world.clone(),
            };
            self.put(2, time, &serde_json::to_vec(&message)?)?;
        }
        for m in self.view.messages(s, |_| true) {
            self.put(CHANNELS.len() + m.topic as usize, m.log_time, &m.data)?;
        }
        self.writer.flush()?;
        Ok(())
    }

    /// Writes the summary and hands back the output.
    pub fn finish(mut self) -> Result<W, McapWriteError> {
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }

    fn put(&mut self, channel: usize, time: u64, data: &[u8]) -> Result<(), McapWriteError> {
        self.sequence[channel] += 1;
        self.writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: self.channels[channel],
                sequence: self.sequence[channel],
                log_time: time,
                publish_time: time,
            },
            data,
        )?;
        Ok(())
    }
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
