//! The CPU hog: one busy thread per CPU, at SCHED_OTHER nice 19, so that the measured real-time
//! threads (SCHED_FIFO) preempt it at once while every CPU stays loaded. Started and stopped by
//! the benchmark itself.

use super::per_cpu::PerCpu;
use std::sync::atomic::{AtomicBool, Ordering};

/// Nice value of the hog threads: the lowest CFS weight.
pub const HOG_NICE: i32 = 19;

/// Busy threads loading the CPUs until [`CpuHog::stop`].
#[derive(Debug)]
pub struct CpuHog(PerCpu<HogThread>);

/// What one hog thread did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HogThread {
    /// The CPU it was pinned to.
    pub cpu: usize,
    /// Whether pinning and renicing succeeded.
    pub pinned: bool,
    /// Whether the nice value was applied.
    pub niced: bool,
    /// Rounds of busy work done (each about a µs): proof that it ran.
    pub rounds: u64,
}

impl CpuHog {
    /// Starts one thread per CPU of `cpus`.
    pub fn start(cpus: &[usize]) -> std::io::Result<Self> {
        PerCpu::start("cpu-hog", cpus, hog).map(Self)
    }

    /// Stops and joins every thread; what each saw, in the order of the CPUs given.
    pub fn stop(self) -> Vec<HogThread> {
        self.0.stop()
    }
}

/// Lowers the calling thread's CFS weight to `nice` (Linux applies nice per thread).
pub fn nice_current_thread(nice: i32) -> std::io::Result<()> {
    // SAFETY: gettid has no preconditions.
    let tid = unsafe { libc::gettid() };
    // SAFETY: setpriority takes plain integers.
    if unsafe { libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, nice) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

fn hog(cpu: usize, stop: &AtomicBool) -> HogThread {
    let pinned = ipc::set_affinity(&[cpu]).is_ok();
    let niced = nice_current_thread(HOG_NICE).is_ok();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15 ^ cpu as u64;
    let mut rounds = 0;
    while !stop.load(Ordering::Relaxed) {
        // xorshift64: work the optimiser cannot remove, no memory traffic.
        for _ in 0..256 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
        }
        std::hint::black_box(state);
        rounds += 1;
    }
    HogThread {
        cpu,
        pinned,
        niced,
        rounds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// CPU time, ns, of this process's thread named `name`; `None` while no such thread
    /// exists.
    fn thread_cpu_ns(name: &str) -> Option<u64> {
        std::fs::read_dir("/proc/self/task")
            .ok()?
            .flatten()
            .find(|task| {
                std::fs::read_to_string(task.path().join("comm"))
                    .is_ok_and(|comm| comm.trim_end() == name)
            })
            .and_then(|task| crate::cpu::task_cpu_ns(&task.path()))
    }

    #[test]
    fn a_hog_thread_runs_niced_until_stopped() {
        let cpu = ipc::allowed_cpus().unwrap()[0];
        let hog = CpuHog::start(&[cpu]).unwrap();
        // At nice 19 on a CPU other builds keep busy, the hog gets a small share (CFS gives
        // every runnable thread one, but when depends on the load, not on this code): wait
        // until the kernel has charged it 30 ms of CPU (three clock ticks where only `stat`
        // tells), far more than starting it takes, so it must have been in its busy loop.
        // 60 s is only the bound past which the test calls it stuck.
        let name = format!("cpu-hog-{cpu}");
        let deadline = Instant::now() + Duration::from_secs(60);
        // (A thread takes its name once it runs: until then it is not found.)
        while thread_cpu_ns(&name).is_none_or(|ns| ns < 30_000_000) {
            assert!(
                Instant::now() < deadline,
                "{name} never ran for 30 ms of CPU"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        let threads = hog.stop();
        assert_eq!(threads.len(), 1);
        assert_eq!(threads[0].cpu, cpu);
        assert!(threads[0].pinned);
        // Raising one's own nice value needs no privilege.
        assert!(threads[0].niced);
        assert!(threads[0].rounds > 0, "{:?}", threads[0]);
    }
}
