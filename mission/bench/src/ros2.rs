//! The ROS 2 bridge's cost: real-time runs of [`SCENARIO`] exactly as `pfnav run small
//! --realtime` makes them (the bench starts that command as a child: the built-in launch, its
//! supervisor, its processes, their schedulers and settings), without and with `--ros2` (which
//! adds the ROS 2 bridge process), one after the other, alternating, in the same bench run.
//!
//! Per run the bench joins the run as an observer (an iceoryx2 node of the run, as `pfnav top`
//! does: it subscribes to the composed ticks, the status reports and the notices, publishes
//! nothing) and, with the bridge, as a ROS 2 node of a DDS domain of its own (`ROS_DOMAIN_ID`
//! from the bench's pid, on localhost) subscribed to `/cmd_vel` ([`ros2_dds::CmdVelListener`]).
//! Over the ticks from [`WARMUP_TICKS`] to [`WINDOW_END_TICK`] it measures:
//!
//! - each process's CPU time (user + system, `/proc`) per tick, by role;
//! - the composer's deadline misses and the bridge's loop allocations and faults, from the
//!   processes' own status reports (differences between the window's two ends);
//! - `/cmd_vel` latency: the composer's publish of the command (its `MotorCommand`'s
//!   `header.stamp_ns`, CLOCK_MONOTONIC, taken just before the publish; the composed frame
//!   carries the same command) to the bench's DDS subscriber having the Twist in hand (the
//!   bench's own CLOCK_MONOTONIC when its poll on the subscription returned, on a thread that
//!   does nothing else: [`Hearing`]);
//! - the steal the VM reported meanwhile.
//!
//! Each run is the product's own: its supervisor gives it a run id, hence its own iceoryx2
//! prefix (`pfnav.<run-id>.`), and the bench's DDS domain is its own ([`domain_of_pid`]), so
//! benches and tests running side by side never hear each other. No hog runs: this is the
//! bridge's cost on the machine as it is.

use super::steal::{CpuTimes, read_cpu_times, steal_ms_between, ticks_per_second};
use anyhow::{Context as _, bail};
use frames::{ComposedFrame, NodeStatusFrame, NoticeKind, RunNoticeFrame, Tick};
use ipc::{IpcNode, RunId, Subscriber, topics};
use launch::role::Role;
use ros2::msg::Twist;
use ros2_dds::{CmdVelListener, HeardTwist};
use std::collections::{BTreeMap, HashMap};
use std::io::Read as _;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The scenario run: the short one (about 250 ticks to its goal, 13 s).
pub const SCENARIO: &str = "small";

/// Ticks of each run left out before measuring: the processes' start, and the DDS discovery
/// between the bridge and the bench's subscriber.
pub const WARMUP_TICKS: Tick = 40;

/// The last tick measured of each run (short of the goal of [`SCENARIO`]; a run that ends
/// sooner is measured to its last snapshot).
pub const WINDOW_END_TICK: Tick = 220;

/// Ticks between two readings of every process's CPU time and status (the window's ends are
/// two of them: the last one taken is the end).
pub const SNAPSHOT_EVERY: Tick = 20;

/// How long one run may take before the section gives up on it.
pub const RUN_PATIENCE: Duration = Duration::from_secs(90);

/// How long the bench goes on hearing `/cmd_vel` once the run has ended.
const LAST_SAMPLES: Duration = Duration::from_millis(200);

/// How long the bench's loop sleeps between two reads of the run's topics (their subscribers
/// buffer 64 frames, 3.2 s).
const POLL: Duration = Duration::from_millis(10);

/// How long the hearing thread's poll waits at most, so that it sees its stop soon.
const HEAR_POLL: Duration = Duration::from_millis(20);

/// The process names of the figures: the supervisor (the `pfnav run` child) and the roles.
pub const SUPERVISOR: &str = "supervisor";

/// One setting's figures (without or with the bridge), summed over its runs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ros2Setting {
    /// Whether the run had `--ros2`.
    pub bridge: bool,
    /// Runs measured.
    pub runs: u32,
    /// Ticks measured (composed ticks between the windows' two ends, over the runs).
    pub ticks: u64,
    /// CPU time (user + system) over the windows, ns, by process (`supervisor`, `driver`,
    /// `avoid`, `compass`, `mapnavi`, `composer`, `ros2`); a process gone meanwhile is left out.
    pub cpu_ns: BTreeMap<String, u64>,
    /// The composer's deadline misses over the windows, from its status; `None` if a window had
    /// no status of it.
    pub composer_misses: Option<u64>,
    /// The bridge's counted loop ticks over the windows (its status's `loop_ticks`).
    pub bridge_loop_ticks: u64,
    /// The bridge's heap allocations over those ticks, counted inside it; `None` when it did
    /// not count (or without the bridge).
    pub bridge_loop_allocations: Option<u64>,
    /// The bridge's faults over the windows (DDS writes RustDDS refused).
    pub bridge_faults: Option<u64>,
    /// Restarts the supervisors reported, over the runs.
    pub restarts: u64,
    /// Commands published in the windows, with the bridge (each should be a Twist); 0 without.
    pub sent: u64,
    /// Of those, commands whose Twist the bench heard on `/cmd_vel`.
    pub heard: u64,
    /// Twists heard that matched no command held (see [`associate`]), and samples that did not
    /// decode.
    pub unmatched: u64,
    /// Command publish → Twist in the bench's hands, ns, each heard command of the windows.
    pub cmd_vel_latency_ns: Vec<u64>,
    /// Command publish → the bridge's write of its Twist (the DDS sample's source timestamp,
    /// the bridge's wall clock, brought onto CLOCK_MONOTONIC by the bench's reading of both
    /// clocks), ns: the part of the latency before DDS carries it.
    pub bridge_write_ns: Vec<u64>,
    /// Steal the VM reported over the windows, ms summed over CPUs.
    pub steal_ms: Option<f64>,
}

/// The section's raw figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Ros2Run {
    /// The scenario.
    pub scenario: String,
    /// The DDS domain of the bench's runs.
    pub domain: u16,
    /// The run ids of the runs measured, in order.
    pub run_ids: Vec<String>,
    /// The runs without `--ros2`.
    pub without: Ros2Setting,
    /// The runs with `--ros2`.
    pub with: Ros2Setting,
}

/// The DDS domain of this bench's runs: one of its own from its pid (as each ROS 2 test has),
/// in 1-232 (0 is everyone's).
pub fn domain_of_pid(pid: u32) -> u16 {
    (pid % u32::from(ros2_dds::MAX_DOMAIN_ID)) as u16 + 1
}

/// Runs `runs` real-time runs of [`SCENARIO`] without the bridge and as many with it,
/// alternating (without first), with `program` as the `pfnav` binary.
pub fn measure(program: &Path, runs: u32) -> anyhow::Result<Ros2Run> {
    let domain = domain_of_pid(std::process::id());
    let mut result = Ros2Run {
        scenario: SCENARIO.to_owned(),
        domain,
        run_ids: Vec::new(),
        without: Ros2Setting::default(),
        with: Ros2Setting {
            bridge: true,
            ..Ros2Setting::default()
        },
    };
    for run in 0..runs.max(1) {
        for bridge in [false, true] {
            eprintln!(
                "bench: ros2: run {} of {} {} the ROS 2 bridge ...",
                run + 1,
                runs.max(1),
                if bridge { "with" } else { "without" }
            );
            let (run_id, figures) = measure_run(program, bridge, domain).with_context(|| {
                format!("a run {} --ros2", if bridge { "with" } else { "without" })
            })?;
            result.run_ids.push(run_id);
            let setting = if bridge {
                &mut result.with
            } else {
                &mut result.without
            };
            setting.add(figures);
        }
    }
    Ok(result)
}

/// One run's figures.
#[derive(Clone, Debug, Default, PartialEq)]
struct RunFigures {
    ticks: u64,
    cpu_ns: BTreeMap<String, u64>,
    composer_misses: Option<u64>,
    bridge_loop: Option<(u64, Option<u64>)>,
    bridge_faults: Option<u64>,
    restarts: u64,
    association: Association,
    steal_ms: Option<f64>,
}

/// A count summed over runs: a run that could not count it makes the sum unknown, except the
/// first run's, which stands alone.
fn sum_known<T: std::ops::Add<Output = T>>(
    sum: Option<T>,
    run: Option<T>,
    first: bool,
) -> Option<T> {
    match (sum, run) {
        (Some(a), Some(b)) => Some(a + b),
        (None, b) if first => b,
        _ => None,
    }
}

impl Ros2Setting {
    fn add(&mut self, run: RunFigures) {
        let first = self.runs == 0;
        self.runs += 1;
        self.ticks += run.ticks;
        for (name, ns) in run.cpu_ns {
            *self.cpu_ns.entry(name).or_default() += ns;
        }
        self.composer_misses = sum_known(self.composer_misses, run.composer_misses, first);
        if let Some((ticks, allocations)) = run.bridge_loop {
            self.bridge_loop_ticks += ticks;
            self.bridge_loop_allocations =
                sum_known(self.bridge_loop_allocations, allocations, first);
        }
        self.bridge_faults = sum_known(self.bridge_faults, run.bridge_faults, first);
        self.restarts += run.restarts;
        self.sent += run.association.sent;
        self.heard += run.association.heard;
        self.unmatched += run.association.unmatched;
        self.cmd_vel_latency_ns.extend(run.association.latency_ns);
        self.bridge_write_ns.extend(run.association.write_ns);
        self.steal_ms = sum_known(self.steal_ms, run.steal_ms, first);
    }
}

/// What the bench read at one point of a run.
#[derive(Clone, Debug)]
struct Snapshot {
    /// The newest composed tick seen.
    tick: Tick,
    /// CPU time so far by pid.
    cpu_ns: HashMap<u32, u64>,
    /// The latest status of each process by pid.
    status: HashMap<u32, NodeStatusFrame>,
    steal: Option<CpuTimes>,
}

/// A command as the bench saw it on the composed topic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeenCommand {
    /// The tick composed.
    pub tick: Tick,
    /// The periods the composer skipped before it (its frame's `skipped_periods`).
    pub skipped: u64,
    /// The composer's publish (CLOCK_MONOTONIC ns).
    pub stamp_ns: u64,
    /// The Twist the bridge makes of it.
    pub twist: Twist,
}

/// A Twist as the bench heard it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heard {
    /// In the bench's hands (CLOCK_MONOTONIC ns).
    pub at_ns: u64,
    /// The sample.
    pub sample: HeardTwist,
}

/// The commands of a window matched with the Twists heard.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Association {
    /// Commands of the window.
    pub sent: u64,
    /// Of those, heard.
    pub heard: u64,
    /// Twists that matched no command.
    pub unmatched: u64,
    /// Publish → in hand, ns, per heard command of the window, in tick order.
    pub latency_ns: Vec<u64>,
    /// Publish → the bridge's write (source timestamp), ns, per heard command that had one.
    pub write_ns: Vec<u64>,
}

/// Matches the Twists `heard` with the `commands` (every composed frame of the run, in the
/// order the composer published them, from the run's first) and measures those of ticks in
/// `window` (from its start, excluded, to its end, included).
///
/// How a Twist is told to be a command's, exactly: the bridge writes one Twist on `/cmd_vel`
/// per composed frame, in the order it reads them from the composed topic (it subscribes before
/// the run's go and the topic keeps 64 frames, so it reads them all, from the first), and a DDS
/// writer numbers its writes 1, 2, 3, ... (the sample's sequence number). So the Twist of
/// sequence number n is the n-th composed frame's, which the bench holds in the same order
/// (its subscriber, also connected before the go, gets the same frames). A Twist has no stamp,
/// so its value checks this: it is taken only if it equals the Twist of that command's values
/// (bit for bit: the same conversion, `Twist::of_command`); else it counts as `unmatched`,
/// never as a sample. `source_to_monotonic_ns` brings a source timestamp (the bridge's wall
/// clock, Unix ns) onto CLOCK_MONOTONIC.
pub fn associate(
    commands: &[SeenCommand],
    heard: &[Heard],
    window: (Tick, Tick),
    source_to_monotonic_ns: impl Fn(i64) -> Option<u64>,
) -> Association {
    let mut heard_at: Vec<Option<(u64, Option<u64>)>> = vec![None; commands.len()];
    let mut unmatched = 0;
    for h in heard {
        let Some(index) = usize::try_from(h.sample.sequence - 1).ok() else {
            unmatched += 1;
            continue;
        };
        // Past the commands held: composed after the bench left the run, of no window.
        let Some(command) = commands.get(index) else {
            continue;
        };
        if command.twist == h.sample.twist && heard_at[index].is_none() {
            let written = h.sample.source_unix_ns.and_then(&source_to_monotonic_ns);
            heard_at[index] = Some((h.at_ns, written));
        } else {
            unmatched += 1;
        }
    }
    let mut association = Association {
        unmatched,
        ..Association::default()
    };
    for (command, heard) in commands.iter().zip(&heard_at) {
        if command.tick <= window.0 || command.tick > window.1 {
            continue;
        }
        association.sent += 1;
        if let Some((at_ns, written)) = heard {
            association.heard += 1;
            association
                .latency_ns
                .push(at_ns.saturating_sub(command.stamp_ns));
            if let Some(written) = written {
                association
                    .write_ns
                    .push(written.saturating_sub(command.stamp_ns));
            }
        }
    }
    association
}

/// Whether `commands` are every composed frame of the run from its first: the composer's first
/// tick is its grid's point 0 plus the periods it skipped to reach it, and each later tick is
/// the one before plus one plus the periods skipped. [`associate`] counts on it (the n-th
/// Twist is the n-th frame's); a bench that joined late or fell 64 frames behind holds fewer.
pub fn check_every_frame(commands: &[SeenCommand]) -> anyhow::Result<()> {
    let Some(first) = commands.first() else {
        return Ok(());
    };
    if first.tick != first.skipped {
        bail!(
            "the bench's first composed frame is tick {} ({} skipped), not the run's first",
            first.tick,
            first.skipped
        );
    }
    for pair in commands.windows(2) {
        if pair[1].tick != pair[0].tick + 1 + pair[1].skipped {
            bail!(
                "the bench missed composed frames between ticks {} and {}",
                pair[0].tick,
                pair[1].tick
            );
        }
    }
    Ok(())
}

/// The bench's `/cmd_vel` subscriber on a thread of its own: it waits in the subscription's
/// poll and stamps each Twist the moment the wait returns, so that the bench's other work
/// (reading the run's topics and `/proc`) never delays a stamp.
#[derive(Debug)]
pub struct Hearing {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<anyhow::Result<Heards>>>,
}

/// What a [`Hearing`] heard: every Twist, and the samples that did not decode.
type Heards = (Vec<Heard>, u64);

impl Hearing {
    /// Starts hearing on `listener`.
    pub fn start(mut listener: CmdVelListener) -> anyhow::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let stopped = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name("cmd-vel".to_owned())
            .spawn(move || {
                let mut heard = Vec::with_capacity(1024);
                while !stopped.load(Ordering::Relaxed) {
                    listener.wait(HEAR_POLL)?;
                    let at_ns = ipc::monotonic_ns();
                    while let Some(sample) = listener.take() {
                        heard.push(Heard { at_ns, sample });
                    }
                }
                Ok((heard, listener.undecoded()))
            })
            .context("starting the /cmd_vel thread")?;
        Ok(Self {
            stop,
            thread: Some(thread),
        })
    }

    /// Stops hearing: every Twist heard, and the samples that did not decode.
    pub fn finish(mut self) -> anyhow::Result<Heards> {
        self.stop.store(true, Ordering::Relaxed);
        let thread = self
            .thread
            .take()
            .context("the thread runs until finished")?;
        thread
            .join()
            .map_err(|_| anyhow::anyhow!("the /cmd_vel thread panicked"))?
            .context("hearing /cmd_vel")
    }
}

impl Drop for Hearing {
    fn drop(&mut self) {
        // A run given up on: stop the thread (and leave the DDS domain) all the same.
        self.stop.store(true, Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The `pfnav run` child: SIGTERM (its supervisor ends its processes and removes the run's
/// files), then SIGKILL after a grace (its janitor removes them), and reaped, whatever happens.
struct RunChild {
    child: Option<Child>,
}

impl RunChild {
    fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, Child::id)
    }

    fn child(&mut self) -> &mut Child {
        self.child.as_mut().expect("the child lives until drop")
    }
}

impl Drop for RunChild {
    fn drop(&mut self) {
        let Some(mut child) = self.child.take() else {
            return;
        };
        if matches!(child.try_wait(), Ok(Some(_))) {
            return;
        }
        // SAFETY: kill(2) takes plain integers; the pid is our own child, not yet reaped.
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if matches!(child.try_wait(), Ok(Some(_))) {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
}

/// The bench's ports in the run, dropped as soon as the window is measured or the run ends (so
/// that the supervisor can remove the run's files at its end).
struct Observer {
    composed: Subscriber<ComposedFrame>,
    status: Subscriber<NodeStatusFrame>,
    notices: Subscriber<RunNoticeFrame>,
    _node: IpcNode,
}

/// The run of the supervisor `pid`, once it has files.
fn run_of(child: &mut RunChild) -> anyhow::Result<RunId> {
    let pid = child.pid() as i32;
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if let Some(run) = ipc::runs_with_files()
            .into_iter()
            .find(|run| launch::runs::supervisor_pid(run) == Some(pid))
        {
            return Ok(run);
        }
        if let Some(exit) = child.child().try_wait()? {
            bail!("pfnav run ended at start: {exit}");
        }
        if Instant::now() > deadline {
            bail!("pfnav run made no run within 10 s");
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// CLOCK_REALTIME - CLOCK_MONOTONIC now, ns: read both, the monotonic one on each side.
fn realtime_minus_monotonic_ns() -> i64 {
    let before = ipc::monotonic_ns();
    let real = ipc::realtime_ns();
    let after = ipc::monotonic_ns();
    real as i64 - (before / 2 + after / 2) as i64
}

fn snapshot(tick: Tick, supervisor: u32, status: &HashMap<u32, NodeStatusFrame>) -> Snapshot {
    let cpu_ns = (status.keys().copied().chain([supervisor]))
        .filter_map(|pid| Some((pid, super::cpu::process_cpu_ns(pid)?)))
        .collect();
    Snapshot {
        tick,
        cpu_ns,
        status: status.clone(),
        steal: read_cpu_times(),
    }
}

/// One run: `pfnav run small --realtime --json`, with `--ros2` if `bridge`, in DDS domain
/// `domain`.
/// Returns the run's id and figures.
fn measure_run(program: &Path, bridge: bool, domain: u16) -> anyhow::Result<(String, RunFigures)> {
    // Before the run: so that the bridge's writer finds the reader as it joins.
    let hearing = bridge
        .then(|| CmdVelListener::open(domain, "bench"))
        .transpose()
        .with_context(|| format!("joining ROS 2 domain {domain}"))?
        .map(Hearing::start)
        .transpose()?;
    let mut command = Command::new(program);
    command.args(["run", SCENARIO, "--realtime", "--json"]);
    if bridge {
        command.arg("--ros2");
    }
    let mut child = RunChild {
        child: Some(
            command
                .env(ros2_dds::DOMAIN_VARIABLE, domain.to_string())
                .env(launch::logs::FILTER_ENV, "warn")
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::inherit())
                .spawn()
                .context("starting pfnav run")?,
        ),
    };
    let mut stdout = child.child().stdout.take().context("the run's stdout")?;
    let summary = std::thread::spawn(move || {
        let mut text = String::new();
        stdout.read_to_string(&mut text).map(|_| text)
    });
    let supervisor = child.pid();
    let run = run_of(&mut child)?;
    let node = IpcNode::create(&run, &format!("observer-{}", std::process::id()))
        .context("joining the run")?;
    let mut observer = Some(Observer {
        composed: node.recording_subscriber(topics::COMPOSED)?,
        status: node.subscriber(topics::STATUS)?,
        notices: node.recording_subscriber(topics::NOTICES)?,
        _node: node,
    });
    let clock_offset = realtime_minus_monotonic_ns();
    let mut commands: Vec<SeenCommand> = Vec::with_capacity(512);
    let mut status: HashMap<u32, NodeStatusFrame> = HashMap::new();
    let mut snapshots: Vec<Snapshot> = Vec::new();
    let mut next_snapshot = WARMUP_TICKS;
    let deadline = Instant::now() + RUN_PATIENCE;
    let mut ended_at: Option<Instant> = None;
    loop {
        std::thread::sleep(POLL);
        if let Some(ports) = &observer {
            ports.composed.drain(|c| {
                commands.push(SeenCommand {
                    tick: c.header.tick,
                    skipped: c.skipped_periods,
                    stamp_ns: c.command.header.stamp_ns,
                    twist: Twist::of_command(&c.command),
                })
            });
            ports.status.drain(|s| {
                status.insert(s.pid, *s);
            });
            let mut ended = false;
            ports
                .notices
                .drain(|n| ended |= n.kind() == Some(NoticeKind::End));
            let newest = commands.last().map(|c| c.tick);
            if let Some(tick) = newest.filter(|&t| t >= next_snapshot) {
                snapshots.push(snapshot(tick, supervisor, &status));
                next_snapshot = (tick / SNAPSHOT_EVERY + 1) * SNAPSHOT_EVERY;
            }
            if ended || next_snapshot > WINDOW_END_TICK {
                // Measured, or over: leave the run, so that its end is not held up by us.
                observer = None;
            }
        }
        let over = child.child().try_wait()?.is_some();
        if over && ended_at.is_none() {
            ended_at = Some(Instant::now());
        }
        if ended_at.is_some_and(|at| at.elapsed() >= LAST_SAMPLES) || (over && hearing.is_none()) {
            break;
        }
        if Instant::now() > deadline {
            bail!("the run did not end within {RUN_PATIENCE:?}");
        }
    }
    let (heard, undecoded) = match hearing {
        Some(hearing) => hearing.finish()?,
        None => (Vec::new(), 0),
    };
    let exit = child.child().wait()?;
    let summary = summary
        .join()
        .map_err(|_| anyhow::anyhow!("reading the run's summary panicked"))?
        .context("reading the run's summary")?;
    // Exit 1 (goal not reached) is a finished run too; 2 is an error, 3 an unsafe run.
    if exit.code().is_none_or(|code| code > 1) {
        bail!("pfnav run ended with {exit}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&summary).context("the run's JSON summary")?;
    let (Some(first), Some(last)) = (snapshots.first(), snapshots.last()) else {
        bail!("the run ended before tick {WARMUP_TICKS}");
    };
    if last.tick <= first.tick {
        bail!(
            "the run ended before a window was measured (tick {})",
            first.tick
        );
    }
    check_every_frame(&commands)?;
    // Without the bridge no Twist is sent: nothing to associate.
    let mut association = if bridge {
        associate(&commands, &heard, (first.tick, last.tick), |unix_ns| {
            u64::try_from(unix_ns - clock_offset).ok()
        })
    } else {
        Association::default()
    };
    association.unmatched += undecoded;
    let figures = window_figures(first, last, supervisor, bridge, &summary, association);
    Ok((run.as_str().to_owned(), figures))
}

/// The figures of the window between snapshots `first` and `last` of a run.
fn window_figures(
    first: &Snapshot,
    last: &Snapshot,
    supervisor: u32,
    bridge: bool,
    summary: &serde_json::Value,
    association: Association,
) -> RunFigures {
    let name_of = |pid: u32| -> Option<&'static str> {
        if pid == supervisor {
            return Some(SUPERVISOR);
        }
        let status = last.status.get(&pid)?;
        Role::from_code(status.role).map(Role::as_str)
    };
    let mut cpu_ns = BTreeMap::new();
    for (pid, before) in &first.cpu_ns {
        if let (Some(after), Some(name)) = (last.cpu_ns.get(pid), name_of(*pid)) {
            *cpu_ns.entry(name.to_owned()).or_default() += after.saturating_sub(*before);
        }
    }
    // The process of `role` in both snapshots: its status at each end.
    let of_role = |role: Role| {
        let before = first.status.values().find(|s| s.role == role.code())?;
        let after = last.status.get(&before.pid)?;
        Some((before, after))
    };
    let composer_misses = of_role(Role::Composer)
        .map(|(before, after)| after.deadline_misses.saturating_sub(before.deadline_misses));
    let bridge_status = of_role(Role::Ros2).filter(|_| bridge);
    let bridge_loop = bridge_status.map(|(before, after)| {
        (
            after.loop_ticks.saturating_sub(before.loop_ticks),
            (after.allocations_counted == 1).then(|| {
                after
                    .loop_allocations
                    .saturating_sub(before.loop_allocations)
            }),
        )
    });
    let bridge_faults =
        bridge_status.map(|(before, after)| after.faults.saturating_sub(before.faults));
    RunFigures {
        ticks: last.tick - first.tick,
        cpu_ns,
        composer_misses,
        bridge_loop,
        bridge_faults,
        restarts: summary["restarts"].as_u64().unwrap_or(0),
        association,
        steal_ms: steal_ms_between(first.steal, last.steal, ticks_per_second()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frames::MotorCommand;

    fn command(tick: Tick, v: f64) -> SeenCommand {
        let command = MotorCommand {
            v_cm_s: v,
            omega_rad_s: 0.1,
            ..MotorCommand::default()
        };
        SeenCommand {
            tick,
            skipped: 0,
            stamp_ns: 1_000_000 * tick,
            twist: Twist::of_command(&command),
        }
    }

    fn heard(command: &SeenCommand, sequence: i64, after_ns: u64) -> Heard {
        Heard {
            at_ns: command.stamp_ns + after_ns,
            sample: HeardTwist {
                twist: command.twist,
                sequence,
                source_unix_ns: Some((command.stamp_ns + after_ns / 2) as i64 + 5),
            },
        }
    }

    #[test]
    fn a_twist_is_its_sequence_numbers_command_when_the_values_agree() {
        // Equal values on ticks 1-3: only the sequence number tells them apart.
        let commands: Vec<SeenCommand> = (0..6)
            .map(|t| command(t, if (1..4).contains(&t) { 10.0 } else { t as f64 }))
            .collect();
        let heard = vec![
            heard(&commands[1], 2, 300_000),
            // Tick 2's Twist was not heard; tick 3's came.
            heard(&commands[3], 4, 500_000),
            // A Twist whose value is not its sequence number's command's: not a sample.
            heard(&commands[0], 5, 100_000),
            // A sequence number past the commands held: after the bench left, not counted.
            heard(&commands[5], 40, 100_000),
        ];
        let association = associate(&commands, &heard, (0, 4), |ns| Some((ns - 5) as u64));
        // Ticks 1 to 4 are the window's.
        assert_eq!(association.sent, 4);
        assert_eq!(association.heard, 2);
        assert_eq!(association.unmatched, 1);
        assert_eq!(association.latency_ns, [300_000, 500_000]);
        assert_eq!(association.write_ns, [150_000, 250_000]);
    }

    #[test]
    fn the_commands_held_must_be_every_frame_from_the_run_s_first() {
        let mut commands: Vec<SeenCommand> = (0..5).map(|t| command(t, 1.0)).collect();
        check_every_frame(&commands).unwrap();
        // Tick 3 composed after skipping a period: tick 2 was never composed.
        commands.remove(2);
        commands[2].skipped = 1;
        check_every_frame(&commands).unwrap();
        // A frame missed: tick 3 without a skip to account for tick 2.
        commands[2].skipped = 0;
        assert!(check_every_frame(&commands).is_err());
        // Joined late: the first frame held is tick 1, which skipped nothing.
        let late: Vec<SeenCommand> = (1..5).map(|t| command(t, 1.0)).collect();
        assert!(check_every_frame(&late).is_err());
    }

    #[test]
    fn the_domain_is_one_of_ros_2_s_but_0() {
        for pid in [1, 231, 232, 233, 4_000_000] {
            let domain = domain_of_pid(pid);
            assert!((1..=ros2_dds::MAX_DOMAIN_ID).contains(&domain), "{pid}");
        }
    }

    #[test]
    fn settings_sum_their_runs_and_an_unknown_count_stays_unknown() {
        let mut setting = Ros2Setting::default();
        let run = |misses| RunFigures {
            ticks: 100,
            cpu_ns: BTreeMap::from([("composer".to_owned(), 1_000)]),
            composer_misses: misses,
            association: Association {
                sent: 100,
                heard: 99,
                latency_ns: vec![1; 99],
                ..Association::default()
            },
            steal_ms: Some(1.0),
            ..RunFigures::default()
        };
        setting.add(run(Some(2)));
        setting.add(run(Some(1)));
        assert_eq!(setting.runs, 2);
        assert_eq!(setting.ticks, 200);
        assert_eq!(setting.cpu_ns["composer"], 2_000);
        assert_eq!(setting.composer_misses, Some(3));
        assert_eq!((setting.sent, setting.heard), (200, 198));
        assert_eq!(setting.cmd_vel_latency_ns.len(), 198);
        assert_eq!(setting.steal_ms, Some(2.0));
        setting.add(run(None));
        assert_eq!(setting.composer_misses, None);
    }
}
