//! The episode record, in one place: the types of a step ([`StepRecord`], with its robots'
//! reports and its world), their JSON Schemas ([`schema`], generated from the types), the
//! files that hold them ([`recording`]: JSON lines and MCAP, read and written), and what
//! shows them ([`render`]: PNG and GIF frames; [`view`]: Foxglove's messages, in MCAP and
//! live).
//!
//! It depends on the domain (`tracking`) and on no simulator: a record that a real team
//! wrote reads, renders and plays the same way as one world-sim wrote. The modules form one
//! order, each using only those before it: the types, `render`, `view`, `recording`, and
//! `schema` beside them.

mod record;
pub mod recording;
pub mod render;
pub mod schema;
pub mod view;

pub use record::{RobotRecord, StepRecord, WorldSnapshot};
