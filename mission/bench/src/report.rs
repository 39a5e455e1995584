//! The benchmark's results: the JSON object of `pfnav bench --json` ([`BenchReport`], built from
//! the raw measurements in [`BenchData`]), the human table, and the Markdown report of `--out`.
//!
//! A section that was not measured (it failed, or the machine refused it) is `None`: `null` in
//! JSON, "not measured in this run" in text. Never a guess. Pure: data in, strings out.

// The sections of the JSON object and how each is made; the text table; the Markdown report.
mod markdown;
mod ros2;
#[cfg(test)]
pub(crate) use ros2::tests as ros2_tests;
mod scaling;
#[cfg(test)]
pub(crate) use scaling::tests as scaling_tests;
mod sections;
mod text;

pub use markdown::{PlotFile, render_markdown};
pub use ros2::Ros2Section;
pub use scaling::{RatePointSection, ScalingPointSection, ScalingSection};
pub use sections::{
    AllocationsSection, BridgeRate, BridgeSection, ComposerTickSection, EndToEndSection,
    EndToEndSetting, FLOOR_CELLS, FailoverSection, FloorComparison, LockstepSettingSection,
    MeasuredLatency, ModuleReaction, ProcessAllocationFigures, ReactionSection, RestartSection,
    SizeCellSection, StallSummary, ThroughputSection, TickBreakdown, TransportSection,
    TransportSizeSection, cell_key, floor_comparison, size_cell_key,
};
pub use text::render_text;

use sections::{
    allocations_section, bridge_section, composer_section, end_to_end_section, failover_section,
    reaction_section, restart_section, transport_size_section,
};

use super::alloc::AllocationRun;
use super::end_to_end::EndToEndRun;
use super::lockstep::{LockstepThroughput, Setting};
use super::machine::Machine;
use super::reaction::ReactionRun;
use super::restart::RestartRun;
use super::rss::RssRun;
use super::stats::LatencyStats;
use super::tick::{ComposerTickRun, DeadlineMisses};
use super::transport::{FRAME_BYTES, TransportCell};
use super::transport_size::SizeCell;
use serde::Serialize;
use std::collections::BTreeMap;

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
    /// End to end and CPU per tick against the number of module processes, if measured.
    pub scaling: Option<super::scaling::ScalingRun>,
    /// Real-time runs without and with the ROS 2 bridge, if measured.
    pub ros2: Option<super::ros2::Ros2Run>,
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
    /// End to end and CPU per tick against the number of module processes.
    pub scaling: Option<ScalingSection>,
    /// The ROS 2 bridge's cost: real-time runs without and with it.
    pub ros2: Option<Ros2Section>,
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
            scaling: data.scaling.as_ref().and_then(scaling::scaling_section),
            ros2: data.ros2.as_ref().and_then(ros2::ros2_section),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gap::{CpuProbe, Stall};
    use crate::tick::{LoopRun, TickPhases, TickRecord};
    use crate::transport::{Placement, Transport};
    use crate::transport_size::SizedTransport;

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
    fn json_has_exactly_the_report_sections_with_unmeasured_ones_null() {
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
            "scaling",
            "ros2",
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
            "scaling",
            "ros2",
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
                    EndToEndSamples {
                        key: "on_answers_10ms_unprivileged".to_owned(),
                        latency_ns: vec![300_000, 400_000, 500_000, 5_200_000],
                        missing: 0,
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
            scaling: Some(scaling_tests::run(1_500)),
            ros2: Some(ros2_tests::run()),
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
        // Every process under the normal scheduler, beside the built-in launch's FIFO.
        assert_eq!(section.unprivileged_over_fifo, Some(2.0));
        assert_eq!(section.unprivileged_meets_target, Some(false));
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
            "scaling 32 modules",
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
