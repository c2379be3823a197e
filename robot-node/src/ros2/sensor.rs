//! Readings from ROS 2 topics, one per slot of the team clock.
//!
//! A reading of slot k is the first pose and the first detections stamped within slot k.
//! The robot starts slot k when it begins and waits for them until three quarters of the
//! slot have passed (a loaded host's readings come late to every robot alike, and its
//! neighbours, who start their exchange on theirs, wait for its messages by their hop
//! deadline; a quarter of the slot is left to decide); without them it plays the slot on
//! the latest older pair, marked acquired at their slot, so the safety
//! layer's stale rule holds it, or skips the slot if it never had one. Every sample that
//! cannot be used (malformed CDR, another type on the topic, another frame, a position that
//! is not finite, a stamp from the future) is skipped; each kind is said once per topic.

use super::LatestPosition;
use crate::TeamClock;
use crate::sensor::{Sensed, Sensor, SensorError};
use std::collections::{BTreeMap, HashSet};
use std::rc::Rc;
use std::sync::mpsc::{Receiver, RecvTimeoutError, sync_channel};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tracking::{Reading, RobotId};
use wire::ros2::convert::{self, Detected, StampedPosition};
use wire::ros2::message::{Detection3DArray, PoseStamped};
use wire::ros2::{Participant, RosSample, RosSubscription};

/// Samples queued at most between two looks; past it a flooding publisher's samples are
/// dropped, not held.
const QUEUE: usize = 1024;

/// The topics read, relative to the node's namespace.
const POSE_TOPIC: &str = "pose";
const DETECTIONS_TOPIC: &str = "detections";

/// What has arrived for one slot.
#[derive(Clone, Debug, Default)]
struct Partial {
    pose: Option<StampedPosition>,
    detected: Option<Detected>,
}

/// A robot's readings from its `pose` and `detections` topics.
pub struct Ros2Sensor {
    _participant: Rc<Participant>,
    robot: RobotId,
    /// Team size: a detected robot's id must be below it.
    team: u32,
    frame: String,
    clock: TeamClock,
    steps: Option<u64>,
    samples: Receiver<RosSample>,
    _subscriptions: [RosSubscription; 2],
    pose_topic: String,
    next_slot: u64,
    /// Samples of the slot being waited for and of later ones.
    slots: BTreeMap<u64, Partial>,
    /// The newest complete pair of an earlier slot, and that slot.
    latest: Option<(u64, StampedPosition, Detected)>,
    position: LatestPosition,
    /// (topic, problem) pairs already said.
    said: HashSet<(String, &'static str)>,
}

impl Ros2Sensor {
    pub fn new(
        participant: Rc<Participant>,
        robot: RobotId,
        team: u32,
        frame: &str,
        clock: TeamClock,
        steps: Option<u64>,
        position: LatestPosition,
    ) -> Result<Ros2Sensor, wire::WireError> {
        let (sink, samples) = sync_channel(QUEUE);
        let subscriptions = [
            participant.subscribe::<PoseStamped>(POSE_TOPIC, sink.clone())?,
            participant.subscribe::<Detection3DArray>(DETECTIONS_TOPIC, sink)?,
        ];
        // The first slot to play: the one in progress, or slot 0 before the epoch.
        let next_slot = clock.slot_at(SystemTime::now()).unwrap_or(0);
        Ok(Ros2Sensor {
            pose_topic: participant.node().resolve(POSE_TOPIC),
            _participant: participant,
            robot,
            team,
            frame: frame.to_owned(),
            clock,
            steps,
            samples,
            _subscriptions: subscriptions,
            next_slot,
            slots: BTreeMap::new(),
            latest: None,
            position,
            said: HashSet::new(),
        })
    }

    /// Warns about `problem` on `topic` the first time only.
    fn say(&mut self, topic: &str, problem: &'static str, detail: impl std::fmt::Display) {
        if self.said.insert((topic.to_owned(), problem)) {
            tracing::warn!(
                robot = self.robot,
                "{topic}: {detail}: skipped (and any more {problem})"
            );
        }
    }

    /// Files one sample under the slot of its stamp.
    fn file(&mut self, sample: RosSample, playing: u64) {
        let topic = sample.topic.to_string();
        let stamped = if topic == self.pose_topic {
            sample
                .decode::<PoseStamped>()
                .map_err(|e| (e.to_string(), e.kind()))
                .and_then(|m| {
                    convert::position(&m, &self.frame).map_err(|e| (e.to_string(), e.kind()))
                })
                .map(|p| (p.stamp_ns, Some(p), None))
        } else {
            sample
                .decode::<Detection3DArray>()
                .map_err(|e| (e.to_string(), e.kind()))
                .and_then(|m| {
                    convert::detected(&m, &self.frame, self.team)
                        .map_err(|e| (e.to_string(), e.kind()))
                })
                .map(|d| (d.stamp_ns, None, Some(d)))
        };
        let (stamp_ns, pose, detected) = match stamped {
            Ok(stamped) => stamped,
            Err((detail, problem)) => return self.say(&topic, problem, detail),
        };
        if let Some(d) = detected.as_ref().filter(|d| d.dropped > 0) {
            let detail = format!(
                "{} detection(s) neither a robot nor a target with a numeric id and a finite position",
                d.dropped
            );
            self.say(&topic, "such detections", detail);
        }
        let stamp = UNIX_EPOCH + Duration::from_nanos(stamp_ns);
        if stamp > SystemTime::now() + self.clock.skew() {
            return self.say(
                &topic,
                "stamps from the future",
                format!("stamp {stamp_ns} ns lies ahead of this clock"),
            );
        }
        let Some(slot) = self.clock.slot_at(stamp) else {
            return self.say(
                &topic,
                "stamps before the epoch",
                "stamped before the team clock's epoch",
            );
        };
        if slot < playing {
            // The previous slot's last samples of a fast publisher arrive in this one as a
            // matter of course; older ones say the source is behind.
            if slot + 1 < playing {
                let detail = format!("stamped in slot {slot}, arrived in slot {playing}");
                self.say(&topic, "old stamps, kept only as a stale reading", detail);
            }
            if self.latest.as_ref().is_some_and(|(s, _, _)| *s >= slot) {
                return;
            }
        }
        tracing::debug!(robot = self.robot, topic, slot, playing, "sample filed");
        let partial = self.slots.entry(slot).or_default();
        if partial.pose.is_none() {
            partial.pose = pose;
        }
        if partial.detected.is_none() {
            partial.detected = detected;
        }
        self.keep_latest_complete(playing);
    }

    /// Complete pairs of earlier slots become the stale fallback; the slot just played
    /// keeps its half pair a slot longer, for its other half to arrive late.
    fn keep_latest_complete(&mut self, playing: u64) {
        let earlier: Vec<u64> = self.slots.range(..playing).map(|(s, _)| *s).collect();
        for s in earlier {
            let complete = self.slots[&s].pose.is_some() && self.slots[&s].detected.is_some();
            if !complete && s + 1 >= playing {
                continue;
            }
            if let Some(Partial {
                pose: Some(pose),
                detected: Some(detected),
            }) = self.slots.remove(&s)
                && self
                    .latest
                    .as_ref()
                    .is_none_or(|(newest, _, _)| *newest < s)
            {
                self.latest = Some((s, pose, detected));
            }
        }
    }

    fn reading(
        &self,
        slot: u64,
        acquired: u64,
        pose: &StampedPosition,
        seen: &Detected,
    ) -> Reading {
        Reading {
            detections: convert::detections(self.robot, slot, pose.position, seen),
            acquired_step: (acquired != slot).then_some(acquired),
            ..Reading::default()
        }
    }

    /// The reading of `slot`, waiting for it until `until`; `None` if none came.
    fn gather(&mut self, slot: u64, until: Instant) -> Option<Reading> {
        loop {
            while Instant::now() < until
                && let Ok(sample) = self.samples.try_recv()
            {
                self.file(sample, slot);
            }
            if let Some(Partial {
                pose: Some(pose),
                detected: Some(seen),
            }) = self.slots.get(&slot)
            {
                let reading = self.reading(slot, slot, pose, seen);
                let entry = self.slots.remove(&slot).expect("just read");
                self.latest = Some((
                    slot,
                    entry.pose.expect("complete"),
                    entry.detected.expect("complete"),
                ));
                return Some(reading);
            }
            let left = until.saturating_duration_since(Instant::now());
            match self.samples.recv_timeout(left) {
                Ok(sample) => self.file(sample, slot),
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => return None,
            }
        }
    }
}

impl Sensor for Ros2Sensor {
    fn next(&mut self) -> Result<Option<Sensed>, SensorError> {
        loop {
            let slot = self.next_slot;
            if self.steps.is_some_and(|steps| slot >= steps) {
                return Ok(None);
            }
            self.next_slot += 1;
            if let Err(missed) = self.clock.wait_for(slot) {
                tracing::warn!(robot = self.robot, "{missed}");
                continue;
            }
            let since_start = self
                .clock
                .slot_start(slot)
                .and_then(|start| SystemTime::now().duration_since(start).ok())
                .unwrap_or_default();
            let wait = (self.clock.period() * 3 / 4).saturating_sub(since_start);
            let until = Instant::now() + wait;
            let reading = match self.gather(slot, until) {
                Some(reading) => Some(reading),
                None => self
                    .latest
                    .as_ref()
                    .map(|(acquired, pose, seen)| self.reading(slot, *acquired, pose, seen)),
            };
            // Slots older than the one just played are of no more use; its own half pair
            // may still be completed by a late sample (then it is a stale reading).
            self.slots = self.slots.split_off(&slot);
            match reading {
                Some(reading) => {
                    self.position.set(Some(reading.detections.pose));
                    return Ok(Some(Sensed::at(reading, Instant::now())));
                }
                None => {
                    let topic = self.pose_topic.clone();
                    self.say(
                        &topic,
                        "slots without a reading",
                        format!(
                            "no pose and detections by three quarters of slot {slot}, and none before"
                        ),
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::UNIX_EPOCH;
    use wire::ros2::NodeName;
    use wire::ros2::message::{Header, Point, Pose, Time};

    fn pose_at(stamp_ns: u64, x: f64) -> PoseStamped {
        PoseStamped {
            header: Header {
                stamp: Time::from_unix_ns(stamp_ns),
                frame_id: "map".to_owned(),
            },
            pose: Pose {
                position: Point { x, y: 5.0, z: 0.0 },
                ..Pose::default()
            },
        }
    }

    /// A sensor that stops updating: the slot after its last reading is played on that
    /// reading, marked acquired a slot earlier (what the stale rule holds), and the shared
    /// position follows what was delivered.
    #[test]
    fn a_slot_without_readings_plays_the_last_pair_as_stale() {
        let session = wire::zenoh::open_session(&Default::default()).unwrap();
        let node = NodeName {
            domain: 0,
            namespace: "/robot_1".to_owned(),
            name: "t".to_owned(),
        };
        let participant = Rc::new(Participant::join(session, node).unwrap());
        let now_ms = support::unix_time_ns() / 1_000_000;
        let clock = TeamClock::new(now_ms + 300, Duration::from_millis(200), 0.1).unwrap();
        let position = LatestPosition::default();
        let mut sensor = Ros2Sensor::new(
            Rc::clone(&participant),
            1,
            4,
            "map",
            clock.clone(),
            Some(2),
            Rc::clone(&position),
        )
        .unwrap();
        let mut pose = participant.publisher::<PoseStamped>("pose").unwrap();
        let mut seen = participant
            .publisher::<Detection3DArray>("detections")
            .unwrap();
        let slot_0 = clock.slot_start(0).unwrap();
        let stamp = slot_0.duration_since(UNIX_EPOCH).unwrap().as_nanos() as u64 + 1_000_000;
        // Queued until slot 0 begins, when the sensor files them: by then their stamp is
        // not ahead of the clock.
        pose.put(&pose_at(stamp, 4.0)).unwrap();
        let array = Detection3DArray {
            header: pose_at(stamp, 0.0).header,
            ..Default::default()
        };
        seen.put(&array).unwrap();
        let first = sensor.next().unwrap().unwrap().reading;
        assert_eq!((first.detections.step, first.acquired_step), (0, None));
        assert_eq!(first.detections.pose, nalgebra::Vector2::new(4.0, 5.0));
        let second = sensor.next().unwrap().unwrap().reading;
        assert_eq!((second.detections.step, second.acquired_step), (1, Some(0)));
        assert_eq!(position.get(), Some(nalgebra::Vector2::new(4.0, 5.0)));
        assert!(
            sensor.next().unwrap().is_none(),
            "--ros-steps 2 ends the stream"
        );
    }
}
