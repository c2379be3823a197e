//! What the tests of the `world-sim` binary share.

use std::process::{Command, Output};

/// Runs `world-sim` with `args`, logging at its default level.
pub fn world_sim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_world-sim"))
        .args(args)
        .env_remove("RUST_LOG")
        .output()
        .expect("the binary runs")
}
