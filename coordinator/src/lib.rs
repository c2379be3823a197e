//! Expert data, training, evaluation and the paper's figures.

pub mod cli;
pub mod dataset;
pub mod eval;
pub mod figures;
pub mod team;
pub mod train;
