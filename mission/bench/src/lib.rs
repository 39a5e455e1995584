//! `pfnav bench`: measurements of the runtime on this machine, each printed with p50, p99, p99.9,
//! max and its sample count, beside the steal the VM reported meanwhile. It measures the runtime's
//! own code (the process roles, the supervisor, `TickComposer`, iceoryx2 through `ipc`) as a run
//! uses it and changes nothing in it: no runtime crate depends on this one, and it adds no hook
//! to their real-time loops.
//!
//! Sections: the transport floor ([`transport`]: iceoryx2 against a Unix socket, one core, two
//! cores and unpinned), the real module processes' reaction to sensor frames (`reaction`,
//! through the driver-side `harness`), sensor frame to command through the module processes and
//! a composer process, fixed offset against composing on answers ([`end_to_end`]), the same
//! against the number of module processes, 1 to 32, and the tick rate, 20 to 1000 Hz
//! ([`scaling`]), the composer
//! tick under a CPU hog with the machine's own
//! stalls measured alongside ([`tick`], `gap`, `hog`), lockstep throughput of the full process
//! set (`lockstep`) beside the in-process engine's (`throughput`), restart after kill -9
//! (`restart`), resident memory per process of a run (`rss`), and the allocations per tick of
//! every process's loop, counted inside the processes of supervised runs ([`alloc`]), and the
//! ROS 2 bridge's cost: real-time runs without and with `--ros2` ([`ros2`]).
//!
//! The benchmark spawns its own binary as every peer: `pfnav bench-peer` ([`peer`]),
//! `pfnav node <role>` (the harness, the supervisor) and `pfnav run` (the RSS and ROS 2
//! sections).

pub mod alloc;
pub mod bridge;
mod cpu;
pub mod end_to_end;
mod failover;
mod gap;
mod harness;
mod hog;
mod lockstep;
mod machine;
pub mod peer;
mod per_cpu;
mod plot;
mod reaction;
pub mod report;
mod restart;
pub mod ros2;
pub mod rss;
pub mod scaling;
mod stats;
pub mod steal;
mod throughput;
pub mod tick;
pub mod transport;
pub mod transport_size;

use anyhow::Context as _;
use report::{BenchData, BenchReport, PlotFile};
use std::path::{Path, PathBuf};
use transport::{Placement, Transport};

/// How much to measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BenchOptions {
    /// Measured round trips per transport cell.
    pub round_trips: usize,
    /// Grid points of the composer-tick section (50 ms each).
    pub ticks: u64,
    /// In-process engine runs.
    pub in_process_runs: u32,
    /// Supervised lockstep runs of [`SCENARIO`] (and as many of the short scenario).
    pub lockstep_runs: u32,
    /// Measured sensor frames of the module-reaction section.
    pub reaction_frames: usize,
    /// Their period, in ns.
    pub reaction_period_ns: u64,
    /// Kills of the restart section.
    pub restart_kills: usize,
    /// Measured sensor frames (50 ms each) per composer setting of the end-to-end section.
    pub end_to_end_frames: usize,
    /// Paced frames over each hop of the bridge section.
    pub bridge_frames: u64,
    /// Measured sensor frames (50 ms each) per module count of the scaling section.
    pub scaling_frames: usize,
    /// Real-time runs of `small` per setting (without, with the ROS 2 bridge) of the ROS 2
    /// section.
    pub ros2_runs: u32,
}

impl BenchOptions {
    /// `--quick`: about a minute.
    pub const QUICK: Self = Self {
        round_trips: 2_000,
        ticks: 200,
        in_process_runs: 2,
        lockstep_runs: 3,
        reaction_frames: 1_000,
        reaction_period_ns: 5_000_000,
        restart_kills: 20,
        end_to_end_frames: 200,
        bridge_frames: 2_000,
        scaling_frames: 100,
        ros2_runs: 1,
    };
    /// The full benchmark: 2,400 ticks are two minutes of composer loop, and 2,400 sensor frames
    /// at the real 50 ms period two minutes of module reaction.
    pub const FULL: Self = Self {
        round_trips: 20_000,
        ticks: 2_400,
        in_process_runs: 5,
        lockstep_runs: 5,
        reaction_frames: 2_400,
        reaction_period_ns: 50_000_000,
        restart_kills: 50,
        end_to_end_frames: 2_400,
        bridge_frames: 10_000,
        scaling_frames: 600,
        ros2_runs: 4,
    };
}

/// A section of the benchmark, for `pfnav bench --only`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Section {
    /// The transport floor: iceoryx2 and a Unix socket, per placement.
    Transport,
    /// Transport by size: iceoryx2 (written and read in place) against a Unix socket at
    /// 568 B, 64 KiB and 1 MiB, one core and two cores.
    TransportSize,
    /// The module processes' reaction to sensor frames.
    Reaction,
    /// Sensor frame → command in the driver's hands, fixed offset against on answers, with the
    /// modules at FIFO and every process under the normal scheduler.
    EndToEnd,
    /// End to end and CPU per tick against the number of module processes (1, 3, 8, 16, 32)
    /// and against the tick rate (20, 100, 500, 1000 Hz with three modules).
    Scaling,
    /// The composer tick under load, with deadline misses.
    Tick,
    /// In-process and lockstep throughput.
    Throughput,
    /// Restart after kill -9 of a module.
    Restart,
    /// Resident memory per process.
    Rss,
    /// Allocations per tick of every process's loop, counted inside the processes.
    Allocations,
    /// The bridge hop between hosts (iceoryx2 → Zenoh over loopback → iceoryx2) beside the
    /// local hop, and the frames per second the bridge carries.
    Bridge,
    /// The ROS 2 bridge's cost: real-time runs of `small` without and with `--ros2` (CPU per
    /// tick, the composer's misses, /cmd_vel latency to a DDS subscriber).
    Ros2,
}

impl Section {
    /// Every section, in the order they run.
    pub const ALL: [Self; 12] = [
        Self::Transport,
        Self::TransportSize,
        Self::Reaction,
        Self::EndToEnd,
        Self::Scaling,
        Self::Tick,
        Self::Throughput,
        Self::Restart,
        Self::Rss,
        Self::Allocations,
        Self::Bridge,
        Self::Ros2,
    ];
}

/// The scenario of the throughput, reaction, restart and memory figures: the default one.
pub const SCENARIO: &str = "corridor";

/// Runs the `sections` asked for, with `program` (normally `std::env::current_exe()`) as the
/// peer and the process binary, and progress lines on stderr. A section that fails is reported
/// on stderr and left out (`None`), so one refused measurement does not cost the others.
pub fn run_all(options: BenchOptions, sections: &[Section], program: &Path) -> BenchData {
    let mut data = BenchData {
        machine: Some(machine::Machine::now()),
        ..BenchData::default()
    };
    let wanted = |section| sections.contains(&section);
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let placements: &[Placement] = if cpus >= 2 {
        &[Placement::OneCore, Placement::TwoCores, Placement::Unpinned]
    } else {
        eprintln!("bench: one CPU only: the two-core cells are left out");
        &[Placement::OneCore, Placement::Unpinned]
    };
    for transport in [Transport::Iceoryx2, Transport::UnixSocket] {
        for &placement in placements.iter().filter(|_| wanted(Section::Transport)) {
            eprintln!(
                "bench: transport {} {}: {} round trips ...",
                transport.name(),
                placement.name(),
                options.round_trips
            );
            match transport::measure_cell(program, transport, placement, options.round_trips) {
                Ok(cell) => data.transport.push(cell),
                Err(error) => eprintln!("bench: transport cell failed: {error:#}"),
            }
        }
    }
    if wanted(Section::TransportSize) {
        let placements = if cpus >= 2 {
            &[Placement::OneCore, Placement::TwoCores][..]
        } else {
            &[Placement::OneCore][..]
        };
        for &size in &transport_size::SIZES {
            let count = transport_size::round_trips_for(size, options.round_trips);
            for &placement in placements {
                for transport in transport_size::SizedTransport::ALL {
                    eprintln!(
                        "bench: transport by size {} {size} B {}: {count} round trips ...",
                        transport.name(),
                        placement.name(),
                    );
                    match transport_size::measure_size_cell(
                        program, transport, size, placement, count,
                    ) {
                        Ok(cell) => data.transport_size.push(cell),
                        Err(error) => eprintln!("bench: transport-size cell failed: {error:#}"),
                    }
                }
            }
        }
    }
    let scenario = match map::scenario::load(SCENARIO) {
        Ok(scenario) => Some(scenario),
        Err(error) => {
            eprintln!("bench: cannot load {SCENARIO}: {error}");
            None
        }
    };
    if let Some(scenario) = scenario.as_ref().filter(|_| wanted(Section::Reaction)) {
        eprintln!(
            "bench: module reaction: {} sensor frames of {SCENARIO} every {} ms to the three \
             module processes ...",
            options.reaction_frames,
            options.reaction_period_ns / 1_000_000
        );
        let reaction_options = reaction::ReactionOptions {
            frames: options.reaction_frames,
            period_ns: options.reaction_period_ns,
        };
        match reaction::measure(program, SCENARIO, scenario, reaction_options) {
            Ok(run) => data.reaction = Some(run),
            Err(error) => eprintln!("bench: module reaction failed: {error:#}"),
        }
    }
    if let Some(scenario) = scenario.as_ref().filter(|_| wanted(Section::EndToEnd)) {
        eprintln!(
            "bench: end to end: {} sensor frames of {SCENARIO} every 50 ms ({:.0} s) per composer \
             setting (fixed offset, on answers), every CPU loaded ...",
            options.end_to_end_frames,
            options.end_to_end_frames as f64 * 0.05
        );
        match end_to_end::measure(program, SCENARIO, scenario, options.end_to_end_frames) {
            Ok(run) => data.end_to_end = Some(run),
            Err(error) => eprintln!("bench: end to end failed: {error:#}"),
        }
    }
    if let Some(scenario) = scenario.as_ref().filter(|_| wanted(Section::Scaling)) {
        eprintln!(
            "bench: scaling: {} sensor frames of {SCENARIO} every 50 ms ({:.0} s) per module count \
             {:?}, then as long at {:?} Hz with three modules, on answers, every CPU loaded ...",
            options.scaling_frames,
            options.scaling_frames as f64 * 0.05,
            scaling::MODULE_COUNTS,
            scaling::RATES_HZ
        );
        match scaling::measure(program, SCENARIO, scenario, options.scaling_frames) {
            Ok(run) => data.scaling = Some(run),
            Err(error) => eprintln!("bench: scaling failed: {error:#}"),
        }
    }
    if wanted(Section::Tick) {
        eprintln!(
            "bench: composer tick: {} ticks of 50 ms ({:.0} s) under a CPU hog, gap probe on \
             {cpus} CPUs ...",
            options.ticks,
            options.ticks as f64 * 0.05
        );
        match tick::measure(program, options.ticks) {
            Ok(run) => data.composer_tick = Some(run),
            Err(error) => eprintln!("bench: composer tick failed: {error:#}"),
        }
    }
    if let Some(scenario) = scenario.as_ref().filter(|_| wanted(Section::Throughput)) {
        eprintln!(
            "bench: in-process engine: {} runs of {SCENARIO} ...",
            options.in_process_runs
        );
        let window = steal::StealWindow::open();
        match throughput::in_process(scenario, options.in_process_runs) {
            Ok(figures) => {
                data.in_process_steps_per_s = Some(figures.steps_per_s());
                data.in_process_steal_ms = window.steal_ms();
            }
            Err(error) => eprintln!("bench: in-process throughput failed: {error:#}"),
        }
    }
    if wanted(Section::Throughput) {
        eprintln!(
            "bench: lockstep process set: {} runs each of {SCENARIO} and {} ...",
            options.lockstep_runs,
            lockstep::SHORT_SCENARIO
        );
        match lockstep::measure(SCENARIO, options.lockstep_runs) {
            Ok(figures) => data.lockstep = Some(figures),
            Err(error) => eprintln!("bench: lockstep throughput failed: {error:#}"),
        }
    }
    if let Some(scenario) = scenario.as_ref().filter(|_| wanted(Section::Restart)) {
        eprintln!(
            "bench: restart: {} kills of a module process ...",
            options.restart_kills
        );
        match restart::measure(program, SCENARIO, scenario, options.restart_kills, false) {
            Ok(run) => data.restart = Some(run),
            Err(error) => eprintln!("bench: restart failed: {error:#}"),
        }
        eprintln!(
            "bench: restart: {} kills of a module process, every CPU loaded ...",
            options.restart_kills
        );
        match restart::measure(program, SCENARIO, scenario, options.restart_kills, true) {
            Ok(run) => data.restart_loaded = Some(run),
            Err(error) => eprintln!("bench: restart (loaded) failed: {error:#}"),
        }
        eprintln!(
            "bench: failover: supervised real-time runs of {SCENARIO} with {} kills, with and \
             without standbys, every CPU loaded ...",
            options.restart_kills
        );
        match failover::measure(SCENARIO, options.restart_kills) {
            Ok(run) => data.failover = Some(run),
            Err(error) => eprintln!("bench: failover failed: {error:#}"),
        }
    }
    if wanted(Section::Rss) {
        eprintln!("bench: resident memory of a lockstep run of {SCENARIO} ...");
        match rss::measure(program, SCENARIO) {
            Ok(run) => data.rss = Some(run),
            Err(error) => eprintln!("bench: rss failed: {error:#}"),
        }
    }
    if wanted(Section::Allocations) {
        eprintln!(
            "bench: allocations: a recorded lockstep run of {SCENARIO} and a recorded real-time \
             run of small, each process counting its own ..."
        );
        match alloc::measure() {
            Ok(runs) => data.allocations = Some(runs),
            Err(error) => eprintln!("bench: allocations failed: {error:#}"),
        }
    }
    if wanted(Section::Bridge) {
        eprintln!(
            "bench: bridge: {} paced sensor frames over the local hop and over two bridges \
             linked by Zenoh on 127.0.0.1, then {:?} frames/s for {} s each ...",
            options.bridge_frames,
            bridge::RATES,
            bridge::STEP.as_secs()
        );
        match bridge::measure(program, options.bridge_frames) {
            Ok(run) => data.bridge = Some(run),
            Err(error) => eprintln!("bench: bridge failed: {error:#}"),
        }
    }
    if wanted(Section::Ros2) {
        eprintln!(
            "bench: ros2: {} real-time run(s) of {} each without and with --ros2 (ticks {}-{} \
             measured), /cmd_vel heard over DDS ...",
            options.ros2_runs,
            ros2::SCENARIO,
            ros2::WARMUP_TICKS,
            ros2::WINDOW_END_TICK
        );
        match ros2::measure(program, options.ros2_runs) {
            Ok(run) => data.ros2 = Some(run),
            Err(error) => eprintln!("bench: ros2 failed: {error:#}"),
        }
    }
    if let Some(machine) = &mut data.machine {
        machine.load_at_end = machine::load_now();
    }
    data
}

/// Writes `bytes` to `path` whole or not at all: into a temporary file beside it, synced, then
/// renamed over it, so that a bench stopped half way leaves the last report's files whole. The
/// file is readable by all (0644), as a report is meant to be shared.
fn write_whole(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    use std::os::unix::fs::PermissionsExt;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut file = tempfile::Builder::new()
        .prefix(".pfnav-bench.")
        .tempfile_in(dir)?;
    file.write_all(bytes)?;
    file.as_file()
        .set_permissions(std::fs::Permissions::from_mode(0o644))?;
    file.as_file().sync_all()?;
    file.persist(path).map_err(|error| error.error)?;
    Ok(())
}

/// Writes `report.md` and its SVG plots into `dir` (created if missing); returns the files
/// written.
pub fn write_out(
    dir: &Path,
    report: &BenchReport,
    data: &BenchData,
) -> anyhow::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut plots = Vec::new();
    let mut written = Vec::new();
    let mut write = |name: &str, text: &str| -> anyhow::Result<()> {
        let path = dir.join(name);
        write_whole(&path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
        Ok(())
    };
    // A plot drawn is written as `file` and listed under `title`; one that cannot be drawn is
    // told on stderr and left out.
    let mut keep_plot = |title: String, file: String, svg: Result<String, plot::PlotError>| {
        match svg {
            Ok(svg) => {
                write(&file, &svg)?;
                plots.push(PlotFile { title, file });
            }
            Err(error) => eprintln!("bench: no plot {file}: {error}"),
        }
        anyhow::Ok(())
    };
    for cell in &data.transport {
        let key = report::cell_key(cell);
        let title = format!(
            "{} {}: one-way latency of a {}-byte frame",
            cell.transport.name(),
            cell.placement.name().replace('_', " "),
            transport::FRAME_BYTES
        );
        let svg = plot::histogram_svg(&title, &cell.one_way_ns);
        keep_plot(title, format!("transport_{key}.svg"), svg)?;
    }
    if let Some(run) = &data.reaction {
        for module in &run.modules {
            let title = format!(
                "module reaction {}: sensor frame published → its frame received, every {} ms",
                module.module,
                run.period_ns / 1_000_000
            );
            let svg = plot::histogram_svg(&title, &module.received_ns);
            keep_plot(title, format!("reaction_{}.svg", module.module), svg)?;
        }
    }
    if let Some(run) = &data.composer_tick {
        keep_plot(
            "Composer wake-up lateness and the machine's stalls".to_owned(),
            "composer_lateness.svg".to_owned(),
            plot::lateness_svg(run, tick::COMPOSER_CPU),
        )?;
    }
    if let Some(section) = &report.scaling {
        keep_plot(
            "End to end p50/p99 and CPU per tick against the module count".to_owned(),
            "scaling.svg".to_owned(),
            plot::scaling_svg(section),
        )?;
        keep_plot(
            "End to end p50/p99 and CPU per tick against the tick rate".to_owned(),
            "scaling-rate.svg".to_owned(),
            plot::scaling_rate_svg(section),
        )?;
    }
    write("report.md", &report::render_markdown(report, data, &plots))?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn a_report_file_is_replaced_whole_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("report.md");
        write_whole(&path, b"first report").unwrap();
        write_whole(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644);
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["report.md"]);
    }

    #[test]
    fn the_report_lists_the_plots_written_beside_it_and_leaves_out_those_not_drawn() {
        let data = BenchData {
            scaling: Some(report::scaling_tests::run(1_500)),
            ..BenchData::default()
        };
        let report = BenchReport::from_data(&data);
        let dir = tempfile::tempdir().unwrap();
        let written = write_out(dir.path(), &report, &data).unwrap();
        let mut names: Vec<String> = (written.iter())
            .map(|path| path.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        names.sort();
        // No composer tick, transport or reaction was measured: only the scaling plots.
        assert_eq!(names, ["report.md", "scaling-rate.svg", "scaling.svg"]);
        let markdown = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
        for file in ["scaling.svg", "scaling-rate.svg"] {
            assert!(markdown.contains(file), "{file} not in\n{markdown}");
        }
        assert!(!markdown.contains("composer_lateness.svg"), "{markdown}");
    }
}
