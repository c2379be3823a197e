//! Expert data, training, evaluation, the paper's figures, and weights pushes to a running
//! team.

pub mod cli;
pub mod dataset;
pub mod eval;
pub mod figures;
pub mod push;
pub mod team;
pub mod train;
