//! One test binary for the crate (each file under `tests/` would be a binary of its own,
//! each linking the whole stack): every module below is what was one file.

mod bad_sensor_data;
mod exit_codes;
mod safety;
mod weights_without_world;
mod zenoh_radio;
