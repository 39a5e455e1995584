//! Transport by size: one-way latency (half a ping-pong round trip) and throughput of 568 B,
//! 64 KiB and 1 MiB payloads between two processes, over iceoryx2 and over a Unix domain stream
//! socket, in the same run.
//!
//! What each side does with the bytes, so that both transports move and touch all of them:
//!
//! - **iceoryx2** ([`ipc::BytePublisher`], [`ipc::ByteSubscriber`]): the sender loans the
//!   payload in shared memory and writes every byte there ([`fill`]), sends, notifies; the
//!   receiver reads every byte where it lies ([`checksum`]) and answers the same way. No copy:
//!   the bytes are written once and read once.
//! - **Unix socket**: the sender writes every byte into its own buffer ([`fill`]) and
//!   `write`s it (the kernel copies it into the socket); the receiver `read`s it into its buffer
//!   (the kernel copies it out) and reads every byte ([`checksum`]). Two copies more per message.
//!
//! Each message starts with its sequence number (8 bytes) and the answer must carry it back; the
//! checksum of each received payload must be that of what was sent. Wait: the iceoryx2 receiver
//! blocks in a [`ipc::Waiter`] (the runtime's way: a WaitSet on the topic's event service) or, in
//! the `spin` variant, re-checks its subscriber for up to [`SPIN_BUDGET`] with `sched_yield`
//! between rounds before it blocks (the lockstep runtime's `ipc::Spin`); the socket blocks in
//! `read`.

use crate::transport::{FRAME_BYTES, PATIENCE, PING_TOPIC, PONG_TOPIC, Placement, QUIT, READY};
use anyhow::Context as _;
use ipc::{BytePublisher, ByteSubscriber, IpcNode, RunId, Spin, WaitOutcome, Waiter};
use std::io::{Read, Write};
use std::mem::MaybeUninit;
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::time::{Duration, Instant};

/// The payload sizes measured: a sensor frame, 64 KiB, 1 MiB.
pub const SIZES: [usize; 3] = [FRAME_BYTES, 64 * 1024, 1024 * 1024];

/// How long the spinning receiver re-checks before it blocks.
pub const SPIN_BUDGET: Duration = Duration::from_micros(200);

/// Round trips of a cell for `size` out of `round_trips` asked for: fewer for large payloads
/// (a 1 MiB round trip costs about a millisecond), at least 200.
pub fn round_trips_for(size: usize, round_trips: usize) -> usize {
    let scaled = round_trips * FRAME_BYTES / size.max(FRAME_BYTES);
    scaled.max(200).min(round_trips)
}

/// A way of moving payloads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SizedTransport {
    /// iceoryx2, the receiver blocking in a `Waiter`.
    Iceoryx2,
    /// iceoryx2, the receiver spinning first ([`SPIN_BUDGET`]).
    Iceoryx2Spin,
    /// A Unix domain stream socket, blocking reads.
    UnixSocket,
}

impl SizedTransport {
    /// Every one, in the order they run.
    pub const ALL: [Self; 3] = [Self::Iceoryx2, Self::Iceoryx2Spin, Self::UnixSocket];

    /// Short name for tables and keys.
    pub fn name(self) -> &'static str {
        match self {
            Self::Iceoryx2 => "iceoryx2",
            Self::Iceoryx2Spin => "iceoryx2_spin",
            Self::UnixSocket => "unix_socket",
        }
    }
}

/// Writes the payload of message `sequence` into `bytes` (at least 8 long): the sequence number,
/// then every further byte derived from it and its position. Returns the [`checksum`] of what it
/// wrote.
pub fn fill(bytes: &mut [MaybeUninit<u8>], sequence: u64) -> u64 {
    let head = sequence.to_le_bytes();
    let mut sum = 0u64;
    for (i, b) in bytes.iter_mut().enumerate() {
        let value = if i < 8 {
            head[i]
        } else {
            (sequence as u8).wrapping_add(i as u8)
        };
        b.write(value);
        sum = sum.wrapping_add(u64::from(value));
    }
    sum
}

/// The sum of every byte (wrapping): reading the whole payload.
pub fn checksum(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(0u64, |sum, &b| sum.wrapping_add(u64::from(b)))
}

/// The sequence number at the head of a payload, and its checksum.
fn read_message(bytes: &[u8]) -> (u64, u64) {
    let mut head = [0u8; 8];
    head.copy_from_slice(&bytes[..8]);
    (u64::from_le_bytes(head), checksum(bytes))
}

/// What a message's checksum must be.
fn expected_checksum(len: usize, sequence: u64) -> u64 {
    let mut scratch = vec![MaybeUninit::<u8>::uninit(); len];
    fill(&mut scratch, sequence)
}

/// One side of an iceoryx2 byte ping-pong: writes on one topic, reads the other.
struct IceoryxSide {
    // Ports before the node: they are dropped first.
    publisher: BytePublisher,
    subscriber: ByteSubscriber,
    waiter: Waiter,
    _node: IpcNode,
    spin: Duration,
}

impl IceoryxSide {
    fn open(
        run: &RunId,
        name: &str,
        out: ipc::Topic,
        inp: ipc::Topic,
        size: usize,
        spin: Duration,
    ) -> anyhow::Result<Self> {
        let node = IpcNode::create(run, name)?;
        Ok(Self {
            publisher: BytePublisher::open(node.node(), run, out, size)?,
            subscriber: ByteSubscriber::open(node.node(), run, inp)?,
            waiter: node.waiter(&[inp])?,
            _node: node,
            spin,
        })
    }

    fn send(&self, len: usize, sequence: u64) -> anyhow::Result<()> {
        self.publisher
            .publish_with(len, |bytes| {
                fill(bytes, sequence);
            })
            .with_context(|| format!("sending message {sequence}"))
    }

    /// The next message (sequence, checksum), spinning first if asked, then blocking; `None`
    /// on termination or when `keep_going` says so while idle.
    fn receive(&self, keep_going: &dyn Fn() -> bool) -> anyhow::Result<Option<(u64, u64)>> {
        let mut spin = Spin::new(self.spin);
        let deadline = Instant::now() + PATIENCE;
        loop {
            if let Some(message) = self.subscriber.receive_with(read_message) {
                return Ok(Some(message));
            }
            if spin.again() {
                continue;
            }
            match self.waiter.wait(Duration::from_secs(1))? {
                WaitOutcome::TerminationRequested => return Ok(None),
                WaitOutcome::TimedOut if !keep_going() || Instant::now() > deadline => {
                    return Ok(None);
                }
                WaitOutcome::TimedOut | WaitOutcome::Ready(_) => {}
            }
        }
    }
}

/// The peer's side of an iceoryx2 byte ping-pong of `size`-byte payloads in run `run`: a
/// [`READY`] message, then every ping answered with a payload of its own (written in place)
/// until a [`QUIT`] ping. `spin`: how long to re-check before blocking. Returns the number
/// answered.
pub fn iceoryx2_bytes_pong(
    run: &RunId,
    size: usize,
    spin: Duration,
    keep_going: impl Fn() -> bool,
) -> anyhow::Result<u64> {
    let side = IceoryxSide::open(run, "bench-bytes-pong", PONG_TOPIC, PING_TOPIC, size, spin)?;
    side.send(size, READY)?;
    let mut answered = 0;
    while let Some((sequence, _)) = side.receive(&keep_going)? {
        if sequence == QUIT {
            break;
        }
        side.send(size, sequence)?;
        answered += 1;
    }
    Ok(answered)
}

/// The peer's side of a Unix-socket byte ping-pong: connects to `path`, answers every
/// `size`-byte message with one of its own until a [`QUIT`] message or the end of the stream.
pub fn unix_socket_bytes_pong(path: &Path, size: usize) -> std::io::Result<u64> {
    let mut stream = UnixStream::connect(path)?;
    let mut buffer = vec![0u8; size];
    let mut answered = 0;
    loop {
        match stream.read_exact(&mut buffer) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(answered),
            Err(e) => return Err(e),
        }
        let (sequence, _) = read_message(&buffer);
        if sequence == QUIT {
            return Ok(answered);
        }
        fill(as_uninit(&mut buffer), sequence);
        stream.write_all(&buffer)?;
        answered += 1;
    }
}

fn as_uninit(bytes: &mut [u8]) -> &mut [MaybeUninit<u8>] {
    // SAFETY: MaybeUninit<u8> has u8's layout, and writing initialised bytes through it keeps
    // the slice initialised.
    unsafe { &mut *(bytes as *mut [u8] as *mut [MaybeUninit<u8>]) }
}

/// One measured cell: a transport, a payload size, a placement.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeCell {
    /// The transport.
    pub transport: SizedTransport,
    /// Payload bytes each way.
    pub size: usize,
    /// Where the two processes ran.
    pub placement: Placement,
    /// One-way latencies (round trip / 2), in ns.
    pub one_way_ns: Vec<u64>,
    /// Wall time of the measured round trips, in s.
    pub wall_s: f64,
    /// Steal the VM reported during the cell, in ms over all CPUs.
    pub steal_ms: Option<f64>,
}

impl SizeCell {
    /// Payload bytes moved per second, both directions counted: 2 × size × round trips / wall.
    pub fn bytes_per_s(&self) -> f64 {
        if self.wall_s > 0.0 {
            2.0 * self.size as f64 * self.one_way_ns.len() as f64 / self.wall_s
        } else {
            0.0
        }
    }
}

/// Runs `count` round trips after [`crate::transport::WARMUP_ROUND_TRIPS`] / 10 unmeasured
/// ones with `round_trip(sequence)`, which must send message `sequence` and return its answer's
/// (sequence, checksum); returns the one-way latencies and the wall time of the measured ones.
fn ping_loop(
    size: usize,
    count: usize,
    mut round_trip: impl FnMut(u64) -> anyhow::Result<(u64, u64)>,
) -> anyhow::Result<(Vec<u64>, f64)> {
    let warmup = crate::transport::WARMUP_ROUND_TRIPS / 10;
    let mut one_way_ns = Vec::with_capacity(count);
    let mut started = None;
    for i in 0..(warmup + count) as u64 {
        if i == warmup as u64 {
            started = Some(Instant::now());
        }
        let sent_ns = ipc::monotonic_ns();
        let (sequence, sum) = round_trip(i)?;
        let back_ns = ipc::monotonic_ns();
        anyhow::ensure!(sequence == i, "ping {i} was answered with {sequence}");
        // The checksum is checked on a sample only: computing the expected one costs a fill.
        if i % 64 == 0 {
            anyhow::ensure!(
                sum == expected_checksum(size, i),
                "the answer to ping {i} arrived damaged"
            );
        }
        if i >= warmup as u64 {
            one_way_ns.push((back_ns - sent_ns) / 2);
        }
    }
    let wall_s = started.map_or(0.0, |s| s.elapsed().as_secs_f64());
    Ok((one_way_ns, wall_s))
}

/// Measures one cell: starts the peer (`program bench-peer ...`), runs `round_trips` measured
/// round trips of `size`-byte payloads from a thread pinned as `placement` says, ends the peer
/// and removes the cell's iceoryx2 run or socket.
pub fn measure_size_cell(
    program: &Path,
    transport: SizedTransport,
    size: usize,
    placement: Placement,
    round_trips: usize,
) -> anyhow::Result<SizeCell> {
    use crate::peer::{PeerProcess, PeerRole, PeerSpec};
    let (own_cpu, peer_cpu) = placement.cpus();
    let run = RunId::fresh();
    let socket = std::env::temp_dir().join(format!("pfnav-bench-{run}.sock"));
    let window = crate::steal::StealWindow::open();
    let spec = PeerSpec {
        role: match transport {
            SizedTransport::Iceoryx2 => PeerRole::IceoryxBytesPong,
            SizedTransport::Iceoryx2Spin => PeerRole::IceoryxBytesSpinPong,
            SizedTransport::UnixSocket => PeerRole::UnixSocketBytesPong,
        },
        run: Some(run.to_string()),
        socket: Some(socket.display().to_string()),
        cpu: peer_cpu,
        grid_start_ns: None,
        bytes: Some(size),
        parent_pid: std::process::id(),
    };
    let measured = std::thread::scope(|scope| {
        scope
            .spawn(|| -> anyhow::Result<(Vec<u64>, f64)> {
                if let Some(cpu) = own_cpu {
                    ipc::set_affinity(&[cpu]).context("pinning the benchmark side")?;
                }
                match transport {
                    SizedTransport::Iceoryx2 | SizedTransport::Iceoryx2Spin => {
                        let spin = if transport == SizedTransport::Iceoryx2Spin {
                            SPIN_BUDGET
                        } else {
                            Duration::ZERO
                        };
                        let side = IceoryxSide::open(
                            &run,
                            "bench-bytes-ping",
                            PING_TOPIC,
                            PONG_TOPIC,
                            size,
                            spin,
                        )?;
                        let peer = PeerProcess::spawn(program, &spec)
                            .context("starting the pong process")?;
                        let ready = side.receive(&|| true)?;
                        anyhow::ensure!(
                            ready.map(|r| r.0) == Some(READY),
                            "the pong process did not say it was ready"
                        );
                        let samples = ping_loop(size, round_trips, |i| {
                            side.send(size, i)?;
                            side.receive(&|| true)?
                                .with_context(|| format!("no answer to ping {i}"))
                        })?;
                        side.send(size, QUIT)?;
                        peer.finish(PATIENCE);
                        Ok(samples)
                    }
                    SizedTransport::UnixSocket => {
                        let listener = UnixListener::bind(&socket)
                            .with_context(|| format!("binding {}", socket.display()))?;
                        let peer = PeerProcess::spawn(program, &spec)
                            .context("starting the pong process")?;
                        let mut stream =
                            crate::transport::UnixSocketPing::accept(&listener)?.into_stream();
                        let mut buffer = vec![0u8; size];
                        let samples = ping_loop(size, round_trips, |i| {
                            fill(as_uninit(&mut buffer), i);
                            stream.write_all(&buffer)?;
                            stream.read_exact(&mut buffer)?;
                            Ok(read_message(&buffer))
                        })?;
                        fill(as_uninit(&mut buffer), QUIT);
                        stream.write_all(&buffer)?;
                        peer.finish(PATIENCE);
                        Ok(samples)
                    }
                }
            })
            .join()
            .map_err(|_| anyhow::anyhow!("the measuring thread panicked"))?
    });
    let steal_ms = window.steal_ms();
    let _ = std::fs::remove_file(&socket);
    if transport != SizedTransport::UnixSocket {
        ipc::remove_run_resources(&run)
            .with_context(|| format!("removing the resources of run {run}"))?;
    }
    let (one_way_ns, wall_s) = measured?;
    Ok(SizeCell {
        transport,
        size,
        placement,
        one_way_ns,
        wall_s,
        steal_ms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filled_payload_carries_its_sequence_and_checksum() {
        let mut buffer = vec![0u8; 1000];
        let sum = fill(as_uninit(&mut buffer), 77);
        assert_eq!(read_message(&buffer), (77, sum));
        assert_eq!(expected_checksum(1000, 77), sum);
        assert_ne!(expected_checksum(1000, 78), sum);
    }

    #[test]
    fn large_payloads_get_fewer_round_trips_but_at_least_two_hundred() {
        assert_eq!(round_trips_for(FRAME_BYTES, 20_000), 20_000);
        assert_eq!(
            round_trips_for(64 * 1024, 20_000),
            200.max(20_000 * FRAME_BYTES / 65_536)
        );
        assert_eq!(round_trips_for(1024 * 1024, 20_000), 200);
        assert_eq!(round_trips_for(1024 * 1024, 100), 100);
    }

    #[test]
    fn iceoryx2_bytes_ping_pong_between_two_threads_moves_every_byte() {
        let run = RunId::fresh();
        let size = 64 * 1024;
        {
            let side = IceoryxSide::open(
                &run,
                "bench-bytes-ping",
                PING_TOPIC,
                PONG_TOPIC,
                size,
                SPIN_BUDGET,
            )
            .unwrap();
            let peer_run = run.clone();
            let peer = std::thread::spawn(move || {
                iceoryx2_bytes_pong(&peer_run, size, SPIN_BUDGET, || true)
            });
            assert_eq!(side.receive(&|| true).unwrap().map(|r| r.0), Some(READY));
            let (samples, wall_s) = ping_loop(size, 30, |i| {
                side.send(size, i)?;
                Ok(side.receive(&|| true)?.unwrap())
            })
            .unwrap();
            side.send(size, QUIT).unwrap();
            let warmup = crate::transport::WARMUP_ROUND_TRIPS / 10;
            assert_eq!(peer.join().unwrap().unwrap(), (warmup + 30) as u64);
            assert_eq!(samples.len(), 30);
            assert!(wall_s > 0.0);
        }
        ipc::remove_run_resources(&run).unwrap();
        assert!(ipc::run_files(&run).is_empty());
    }

    #[test]
    fn unix_socket_bytes_ping_pong_between_two_threads_moves_every_byte() {
        let path = std::env::temp_dir().join(format!("pfnav-bench-test-{}.sock", RunId::fresh()));
        let listener = UnixListener::bind(&path).unwrap();
        let size = 100_000;
        let peer_path = path.clone();
        let peer = std::thread::spawn(move || unix_socket_bytes_pong(&peer_path, size).unwrap());
        let (mut stream, _) = listener.accept().unwrap();
        let mut buffer = vec![0u8; size];
        let (samples, _) = ping_loop(size, 20, |i| {
            fill(as_uninit(&mut buffer), i);
            stream.write_all(&buffer)?;
            stream.read_exact(&mut buffer)?;
            Ok(read_message(&buffer))
        })
        .unwrap();
        fill(as_uninit(&mut buffer), QUIT);
        stream.write_all(&buffer).unwrap();
        let warmup = crate::transport::WARMUP_ROUND_TRIPS / 10;
        assert_eq!(peer.join().unwrap(), (warmup + 20) as u64);
        assert_eq!(samples.len(), 20);
        std::fs::remove_file(&path).unwrap();
    }
}
