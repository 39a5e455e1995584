//! The mission supervisor (`pfnav run --lockstep|--realtime`): starts the process set of the
//! launch description, follows MapNavi's events through the mission state machine, publishes the
//! active set and module control, shows progress, stops everything at the goal, on Ctrl-C or at
//! the step limit, removes the run's shared memory, and summarises the run like the in-process
//! engine does.
//!
//! The supervisor is the only process that starts or stops processes and the only one that
//! decides the active set. Its loop never blocks on anything but its event wait, which wakes on
//! frames, on SIGINT/SIGTERM and at the next timer due (at most every 50 ms): a restart's backoff
//! is a due time in that loop, a killed child is reaped without waiting for it, and a watchdog
//! kills and restarts a process that is alive but has published nothing for its watchdog limit.
//! Every child is reaped, on every path (the process records kill and reap theirs on drop).
//! What to do about each thing seen (a death, a silence, a request, an event, the time) is the
//! pure state machine's ([`::supervisor::machine`]); this shell tells it and carries it out.
//!
//! This module holds the entry points ([`supervise`], [`supervise_host`], [`check_chaos`]); the
//! rest lies in its submodules: the options and the reports, the ports, the processes of this
//! host and of the others, the event loop, carrying out the machine's actions, and a whole run
//! from start to end.

mod follow;
mod options;
mod ports;
mod process;
mod remote;
mod report;
mod restart;
mod run;

pub use options::{Chaos, DEFAULT_LOCKSTEP_SPIN_US, SuperviseOptions};
pub use remote::RemoteReport;
pub use report::{
    EndedBy, HostEnd, HostRun, ModeCheck, ProcessReport, ROBOT_SILENCE, RestartFigures,
    SupervisedRun,
};

use crate::launch::{Launch, RestartPolicy};
use crate::role::Role;
use anyhow::{Context, bail};
use ipc::RunId;
use map::scenario::Scenario;
use run::{remove_run_files, start_run_log, supervise_part, supervise_run};

/// Checks that every `--chaos` fault names a process of the launch that can be restarted.
pub fn check_chaos(launch: &Launch, chaos: &[Chaos]) -> anyhow::Result<()> {
    for fault in chaos {
        let Some(spec) = launch.process.iter().find(|p| p.name == fault.name) else {
            bail!(
                "--chaos kill:{}:{}: the launch has no process {:?}; its processes are {}",
                fault.name,
                fault.every_ticks,
                fault.name,
                launch.names().join(", ")
            );
        };
        if spec.restart == RestartPolicy::Never || spec.role == Role::Driver {
            bail!(
                "--chaos kill:{}:{}: process {:?} is never restarted (restart = \"never\"{}), so \
                 killing it would only end the run",
                fault.name,
                fault.every_ticks,
                fault.name,
                if spec.role == Role::Driver {
                    ", the driver is the robot"
                } else {
                    ""
                }
            );
        }
    }
    Ok(())
}

/// Runs the scenario as a process set and returns its summary.
pub fn supervise(
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<SupervisedRun> {
    let launch = &launch.with_observers(
        options.record.is_some(),
        options.foxglove.is_some(),
        options.ros2,
    );
    match (&options.host, launch.robot_host()) {
        (None, Some(_)) => bail!(
            "the launch runs on hosts {}: say which one this is",
            launch.hosts().join(", ")
        ),
        (Some(host), None) => bail!("host {host:?}: the launch declares no hosts"),
        (Some(host), Some(robot)) if host != robot => {
            bail!("host {host:?} is not the robot's ({robot:?}): its part is supervise_host's")
        }
        _ => {}
    }
    check_chaos(launch, &options.chaos)?;
    if let Some(host) = &options.host
        && let Some(fault) = options.chaos.iter().find(|c| {
            launch
                .process
                .iter()
                .any(|p| p.name == c.name && launch.host_of(p) != Some(host.as_str()))
        })
    {
        bail!(
            "--chaos kill:{}:{}: process {:?} runs on another host; its own supervisor \
             restarts it",
            fault.name,
            fault.every_ticks,
            fault.name
        );
    }
    let cleaned = crate::runs::clean_leftovers();
    if cleaned > 0 && options.progress {
        eprintln!("pfnav: removed the shared memory of {cleaned} earlier run(s) that had crashed");
    }
    let run = RunId::fresh();
    // First, while the run has no file and this process no descriptor of it.
    crate::janitor::start(&run);
    let run_log = start_run_log(&run, "");
    tracing::info!(
        run = %run,
        scenario = %scenario.name,
        method = options.method.name(),
        seed = options.seed,
        mode = ?options.mode,
        "run started"
    );
    let result = supervise_run(&run, scenario, launch, options);
    match &result {
        Ok(done) => tracing::info!(
            reached_goal = done.summary.reached_goal,
            steps = done.summary.steps,
            restarts = done.restarts,
            "run ended"
        ),
        // The command line prints it: to the run's log only.
        Err(error) => {
            tracing::error!(target: crate::logs::FILE_ONLY_TARGET, "run failed: {error:#}")
        }
    }
    // Every process of the run has ended (or been killed): remove what is left of it. A tool
    // watching the run (`pfnav top`, `topic echo`) leaves on the end notice; give it a moment.
    remove_run_files(&run);
    drop(run_log);
    result
}

/// Runs the part of a run over hosts that lives on `options.host`, a host that is not the
/// robot's: starts its processes (its modules and its bridge), watches and restarts them like
/// any supervisor, and ends them when the robot's supervisor announces the run's end (or the
/// robot's host falls silent, or on SIGINT/SIGTERM). It decides nothing of the mission: the
/// modules get their control, the sensors and the active set from the robot's host through the
/// bridges.
pub fn supervise_host(
    scenario: &Scenario,
    launch: &Launch,
    options: &SuperviseOptions,
) -> anyhow::Result<HostRun> {
    let host = options
        .host
        .clone()
        .context("a host's part needs the host's name")?;
    if !launch.hosts().contains(&host.as_str()) || launch.robot_host() == Some(host.as_str()) {
        bail!(
            "host {host:?} is not one of the launch's hosts but the robot's ({})",
            launch.hosts().join(", ")
        );
    }
    if !options.chaos.is_empty() {
        bail!(
            "--chaos: only the robot's host ({:?}) injects faults",
            launch.robot_host().unwrap_or_default()
        );
    }
    crate::runs::clean_leftovers();
    let run = RunId::fresh();
    crate::janitor::start(&run);
    let run_log = start_run_log(&run, &format!("host {host}: "));
    tracing::info!(run = %run, host = %host, scenario = %scenario.name, "host's part started");
    let result = supervise_part(&run, &host, scenario, launch, options);
    match &result {
        Ok(done) => {
            tracing::info!(ended_by = ?done.ended_by, restarts = done.restarts, "host's part ended")
        }
        Err(error) => {
            tracing::error!(target: crate::logs::FILE_ONLY_TARGET, "host's part failed: {error:#}")
        }
    }
    remove_run_files(&run);
    drop(run_log);
    result
}

#[cfg(test)]
mod tests;
