//! The transport floor: one-way latency of one frame between two processes, as half of a
//! ping-pong round trip, over iceoryx2 (blocking [`ipc::Waiter`] on both sides, as the runtime
//! waits) and over a Unix domain socket (blocking reads), with the same frame size both ways.
//!
//! iceoryx2 cells use two existing topics under a fresh run of their own: pings are
//! `SensorFrame`s on [`Topic::Sensors`], pongs are the same `SensorFrame`s sent back on
//! [`Topic::Command`] (the service's payload type is whatever the run opens it with; no real
//! command flows in a bench run). The Unix-socket cells send a byte buffer of
//! `size_of::<SensorFrame>()` bytes, so both transports move the same number of bytes.
//!
//! Both sides run under SCHED_OTHER with no load started by the benchmark: this is the floor, not
//! the loaded case (the composer-tick section is the loaded one).

use frames::{DirectionGrid, SensorFrame};
use ipc::{IpcNode, Publisher, RunId, Subscriber, Topic, TypedTopic, WaitOutcome, Waiter, topics};
use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::time::{Duration, Instant};

/// Bytes moved each way per message: one `SensorFrame`.
pub const FRAME_BYTES: usize = std::mem::size_of::<SensorFrame>();
/// The pings: sensor frames on their own topic.
pub const PINGS: TypedTopic<SensorFrame> = topics::SENSORS;
/// The pongs: the same sensor frames, sent back on the command topic, which no command uses in
/// a bench run of its own (so declared to carry them: [`TypedTopic::carrying`]).
pub const PONGS: TypedTopic<SensorFrame> = TypedTopic::carrying(Topic::Command);
/// The topic pings travel on.
pub const PING_TOPIC: Topic = PINGS.topic();
/// The topic pongs travel back on.
pub const PONG_TOPIC: Topic = PONGS.topic();
/// Sequence number of the peer's "ready" pong.
pub const READY: u64 = u64::MAX - 1;
/// Sequence number of the benchmark's "quit" ping.
pub const QUIT: u64 = u64::MAX;
/// Round trips run and discarded before measuring (caches, page faults, first connections).
pub const WARMUP_ROUND_TRIPS: usize = 200;
/// Paced round trips run and discarded before measuring (fewer: each costs a period).
pub const PACED_WARMUP_ROUND_TRIPS: usize = 20;
/// How long either side waits for the other before giving up.
pub const PATIENCE: Duration = Duration::from_secs(10);

/// Why a ping-pong measurement failed.
#[derive(Debug, thiserror::Error)]
pub enum PingError {
    /// Opening the node or a port failed.
    #[error("cannot open the ping-pong ports: {0}")]
    Open(String),
    /// Sending failed.
    #[error("cannot send ping {sequence}: {reason}")]
    Send {
        /// The ping's sequence number.
        sequence: u64,
        /// What went wrong.
        reason: String,
    },
    /// No answer came in time.
    #[error("no answer to ping {sequence} within {patience:?}")]
    Timeout {
        /// The ping's sequence number.
        sequence: u64,
        /// How long was waited.
        patience: Duration,
    },
    /// The answer carried another sequence number.
    #[error("ping {sent} was answered with {received}")]
    WrongAnswer {
        /// Sent.
        sent: u64,
        /// Received.
        received: u64,
    },
    /// The process was asked to terminate.
    #[error("terminated while waiting")]
    Terminated,
}

fn ping_frame(sequence: u64) -> SensorFrame {
    let mut frame = SensorFrame::empty(DirectionGrid::paper(), 80.0);
    frame.header.sequence = sequence;
    frame
}

/// The benchmark's side of an iceoryx2 ping-pong.
#[derive(Debug)]
pub struct IceoryxPing {
    // Ports before the node: they are dropped first.
    publisher: Publisher<SensorFrame>,
    subscriber: Subscriber<SensorFrame>,
    waiter: Waiter,
    _node: IpcNode,
}

impl IceoryxPing {
    /// Opens the ping publisher, the pong subscriber and a waiter on pongs in run `run`.
    pub fn open(run: &RunId) -> Result<Self, PingError> {
        let open = |e: &dyn std::fmt::Display| PingError::Open(e.to_string());
        let node = IpcNode::create(run, "bench-ping").map_err(|e| open(&e))?;
        Ok(Self {
            publisher: node.publisher(PINGS).map_err(|e| open(&e))?,
            subscriber: node.subscriber(PONGS).map_err(|e| open(&e))?,
            waiter: node.waiter(&[PONG_TOPIC]).map_err(|e| open(&e))?,
            _node: node,
        })
    }

    /// Waits for the peer's ready pong.
    pub fn wait_ready(&self) -> Result<(), PingError> {
        self.expect(READY)
    }

    fn expect(&self, sequence: u64) -> Result<(), PingError> {
        let deadline = Instant::now() + PATIENCE;
        loop {
            let remaining = deadline.saturating_duration_since(Instant::now());
            match self.waiter.wait(remaining) {
                Ok(WaitOutcome::Ready(_)) => {}
                Ok(WaitOutcome::TerminationRequested) => return Err(PingError::Terminated),
                Ok(WaitOutcome::TimedOut) | Err(_) => {
                    return Err(PingError::Timeout {
                        sequence,
                        patience: PATIENCE,
                    });
                }
            }
            // A notification without a frame (none here, but cheap to allow) waits again.
            if let Some(frame) = self.subscriber.latest() {
                return if frame.header.sequence == sequence {
                    Ok(())
                } else {
                    Err(PingError::WrongAnswer {
                        sent: sequence,
                        received: frame.header.sequence,
                    })
                };
            }
        }
    }

    fn send(&self, frame: &SensorFrame) -> Result<(), PingError> {
        self.publisher.publish(frame).map_err(|e| PingError::Send {
            sequence: frame.header.sequence,
            reason: e.to_string(),
        })
    }

    /// Runs [`WARMUP_ROUND_TRIPS`] unmeasured, then `count` measured round trips back to back;
    /// returns each one-way latency (round trip / 2) in ns.
    pub fn round_trips(&self, count: usize) -> Result<Vec<u64>, PingError> {
        self.paced_round_trips(count, 0)
    }

    /// Like [`IceoryxPing::round_trips`], but each ping leaves on an absolute grid of
    /// `period_ns` (0: back to back), so both sides sleep between round trips as the runtime's
    /// processes sleep between ticks.
    pub fn paced_round_trips(&self, count: usize, period_ns: u64) -> Result<Vec<u64>, PingError> {
        let mut one_way_ns = Vec::with_capacity(count);
        let mut frame = ping_frame(0);
        let start_ns = ipc::monotonic_ns() + period_ns;
        let warmup = if period_ns > 0 {
            PACED_WARMUP_ROUND_TRIPS
        } else {
            WARMUP_ROUND_TRIPS
        };
        for i in 0..warmup + count {
            if period_ns > 0 {
                ipc::sleep_until_ns(start_ns + i as u64 * period_ns);
            }
            frame.header.sequence = i as u64;
            let sent_ns = ipc::monotonic_ns();
            frame.header.stamp_ns = sent_ns;
            self.send(&frame)?;
            self.expect(i as u64)?;
            let back_ns = ipc::monotonic_ns();
            if i >= warmup {
                one_way_ns.push((back_ns - sent_ns) / 2);
            }
        }
        Ok(one_way_ns)
    }

    /// Tells the peer to exit.
    pub fn quit(&self) -> Result<(), PingError> {
        self.send(&ping_frame(QUIT))
    }
}

/// The peer's side of an iceoryx2 ping-pong in run `run`: announces itself with a [`READY`] pong,
/// then sends every ping back until a [`QUIT`] ping, termination, or `keep_going` turning false
/// (checked once a second while idle; the peer process passes "my parent is alive").
pub fn iceoryx2_pong(run: &RunId, keep_going: impl Fn() -> bool) -> Result<u64, PingError> {
    let open = |e: &dyn std::fmt::Display| PingError::Open(e.to_string());
    let node = IpcNode::create(run, "bench-pong").map_err(|e| open(&e))?;
    let subscriber = node.subscriber(PINGS).map_err(|e| open(&e))?;
    let waiter = node.waiter(&[PING_TOPIC]).map_err(|e| open(&e))?;
    let publisher = node.publisher(PONGS).map_err(|e| open(&e))?;
    let send = |frame: &SensorFrame| {
        publisher.publish(frame).map_err(|e| PingError::Send {
            sequence: frame.header.sequence,
            reason: e.to_string(),
        })
    };
    send(&ping_frame(READY))?;
    let mut answered = 0;
    loop {
        match waiter.wait(Duration::from_secs(1)) {
            Ok(WaitOutcome::Ready(_)) => {}
            Ok(WaitOutcome::TimedOut) if keep_going() => continue,
            Ok(WaitOutcome::TerminationRequested) => return Err(PingError::Terminated),
            Ok(WaitOutcome::TimedOut) | Err(_) => return Ok(answered),
        }
        if let Some(frame) = subscriber.latest() {
            if frame.header.sequence == QUIT {
                return Ok(answered);
            }
            send(&frame)?;
            answered += 1;
        }
    }
}

/// The benchmark's side of a Unix-socket ping-pong: a connected stream.
#[derive(Debug)]
pub struct UnixSocketPing {
    stream: UnixStream,
}

impl UnixSocketPing {
    /// Accepts the peer's connection on `listener` (waiting at most [`PATIENCE`]).
    pub fn accept(listener: &UnixListener) -> std::io::Result<Self> {
        listener.set_nonblocking(true)?;
        let deadline = Instant::now() + PATIENCE;
        let stream = loop {
            match listener.accept() {
                Ok((stream, _)) => break stream,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    if Instant::now() >= deadline {
                        return Err(std::io::Error::new(
                            std::io::ErrorKind::TimedOut,
                            "the peer did not connect",
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(1));
                }
                Err(e) => return Err(e),
            }
        };
        stream.set_nonblocking(false)?;
        stream.set_read_timeout(Some(PATIENCE))?;
        Ok(Self { stream })
    }

    /// The connected stream, for other message sizes ([`super::transport_size`]).
    pub fn into_stream(self) -> UnixStream {
        self.stream
    }

    /// Like [`IceoryxPing::round_trips`] over the socket: blocking write, blocking read.
    pub fn round_trips(&mut self, count: usize) -> std::io::Result<Vec<u64>> {
        let mut one_way_ns = Vec::with_capacity(count);
        let mut buffer = [0u8; FRAME_BYTES];
        for i in 0..WARMUP_ROUND_TRIPS + count {
            buffer[..8].copy_from_slice(&(i as u64).to_le_bytes());
            let sent_ns = ipc::monotonic_ns();
            self.stream.write_all(&buffer)?;
            self.stream.read_exact(&mut buffer)?;
            let back_ns = ipc::monotonic_ns();
            let answered = u64::from_le_bytes(buffer[..8].try_into().expect("8 bytes"));
            if answered != i as u64 {
                return Err(std::io::Error::other(format!(
                    "ping {i} was answered with {answered}"
                )));
            }
            if i >= WARMUP_ROUND_TRIPS {
                one_way_ns.push((back_ns - sent_ns) / 2);
            }
        }
        Ok(one_way_ns)
    }

    /// Tells the peer to exit.
    pub fn quit(&mut self) -> std::io::Result<()> {
        let mut buffer = [0u8; FRAME_BYTES];
        buffer[..8].copy_from_slice(&QUIT.to_le_bytes());
        self.stream.write_all(&buffer)
    }
}

/// The peer's side of a Unix-socket ping-pong: connects to `path` and sends every message back
/// until a [`QUIT`] message or the end of the stream. Returns the number answered.
pub fn unix_socket_pong(path: &Path) -> std::io::Result<u64> {
    let mut stream = UnixStream::connect(path)?;
    let mut buffer = [0u8; FRAME_BYTES];
    let mut answered = 0;
    loop {
        match stream.read_exact(&mut buffer) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(answered),
            Err(e) => return Err(e),
        }
        if u64::from_le_bytes(buffer[..8].try_into().expect("8 bytes")) == QUIT {
            return Ok(answered);
        }
        stream.write_all(&buffer)?;
        answered += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sensor_frame_is_about_six_hundred_bytes() {
        assert!((500..=700).contains(&FRAME_BYTES), "{FRAME_BYTES}");
    }

    #[test]
    fn iceoryx2_ping_pong_between_two_threads_answers_every_ping() {
        let run = RunId::fresh();
        let ping = IceoryxPing::open(&run).unwrap();
        let peer_run = run.clone();
        let peer = std::thread::spawn(move || iceoryx2_pong(&peer_run, || true).unwrap());
        ping.wait_ready().unwrap();
        let samples = ping.round_trips(50).unwrap();
        ping.quit().unwrap();
        assert_eq!(peer.join().unwrap(), (WARMUP_ROUND_TRIPS + 50) as u64);
        assert_eq!(samples.len(), 50);
        assert!(samples.iter().all(|ns| *ns > 0));
        drop(ping);
        ipc::remove_run_resources(&run).unwrap();
        assert!(ipc::run_files(&run).is_empty());
    }

    #[test]
    fn unix_socket_ping_pong_between_two_threads_answers_every_ping() {
        let path = std::env::temp_dir().join(format!("pfnav-bench-test-{}.sock", RunId::fresh()));
        let listener = UnixListener::bind(&path).unwrap();
        let peer_path = path.clone();
        let peer = std::thread::spawn(move || unix_socket_pong(&peer_path).unwrap());
        let mut ping = UnixSocketPing::accept(&listener).unwrap();
        let samples = ping.round_trips(50).unwrap();
        ping.quit().unwrap();
        assert_eq!(peer.join().unwrap(), (WARMUP_ROUND_TRIPS + 50) as u64);
        assert_eq!(samples.len(), 50);
        std::fs::remove_file(&path).unwrap();
    }
}

/// A transport measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transport {
    /// iceoryx2 publish + event notification, received through a blocking [`ipc::Waiter`].
    Iceoryx2,
    /// A Unix domain stream socket with blocking reads.
    UnixSocket,
}

impl Transport {
    /// Short name for tables and keys.
    pub fn name(self) -> &'static str {
        match self {
            Self::Iceoryx2 => "iceoryx2",
            Self::UnixSocket => "unix_socket",
        }
    }
}

/// Where the two processes run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placement {
    /// Both pinned to CPU 0: every wake-up stays on one core.
    OneCore,
    /// The benchmark on CPU 0, the peer on CPU 1: every wake-up crosses cores.
    TwoCores,
    /// Neither pinned: the scheduler places both, as it places the module processes of the
    /// built-in launch (the floor the module-reaction figures are compared with).
    Unpinned,
}

impl Placement {
    /// Short name for tables and keys.
    pub fn name(self) -> &'static str {
        match self {
            Self::OneCore => "one_core",
            Self::TwoCores => "two_cores",
            Self::Unpinned => "unpinned",
        }
    }

    /// The CPU of the benchmark's side and of the peer; `None` leaves the scheduler free.
    pub fn cpus(self) -> (Option<usize>, Option<usize>) {
        match self {
            Self::OneCore => (Some(0), Some(0)),
            Self::TwoCores => (Some(0), Some(1)),
            Self::Unpinned => (None, None),
        }
    }
}

/// One measured cell of the transport table.
#[derive(Clone, Debug, PartialEq)]
pub struct TransportCell {
    /// The transport.
    pub transport: Transport,
    /// The placement.
    pub placement: Placement,
    /// One-way latencies, in ns, in measurement order.
    pub one_way_ns: Vec<u64>,
    /// Steal the VM reported during the cell, in ms over all CPUs.
    pub steal_ms: Option<f64>,
}

/// The paced iceoryx2 floor: `round_trips` round trips on a grid of `period_ns`, neither side
/// pinned, against a `bench-peer` pong process under a run of its own (removed afterwards).
/// Returns the one-way latencies (round trip / 2) in ns.
pub fn measure_paced_iceoryx2(
    program: &Path,
    round_trips: usize,
    period_ns: u64,
) -> anyhow::Result<Vec<u64>> {
    use super::peer::{PeerProcess, PeerRole, PeerSpec};
    use anyhow::Context as _;
    let run = RunId::fresh();
    let spec = PeerSpec {
        role: PeerRole::IceoryxPong,
        run: Some(run.to_string()),
        socket: None,
        cpu: None,
        grid_start_ns: None,
        bytes: None,
        parent_pid: std::process::id(),
    };
    let measured = (|| -> anyhow::Result<Vec<u64>> {
        let ping = IceoryxPing::open(&run)?;
        let peer = PeerProcess::spawn(program, &spec).context("starting the pong process")?;
        ping.wait_ready()?;
        let samples = ping.paced_round_trips(round_trips, period_ns)?;
        ping.quit()?;
        peer.finish(PATIENCE);
        Ok(samples)
    })();
    ipc::remove_run_resources(&run)
        .with_context(|| format!("removing the resources of run {run}"))?;
    measured
}

/// Measures one cell: starts the peer (`program bench-peer ...`, normally the running `pfnav`),
/// runs `round_trips` measured round trips from a thread pinned to the placement's CPU (if it
/// names one), ends the peer and removes the cell's iceoryx2 run or socket.
pub fn measure_cell(
    program: &Path,
    transport: Transport,
    placement: Placement,
    round_trips: usize,
) -> anyhow::Result<TransportCell> {
    use super::peer::{PeerProcess, PeerRole, PeerSpec};
    use anyhow::Context as _;
    let (own_cpu, peer_cpu) = placement.cpus();
    let run = RunId::fresh();
    let socket = std::env::temp_dir().join(format!("pfnav-bench-{run}.sock"));
    let window = super::steal::StealWindow::open();
    let spec = PeerSpec {
        role: match transport {
            Transport::Iceoryx2 => PeerRole::IceoryxPong,
            Transport::UnixSocket => PeerRole::UnixSocketPong,
        },
        run: Some(run.to_string()),
        socket: Some(socket.display().to_string()),
        cpu: peer_cpu,
        grid_start_ns: None,
        bytes: None,
        parent_pid: std::process::id(),
    };
    let program = program.to_owned();
    let measured = std::thread::scope(|scope| {
        scope
            .spawn(|| -> anyhow::Result<Vec<u64>> {
                if let Some(cpu) = own_cpu {
                    ipc::set_affinity(&[cpu]).context("pinning the benchmark side")?;
                }
                match transport {
                    Transport::Iceoryx2 => {
                        let ping = IceoryxPing::open(&run)?;
                        let peer = PeerProcess::spawn(&program, &spec)
                            .context("starting the pong process")?;
                        ping.wait_ready()?;
                        let samples = ping.round_trips(round_trips)?;
                        ping.quit()?;
                        peer.finish(PATIENCE);
                        Ok(samples)
                    }
                    Transport::UnixSocket => {
                        let listener = UnixListener::bind(&socket)
                            .with_context(|| format!("binding {}", socket.display()))?;
                        let peer = PeerProcess::spawn(&program, &spec)
                            .context("starting the pong process")?;
                        let mut ping = UnixSocketPing::accept(&listener)?;
                        let samples = ping.round_trips(round_trips)?;
                        ping.quit()?;
                        peer.finish(PATIENCE);
                        Ok(samples)
                    }
                }
            })
            .join()
            .map_err(|_| anyhow::anyhow!("the measuring thread panicked"))?
    });
    let steal_ms = window.steal_ms();
    // Whatever happened, leave nothing of the cell behind.
    let _ = std::fs::remove_file(&socket);
    if transport == Transport::Iceoryx2 {
        ipc::remove_run_resources(&run)
            .with_context(|| format!("removing the resources of run {run}"))?;
    }
    Ok(TransportCell {
        transport,
        placement,
        one_way_ns: measured?,
        steal_ms,
    })
}
