//! Scaling: the runtime's cost against the number of behaviour modules. For each count of
//! [`MODULE_COUNTS`], in the same run, one after the other, with the hog on every CPU as in
//! `end_to_end`: the real module processes of slots `0..n` (1: Avoid alone; 3: the built-ins;
//! more: the built-ins and copies of Compass in slots 3.., each a module process of its own),
//! every one active, and a real composer process composing on their answers as the built-in
//! launch runs it (10 ms deadline, the modules at the launch's SCHED_FIFO priority where
//! allowed). The harness plays the driver every 50 ms as in `end_to_end`; per count: sensor
//! publish → command in hand, each process's CPU per tick, the composer's own deadline misses
//! and the commands that did not come.
//!
//! Then, with the three built-ins, the same against the tick rate ([`RATES_HZ`]): the scenario
//! with `[timing] tick_ms` set, so that every process (and the harness's driver) runs at it, for
//! as long as the module counts' run (the same robot time, more ticks); a command later than the
//! next tick is late, and a late tick during a stall the gap probe saw is the machine's.
//!
//! A copy of Compass ([`CompassCopy`]) is Compass stepped on the same inputs, answering in its
//! own slot without events: the work of a real module, not a no-op, and the node protocol of a
//! module program of one's own (`launch::node::run_module`), as `pfnav bench-peer --role
//! compass-copy` runs it.

use super::end_to_end::{COMMAND_PATIENCE_NS, WARMUP_FRAMES};
use super::harness::{ModuleHarness, SensorScript, process_kind};
use super::hog::CpuHog;
use anyhow::Context as _;
use frames::{
    ActiveSetFrame, ModuleControlFrame, ModuleId, ModuleMask, PotentialFrame, TickPeriod,
};
use launch::node::{DEFAULT_COMPOSE_DEADLINE_MS, NodeArgs};
use map::scenario::Scenario;
use modules::{Behaviour, Compass, ModuleInput};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The module counts measured, in order.
pub const MODULE_COUNTS: [usize; 5] = [1, 3, 8, 16, 32];

/// The target: with every slot taken, e2e p99 under this at the 50 ms tick, µs.
pub const TARGET_P99_US: f64 = 2_000.0;

/// The tick rates measured with the three built-in modules, Hz, in order.
pub const RATES_HZ: [u64; 4] = [20, 100, 500, 1000];

/// The target at the fastest rate: e2e p99 under this, µs.
pub const TARGET_RATE_P99_US: f64 = 300.0;

/// The target at the fastest rate: the composer's misses (beyond the ticks the machine's own
/// stalls took) at most this share of the ticks.
pub const TARGET_MISS_SHARE: f64 = 0.001;

/// How the composer under test composes (`--compose`), as the built-in launch does.
pub const COMPOSE: &str = "on-answers";

/// How long after the last tick the harness waits for the composer's status to cover it.
const STATUS_PATIENCE: Duration = Duration::from_millis(500);

/// The module slots of a run of `count` modules and the kind of process each is, in slot
/// order: the built-ins first, then copies of Compass.
pub fn slots(count: usize) -> Vec<(ModuleId, &'static str)> {
    (0..count.min(frames::MAX_MODULES))
        .map(|slot| (ModuleId(slot as u8), process_kind(slot)))
        .collect()
}

/// The go of a run of `count` modules: `set` (the mission's first, as a supervisor sends it)
/// with every one of slots `0..count` active, a copy at Compass's gain.
pub fn go_with_all(set: &ActiveSetFrame, count: usize) -> ActiveSetFrame {
    let mut go = *set;
    let slots: Vec<ModuleId> = slots(count).into_iter().map(|(slot, _)| slot).collect();
    go.modules = ModuleMask::of(&slots);
    for slot in slots.iter().skip(ModuleId::BUILT_IN.len()) {
        go.gains[slot.index()] = set.gains[ModuleId::COMPASS.index()];
    }
    go
}

/// One module count's samples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScalingPoint {
    /// Module processes (slots `0..modules`), all active.
    pub modules: usize,
    /// Sensor publish → command in hand, ns.
    pub latency_ns: Vec<u64>,
    /// CPU time (user + system) over the measured frames, ns, summed by process kind
    /// (`composer`, `avoid`, `compass`, `mapnavi`, `compass_copy`); a process that ended
    /// meanwhile is left out.
    pub cpu_ns: BTreeMap<String, u64>,
    /// Measured frames whose command did not come within [`COMMAND_PATIENCE_NS`].
    pub missing: u64,
    /// Per slot, measured frames the harness saw the module's answer to (it reads the latest
    /// frame of each after each command: a lower bound).
    pub answered: Vec<u64>,
    /// The composer's deadline misses over the measured frames (its status: woke more than 5 ms
    /// past its deadline); `None` if its status did not cover the window.
    pub composer_misses: Option<u64>,
    /// Ticks on which the composer forbade forward motion for a stale Avoid, meanwhile.
    pub fail_safe_ticks: Option<u64>,
    /// Steal the VM reported meanwhile, ms.
    pub steal_ms: Option<f64>,
}

/// One tick rate's samples, with the three built-in modules.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RatePoint {
    /// Ticks per second.
    pub tick_hz: u64,
    /// The samples, as a module count's ([`ScalingPoint::modules`] is 3); `missing` counts the
    /// commands that did not come within the tick.
    pub point: ScalingPoint,
    /// Measured ticks.
    pub ticks: u64,
    /// Ticks the harness skipped, held up past half a tick before it could publish them (not
    /// measured).
    pub skipped: u64,
    /// Measured ticks whose command came later than the tick or not at all.
    pub late: u64,
    /// Of those, the ticks during a stall of the machine the gap probe saw (its vCPU gone for
    /// more than 2 ms).
    pub late_in_stalls: u64,
    /// Measured ticks during such a stall, late or not; `None` without a gap probe.
    pub stalled_ticks: Option<u64>,
}

/// The section's raw figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScalingRun {
    /// Measured frames per module count.
    pub frames: usize,
    /// Whether the CPU hog ran on every CPU meanwhile.
    pub loaded: bool,
    /// Per module count, in [`MODULE_COUNTS`] order (a count that failed is left out).
    pub points: Vec<ScalingPoint>,
    /// Per tick rate, in [`RATES_HZ`] order (a rate that failed is left out).
    pub rates: Vec<RatePoint>,
}

/// Measures `frames` sensor frames of `scenario` per count of [`MODULE_COUNTS`], every CPU
/// loaded by the hog. A count that fails is reported on stderr and left out; the others go on.
pub fn measure(
    program: &Path,
    scenario_spec: &str,
    scenario: &Scenario,
    frames: usize,
) -> anyhow::Result<ScalingRun> {
    let script = SensorScript::record(scenario, WARMUP_FRAMES + frames)?;
    let cpus: Vec<usize> =
        (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect();
    let hog = CpuHog::start(&cpus).context("starting the CPU hog")?;
    let mut points = Vec::new();
    for count in MODULE_COUNTS {
        eprintln!("bench: scaling: {count} modules ...");
        match measure_point(program, scenario_spec, &script, frames, count, None) {
            Ok((point, _)) => points.push(point),
            Err(error) => eprintln!("bench: scaling with {count} modules failed: {error:#}"),
        }
    }
    let mut rates = Vec::new();
    let dir = tempfile::tempdir().context("a directory for the rates' scenarios")?;
    for tick_hz in RATES_HZ {
        eprintln!("bench: scaling: {tick_hz} Hz with the three built-in modules ...");
        match measure_rate(program, scenario_spec, dir.path(), frames, tick_hz) {
            Ok(rate) => rates.push(rate),
            Err(error) => eprintln!("bench: scaling at {tick_hz} Hz failed: {error:#}"),
        }
    }
    let loaded = hog.stop().iter().all(|thread| thread.rounds > 0);
    if points.is_empty() && rates.is_empty() {
        anyhow::bail!("no module count and no rate could be measured");
    }
    Ok(ScalingRun {
        frames,
        loaded,
        points,
        rates,
    })
}

/// `scenario_spec` (a built-in's name or a file) with `[timing] tick_ms = tick_ms`, written
/// into `dir`; returns the file's path.
pub fn scenario_at_tick(scenario_spec: &str, dir: &Path, tick_ms: u64) -> anyhow::Result<String> {
    let text = match map::scenario::find_builtin(scenario_spec) {
        Some(builtin) => builtin.source.to_owned(),
        None => std::fs::read_to_string(scenario_spec)
            .with_context(|| format!("reading scenario {scenario_spec}"))?,
    };
    if text
        .lines()
        .any(|line| line.trim_start().starts_with("[timing]"))
    {
        anyhow::bail!("scenario {scenario_spec} sets its own [timing]");
    }
    let path = dir.join(format!("at-{tick_ms}ms.toml"));
    std::fs::write(&path, format!("{text}\n[timing]\ntick_ms = {tick_ms}\n"))
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(path.display().to_string())
}

/// One tick rate with the three built-in modules: the scenario at `1000 / tick_hz` ms (written
/// into `dir`), for the robot time of `frames` ticks of 50 ms, with a gap probe on every CPU.
pub fn measure_rate(
    program: &Path,
    scenario_spec: &str,
    dir: &Path,
    frames: usize,
    tick_hz: u64,
) -> anyhow::Result<RatePoint> {
    let tick_ms = 1_000 / tick_hz;
    let spec = scenario_at_tick(scenario_spec, dir, tick_ms)?;
    let scenario = map::scenario::load(&spec)?;
    let ticks = frames * (TickPeriod::DEFAULT.ns() / scenario.tick_period.ns()) as usize;
    let script = SensorScript::record(&scenario, WARMUP_FRAMES + ticks)?;
    let cpus: Vec<usize> =
        (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect();
    let probe = super::gap::GapProbe::start(&cpus).ok();
    let (point, sent) = measure_point(program, &spec, &script, ticks, 3, Some(&scenario))?;
    let stalls: Option<Vec<super::gap::Stall>> = probe.map(|probe| {
        let cpus = probe.stop();
        let fifo = cpus.iter().all(|cpu| cpu.fifo);
        (cpus.into_iter())
            .filter(|_| fifo)
            .flat_map(|cpu| cpu.stalls)
            .collect()
    });
    let period_ns = scenario.tick_period.ns();
    let in_stall = |(sent_ns, _): &SentTick| {
        stalls.as_ref().is_some_and(|stalls| {
            (stalls.iter()).any(|stall| stall.overlaps(*sent_ns, sent_ns + period_ns))
        })
    };
    let is_late = |(_, latency): &SentTick| latency.is_none_or(|ns| ns > period_ns);
    Ok(RatePoint {
        tick_hz,
        ticks: sent.len() as u64,
        skipped: (ticks - sent.len()) as u64,
        late: sent.iter().filter(|s| is_late(s)).count() as u64,
        late_in_stalls: sent.iter().filter(|s| is_late(s) && in_stall(s)).count() as u64,
        stalled_ticks: stalls
            .as_ref()
            .map(|_| sent.iter().filter(|s| in_stall(s)).count() as u64),
        point,
    })
}

/// One module count alone, without the hog: [`measure`]'s measurement of `count` modules on
/// `scenario`.
pub fn measure_count(
    program: &Path,
    scenario_spec: &str,
    scenario: &Scenario,
    frames: usize,
    count: usize,
) -> anyhow::Result<ScalingPoint> {
    let script = SensorScript::record(scenario, WARMUP_FRAMES + frames)?;
    measure_point(program, scenario_spec, &script, frames, count, None).map(|(point, _)| point)
}

/// A measured tick as the harness sent it: its sensors' publish time (CLOCK_MONOTONIC ns) and
/// the latency of its command, if it came within the patience.
type SentTick = (u64, Option<u64>);

/// One module count: starts the `count` module processes and a composer process under a run
/// of their own, plays the driver for [`WARMUP_FRAMES`] + `frames` sensor frames of `script`
/// every tick (50 ms, or `at_tick`'s period: then a command later than a tick is missing), and
/// ends them all (the harness removes the run's files). Returns the samples and each measured
/// tick's (publish time, latency if its command came).
fn measure_point(
    program: &Path,
    scenario_spec: &str,
    script: &SensorScript,
    frames: usize,
    count: usize,
    at_tick: Option<&Scenario>,
) -> anyhow::Result<(ScalingPoint, Vec<SentTick>)> {
    let period = at_tick.map_or(TickPeriod::DEFAULT, |s| s.tick_period);
    let patience_ns = match at_tick {
        Some(_) => period.ns(),
        None => COMMAND_PATIENCE_NS,
    };
    let (_, first_control) = script.at(0);
    let mut harness =
        ModuleHarness::start_modules(program, scenario_spec, first_control, None, count)?;
    // Tick 0 a little ahead, so that the composer is in its loop when the first frame comes.
    let start_ns = ipc::monotonic_ns() + 500_000_000;
    let mut sent = Vec::with_capacity(frames);
    let go = go_with_all(&script.active_at(0), count);
    let composer = harness.start_composer(COMPOSE, DEFAULT_COMPOSE_DEADLINE_MS, &go, start_ns)?;
    let composer_pid = composer.pid();
    let mut processes: Vec<(&str, u32)> = vec![("composer", composer_pid)];
    for slot in 0..count {
        if let Some(pid) = harness.pid(slot) {
            processes.push((process_kind(slot), pid));
        }
    }
    let mut point = ScalingPoint {
        modules: count,
        answered: vec![0; count],
        ..ScalingPoint::default()
    };
    let mut window = None;
    let mut cpu_before = Vec::new();
    let mut status_before = None;
    let mut last_answered: Vec<Option<frames::Tick>> = vec![None; count];
    let mut control_sent: ModuleControlFrame = *first_control;
    let last = (WARMUP_FRAMES + frames) as u64;
    for tick in 0..last {
        let (mut sensors, control) = script.at(tick);
        if *control != control_sent {
            harness.publish_control(control)?;
            control_sent = *control;
        }
        if tick as usize == WARMUP_FRAMES {
            status_before = composer_counters(&harness, composer_pid, None);
            window = Some(super::steal::StealWindow::open());
            cpu_before = cpu_of(&processes);
        }
        let due_ns = start_ns + period.stamp_ns(tick);
        // At a rate, a harness held up past half a tick skips the tick, as a driver's timer
        // does: waiting on for a command the composer sent before the sensors would hold up
        // every later tick too.
        if at_tick.is_some() && ipc::monotonic_ns() > due_ns + period.ns() / 2 {
            continue;
        }
        ipc::sleep_until_ns(due_ns);
        let sent_ns = harness.publish_sensors(&mut sensors)?;
        let received = composer.command_for(tick, sent_ns + patience_ns)?;
        if tick as usize >= WARMUP_FRAMES {
            match received {
                Some(at_ns) => point.latency_ns.push(at_ns - sent_ns),
                None => point.missing += 1,
            }
            sent.push((sent_ns, received.map(|at_ns| at_ns - sent_ns)));
        }
        // Outside the timed path: the latest frame of every module, counted once per tick.
        harness.drain_potentials(|slot, frame| {
            let tick = frame.header.tick;
            if tick >= WARMUP_FRAMES as u64 && last_answered[slot] != Some(tick) {
                point.answered[slot] += 1;
                last_answered[slot] = Some(tick);
            }
        });
    }
    point.steal_ms = window.and_then(|w| w.steal_ms());
    let cpu_after = cpu_of(&processes);
    for ((kind, _), (before, after)) in processes.iter().zip(cpu_before.iter().zip(&cpu_after)) {
        if let (Some(before), Some(after)) = (before, after) {
            *point.cpu_ns.entry((*kind).to_owned()).or_default() += after - before;
        }
    }
    let status_after = composer_counters(&harness, composer_pid, Some(last - 1));
    if let (Some(before), Some(after)) = (status_before, status_after) {
        point.composer_misses = Some(after.0 - before.0);
        point.fail_safe_ticks = Some(after.1 - before.1);
    }
    drop(composer);
    drop(harness);
    Ok((point, sent))
}

/// The composer's (deadline misses, fail-safe ticks) from its latest status report, once one
/// covers tick `through` (any, when `None`), waiting at most [`STATUS_PATIENCE`] for it.
fn composer_counters(
    harness: &ModuleHarness,
    pid: u32,
    through: Option<frames::Tick>,
) -> Option<(u64, u64)> {
    let deadline = Instant::now() + STATUS_PATIENCE;
    let mut latest = None;
    loop {
        harness.drain_status(|status| {
            if status.pid == pid && through.is_none_or(|t| status.header.tick >= t) {
                latest = Some((status.deadline_misses, status.fail_safe_ticks));
            }
        });
        if latest.is_some() || Instant::now() > deadline {
            return latest;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Each process's CPU time so far, ns, in `processes` order (`None` for one that is gone).
fn cpu_of(processes: &[(&str, u32)]) -> Vec<Option<u64>> {
    (processes.iter())
        .map(|&(_, pid)| super::cpu::process_cpu_ns(pid))
        .collect()
}

/// Compass answering in another slot: the same steps on the same inputs, its frames carrying
/// that slot, without events (a copy must not move the mission).
#[derive(Debug)]
pub struct CompassCopy {
    compass: Compass,
    slot: ModuleId,
}

impl CompassCopy {
    /// Compass with `scenario`'s parameters, answering in `slot`.
    pub fn new(scenario: &Scenario, slot: ModuleId) -> Self {
        Self {
            compass: Compass::new(scenario.params.modules.compass),
            slot,
        }
    }
}

impl Behaviour for CompassCopy {
    fn id(&self) -> ModuleId {
        self.slot
    }

    fn step(&mut self, input: &ModuleInput<'_>) -> PotentialFrame {
        let mut frame = self.compass.step(input);
        frame.module = self.slot;
        frame.event = 0;
        frame.event_landmark = frames::LandmarkId::NONE;
        frame
    }

    fn reset(&mut self) {
        self.compass.reset();
    }

    fn state_code(&self) -> u8 {
        self.compass.state_code()
    }

    fn state_name(&self) -> &'static str {
        self.compass.state_name()
    }
}

/// `pfnav bench-peer --role compass-copy -- <pfnav node's arguments>`: a module process of
/// `args`'s `--slot` (3 and up) playing a [`CompassCopy`].
pub fn serve_compass_copy(args: NodeArgs) -> anyhow::Result<ExitCode> {
    let slot = args
        .slot
        .filter(|&slot| slot as usize >= ModuleId::BUILT_IN.len())
        .context("a copy of Compass needs --slot 3 or more")?;
    let scenario = map::scenario::load(&args.scenario)
        .with_context(|| format!("loading scenario {:?}", args.scenario))?;
    let copy = CompassCopy::new(&scenario, ModuleId(slot));
    launch::node::run_module(args, Box::new(copy))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slots_of_n_modules_are_0_to_n_with_the_built_ins_first() {
        let kinds = |n| slots(n).into_iter().map(|(_, k)| k).collect::<Vec<_>>();
        assert_eq!(kinds(1), ["avoid"]);
        assert_eq!(kinds(3), ["avoid", "compass", "mapnavi"]);
        let eight = slots(8);
        let ids: Vec<u8> = eight.iter().map(|(slot, _)| slot.0).collect();
        assert_eq!(ids, [0, 1, 2, 3, 4, 5, 6, 7]);
        assert!(eight[3..].iter().all(|(_, kind)| *kind == "compass_copy"));
        assert_eq!(slots(32).len(), 32);
        assert_eq!(slots(32).last().unwrap().0, ModuleId(31));
    }

    #[test]
    fn the_go_takes_every_module_and_gives_copies_compass_gain() {
        let mut set = ActiveSetFrame {
            modules: ModuleMask::of(&[ModuleId::AVOID, ModuleId::MAPNAVI]),
            epoch: 4,
            ..ActiveSetFrame::default()
        };
        set.gains[ModuleId::COMPASS.index()] = 0.75;
        let go = go_with_all(&set, 8);
        assert_eq!(go.modules.iter().count(), 8);
        assert!((0..8).all(|slot| go.modules.contains(ModuleId(slot))));
        assert!(!go.modules.contains(ModuleId(8)));
        assert_eq!(go.gains[7], 0.75);
        assert_eq!(go.epoch, 4);
        let alone = go_with_all(&set, 1);
        assert_eq!(alone.modules, ModuleMask::of(&[ModuleId::AVOID]));
    }

    #[test]
    fn a_copy_of_compass_steps_as_compass_in_its_own_slot() {
        let scenario = map::scenario::load("small").unwrap();
        let script = SensorScript::record(&scenario, 5).unwrap();
        let (sensors, control) = script.at(4);
        let input = ModuleInput {
            sensors: &sensors,
            control,
        };
        let mut compass = Compass::new(scenario.params.modules.compass);
        let mut copy = CompassCopy::new(&scenario, ModuleId(9));
        let original = compass.step(&input);
        let frame = copy.step(&input);
        assert_eq!(copy.id(), ModuleId(9));
        assert_eq!(frame.module, ModuleId(9));
        assert_eq!(original.module, ModuleId::COMPASS);
        assert!(original.pf.iter().any(|p| *p != 0.0), "Compass steers");
        assert_eq!(frame.pf, original.pf);
        assert_eq!(frame.tf, original.tf);
        assert_eq!(frame.event, 0);
    }
}
