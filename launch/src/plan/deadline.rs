//! The hop deadline on a crowded host.
//!
//! A robot waiting for a neighbour's message waits, on a host with more robots than cores,
//! for the neighbour's turn on a core: behind up to `robots / cores` runnable processes, each
//! given a scheduler slice of about a millisecond. A fixed 50 ms deadline then drops messages
//! of robots that were merely queued: at 256 robots on 2 cores, 61 messages in 200 steps, and
//! none with 150 ms (docs/results.md, "Scale"). So without a deadline of the user's, the
//! launcher gives the robots one that grows with how many share a core.

use robot_node::cli::DEFAULT_HOP_DEADLINE_US;

/// The scheduler's time per robot sharing a core.
const PER_ROBOT_ON_A_CORE_US: u64 = 1_000;

/// The hop deadline for `robots` processes on `cores` cores, when it must exceed the robots'
/// own default; `None` leaves that default.
pub fn crowded_hop_deadline_us(robots: u32, cores: usize) -> Option<u64> {
    let per_core = u64::from(robots).div_ceil(cores.max(1) as u64);
    let deadline = per_core * PER_ROBOT_ON_A_CORE_US;
    (deadline > DEFAULT_HOP_DEADLINE_US).then_some(deadline)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_deadline_grows_only_on_a_crowded_host() {
        assert_eq!(crowded_hop_deadline_us(20, 2), None);
        assert_eq!(crowded_hop_deadline_us(100, 2), None);
        assert_eq!(crowded_hop_deadline_us(128, 2), Some(64_000));
        assert_eq!(crowded_hop_deadline_us(256, 2), Some(128_000));
        assert_eq!(crowded_hop_deadline_us(256, 8), None);
        assert_eq!(crowded_hop_deadline_us(512, 0), Some(512_000));
    }
}
