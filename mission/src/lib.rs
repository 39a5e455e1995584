//! The mission: the event-driven mission state machine and the in-process lockstep engine. The map
//! drawings, graph map and scenarios are the `map` crate's; the `pfnav` command line is `pfnav`'s.

pub mod engine;
pub mod metrics;
pub mod mission;
pub mod record;
