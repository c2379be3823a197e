//! What every crate of the workspace needs once: the logging set-up of a binary
//! ([`logging::init`]) and how it shows an error ([`error_line`]), writing a file atomically
//! ([`write_atomically`]), and the content hash stored in bundles and data sets
//! ([`content_hash`]), the wall-clock time records store ([`unix_time_ns`]), and how many
//! cores the machine has ([`cores`]), a child's command line ([`CommandLine`]), and how long
//! a thread waited for a CPU ([`RunQueueClock`]).
//!
//! It depends on no workspace crate, no transport and no learning library, so that any crate
//! can use it.

mod command_line;
mod cores;
mod error;
mod fs;
mod hash;
pub mod logging;
mod run_queue;
mod time;

pub use command_line::CommandLine;
pub use cores::cores;
pub use error::error_line;
pub use fs::{WriteError, write_atomically, write_secret_atomically};
pub use hash::content_hash;
pub use run_queue::RunQueueClock;
pub use time::unix_time_ns;
