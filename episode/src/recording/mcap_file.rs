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
//! The schemas are generated from the record's types ([`crate::schema`]; copies in
//! `episode/schemas/`, described in `docs/recording.md`): `/step` is a [`StepRecord`]
//! without the fields the other two carry (`ELSEWHERE`) and with `StepExtra`'s. A
//! message's log and publish time is [`StepRecord::log_time_ns`]. Reading gives back exactly
//! the JSON-lines steps the file was written from; the viewer's channels are not read back.

use super::RecordingError;
use crate::view::{self, StepView};
use crate::{RobotRecord, StepRecord, WorldSnapshot, schema};
use schemars::{JsonSchema, Schema};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::Path;

/// One channel of the file.
#[derive(Clone, Copy, Debug)]
pub struct ChannelSpec {
    pub topic: &'static str,
    /// The JSON Schema's name, as MCAP tools show it.
    pub schema_name: &'static str,
    /// What one message is, the schema's description.
    pub description: &'static str,
    /// The JSON Schema of the message's type, given its title.
    schema: fn(&str) -> Schema,
}

impl ChannelSpec {
    /// The channel's JSON Schema, titled with its name and described as its message.
    pub fn schema(&self) -> Schema {
        schema::described((self.schema)(self.schema_name), self.description)
    }
}

/// The channels, in the order they are written.
pub const CHANNELS: [ChannelSpec; 3] = [
    ChannelSpec {
        topic: STEP_TOPIC,
        schema_name: "tracking.Step",
        description: "One step of an episode: what the team covered, what the centralized greedy \
            covers on the same state, and the executed actions (its robots' reports are on \
            /robot, its world on /world).",
        schema: step_schema,
    },
    ChannelSpec {
        topic: ROBOT_TOPIC,
        schema_name: "tracking.RobotDecision",
        description: "What one robot that answered in a step reported with its action (times in \
            microseconds).",
        schema: schema::of::<OfStep<RobotRecord>>,
    },
    ChannelSpec {
        topic: WORLD_TOPIC,
        schema_name: "tracking.World",
        description: "The world at the start of a step, with the geometry that turns it into \
            coverage. Cells are [x, y], x the column and y the row (row 0 at the top); a \
            primitive sweeps the closed rectangle within half_width of the segment it flies.",
        schema: schema::of::<OfStep<WorldSnapshot>>,
    },
];

const STEP_TOPIC: &str = "/step";
const ROBOT_TOPIC: &str = "/robot";
const WORLD_TOPIC: &str = "/world";

/// The fields of a [`StepRecord`] that `/step` leaves to the other channels: `robots` to
/// `/robot`, `world` to `/world`.
const ELSEWHERE: [&str; 2] = ["robots", "world"];

/// What a `/step` message adds to its step's fields, for plots; not read back.
#[derive(Serialize, JsonSchema)]
struct StepExtra {
    /// `covered / greedy_covered`; absent when greedy covered nothing.
    #[serde(skip_serializing_if = "Option::is_none")]
    coverage_ratio: Option<f64>,
}

/// The `/step` schema: a step's, without `ELSEWHERE`, with `StepExtra`'s fields.
fn step_schema(title: &str) -> Schema {
    let step = schema::without_properties(schema::of::<StepRecord>(title), &ELSEWHERE);
    schema::with_properties_of(step, &schema::of::<StepExtra>(title))
}

/// The `/step` message of `s`.
fn step_message(s: &StepRecord) -> Result<Vec<u8>, serde_json::Error> {
    let mut message = object(serde_json::to_value(s)?);
    message.retain(|key, _| !ELSEWHERE.contains(&key.as_str()));
    let extra = StepExtra {
        coverage_ratio: (s.greedy_covered > 0).then(|| s.covered as f64 / s.greedy_covered as f64),
    };
    message.extend(object(serde_json::to_value(extra)?));
    serde_json::to_vec(&message)
}

/// The step of a `/step` message, with no robots and no world yet.
fn read_step_message(data: &[u8]) -> Result<StepRecord, serde_json::Error> {
    let mut message: serde_json::Map<String, Value> = serde_json::from_slice(data)?;
    message.insert(ELSEWHERE[0].to_owned(), Value::Array(Vec::new()));
    message.remove(ELSEWHERE[1]);
    serde_json::from_value(Value::Object(message))
}

fn object(value: Value) -> serde_json::Map<String, Value> {
    match value {
        Value::Object(o) => o,
        _ => unreachable!("a struct serializes to an object"),
    }
}

/// A `/robot` or `/world` message: a robot's report or the world, with its step.
#[derive(Serialize, Deserialize, JsonSchema)]
struct OfStep<T> {
    /// Step number, from 0.
    step: u64,
    #[serde(flatten)]
    item: T,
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
            let data = serde_json::to_vec(&spec.schema())?;
            let schema = writer.add_schema(spec.schema_name, "jsonschema", &data)?;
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
        self.put(0, time, &step_message(s)?)?;
        for item in &s.robots {
            let message = OfStep { step: s.step, item };
            self.put(1, time, &serde_json::to_vec(&message)?)?;
        }
        if let Some(item) = &s.world {
            let message = OfStep { step: s.step, item };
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
    step: Option<StepRecord>,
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
            let m = read_step_message(&message.data).map_err(bad)?;
            let step = m.step;
            if parts.entry(step).or_default().step.replace(m).is_some() {
                return Err(format!("step {step} has two {STEP_TOPIC} messages"));
            }
        }
        ROBOT_TOPIC => {
            let m: OfStep<RobotRecord> = serde_json::from_slice(&message.data).map_err(bad)?;
            parts.entry(m.step).or_default().robots.push(m.item);
        }
        _ => {
            let m: OfStep<WorldSnapshot> = serde_json::from_slice(&message.data).map_err(bad)?;
            let step = m.step;
            let world = &mut parts.entry(step).or_default().world;
            if world.replace(m.item).is_some() {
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
        robots: p.robots,
        world: p.world,
        ..s
    };
    record
        .check()
        .map_err(|message| format!("step {number}: {message}"))?;
    Ok(record)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `/step` message as files written before the schemas were generated have it:
    /// `time_unix_ns` always present, `coverage_ratio` beside the step's fields.
    const EARLIER_STEP: &str = r#"{"step":3,"time_unix_ns":0,"covered":5,"greedy_covered":6,"coverage_ratio":0.8333333333333334,"missing":[1],"late":0,"team_latency_us":12.5,"weights_version":1,"messages":{"local":2,"network":0,"network_dropped":0,"network_bytes":0},"actions":[0,4]}"#;

    #[test]
    fn an_earlier_step_message_still_reads() {
        let step = read_step_message(EARLIER_STEP.as_bytes()).unwrap();
        assert_eq!((step.step, step.covered, step.greedy_covered), (3, 5, 6));
        assert_eq!((step.missing, step.actions), (vec![1], vec![0, 4]));
        assert_eq!((step.time_unix_ns, step.weights_version), (0, 1));
        assert!(step.robots.is_empty() && step.world.is_none());
    }

    #[test]
    fn a_step_message_holds_the_steps_fields_and_the_ratio_but_no_robots_or_world() {
        let earlier = read_step_message(EARLIER_STEP.as_bytes()).unwrap();
        let message: Value = serde_json::from_slice(&step_message(&earlier).unwrap()).unwrap();
        let mut expected: Value = serde_json::from_str(EARLIER_STEP).unwrap();
        expected.as_object_mut().unwrap().remove("time_unix_ns");
        assert_eq!(message, expected, "only a zero time is left out");
        assert_eq!(
            read_step_message(&serde_json::to_vec(&message).unwrap()).unwrap(),
            earlier
        );
    }
}
