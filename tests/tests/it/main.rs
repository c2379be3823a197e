//! One test binary for the whole-system tests in one process (each file under `tests/` would
//! be a binary of its own, each linking the whole stack): every module below is what was one
//! file.

mod one_build;
mod runtime_in_process;
