//! Real-time process setup (SCHED_FIFO, locked memory, CPU affinity, parent-death signal) and the
//! clocks, over libc.
//!
//! Each setup call returns an error instead of failing the process: without root (or
//! `CAP_SYS_NICE`, `RLIMIT_MEMLOCK`) the kernel refuses, and the process should go on with a clear
//! warning, e.g.
//! `if let Err(e) = ipc::set_fifo_priority(80) { eprintln!("warning: {e}; running without real-time priority") }`.

/// Why a real-time setup call failed.
#[derive(Debug, thiserror::Error)]
pub enum RtError {
    /// The kernel refused the call (typically `EPERM`: no privilege, or a resource limit).
    #[error("{call} was refused: {source}")]
    Refused {
        /// The system call, e.g. `sched_setscheduler(SCHED_FIFO, 80)`.
        call: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The priority is outside the SCHED_FIFO range of this kernel.
    #[error("SCHED_FIFO priority {requested} is outside {min}..={max}")]
    PriorityOutOfRange {
        /// The priority asked for.
        requested: i32,
        /// Lowest SCHED_FIFO priority.
        min: i32,
        /// Highest SCHED_FIFO priority.
        max: i32,
    },
    /// The CPU list is empty or names a CPU beyond the affinity mask.
    #[error("invalid CPU list {0:?}")]
    InvalidCpuList(Vec<usize>),
}

fn refused(call: String) -> RtError {
    RtError::Refused {
        call,
        source: std::io::Error::last_os_error(),
    }
}

/// `struct sched_attr` of sched_setattr(2), its first version (48 bytes): libc has no binding.
#[repr(C)]
#[derive(Default)]
struct SchedAttr {
    size: u32,
    sched_policy: u32,
    sched_flags: u64,
    sched_nice: i32,
    sched_priority: u32,
    sched_runtime: u64,
    sched_deadline: u64,
    sched_period: u64,
}

/// The shortest time slice the kernel takes for a normal task, ns (EEVDF's lower clamp).
pub const MIN_SLICE_NS: u64 = 100_000;

/// Keeps the calling thread under the normal scheduler at its nice value, with a time slice of
/// `slice_ns` (at least [`MIN_SLICE_NS`]) instead of the default (about 3 ms): sched_setattr(2)
/// with `sched_runtime`, which EEVDF (Linux 6.12 and later) reads as the task's slice. A shorter
/// slice is an earlier virtual deadline, so a task that wakes after sleeping preempts a CPU-bound
/// one at once rather than at its next tick: the latency hint an unprivileged process may set.
/// An older kernel takes the call and ignores the slice.
pub fn set_normal_slice(slice_ns: u64) -> Result<(), RtError> {
    // SAFETY: a query of the caller's own nice value; errno is cleared first, as -1 is a value.
    let nice = unsafe {
        *libc::__errno_location() = 0;
        libc::getpriority(libc::PRIO_PROCESS, 0)
    };
    let attr = SchedAttr {
        size: size_of::<SchedAttr>() as u32,
        sched_policy: libc::SCHED_OTHER as u32,
        sched_nice: nice,
        sched_runtime: slice_ns.max(MIN_SLICE_NS),
        ..SchedAttr::default()
    };
    // SAFETY: `attr` is a valid sched_attr of its declared size that outlives the call; pid 0 is
    // the calling thread, flags 0.
    let result = unsafe { libc::syscall(libc::SYS_sched_setattr, 0, &raw const attr, 0) };
    if result != 0 {
        return Err(refused(format!(
            "sched_setattr(SCHED_OTHER, slice {slice_ns} ns)"
        )));
    }
    Ok(())
}

/// The calling thread's time slice as the kernel keeps it (sched_getattr(2)'s
/// `sched_runtime`), ns; 0 when the kernel has no custom slice.
pub fn normal_slice_ns() -> Result<u64, RtError> {
    let mut attr = SchedAttr::default();
    // SAFETY: `attr` is writable for its declared size; pid 0 is the calling thread, flags 0.
    let result = unsafe {
        libc::syscall(
            libc::SYS_sched_getattr,
            0,
            &raw mut attr,
            size_of::<SchedAttr>() as u32,
            0,
        )
    };
    if result != 0 {
        return Err(refused("sched_getattr".to_owned()));
    }
    Ok(attr.sched_runtime)
}

/// Runs the calling thread (the main thread: the whole process, unless other threads exist) under
/// SCHED_FIFO at `priority` (1..=99 on Linux).
pub fn set_fifo_priority(priority: i32) -> Result<(), RtError> {
    // SAFETY: plain queries without pointers.
    let (min, max) = unsafe {
        (
            libc::sched_get_priority_min(libc::SCHED_FIFO),
            libc::sched_get_priority_max(libc::SCHED_FIFO),
        )
    };
    if !(min..=max).contains(&priority) {
        return Err(RtError::PriorityOutOfRange {
            requested: priority,
            min,
            max,
        });
    }
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param that outlives the call; pid 0 is the caller.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        return Err(refused(format!(
            "sched_setscheduler(SCHED_FIFO, {priority})"
        )));
    }
    Ok(())
}

/// Locks every present and future page of the process in RAM (`mlockall(MCL_CURRENT |
/// MCL_FUTURE)`), so that no page fault stalls the loop.
pub fn lock_memory() -> Result<(), RtError> {
    // SAFETY: mlockall takes flags only.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(refused("mlockall(MCL_CURRENT | MCL_FUTURE)".to_owned()));
    }
    Ok(())
}

/// Pins the calling thread to `cpus` (CPU numbers from 0).
pub fn set_affinity(cpus: &[usize]) -> Result<(), RtError> {
    let capacity = 8 * std::mem::size_of::<libc::cpu_set_t>();
    if cpus.is_empty() || cpus.iter().any(|cpu| *cpu >= capacity) {
        return Err(RtError::InvalidCpuList(cpus.to_vec()));
    }
    // SAFETY: cpu_set_t is plain data for which all-zero is the empty set; CPU_SET is given
    // indices below the set's capacity (checked above).
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    for cpu in cpus {
        unsafe { libc::CPU_SET(*cpu, &mut set) };
    }
    // SAFETY: `set` is a valid cpu_set_t of the size passed; pid 0 is the caller.
    if unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) } != 0 {
        return Err(refused(format!("sched_setaffinity({cpus:?})")));
    }
    Ok(())
}

/// The CPUs the calling thread may run on (its affinity mask: under a cpuset or `taskset` not
/// necessarily 0..n), in increasing order.
pub fn allowed_cpus() -> Result<Vec<usize>, RtError> {
    // SAFETY: cpu_set_t is plain data for which all-zero is the empty set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `set` is a valid cpu_set_t of the size passed; pid 0 is the caller.
    if unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } != 0
    {
        return Err(refused("sched_getaffinity".to_owned()));
    }
    let capacity = 8 * std::mem::size_of::<libc::cpu_set_t>();
    Ok((0..capacity)
        // SAFETY: CPU_ISSET reads an index below the set's capacity.
        .filter(|&cpu| unsafe { libc::CPU_ISSET(cpu, &set) })
        .collect())
}

/// Asks the kernel to send `signal` (normally `libc::SIGKILL`) to this process when its parent
/// thread dies, so that children of a killed supervisor do not live on.
///
/// Call it first thing in the child. If the parent died before the call the signal never comes:
/// a child that knows its parent's pid should compare it with `getppid()` afterwards.
pub fn set_parent_death_signal(signal: i32) -> Result<(), RtError> {
    // SAFETY: PR_SET_PDEATHSIG takes a signal number as its only argument.
    if unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, signal as libc::c_ulong, 0, 0, 0) } != 0 {
        return Err(refused(format!("prctl(PR_SET_PDEATHSIG, {signal})")));
    }
    Ok(())
}

/// Ignores SIGXFSZ, so that a write past the file-size limit (`ulimit -f`) fails with `EFBIG`
/// and the writer can say so, instead of the signal killing the process without a word.
pub fn ignore_file_size_signal() -> Result<(), RtError> {
    // SAFETY: installs the ignore disposition for one signal; no handler code runs.
    if unsafe { libc::signal(libc::SIGXFSZ, libc::SIG_IGN) } == libc::SIG_ERR {
        return Err(refused("signal(SIGXFSZ, SIG_IGN)".to_owned()));
    }
    Ok(())
}

fn clock_ns(clock: libc::clockid_t) -> u64 {
    let mut now = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `now` is a valid timespec; clock_gettime cannot fail for these clock ids.
    unsafe { libc::clock_gettime(clock, &mut now) };
    now.tv_sec as u64 * 1_000_000_000 + now.tv_nsec as u64
}

/// CLOCK_MONOTONIC in ns: the clock of frame stamps and of [`crate::PeriodicTimer`]. Shared by
/// every process on the machine, so stamps of different processes compare.
pub fn monotonic_ns() -> u64 {
    clock_ns(libc::CLOCK_MONOTONIC)
}

/// CLOCK_REALTIME in ns since the Unix epoch (for run ids and records, never for intervals).
pub fn realtime_ns() -> u64 {
    clock_ns(libc::CLOCK_REALTIME)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fifo_priority_outside_the_kernel_range_is_refused_before_any_call() {
        assert!(matches!(
            set_fifo_priority(1000),
            Err(RtError::PriorityOutOfRange {
                requested: 1000,
                ..
            })
        ));
    }

    #[test]
    fn a_normal_threads_slice_is_set_and_read_back_where_the_kernel_keeps_one() {
        // In a thread of its own, so that the other tests keep the default slice.
        std::thread::spawn(|| {
            set_normal_slice(200_000).unwrap();
            let slice = normal_slice_ns().unwrap();
            // A kernel without custom slices (before 6.12) reads 0; one with them, ours.
            assert!(slice == 0 || slice == 200_000, "{slice}");
            set_normal_slice(1).unwrap();
            let clamped = normal_slice_ns().unwrap();
            assert!(clamped == 0 || clamped == MIN_SLICE_NS, "{clamped}");
        })
        .join()
        .unwrap();
    }

    #[test]
    fn affinity_rejects_empty_and_impossible_cpu_lists() {
        assert!(matches!(set_affinity(&[]), Err(RtError::InvalidCpuList(_))));
        assert!(matches!(
            set_affinity(&[1 << 20]),
            Err(RtError::InvalidCpuList(_))
        ));
    }

    #[test]
    fn affinity_to_the_allowed_cpus_is_accepted_and_read_back() {
        // The CPUs this process may use, whatever they are (a cpuset may leave out CPU 0): the
        // kernel accepts any subset of them. Each pinning happens in a thread of its own, so the
        // other tests keep their affinity.
        let allowed = allowed_cpus().unwrap();
        assert!(!allowed.is_empty());
        assert!(
            allowed.windows(2).all(|pair| pair[0] < pair[1]),
            "{allowed:?}"
        );
        let pin_and_read = |cpus: Vec<usize>| {
            std::thread::spawn(move || {
                set_affinity(&cpus).map_err(|e| e.to_string())?;
                allowed_cpus().map_err(|e| e.to_string())
            })
            .join()
            .unwrap()
            .unwrap()
        };
        assert_eq!(pin_and_read(allowed.clone()), allowed);
        let last = *allowed.last().unwrap();
        assert_eq!(pin_and_read(vec![last]), [last]);
    }

    #[test]
    fn monotonic_clock_never_goes_back() {
        let a = monotonic_ns();
        let b = monotonic_ns();
        assert!(b >= a);
        assert!(realtime_ns() > 1_600_000_000 * 1_000_000_000);
    }
}
