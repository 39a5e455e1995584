//! The peer process of a measurement: what it is asked to do ([`PeerSpec`], passed on the command
//! line of the hidden `pfnav bench-peer`), how the benchmark starts it and makes sure it ends
//! ([`PeerProcess`]), and the peer's own start-up (parent-death signal).

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// What a peer process does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum PeerRole {
    /// Answers every iceoryx2 ping frame with a pong frame ([`super::transport::iceoryx2_pong`]).
    IceoryxPong,
    /// Answers every Unix-socket ping with a pong ([`super::transport::unix_socket_pong`]).
    UnixSocketPong,
    /// Publishes the three module topics every 50 ms ([`super::tick::module_feed`]).
    ModuleFeed,
    /// Answers every iceoryx2 byte payload with one of its own, blocking
    /// ([`super::transport_size::iceoryx2_bytes_pong`]).
    IceoryxBytesPong,
    /// The same, spinning before it blocks.
    IceoryxBytesSpinPong,
    /// Answers every Unix-socket byte payload with one of its own
    /// ([`super::transport_size::unix_socket_bytes_pong`]).
    UnixSocketBytesPong,
    /// A copy of Compass in a module slot of its own, a module process like any program of one's
    /// own (`launch::node::run_module`), given `pfnav node`'s arguments after `--`
    /// ([`super::scaling::serve_compass_copy`]).
    CompassCopy,
}

impl PeerRole {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::IceoryxPong => "iceoryx-pong",
            Self::UnixSocketPong => "unix-socket-pong",
            Self::ModuleFeed => "module-feed",
            Self::IceoryxBytesPong => "iceoryx-bytes-pong",
            Self::IceoryxBytesSpinPong => "iceoryx-bytes-spin-pong",
            Self::UnixSocketBytesPong => "unix-socket-bytes-pong",
            Self::CompassCopy => "compass-copy",
        }
    }
}

/// A peer's orders, as `pfnav bench-peer` receives them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PeerSpec {
    /// What to do.
    pub role: PeerRole,
    /// The run whose services to open (iceoryx2 roles).
    pub run: Option<String>,
    /// The socket to connect to (Unix-socket role).
    pub socket: Option<String>,
    /// The CPU to pin to; none leaves the scheduler free.
    pub cpu: Option<usize>,
    /// The origin of the 50 ms grid, in CLOCK_MONOTONIC ns (module feed).
    pub grid_start_ns: Option<u64>,
    /// Payload bytes (the byte ping-pong roles).
    pub bytes: Option<usize>,
    /// The benchmark's pid: the peer exits if its parent is no longer that process.
    pub parent_pid: u32,
}

impl PeerSpec {
    /// The arguments after `pfnav bench-peer`.
    pub fn to_args(&self) -> Vec<String> {
        let mut args = vec!["--role".to_owned(), self.role.name().to_owned()];
        let mut push = |flag: &str, value: Option<String>| {
            if let Some(value) = value {
                args.push(flag.to_owned());
                args.push(value);
            }
        };
        push("--run", self.run.clone());
        push("--socket", self.socket.clone());
        push("--cpu", self.cpu.map(|c| c.to_string()));
        push("--grid-start-ns", self.grid_start_ns.map(|n| n.to_string()));
        push("--bytes", self.bytes.map(|n| n.to_string()));
        push("--parent-pid", Some(self.parent_pid.to_string()));
        args
    }
}

/// A started peer, killed on drop if it is still running.
#[derive(Debug)]
pub struct PeerProcess {
    child: Option<Child>,
    /// What it is, for the messages.
    name: &'static str,
}

impl PeerProcess {
    /// Starts `program bench-peer <spec>` (normally `std::env::current_exe()`), with stdout
    /// discarded and stderr inherited (its warnings show on the benchmark's stderr).
    pub fn spawn(program: &Path, spec: &PeerSpec) -> std::io::Result<Self> {
        let child = Command::new(program)
            .arg("bench-peer")
            .args(spec.to_args())
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()?;
        Ok(Self {
            child: Some(child),
            name: spec.role.name(),
        })
    }

    /// A process of the bench's own other than a `bench-peer` (`name` says what it is), ended
    /// like one.
    pub fn adopt(child: Child, name: &'static str) -> Self {
        Self {
            child: Some(child),
            name,
        }
    }

    /// The peer's pid.
    pub fn id(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// Waits up to `patience` for the peer to exit by itself, then kills it. Returns whether it
    /// exited by itself with success.
    pub fn finish(mut self, patience: Duration) -> bool {
        let Some(mut child) = self.child.take() else {
            return false;
        };
        let deadline = Instant::now() + patience;
        loop {
            match child.try_wait() {
                Ok(Some(status)) => return status.success(),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(2));
                }
                _ => {
                    eprintln!(
                        "bench: peer {} did not exit in {patience:?}; killing it",
                        self.name
                    );
                    let _ = child.kill();
                    let _ = child.wait();
                    return false;
                }
            }
        }
    }

    /// Sends SIGTERM (the peer's loop ends on it) and waits like [`PeerProcess::finish`].
    pub fn terminate(self, patience: Duration) -> bool {
        if let Some(pid) = self.id() {
            // SAFETY: kill takes plain integers; the pid is our own unreaped child.
            unsafe { libc::kill(pid as libc::pid_t, libc::SIGTERM) };
        }
        self.finish(patience)
    }
}

impl Drop for PeerProcess {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// The peer's first steps: die with the benchmark (SIGKILL on parent death), and exit at once if
/// the parent is already gone; then pin to `cpu` if asked.
pub fn start_peer(parent_pid: u32, cpu: Option<usize>) -> anyhow::Result<()> {
    ipc::set_parent_death_signal(libc::SIGKILL)?;
    // SAFETY: getppid has no preconditions.
    let parent = unsafe { libc::getppid() };
    if parent as u32 != parent_pid {
        anyhow::bail!("the benchmark (pid {parent_pid}) is gone");
    }
    if let Some(cpu) = cpu {
        ipc::set_affinity(&[cpu])?;
    }
    Ok(())
}

/// Whether the peer's parent is still `parent_pid`.
pub fn parent_alive(parent_pid: u32) -> bool {
    // SAFETY: getppid has no preconditions.
    (unsafe { libc::getppid() }) as u32 == parent_pid
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peer_arguments_name_only_what_is_given() {
        let spec = PeerSpec {
            role: PeerRole::UnixSocketPong,
            run: None,
            socket: Some("/tmp/s".to_owned()),
            cpu: Some(1),
            grid_start_ns: None,
            bytes: None,
            parent_pid: 42,
        };
        assert_eq!(
            spec.to_args(),
            [
                "--role",
                "unix-socket-pong",
                "--socket",
                "/tmp/s",
                "--cpu",
                "1",
                "--parent-pid",
                "42"
            ]
        );
    }

    #[test]
    fn role_names_are_the_clap_value_names() {
        use clap::ValueEnum;
        for role in PeerRole::value_variants() {
            let value = role.to_possible_value().unwrap();
            assert_eq!(value.get_name(), role.name());
        }
    }
}
