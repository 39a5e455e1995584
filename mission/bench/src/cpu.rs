//! CPU time of processes and threads, from `/proc`: what a benchmark reports beside every
//! latency, since a latency bought by spinning on a CPU is not the same figure.

use std::path::Path;

/// CPU time (user + system) of the thread whose `/proc` directory is `task`, ns: from its
/// `schedstat` (ns), else from `stat`'s utime and stime, which the kernel charges a whole clock
/// tick at a time to the thread running then.
pub fn task_cpu_ns(task: &Path) -> Option<u64> {
    if let Ok(stat) = std::fs::read_to_string(task.join("schedstat")) {
        return stat.split_whitespace().next()?.parse().ok();
    }
    let stat = std::fs::read_to_string(task.join("stat")).ok()?;
    // After the `(comm)` field: state is field 3, utime and stime fields 14 and 15.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: u64 = fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
    Some(ticks * 1_000_000_000 / crate::steal::ticks_per_second())
}

/// CPU time of process `pid` so far, ns: the sum over its live threads (`None` once it is gone).
pub fn process_cpu_ns(pid: u32) -> Option<u64> {
    let tasks = std::fs::read_dir(format!("/proc/{pid}/task")).ok()?;
    let mut total = 0;
    for task in tasks.flatten() {
        total += task_cpu_ns(&task.path()).unwrap_or(0);
    }
    Some(total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    #[test]
    fn a_busy_process_is_charged_its_cpu_time_and_a_sleeping_one_almost_none() {
        let mut busy = std::process::Command::new("sh")
            .args(["-c", "while :; do :; done"])
            .spawn()
            .unwrap();
        let mut idle = std::process::Command::new("sleep")
            .arg("30")
            .spawn()
            .unwrap();
        let (busy_pid, idle_pid) = (busy.id(), idle.id());
        let before = process_cpu_ns(busy_pid).unwrap();
        // Until the busy loop has been charged 50 ms of CPU: however loaded the machine, it gets
        // there; 60 s is only the bound past which the test calls it stuck.
        let deadline = Instant::now() + Duration::from_secs(60);
        while process_cpu_ns(busy_pid).unwrap() < before + 50_000_000 {
            assert!(
                Instant::now() < deadline,
                "the busy loop was never charged 50 ms"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        // A sleeping process is charged only its start (far less than 50 ms).
        assert!(process_cpu_ns(idle_pid).unwrap() < 50_000_000);
        for child in [&mut busy, &mut idle] {
            child.kill().unwrap();
            child.wait().unwrap();
        }
        assert_eq!(
            process_cpu_ns(busy_pid),
            None,
            "a reaped process has no CPU time"
        );
    }
}
