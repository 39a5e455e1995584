//! The sections of the report, as `pfnav bench --json` prints them (each a serde object), and
//! how each is made from its raw run: figures from samples, keys of the transport cells, ratios
//! between cells. A section that cannot be made (no samples) is `None`.

use super::{ALLOCATIONS_METHOD, PUBLISH_PATH};
use crate::alloc::AllocationRun;
use crate::end_to_end::{ComposeSetting, EndToEndRun};
use crate::gap::CpuProbe;
use crate::reaction::ReactionRun;
use crate::restart::RestartRun;
use crate::stats::LatencyStats;
use crate::tick::{ComposerTickRun, DEADLINE_BUDGET_NS};
use crate::transport::TransportCell;
use crate::transport_size::{SizeCell, SizedTransport};
use serde::Serialize;
use std::collections::BTreeMap;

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

pub(super) fn allocations_section(runs: &[AllocationRun]) -> AllocationsSection {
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

pub(super) fn transport_size_section(cells: &[SizeCell]) -> Option<TransportSizeSection> {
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

/// The composer tick's work by phase ([`crate::tick::TickPhases`]), each over every tick.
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
    fn of(phases: &[crate::tick::TickPhases]) -> Option<Self> {
        let stats = |pick: fn(&crate::tick::TickPhases) -> u64| {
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
    pub(super) fn cpu_line(&self) -> String {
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
    /// the normal scheduler), `on_answers_10ms_modules_fifo70` (as the built-in launch runs
    /// them) and `on_answers_10ms_unprivileged` (every process under the normal scheduler).
    pub settings: BTreeMap<String, EndToEndSetting>,
    /// p99 of the built-in launch's way (on answers, modules at SCHED_FIFO 70) over p99 of the
    /// former way (fixed offset, modules under the normal scheduler); lower is better.
    pub p99_ratio: Option<f64>,
    /// p99 of the unprivileged setting over the built-in launch's, same run.
    pub unprivileged_over_fifo: Option<f64>,
    /// The target without privileges: its p99 under this, µs.
    pub unprivileged_target_p99_us: f64,
    /// Whether the unprivileged setting's p99 is under it; null if it was not measured.
    pub unprivileged_meets_target: Option<bool>,
}

/// The target of every process under the normal scheduler, both CPUs loaded: e2e p99, µs.
pub const UNPRIVILEGED_TARGET_P99_US: f64 = 1_000.0;

pub(super) fn end_to_end_section(run: &EndToEndRun) -> EndToEndSection {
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
    let [former, _, default, unprivileged] = ComposeSetting::COMPARED;
    let p99 =
        |setting: ComposeSetting| settings.get(&setting.key()).map(|s| s.latency.stats.p99_us);
    let ratio = |new: Option<f64>, old: Option<f64>| match (new, old) {
        (Some(new), Some(old)) if old > 0.0 => Some(new / old),
        _ => None,
    };
    EndToEndSection {
        frames: run.frames,
        loaded: run.loaded,
        p99_ratio: ratio(p99(default), p99(former)),
        unprivileged_over_fifo: ratio(p99(unprivileged), p99(default)),
        unprivileged_target_p99_us: UNPRIVILEGED_TARGET_P99_US,
        unprivileged_meets_target: p99(unprivileged).map(|p99| p99 < UNPRIVILEGED_TARGET_P99_US),
        settings,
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

pub(super) fn failover_section(run: &crate::failover::FailoverRun) -> Option<FailoverSection> {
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

pub(super) fn restart_section(run: &RestartRun) -> Option<RestartSection> {
    let stats = LatencyStats::from_ns(&run.restart_ns())?;
    let ready = LatencyStats::from_ns(&run.ready_ns());
    let phase = |pick: fn(&crate::restart::RestartSample) -> u64| {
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

pub(super) fn bridge_section(run: &crate::bridge::BridgeRun) -> Option<BridgeSection> {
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

pub(super) fn reaction_section(
    run: &ReactionRun,
    transport: Option<&TransportSection>,
) -> ReactionSection {
    let modules: BTreeMap<String, ModuleReaction> = crate::reaction::module_stats(run)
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

pub(super) fn composer_section(run: &ComposerTickRun) -> Option<ComposerTickSection> {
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
