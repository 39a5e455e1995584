//! The gap probe: how much of a measurement window the machine itself was gone.
//!
//! One thread per CPU, pinned to it, at a SCHED_FIFO priority above the composer's, sleeps 1 ms
//! at a time (`clock_nanosleep`, absolute) and records every wake-up more than 2 ms late as a
//! [`Stall`] from the time it should have woken to the time it did. At the highest priority on an
//! otherwise CFS-loaded CPU, such a thread wakes within tens of µs of its timer whenever the vCPU
//! runs; a 2 ms oversleep means the vCPU was not running (the hypervisor took it) for nearly all
//! of that interval. Stalls shorter than 2 ms go unseen, which is below the 5 ms deadline budget.
//!
//! Why a sleeper, not a spinner: a spinner reading the clock sees every gap to the µs, but it
//! takes its whole CPU. At SCHED_FIFO that starves the loads the measurement needs (the CPU hog),
//! triggers the kernel's RT throttling (sched_rt_runtime_us = 950000: 50 ms of every second go to
//! other classes), and those 50 ms would be recorded as the machine's stalls although they are
//! the kernel's, not the hypervisor's. The sleeper costs about 1 % of a CPU and measures only
//! what it claims. Without SCHED_FIFO (not root) it still runs, but then a late wake may be CFS
//! scheduling, and the report says the probe was not real-time.

use super::per_cpu::PerCpu;
use std::sync::atomic::{AtomicBool, Ordering};

/// Sleep of each probe cycle, in ns.
pub const PROBE_PERIOD_NS: u64 = 1_000_000;
/// Lateness of a probe wake-up from which it counts as a stall of the machine, in ns.
pub const STALL_THRESHOLD_NS: u64 = 2_000_000;
/// SCHED_FIFO priority of the probe threads: above the composer's
/// ([`super::tick::COMPOSER_PRIORITY`]).
pub const PROBE_PRIORITY: i32 = 90;
/// Stalls kept per CPU; more are counted but not stored (the probe does not allocate while it
/// runs).
pub const MAX_STALLS_PER_CPU: usize = 16_384;

/// An interval in which one CPU was gone: its probe should have woken at `from_ns` and woke at
/// `to_ns` (CLOCK_MONOTONIC ns).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stall {
    /// The CPU whose probe saw it.
    pub cpu: usize,
    /// When the probe should have woken, in CLOCK_MONOTONIC ns.
    pub from_ns: u64,
    /// When it woke, in CLOCK_MONOTONIC ns.
    pub to_ns: u64,
}

impl Stall {
    /// How long the CPU was gone at least, in ns.
    pub fn length_ns(&self) -> u64 {
        self.to_ns.saturating_sub(self.from_ns)
    }

    /// Whether the stall overlaps the closed interval `[from_ns, to_ns]`.
    pub fn overlaps(&self, from_ns: u64, to_ns: u64) -> bool {
        self.from_ns <= to_ns && from_ns <= self.to_ns
    }
}

/// What one CPU's probe saw over its window.
#[derive(Clone, Debug, PartialEq)]
pub struct CpuProbe {
    /// The CPU probed.
    pub cpu: usize,
    /// Whether the probe ran under SCHED_FIFO (its stalls are then the machine's).
    pub fifo: bool,
    /// Whether it was pinned to its CPU.
    pub pinned: bool,
    /// Start and end of the window, in CLOCK_MONOTONIC ns.
    pub window_ns: (u64, u64),
    /// Wake-ups.
    pub wakes: u64,
    /// Stalls found, including those not stored.
    pub stall_count: u64,
    /// The stalls, oldest first (at most [`MAX_STALLS_PER_CPU`]).
    pub stalls: Vec<Stall>,
    /// Sum of all stall lengths, in ns.
    pub stalled_ns: u64,
    /// The latest wake-up of all, stall or not, in ns.
    pub max_lateness_ns: u64,
}

impl CpuProbe {
    /// Share of the window the CPU was seen gone, in [0, 1].
    pub fn stalled_share(&self) -> f64 {
        let window = self.window_ns.1.saturating_sub(self.window_ns.0);
        if window == 0 {
            0.0
        } else {
            self.stalled_ns as f64 / window as f64
        }
    }
}

/// Probe threads running on a set of CPUs until [`GapProbe::stop`].
#[derive(Debug)]
pub struct GapProbe(PerCpu<CpuProbe>);

impl GapProbe {
    /// Starts one thread per CPU of `cpus`.
    pub fn start(cpus: &[usize]) -> std::io::Result<Self> {
        PerCpu::start("gap-probe", cpus, probe).map(Self)
    }

    /// Stops and joins every thread; what each saw, in the order of the CPUs given.
    pub fn stop(self) -> Vec<CpuProbe> {
        self.0.stop()
    }
}

fn probe(cpu: usize, stop: &AtomicBool) -> CpuProbe {
    let pinned = ipc::set_affinity(&[cpu]).is_ok();
    let fifo = ipc::set_fifo_priority(PROBE_PRIORITY).is_ok();
    let mut stalls = Vec::with_capacity(MAX_STALLS_PER_CPU);
    let (mut wakes, mut stall_count, mut stalled_ns, mut max_lateness_ns) = (0, 0, 0, 0);
    let start_ns = ipc::monotonic_ns();
    let mut next_ns = start_ns + PROBE_PERIOD_NS;
    while !stop.load(Ordering::Relaxed) {
        ipc::sleep_until_ns(next_ns);
        let woke_ns = ipc::monotonic_ns();
        wakes += 1;
        let lateness_ns = woke_ns.saturating_sub(next_ns);
        max_lateness_ns = lateness_ns.max(max_lateness_ns);
        if lateness_ns > STALL_THRESHOLD_NS {
            stall_count += 1;
            stalled_ns += lateness_ns;
            if stalls.len() < MAX_STALLS_PER_CPU {
                stalls.push(Stall {
                    cpu,
                    from_ns: next_ns,
                    to_ns: woke_ns,
                });
            }
        }
        next_ns = woke_ns + PROBE_PERIOD_NS;
    }
    CpuProbe {
        cpu,
        fifo,
        pinned,
        window_ns: (start_ns, ipc::monotonic_ns()),
        wakes,
        stall_count,
        stalls,
        stalled_ns,
        max_lateness_ns,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stalls_overlap_intervals_that_share_a_point_with_them() {
        let stall = Stall {
            cpu: 0,
            from_ns: 100,
            to_ns: 200,
        };
        // (interval, overlaps)
        let cases = [
            ((0, 99), false),
            ((0, 100), true),
            ((150, 160), true),
            ((50, 250), true),
            ((200, 300), true),
            ((201, 300), false),
        ];
        for ((from, to), expected) in cases {
            assert_eq!(stall.overlaps(from, to), expected, "[{from}, {to}]");
        }
        assert_eq!(stall.length_ns(), 100);
    }

    #[test]
    fn a_probe_accounts_for_its_whole_window_in_wake_periods_and_lateness() {
        // Any CPU this process may use (a cpuset may leave out CPU 0).
        let cpu = ipc::allowed_cpus().unwrap()[0];
        let probe = GapProbe::start(&[cpu]).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(300));
        let seen = probe.stop();
        assert_eq!(seen.len(), 1);
        let probe = &seen[0];
        assert_eq!(probe.cpu, cpu);
        assert!(probe.pinned, "{probe:?}");
        let window = probe.window_ns.1 - probe.window_ns.0;
        // Each cycle sleeps until a full period after the previous wake-up (an absolute sleep
        // never returns early): the wake-ups fit in the window, however fast the machine.
        assert!(probe.wakes * PROBE_PERIOD_NS <= window, "{probe:?}");
        // And each cycle is a period plus its lateness: a lateness past the threshold is a
        // stall, counted in full; the others are at most the threshold each. What is left is
        // the tail from the last wake-up to the end of the window (a flag check and a clock
        // read). So however long the machine stalled (this VM loses its vCPUs for up to 90 ms,
        // and the test thread may not even have started the probe for a while), the probe
        // cannot lose time: every part of the window is a wake period or seen lateness. The
        // tail's allowance, 50 ms, is for a probe not under SCHED_FIFO (no root) preempted
        // there; under SCHED_FIFO it is microseconds.
        const TAIL_NS: u64 = 50_000_000;
        let bound = probe.wakes * PROBE_PERIOD_NS
            + probe.stalled_ns
            + (probe.wakes - probe.stall_count) * STALL_THRESHOLD_NS
            + TAIL_NS;
        assert!(
            window <= bound,
            "window {window} ns > {bound} ns: {probe:?}"
        );
        assert_eq!(probe.stall_count as usize, probe.stalls.len());
        assert!(probe.stall_count <= probe.wakes);
        let stored: u64 = probe.stalls.iter().map(Stall::length_ns).sum();
        assert_eq!(stored, probe.stalled_ns);
        assert!((0.0..=1.0).contains(&probe.stalled_share()));
        for stall in &probe.stalls {
            assert_eq!(stall.cpu, cpu);
            assert!(stall.length_ns() > STALL_THRESHOLD_NS, "{stall:?}");
            assert!(stall.length_ns() <= probe.max_lateness_ns, "{stall:?}");
            assert!(
                stall.overlaps(probe.window_ns.0, probe.window_ns.1),
                "{stall:?}"
            );
        }
        assert!(probe.max_lateness_ns <= window);
    }
}
