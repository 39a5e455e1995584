//! The mission: graph map, map drawings and scenarios, the event-driven mission state machine,
//! the in-process lockstep engine, and the `pfnav` command line.

pub mod cli;
