//! The reference interpreter for the RAPID that skillc emits: it reads module text (its own
//! grammar, `grammar/rapid.pest`), never the emitter's model, and runs the motion tasks and
//! the background task on a [`crate::controller::Controller`], so what a controller would
//! load is what is tested.

pub mod ast;
pub mod builtins;
pub mod code;
pub mod engine;
pub mod error;
pub mod eval;
pub mod exec;
mod fast;
pub mod fc_turn;
pub mod funcs;
pub mod flat;
pub mod instr;
pub mod load;
pub mod parse;
pub mod runs;
pub mod sched;
pub mod spindle;
pub mod spiral;
pub mod stmt;
pub mod sync;
pub mod value;
pub mod waits;
pub mod world;

pub use error::VmError;
