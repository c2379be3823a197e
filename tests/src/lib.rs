//! Whole-system tests in one process live in `tests/`; the tests across processes take the
//! launcher's binary and live in `launch/tests/`.
