//! A child process that cannot outlive its test, for every test binary (each includes this file
//! as its `child` module).

use std::process::{Child, Output};
use std::time::{Duration, Instant};

/// Ends the child on drop: SIGTERM first, so that a supervisor stops its processes and removes
/// the run's shared memory; SIGKILL after 5 s (its children then die of the parent-death
/// signal, and the next run removes the files). A failing test leaves no process behind.
pub struct ChildGuard(pub Option<Child>);

impl ChildGuard {
    /// Waits for the child's end and its output; fails the test after `timeout`.
    pub fn wait_with_timeout(self, timeout: Duration) -> Output {
        self.wait_with_timeout_or(timeout, String::new)
    }

    /// [`Self::wait_with_timeout`], saying `context()` when it fails.
    pub fn wait_with_timeout_or(
        mut self,
        timeout: Duration,
        context: impl Fn() -> String,
    ) -> Output {
        let deadline = Instant::now() + timeout;
        let child = self.0.as_mut().expect("a running child");
        while child.try_wait().expect("polling the child").is_none() {
            assert!(
                Instant::now() < deadline,
                "pfnav did not finish within {timeout:?} {}",
                context()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        self.0
            .take()
            .unwrap()
            .wait_with_output()
            .expect("collecting output")
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Some(child) = &mut self.0 {
            // SAFETY: kill(2) on our own child, not reaped yet.
            unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
            let deadline = Instant::now() + Duration::from_secs(5);
            while matches!(child.try_wait(), Ok(None)) && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}
