//! How many processes or threads this machine runs at once.

/// The cores this process may run on (1 when the system cannot tell).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
