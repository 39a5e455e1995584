//! Time as the system counts it: ticks of the 50 ms control period.
//!
//! Pure code never reads a clock. It receives the tick it is working on; wall-clock stamps in
//! frame headers are written by the process adapters only.

/// The control period: one tick is 50 ms, as in the paper (section 6).
pub const TICK_PERIOD_NS: u64 = 50_000_000;

/// The control period in seconds, for the plant's integration step.
pub const TICK_SECONDS: f64 = TICK_PERIOD_NS as f64 * 1e-9;

/// A tick number: tick k covers the time [k, k+1) · 50 ms from the start of a run.
pub type Tick = u64;
