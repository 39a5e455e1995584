//! Time as the system counts it: ticks of the control period.
//!
//! Pure code never reads a clock. It receives the tick it is working on and the run's
//! [`TickPeriod`]; wall-clock stamps in frame headers are written by the process adapters only.

/// A tick number: tick k covers the time [k, k+1) × the run's [`TickPeriod`] from its start.
pub type Tick = u64;

/// How long one tick lasts: 50 ms by default, as in the paper (section 6); a scenario's
/// `[timing] tick_ms` sets it, 1 to 50 ms. The plant integrates over it, so the robot's speeds
/// (cm/s, rad/s) mean the same at any period; what is counted in ticks (a module's patience, a
/// frame's age) counts ticks of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TickPeriod {
    ns: u64,
}

impl TickPeriod {
    /// The paper's period, 50 ms: a run's unless its scenario says otherwise.
    pub const DEFAULT: Self = Self { ns: 50_000_000 };
    /// The shortest period a scenario may set, ms (a 1 kHz loop).
    pub const MIN_MS: u64 = 1;
    /// The longest period a scenario may set, ms (the paper's).
    pub const MAX_MS: u64 = 50;

    /// The period of `ms` milliseconds, if it is within [`Self::MIN_MS`]..=[`Self::MAX_MS`].
    pub const fn from_ms(ms: u64) -> Option<Self> {
        if ms < Self::MIN_MS || ms > Self::MAX_MS {
            return None;
        }
        Some(Self { ns: ms * 1_000_000 })
    }

    /// The period of `ns` nanoseconds, if it is within [`Self::MIN_MS`]..=[`Self::MAX_MS`] ms.
    pub const fn from_ns(ns: u64) -> Option<Self> {
        if ns < Self::MIN_MS * 1_000_000 || ns > Self::MAX_MS * 1_000_000 {
            return None;
        }
        Some(Self { ns })
    }

    /// The period of `us` microseconds as a frame carries it; 0 (a writer that predates the
    /// setting) and anything out of range read as [`Self::DEFAULT`].
    pub const fn from_frame_us(us: u32) -> Self {
        match Self::from_ns(us as u64 * 1_000) {
            Some(period) => period,
            None => Self::DEFAULT,
        }
    }

    /// The period in nanoseconds.
    pub const fn ns(self) -> u64 {
        self.ns
    }

    /// The period in microseconds, as a frame carries it.
    pub const fn us(self) -> u32 {
        (self.ns / 1_000) as u32
    }

    /// The period in seconds: the plant's integration step.
    pub fn seconds(self) -> f64 {
        self.ns as f64 * 1e-9
    }

    /// The period in milliseconds, as a scenario and a run's summary say it.
    pub fn ms(self) -> f64 {
        self.ns as f64 * 1e-6
    }

    /// The nominal time of `tick` from the run's start, ns (saturating).
    pub const fn stamp_ns(self, tick: Tick) -> u64 {
        tick.saturating_mul(self.ns)
    }

    /// `ticks` of this period in seconds.
    pub fn ticks_seconds(self, ticks: u64) -> f64 {
        ticks as f64 * self.seconds()
    }
}

impl Default for TickPeriod {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl std::fmt::Display for TickPeriod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.ns.is_multiple_of(1_000_000) {
            write!(f, "{} ms", self.ns / 1_000_000)
        } else {
            write!(f, "{} µs", self.ns / 1_000)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_period_is_taken_between_one_and_fifty_ms_and_a_frame_out_of_range_reads_as_the_default() {
        assert_eq!(TickPeriod::from_ms(0), None);
        assert_eq!(TickPeriod::from_ms(51), None);
        let fast = TickPeriod::from_ms(1).unwrap();
        assert_eq!(fast.ns(), 1_000_000);
        assert_eq!(fast.us(), 1_000);
        assert_eq!(fast.ms(), 1.0);
        assert_eq!(TickPeriod::from_frame_us(fast.us()), fast);
        assert_eq!(TickPeriod::from_ns(2_500_000).unwrap().us(), 2_500);
        assert_eq!(TickPeriod::from_ns(999_999), None);
        assert_eq!(TickPeriod::from_frame_us(0), TickPeriod::DEFAULT);
        assert_eq!(TickPeriod::from_frame_us(999), TickPeriod::DEFAULT);
        assert_eq!(TickPeriod::from_frame_us(60_000), TickPeriod::DEFAULT);
        assert_eq!(TickPeriod::DEFAULT.seconds(), 0.05);
        assert_eq!(TickPeriod::DEFAULT.stamp_ns(3), 150_000_000);
        assert_eq!(TickPeriod::DEFAULT.stamp_ns(u64::MAX), u64::MAX);
        assert_eq!(fast.to_string(), "1 ms");
    }
}
