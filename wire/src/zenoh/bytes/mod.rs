//! The bytes on zenoh: a small little-endian header and the payload, sized to what each
//! message holds (unlike a shared-memory payload, which has a fixed capacity). Every message
//! starts with the run's id, so one that crossed runs is recognised; bytes that do not hold
//! a message are [`Discarded`], never misread.

mod message;
mod team;

pub use message::{decode_message, encode_message};
pub use team::{
    decode_action, decode_control, decode_detections, decode_weights, encode_action,
    encode_control, encode_detections, encode_weights,
};

use crate::convert::Discarded;

/// Little-endian values appended to a buffer.
#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) -> &mut Writer {
        self.0.push(v);
        self
    }

    fn u16(&mut self, v: u16) -> &mut Writer {
        self.0.extend(v.to_le_bytes());
        self
    }

    fn u32(&mut self, v: u32) -> &mut Writer {
        self.0.extend(v.to_le_bytes());
        self
    }

    fn u64(&mut self, v: u64) -> &mut Writer {
        self.0.extend(v.to_le_bytes());
        self
    }

    fn f32(&mut self, v: f32) -> &mut Writer {
        self.0.extend(v.to_le_bytes());
        self
    }
}

/// Little-endian values off the front of a byte slice.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], Discarded> {
        let (head, rest) = self
            .0
            .split_first_chunk::<N>()
            .ok_or_else(|| Discarded::Malformed("the message is cut short".to_owned()))?;
        self.0 = rest;
        Ok(*head)
    }

    fn u8(&mut self) -> Result<u8, Discarded> {
        Ok(self.take::<1>()?[0])
    }

    fn u16(&mut self) -> Result<u16, Discarded> {
        self.take().map(u16::from_le_bytes)
    }

    fn u32(&mut self) -> Result<u32, Discarded> {
        self.take().map(u32::from_le_bytes)
    }

    fn u64(&mut self) -> Result<u64, Discarded> {
        self.take().map(u64::from_le_bytes)
    }

    fn f32(&mut self) -> Result<f32, Discarded> {
        self.take().map(f32::from_le_bytes)
    }

    /// Reads the run's id and checks that it is `expected`.
    fn run(&mut self, expected: u64) -> Result<(), Discarded> {
        let found = self.u64()?;
        if found == expected {
            Ok(())
        } else {
            Err(Discarded::ForeignRun { expected, found })
        }
    }

    /// A capacity for `count` entries of `size` bytes, never more than the bytes left hold:
    /// a count read off the wire is not trusted to allocate.
    fn capacity(&self, count: usize, size: usize) -> usize {
        count.min(self.0.len() / size)
    }

    /// The rest, all of it.
    fn rest(&mut self) -> &[u8] {
        std::mem::take(&mut self.0)
    }

    /// Checks that nothing follows the message.
    fn end(&self) -> Result<(), Discarded> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(Discarded::Malformed(format!(
                "{} bytes after the message",
                self.0.len()
            )))
        }
    }
}
