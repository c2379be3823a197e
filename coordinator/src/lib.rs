//! Expert data, training, evaluation and the paper's figures.

pub mod dataset;
