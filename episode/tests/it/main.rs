//! One test binary for the crate: every module below is what would be one file.

mod schemas;
