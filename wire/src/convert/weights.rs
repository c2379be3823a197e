//! A pushed weights bundle <-> its bytes and their [`WireWeightsHeader`].

use super::{Discarded, same_run};
use crate::payload::WireWeightsHeader;
use tracking::rollout::PushedWeights;

/// The header of `pushed` in run `run` (its bytes are the sample's payload).
pub fn encode_weights_header(pushed: &PushedWeights, run: u64) -> WireWeightsHeader {
    WireWeightsHeader {
        run,
        version: pushed.version,
        signed: u32::from(pushed.signature.is_some()),
        len: pushed.bytes.len() as u64,
        signature: pushed.signature.unwrap_or([0; 64]),
        has_switch: u32::from(pushed.switch_at.is_some()),
        switch_step: pushed.switch_at.unwrap_or(0),
        ..WireWeightsHeader::default()
    }
}

/// The bundle a weights sample of run `run` carries, not yet validated; a sample whose
/// stated length is not the length received is discarded.
pub fn decode_weights(
    header: &WireWeightsHeader,
    bytes: &[u8],
    run: u64,
) -> Result<PushedWeights, Discarded> {
    same_run(run, header.run)?;
    if usize::try_from(header.len).ok() != Some(bytes.len()) {
        return Err(Discarded::WrongLength {
            version: header.version,
            stated: header.len,
            received: bytes.len(),
        });
    }
    Ok(PushedWeights {
        version: header.version,
        bytes: bytes.to_vec(),
        signature: flag(header.signed, "signed")?.then_some(header.signature),
        switch_at: flag(header.has_switch, "switch")?.then_some(header.switch_step),
    })
}

/// A flag's value; anything but 0 and 1 is malformed (the crate's one rule for a bad field).
fn flag(value: u32, what: &str) -> Result<bool, Discarded> {
    match value {
        0 => Ok(false),
        1 => Ok(true),
        other => Err(Discarded::Malformed(format!("{what} flag {other}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_round_trip_and_bad_lengths_are_discarded() {
        let sent = PushedWeights {
            version: 3,
            bytes: vec![1, 2, 3, 4],
            signature: Some([7; 64]),
            switch_at: Some(40),
        };
        let header = encode_weights_header(&sent, 9);
        assert_eq!(decode_weights(&header, &[1, 2, 3, 4], 9).unwrap(), sent);
        assert!(matches!(
            decode_weights(&header, &[1, 2, 3], 9),
            Err(Discarded::WrongLength {
                stated: 4,
                received: 3,
                ..
            })
        ));
        assert!(matches!(
            decode_weights(&header, &[1, 2, 3, 4], 8),
            Err(Discarded::ForeignRun { .. })
        ));
    }
}
