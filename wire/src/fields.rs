//! One field list per payload: [`payload!`] declares a `#[repr(C)]` payload for iceoryx2
//! and, from the same fields in the same order, its bytes on zenoh ([`Fields`]), so that the
//! two transports cannot carry different fields.
//!
//! On zenoh each field is little-endian; [`Pad`] (alignment only) is not sent, and a
//! [`Capped`] list is sent as its count and that many entries, so that the bytes are sized to
//! what the message holds while the shared-memory payload keeps its fixed capacity.

use crate::discarded::Discarded;
use iceoryx2::prelude::ZeroCopySend;

/// Little-endian values appended to a buffer: what [`Fields`] writes into.
#[derive(Default)]
pub struct Writer(pub(crate) Vec<u8>);

/// Little-endian values off the front of a byte slice: what [`Fields`] reads from.
pub struct Reader<'a>(pub(crate) &'a [u8]);

impl<'a> Reader<'a> {
    pub(crate) fn take<const N: usize>(&mut self) -> Result<[u8; N], Discarded> {
        let (head, rest) = self
            .0
            .split_first_chunk::<N>()
            .ok_or_else(|| Discarded::Malformed("the message is cut short".to_owned()))?;
        self.0 = rest;
        Ok(*head)
    }

    /// The rest, all of it.
    pub(crate) fn rest(&mut self) -> &'a [u8] {
        std::mem::take(&mut self.0)
    }

    /// Checks that nothing follows the message.
    pub(crate) fn end(&self) -> Result<(), Discarded> {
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

/// A value as its fields' bytes, in declaration order: what zenoh carries of a payload.
pub trait Fields {
    /// Appends the value's bytes.
    fn put(&self, w: &mut Writer);
    /// Reads the value's bytes into `into`, in place (a payload can be kilobytes).
    fn get(r: &mut Reader<'_>, into: &mut Self) -> Result<(), Discarded>;
}

macro_rules! le_fields {
    ($($t:ty),*) => {$(
        impl Fields for $t {
            fn put(&self, w: &mut Writer) {
                w.0.extend(self.to_le_bytes());
            }

            fn get(r: &mut Reader<'_>, into: &mut Self) -> Result<(), Discarded> {
                *into = <$t>::from_le_bytes(r.take()?);
                Ok(())
            }
        }
    )*};
}
le_fields!(u8, u16, u32, u64, f32);

impl<const N: usize> Fields for [u8; N] {
    fn put(&self, w: &mut Writer) {
        w.0.extend_from_slice(self);
    }

    fn get(r: &mut Reader<'_>, into: &mut Self) -> Result<(), Discarded> {
        *into = r.take()?;
        Ok(())
    }
}

/// Padding that keeps a payload's layout explicit; not sent on zenoh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
pub struct Pad<const N: usize>([u8; N]);

impl<const N: usize> Default for Pad<N> {
    fn default() -> Self {
        Pad([0; N])
    }
}

impl<const N: usize> Fields for Pad<N> {
    fn put(&self, _: &mut Writer) {}

    fn get(_: &mut Reader<'_>, into: &mut Self) -> Result<(), Discarded> {
        *into = Pad([0; N]);
        Ok(())
    }
}

/// At most `N` entries and how many there are. A count above `N` (only a corrupt payload
/// has one) is kept as read: the decoder clips it to the capacity and says so.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct Capped<T: ZeroCopySend, const N: usize> {
    pub count: u32,
    pub items: [T; N],
}

impl<T: ZeroCopySend + Copy + Default, const N: usize> Default for Capped<T, N> {
    fn default() -> Self {
        Capped {
            count: 0,
            items: [T::default(); N],
        }
    }
}

impl<T: ZeroCopySend, const N: usize> Capped<T, N> {
    /// The entries the count names, no more than the capacity.
    pub fn as_slice(&self) -> &[T] {
        &self.items[..(self.count as usize).min(N)]
    }

    /// Whether the count names more entries than the capacity holds.
    pub fn overflows(&self) -> bool {
        self.count as usize > N
    }
}

impl<T: ZeroCopySend + Copy + Default, const N: usize> Capped<T, N> {
    /// Replaces the entries by the first `N` of `items`.
    pub fn fill(&mut self, items: impl IntoIterator<Item = T>) {
        let mut count = 0;
        for (slot, item) in self.items.iter_mut().zip(items) {
            *slot = item;
            count += 1;
        }
        self.count = count;
    }
}

impl<T: ZeroCopySend + Fields + Default, const N: usize> Fields for Capped<T, N> {
    fn put(&self, w: &mut Writer) {
        let items = self.as_slice();
        (items.len() as u32).put(w);
        for item in items {
            item.put(w);
        }
    }

    /// Entries beyond the capacity are read (the bytes must hold them) and dropped.
    fn get(r: &mut Reader<'_>, into: &mut Self) -> Result<(), Discarded> {
        u32::get(r, &mut into.count)?;
        let mut spare = T::default();
        for i in 0..into.count as usize {
            Fields::get(r, into.items.get_mut(i).unwrap_or(&mut spare))?;
        }
        Ok(())
    }
}

/// Declares a payload: a `#[repr(C)]`, zero-copy struct for iceoryx2 (its `type_name` and
/// derives given as attributes) and its [`Fields`], from one list of fields.
macro_rules! payload {
    (
        $(#[$attr:meta])*
        pub struct $name:ident {
            $($(#[$field_attr:meta])* pub $field:ident: $ty:ty,)*
        }
    ) => {
        #[derive(Clone, Copy, Debug, iceoryx2::prelude::ZeroCopySend)]
        #[repr(C)]
        $(#[$attr])*
        pub struct $name {
            $($(#[$field_attr])* pub $field: $ty,)*
        }

        impl $crate::fields::Fields for $name {
            fn put(&self, w: &mut $crate::fields::Writer) {
                $($crate::fields::Fields::put(&self.$field, w);)*
            }

            fn get(
                r: &mut $crate::fields::Reader<'_>,
                into: &mut Self,
            ) -> Result<(), $crate::discarded::Discarded> {
                $($crate::fields::Fields::get(r, &mut into.$field)?;)*
                Ok(())
            }
        }
    };
}
pub(crate) use payload;

/// The zenoh bytes of `payload`.
pub(crate) fn to_bytes(payload: &impl Fields) -> Vec<u8> {
    let mut w = Writer::default();
    payload.put(&mut w);
    w.0
}

/// Reads a payload off the front of `bytes` into `into`; returns what follows it.
pub(crate) fn from_bytes<'a, T: Fields>(
    bytes: &'a [u8],
    into: &mut T,
) -> Result<&'a [u8], Discarded> {
    let mut r = Reader(bytes);
    T::get(&mut r, into)?;
    Ok(r.rest())
}
