//! A pushed weights bundle <-> its bytes and their [`WireWeightsHeader`].

use super::{Discarded, SliceMessage, same_run};
use crate::payload::WireWeightsHeader;
use std::borrow::Cow;
use tracking::rollout::PushedWeights;

/// A bundle's bytes are the sample's slice, their length stated in the header too.
impl SliceMessage for PushedWeights {
    type Header = WireWeightsHeader;
    type Value = u8;
    const WHAT: &'static str = "a weights bundle";

    fn to_parts(&self, run: u64) -> (WireWeightsHeader, Cow<'_, [u8]>) {
        let header = WireWeightsHeader {
            run,
            version: self.version,
            signed: u32::from(self.signature.is_some()),
            len: self.bytes.len() as u64,
            signature: self.signature.unwrap_or([0; 64]),
            has_switch: u32::from(self.switch_at.is_some()),
            switch_step: self.switch_at.unwrap_or(0),
            ..WireWeightsHeader::default()
        };
        (header, Cow::Borrowed(&self.bytes))
    }

    /// The bundle, not yet validated; one whose stated length is not the length received
    /// is discarded.
    fn from_parts(header: &WireWeightsHeader, bytes: &[u8], run: u64) -> Result<Self, Discarded> {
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
        let (header, _) = sent.to_parts(9);
        let decode = PushedWeights::from_parts;
        assert_eq!(decode(&header, &[1, 2, 3, 4], 9).unwrap(), sent);
        assert!(matches!(
            decode(&header, &[1, 2, 3], 9),
            Err(Discarded::WrongLength {
                stated: 4,
                received: 3,
                ..
            })
        ));
        assert!(matches!(
            decode(&header, &[1, 2, 3, 4], 8),
            Err(Discarded::ForeignRun { .. })
        ));
    }
}
