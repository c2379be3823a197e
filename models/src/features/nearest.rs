//! The `K` nearest things a robot senses, in a fixed array: ranked by distance, ties to the
//! lowest id, so a feature vector does not depend on the order the sensor lists things in.

/// Something with an offset, ranked by distance then id.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Entry {
    d2: f32,
    id: u32,
    pub dx: f32,
    pub dy: f32,
    /// Per-entry flags carried into the slot (contested, or within `r_c`).
    pub flags: [f32; 2],
}

impl Entry {
    pub fn new(id: u32, dx: f32, dy: f32, flags: [f32; 2]) -> Entry {
        Entry {
            d2: dx * dx + dy * dy,
            id,
            dx,
            dy,
            flags,
        }
    }

    fn before(&self, other: &Entry) -> bool {
        (self.d2, self.id) < (other.d2, other.id)
    }
}

/// The `K` nearest entries seen so far, ascending, in a fixed array: no allocation, and for
/// the few dozen targets a robot sees an insertion is cheaper than a sort.
#[derive(Clone, Copy, Debug)]
pub(super) struct Nearest<const K: usize> {
    entries: [Entry; K],
    len: usize,
}

impl<const K: usize> Default for Nearest<K> {
    fn default() -> Self {
        Nearest {
            entries: [Entry::default(); K],
            len: 0,
        }
    }
}

impl<const K: usize> Nearest<K> {
    pub fn of(entries: impl Iterator<Item = Entry>) -> Self {
        let mut nearest = Nearest::default();
        for e in entries {
            nearest.push(e);
        }
        nearest
    }

    pub fn push(&mut self, e: Entry) {
        if self.len == K && !e.before(&self.entries[K - 1]) {
            return;
        }
        let mut i = self.len.min(K - 1);
        while i > 0 && e.before(&self.entries[i - 1]) {
            self.entries[i] = self.entries[i - 1];
            i -= 1;
        }
        self.entries[i] = e;
        self.len = (self.len + 1).min(K);
    }

    pub fn as_slice(&self) -> &[Entry] {
        &self.entries[..self.len]
    }
}
