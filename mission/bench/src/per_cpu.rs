//! Threads pinned one per CPU that run until told to stop: what the CPU hog and the gap probe
//! share.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

/// One thread per CPU running `work(cpu, &stop)` until [`PerCpu::stop`] (or drop).
#[derive(Debug)]
pub struct PerCpu<T> {
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<T>>,
}

impl<T: Send + 'static> PerCpu<T> {
    /// Starts a thread named `<name>-<cpu>` for each CPU of `cpus`.
    pub fn start(
        name: &str,
        cpus: &[usize],
        work: fn(usize, &AtomicBool) -> T,
    ) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let threads = cpus
            .iter()
            .map(|&cpu| {
                let stop = Arc::clone(&stop);
                std::thread::Builder::new()
                    .name(format!("{name}-{cpu}"))
                    .spawn(move || work(cpu, &stop))
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { stop, threads })
    }

    /// Stops and joins every thread; their results in the order of the CPUs given.
    pub fn stop(mut self) -> Vec<T> {
        self.stop.store(true, Ordering::Relaxed);
        std::mem::take(&mut self.threads)
            .into_iter()
            .filter_map(|thread| thread.join().ok())
            .collect()
    }
}

impl<T> Drop for PerCpu<T> {
    /// Stops the threads if [`PerCpu::stop`] was not called (an early return on error): they
    /// must not outlive the measurement.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}
