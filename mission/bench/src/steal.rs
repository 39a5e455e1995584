//! The VM's own report of lost time: the `steal` column of `/proc/stat`, read before and after a
//! section so that it can be printed beside the figures.
//!
//! On this machine the hypervisor under-reports steal (IPC_NOTES: 11-17 % of wall time lost in a
//! FIFO spinner, almost none of it in the steal counter), so it is context, not the verdict: the
//! gap probe ([`super::gap`]) measures the stalls themselves.

/// The summed `cpu` line of `/proc/stat`: steal and total time, in clock ticks (USER_HZ).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CpuTimes {
    /// Time the hypervisor ran something else while this guest wanted to run, in ticks.
    pub steal_ticks: u64,
    /// Sum of every column, in ticks.
    pub total_ticks: u64,
}

/// Parses the first (all-CPU) `cpu` line of a `/proc/stat` text; `None` when it is missing or has
/// fewer than the eight columns up to `steal`.
pub fn parse_proc_stat(text: &str) -> Option<CpuTimes> {
    let line = text.lines().find(|line| line.starts_with("cpu "))?;
    let columns: Vec<u64> = line
        .split_whitespace()
        .skip(1)
        .map(str::parse)
        .collect::<Result<_, _>>()
        .ok()?;
    // user nice system idle iowait irq softirq steal [guest guest_nice]; guest time is already
    // inside user and nice, so it is not added to the total again.
    let steal_ticks = *columns.get(7)?;
    let total_ticks = columns.iter().take(8).sum();
    Some(CpuTimes {
        steal_ticks,
        total_ticks,
    })
}

/// Reads `/proc/stat` now; `None` if it cannot be read or parsed (not Linux).
pub fn read_cpu_times() -> Option<CpuTimes> {
    parse_proc_stat(&std::fs::read_to_string("/proc/stat").ok()?)
}

/// Clock ticks per second of `/proc/stat` (USER_HZ, normally 100).
pub fn ticks_per_second() -> u64 {
    // SAFETY: sysconf takes a constant and reads no memory of ours.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    if hz > 0 { hz as u64 } else { 100 }
}

/// Steal reported between two readings, in ms (summed over all CPUs); `None` if either reading
/// is missing. A counter that went back (it never should) gives 0.
pub fn steal_ms_between(before: Option<CpuTimes>, after: Option<CpuTimes>, hz: u64) -> Option<f64> {
    let (before, after) = (before?, after?);
    let ticks = after.steal_ticks.saturating_sub(before.steal_ticks);
    Some(ticks as f64 * 1_000.0 / hz.max(1) as f64)
}

/// A section being measured: the CPU times at its start, to be closed with
/// [`StealWindow::steal_ms`].
#[derive(Clone, Copy, Debug)]
pub struct StealWindow {
    before: Option<CpuTimes>,
}

impl StealWindow {
    /// Reads the counters now.
    pub fn open() -> Self {
        Self {
            before: read_cpu_times(),
        }
    }

    /// Steal reported since [`StealWindow::open`], in ms over all CPUs.
    pub fn steal_ms(&self) -> Option<f64> {
        steal_ms_between(self.before, read_cpu_times(), ticks_per_second())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "cpu  100 2 30 4000 5 6 7 80 9 10\n\
                          cpu0 50 1 15 2000 2 3 3 40 4 5\n\
                          intr 12345\n";

    #[test]
    fn proc_stat_steal_is_the_eighth_column_of_the_cpu_line() {
        let times = parse_proc_stat(SAMPLE).unwrap();
        assert_eq!(times.steal_ticks, 80);
        assert_eq!(times.total_ticks, 100 + 2 + 30 + 4000 + 5 + 6 + 7 + 80);
    }

    #[test]
    fn proc_stat_without_a_steal_column_or_cpu_line_gives_nothing() {
        assert_eq!(parse_proc_stat("cpu  1 2 3 4 5 6 7\n"), None);
        assert_eq!(parse_proc_stat("intr 1\n"), None);
        assert_eq!(parse_proc_stat("cpu  1 2 x 4 5 6 7 8\n"), None);
    }

    #[test]
    fn steal_between_readings_is_converted_to_ms() {
        let at = |steal_ticks| {
            Some(CpuTimes {
                steal_ticks,
                total_ticks: 0,
            })
        };
        assert_eq!(steal_ms_between(at(80), at(83), 100), Some(30.0));
        assert_eq!(steal_ms_between(at(83), at(80), 100), Some(0.0));
        assert_eq!(steal_ms_between(None, at(80), 100), None);
    }

    #[test]
    fn this_machine_reports_steal_within_the_time_that_passed() {
        let times = read_cpu_times().unwrap();
        assert!(times.total_ticks > 0);
        assert!(times.steal_ticks <= times.total_ticks, "{times:?}");
        // Steal is time some CPU wanted to run and did not: over a window it cannot exceed the
        // window times the CPUs, plus one counter tick per CPU (the counters advance in whole
        // ticks, so a reading may include a tick begun before the window opened).
        let cpus = std::fs::read_to_string("/proc/stat")
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("cpu") && !l.starts_with("cpu "))
            .count() as f64;
        assert!(cpus >= 1.0);
        let tick_ms = 1_000.0 / ticks_per_second() as f64;
        let started = std::time::Instant::now();
        let window = StealWindow::open();
        std::thread::sleep(std::time::Duration::from_millis(50));
        let steal_ms = window.steal_ms().expect("/proc/stat read twice");
        let elapsed_ms = started.elapsed().as_secs_f64() * 1_000.0;
        assert!(
            steal_ms <= cpus * (elapsed_ms + tick_ms),
            "{steal_ms} ms of steal in {elapsed_ms} ms on {cpus} CPUs"
        );
    }
}
