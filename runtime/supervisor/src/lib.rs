//! The supervisor's decisions, as pure code: the process-spawning shell (`launch::supervisor`)
//! keeps the children and the ports, and asks this crate what each thing it sees means.
//!
//! - [`restart`]: when a dead process starts again (window, most restarts, backoff).
//! - [`death`]: what one death means: restart now or later, stay down, or end the run.
//! - [`liveness`]: whether a process is silent past its staleness limit or its watchdog's.
//! - [`events`]: which mission events are new (a restarted MapNavi repeats its last).
//! - [`takeover`]: whether a dead primary's standby is promoted.
//! - [`remote`]: what the reports of another host's module say (ready, gaps).
//! - [`machine`]: the supervisor as one state machine over all of these: what the shell saw in,
//!   what to do out (start, kill, promote, reply, publish the mission, end the run).
//!
//! Nothing here reads a clock, starts a process or touches shared memory: every time is an
//! argument (any `Instant` the caller took), so every decision is unit-tested here.

pub mod death;
pub mod events;
pub mod liveness;
pub mod machine;
pub mod remote;
pub mod restart;
pub mod takeover;

pub use death::{Death, EndCause, Exit, KillReason, Kind, RestartPolicy, Verdict};
pub use restart::{RestartDecision, RestartWindow};
