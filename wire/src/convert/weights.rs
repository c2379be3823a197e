//! A pushed weights bundle <-> its bytes and their [`WireWeightsHeader`].

use super::{Discarded, same_run};
use crate::payload::WireWeightsHeader;
use tracking::rollout::PushedWeights;

/// The header of a bundle of `len` bytes pushed as `version` to run `run`, signed with the
/// team key's `signature` if given.
pub fn encode_weights_header(
    version: u32,
    len: u64,
    run: u64,
    signature: Option<[u8; 64]>,
) -> WireWeightsHeader {
    WireWeightsHeader {
        run,
        version,
        signed: u32::from(signature.is_some()),
        len,
        signature: signature.unwrap_or([0; 64]),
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
        signature: (header.signed == 1).then_some(header.signature),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_round_trip_and_bad_lengths_are_discarded() {
        let header = encode_weights_header(3, 4, 9, None);
        let pushed = decode_weights(&header, &[1, 2, 3, 4], 9).unwrap();
        assert_eq!(
            (pushed.version, pushed.bytes.as_slice()),
            (3, &[1, 2, 3, 4][..])
        );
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
