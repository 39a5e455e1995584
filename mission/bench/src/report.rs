//! The benchmark's results: the JSON object of `pfnav bench --json` ([`BenchReport`], built from
//! the raw measurements in [`BenchData`]), the human table, and the Markdown report of `--out`.
//!
//! A section that was not measured (it failed, or the machine refused it) is `None`: `null` in
//! JSON, "not measured in this run" in text. Never a guess. Pure: data in, strings out.

use super::alloc::AllocationRun;
use super::end_to_end::{ComposeSetting, EndToEndRun};
use super::gap::CpuProbe;
use super::lockstep::{LockstepThroughput, Setting};
use super::machine::Machine;
use super::reaction::ReactionRun;
use super::restart::RestartRun;
use super::rss::RssRun;
use super::stats::{LatencyStats, ns_to_us};
use super::tick::{ComposerTickRun, DEADLINE_BUDGET_NS, DeadlineMisses, MissCause};
use super::transport::{FRAME_BYTES, TransportCell};
use super::transport_size::{SizeCell, SizedTransport};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// What the text says for a section that was not measured.
pub const NOT_MEASURED: &str = "not measured in this run";

/// How the `allocations` section counts, for the reports.
pub const ALLOCATIONS_METHOD: &str = "counted inside each process of a supervised, recorded run \
     by the pfnav binary's global allocator (ipc::CountingAllocator, every thread of the process), \
     from the end of its first tick to its last report, summed over generations";

/// The publish path, for the reports: why a publish allocates nothing.
pub const PUBLISH_PATH: &str = "publish-subscribe (loan_uninit, write, send, notify) on \
     ipc::PrivateIpc, whose ArcThreadSafetyPolicy is ipc::PooledRc: iceoryx2 0.10 makes a shared \
     state per loaned sample, with ipc::Service's SingleThreaded a 48-byte Rc each; PooledRc reuses \
     the block. Waits in an epoll of ipc's own, not iceoryx2's WaitSet (a Vec per wake-up)";

/// The raw measurements of one `pfnav bench` run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BenchData {
    /// The machine, if read.
    pub machine: Option<Machine>,
    /// Transport cells measured, in table order.
    pub transport: Vec<TransportCell>,
    /// Transport-by-size cells measured, in table order.
    pub transport_size: Vec<SizeCell>,
    /// The composer-tick section, if it ran.
    pub composer_tick: Option<ComposerTickRun>,
    /// In-process engine steps per second, if measured.
    pub in_process_steps_per_s: Option<f64>,
    /// Steal reported during the in-process throughput runs, in ms.
    pub in_process_steal_ms: Option<f64>,
    /// The module processes' reaction to sensor frames, if measured.
    pub reaction: Option<ReactionRun>,
    /// Sensor frame → command in hand per composer setting, if measured.
    pub end_to_end: Option<EndToEndRun>,
    /// Supervised lockstep runs of the full process set, if measured.
    pub lockstep: Option<LockstepThroughput>,
    /// kill -9 of a module process to its successor's first frame, if measured.
    pub restart: Option<RestartRun>,
    /// The same with every CPU loaded by the hog, if measured.
    pub restart_loaded: Option<RestartRun>,
    /// Supervised real-time runs with kills, with and without standbys, if measured.
    pub failover: Option<super::failover::FailoverRun>,
    /// Resident memory per process of a lockstep run, if measured.
    pub rss: Option<RssRun>,
    /// Allocations counted inside the processes of supervised runs, if measured.
    pub allocations: Option<Vec<AllocationRun>>,
    /// The bridge section's samples.
    pub bridge: Option<super::bridge::BridgeRun>,
}

/// One process's allocations in the `allocations` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProcessAllocationFigures {
    /// Its role.
    pub role: String,
    /// Ticks it reported.
    pub ticks: u64,
    /// Ticks whose loop iteration was counted (all but each generation's first).
    pub loop_ticks: u64,
    /// Allocations over those ticks (`null`: the process did not count).
    pub loop_allocations: Option<u64>,
    /// Allocations per counted tick.
    pub per_tick: Option<f64>,
}

/// The `allocations` section: per run (`<mode>_<scenario>`), per process (launch name).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AllocationsSection {
    /// How the counts were made ([`ALLOCATIONS_METHOD`]).
    pub method: &'static str,
    /// The publish path ([`PUBLISH_PATH`]).
    pub publish_path: &'static str,
    /// The runs.
    pub runs: BTreeMap<String, BTreeMap<String, ProcessAllocationFigures>>,
}

fn allocations_section(runs: &[AllocationRun]) -> AllocationsSection {
    AllocationsSection {
        method: ALLOCATIONS_METHOD,
        publish_path: PUBLISH_PATH,
        runs: runs
            .iter()
            .map(|run| {
                let processes = run
                    .processes
                    .iter()
                    .map(|p| {
                        let figures = ProcessAllocationFigures {
                            role: p.role.clone(),
                            ticks: p.ticks,
                            loop_ticks: p.loop_ticks,
                            loop_allocations: p.loop_allocations,
                            per_tick: p.per_tick(),
                        };
                        (p.name.clone(), figures)
                    })
                    .collect();
                (format!("{}_{}", run.mode, run.scenario), processes)
            })
            .collect(),
    }
}

/// A latency figure with the steal the VM reported while it was measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeasuredLatency {
    /// The figures.
    #[serde(flatten)]
    pub stats: LatencyStats,
    /// Steal reported over the measurement, in ms summed over CPUs.
    pub steal_ms: Option<f64>,
}

/// The `transport` section: one cell per transport and placement.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TransportSection {
    /// Bytes moved each way per message.
    pub frame_bytes: usize,
    /// Cells keyed `<transport>_<placement>`, e.g. `iceoryx2_two_cores`.
    #[serde(flatten)]
    pub cells: BTreeMap<String, MeasuredLatency>,
}

/// One cell of the `transport_by_size` section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SizeCellSection {
    /// One-way latency (round trip / 2).
    pub one_way: LatencyStats,
    /// Payload bytes per second, both directions, over the measured round trips, in MB/s
    /// (10^6 bytes).
    pub throughput_mb_s: f64,
    /// Steal reported during the cell, in ms.
    pub steal_ms: Option<f64>,
}

/// The `transport_by_size` section: cells keyed `<transport>_<size>_<placement>`, and the
/// iceoryx2 / socket ratios of each size and placement.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TransportSizeSection {
    /// The cells.
    pub cells: BTreeMap<String, SizeCellSection>,
    /// `<size>_<placement>` → p50 latency of iceoryx2 (blocking) over the socket's.
    pub p50_ratio_iceoryx2_over_socket: BTreeMap<String, f64>,
    /// `<size>_<placement>` → iceoryx2's throughput over the socket's.
    pub throughput_ratio_iceoryx2_over_socket: BTreeMap<String, f64>,
}

/// The key of a transport-by-size cell.
pub fn size_cell_key(cell: &SizeCell) -> String {
    format!(
        "{}_{}_{}",
        cell.transport.name(),
        cell.size,
        cell.placement.name()
    )
}

fn transport_size_section(cells: &[SizeCell]) -> Option<TransportSizeSection> {
    let mut section = TransportSizeSection {
        cells: BTreeMap::new(),
        p50_ratio_iceoryx2_over_socket: BTreeMap::new(),
        throughput_ratio_iceoryx2_over_socket: BTreeMap::new(),
    };
    for cell in cells {
        let Some(one_way) = LatencyStats::from_ns(&cell.one_way_ns) else {
            continue;
        };
        section.cells.insert(
            size_cell_key(cell),
            SizeCellSection {
                one_way,
                throughput_mb_s: cell.bytes_per_s() / 1e6,
                steal_ms: cell.steal_ms,
            },
        );
    }
    for cell in cells
        .iter()
        .filter(|c| c.transport == SizedTransport::Iceoryx2)
    {
        let socket = SizeCell {
            transport: SizedTransport::UnixSocket,
            ..cell.clone()
        };
        let (Some(ice), Some(sock)) = (
            section.cells.get(&size_cell_key(cell)),
            section.cells.get(&size_cell_key(&socket)),
        ) else {
            continue;
        };
        let key = format!("{}_{}", cell.size, cell.placement.name());
        if sock.one_way.p50_us > 0.0 {
            section
                .p50_ratio_iceoryx2_over_socket
                .insert(key.clone(), ice.one_way.p50_us / sock.one_way.p50_us);
        }
        if sock.throughput_mb_s > 0.0 {
            section
                .throughput_ratio_iceoryx2_over_socket
                .insert(key, ice.throughput_mb_s / sock.throughput_mb_s);
        }
    }
    (!section.cells.is_empty()).then_some(section)
}

/// What the gap probe saw on one CPU.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StallSummary {
    /// Stalls longer than the probe's threshold.
    pub count: u64,
    /// Their summed length, in ms.
    pub stalled_ms: f64,
    /// That as a share of the probe's window.
    pub share: f64,
    /// The longest, in ms.
    pub longest_ms: f64,
    /// Whether the probe ran under SCHED_FIFO (otherwise a stall may be CFS scheduling).
    pub sched_fifo: bool,
}

impl StallSummary {
    fn of(probe: &CpuProbe) -> Self {
        Self {
            count: probe.stall_count,
            stalled_ms: probe.stalled_ns as f64 / 1e6,
            share: probe.stalled_share(),
            longest_ms: probe
                .stalls
                .iter()
                .map(|s| s.length_ns())
                .max()
                .unwrap_or(0) as f64
                / 1e6,
            sched_fifo: probe.fifo,
        }
    }
}

/// The `composer_tick` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComposerTickSection {
    /// The work of one tick: read the latest frames, compose, publish.
    pub work: LatencyStats,
    /// Wake-up lateness against the absolute 50 ms grid.
    pub wake_lateness: LatencyStats,
    /// Whether the loop ran under SCHED_FIFO.
    pub sched_fifo: bool,
    /// Whether memory was locked.
    pub memory_locked: bool,
    /// Hog threads that loaded the CPUs.
    pub hog_threads: usize,
    /// The deadline budget of a tick, in ms.
    pub budget_ms: f64,
    /// Ticks composed with a stale module frame (a late feed), a sanity figure.
    pub stale_ticks: u64,
    /// Steal reported over the section, in ms summed over CPUs.
    pub steal_ms: Option<f64>,
    /// The machine's stalls per CPU (`cpu0`, `cpu1`, ...), from the gap probe.
    pub machine_stalls: BTreeMap<String, StallSummary>,
    /// Where the work's time goes, per phase, measured in the same ticks (`null` without
    /// phases).
    pub breakdown: Option<TickBreakdown>,
}

/// The composer tick's work by phase ([`super::tick::TickPhases`]), each over every tick.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TickBreakdown {
    /// Reading the newest frame of the three module topics, offering them to the composer.
    pub receive: LatencyStats,
    /// `TickComposer::compose`.
    pub compose: LatencyStats,
    /// Loaning the command's sample and writing the command into it.
    pub loan: LatencyStats,
    /// Sending it.
    pub send: LatencyStats,
    /// Notifying the command topic's listeners.
    pub notify: LatencyStats,
}

impl TickBreakdown {
    fn of(phases: &[super::tick::TickPhases]) -> Option<Self> {
        let stats = |pick: fn(&super::tick::TickPhases) -> u64| {
            LatencyStats::from_ns(&phases.iter().map(pick).collect::<Vec<_>>())
        };
        Some(Self {
            receive: stats(|p| p.receive_ns)?,
            compose: stats(|p| p.compose_ns)?,
            loan: stats(|p| p.loan_ns)?,
            send: stats(|p| p.send_ns)?,
            notify: stats(|p| p.notify_ns)?,
        })
    }

    /// The phases with their names, in the order of a tick.
    pub fn named(&self) -> [(&'static str, &LatencyStats); 5] {
        [
            ("receive", &self.receive),
            ("compose", &self.compose),
            ("loan", &self.loan),
            ("send", &self.send),
            ("notify", &self.notify),
        ]
    }
}

/// One module process's reaction figures.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ModuleReaction {
    /// Sensor frame published → the module's frame stamped at its publish (one hop + work).
    pub published: LatencyStats,
    /// Sensor frame published → the module's frame received by the harness (round trip + work).
    pub received: LatencyStats,
    /// The module's `step` alone on the same frames, timed in the benchmark's process.
    pub work: Option<LatencyStats>,
    /// Sensor frames it did not answer within a second.
    pub missed: u64,
}

/// Module reaction set beside the iceoryx2 floor of the same run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FloorComparison {
    /// The transport cell used as the floor (`iceoryx2_unpinned` when measured: the modules
    /// run unpinned).
    pub cell: String,
    /// Its one-way p50, in µs.
    pub one_way_p50_us: f64,
    /// Its round-trip p50 (twice the one-way one, since one-way = round trip / 2), in µs.
    pub round_trip_p50_us: f64,
    /// The slowest module's published p50 over the one-way p50.
    pub published_p50_ratio: f64,
    /// The slowest module's received p50 over the round-trip p50.
    pub received_p50_ratio: f64,
}

/// One composer setting of the `end_to_end` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EndToEndSetting {
    /// Sensor publish → command in hand.
    #[serde(flatten)]
    pub latency: MeasuredLatency,
    /// Measured frames without a command within 45 ms.
    pub missing: u64,
    /// CPU time (user + system) per measured frame of each process, µs, by process: a latency
    /// bought by a process that spins shows here.
    pub cpu_per_tick_us: BTreeMap<String, f64>,
}

impl EndToEndSetting {
    /// `composer 12.0 µs, avoid 30.1 µs, ...`: the CPU per tick of every process.
    fn cpu_line(&self) -> String {
        self.cpu_per_tick_us
            .iter()
            .map(|(process, us)| format!("{process} {us:.1} µs"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The `end_to_end` section: sensor frame → command in the driver's hands, through the three
/// module processes and a composer process, every CPU loaded.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EndToEndSection {
    /// Measured frames per setting.
    pub frames: usize,
    /// Whether the CPU hog ran on every CPU meanwhile.
    pub loaded: bool,
    /// Per setting: `fixed_offset_25ms` (the former way), `on_answers_10ms` (the modules under
    /// the normal scheduler) and `on_answers_10ms_modules_fifo70` (as the built-in launch runs
    /// them).
    pub settings: BTreeMap<String, EndToEndSetting>,
    /// p99 of the built-in launch's way (on answers, modules at SCHED_FIFO 70) over p99 of the
    /// former way (fixed offset, modules under the normal scheduler); lower is better.
    pub p99_ratio: Option<f64>,
}

fn end_to_end_section(run: &EndToEndRun) -> EndToEndSection {
    let settings: BTreeMap<String, EndToEndSetting> = run
        .settings
        .iter()
        .filter_map(|s| {
            Some((
                s.key.clone(),
                EndToEndSetting {
                    latency: MeasuredLatency {
                        stats: LatencyStats::from_ns(&s.latency_ns)?,
                        steal_ms: s.steal_ms,
                    },
                    missing: s.missing,
                    cpu_per_tick_us: s
                        .cpu_ns
                        .iter()
                        .map(|(process, ns)| {
                            (process.clone(), *ns as f64 / run.frames.max(1) as f64 / 1e3)
                        })
                        .collect(),
                },
            ))
        })
        .collect();
    // The former way (fixed offset, modules under the normal scheduler) against the built-in
    // launch's (on answers, modules at SCHED_FIFO 70).
    let [former, _, default] = ComposeSetting::COMPARED;
    let p99 =
        |setting: ComposeSetting| settings.get(&setting.key()).map(|s| s.latency.stats.p99_us);
    let p99_ratio = match (p99(default), p99(former)) {
        (Some(new), Some(old)) if old > 0.0 => Some(new / old),
        _ => None,
    };
    EndToEndSection {
        frames: run.frames,
        loaded: run.loaded,
        settings,
        p99_ratio,
    }
}

/// The `module_reaction` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReactionSection {
    /// Period of the sensor frames, in ms.
    pub period_ms: f64,
    /// Measured sensor frames.
    pub frames: usize,
    /// Steal reported over the section, in ms summed over CPUs.
    pub steal_ms: Option<f64>,
    /// Per module process.
    pub modules: BTreeMap<String, ModuleReaction>,
    /// The iceoryx2 floor paced like the sensor frames (one-way = round trip / 2, unpinned).
    pub paced_floor: Option<LatencyStats>,
    /// The comparison with the back-to-back iceoryx2 floor of the transport section.
    pub floor: Option<FloorComparison>,
    /// The comparison with the paced floor.
    pub paced_comparison: Option<FloorComparison>,
}

/// The `throughput` section.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThroughputSection {
    /// The scenario of these figures.
    pub scenario: String,
    /// Lockstep ticks per second through the full process set, the default way (the processes
    /// spin briefly before blocking): steps / wall time of supervised runs, start and stop of
    /// the processes included.
    pub lockstep_ticks_per_s: Option<f64>,
    /// The same without start and stop: the slope of wall time over steps, fitted over runs of
    /// this scenario and a short one.
    pub lockstep_startup_free_ticks_per_s: Option<f64>,
    /// The fitted fixed cost of a supervised run (start and stop), in s.
    pub lockstep_startup_s: Option<f64>,
    /// Supervised runs of the scenario behind the lockstep figures.
    pub lockstep_runs: Option<usize>,
    /// Every setting measured (`spin`, the default; `block`, the former way), by name.
    pub lockstep_settings: BTreeMap<String, LockstepSettingSection>,
    /// Whole-run ticks/s spinning over blocking, in the same section.
    pub lockstep_spin_over_block: Option<f64>,
    /// Whether every run of the scenario, in both settings, drove the same trajectory hash.
    pub lockstep_same_hash: Option<bool>,
    /// The in-process engine's steps per second on the same scenario.
    pub in_process_steps_per_s: Option<f64>,
}

/// One setting of the lockstep runs (see `lockstep::Setting`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LockstepSettingSection {
    /// The spin budget before blocking, µs (0: block at once).
    pub spin_us: u64,
    /// Steps / wall time, start and stop included.
    pub ticks_per_s: f64,
    /// The fitted start-up-free rate.
    pub startup_free_ticks_per_s: Option<f64>,
    /// The fitted start and stop of a run, in s.
    pub startup_s: Option<f64>,
    /// Runs of the scenario.
    pub runs: usize,
    /// Voluntary context switches of the six processes per tick (blocks that were woken).
    pub voluntary_switches_per_tick: f64,
    /// Involuntary ones (preemptions) per tick.
    pub involuntary_switches_per_tick: f64,
    /// CPU time of the six processes per tick, µs.
    pub cpu_us_per_tick: f64,
}

/// The `restart_ms` section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RestartSection {
    /// Median kill → successor's first frame, in ms.
    pub p50: f64,
    /// Longest, in ms.
    pub max: f64,
    /// Kills measured.
    pub samples: u64,
    /// Median kill → killed process reaped, in ms.
    pub reaped_p50: f64,
    /// Median kill → the dead node's resources removed, in ms.
    pub cleaned_p50: f64,
    /// Longest kill → resources removed, in ms.
    pub cleaned_max: f64,
    /// Median kill → successor started (`spawn` returned), in ms.
    pub spawned_p50: f64,
    /// Median kill → successor's ready report, in ms.
    pub ready_p50: Option<f64>,
    /// Longest kill → ready, in ms.
    pub ready_max: Option<f64>,
    /// Sensor period during the section (the wait for the next frame is part of a restart),
    /// in ms.
    pub period_ms: f64,
}

/// The `failover_ms` section: supervised real-time runs with kills of the three modules, every
/// CPU loaded, with standbys (their takeovers) and without (the supervisor's restarts).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FailoverSection {
    /// Median kill → the standby's first frame (its publication stamp), in ms.
    pub p50: f64,
    /// Longest, in ms.
    pub max: f64,
    /// Takeovers measured.
    pub samples: u64,
    /// Kills of the standby runs that found the fresh standby not ready (restarts instead).
    pub standby_run_restarts: u32,
    /// The same kills without standbys: median kill → first command after the successor's
    /// first frame, in ms.
    pub restart_p50: Option<f64>,
    /// Longest restart, in ms.
    pub restart_max: Option<f64>,
    /// Restarts measured.
    pub restart_samples: u64,
    /// Steal reported over both, in ms summed over CPUs.
    pub steal_ms: Option<f64>,
}

fn ms_stats(ms: &[f64]) -> Option<LatencyStats> {
    let ns: Vec<u64> = ms.iter().map(|v| (v * 1e6) as u64).collect();
    LatencyStats::from_ns(&ns)
}

fn failover_section(run: &super::failover::FailoverRun) -> Option<FailoverSection> {
    let failover = ms_stats(&run.failover_ms)?;
    let restart = ms_stats(&run.restart_ms);
    Some(FailoverSection {
        p50: failover.p50_us / 1e3,
        max: failover.max_us / 1e3,
        samples: failover.samples,
        standby_run_restarts: run.standby_run_restarts,
        restart_p50: restart.map(|r| r.p50_us / 1e3),
        restart_max: restart.map(|r| r.max_us / 1e3),
        restart_samples: restart.map_or(0, |r| r.samples),
        steal_ms: run.steal_ms,
    })
}

fn restart_section(run: &RestartRun) -> Option<RestartSection> {
    let stats = LatencyStats::from_ns(&run.restart_ns())?;
    let ready = LatencyStats::from_ns(&run.ready_ns());
    let phase = |pick: fn(&super::restart::RestartSample) -> u64| {
        let samples: Vec<u64> = run.samples.iter().map(pick).collect();
        LatencyStats::from_ns(&samples)
    };
    let reaped = phase(|s| s.reaped_ns)?;
    let cleaned = phase(|s| s.cleaned_ns)?;
    let spawned = phase(|s| s.spawned_ns)?;
    Some(RestartSection {
        p50: stats.p50_us / 1e3,
        max: stats.max_us / 1e3,
        samples: stats.samples,
        reaped_p50: reaped.p50_us / 1e3,
        cleaned_p50: cleaned.p50_us / 1e3,
        cleaned_max: cleaned.max_us / 1e3,
        spawned_p50: spawned.p50_us / 1e3,
        ready_p50: ready.map(|r| r.p50_us / 1e3),
        ready_max: ready.map(|r| r.max_us / 1e3),
        period_ms: run.period_ns as f64 / 1e6,
    })
}

/// The `bridge` section: one frame's one-way time over the bridge between hosts (iceoryx2 →
/// bridge → Zenoh over loopback → bridge → iceoryx2) beside the local iceoryx2 hop, paced, in
/// the same run; and the frames per second the bridge carries when they come back to back.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BridgeSection {
    /// The local hop, µs.
    pub local_hop: LatencyStats,
    /// The bridge hop, µs.
    pub bridge_hop: LatencyStats,
    /// Bridge hop p50 over local hop p50.
    pub p50_ratio: f64,
    /// Paced frames of the local hop that never arrived.
    pub local_lost: u64,
    /// Paced frames of the bridge hop that never arrived.
    pub bridge_lost: u64,
    /// Each rate offered, frames per second, with what the bridge delivered (the latest frame
    /// only is kept on every topic: what it cannot carry it skips).
    pub rates: Vec<BridgeRate>,
    /// The highest rate offered of which it delivered 99 %, frames per second.
    pub sustained_per_s: Option<f64>,
    /// Steal reported meanwhile, ms over all CPUs.
    pub steal_ms: Option<f64>,
}

/// One rate of the bridge's throughput.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BridgeRate {
    /// Frames published per second.
    pub offered_per_s: f64,
    /// Distinct frames received per second.
    pub delivered_per_s: f64,
}

fn bridge_section(run: &super::bridge::BridgeRun) -> Option<BridgeSection> {
    let local_hop = LatencyStats::from_ns(&run.local_ns)?;
    let bridge_hop = LatencyStats::from_ns(&run.bridge_ns)?;
    Some(BridgeSection {
        local_hop,
        bridge_hop,
        p50_ratio: bridge_hop.p50_us / local_hop.p50_us,
        local_lost: run.local_lost,
        bridge_lost: run.bridge_lost,
        rates: run
            .rates
            .iter()
            .map(|r| BridgeRate {
                offered_per_s: r.offered_per_s(),
                delivered_per_s: r.delivered_per_s(),
            })
            .collect(),
        sustained_per_s: run
            .rates
            .iter()
            .filter(|r| r.sustained())
            .map(|r| r.offered_per_s())
            .reduce(f64::max),
        steal_ms: run.steal_ms,
    })
}

/// The object `pfnav bench --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchReport {
    /// The machine and its load at the start and the end.
    pub machine: Option<Machine>,
    /// One-way latency of one frame between two processes.
    pub transport: Option<TransportSection>,
    /// One-way latency and throughput by payload size, iceoryx2 against a Unix socket.
    pub transport_by_size: Option<TransportSizeSection>,
    /// Sensor frame published → module frame published and received, per module process.
    pub module_reaction: Option<ReactionSection>,
    /// Sensor frame → command in the driver's hands, fixed offset beside on answers.
    pub end_to_end: Option<EndToEndSection>,
    /// The composer's tick under load.
    pub composer_tick: Option<ComposerTickSection>,
    /// Missed deadlines of the composer-tick section, and whose they are.
    pub deadline_misses: Option<DeadlineMisses>,
    /// Ticks and steps per second.
    pub throughput: ThroughputSection,
    /// Restart time after kill -9 of a module.
    pub restart_ms: Option<RestartSection>,
    /// The same with every CPU loaded.
    pub restart_loaded_ms: Option<RestartSection>,
    /// Standby takeover beside the supervisor's restart, real time, every CPU loaded.
    pub failover_ms: Option<FailoverSection>,
    /// Resident memory per process of a run, in KiB.
    pub rss_kib: Option<BTreeMap<String, u64>>,
    /// Allocations per tick of every process's loop, counted inside the processes.
    pub allocations: Option<AllocationsSection>,
    /// The bridge hop between hosts beside the local hop.
    pub bridge: Option<BridgeSection>,
}

impl BenchReport {
    /// The report of `data`.
    pub fn from_data(data: &BenchData) -> Self {
        let transport = (!data.transport.is_empty()).then(|| TransportSection {
            frame_bytes: FRAME_BYTES,
            cells: data
                .transport
                .iter()
                .filter_map(|cell| {
                    Some((
                        cell_key(cell),
                        MeasuredLatency {
                            stats: LatencyStats::from_ns(&cell.one_way_ns)?,
                            steal_ms: cell.steal_ms,
                        },
                    ))
                })
                .collect(),
        });
        let composer_tick = data.composer_tick.as_ref().and_then(composer_section);
        let deadline_misses = data.composer_tick.as_ref().map(|run| run.misses().0);
        let restart_ms = data.restart.as_ref().and_then(restart_section);
        let transport_by_size = transport_size_section(&data.transport_size);
        let module_reaction = data
            .reaction
            .as_ref()
            .map(|run| reaction_section(run, transport.as_ref()));
        let lockstep_settings: BTreeMap<String, LockstepSettingSection> = data
            .lockstep
            .iter()
            .flat_map(|l| Setting::ALL.map(|setting| (setting, l.figures(setting))))
            .filter_map(|(setting, figures)| {
                let f = figures?;
                Some((
                    setting.name().to_owned(),
                    LockstepSettingSection {
                        spin_us: setting.spin_us(),
                        ticks_per_s: f.ticks_per_s,
                        startup_free_ticks_per_s: f.fit.map(|fit| fit.ticks_per_s),
                        startup_s: f.fit.map(|fit| fit.startup_s),
                        runs: f.runs,
                        voluntary_switches_per_tick: f.voluntary_per_tick,
                        involuntary_switches_per_tick: f.involuntary_per_tick,
                        cpu_us_per_tick: f.cpu_us_per_tick,
                    },
                ))
            })
            .collect();
        let default = lockstep_settings.get(Setting::Spin.name());
        let former = lockstep_settings.get(Setting::Block.name());
        Self {
            machine: data.machine.clone(),
            transport,
            transport_by_size,
            module_reaction,
            end_to_end: data.end_to_end.as_ref().map(end_to_end_section),
            composer_tick,
            deadline_misses,
            throughput: ThroughputSection {
                scenario: super::SCENARIO.to_owned(),
                lockstep_ticks_per_s: default.map(|d| d.ticks_per_s),
                lockstep_startup_free_ticks_per_s: default.and_then(|d| d.startup_free_ticks_per_s),
                lockstep_startup_s: default.and_then(|d| d.startup_s),
                lockstep_runs: default.map(|d| d.runs),
                lockstep_spin_over_block: default
                    .zip(former)
                    .map(|(d, f)| d.ticks_per_s / f.ticks_per_s),
                lockstep_same_hash: data.lockstep.as_ref().map(LockstepThroughput::same_hash),
                lockstep_settings,
                in_process_steps_per_s: data.in_process_steps_per_s,
            },
            restart_ms,
            restart_loaded_ms: data.restart_loaded.as_ref().and_then(restart_section),
            failover_ms: data.failover.as_ref().and_then(failover_section),
            rss_kib: data.rss.as_ref().map(RssRun::vm_rss_kib),
            allocations: data.allocations.as_deref().map(allocations_section),
            bridge: data.bridge.as_ref().and_then(bridge_section),
        }
    }
}

/// The key of a transport cell, `<transport>_<placement>`.
pub fn cell_key(cell: &TransportCell) -> String {
    format!("{}_{}", cell.transport.name(), cell.placement.name())
}

/// The transport cells the module reaction may be compared with, best match first.
pub const FLOOR_CELLS: [&str; 3] = [
    "iceoryx2_unpinned",
    "iceoryx2_two_cores",
    "iceoryx2_one_core",
];

fn reaction_section(run: &ReactionRun, transport: Option<&TransportSection>) -> ReactionSection {
    let modules: BTreeMap<String, ModuleReaction> = super::reaction::module_stats(run)
        .into_iter()
        .map(|m| {
            (
                m.module,
                ModuleReaction {
                    published: m.published,
                    received: m.received,
                    work: m.work,
                    missed: m.missed,
                },
            )
        })
        .collect();
    let paced_floor = LatencyStats::from_ns(&run.paced_floor_one_way_ns);
    let paced_comparison = paced_floor.and_then(|floor| {
        let cell = format!("iceoryx2_unpinned_paced_{}ms", run.period_ns / 1_000_000);
        floor_comparison(&cell, floor.p50_us, &modules)
    });
    let floor = transport.and_then(|section| {
        let (cell, measured) = FLOOR_CELLS
            .iter()
            .find_map(|key| Some((*key, section.cells.get(*key)?)))?;
        floor_comparison(cell, measured.stats.p50_us, &modules)
    });
    ReactionSection {
        period_ms: run.period_ns as f64 / 1e6,
        frames: run.frames,
        steal_ms: run.steal_ms,
        modules,
        paced_floor,
        floor,
        paced_comparison,
    }
}

/// Sets the slowest module's p50s beside a floor whose one-way p50 is `one_way_p50_us`; `None`
/// without modules or with a zero floor.
pub fn floor_comparison(
    cell: &str,
    one_way_p50_us: f64,
    modules: &BTreeMap<String, ModuleReaction>,
) -> Option<FloorComparison> {
    if one_way_p50_us <= 0.0 || modules.is_empty() {
        return None;
    }
    let worst = |pick: fn(&ModuleReaction) -> f64| {
        modules.values().map(pick).fold(f64::NEG_INFINITY, f64::max)
    };
    let round_trip_p50_us = 2.0 * one_way_p50_us;
    Some(FloorComparison {
        cell: cell.to_owned(),
        one_way_p50_us,
        round_trip_p50_us,
        published_p50_ratio: worst(|m| m.published.p50_us) / one_way_p50_us,
        received_p50_ratio: worst(|m| m.received.p50_us) / round_trip_p50_us,
    })
}

fn composer_section(run: &ComposerTickRun) -> Option<ComposerTickSection> {
    let records = &run.loop_run.records;
    let work: Vec<u64> = records.iter().map(|r| r.work_ns()).collect();
    let lateness: Vec<u64> = records.iter().map(|r| r.lateness_ns()).collect();
    Some(ComposerTickSection {
        work: LatencyStats::from_ns(&work)?,
        wake_lateness: LatencyStats::from_ns(&lateness)?,
        sched_fifo: run.loop_run.fifo,
        memory_locked: run.memory_locked,
        hog_threads: run.hog.len(),
        budget_ms: DEADLINE_BUDGET_NS as f64 / 1e6,
        stale_ticks: run.loop_run.stale_ticks,
        steal_ms: run.steal_ms,
        machine_stalls: run
            .probes
            .iter()
            .map(|probe| (format!("cpu{}", probe.cpu), StallSummary::of(probe)))
            .collect(),
        breakdown: TickBreakdown::of(&run.loop_run.phases),
    })
}

fn fmt_steal(steal_ms: Option<f64>) -> String {
    steal_ms.map_or_else(|| "?".to_owned(), |ms| format!("{ms:.0}"))
}

fn row(out: &mut String, name: &str, stats: &LatencyStats, steal_ms: Option<f64>) {
    let _ = writeln!(
        out,
        "{name:<34} {:>9.1} {:>9.1} {:>10.1} {:>10.1} {:>8} {:>9}",
        stats.p50_us,
        stats.p99_us,
        stats.p999_us,
        stats.max_us,
        stats.samples,
        fmt_steal(steal_ms)
    );
}

/// The human table of `pfnav bench`: one row per latency measurement, then the other figures.
pub fn render_text(report: &BenchReport, data: &BenchData) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<34} {:>9} {:>9} {:>10} {:>10} {:>8} {:>9}",
        "measurement (µs)", "p50", "p99", "p99.9", "max", "samples", "steal ms"
    );
    match &report.transport {
        Some(section) => {
            for cell in &data.transport {
                if let Some(measured) = section.cells.get(&cell_key(cell)) {
                    let name = format!(
                        "transport {} {}",
                        cell.transport.name(),
                        cell.placement.name().replace('_', " ")
                    );
                    row(&mut out, &name, &measured.stats, measured.steal_ms);
                }
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "transport");
        }
    }
    if let Some(section) = &report.transport_by_size {
        for cell in &data.transport_size {
            if let Some(c) = section.cells.get(&size_cell_key(cell)) {
                let name = format!(
                    "size {} {} B {}",
                    cell.transport.name(),
                    cell.size,
                    cell.placement.name().replace('_', " ")
                );
                row(&mut out, &name, &c.one_way, c.steal_ms);
            }
        }
        for cell in &data.transport_size {
            if let Some(c) = section.cells.get(&size_cell_key(cell)) {
                let _ = writeln!(
                    out,
                    "size {} {} B {}: {:.0} MB/s (both ways, payload bytes)",
                    cell.transport.name(),
                    cell.size,
                    cell.placement.name().replace('_', " "),
                    c.throughput_mb_s
                );
            }
        }
        for (key, ratio) in &section.p50_ratio_iceoryx2_over_socket {
            let throughput = section
                .throughput_ratio_iceoryx2_over_socket
                .get(key)
                .map_or_else(|| "?".to_owned(), |t| format!("{t:.2}"));
            let _ = writeln!(
                out,
                "size {key}: iceoryx2 / unix socket p50 latency {ratio:.2}, throughput {throughput}"
            );
        }
    }
    match &report.module_reaction {
        Some(section) => {
            for (name, m) in &section.modules {
                let published = format!("module reaction {name} published");
                row(&mut out, &published, &m.published, section.steal_ms);
                let received = format!("module reaction {name} received");
                row(&mut out, &received, &m.received, section.steal_ms);
                if let Some(work) = &m.work {
                    row(
                        &mut out,
                        &format!("module work {name} (step alone)"),
                        work,
                        None,
                    );
                }
            }
            if let Some(floor) = &section.paced_floor {
                let name = format!("iceoryx2 floor paced {:.0} ms", section.period_ms);
                row(&mut out, &name, floor, section.steal_ms);
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "module reaction");
        }
    }
    match &report.end_to_end {
        Some(section) => {
            for (key, setting) in &section.settings {
                let name = format!("end to end {}", key.replace('_', " "));
                row(
                    &mut out,
                    &name,
                    &setting.latency.stats,
                    setting.latency.steal_ms,
                );
                let _ = writeln!(out, "  CPU per tick: {}", setting.cpu_line());
            }
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "end to end");
        }
    }
    match &report.composer_tick {
        Some(tick) => {
            row(&mut out, "composer tick work", &tick.work, tick.steal_ms);
            for (phase, stats) in tick.breakdown.iter().flat_map(TickBreakdown::named) {
                row(
                    &mut out,
                    &format!("  of which {phase}"),
                    stats,
                    tick.steal_ms,
                );
            }
            row(
                &mut out,
                "composer wake lateness",
                &tick.wake_lateness,
                tick.steal_ms,
            );
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "composer tick");
        }
    }
    match &report.bridge {
        Some(b) => {
            row(
                &mut out,
                "local hop (iceoryx2, paced)",
                &b.local_hop,
                b.steal_ms,
            );
            row(
                &mut out,
                "bridge hop (Zenoh, loopback)",
                &b.bridge_hop,
                b.steal_ms,
            );
        }
        None => {
            let _ = writeln!(out, "{:<34} {NOT_MEASURED}", "bridge hop");
        }
    }
    let _ = writeln!(out);
    if let Some(m) = &report.machine {
        let load = |l: Option<[f64; 3]>| {
            l.map_or_else(
                || "?".to_owned(),
                |[one, five, _]| format!("{one:.2} (5 min {five:.2})"),
            )
        };
        let _ = writeln!(
            out,
            "machine: {} CPUs, {}, kernel {}; load average at start {}, at end {}",
            m.cpus,
            m.model.as_deref().unwrap_or("unknown model"),
            m.kernel.as_deref().unwrap_or("?"),
            load(m.load_at_start),
            load(m.load_at_end)
        );
    }
    let _ = writeln!(
        out,
        "one-way latency = round trip / 2 of a {FRAME_BYTES}-byte frame, blocking wake-up on both \
         sides, SCHED_OTHER, no load of ours (others may be running)"
    );
    if let Some(section) = &report.end_to_end {
        let missing: Vec<String> = section
            .settings
            .iter()
            .map(|(key, s)| format!("{key} {}", s.missing))
            .collect();
        let _ = writeln!(
            out,
            "end to end: {} real sensor frames every 50 ms per composer setting, sensor publish → \
             the command for it in the driver's hands, through the three module processes and a \
             composer process (SCHED_FIFO 80 where allowed), {}; p99 on answers with the modules at \
             SCHED_FIFO 70 (the built-in launch) / fixed offset with them under the normal \
             scheduler (the former launch) = \
             {}; without a command in 45 ms: {}",
            section.frames,
            if section.loaded {
                "every CPU loaded by the nice-19 hog"
            } else {
                "the hog did not run on every CPU"
            },
            section
                .p99_ratio
                .map_or_else(|| "?".to_owned(), |r| format!("{r:.3}")),
            missing.join(", ")
        );
    }
    if let Some(section) = &report.module_reaction {
        let missed: Vec<String> = section
            .modules
            .iter()
            .filter(|(_, m)| m.missed > 0)
            .map(|(name, m)| format!("{name} {}", m.missed))
            .collect();
        let _ = writeln!(
            out,
            "module reaction: {} real sensor frames of {} every {:.0} ms to the three module \
             processes (SCHED_OTHER, unpinned); published = sensor publish → module's stamp at its \
             publish, received = → frame in the harness's hands; unanswered: {}",
            section.frames,
            report.throughput.scenario,
            section.period_ms,
            if missed.is_empty() {
                "none".to_owned()
            } else {
                missed.join(", ")
            }
        );
        for (what, comparison) in [
            ("back to back", &section.floor),
            ("paced", &section.paced_comparison),
        ] {
            match comparison {
                Some(floor) => {
                    let _ = writeln!(
                        out,
                        "module reaction against the iceoryx2 floor, {what} ({}: one-way p50 \
                         {:.1} µs, round trip p50 {:.1} µs): slowest published p50 {:.2}x the \
                         one-way, slowest received p50 {:.2}x the round trip",
                        floor.cell,
                        floor.one_way_p50_us,
                        floor.round_trip_p50_us,
                        floor.published_p50_ratio,
                        floor.received_p50_ratio
                    );
                }
                None => {
                    let _ = writeln!(
                        out,
                        "module reaction against the iceoryx2 floor, {what}: {NOT_MEASURED}"
                    );
                }
            }
        }
    }
    if let Some(tick) = &report.composer_tick {
        let _ = writeln!(
            out,
            "composer tick: 50 ms absolute grid, SCHED_FIFO {}, mlockall {}, pinned to cpu0, {} \
             hog threads at nice 19",
            yes_no(tick.sched_fifo),
            yes_no(tick.memory_locked),
            tick.hog_threads
        );
        for (cpu, stalls) in &tick.machine_stalls {
            let _ = writeln!(
                out,
                "gap probe {cpu} (1 ms sleeper, SCHED_FIFO {}, run in this section only): {} \
                 stalls > 2 ms, {:.1} ms gone ({:.2} % of the window), longest {:.1} ms",
                yes_no(stalls.sched_fifo),
                stalls.count,
                stalls.stalled_ms,
                stalls.share * 100.0,
                stalls.longest_ms
            );
        }
    }
    match &report.deadline_misses {
        Some(m) => {
            let _ = writeln!(
                out,
                "deadline misses (command > {:.0} ms after its grid point, or skipped): {} of {} \
                 ticks: {} machine, {} own",
                DEADLINE_BUDGET_NS as f64 / 1e6,
                m.total,
                m.ticks,
                m.machine,
                m.own
            );
        }
        None => {
            let _ = writeln!(out, "deadline misses: {NOT_MEASURED}");
        }
    }
    let t = &report.throughput;
    let per_s = |v: Option<f64>| v.map_or_else(|| NOT_MEASURED.to_owned(), |v| format!("{v:.0}"));
    let _ = writeln!(
        out,
        "throughput on {}: lockstep process set {} ticks/s over {} supervised runs, start and \
         stop included (steal {} ms); start-up-free {} ticks/s with {} of start and stop per run \
         (least squares of wall time over steps, runs of {} and {} interleaved); in-process {} \
         steps/s (steal {} ms)",
        t.scenario,
        per_s(t.lockstep_ticks_per_s),
        t.lockstep_runs.unwrap_or(0),
        fmt_steal(data.lockstep.as_ref().and_then(|l| l.steal_ms)),
        per_s(t.lockstep_startup_free_ticks_per_s),
        t.lockstep_startup_s
            .map_or_else(|| "?".to_owned(), |s| format!("{:.0} ms", s * 1e3)),
        t.scenario,
        super::lockstep::SHORT_SCENARIO,
        per_s(t.in_process_steps_per_s),
        fmt_steal(data.in_process_steal_ms)
    );
    for (name, l) in &t.lockstep_settings {
        let _ = writeln!(
            out,
            "lockstep {name} (spin {} µs before blocking): whole run {:.0} ticks/s over {} runs, \
             start-up-free {} ticks/s, start and stop {}; per tick {:.2} voluntary + {:.2} \
             involuntary context switches and {:.1} µs of CPU over the six processes",
            l.spin_us,
            l.ticks_per_s,
            l.runs,
            per_s(l.startup_free_ticks_per_s),
            l.startup_s
                .map_or_else(|| "?".to_owned(), |s| format!("{:.0} ms", s * 1e3)),
            l.voluntary_switches_per_tick,
            l.involuntary_switches_per_tick,
            l.cpu_us_per_tick
        );
    }
    if let Some(ratio) = t.lockstep_spin_over_block {
        let _ = writeln!(
            out,
            "lockstep spin / block, whole run: {ratio:.2}x; same trajectory hash in every run: {}",
            match t.lockstep_same_hash {
                Some(true) => "yes",
                Some(false) => "NO",
                None => "?",
            }
        );
    }
    for (label, section, run) in [
        ("", report.restart_ms, data.restart.as_ref()),
        (
            ", every CPU loaded",
            report.restart_loaded_ms,
            data.restart_loaded.as_ref(),
        ),
    ] {
        let _ = writeln!(
        out,
        "restart (kill -9, reap, cleanup_dead_nodes, start generation g+1 → its first frame \
         received{label}): {}",
        section.map_or_else(
            || NOT_MEASURED.to_owned(),
            |r| format!(
                "p50 {:.1} ms, max {:.1} ms, {} kills; kill → reaped p50 {:.2} ms, → cleaned p50 \
                 {:.2} ms (max {:.2}), → spawned p50 {:.2} ms, → successor ready p50 {} ms (max \
                 {} ms); sensors every {:.0} ms; steal {} ms",
                r.p50,
                r.max,
                r.samples,
                r.reaped_p50,
                r.cleaned_p50,
                r.cleaned_max,
                r.spawned_p50,
                r.ready_p50.map_or_else(|| "?".to_owned(), |v| format!("{v:.1}")),
                r.ready_max.map_or_else(|| "?".to_owned(), |v| format!("{v:.1}")),
                r.period_ms,
                fmt_steal(run.and_then(|r| r.steal_ms))
            )
        )
    );
    }
    let _ =
        writeln!(
        out,
        "failover (supervised real-time runs, kills of avoid, compass, mapnavi, every CPU loaded; \
         kill → the standby's first frame published): {}",
        report.failover_ms.map_or_else(
            || NOT_MEASURED.to_owned(),
            |f| format!(
                "p50 {:.2} ms, max {:.2} ms, {} takeovers ({} kills found the fresh standby not \
                 ready: restarts); the same kills without standbys, kill → first command after \
                 the successor's frame: p50 {} ms, max {} ms, {} restarts; steal {} ms",
                f.p50,
                f.max,
                f.samples,
                f.standby_run_restarts,
                f.restart_p50.map_or_else(|| "?".to_owned(), |v| format!("{v:.1}")),
                f.restart_max.map_or_else(|| "?".to_owned(), |v| format!("{v:.1}")),
                f.restart_samples,
                fmt_steal(f.steal_ms)
            )
        )
    );
    let _ = writeln!(
        out,
        "bridge between hosts (a sensor frame published on one host's iceoryx2, through its \
         bridge, Zenoh over 127.0.0.1 and the other host's bridge, received there): {}",
        report.bridge.as_ref().map_or_else(
            || NOT_MEASURED.to_owned(),
            |b| format!(
                "p50 {:.1} µs, {:.1} times the local hop's {:.1} µs; {} of {} paced frames lost \
                 ({} on the local hop); frames/s offered → delivered: {}; sustained (99 % \
                 delivered) up to {} frames/s; steal {} ms",
                b.bridge_hop.p50_us,
                b.p50_ratio,
                b.local_hop.p50_us,
                b.bridge_lost,
                b.bridge_hop.samples + b.bridge_lost,
                b.local_lost,
                b.rates
                    .iter()
                    .map(|r| format!("{:.0} → {:.0}", r.offered_per_s, r.delivered_per_s))
                    .collect::<Vec<_>>()
                    .join(", "),
                b.sustained_per_s
                    .map_or_else(|| "none of the rates".to_owned(), |r| format!("{r:.0}")),
                fmt_steal(b.steal_ms)
            )
        )
    );
    let _ = writeln!(
        out,
        "rss per process (largest VmRSS sampled during a lockstep run of {}; anon = RssAnon): {}",
        t.scenario,
        data.rss.as_ref().map_or_else(
            || NOT_MEASURED.to_owned(),
            |rss| rss
                .processes
                .iter()
                .map(|p| format!(
                    "{} {} KiB (anon {})",
                    p.name, p.peak.vm_rss_kib, p.peak.rss_anon_kib
                ))
                .collect::<Vec<_>>()
                .join(", ")
        )
    );
    match &report.allocations {
        None => {
            let _ = writeln!(out, "allocations per tick: {NOT_MEASURED}");
        }
        Some(section) => {
            let _ = writeln!(out, "allocations per tick ({}):", section.method);
            for (run, processes) in &section.runs {
                let counts: Vec<String> = processes
                    .iter()
                    .map(|(name, p)| match (p.loop_allocations, p.per_tick) {
                        (Some(n), Some(per_tick)) => {
                            format!(
                                "{name} {n} over {} ticks ({per_tick:.3}/tick)",
                                p.loop_ticks
                            )
                        }
                        _ => format!("{name} not counted"),
                    })
                    .collect();
                let _ = writeln!(out, "  {run}: {}", counts.join(", "));
            }
            let _ = writeln!(out, "  publish path: {}", section.publish_path);
        }
    }
    out
}

fn yes_no(value: bool) -> &'static str {
    if value { "yes" } else { "no (refused)" }
}

/// A plot written beside the Markdown report.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlotFile {
    /// What it shows.
    pub title: String,
    /// Its file name, relative to the report.
    pub file: String,
}

/// The Markdown report of `--out`: the text figures, each miss, and the plots.
pub fn render_markdown(report: &BenchReport, data: &BenchData, plots: &[PlotFile]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# pfnav bench\n");
    let _ = writeln!(
        out,
        "On a VM whose hypervisor takes vCPUs away now and then (the gap probe lines below say \
         how much during the composer-tick section). Latencies are nearest-rank percentiles of \
         every sample; steal is the VM's own counter (`/proc/stat`), which under-reports, hence \
         the gap probe.\n"
    );
    let _ = writeln!(
        out,
        "| measurement | p50 µs | p99 µs | p99.9 µs | max µs | samples | steal ms |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|");
    let mut md_row = |name: &str, s: &LatencyStats, steal: Option<f64>| {
        let _ = writeln!(
            out,
            "| {name} | {:.1} | {:.1} | {:.1} | {:.1} | {} | {} |",
            s.p50_us,
            s.p99_us,
            s.p999_us,
            s.max_us,
            s.samples,
            fmt_steal(steal)
        );
    };
    if let Some(section) = &report.transport {
        for (key, cell) in &section.cells {
            md_row(&format!("transport `{key}`"), &cell.stats, cell.steal_ms);
        }
    }
    if let Some(section) = &report.module_reaction {
        for (name, m) in &section.modules {
            md_row(
                &format!("module reaction `{name}` published"),
                &m.published,
                section.steal_ms,
            );
            md_row(
                &format!("module reaction `{name}` received"),
                &m.received,
                section.steal_ms,
            );
            if let Some(work) = &m.work {
                md_row(&format!("module work `{name}` (step alone)"), work, None);
            }
        }
        if let Some(floor) = &section.paced_floor {
            let name = format!("iceoryx2 floor paced {:.0} ms", section.period_ms);
            md_row(&name, floor, section.steal_ms);
        }
    }
    if let Some(section) = &report.end_to_end {
        for (key, setting) in &section.settings {
            md_row(
                &format!("end to end `{key}` (CPU per tick: {})", setting.cpu_line()),
                &setting.latency.stats,
                setting.latency.steal_ms,
            );
        }
    }
    if let Some(tick) = &report.composer_tick {
        md_row("composer tick work", &tick.work, tick.steal_ms);
        for (phase, stats) in tick.breakdown.iter().flat_map(TickBreakdown::named) {
            md_row(
                &format!("composer tick work, of which {phase}"),
                stats,
                tick.steal_ms,
            );
        }
        md_row("composer wake lateness", &tick.wake_lateness, tick.steal_ms);
    }
    if let Some(b) = &report.bridge {
        md_row("local hop (iceoryx2, paced)", &b.local_hop, b.steal_ms);
        md_row("bridge hop (Zenoh, loopback)", &b.bridge_hop, b.steal_ms);
    }
    let _ = writeln!(out, "\n## Everything else\n\n```text");
    // The text form's trailer (after the table) says the rest in the same words.
    let text = render_text(report, data);
    let trailer = text.split("\n\n").nth(1).unwrap_or("");
    let _ = write!(out, "{trailer}");
    let _ = writeln!(out, "```\n");
    if let Some(run) = &data.composer_tick {
        let (_, misses) = run.misses();
        if !misses.is_empty() {
            let _ = writeln!(out, "## Missed deadlines\n");
            let _ = writeln!(
                out,
                "| tick | ticks missed | lateness ms | work µs | stalled ms | whose |"
            );
            let _ = writeln!(out, "|---:|---:|---:|---:|---:|---|");
            for miss in &misses {
                let record = &run.loop_run.records[miss.record];
                let _ = writeln!(
                    out,
                    "| {} | {} | {:.1} | {:.1} | {:.1} | {} |",
                    record.index,
                    miss.ticks,
                    record.lateness_ns() as f64 / 1e6,
                    ns_to_us(record.work_ns()),
                    miss.stalled_ns as f64 / 1e6,
                    match miss.cause {
                        MissCause::Machine => "machine",
                        MissCause::Own => "own",
                    }
                );
            }
            let _ = writeln!(out);
        }
    }
    if !plots.is_empty() {
        let _ = writeln!(out, "## Plots\n");
        for plot in plots {
            let _ = writeln!(
                out,
                "### {}\n\n![{}]({})\n",
                plot.title, plot.title, plot.file
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gap::Stall;
    use crate::tick::{LoopRun, TickPhases, TickRecord};
    use crate::transport::{Placement, Transport};

    fn data() -> BenchData {
        let records: Vec<TickRecord> = (0..10)
            .map(|i| TickRecord {
                index: i,
                skipped: 0,
                scheduled_ns: i * 50_000_000,
                woke_ns: i * 50_000_000 + if i == 4 { 30_000_000 } else { 100_000 },
                done_ns: i * 50_000_000 + if i == 4 { 30_050_000 } else { 150_000 },
            })
            .collect();
        BenchData {
            transport: vec![TransportCell {
                transport: Transport::Iceoryx2,
                placement: Placement::TwoCores,
                one_way_ns: vec![40_000, 41_000, 45_000],
                steal_ms: Some(0.0),
            }],
            composer_tick: Some(ComposerTickRun {
                loop_run: LoopRun {
                    records,
                    fifo: true,
                    pinned: true,
                    stale_ticks: 0,
                    fresh_frames: 30,
                    publish_errors: 0,
                    phases: (0..10)
                        .map(|i| TickPhases {
                            receive_ns: 3_000 + i * 100,
                            compose_ns: 4_000,
                            loan_ns: 1_000,
                            send_ns: 2_000,
                            notify_ns: 5_000,
                        })
                        .collect(),
                },
                probes: vec![CpuProbe {
                    cpu: 0,
                    fifo: true,
                    pinned: true,
                    window_ns: (0, 500_000_000),
                    wakes: 500,
                    stall_count: 1,
                    stalls: vec![Stall {
                        cpu: 0,
                        from_ns: 200_000_000,
                        to_ns: 229_000_000,
                    }],
                    stalled_ns: 29_000_000,
                    max_lateness_ns: 29_000_000,
                }],
                hog: vec![],
                memory_locked: true,
                steal_ms: Some(10.0),
                feed_ok: true,
            }),
            in_process_steps_per_s: Some(12_345.0),
            ..BenchData::default()
        }
    }

    #[test]
    fn json_has_exactly_the_issue_sections_with_unmeasured_ones_null() {
        let json = serde_json::to_value(BenchReport::from_data(&data())).unwrap();
        let keys: Vec<&str> = json
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut expected = vec![
            "machine",
            "transport",
            "transport_by_size",
            "module_reaction",
            "end_to_end",
            "composer_tick",
            "deadline_misses",
            "throughput",
            "restart_ms",
            "restart_loaded_ms",
            "failover_ms",
            "rss_kib",
            "allocations",
            "bridge",
        ];
        expected.sort_unstable();
        let mut keys = keys;
        keys.sort_unstable();
        assert_eq!(keys, expected);
        for unmeasured in [
            "module_reaction",
            "end_to_end",
            "restart_ms",
            "restart_loaded_ms",
            "failover_ms",
            "rss_kib",
            "allocations",
            "bridge",
        ] {
            assert!(json[unmeasured].is_null(), "{unmeasured}");
        }
        assert!(json["throughput"]["lockstep_ticks_per_s"].is_null());
        assert_eq!(json["throughput"]["in_process_steps_per_s"], 12_345.0);
        let cell = &json["transport"]["iceoryx2_two_cores"];
        for key in ["p50_us", "p99_us", "p999_us", "max_us", "samples"] {
            assert!(cell[key].is_number(), "{key}");
        }
        assert_eq!(cell["samples"], 3);
    }

    #[test]
    fn the_stalled_tick_is_a_machine_miss_in_every_rendering() {
        let data = data();
        let report = BenchReport::from_data(&data);
        assert_eq!(
            report.deadline_misses,
            Some(DeadlineMisses {
                ticks: 10,
                total: 1,
                machine: 1,
                own: 0
            })
        );
        let json = serde_json::to_value(&report).unwrap();
        for key in ["ticks", "total", "machine", "own"] {
            assert!(json["deadline_misses"][key].is_number(), "{key}");
        }
        let text = render_text(&report, &data);
        assert!(text.contains("1 of 10 ticks: 1 machine, 0 own"), "{text}");
        assert!(text.contains(&format!("module reaction{}", " ".repeat(19))));
        assert!(text.contains(NOT_MEASURED));
        let markdown = render_markdown(&report, &data, &[]);
        assert!(
            markdown.contains("| 4 | 1 | 30.0 | 50.0 | 29.0 | machine |"),
            "{markdown}"
        );
    }

    fn filled() -> BenchData {
        use crate::end_to_end::EndToEndSamples;
        use crate::lockstep::LockstepRun;
        use crate::reaction::ModuleSamples;
        use crate::restart::RestartSample;
        use crate::rss::{MemoryStatus, ProcessMemory};
        let lockstep_run = |setting, scenario: &str, steps: u64, rate: f64| LockstepRun {
            setting,
            scenario: scenario.to_owned(),
            steps,
            // 0.1 s of start and stop, then `rate` ticks/s.
            wall_s: 0.1 + steps as f64 / rate,
            reached_goal: true,
            trajectory_hash: scenario.to_owned(),
            voluntary_switches: steps * 5,
            involuntary_switches: steps,
            cpu_s: steps as f64 * 1e-4,
        };
        let kill = |frame_ms: u64| RestartSample {
            module: "avoid".to_owned(),
            reaped_ns: 1_000_000,
            cleaned_ns: 10_000_000,
            spawned_ns: 11_000_000,
            ready_ns: Some((frame_ms - 2) * 1_000_000),
            frame_ns: frame_ms * 1_000_000,
            nodes_removed: 1,
        };
        BenchData {
            reaction: Some(ReactionRun {
                period_ns: 5_000_000,
                frames: 3,
                modules: vec![ModuleSamples {
                    module: "avoid".to_owned(),
                    published_ns: vec![60_000, 82_000, 90_000],
                    received_ns: vec![100_000, 164_000, 170_000],
                    missed: 1,
                    work_ns: vec![500, 600, 700],
                }],
                paced_floor_one_way_ns: vec![30_000, 41_000, 50_000],
                steal_ms: Some(0.0),
            }),
            end_to_end: Some(EndToEndRun {
                frames: 4,
                loaded: true,
                settings: vec![
                    EndToEndSamples {
                        key: "fixed_offset_25ms".to_owned(),
                        latency_ns: vec![25_100_000, 25_200_000, 25_300_000, 26_000_000],
                        missing: 0,
                        cpu_ns: [
                            ("composer".to_owned(), 80_000),
                            ("avoid".to_owned(), 200_000),
                        ]
                        .into(),
                        steal_ms: Some(1.0),
                    },
                    EndToEndSamples {
                        key: "on_answers_10ms_modules_fifo70".to_owned(),
                        latency_ns: vec![300_000, 400_000, 500_000, 2_600_000],
                        missing: 1,
                        cpu_ns: [("composer".to_owned(), 40_000)].into(),
                        steal_ms: Some(1.0),
                    },
                ],
            }),
            lockstep: Some(LockstepThroughput {
                scenario: "corridor".to_owned(),
                runs: vec![
                    lockstep_run(Setting::Spin, "corridor", 2_500, 5_000.0),
                    lockstep_run(Setting::Spin, "small", 250, 5_000.0),
                    lockstep_run(Setting::Block, "corridor", 2_500, 2_500.0),
                    lockstep_run(Setting::Block, "small", 250, 2_500.0),
                ],
                steal_ms: Some(0.0),
            }),
            restart: Some(RestartRun {
                samples: vec![kill(40), kill(60), kill(90)],
                period_ns: 5_000_000,
                steal_ms: None,
            }),
            restart_loaded: Some(RestartRun {
                samples: vec![kill(70), kill(95)],
                period_ns: 5_000_000,
                steal_ms: None,
            }),
            bridge: Some(crate::bridge::BridgeRun {
                local_ns: vec![4_000, 5_000, 6_000],
                local_lost: 0,
                bridge_ns: vec![90_000, 100_000, 300_000],
                bridge_lost: 1,
                rates: vec![
                    crate::bridge::RateStep {
                        target_per_s: 1_000,
                        sent: 1_000,
                        received: 1_000,
                        seconds: 1.0,
                    },
                    crate::bridge::RateStep {
                        target_per_s: 2_000,
                        sent: 4_000,
                        received: 3_000,
                        seconds: 2.0,
                    },
                ],
                steal_ms: Some(3.0),
            }),
            rss: Some(RssRun {
                scenario: "corridor".to_owned(),
                processes: vec![ProcessMemory {
                    name: "driver".to_owned(),
                    pid: 7,
                    peak: MemoryStatus {
                        vm_rss_kib: 9_000,
                        rss_anon_kib: 3_000,
                        ..MemoryStatus::default()
                    },
                    samples: 10,
                }],
                rounds: 10,
            }),
            allocations: Some(vec![AllocationRun {
                mode: "lockstep",
                scenario: "corridor".to_owned(),
                processes: vec![
                    crate::alloc::ProcessAllocations {
                        name: "driver".to_owned(),
                        role: "driver".to_owned(),
                        ticks: 2_501,
                        loop_ticks: 2_500,
                        loop_allocations: Some(0),
                    },
                    crate::alloc::ProcessAllocations {
                        name: "recorder".to_owned(),
                        role: "recorder".to_owned(),
                        ticks: 11,
                        loop_ticks: 10,
                        loop_allocations: Some(250),
                    },
                    crate::alloc::ProcessAllocations {
                        name: "mine".to_owned(),
                        role: "module".to_owned(),
                        ticks: 11,
                        loop_ticks: 10,
                        loop_allocations: None,
                    },
                ],
            }]),
            failover: Some(crate::failover::FailoverRun {
                failover_ms: vec![4.0, 1.0, 2.0],
                standby_run_restarts: 1,
                restart_ms: vec![90.0, 50.0],
                steal_ms: Some(3.0),
            }),
            ..data()
        }
    }

    #[test]
    fn the_tick_breakdown_is_reported_per_phase_in_every_rendering() {
        let data = data();
        let report = BenchReport::from_data(&data);
        let breakdown = report.composer_tick.as_ref().unwrap().breakdown.unwrap();
        assert_eq!(breakdown.notify.p50_us, 5.0);
        assert_eq!(breakdown.receive.max_us, 3.9);
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(json["composer_tick"]["breakdown"]["compose"]["p99_us"], 4.0);
        let text = render_text(&report, &data);
        assert!(text.contains("  of which loan"), "{text}");
        let markdown = render_markdown(&report, &data, &[]);
        assert!(
            markdown.contains("| composer tick work, of which send | 2.0 | 2.0 |"),
            "{markdown}"
        );
    }

    #[test]
    fn allocations_are_reported_per_run_and_process_as_counted() {
        let data = filled();
        let report = BenchReport::from_data(&data);
        let json = serde_json::to_value(&report).unwrap();
        let run = &json["allocations"]["runs"]["lockstep_corridor"];
        assert_eq!(run["driver"]["loop_allocations"], 0);
        assert_eq!(run["driver"]["per_tick"], 0.0);
        assert_eq!(run["recorder"]["per_tick"], 25.0);
        assert!(run["mine"]["loop_allocations"].is_null());
        let text = render_text(&report, &data);
        assert!(
            text.contains(
                "lockstep_corridor: driver 0 over 2500 ticks (0.000/tick), mine not counted, \
                 recorder 250 over 10 ticks (25.000/tick)"
            ),
            "{text}"
        );
    }

    #[test]
    fn module_reaction_is_set_beside_the_floor_one_way_and_round_trip() {
        let report = BenchReport::from_data(&filled());
        let section = report.module_reaction.unwrap();
        let avoid = &section.modules["avoid"];
        assert_eq!(avoid.published.p50_us, 82.0);
        assert_eq!(avoid.received.p50_us, 164.0);
        assert_eq!(avoid.work.map(|w| w.p50_us), Some(0.6));
        assert_eq!(avoid.missed, 1);
        // No unpinned cell in the data: the two-core one is the floor (p50 41 µs).
        let floor = section.floor.unwrap();
        assert_eq!(floor.cell, "iceoryx2_two_cores");
        assert_eq!(floor.round_trip_p50_us, 82.0);
        assert_eq!(floor.published_p50_ratio, 2.0);
        assert_eq!(floor.received_p50_ratio, 2.0);
        let paced = section.paced_comparison.unwrap();
        assert_eq!(paced.cell, "iceoryx2_unpinned_paced_5ms");
        assert_eq!(paced.published_p50_ratio, 2.0);
    }

    #[test]
    fn end_to_end_sets_composing_on_answers_beside_the_fixed_offset() {
        let data = filled();
        let report = BenchReport::from_data(&data);
        let section = report.end_to_end.as_ref().unwrap();
        let old = &section.settings["fixed_offset_25ms"];
        let new = &section.settings["on_answers_10ms_modules_fifo70"];
        assert_eq!(old.latency.stats.p50_us, 25_200.0);
        assert_eq!(new.latency.stats.p50_us, 400.0);
        assert_eq!(new.latency.stats.p99_us, 2_600.0);
        assert_eq!((old.missing, new.missing), (0, 1));
        assert_eq!(section.p99_ratio, Some(2_600.0 / 26_000.0));
        // CPU over the 4 measured frames, per frame.
        assert_eq!(old.cpu_per_tick_us["composer"], 20.0);
        assert_eq!(old.cpu_per_tick_us["avoid"], 50.0);
        assert_eq!(new.cpu_per_tick_us["composer"], 10.0);
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(
            json["end_to_end"]["settings"]["on_answers_10ms_modules_fifo70"]["missing"],
            1
        );
        let text = render_text(&report, &data);
        for expected in [
            "end to end on answers 10ms modules fifo70",
            "end to end fixed offset 25ms",
            "(the former launch) = 0.100",
            "on_answers_10ms_modules_fifo70 1",
            "CPU per tick: avoid 50.0 µs, composer 20.0 µs",
            "CPU per tick: composer 10.0 µs",
        ] {
            assert!(text.contains(expected), "{expected:?} missing from\n{text}");
        }
    }

    #[test]
    fn throughput_restart_and_memory_figures_come_from_their_runs() {
        let data = filled();
        let report = BenchReport::from_data(&data);
        let failover = report.failover_ms.unwrap();
        assert_eq!(
            (failover.p50, failover.max, failover.samples),
            (2.0, 4.0, 3)
        );
        assert_eq!(failover.restart_max, Some(90.0));
        assert_eq!(
            (failover.restart_samples, failover.standby_run_restarts),
            (2, 1)
        );
        assert_eq!(report.restart_loaded_ms.unwrap().max, 95.0);
        let bridge = report.bridge.clone().unwrap();
        assert_eq!(bridge.local_hop.p50_us, 5.0);
        assert_eq!(bridge.bridge_hop.p50_us, 100.0);
        assert_eq!(bridge.bridge_hop.max_us, 300.0);
        assert_eq!(bridge.p50_ratio, 20.0);
        assert_eq!(bridge.sustained_per_s, Some(1_000.0));
        assert_eq!(
            (
                bridge.rates[1].offered_per_s,
                bridge.rates[1].delivered_per_s
            ),
            (2_000.0, 1_500.0)
        );
        let text = render_text(&report, &data);
        assert!(
            text.contains(
                "p50 100.0 µs, 20.0 times the local hop's 5.0 µs; 1 of 4 paced frames lost (0 on the \
                 local hop); frames/s offered → delivered: 1000 → 1000, 2000 → 1500; sustained \
                 (99 % delivered) up to 1000 frames/s"
            ),
            "{text}"
        );
        let t = &report.throughput;
        let startup_free = t.lockstep_startup_free_ticks_per_s.unwrap();
        assert!((startup_free - 5_000.0).abs() < 1e-6, "{startup_free}");
        assert!((t.lockstep_startup_s.unwrap() - 0.1).abs() < 1e-9);
        assert!((t.lockstep_ticks_per_s.unwrap() - 2_500.0 / 0.6).abs() < 1e-6);
        assert_eq!(t.lockstep_runs, Some(1));
        let block = &t.lockstep_settings["block"];
        assert!((block.ticks_per_s - 2_500.0 / 1.1).abs() < 1e-6);
        assert!((block.startup_free_ticks_per_s.unwrap() - 2_500.0).abs() < 1e-6);
        assert_eq!(block.voluntary_switches_per_tick, 5.0);
        assert!((t.lockstep_spin_over_block.unwrap() - 1.1 / 0.6).abs() < 1e-9);
        assert_eq!(t.lockstep_same_hash, Some(true));
        let restart = report.restart_ms.unwrap();
        assert_eq!((restart.p50, restart.max, restart.samples), (60.0, 90.0, 3));
        assert_eq!(restart.ready_max, Some(88.0));
        assert_eq!(restart.cleaned_p50, 10.0);
        assert_eq!(report.rss_kib.as_ref().unwrap()["driver"], 9_000);
        let json = serde_json::to_value(&report).unwrap();
        for measured in ["module_reaction", "restart_ms", "rss_kib"] {
            assert!(!json[measured].is_null(), "{measured}");
        }
        let text = render_text(&report, &data);
        for expected in [
            "module reaction avoid published",
            "module work avoid (step alone)",
            "iceoryx2 floor paced 5 ms",
            "start-up-free 5000 ticks/s with 100 ms of start and stop",
            "lockstep block (spin 0 µs before blocking): whole run 2273 ticks/s over 1 runs",
            "lockstep spin / block, whole run: 1.83x; same trajectory hash in every run: yes",
            "p50 60.0 ms, max 90.0 ms, 3 kills",
            "received, every CPU loaded): p50 70.0 ms, max 95.0 ms, 2 kills",
            "p50 2.00 ms, max 4.00 ms, 3 takeovers (1 kills",
            "driver 9000 KiB (anon 3000)",
            "unanswered: avoid 1",
        ] {
            assert!(text.contains(expected), "{expected:?} missing from\n{text}");
        }
        assert!(!text.contains(NOT_MEASURED), "{text}");
    }

    #[test]
    fn transport_by_size_compares_iceoryx2_with_the_socket_per_size_and_placement() {
        use crate::transport::Placement;
        let cell = |transport, one_way_ns: Vec<u64>, wall_s| SizeCell {
            transport,
            size: 65_536,
            placement: Placement::TwoCores,
            one_way_ns,
            wall_s,
            steal_ms: None,
        };
        let data = BenchData {
            transport_size: vec![
                cell(SizedTransport::Iceoryx2, vec![10_000, 10_000, 12_000], 0.06),
                cell(
                    SizedTransport::UnixSocket,
                    vec![40_000, 40_000, 41_000],
                    0.24,
                ),
            ],
            ..BenchData::default()
        };
        let report = BenchReport::from_data(&data);
        let section = report.transport_by_size.as_ref().unwrap();
        assert_eq!(
            section.p50_ratio_iceoryx2_over_socket["65536_two_cores"],
            0.25
        );
        assert_eq!(
            section.throughput_ratio_iceoryx2_over_socket["65536_two_cores"],
            4.0
        );
        // 2 × 64 KiB × 3 round trips in 0.06 s.
        let ice = &section.cells["iceoryx2_65536_two_cores"];
        assert!((ice.throughput_mb_s - 2.0 * 65_536.0 * 3.0 / 0.06 / 1e6).abs() < 1e-9);
        let text = render_text(&report, &data);
        assert!(
            text.contains("size 65536_two_cores: iceoryx2 / unix socket p50 latency 0.25"),
            "{text}"
        );
        assert_eq!(
            BenchReport::from_data(&BenchData::default()).transport_by_size,
            None
        );
    }

    #[test]
    fn markdown_links_every_plot() {
        let data = data();
        let plots = [PlotFile {
            title: "Lateness".to_owned(),
            file: "lateness.svg".to_owned(),
        }];
        let markdown = render_markdown(&BenchReport::from_data(&data), &data, &plots);
        assert!(markdown.contains("![Lateness](lateness.svg)"));
    }
}
