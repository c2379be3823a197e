//! Whole-system tests in one process live in `tests/`; the tests across processes take the
//! launcher's binary and live in `launch/tests/`.
//!
//! The library holds what tests of several crates share: [`python`], the independent readers
//! that check the files and servers the team writes for other tools.

pub mod python;
