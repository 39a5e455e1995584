//! The mission: the event-driven mission state machine, the in-process lockstep engine, and the
//! `pfnav` command line. The map drawings, graph map and scenarios are the `map` crate's.

pub mod bench;
pub mod cli;
pub mod engine;
pub mod experiment;
pub mod launch;
pub mod metrics;
pub mod mission;
pub mod node;
pub mod record;
pub mod supervisor;
