//! One test binary for the crate (each file under `tests/` would be a binary of its own,
//! each linking the whole stack): every module below is what was one file.

mod admission;
mod chaos;
mod common;
mod episode_eval;
mod foxglove;
mod hosts;
mod launch_team;
mod memory_soak;
mod namespaces;
mod processes;
mod record_and_figures;
mod ros2;
mod safety;
mod sensor_logs;
