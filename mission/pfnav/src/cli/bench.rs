//! `pfnav bench`: the benchmark of the runtime on this machine (see [`bench`]), and the
//! hidden `pfnav bench-peer`, the peer process a measurement spawns.

use anyhow::Context as _;
use bench::peer::{PeerRole, parent_alive, start_peer};
use bench::report::{BenchReport, render_text};
use bench::{BenchOptions, Section, run_all, tick, transport, transport_size, write_out};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `pfnav bench`.
#[derive(Debug, clap::Args)]
#[command(after_help = "Example: pfnav bench --quick --only end-to-end,restart --out bench/")]
pub struct BenchArgs {
    /// Fewer samples (a few minutes): 2,000 round trips per transport cell, 1,000 sensor
    /// frames every 5 ms, 200 sensor frames end to end per composer setting, 100 per module
    /// count of the scaling section (and 5 s per tick rate), 200 composer ticks, 3 lockstep
    /// runs, 20 kills, one real-time run of small without and one with the ROS 2 bridge. The
    /// full run takes about twenty minutes: 20,000 round trips, 2,400 sensor frames every 50 ms,
    /// 2,400 end to end per setting, 600 per module count (and 30 s per tick rate), 2,400
    /// composer ticks, 5 lockstep runs, 50 kills, 4 runs of small without and 4 with the ROS 2
    /// bridge.
    #[arg(long)]
    pub quick: bool,
    /// Run only these sections (comma-separated); all by default.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub only: Vec<Section>,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write report.md and SVG plots into this directory.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Arguments of the hidden peer process (see `bench::peer::PeerSpec`).
#[derive(Debug, clap::Args)]
pub struct BenchPeerArgs {
    /// What to do.
    #[arg(long, value_enum)]
    pub role: PeerRole,
    /// The run whose services to open.
    #[arg(long)]
    pub run: Option<String>,
    /// The Unix socket to connect to.
    #[arg(long)]
    pub socket: Option<PathBuf>,
    /// The CPU to pin to.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Origin of the 50 ms grid, CLOCK_MONOTONIC ns.
    #[arg(long)]
    pub grid_start_ns: Option<u64>,
    /// Payload bytes (byte ping-pong roles).
    #[arg(long)]
    pub bytes: Option<usize>,
    /// The benchmark's pid.
    #[arg(long)]
    pub parent_pid: u32,
    /// `pfnav node`'s arguments, after `--` (the compass-copy role: a module process).
    #[arg(last = true)]
    pub node: Vec<std::ffi::OsString>,
}

/// `pfnav node`'s arguments as a command line of their own, for the compass-copy peer.
#[derive(Debug, clap::Parser)]
#[command(name = "node")]
struct NodeLine {
    #[command(flatten)]
    args: launch::node::NodeArgs,
}

/// Runs `pfnav bench`.
pub fn run(args: BenchArgs) -> anyhow::Result<ExitCode> {
    let options = if args.quick {
        BenchOptions::QUICK
    } else {
        BenchOptions::FULL
    };
    let program = std::env::current_exe().context("finding the pfnav binary to spawn as peer")?;
    let sections = if args.only.is_empty() {
        Section::ALL.to_vec()
    } else {
        args.only.clone()
    };
    let data = run_all(options, &sections, &program);
    let report = BenchReport::from_data(&data);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", render_text(&report, &data));
    }
    if let Some(dir) = &args.out {
        let written = write_out(dir, &report, &data)?;
        eprintln!(
            "bench: wrote {} files into {}",
            written.len(),
            dir.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs the peer side of a measurement.
pub fn peer(args: BenchPeerArgs) -> anyhow::Result<ExitCode> {
    if args.role == PeerRole::CompassCopy {
        // A module process like any other: its scheduling and parent-death signal are the
        // node's own (`launch::node::run_module`).
        let argv = std::iter::once("node".into()).chain(args.node);
        let node = <NodeLine as clap::Parser>::try_parse_from(argv)?.args;
        return bench::scaling::serve_compass_copy(node);
    }
    start_peer(args.parent_pid, args.cpu)?;
    let run = || -> anyhow::Result<ipc::RunId> {
        let run = args
            .run
            .as_deref()
            .context("--run is required for this role")?;
        Ok(ipc::RunId::new(run)?)
    };
    let keep_going = || parent_alive(args.parent_pid);
    match args.role {
        PeerRole::IceoryxPong => {
            transport::iceoryx2_pong(&run()?, keep_going)?;
        }
        PeerRole::UnixSocketPong => {
            let socket = args.socket.as_deref().context("--socket is required")?;
            transport::unix_socket_pong(socket)
                .with_context(|| format!("answering on {}", socket.display()))?;
        }
        PeerRole::IceoryxBytesPong | PeerRole::IceoryxBytesSpinPong => {
            let size = args.bytes.context("--bytes is required")?;
            let spin = if args.role == PeerRole::IceoryxBytesSpinPong {
                transport_size::SPIN_BUDGET
            } else {
                std::time::Duration::ZERO
            };
            transport_size::iceoryx2_bytes_pong(&run()?, size, spin, keep_going)?;
        }
        PeerRole::UnixSocketBytesPong => {
            let socket = args.socket.as_deref().context("--socket is required")?;
            let size = args.bytes.context("--bytes is required")?;
            transport_size::unix_socket_bytes_pong(socket, size)
                .with_context(|| format!("answering on {}", socket.display()))?;
        }
        PeerRole::ModuleFeed => {
            let start = args.grid_start_ns.context("--grid-start-ns is required")?;
            tick::module_feed(&run()?, start, keep_going)?;
        }
        PeerRole::CompassCopy => anyhow::bail!("the compass-copy role is served before this"),
    }
    Ok(ExitCode::SUCCESS)
}
