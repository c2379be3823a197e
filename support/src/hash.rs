//! The content hash of stored bytes.

use std::hash::Hasher;

/// FNV-1a, 64 bits, of `bytes`: tiny, fast, and enough to catch truncated or damaged bytes
/// (not an adversary). Weights bundles and data sets store it, so its values never change.
pub fn content_hash(bytes: &[u8]) -> u64 {
    let mut hasher = fnv::FnvHasher::default();
    hasher.write(bytes);
    hasher.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-written FNV-1a the bundles and data sets were hashed with before this crate.
    fn fnv1a64_by_hand(bytes: &[u8]) -> u64 {
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for &b in bytes {
            hash ^= u64::from(b);
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
        hash
    }

    #[test]
    fn gives_the_published_fnv1a_64_values() {
        assert_eq!(content_hash(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(content_hash(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(content_hash(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn gives_what_the_hand_copies_gave() {
        let mut bytes: Vec<u8> = (0..=255u8).collect();
        bytes.extend((0..4096u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8));
        for len in [0, 1, 2, 7, 8, 255, 256, 1000, bytes.len()] {
            assert_eq!(
                content_hash(&bytes[..len]),
                fnv1a64_by_hand(&bytes[..len]),
                "{len} bytes"
            );
        }
    }
}
