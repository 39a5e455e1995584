//! `pfnav run`: one run of a scenario, in one process (`--in-process`) or as the real process set
//! over shared memory (`--lockstep`, `--realtime`).

use super::output::{self, Output};
use anyhow::Context;
use driver_sim::Pose;
use frames::PotentialFrame;
use launch::launch::Launch;
use launch::node::Mode;
use launch::supervisor::{self, SuperviseOptions};
use map::render::{self, Overlays, Trajectory};
use map::scenario::{self, Scenario};
use mission::engine::{Engine, RunMethod, RunOptions, RunSummary};
use mission::registry::Registry;
use record::EngineRecording;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `pfnav run`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Example: pfnav run corridor --in-process --svg run.svg (pfnav run alone: the built-in
process set on the default scenario, in real time)

Options by mode (an option given where it does not apply is refused):
  every mode              --method, --seed, --record, --foxglove, --ros2, --json, --dry-run
  --in-process only       --trace, --svg
  --lockstep, real time   --launch, --chaos, --host

Exit status, in every mode (--in-process, --lockstep, real time):
  0  the robot reached the goal safely
  1  it did not reach the goal (step limit, interrupted, or stopped by `pfnav stop`), and
     nothing unsafe happened
  2  an error: bad arguments, scenario or launch description, a process that could not be
     started or kept
  3  unsafe: any collision, or any command the driver counted as unsafe (forward motion without
     a fresh Avoid frame), whether the goal was reached or not
  With --dry-run: 0 when everything checks, 2 when not.

Parameters: the scenario's [modules.avoid], [modules.compass], [modules.mapnavi] and [composer]
sections set the modules' and the composer's numbers; --dry-run lists every one in force.")]
pub struct RunArgs {
    /// A built-in scenario name (see `pfnav scenarios`) or a scenario file (.toml).
    #[arg(default_value = "corridor")]
    pub scenario: String,
    /// Run every part in this one process, in lockstep, as fast as possible: the reference run.
    #[arg(long, conflicts_with_all = ["lockstep", "realtime"])]
    pub in_process: bool,
    /// Run the real process set over shared memory, each tick as soon as every module has
    /// answered it: as fast as possible, and tick for tick the same as --in-process.
    #[arg(long, conflicts_with = "realtime")]
    pub lockstep: bool,
    /// Run the real process set on 50 ms wall-clock ticks (the default).
    #[arg(long)]
    pub realtime: bool,
    /// Inject a fault: `kill:PROCESS:EVERY_TICKS` kills PROCESS (a launch name: avoid, compass,
    /// mapnavi, composer) with SIGKILL every EVERY_TICKS ticks; the supervisor restarts it.
    /// Repeatable. Process runs only.
    #[arg(long, value_name = "kill:PROCESS:EVERY_TICKS")]
    pub chaos: Vec<launch::supervisor::Chaos>,
    /// A launch description (TOML) instead of the built-in one: the processes, their CPUs,
    /// priorities, staleness and restart policies. Process runs only.
    #[arg(long, value_name = "FILE")]
    pub launch: Option<PathBuf>,
    /// A launch over hosts (its `[network]` section): run the part of the run that lives on
    /// this host, with its bridge. Every host runs the same command with its own NAME; the
    /// robot's host (the first `[[network.host]]`) runs the mission and prints the summary, the
    /// others end when it does. Process runs only.
    #[arg(long, value_name = "NAME", requires = "launch")]
    pub host: Option<String>,
    /// Decision making: pf (potential functions, BADD), pf-mom (PF with mean of maxima), pmf
    /// (fuzzy algebraic sum), pmf-or, pmf-limit, or sa (subsumption).
    #[arg(long, default_value = "pf")]
    pub method: RunMethod,
    /// Seed of every noise source (sensors, compass, start pose, wheel slip).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Draw the world, the landmarks and the robot's pose every 5 steps to this SVG file.
    /// --in-process only.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Write one CSV row per tick (true pose, sensors, module states, command) to this file.
    /// --in-process only.
    #[arg(long, value_name = "FILE")]
    pub trace: Option<PathBuf>,
    /// Record every tick (frames read, active set, command, sensors, pose, events, restarts)
    /// to this file, for `pfnav replay`, `inspect` and `export`. In a process run a recorder
    /// process writes it from the topics, in place (a restarted recorder continues the file,
    /// and it can be read while the run goes); in process it is written beside it and renamed
    /// over it when the run ends (a killed run leaves `.FILE.XXXXXX.partial`, readable up to its
    /// last whole entry). Never one of the files the run reads.
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Serve the run live over Foxglove's WebSocket protocol on HOST:PORT (127.0.0.1:8765
    /// when no address is given): in Foxglove, "Open connection", "Foxglove WebSocket",
    /// ws://HOST:PORT. A process run adds a bridge process; an in-process run serves from a
    /// thread and goes at the robot's pace (50 ms a tick).
    #[arg(
        long,
        value_name = "HOST:PORT",
        num_args = 0..=1,
        default_missing_value = launch::node::FOXGLOVE_DEFAULT_ADDR
    )]
    pub foxglove: Option<String>,
    /// Publish the run on ROS 2 topics over DDS, in the domain of ROS_DOMAIN_ID (0 when unset):
    /// /cmd_vel, /scan, /odom, /tf, /pfnav/events, /rosout. A process run adds a ROS 2 bridge
    /// process, which only reads the run's topics; an in-process run publishes from a thread
    /// and goes at the robot's pace (50 ms a tick).
    #[arg(long)]
    pub ros2: bool,
    /// Print the summary as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Check everything and show what would run, then exit without running: the mode, the
    /// processes of a process run, and every parameter in force (the scenario's
    /// [modules.avoid], [modules.compass], [modules.mapnavi] and [composer] sections, those not
    /// at their default marked *). Starts nothing and writes no file.
    #[arg(long)]
    pub dry_run: bool,
}

/// Runs `pfnav run`.
pub fn run(args: RunArgs, registry: &Registry) -> anyhow::Result<ExitCode> {
    check_mode_options(&args)?;
    // Its errors name the file (or the built-in scenario) themselves.
    let scenario = scenario::load(&args.scenario)?;
    // Every module the scenario names must be known here, in every mode, before anything starts
    // (a process run's module processes are this program and build them the same way); an
    // external one runs only as a process of a process run, its launch's `command`.
    if args.in_process {
        registry.build_all(&scenario)?;
    } else {
        registry.build_internal(&scenario)?;
    }
    refuse_inputs(&args)?;
    // A process run checks the domain with its launch; an in-process run here.
    let ros2_domain = if args.in_process && args.ros2 {
        Some(launch::node::ros2_domain_id().context("--ros2")?)
    } else {
        None
    };
    if args.dry_run {
        return dry_run(&args, &scenario);
    }
    if !args.in_process {
        return run_processes(&args, &scenario);
    }
    let options = RunOptions {
        method: args.method,
        seed: args.seed,
        keep_trajectory: args.svg.is_some(),
    };
    let mut engine = Engine::with_registry(&scenario, options, registry)
        .with_context(|| format!("starting a run of scenario {:?}", scenario.name))?;
    // The wall clock of tick 0: a record's and a viewer's time line start there.
    let start_unix_ns = ipc::realtime_ns();
    let mut ros2 = match ros2_domain {
        Some(domain) => Some(super::live_ros2::LiveRos2::start(
            domain,
            scenario.robot.psd_max_range_cm,
            start_unix_ns,
            scenario.tick_period,
        )?),
        None => None,
    };
    let mut recording = match &args.record {
        Some(path) => {
            // A write past the file-size limit then fails with a message instead of a signal.
            let _ = ipc::ignore_file_size_signal();
            // Only this process writes it: beside the old file, renamed over it at the end.
            let output = Output::create(path)?;
            let recording = EngineRecording::create(
                output.write_path(),
                &scenario,
                &args.scenario,
                args.method,
                args.seed,
                start_unix_ns,
            )
            .with_context(|| format!("creating record {}", path.display()))?;
            Some((recording, output))
        }
        None => None,
    };
    let mut live = match &args.foxglove {
        Some(addr) => Some(super::live::LiveView::start(
            addr,
            &scenario,
            args.method,
            start_unix_ns,
        )?),
        None => None,
    };
    let mut write_failed = false;
    let mut step_recorded = |engine: &mut Engine| -> bool {
        match recording.as_mut() {
            Some((recording, _)) => {
                write_failed |= recording.step(engine).is_err();
                !write_failed
            }
            None => {
                engine.step();
                true
            }
        }
    };
    let mut step_viewed = |engine: &mut Engine| -> bool {
        match live.as_mut() {
            Some(live) => live.step(engine, &mut step_recorded),
            None => step_recorded(engine),
        }
    };
    let mut step = |engine: &mut Engine| -> bool {
        match ros2.as_mut() {
            Some(ros2) => ros2.step(engine, &mut step_viewed),
            None => step_viewed(engine),
        }
    };
    match &args.trace {
        Some(path) => trace_run(&mut engine, path, &mut step)?,
        None => while !engine.is_done() && step(&mut engine) {},
    }
    if let Some(live) = live {
        live.finish();
    }
    let (summary, trajectory) = engine.finish();
    if let Some(ros2) = ros2 {
        let published = ros2.finish(&summary);
        let c = published.counts;
        eprintln!(
            "pfnav: published on ROS 2: {} of {} ticks on /cmd_vel, {} on /scan, {} on /odom and \
             /tf, {} events ({} ticks dropped on a full queue, {} writes refused by DDS)",
            c.cmd_vel, published.ticks, c.scan, c.odom, c.events, published.dropped, c.failed
        );
    }
    if let (Some((recording, output)), Some(path)) = (recording, &args.record) {
        // A record that cannot be finished is not put in place: an old file stays whole.
        if write_failed {
            return Err(anyhow::Error::new(recording.abort()).context(format!(
                "writing record {}: the run was stopped at tick {} because its record cannot \
                 be written",
                path.display(),
                summary.steps
            )));
        }
        recording
            .finish(&summary)
            .with_context(|| format!("writing record {}", path.display()))?;
        output.commit()?;
    }
    if let Some(path) = &args.svg {
        write_svg(path, &scenario, &summary, trajectory)?;
    }
    print_summary(&summary, args.json, "in-process lockstep")?;
    // The engine composes every module on every tick: Avoid's frame is never missing there, so
    // the driver's unsafe-command count has no counterpart and only collisions can be unsafe.
    Ok(ExitCode::from(exit_code(&summary, 0)))
}

/// Refuses, before anything is started or written, an output (`--record`, `--trace`, `--svg`)
/// that is one of the files the run reads (the scenario file, its drawing file, the launch
/// description), by any name, or two outputs that are one file.
fn refuse_inputs(args: &RunArgs) -> anyhow::Result<()> {
    let scenario_files = output::scenario_files(&args.scenario);
    let mut inputs: Vec<(&str, &Path)> = scenario_files
        .iter()
        .enumerate()
        .map(|(i, file)| {
            let what = if i == 0 {
                "the scenario"
            } else {
                "the scenario's drawing file"
            };
            (what, file.as_path())
        })
        .collect();
    if let Some(launch) = &args.launch {
        inputs.push(("the launch description", launch));
    }
    let outputs: Vec<(&str, &Path)> = [
        ("--record", &args.record),
        ("--trace", &args.trace),
        ("--svg", &args.svg),
    ]
    .into_iter()
    .filter_map(|(flag, path)| path.as_deref().map(|path| (flag, path)))
    .collect();
    output::refuse_inputs("run", &inputs, &outputs)
}

/// Refuses an option given for a mode it does not apply to: an option is never silently
/// ignored. The list is the one `run --help` shows under "Options by mode".
fn check_mode_options(args: &RunArgs) -> anyhow::Result<()> {
    // (flag, given, applies in process, what it does)
    let options = [
        (
            "--trace",
            args.trace.is_some(),
            false,
            "writes the in-process engine's ticks",
        ),
        (
            "--svg",
            args.svg.is_some(),
            false,
            "draws the in-process run's trajectory",
        ),
        ("--chaos", !args.chaos.is_empty(), true, "kills processes"),
        (
            "--launch",
            args.launch.is_some(),
            true,
            "describes the processes of a process run",
        ),
        (
            "--host",
            args.host.is_some(),
            true,
            "runs one host's part of a process run",
        ),
    ];
    for (flag, given, in_processes, what) in options {
        if given && in_processes == args.in_process {
            anyhow::bail!(
                "{flag} {what}: it needs {}",
                if in_processes {
                    "--lockstep or --realtime, not --in-process"
                } else {
                    "--in-process"
                }
            );
        }
    }
    Ok(())
}

/// The exit status of a run that ended without an error: 3 when it was unsafe (any collision,
/// any unsafe command), else 0 when the robot reached the goal and 1 when it did not. (2 is an
/// error, see `cli::main`.)
pub fn exit_code(summary: &RunSummary, unsafe_commands: u32) -> u8 {
    if summary.collisions > 0 || unsafe_commands > 0 {
        3
    } else if summary.reached_goal {
        0
    } else {
        1
    }
}

/// The launch description of a process run, checked with the options that depend on it.
fn checked_launch(args: &RunArgs, scenario: &Scenario) -> anyhow::Result<Launch> {
    let launch = match &args.launch {
        Some(path) => Launch::load(path).context("refusing the launch description")?,
        None => Launch::builtin(),
    };
    // The scenario's modules, each played by a process.
    let launch = launch
        .for_scenario(&scenario.module_sets)
        .context("refusing the launch description for this scenario")?;
    let hosts = launch.hosts();
    match (&args.host, launch.robot_host()) {
        (None, Some(_)) => anyhow::bail!(
            "the launch description runs on hosts {}: say which one this is with --host NAME \
             (each host runs its own part)",
            hosts.join(", ")
        ),
        (Some(host), None) => anyhow::bail!(
            "--host {host}: the launch description declares no hosts ([network] with \
             [[network.host]] entries)"
        ),
        (Some(host), Some(robot)) => {
            if !hosts.contains(&host.as_str()) {
                anyhow::bail!(
                    "--host {host}: the launch description's hosts are {}",
                    hosts.join(", ")
                );
            }
            if host != robot && (args.record.is_some() || args.foxglove.is_some() || args.ros2) {
                anyhow::bail!(
                    "--record, --foxglove and --ros2 watch the robot: give them on its host, \
                     {robot:?}"
                );
            }
        }
        (None, None) => {}
    }
    if let Some(addr) = &args.foxglove {
        // Refused here, with the address, rather than by a bridge that cannot start.
        launch::node::parse_foxglove_addr(addr)?;
    }
    if args.ros2 {
        // Refused here, with the value, rather than by a bridge that cannot start.
        launch::node::ros2_domain_id().context("--ros2")?;
    }
    if let Some(driver) = launch
        .process
        .iter()
        .find(|p| p.robot == Some(launch::node::Robot::Ros2))
    {
        // Likewise for a driver of a ROS 2 robot, which also cannot keep a lockstep.
        if args.lockstep {
            anyhow::bail!(
                "process {:?} drives a ROS 2 robot (robot = \"ros2\"), which runs in real time \
                 only: its scans come at its own pace (run without --lockstep)",
                driver.name
            );
        }
        // The bridge would publish the run's /cmd_vel, /scan and /odom beside the robot's own,
        // on the topics the driver reads and the robot obeys.
        if args.ros2 {
            anyhow::bail!(
                "--ros2 publishes the run as /cmd_vel, /scan and /odom, and process {:?} drives a \
                 ROS 2 robot on those very topics: the robot's are on ROS 2 already (watch them \
                 with ros2 topic echo /cmd_vel), so run without --ros2",
                driver.name
            );
        }
        launch::node::ros2_domain_id()
            .with_context(|| format!("process {:?} drives a ROS 2 robot", driver.name))?;
    }
    supervisor::check_chaos(
        &launch.with_observers(args.record.is_some(), args.foxglove.is_some(), args.ros2),
        &args.chaos,
    )?;
    Ok(launch)
}

/// `pfnav run --dry-run`: every check a run makes before it starts, then what it would run and
/// with which parameters; nothing is started or written.
fn dry_run(args: &RunArgs, scenario: &Scenario) -> anyhow::Result<ExitCode> {
    let mode = if args.in_process {
        "in-process lockstep"
    } else if args.lockstep {
        "lockstep"
    } else {
        "realtime"
    };
    let processes: Vec<(String, &'static str)> = if args.in_process {
        Vec::new()
    } else {
        checked_launch(args, scenario)?
            .with_observers(args.record.is_some(), args.foxglove.is_some(), args.ros2)
            .process
            .iter()
            .map(|p| (p.name.clone(), p.role.as_str()))
            .collect()
    };
    let composer = args.method.composer_config(scenario);
    if args.json {
        let report = serde_json::json!({
            "dry_run": true,
            "scenario": scenario.name,
            "origin": scenario.origin,
            "mode": mode,
            "method": args.method.name(),
            "seed": args.seed,
            "max_steps": scenario.max_steps,
            "processes": processes
                .iter()
                .map(|(name, role)| serde_json::json!({"name": name, "role": role}))
                .collect::<Vec<_>>(),
            "composer": {
                "method": composer.method.name(),
                "defuzz": composer.defuzz.to_string(),
            },
            "parameters": super::map::parameters_json(scenario),
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("dry run: nothing is started");
        println!(
            "scenario            {} ({})",
            scenario.name, scenario.origin
        );
        println!("mode                {mode}");
        println!(
            "method              {} ({}, {})",
            args.method, composer.method, composer.defuzz
        );
        println!("seed                {}", args.seed);
        println!("max steps           {}", scenario.max_steps);
        if !processes.is_empty() {
            let names: Vec<String> = processes
                .iter()
                .map(|(name, role)| format!("{name} ({role})"))
                .collect();
            println!("processes           {}", names.join(", "));
        }
        if let Some(path) = &args.record {
            println!("record              {}", path.display());
        }
        print!("{}", super::map::parameters_text(scenario));
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs the process set under the supervisor.
fn run_processes(args: &RunArgs, scenario: &Scenario) -> anyhow::Result<ExitCode> {
    let launch = checked_launch(args, scenario)?;
    let mode = if args.lockstep {
        Mode::Lockstep
    } else {
        Mode::Realtime
    };
    let options = SuperviseOptions {
        scenario_spec: args.scenario.clone(),
        method: args.method,
        seed: args.seed,
        mode,
        progress: !args.json,
        chaos: args.chaos.clone(),
        record: args.record.clone(),
        foxglove: args.foxglove.clone(),
        ros2: args.ros2,
        lockstep_spin_us: supervisor::DEFAULT_LOCKSTEP_SPIN_US,
        host: args.host.clone(),
    };
    if let Some(host) = &args.host
        && launch.robot_host() != Some(host.as_str())
    {
        return run_host_part(args, scenario, &launch, &options);
    }
    let run = supervisor::supervise(scenario, &launch, &options)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&run)?);
    } else {
        print_summary(&run.summary, false, run.mode)?;
        println!("unsafe commands     {}", run.unsafe_commands);
        println!("fail-safe ticks     {}", run.fail_safe_ticks);
        println!("watchdog restarts   {}", run.watchdog_restarts);
        println!(
            "stale processes     {}",
            if run.stale_processes.is_empty() {
                "none".to_owned()
            } else {
                run.stale_processes.join(", ")
            }
        );
        if let (Some(p50), Some(max)) = (run.restart_ms.p50, run.restart_ms.max) {
            println!(
                "restart time        p50 {p50:.1} ms, worst {max:.1} ms over {} restarts",
                run.restart_ms.samples
            );
        }
        println!("ended by            {}", run.ended_by.describe());
        println!("wall time           {:.2} s", run.wall_s);
        println!("run id              {}", run.run_id);
        println!();
        println!(
            "process     pid      restarts  watchdog   ticks   misses   worst late   faults  \
             fail-safe  longest silence"
        );
        for p in &run.processes {
            println!(
                "{:<10} {:>7} {:>9} {:>9} {:>7} {:>8} {:>9.2} ms {:>8} {:>10} {:>11.0} ms",
                p.name,
                p.pid,
                p.restarts,
                p.watchdog_restarts,
                p.ticks,
                p.deadline_misses,
                p.max_lateness_ms,
                p.faults,
                p.fail_safe_ticks,
                p.longest_silence_ms
            );
        }
        if !run.elsewhere.is_empty() {
            println!();
            println!(
                "on other hosts (reports through the bridges)  gen  state      ticks   faults  \
                 longest silence"
            );
            for r in &run.elsewhere {
                println!(
                    "{:<46} {:>3}  {:<9} {:>6} {:>8} {:>12.0} ms",
                    format!("{} on {}", r.name, r.host),
                    r.generation,
                    r.state,
                    r.ticks,
                    r.faults,
                    r.longest_silence_ms
                );
            }
        }
    }
    Ok(ExitCode::from(exit_code(&run.summary, run.unsafe_commands)))
}

/// Runs the part of a run over hosts that lives on a host that is not the robot's: 0 when the
/// robot's supervisor ended the run, 1 when it was interrupted or the robot fell silent.
fn run_host_part(
    args: &RunArgs,
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<ExitCode> {
    let part = supervisor::supervise_host(scenario, launch, options)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&part)?);
    } else {
        println!("host                {}", part.host);
        println!("ended by            {:?}", part.ended_by);
        println!("restarts            {}", part.restarts);
        println!("watchdog restarts   {}", part.watchdog_restarts);
        println!("wall time           {:.2} s", part.wall_s);
        println!("run id              {}", part.run_id);
        println!();
        println!("process     pid      restarts  watchdog   ticks   faults");
        for p in &part.processes {
            println!(
                "{:<10} {:>7} {:>9} {:>9} {:>7} {:>8}",
                p.name, p.pid, p.restarts, p.watchdog_restarts, p.ticks, p.faults
            );
        }
    }
    Ok(ExitCode::from(match part.ended_by {
        supervisor::HostEnd::RunEnded => 0,
        supervisor::HostEnd::RobotSilent | supervisor::HostEnd::Interrupted => 1,
    }))
}

/// Writes the run's picture: the world and the pose every 5 steps (the paper's Figs. 12-14).
pub fn write_svg(
    path: &Path,
    scenario: &Scenario,
    summary: &RunSummary,
    trajectory: Vec<Pose>,
) -> anyhow::Result<()> {
    let overlays = Overlays {
        title: Some(format!(
            "{} · {} · seed {} · {} steps{}",
            scenario.name,
            summary.method,
            summary.seed,
            summary.steps,
            if summary.reached_goal {
                ""
            } else {
                " (goal not reached)"
            }
        )),
        start: Some(scenario.start),
        path: scenario.path.clone(),
        trajectories: vec![Trajectory::new(summary.method, trajectory)],
    };
    output::write(path, render::svg(&scenario.layout, &overlays).as_bytes())
}

/// Prints a run summary as a table or as JSON.
pub fn print_summary(summary: &RunSummary, json: bool, mode: &str) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(summary)?);
        return Ok(());
    }
    let s = summary;
    println!("scenario            {}", s.scenario);
    println!("mode                {mode}");
    println!("method              {}", s.method);
    println!("seed                {}", s.seed);
    println!(
        "reached goal        {}",
        if s.reached_goal { "yes" } else { "no" }
    );
    println!(
        "steps               {} ({:.1} s of robot time)",
        s.steps,
        s.steps as f64 * s.tick_ms / 1e3
    );
    println!("collisions          {}", s.collisions);
    println!("path length         {:.2} m", s.path_length_cm / 100.0);
    println!("wrong corridors     {}", s.wrong_corridor_entries);
    println!("min clearance       {:.1} cm", s.min_clearance_cm);
    println!(
        "longest stall       {} steps ({:.1} s without moving 1 cm or turning 1°)",
        s.longest_stall_ticks,
        s.longest_stall_ticks as f64 * s.tick_ms / 1e3
    );
    println!("landmarks visited   {}", s.landmarks_visited.join(" → "));
    println!("re-plans            {}", s.replans);
    println!("trajectory hash     {}", s.trajectory_hash);
    Ok(())
}

/// Runs `engine` to the end, writing one CSV row per tick to `path` (beside it, renamed over it
/// at the end).
fn trace_run(
    engine: &mut Engine,
    path: &Path,
    step: &mut dyn FnMut(&mut Engine) -> bool,
) -> anyhow::Result<()> {
    let output = Output::create(path)?;
    let mut out = std::io::BufWriter::new(output.file()?);
    let n = engine.plant().grid().len();
    write!(
        out,
        "tick,x_cm,y_cm,heading_deg,mission,avoid,mapnavi,event"
    )?;
    for i in 0..n {
        write!(out, ",range{i}")?;
    }
    writeln!(
        out,
        ",compass_deg,landmark,sector,near,theta_deg,phi,v_cm_s,omega_rad_s,admissible,composed,stale,collisions,clearance_cm"
    )?;
    while !engine.is_done() {
        let tick = engine.tick();
        let pose = engine.plant().pose();
        let state = engine.state_name();
        if !step(engine) {
            break;
        }
        let s = engine.last_sensors();
        // The built-in modules' columns; a run without one shows an empty frame (state 0).
        let empty = PotentialFrame::empty(frames::ModuleId::AVOID, s.grid());
        let avoid = engine.last_frame(frames::ModuleId::AVOID).unwrap_or(&empty);
        let mapnavi = engine
            .last_frame(frames::ModuleId::MAPNAVI)
            .unwrap_or(&empty);
        let c = engine.last_command();
        let event = mapnavi.event().map_or("", |e| e.name());
        write!(
            out,
            "{tick},{:.2},{:.2},{:.1},{state},{},{},{event}",
            pose.position.x,
            pose.position.y,
            pose.heading_rad.to_degrees(),
            avoid.state,
            mapnavi.state
        )?;
        for r in s.ranges() {
            write!(out, ",{r:.1}")?;
        }
        writeln!(
            out,
            ",{:.1},{},{},{},{:.1},{:.1},{:.2},{:.3},{},{:b},{:b},{},{:.2}",
            s.compass_rad.to_degrees(),
            s.landmark.id,
            s.landmark.sector,
            s.landmark.near,
            c.theta_rad.to_degrees(),
            c.phi,
            c.v_cm_s,
            c.omega_rad_s,
            c.admissible,
            c.composed.0,
            c.stale.0,
            engine.plant().collisions(),
            engine.plant().clearance_cm()
        )?;
    }
    out.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    drop(out);
    output.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A real run's summary (so that it has every field), with the verdict's inputs set.
    fn summary(reached_goal: bool, collisions: u64) -> RunSummary {
        let scenario = scenario::load("small").unwrap();
        let options = RunOptions {
            method: RunMethod::Pf,
            seed: 1,
            keep_trajectory: false,
        };
        let mut engine = Engine::new(&scenario, options).unwrap();
        while !engine.is_done() {
            engine.step();
        }
        let mut summary = engine.finish().0;
        summary.reached_goal = reached_goal;
        summary.collisions = collisions;
        summary
    }

    /// Each option given in a mode it does not apply to, and the refusal (`ok` when it applies).
    #[test]
    fn an_option_given_where_it_does_not_apply_is_refused() {
        use clap::Parser;
        #[derive(Debug, clap::Parser)]
        struct Cli {
            #[command(flatten)]
            args: RunArgs,
        }
        let check = |line: &str| {
            let cli = Cli::try_parse_from(format!("run {line}").split_whitespace()).unwrap();
            match check_mode_options(&cli.args) {
                Ok(()) => "ok".to_owned(),
                Err(error) => error.to_string(),
            }
        };
        let cases = [
            (
                "--trace t.csv",
                "--trace writes the in-process engine's ticks: it needs --in-process",
            ),
            (
                "--lockstep --trace t.csv",
                "--trace writes the in-process engine's ticks: it needs --in-process",
            ),
            (
                "--realtime --svg r.svg",
                "--svg draws the in-process run's trajectory: it needs --in-process",
            ),
            (
                "--in-process --chaos kill:avoid:100",
                "--chaos kills processes: it needs --lockstep or --realtime, not --in-process",
            ),
            ("--in-process --ros2", "ok"),
            ("--realtime --ros2", "ok"),
            ("--lockstep --ros2", "ok"),
            (
                "--in-process --launch l.toml",
                "--launch describes the processes of a process run: it needs --lockstep or \
                 --realtime, not --in-process",
            ),
            (
                "--in-process --trace t.csv --svg r.svg --record r.pfrec --json",
                "ok",
            ),
            (
                "--lockstep --chaos kill:avoid:100 --launch l.toml --record r.pfrec",
                "ok",
            ),
            ("--seed 3 --method sa", "ok"),
        ];
        for (line, expected) in cases {
            assert_eq!(check(line), expected, "{line}");
        }
    }

    #[test]
    fn the_exit_code_says_safe_goal_no_goal_or_unsafe() {
        // (reached goal, collisions, unsafe commands, exit code)
        let cases = [
            (true, 0, 0, 0),
            (false, 0, 0, 1),
            (true, 1, 0, 3),
            (false, 2, 0, 3),
            (true, 0, 5998, 3),
            (false, 0, 1, 3),
            (true, 3, 7, 3),
        ];
        for (reached, collisions, unsafe_commands, code) in cases {
            assert_eq!(
                exit_code(&summary(reached, collisions), unsafe_commands),
                code,
                "reached {reached}, collisions {collisions}, unsafe {unsafe_commands}"
            );
        }
    }
}
