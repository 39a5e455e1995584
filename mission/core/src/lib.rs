//! The mission: the event-driven mission state machine that follows MapNavi's events along the
//! landmark path and decides the active set ([`mission`], the paper's Figs. 9 and 10), the
//! in-process lockstep engine that wires plant, modules, composer and mission into one
//! deterministic run ([`engine`]: the reference a process run must match tick for tick), and the
//! ground-truth metrics of a run ([`metrics`]). Pure: no clock (the tick is an argument), no I/O,
//! no process and no iceoryx2; everything comes from the scenario and the seed.
//!
//! # Examples
//!
//! ```
//! use mission::engine::{RunMethod, RunOptions, run};
//!
//! let scenario = map::scenario::load("small").unwrap();
//! let options = RunOptions { method: RunMethod::Pf, seed: 1, keep_trajectory: false };
//! let (first, _) = run(&scenario, options).unwrap();
//! let (again, _) = run(&scenario, options).unwrap();
//! assert!(first.reached_goal);
//! assert_eq!(first.trajectory_hash, again.trajectory_hash);
//! ```

pub mod engine;
pub mod metrics;
pub mod mission;
pub mod registry;
