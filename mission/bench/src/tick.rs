//! The composer tick under load: a 50 ms absolute-time loop ([`ipc::PeriodicTimer`]) at
//! SCHED_FIFO with memory locked, pinned to CPU 0, while a CPU hog loads both cores and the gap
//! probe watches both. Each tick reads the latest frame of the three module topics (written by a
//! peer process every 50 ms, half a tick before the composer's grid point), composes them with
//! [`composer::TickComposer`] and publishes the `MotorCommand`: the work of the real composer's
//! tick ([`TickWork::tick`]).
//!
//! Deadline misses: a tick misses when its command is published more than [`DEADLINE_BUDGET_NS`]
//! after its grid point (late wake-up or overrun), and every grid point the timer skipped is a
//! miss too. A miss is the machine's when a stall of the composer's CPU seen by the gap probe
//! overlaps it and, without the stalled time, the tick would have met the budget (within the
//! probe's 2 ms blind spot); otherwise it is ours. [`classify_misses`] is that rule, pure.

use super::gap::{STALL_THRESHOLD_NS, Stall};
use composer::{ComposerConfig, DEFAULT_POLICIES, TickComposer};
use frames::{
    ActiveSetFrame, DirectionGrid, MAX_MODULES, ModuleId, ModuleMask, MotorCommand, PotentialFrame,
    Tick, TickPeriod,
};
use ipc::{IpcNode, OpenError, PublishError, Publisher, Subscriber, topics};

/// A command later than this after its grid point is a deadline miss, in ns. 5 ms is a tenth of
/// the period: the driver has 45 ms left to act on the command before the next one.
pub const DEADLINE_BUDGET_NS: u64 = 5_000_000;
/// SCHED_FIFO priority of the measured composer loop (below the gap probe's).
pub const COMPOSER_PRIORITY: i32 = 80;
/// The CPU the composer loop is pinned to: the gap probe of this CPU judges its misses.
pub const COMPOSER_CPU: usize = 0;
/// The module feed publishes this long after each composer grid point (half a tick), so that
/// the composer reads frames one tick old, as with real modules answering the driver's tick.
pub const FEED_OFFSET_NS: u64 = TickPeriod::DEFAULT.ns() / 2;
/// The three module topics read each tick.
pub const MODULES: [ModuleId; 3] = ModuleId::BUILT_IN;

/// The frame `module` publishes for `tick`: a smooth wish that turns with the tick, so that
/// successive compositions differ (a constant input would let caches flatter the figures).
/// Avoid restrains the directions behind and caps speed everywhere with a plausible TF.
pub fn feed_frame(
    module: ModuleId,
    grid: DirectionGrid,
    tick: Tick,
    stamp_ns: u64,
) -> PotentialFrame {
    let mut frame = PotentialFrame::empty(module, grid);
    frame.header.tick = tick;
    frame.header.sequence = tick;
    frame.header.stamp_ns = stamp_ns;
    let wanted = (tick % 64) as f64 * std::f64::consts::TAU / 64.0 + module.0 as f64;
    for i in 0..grid.len() {
        let angle = grid.angle(i);
        let wish = 0.5 + 0.5 * (angle - wanted).cos();
        frame.pf_mut()[i] = if module == ModuleId::AVOID && angle.abs() > 2.5 {
            -0.8
        } else {
            wish
        };
        frame.tf_mut()[i] = 40.0 + 30.0 * (angle * 2.0 + tick as f64 * 0.1).sin().abs();
    }
    frame
}

/// The active set of the benchmark: the three built-in modules, gain 1, from tick 0.
pub fn bench_active_set() -> ActiveSetFrame {
    ActiveSetFrame {
        modules: ModuleMask::of(&MODULES),
        gains: [1.0; MAX_MODULES],
        epoch: 1,
        effective_tick: 0,
        ..ActiveSetFrame::default()
    }
}

/// The composer's tick as the composer process does it: latest frames in, command out.
#[derive(Debug)]
pub struct TickWork {
    subscribers: [Subscriber<PotentialFrame>; 3],
    publisher: Publisher<MotorCommand>,
    composer: TickComposer,
    scratch: PotentialFrame,
    fresh_frames: u64,
}

impl TickWork {
    /// Opens the three module subscribers and the command publisher on `node`, and a
    /// [`TickComposer`] for the paper's grid with [`bench_active_set`] in force.
    pub fn open(node: &IpcNode) -> Result<Self, OpenError> {
        let subscriber = |module| node.subscriber::<PotentialFrame>(topics::potential(module));
        let grid = DirectionGrid::paper();
        let mut composer = TickComposer::new(ComposerConfig::DEFAULT, grid, DEFAULT_POLICIES);
        composer.offer_active_set(&bench_active_set());
        Ok(Self {
            subscribers: [
                subscriber(MODULES[0])?,
                subscriber(MODULES[1])?,
                subscriber(MODULES[2])?,
            ],
            publisher: node.publisher(topics::COMMAND)?,
            composer,
            scratch: PotentialFrame::empty(ModuleId::AVOID, grid),
            fresh_frames: 0,
        })
    }

    /// One tick: take the newest frame of each module topic, compose `tick` at clock `now_ns`,
    /// publish the command. Allocates nothing (see `mission/bench/tests/bench_alloc.rs`).
    pub fn tick(&mut self, tick: Tick, now_ns: u64) -> Result<MotorCommand, PublishError> {
        for subscriber in &self.subscribers {
            if subscriber.latest_into(&mut self.scratch) {
                self.fresh_frames += 1;
                self.composer.offer(&self.scratch);
            }
        }
        let mut command = self.composer.compose(tick, Some(now_ns));
        command.header.stamp_ns = now_ns;
        self.publisher.publish(&command)?;
        Ok(command)
    }

    /// [`TickWork::tick`] with the clock read between its phases, for the breakdown of the
    /// tick's work: the same reads, composition and publish (`ipc::Publisher::publish_stamped`:
    /// the same loan, send and notify), plus five clock reads (a vDSO call each).
    pub fn tick_phases(
        &mut self,
        tick: Tick,
        now_ns: u64,
    ) -> Result<(MotorCommand, TickPhases), PublishError> {
        let started_ns = ipc::monotonic_ns();
        for subscriber in &self.subscribers {
            if subscriber.latest_into(&mut self.scratch) {
                self.fresh_frames += 1;
                self.composer.offer(&self.scratch);
            }
        }
        let received_ns = ipc::monotonic_ns();
        let mut command = self.composer.compose(tick, Some(now_ns));
        command.header.stamp_ns = now_ns;
        let composed_ns = ipc::monotonic_ns();
        let stamps = self.publisher.publish_stamped(&command)?;
        let phases = TickPhases {
            receive_ns: received_ns.saturating_sub(started_ns),
            compose_ns: composed_ns.saturating_sub(received_ns),
            loan_ns: stamps.loaned_ns.saturating_sub(composed_ns),
            send_ns: stamps.sent_ns.saturating_sub(stamps.loaned_ns),
            notify_ns: stamps.notified_ns.saturating_sub(stamps.sent_ns),
        };
        Ok((command, phases))
    }

    /// Ticks composed with a stale active module so far.
    pub fn stale_ticks(&self) -> u64 {
        self.composer.counters().stale_ticks
    }

    /// Fresh module frames taken so far.
    pub fn fresh_frames(&self) -> u64 {
        self.fresh_frames
    }
}

/// The peer's module feed: publishes [`feed_frame`] on the three module topics of run `run` at
/// `grid_start_ns + FEED_OFFSET_NS + k · 50 ms` with tick k, until SIGTERM or `keep_going`
/// turns false. Returns the ticks published.
pub fn module_feed(
    run: &ipc::RunId,
    grid_start_ns: u64,
    keep_going: impl Fn() -> bool,
) -> anyhow::Result<u64> {
    let node = IpcNode::create(run, "bench-module-feed")?;
    let publishers = MODULES
        .iter()
        .map(|module| node.publisher::<PotentialFrame>(topics::potential(*module)))
        .collect::<Result<Vec<_>, _>>()?;
    let grid = DirectionGrid::paper();
    let mut timer =
        ipc::PeriodicTimer::starting_at(grid_start_ns + FEED_OFFSET_NS, TickPeriod::DEFAULT.ns());
    let mut published = 0;
    while keep_going() && !node.termination_requested() {
        let wake = timer.wait();
        for (module, publisher) in MODULES.iter().zip(&publishers) {
            publisher.publish(&feed_frame(*module, grid, wake.index, wake.woke_ns))?;
        }
        published += 1;
    }
    Ok(published)
}

/// How long each phase of one tick's work took, ns ([`TickWork::tick_phases`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickPhases {
    /// Reading the newest frame of the three module topics and offering them to the composer.
    pub receive_ns: u64,
    /// `TickComposer::compose`.
    pub compose_ns: u64,
    /// Loaning the command's sample and writing the command into it.
    pub loan_ns: u64,
    /// Sending it (delivery to every subscriber's queue).
    pub send_ns: u64,
    /// Notifying the topic's listeners.
    pub notify_ns: u64,
}

impl TickPhases {
    /// The phases' names, in order, as the reports print them.
    pub const NAMES: [&'static str; 5] = ["receive", "compose", "loan", "send", "notify"];

    /// The phases' durations in the order of [`TickPhases::NAMES`].
    pub fn durations_ns(&self) -> [u64; 5] {
        [
            self.receive_ns,
            self.compose_ns,
            self.loan_ns,
            self.send_ns,
            self.notify_ns,
        ]
    }
}

/// One served grid point of the measured loop, CLOCK_MONOTONIC ns.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TickRecord {
    /// The grid index served (the tick composed).
    pub index: u64,
    /// Grid points skipped just before this one (the loop was too late for them).
    pub skipped: u64,
    /// The grid point the timer slept until.
    pub scheduled_ns: u64,
    /// When the loop woke.
    pub woke_ns: u64,
    /// When the command was published.
    pub done_ns: u64,
}

impl TickRecord {
    /// Wake-up lateness against the grid point slept for, in ns.
    pub fn lateness_ns(&self) -> u64 {
        self.woke_ns.saturating_sub(self.scheduled_ns)
    }

    /// The tick's work (read, compose, publish), in ns.
    pub fn work_ns(&self) -> u64 {
        self.done_ns.saturating_sub(self.woke_ns)
    }

    /// Grid point to command published, in ns.
    pub fn response_ns(&self) -> u64 {
        self.done_ns.saturating_sub(self.scheduled_ns)
    }
}

/// Whose a missed deadline is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MissCause {
    /// A stall of the machine explains it.
    Machine,
    /// Nothing the probe saw explains it: the composer, the kernel or the load.
    Own,
}

/// One missed record and its verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Miss {
    /// The record's position in the records given.
    pub record: usize,
    /// Grid points missed with it (1 + skipped).
    pub ticks: u64,
    /// Whose it is.
    pub cause: MissCause,
    /// Stalled time inside the record's window, in ns.
    pub stalled_ns: u64,
}

/// Deadline misses over a run, in grid points.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct DeadlineMisses {
    /// Grid points the run spanned (served and skipped).
    pub ticks: u64,
    /// Grid points missed.
    pub total: u64,
    /// Of those, explained by a stall of the machine.
    pub machine: u64,
    /// Of those, not explained by one.
    pub own: u64,
}

/// Finds the deadline misses of `records` against `budget_ns` and judges each against `stalls`
/// (those of the composer's CPU): see the module doc for the rule.
pub fn classify_misses(
    records: &[TickRecord],
    stalls: &[Stall],
    budget_ns: u64,
) -> (DeadlineMisses, Vec<Miss>) {
    let mut misses = DeadlineMisses::default();
    let mut verdicts = Vec::new();
    for (position, record) in records.iter().enumerate() {
        let ticks = 1 + record.skipped;
        misses.ticks += ticks;
        if record.response_ns() <= budget_ns && record.skipped == 0 {
            continue;
        }
        let (from, to) = (record.scheduled_ns, record.done_ns);
        let stalled_ns: u64 = stalls
            .iter()
            .filter(|stall| stall.overlaps(from, to))
            .map(|stall| stall.to_ns.min(to).saturating_sub(stall.from_ns.max(from)))
            .sum();
        let explained = stalled_ns > 0
            && record.response_ns().saturating_sub(stalled_ns) <= budget_ns + STALL_THRESHOLD_NS;
        let cause = if explained {
            misses.machine += ticks;
            MissCause::Machine
        } else {
            misses.own += ticks;
            MissCause::Own
        };
        misses.total += ticks;
        verdicts.push(Miss {
            record: position,
            ticks,
            cause,
            stalled_ns,
        });
    }
    (misses, verdicts)
}

/// How the measured loop ran.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopRun {
    /// Every served grid point.
    pub records: Vec<TickRecord>,
    /// Whether SCHED_FIFO was granted.
    pub fifo: bool,
    /// Whether the loop was pinned to [`COMPOSER_CPU`].
    pub pinned: bool,
    /// Ticks composed with a stale module (frames of the feed missing or late).
    pub stale_ticks: u64,
    /// Fresh module frames read.
    pub fresh_frames: u64,
    /// Publish failures (counted, not raised, inside the loop).
    pub publish_errors: u64,
    /// The phases of each served tick whose publish succeeded, in the order of `records`.
    pub phases: Vec<TickPhases>,
}

/// Runs the measured loop over grid points `0..ticks` of a grid starting at `grid_start_ns`, in
/// the calling thread (which it pins and makes SCHED_FIFO; call it from a thread of its own).
/// Warnings (FIFO refused) go to stderr.
pub fn run_loop(work: &mut TickWork, grid_start_ns: u64, ticks: u64) -> LoopRun {
    let pinned = ipc::set_affinity(&[COMPOSER_CPU]).is_ok();
    let fifo = match ipc::set_fifo_priority(COMPOSER_PRIORITY) {
        Ok(()) => true,
        Err(error) => {
            eprintln!("bench: warning: {error}; the composer loop runs without real-time priority");
            false
        }
    };
    let mut records = Vec::with_capacity(ticks as usize);
    let mut phases = Vec::with_capacity(ticks as usize);
    let mut publish_errors = 0;
    let mut timer = ipc::PeriodicTimer::starting_at(grid_start_ns, TickPeriod::DEFAULT.ns());
    loop {
        let wake = timer.wait();
        if wake.index >= ticks {
            break;
        }
        match work.tick_phases(wake.index, wake.woke_ns) {
            Ok((_, tick_phases)) => phases.push(tick_phases),
            Err(_) => publish_errors += 1,
        }
        records.push(TickRecord {
            index: wake.index,
            skipped: wake.skipped,
            scheduled_ns: wake.scheduled_ns,
            woke_ns: wake.woke_ns,
            done_ns: ipc::monotonic_ns(),
        });
    }
    LoopRun {
        records,
        fifo,
        pinned,
        stale_ticks: work.stale_ticks(),
        fresh_frames: work.fresh_frames(),
        publish_errors,
        phases,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    /// A record of grid point `index` on a 50 ms grid from 0, woken `late_ms` late, working
    /// `work_ms`.
    fn record(index: u64, skipped: u64, late_ms: u64, work_ms: u64) -> TickRecord {
        let scheduled_ns = (index - skipped) * 50 * MS;
        TickRecord {
            index,
            skipped,
            scheduled_ns,
            woke_ns: scheduled_ns + late_ms * MS,
            done_ns: scheduled_ns + (late_ms + work_ms) * MS,
        }
    }

    fn stall(from_ms: u64, to_ms: u64) -> Stall {
        Stall {
            cpu: 0,
            from_ns: from_ms * MS,
            to_ns: to_ms * MS,
        }
    }

    #[test]
    fn misses_are_classified_by_the_stalls_that_explain_them() {
        // (record, stalls, expected cause or None for on time)
        let cases = [
            (record(1, 0, 0, 0), vec![], None),
            (record(1, 0, 4, 0), vec![stall(50, 54)], None),
            (record(1, 0, 20, 0), vec![], Some(MissCause::Own)),
            (
                record(1, 0, 20, 0),
                vec![stall(48, 70)],
                Some(MissCause::Machine),
            ),
            // A 3 ms stall does not explain a 30 ms lateness.
            (
                record(1, 0, 30, 0),
                vec![stall(60, 63)],
                Some(MissCause::Own),
            ),
            // A stall elsewhere in time explains nothing.
            (
                record(1, 0, 20, 0),
                vec![stall(10, 40)],
                Some(MissCause::Own),
            ),
            // An overrun of our own work.
            (record(1, 0, 0, 8), vec![], Some(MissCause::Own)),
        ];
        for (i, (record, stalls, expected)) in cases.into_iter().enumerate() {
            let (misses, verdicts) = classify_misses(&[record], &stalls, DEADLINE_BUDGET_NS);
            assert_eq!(verdicts.first().map(|m| m.cause), expected, "case {i}");
            assert_eq!(misses.total, misses.machine + misses.own, "case {i}");
            assert_eq!(misses.ticks, 1, "case {i}");
        }
    }

    #[test]
    fn skipped_grid_points_count_as_missed_ticks() {
        // Grid point 2 was slept for, woken 120 ms late: points 2, 3 and 4 (served) are missed.
        let records = [record(1, 0, 0, 0), record(4, 2, 120, 0), record(5, 0, 0, 0)];
        let (misses, verdicts) = classify_misses(&records, &[stall(99, 219)], DEADLINE_BUDGET_NS);
        assert_eq!(
            misses,
            DeadlineMisses {
                ticks: 5,
                total: 3,
                machine: 3,
                own: 0
            }
        );
        assert_eq!(verdicts.len(), 1);
        assert_eq!(verdicts[0].record, 1);
        assert_eq!(verdicts[0].stalled_ns, 119 * MS);
    }

    #[test]
    fn feed_frames_answer_their_tick_and_stay_in_range() {
        let grid = DirectionGrid::paper();
        for module in MODULES {
            let frame = feed_frame(module, grid, 17, 123);
            assert_eq!((frame.header.tick, frame.header.stamp_ns), (17, 123));
            assert_eq!(frame.module, module);
            assert!(frame.pf().iter().all(|f| (-1.0..=1.0).contains(f)));
            assert!(frame.tf().iter().all(|g| *g >= 0.0));
        }
        assert_ne!(
            feed_frame(ModuleId::COMPASS, grid, 1, 0).pf(),
            feed_frame(ModuleId::COMPASS, grid, 9, 0).pf()
        );
    }

    #[test]
    fn tick_work_composes_the_latest_module_frames_and_publishes_the_command() {
        let run = ipc::RunId::fresh();
        {
            let node = IpcNode::create(&run, "tick-work-test").unwrap();
            let mut work = TickWork::open(&node).unwrap();
            let commands = node.subscriber::<MotorCommand>(topics::COMMAND).unwrap();
            let feeds: Vec<_> = MODULES
                .iter()
                .map(|m| {
                    node.publisher::<PotentialFrame>(topics::potential(*m))
                        .unwrap()
                })
                .collect();
            let now = ipc::monotonic_ns();
            for (module, feed) in MODULES.iter().zip(&feeds) {
                feed.publish(&feed_frame(*module, DirectionGrid::paper(), 3, now))
                    .unwrap();
            }
            let command = work.tick(4, now).unwrap();
            for (module, feed) in MODULES.iter().zip(&feeds) {
                feed.publish(&feed_frame(*module, DirectionGrid::paper(), 4, now))
                    .unwrap();
            }
            let asked = ipc::monotonic_ns();
            let (phased, phases) = work.tick_phases(5, now).unwrap();
            let took = ipc::monotonic_ns() - asked;
            assert_eq!(phased.composed, ModuleMask::of(&MODULES));
            assert_eq!(commands.latest().map(|c| c.header.tick), Some(5));
            // The phases follow one another: together they fit in the call.
            assert!(
                phases.durations_ns().iter().sum::<u64>() <= took,
                "{phases:?}"
            );
            assert_eq!(command.composed, ModuleMask::of(&MODULES));
            assert!(command.stale.is_empty());
            assert_eq!(work.fresh_frames(), 6);
        }
        ipc::remove_run_resources(&run).unwrap();
    }
}

/// Everything the composer-tick section measured.
#[derive(Clone, Debug, PartialEq)]
pub struct ComposerTickRun {
    /// The measured loop.
    pub loop_run: LoopRun,
    /// What the gap probe saw on each CPU over the section.
    pub probes: Vec<super::gap::CpuProbe>,
    /// The hog threads.
    pub hog: Vec<super::hog::HogThread>,
    /// Whether `mlockall` was granted.
    pub memory_locked: bool,
    /// Steal the VM reported over the section, in ms over all CPUs.
    pub steal_ms: Option<f64>,
    /// Whether the module feed ran to the end and exited cleanly on SIGTERM.
    pub feed_ok: bool,
}

impl ComposerTickRun {
    /// The stalls of the composer's CPU.
    pub fn composer_cpu_stalls(&self) -> &[Stall] {
        self.probes
            .iter()
            .find(|probe| probe.cpu == COMPOSER_CPU)
            .map_or(&[], |probe| &probe.stalls)
    }

    /// Deadline misses against [`DEADLINE_BUDGET_NS`], judged by the composer CPU's stalls.
    pub fn misses(&self) -> (DeadlineMisses, Vec<Miss>) {
        classify_misses(
            &self.loop_run.records,
            self.composer_cpu_stalls(),
            DEADLINE_BUDGET_NS,
        )
    }
}

/// How long before the first grid point everything is started, in ns: the feed process must be
/// up and have published once.
const LEAD_IN_NS: u64 = 500_000_000;

/// Runs the composer-tick section: locks memory, starts the module feed (`program bench-peer`),
/// the hog and the gap probe on every CPU, runs [`run_loop`] over `ticks` grid points in a thread
/// of its own, then stops everything and removes the run's resources.
pub fn measure(program: &std::path::Path, ticks: u64) -> anyhow::Result<ComposerTickRun> {
    use super::peer::{PeerProcess, PeerRole, PeerSpec};
    use anyhow::Context as _;
    let run = ipc::RunId::fresh();
    let cpu_count = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpus: Vec<usize> = (0..cpu_count).collect();
    let memory_locked = match ipc::lock_memory() {
        Ok(()) => true,
        Err(error) => {
            eprintln!("bench: warning: {error}; the composer loop runs with unlocked memory");
            false
        }
    };
    let (ready_tx, ready_rx) = std::sync::mpsc::channel::<()>();
    let (start_tx, start_rx) = std::sync::mpsc::channel::<u64>();
    let measured = std::thread::scope(|scope| -> anyhow::Result<ComposerTickRun> {
        let run_ref = &run;
        let composer = scope.spawn(move || -> anyhow::Result<LoopRun> {
            let node = IpcNode::create(run_ref, "bench-composer")?;
            let mut work = TickWork::open(&node)?;
            let _ = ready_tx.send(());
            let grid_start_ns = start_rx.recv().context("the section was abandoned")?;
            Ok(run_loop(&mut work, grid_start_ns, ticks))
        });
        // Owned here: an early return drops it, which ends the composer thread's wait.
        let start_tx = start_tx;
        if ready_rx.recv().is_err() {
            return Err(composer
                .join()
                .map_err(|_| anyhow::anyhow!("the composer thread panicked"))?
                .err()
                .unwrap_or_else(|| anyhow::anyhow!("the composer thread ended early")));
        }
        let grid_start_ns = ipc::monotonic_ns() + LEAD_IN_NS;
        let spec = PeerSpec {
            role: PeerRole::ModuleFeed,
            run: Some(run.to_string()),
            socket: None,
            cpu: None,
            grid_start_ns: Some(grid_start_ns),
            bytes: None,
            parent_pid: std::process::id(),
        };
        let feed = PeerProcess::spawn(program, &spec).context("starting the module feed")?;
        let hog = super::hog::CpuHog::start(&cpus).context("starting the CPU hog")?;
        let probe = super::gap::GapProbe::start(&cpus).context("starting the gap probe")?;
        let window = super::steal::StealWindow::open();
        start_tx
            .send(grid_start_ns)
            .context("the composer thread ended early")?;
        let loop_run = composer
            .join()
            .map_err(|_| anyhow::anyhow!("the composer thread panicked"))?;
        let steal_ms = window.steal_ms();
        let probes = probe.stop();
        let hog = hog.stop();
        let feed_ok = feed.terminate(super::transport::PATIENCE);
        Ok(ComposerTickRun {
            loop_run: loop_run?,
            probes,
            hog,
            memory_locked,
            steal_ms,
            feed_ok,
        })
    });
    if memory_locked {
        // SAFETY: munlockall takes no arguments.
        unsafe { libc::munlockall() };
    }
    ipc::remove_run_resources(&run)
        .with_context(|| format!("removing the resources of run {run}"))?;
    measured
}
