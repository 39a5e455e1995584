//! `pfnav bench`: measurements of the runtime on this machine, each printed with p50, p99, p99.9,
//! max and its sample count, beside the steal the VM reported meanwhile.
//!
//! Sections of this build: the transport floor ([`transport`]: iceoryx2 against a Unix socket,
//! one core and two), the composer tick under a CPU hog with the machine's own stalls measured
//! alongside ([`tick`], [`gap`], [`hog`]), the in-process engine's throughput ([`throughput`]),
//! and the composer's allocations per tick (a figure of `mission/tests/bench_alloc.rs`, see
//! [`report::ALLOCATIONS_PER_TICK`]). Module reaction, lockstep throughput, restart time and
//! per-process RSS need the full process set; their fields in [`report::BenchData`] stay `None`
//! and every rendering says "not measured in this build".
//!
//! The benchmark spawns its own binary as the peer process (`pfnav bench-peer`, [`peer`]).

pub mod gap;
pub mod hog;
pub mod peer;
pub mod plot;
pub mod report;
pub mod stats;
pub mod steal;
pub mod throughput;
pub mod tick;
pub mod transport;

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
}

impl BenchOptions {
    /// `--quick`: well under a minute.
    pub const QUICK: Self = Self {
        round_trips: 2_000,
        ticks: 200,
        in_process_runs: 2,
    };
    /// The full benchmark: 2,400 ticks are two minutes of composer loop.
    pub const FULL: Self = Self {
        round_trips: 20_000,
        ticks: 2_400,
        in_process_runs: 5,
    };
}

/// The scenario of the throughput figures.
pub const SCENARIO: &str = "corridor";

/// Runs every section of this build, with `program` (normally `std::env::current_exe()`) as the
/// peer, and progress lines on stderr. A section that fails is reported on stderr and left out
/// (`None`), so one refused measurement does not cost the others.
pub fn run_all(options: BenchOptions, program: &Path) -> BenchData {
    let mut data = BenchData::default();
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let placements: &[Placement] = if cpus >= 2 {
        &[Placement::OneCore, Placement::TwoCores]
    } else {
        eprintln!("bench: one CPU only: the two-core cells are left out");
        &[Placement::OneCore]
    };
    for transport in [Transport::Iceoryx2, Transport::UnixSocket] {
        for &placement in placements {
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
    eprintln!(
        "bench: composer tick: {} ticks of 50 ms ({:.0} s) under a CPU hog, gap probe on {cpus} \
         CPUs ...",
        options.ticks,
        options.ticks as f64 * 0.05
    );
    match tick::measure(program, options.ticks) {
        Ok(run) => data.composer_tick = Some(run),
        Err(error) => eprintln!("bench: composer tick failed: {error:#}"),
    }
    eprintln!(
        "bench: in-process engine: {} runs of {SCENARIO} ...",
        options.in_process_runs
    );
    let window = steal::StealWindow::open();
    let throughput = crate::scenario::load(SCENARIO)
        .map_err(anyhow::Error::from)
        .and_then(|scenario| throughput::in_process(&scenario, options.in_process_runs));
    match throughput {
        Ok(figures) => {
            data.in_process_steps_per_s = Some(figures.steps_per_s());
            data.in_process_steal_ms = window.steal_ms();
        }
        Err(error) => eprintln!("bench: in-process throughput failed: {error:#}"),
    }
    data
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
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        written.push(path);
        Ok(())
    };
    for cell in &data.transport {
        let key = report::cell_key(cell);
        let title = format!(
            "{} {}: one-way latency of a {}-byte frame",
            cell.transport.name(),
            cell.placement.name().replace('_', " "),
            transport::FRAME_BYTES
        );
        match plot::histogram_svg(&title, &cell.one_way_ns) {
            Ok(svg) => {
                let file = format!("transport_{key}.svg");
                write(&file, &svg)?;
                plots.push(PlotFile { title, file });
            }
            Err(error) => eprintln!("bench: no plot for {key}: {error}"),
        }
    }
    if let Some(run) = &data.composer_tick {
        match plot::lateness_svg(run, tick::COMPOSER_CPU) {
            Ok(svg) => {
                let file = "composer_lateness.svg".to_owned();
                write(&file, &svg)?;
                plots.push(PlotFile {
                    title: "Composer wake-up lateness and the machine's stalls".to_owned(),
                    file,
                });
            }
            Err(error) => eprintln!("bench: no lateness plot: {error}"),
        }
    }
    write("report.md", &report::render_markdown(report, data, &plots))?;
    Ok(written)
}
