//! The bridge hop between hosts beside the local hop, in the same bench run.
//!
//! Three runs of their own on this machine: `local`, and two "hosts" `a` and `b`, each a run id
//! of its own (no shared memory between them), linked by two real bridge processes (`pfnav node
//! bridge`, lockstep mode: stamps cross unchanged) over Zenoh on 127.0.0.1 at a free port,
//! without scouting: a's exports the sensor topic, b's imports it. The bench publishes sensor
//! frames (600 B) stamped with CLOCK_MONOTONIC and a receiver thread of its own, blocked in a
//! `Waiter` like a module, takes them:
//!
//! - **local hop**: published in `local`, received in `local` (one iceoryx2 hop: loan, send,
//!   notify, the receiver's wake-up);
//! - **bridge hop**: published in `a`, received in `b`: a's bridge wakes, copies the frame out
//!   and puts it on Zenoh, TCP over loopback, b's bridge takes it off Zenoh, checks it and
//!   publishes it into `b`, the receiver wakes.
//!
//! Both paced (one frame every [`PACE`]: no queue), one clock, so each sample is one frame's
//! one-way time. Then the bridge's throughput: frames published in `a` at each rate of
//! [`RATES`] for [`STEP`], on an absolute-time grid, and how many distinct ones reached `b`
//! (every topic keeps the latest frame only, so a bridge that cannot keep up skips frames rather
//! than queue them); the bridge sustains a rate when it delivers 99 % of it.

use super::peer::PeerProcess;
use super::steal::StealWindow;
use anyhow::{Context as _, bail};
use frames::{DirectionGrid, SensorFrame};
use ipc::{IpcNode, RunId, WaitOutcome, topics};
use launch::node::NodeArgs;
use launch::node::bridge::{BridgeArgs, TopicArg};
use launch::role::Role;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Between two paced frames.
pub const PACE: Duration = Duration::from_millis(1);

/// The rates of the throughput phase, frames per second.
pub const RATES: [u64; 6] = [1_000, 2_000, 5_000, 10_000, 20_000, 50_000];

/// How long the throughput phase publishes at each rate.
pub const STEP: Duration = Duration::from_secs(1);

/// One rate of the throughput phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateStep {
    /// The rate asked for, frames per second.
    pub target_per_s: u64,
    /// Frames published in `a`.
    pub sent: u64,
    /// Distinct frames received in `b`.
    pub received: u64,
    /// How long it published, s.
    pub seconds: f64,
}

impl RateStep {
    /// Frames published per second.
    pub fn offered_per_s(&self) -> f64 {
        self.sent as f64 / self.seconds
    }

    /// Frames delivered per second.
    pub fn delivered_per_s(&self) -> f64 {
        self.received as f64 / self.seconds
    }

    /// Whether the bridge carried 99 % of the frames.
    pub fn sustained(&self) -> bool {
        self.received as f64 >= 0.99 * self.sent as f64
    }
}

/// What the bridge section measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BridgeRun {
    /// One-way times of the local hop, ns.
    pub local_ns: Vec<u64>,
    /// Paced frames of the local hop that never arrived (overwritten before the receiver woke:
    /// every topic keeps the latest frame only).
    pub local_lost: u64,
    /// One-way times of the bridge hop, ns.
    pub bridge_ns: Vec<u64>,
    /// Paced frames of the bridge hop that never arrived.
    pub bridge_lost: u64,
    /// The throughput phase, one step per rate of [`RATES`].
    pub rates: Vec<RateStep>,
    /// Steal the VM reported meanwhile, ms over all CPUs.
    pub steal_ms: Option<f64>,
}

/// Starts a bridge process (killed on drop, like a peer).
fn start_bridge(program: &Path, run: &RunId, bridge: BridgeArgs) -> anyhow::Result<PeerProcess> {
    let mut args = NodeArgs::new(Role::Bridge, run.as_str(), super::SCENARIO);
    args.bridge = bridge;
    let child = Command::new(program)
        .arg("node")
        .args(args.to_args())
        .env(launch::logs::FILTER_ENV, "warn")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .context("starting a bridge")?;
    Ok(PeerProcess::adopt(child, "bridge"))
}

/// A frame received: its sequence number and its one-way time, ns.
type Arrival = (u64, u64);

/// A thread of the bench, blocked in a `Waiter` on the sensor topic of `run` like a module:
/// for each frame, its sequence and its one-way time (now − its stamp), until `stop`.
fn receiver(
    run: RunId,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<std::thread::JoinHandle<anyhow::Result<Vec<Arrival>>>> {
    let (ready, opened) = std::sync::mpsc::sync_channel(1);
    let thread = std::thread::spawn(move || {
        let node = IpcNode::create(&run, "bench-receiver")?;
        let subscriber = node.subscriber(topics::SENSORS)?;
        let waiter = node.waiter(&[topics::SENSORS.topic()])?;
        let _ = ready.send(());
        let mut got = Vec::with_capacity(1 << 16);
        while !stop.load(Ordering::Relaxed) {
            if let WaitOutcome::TerminationRequested = waiter.wait(Duration::from_millis(20))? {
                break;
            }
            subscriber.drain(|frame: &SensorFrame| {
                let now = ipc::monotonic_ns();
                got.push((
                    frame.header.sequence,
                    now.saturating_sub(frame.header.stamp_ns),
                ));
            });
        }
        Ok(got)
    });
    opened
        .recv_timeout(Duration::from_secs(10))
        .context("the receiver thread did not open its ports")?;
    Ok(thread)
}

/// Publishes `count` paced frames in `run` numbered from `first`, then waits a moment for the
/// last one.
fn paced(publisher: &ipc::Publisher<SensorFrame>, first: u64, count: u64) -> anyhow::Result<()> {
    let mut frame = SensorFrame::empty(DirectionGrid::paper(), 100.0);
    for sequence in first..first + count {
        frame.header.sequence = sequence;
        frame.header.tick = sequence;
        frame.header.stamp_ns = ipc::monotonic_ns();
        publisher.publish(&frame)?;
        std::thread::sleep(PACE);
    }
    std::thread::sleep(Duration::from_millis(200));
    Ok(())
}

/// The one-way times of the frames numbered `first..first + count` in `got` (each once), and
/// how many never came.
fn one_way(got: &[(u64, u64)], first: u64, count: u64) -> (Vec<u64>, u64) {
    let mut seen = std::collections::BTreeMap::new();
    for &(sequence, ns) in got {
        if (first..first + count).contains(&sequence) {
            seen.entry(sequence).or_insert(ns);
        }
    }
    let lost = count - seen.len() as u64;
    (seen.into_values().collect(), lost)
}

/// Measures `frames` paced frames over each hop, then the bridge's throughput.
pub fn measure(program: &Path, frames: u64) -> anyhow::Result<BridgeRun> {
    let (local, a, b) = (RunId::fresh(), RunId::fresh(), RunId::fresh());
    let result = measure_in(program, frames, &local, &a, &b);
    for run in [&local, &a, &b] {
        let _ = ipc::remove_run_resources(run);
    }
    result
}

fn measure_in(
    program: &Path,
    frames: u64,
    local: &RunId,
    a: &RunId,
    b: &RunId,
) -> anyhow::Result<BridgeRun> {
    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let net_run = format!("bench-{}", std::process::id());
    let exporting = start_bridge(
        program,
        a,
        BridgeArgs {
            bridge_run: Some(net_run.clone()),
            exports: vec![TopicArg(topics::SENSORS.topic())],
            listen: vec![endpoint.clone()],
            no_scouting: true,
            ..BridgeArgs::default()
        },
    )?;
    let importing = start_bridge(
        program,
        b,
        BridgeArgs {
            bridge_run: Some(net_run),
            imports: vec![TopicArg(topics::SENSORS.topic())],
            connect: vec![endpoint],
            no_scouting: true,
            ..BridgeArgs::default()
        },
    )?;
    let window = StealWindow::open();

    // The local hop.
    let stop = Arc::new(AtomicBool::new(false));
    let local_node = IpcNode::create(local, "bench-sender")?;
    let local_publisher = local_node.publisher(topics::SENSORS)?;
    let thread = receiver(local.clone(), stop.clone())?;
    paced(&local_publisher, 0, frames)?;
    stop.store(true, Ordering::Relaxed);
    let got = thread
        .join()
        .map_err(|_| anyhow::anyhow!("receiver panicked"))??;
    let (local_ns, local_lost) = one_way(&got, 0, frames);

    // The bridge hop: first until the link is up (frames numbered from 1 << 40).
    let stop = Arc::new(AtomicBool::new(false));
    let node = IpcNode::create(a, "bench-sender")?;
    let publisher = node.publisher(topics::SENSORS)?;
    let thread = receiver(b.clone(), stop.clone())?;
    let warm_up = 1u64 << 40;
    let deadline = Instant::now() + Duration::from_secs(30);
    let check = IpcNode::create(b, "bench-check")?;
    let arrived = check.subscriber(topics::SENSORS)?;
    let mut frame = SensorFrame::empty(DirectionGrid::paper(), 100.0);
    frame.header.sequence = warm_up;
    loop {
        frame.header.stamp_ns = ipc::monotonic_ns();
        publisher.publish(&frame)?;
        std::thread::sleep(Duration::from_millis(20));
        if arrived.latest().is_some() {
            break;
        }
        if Instant::now() > deadline {
            bail!("the two bridges did not link within 30 s");
        }
    }
    drop(arrived);
    drop(check);
    paced(&publisher, 0, frames)?;

    // Throughput: each rate on an absolute grid, frames numbered from 1 << 41 + step << 32.
    let mut rates = Vec::new();
    for (step, &rate) in RATES.iter().enumerate() {
        let first = (1u64 << 41) + ((step as u64) << 32);
        let period_ns = 1_000_000_000 / rate;
        let started = ipc::monotonic_ns();
        let mut sequence = first;
        loop {
            let due = started + (sequence - first) * period_ns;
            if due >= started + STEP.as_nanos() as u64 {
                break;
            }
            ipc::sleep_until_ns(due);
            frame.header.sequence = sequence;
            frame.header.stamp_ns = ipc::monotonic_ns();
            publisher.publish(&frame)?;
            sequence += 1;
        }
        let seconds = (ipc::monotonic_ns() - started) as f64 / 1e9;
        rates.push((rate, first, sequence - first, seconds));
        std::thread::sleep(Duration::from_millis(300));
    }
    stop.store(true, Ordering::Relaxed);
    let got = thread
        .join()
        .map_err(|_| anyhow::anyhow!("receiver panicked"))??;
    let (bridge_ns, bridge_lost) = one_way(&got, 0, frames);
    let rates = rates
        .into_iter()
        .map(|(target_per_s, first, sent, seconds)| RateStep {
            target_per_s,
            sent,
            received: one_way(&got, first, sent).0.len() as u64,
            seconds,
        })
        .collect();
    // SIGTERM: each ends its Zenoh session and its iceoryx2 nodes.
    for bridge in [exporting, importing] {
        bridge.terminate(Duration::from_secs(3));
    }
    Ok(BridgeRun {
        local_ns,
        local_lost,
        bridge_ns,
        bridge_lost,
        rates,
        steal_ms: window.steal_ms(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_frame_counts_once_and_the_missing_ones_are_lost() {
        let got = [(0, 10), (1, 20), (1, 99), (3, 40), (1 << 41, 5)];
        let (ns, lost) = one_way(&got, 0, 4);
        assert_eq!(ns, [10, 20, 40]);
        assert_eq!(lost, 1);
    }
}
