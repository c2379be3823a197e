//! burn's seed is one per process (`device.seed`) and a network's parameters are drawn when
//! first used, while the tests of this binary run in parallel threads: a test that seeds
//! holds this lock from seeding until its parameters are drawn, so that it gets the weights
//! its seed gives whatever else runs beside it.

use std::sync::{Mutex, MutexGuard};

static SEEDED: Mutex<()> = Mutex::new(());

/// Held from `device.seed(..)` until the network's parameters are drawn.
pub fn lock() -> MutexGuard<'static, ()> {
    SEEDED
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}
