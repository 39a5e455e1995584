//! Asking a running supervisor to restart one of its processes (`pfnav restart`) or to end the
//! run (`pfnav stop`). The request goes over the run's restart topic and the supervisor does the
//! rest: it ends only a child of its own, which it has not reaped (so the pid cannot have been
//! reused), and starts the next generation; or it ends the run as on Ctrl-C. Nothing here
//! signals a process.

use crate::runs::live_runs;
use frames::{RestartOutcome, RestartReplyFrame, RestartRequestFrame};
use ipc::{IpcNode, RunId, Topic, WaitOutcome, topics};
use std::time::{Duration, Instant};

/// How long to wait for the supervisor's answer: it answers within one loop (50 ms) plus the
/// start of the next generation; seconds leave room for a loaded machine.
pub const REPLY_TIMEOUT: Duration = Duration::from_secs(10);

/// Why a restart was not done.
#[derive(Debug, thiserror::Error)]
pub enum RestartError {
    /// No run of this user is going.
    #[error("no run is going (no live supervisor of yours)")]
    NoRun,
    /// The run named is not going.
    #[error("run {run} is not going; live runs: {}", list(.live))]
    NotLive {
        /// The run asked for.
        run: String,
        /// The live ones.
        live: Vec<RunId>,
    },
    /// Several runs are going and none was named.
    #[error("{} runs are going: name one ({})", .0.len(), list(.0))]
    Ambiguous(Vec<RunId>),
    /// The run has no process of that name.
    #[error("run {run} has no process {name:?}; its processes are {}", .names.join(", "))]
    UnknownProcess {
        /// The run.
        run: RunId,
        /// The name asked for.
        name: String,
        /// The run's processes.
        names: Vec<String>,
    },
    /// The process is never restarted (the driver is the robot).
    #[error(
        "process {name:?} of run {run} is never restarted (restart = \"never\"; the driver is the robot)"
    )]
    NotRestartable {
        /// The run.
        run: RunId,
        /// The process.
        name: String,
    },
    /// The process is restarting already.
    #[error("process {name:?} of run {run} is restarting already; try again")]
    Busy {
        /// The run.
        run: RunId,
        /// The process.
        name: String,
    },
    /// The run ended before its supervisor answered.
    #[error("run {run} ended before its supervisor answered")]
    Ended {
        /// The run.
        run: RunId,
    },
    /// The supervisor did not answer in time.
    #[error("the supervisor of run {run} did not answer within {timeout:?}")]
    NoAnswer {
        /// The run.
        run: RunId,
        /// How long we waited.
        timeout: Duration,
    },
    /// The supervisor answered a stop request but its run had not ended in time.
    #[error(
        "the supervisor of run {run} is stopping the run but it had not ended within {timeout:?}"
    )]
    StillRunning {
        /// The run.
        run: RunId,
        /// How long we waited.
        timeout: Duration,
    },
    /// The run's topics could not be opened or written.
    #[error("talking to the supervisor of run {run}: {message}")]
    Ipc {
        /// The run.
        run: RunId,
        /// What failed.
        message: String,
    },
}

fn list(runs: &[RunId]) -> String {
    if runs.is_empty() {
        return "none".to_owned();
    }
    runs.iter()
        .map(RunId::as_str)
        .collect::<Vec<_>>()
        .join(", ")
}

/// A restart done: the generation ended and the one started.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Restarted {
    /// The run.
    pub run: RunId,
    /// The process's launch name.
    pub name: String,
    /// The pid ended.
    pub old_pid: u32,
    /// The pid started.
    pub new_pid: u32,
    /// The generation started.
    pub generation: u32,
}

/// The run to act on: `asked` if it is live, else the only live run; refuses when there is
/// none, or several and none was named.
pub fn choose_run(asked: Option<&str>, live: Vec<RunId>) -> Result<RunId, RestartError> {
    match asked {
        Some(id) => live
            .iter()
            .find(|run| run.as_str() == id)
            .cloned()
            .ok_or_else(|| RestartError::NotLive {
                run: id.to_owned(),
                live,
            }),
        None => match live.len() {
            0 => Err(RestartError::NoRun),
            1 => Ok(live.into_iter().next().expect("one run")),
            _ => Err(RestartError::Ambiguous(live)),
        },
    }
}

/// How long `pfnav stop` waits for the run to end once its supervisor has answered: it stops
/// every process within its 1 s grace, and a recorded run gives its recorder up to 5 s more.
pub const STOP_TIMEOUT: Duration = Duration::from_secs(20);

/// Asks the supervisor of run `asked` (or of the only live run) to restart process `name`, and
/// waits for its answer.
pub fn request_restart(asked: Option<&str>, name: &str) -> Result<Restarted, RestartError> {
    let run = choose_run(asked, live_runs())?;
    let request_id = ipc::realtime_ns() ^ (u64::from(std::process::id()) << 48);
    let reply = ask(&run, RestartRequestFrame::new(request_id, name))?;
    match reply.outcome() {
        Some(RestartOutcome::Restarted) => Ok(Restarted {
            run,
            name: name.to_owned(),
            old_pid: reply.old_pid,
            new_pid: reply.new_pid,
            generation: reply.generation,
        }),
        Some(RestartOutcome::UnknownProcess) => Err(RestartError::UnknownProcess {
            run,
            name: name.to_owned(),
            names: reply.names(),
        }),
        Some(RestartOutcome::NotRestartable) => Err(RestartError::NotRestartable {
            run,
            name: name.to_owned(),
        }),
        Some(RestartOutcome::Busy) => Err(RestartError::Busy {
            run,
            name: name.to_owned(),
        }),
        Some(RestartOutcome::Stopping) | None => Err(RestartError::Ipc {
            run,
            message: format!("unexpected answer code {}", reply.outcome),
        }),
    }
}

/// Asks the supervisor of run `asked` (or of the only live run) to end the run, as on Ctrl-C,
/// and waits until its supervisor has stopped every process and left the run (at most
/// [`STOP_TIMEOUT`]). Returns the run.
pub fn request_stop(asked: Option<&str>) -> Result<RunId, RestartError> {
    let run = choose_run(asked, live_runs())?;
    let request_id = ipc::realtime_ns() ^ (u64::from(std::process::id()) << 48);
    let reply = ask(&run, RestartRequestFrame::stop(request_id))?;
    if reply.outcome() != Some(RestartOutcome::Stopping) {
        return Err(RestartError::Ipc {
            run,
            message: format!("unexpected answer code {}", reply.outcome),
        });
    }
    let deadline = Instant::now() + STOP_TIMEOUT;
    // Ended: its supervisor has left the run (it drops its node once every process is reaped),
    // or its process is gone.
    let supervisor_in = |run: &RunId| {
        ipc::live_nodes(run).is_ok_and(|nodes| nodes.iter().any(|n| n.name == "supervisor"))
    };
    while live_runs().contains(&run) && supervisor_in(&run) {
        if Instant::now() > deadline {
            return Err(RestartError::StillRunning {
                run,
                timeout: STOP_TIMEOUT,
            });
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(run)
}

/// Sends `request` to the supervisor of `run` and waits for the reply that carries its id.
fn ask(run: &RunId, mut request: RestartRequestFrame) -> Result<RestartReplyFrame, RestartError> {
    let ipc_error = |message: String| RestartError::Ipc {
        run: run.clone(),
        message,
    };
    let node = IpcNode::create(run, &format!("control-{}", std::process::id()))
        .map_err(|e| ipc_error(e.to_string()))?;
    // The reply port first, so that the answer cannot come before it.
    let replies = node
        .subscriber::<RestartReplyFrame>(topics::RESTART_REPLIES)
        .map_err(|e| ipc_error(e.to_string()))?;
    let waiter = node
        .waiter(&[Topic::RestartReplies])
        .map_err(|e| ipc_error(e.to_string()))?;
    let requests = node
        .publisher::<RestartRequestFrame>(topics::RESTART_REQUESTS)
        .map_err(|e| ipc_error(e.to_string()))?;
    let request_id = request.request_id;
    request.header.stamp_ns = ipc::monotonic_ns();
    requests
        .publish(&request)
        .map_err(|e| ipc_error(e.to_string()))?;
    let deadline = Instant::now() + REPLY_TIMEOUT;
    loop {
        // A supervisor past its loop (the goal reached meanwhile) answers no more. Looked at
        // before taking the replies: whatever it sent before it left is taken below.
        let gone = !live_runs().contains(run)
            || ipc::live_nodes(run)
                .is_ok_and(|nodes| !nodes.iter().any(|n| n.name == "supervisor"));
        let mut answer = None;
        replies.drain(|reply| {
            if reply.request_id == request_id {
                answer = Some(*reply);
            }
        });
        if let Some(reply) = answer {
            return Ok(reply);
        }
        if gone {
            return Err(RestartError::Ended { run: run.clone() });
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(RestartError::NoAnswer {
                run: run.clone(),
                timeout: REPLY_TIMEOUT,
            });
        }
        match waiter.wait(left.min(Duration::from_millis(100))) {
            Ok(WaitOutcome::TerminationRequested) => {
                return Err(ipc_error("interrupted".to_owned()));
            }
            Ok(_) => {}
            Err(error) => return Err(ipc_error(error.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_run_is_the_one_named_or_the_only_one_and_several_are_refused_by_name() {
        let a = RunId::new("11-a").unwrap();
        let b = RunId::new("22-b").unwrap();
        assert_eq!(choose_run(None, vec![a.clone()]).unwrap(), a);
        assert_eq!(
            choose_run(Some("22-b"), vec![a.clone(), b.clone()]).unwrap(),
            b
        );
        let message = choose_run(None, vec![a.clone(), b.clone()])
            .unwrap_err()
            .to_string();
        assert_eq!(message, "2 runs are going: name one (11-a, 22-b)");
        let message = choose_run(Some("33-c"), vec![a]).unwrap_err().to_string();
        assert_eq!(message, "run 33-c is not going; live runs: 11-a");
        assert!(matches!(choose_run(None, vec![]), Err(RestartError::NoRun)));
    }
}
