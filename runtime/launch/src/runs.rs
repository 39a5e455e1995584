//! Which runs of this user are alive: a run id begins with its supervisor's pid, so a run whose
//! supervisor is gone is dead, and its files in shared memory are leftovers to remove.

use ipc::RunId;

/// The pid of the supervisor of `run`: run ids begin with it (see [`RunId::fresh`]).
pub fn supervisor_pid(run: &RunId) -> Option<i32> {
    run.as_str()
        .split('-')
        .next()
        .and_then(|p| p.parse::<i32>().ok())
        .filter(|&pid| pid > 0)
}

/// Whether a process `pid` exists (kill with signal 0; EPERM means it exists but is another
/// user's).
fn process_exists(pid: i32) -> bool {
    // SAFETY: kill with signal 0 only asks whether the process exists.
    let status = unsafe { libc::kill(pid, 0) };
    status == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

/// The runs of this user whose supervisor is alive, in id order.
pub fn live_runs() -> Vec<RunId> {
    ipc::runs_with_files()
        .into_iter()
        .filter(|run| supervisor_pid(run).is_some_and(process_exists))
        .collect()
}

/// Removes what crashed earlier runs left in shared memory: every run whose supervisor (the pid
/// its run id begins with) is gone. Returns how many runs were cleaned.
pub(crate) fn clean_leftovers() -> usize {
    dead_runs()
        .iter()
        .filter(|run| ipc::remove_run_resources(run).is_ok())
        .count()
}

/// The runs of this user with files in shared memory whose supervisor is gone (a crash, a
/// kill -9 of the whole run, the machine's), in id order.
pub fn dead_runs() -> Vec<RunId> {
    ipc::runs_with_files()
        .into_iter()
        .filter(|run| supervisor_pid(run).is_some_and(|pid| !process_exists(pid)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Command;

    #[test]
    fn run_ids_name_their_supervisor_and_a_dead_supervisor_is_told_apart() {
        let own = RunId::fresh();
        assert_eq!(supervisor_pid(&own), Some(std::process::id() as i32));
        assert!(process_exists(std::process::id() as i32));
        assert_eq!(supervisor_pid(&RunId::new("x-1").unwrap()), None);
        // A child that has ended and been reaped no longer exists.
        let mut child = Command::new("true").spawn().unwrap();
        let pid = child.id() as i32;
        child.wait().unwrap();
        assert!(!process_exists(pid));
    }
}
