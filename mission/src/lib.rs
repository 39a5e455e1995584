//! The mission: graph map, map drawings and scenarios, the event-driven mission state machine,
//! the in-process lockstep engine, and the `pfnav` command line.

pub mod bench;
pub mod cli;
pub mod drawing;
pub mod engine;
pub mod experiment;
pub mod graph;
pub mod launch;
pub mod metrics;
pub mod mission;
pub mod node;
pub mod record;
pub mod render;
pub mod scenario;
pub mod supervisor;
