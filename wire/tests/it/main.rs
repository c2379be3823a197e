//! One test binary for the crate (each file under `tests/` would be a binary of its own,
//! each linking the whole stack): every module below is what was one file.

mod port_ids;
mod zenoh_presence;
