//! What world-sim and a robot on another host exchange: detections (with the weights
//! version the team decides with), actions, the stop command and pushed weights bundles.
//!
//! Layouts (all little-endian, each starting with the run's id `u64`):
//! - detections: step `u64`, robot `u32`, weights version `u32`, pose x and y `f32`, a count
//!   `u32` of sensed robots (id `u32`, dx `f32`, dy `f32`), a count `u32` of detected targets
//!   (id `u32`, dx `f32`, dy `f32`);
//! - action: step `u64`, robot `u32`, primitive `u8`, decision, compute and wait ns `u64`,
//!   then `u32`s: weights, staged and rejected versions, neighbours, missed, first contacts missed, and messages sent
//!   locally, over the network and lost, and the bytes sent over the network;
//! - control: kind `u32` (1 stop), step `u64`;
//! - weights: version `u32`, signed `u8` (1: the 64 bytes of the team key's signature
//!   follow), switch `u8` (1: the step `u64` the team switches at follows), then the
//!   bundle's bytes.

use super::{Reader, Writer};
use crate::DecodedDetections;
use crate::convert::Discarded;
use crate::payload::CONTROL_STOP;
use nalgebra::Vector2;
use std::time::Duration;
use tracking::rollout::PushedWeights;
use tracking::{
    ActionReport, Control, DetectedTarget, Detections, MessagesSent, Primitive, SensedRobot,
};

/// The bytes of `obs` in run `run`, decided with weights `weights_version`.
pub fn encode_detections(obs: &Detections, run: u64, weights_version: u32) -> Vec<u8> {
    let mut w = Writer::default();
    w.u64(run).u64(obs.step).u32(obs.robot).u32(weights_version);
    w.f32(obs.pose.x).f32(obs.pose.y);
    w.u32(obs.robots.len() as u32);
    for r in &obs.robots {
        w.u32(r.id).f32(r.offset.x).f32(r.offset.y);
    }
    w.u32(obs.targets.len() as u32);
    for t in &obs.targets {
        w.u32(t.id).f32(t.offset.x).f32(t.offset.y);
    }
    w.0
}

/// Reads the detections of run `run`. Nothing is clipped (the bytes have no fixed
/// capacity); the robot validates what it holds, as for every sensor.
pub fn decode_detections(bytes: &[u8], run: u64) -> Result<DecodedDetections, Discarded> {
    let mut r = Reader(bytes);
    r.run(run)?;
    let (step, robot, weights_version) = (r.u64()?, r.u32()?, r.u32()?);
    let pose = Vector2::new(r.f32()?, r.f32()?);
    let count = r.u32()? as usize;
    let mut robots = Vec::with_capacity(r.capacity(count, 12));
    for _ in 0..count {
        let (id, dx, dy) = (r.u32()?, r.f32()?, r.f32()?);
        robots.push(SensedRobot {
            id,
            offset: Vector2::new(dx, dy),
        });
    }
    let count = r.u32()? as usize;
    let mut targets = Vec::with_capacity(r.capacity(count, 12));
    for _ in 0..count {
        let (id, dx, dy) = (r.u32()?, r.f32()?, r.f32()?);
        targets.push(DetectedTarget {
            id,
            offset: Vector2::new(dx, dy),
        });
    }
    r.end()?;
    Ok(DecodedDetections {
        detections: Detections {
            step,
            robot,
            pose,
            robots,
            targets,
        },
        weights_version,
        repairs: Vec::new(),
    })
}

/// The bytes of `a` in run `run`.
pub fn encode_action(a: &ActionReport, run: u64) -> Vec<u8> {
    let nanos = |d: Duration| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
    let mut w = Writer::default();
    w.u64(run).u64(a.step).u32(a.robot).u8(a.primitive as u8);
    w.u64(nanos(a.decision))
        .u64(nanos(a.compute))
        .u64(nanos(a.wait));
    w.u32(a.weights_version)
        .u32(a.staged_version)
        .u32(a.rejected_version);
    w.u32(a.neighbours)
        .u32(a.missed)
        .u32(a.first_contacts_missed);
    w.u32(a.sent.local)
        .u32(a.sent.network)
        .u32(a.sent.network_dropped)
        .u32(a.sent.network_bytes);
    w.0
}

/// Reads an action of run `run`; a primitive index that names no primitive is malformed.
pub fn decode_action(bytes: &[u8], run: u64) -> Result<ActionReport, Discarded> {
    let mut r = Reader(bytes);
    r.run(run)?;
    let (step, robot, index) = (r.u64()?, r.u32()?, r.u8()?);
    let primitive = Primitive::from_index(index as usize).ok_or_else(|| {
        Discarded::Malformed(format!("robot {robot}'s action names primitive {index}"))
    })?;
    let mut duration = || r.u64().map(Duration::from_nanos);
    let (decision, compute, wait) = (duration()?, duration()?, duration()?);
    let action = ActionReport {
        step,
        robot,
        primitive,
        decision,
        compute,
        wait,
        weights_version: r.u32()?,
        staged_version: r.u32()?,
        rejected_version: r.u32()?,
        neighbours: r.u32()?,
        missed: r.u32()?,
        first_contacts_missed: r.u32()?,
        sent: MessagesSent {
            local: r.u32()?,
            network: r.u32()?,
            network_dropped: r.u32()?,
            network_bytes: r.u32()?,
        },
    };
    r.end()?;
    Ok(action)
}

/// The bytes of `control` in run `run`.
pub fn encode_control(control: Control, run: u64) -> Vec<u8> {
    let mut w = Writer::default();
    match control {
        Control::Stop { last_step } => w.u64(run).u32(CONTROL_STOP).u64(last_step),
    };
    w.0
}

/// The command of run `run` the bytes carry; `None` for a kind this build does not know.
pub fn decode_control(bytes: &[u8], run: u64) -> Result<Option<Control>, Discarded> {
    let mut r = Reader(bytes);
    r.run(run)?;
    let (kind, step) = (r.u32()?, r.u64()?);
    r.end()?;
    Ok((kind == CONTROL_STOP).then_some(Control::Stop { last_step: step }))
}

/// The bytes of `pushed` in run `run`.
pub fn encode_weights(pushed: &PushedWeights, run: u64) -> Vec<u8> {
    let mut w = Writer::default();
    w.u64(run).u32(pushed.version);
    w.u8(u8::from(pushed.signature.is_some()));
    w.0.extend_from_slice(pushed.signature.as_ref().map_or(&[][..], |s| &s[..]));
    w.u8(u8::from(pushed.switch_at.is_some()));
    if let Some(step) = pushed.switch_at {
        w.u64(step);
    }
    w.0.extend_from_slice(&pushed.bytes);
    w.0
}

/// The bundle pushed to run `run`, not yet validated.
pub fn decode_weights(bytes: &[u8], run: u64) -> Result<PushedWeights, Discarded> {
    let mut r = Reader(bytes);
    r.run(run)?;
    let version = r.u32()?;
    let signature = match r.u8()? {
        0 => None,
        1 => Some(r.take::<64>()?),
        other => return Err(Discarded::Malformed(format!("signed flag {other}"))),
    };
    let switch_at = match r.u8()? {
        0 => None,
        1 => Some(r.u64()?),
        other => return Err(Discarded::Malformed(format!("switch flag {other}"))),
    };
    Ok(PushedWeights {
        version,
        bytes: r.rest().to_vec(),
        signature,
        switch_at,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detections() -> Detections {
        Detections {
            step: 4,
            robot: 2,
            pose: Vector2::new(40.25, 3.0),
            robots: vec![SensedRobot {
                id: 7,
                offset: Vector2::new(1.5, -2.0),
            }],
            targets: vec![DetectedTarget {
                id: 30,
                offset: Vector2::new(0.5, 0.25),
            }],
        }
    }

    /// Every cut of `bytes`, and `bytes` with one byte too many, is discarded.
    fn never_misread<T: std::fmt::Debug>(
        bytes: &[u8],
        decode: impl Fn(&[u8]) -> Result<T, Discarded>,
    ) {
        for cut in 0..bytes.len() {
            assert!(decode(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut long = bytes.to_vec();
        long.push(0);
        assert!(decode(&long).is_err());
    }

    #[test]
    fn detections_round_trip_and_bad_bytes_are_discarded() {
        let bytes = encode_detections(&detections(), 9, 3);
        let decoded = decode_detections(&bytes, 9).unwrap();
        assert_eq!(
            (decoded.detections, decoded.weights_version),
            (detections(), 3)
        );
        assert!(matches!(
            decode_detections(&bytes, 8),
            Err(Discarded::ForeignRun { .. })
        ));
        never_misread(&bytes, |b| decode_detections(b, 9));
    }

    #[test]
    fn actions_round_trip_and_bad_bytes_are_discarded() {
        let action = ActionReport {
            decision: Duration::from_nanos(1500),
            compute: Duration::from_nanos(700),
            wait: Duration::from_nanos(600),
            weights_version: 2,
            staged_version: 3,
            rejected_version: 1,
            neighbours: 4,
            missed: 1,
            first_contacts_missed: 2,
            sent: MessagesSent {
                local: 5,
                network: 6,
                network_dropped: 2,
                network_bytes: 900,
            },
            ..ActionReport::of(5, 6, Primitive::Left)
        };
        let bytes = encode_action(&action, 11);
        assert_eq!(decode_action(&bytes, 11).unwrap(), action);
        assert!(decode_action(&bytes, 12).is_err());
        never_misread(&bytes, |b| decode_action(b, 11));
        let mut bad = bytes;
        bad[20] = 200;
        assert!(matches!(
            decode_action(&bad, 11),
            Err(Discarded::Malformed(_))
        ));
    }

    #[test]
    fn control_and_weights_round_trip() {
        let stop = Control::Stop { last_step: 41 };
        let bytes = encode_control(stop, 5);
        assert_eq!(decode_control(&bytes, 5), Ok(Some(stop)));
        assert!(decode_control(&bytes, 6).is_err());
        never_misread(&bytes, |b| decode_control(b, 5));
        let plain = PushedWeights {
            version: 3,
            bytes: vec![1, 2, 3],
            signature: None,
            switch_at: None,
        };
        let bytes = encode_weights(&plain, 5);
        assert_eq!(decode_weights(&bytes, 5).unwrap(), plain);
        assert!(decode_weights(&bytes, 6).is_err());
        let scheduled = PushedWeights {
            version: 4,
            bytes: vec![1],
            signature: Some([9; 64]),
            switch_at: Some(77),
        };
        let bytes = encode_weights(&scheduled, 5);
        assert_eq!(decode_weights(&bytes, 5).unwrap(), scheduled);
        assert!(decode_weights(&bytes[..40], 5).is_err());
    }
}
