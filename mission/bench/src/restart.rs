//! Restart time: kill -9 of a module process until the first `PotentialFrame` of its successor
//! reaches the harness.
//!
//! The harness ([`super::harness::ModuleHarness`]) publishes real sensor frames on a fixed grid
//! ([`RESTART_PERIOD_NS`]) the whole time, as a driver would. For each kill, in turn Avoid,
//! Compass, MapNavi: SIGKILL, reap, remove the dead node's resources (as a supervisor does),
//! start `pfnav node <role> --generation g+1` at once, and wait for a frame of generation g + 1.
//! The time counts all of that, plus up to one period of waiting for the next sensor frame after
//! the successor is ready. The phases (reaped, cleaned, spawned, ready) are kept too.

use super::harness::{MODULE_ROLES, ModuleHarness, SensorScript};
use anyhow::{Context as _, bail};
use frames::{ModuleControlFrame, NodeState};
use ipc::WaitOutcome;
use map::scenario::Scenario;
use std::path::Path;
use std::time::Duration;

/// Sensor period during the restart section, in ns (5 ms: the wait for the next sensor frame
/// adds at most this to a restart).
pub const RESTART_PERIOD_NS: u64 = 5_000_000;

/// Steady running between two kills, in ns: every module answers a few frames again.
pub const SETTLE_NS: u64 = 50_000_000;

/// How long a successor may take to answer before the section fails.
pub const RESTART_PATIENCE: Duration = Duration::from_secs(5);

/// One kill, every instant in ns after the SIGKILL.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RestartSample {
    /// The module killed.
    pub module: String,
    /// The killed process reaped.
    pub reaped_ns: u64,
    /// The dead node's resources removed (`cleanup_dead_nodes` returned).
    pub cleaned_ns: u64,
    /// The successor started (`spawn` returned).
    pub spawned_ns: u64,
    /// The successor's `Ready` status received, if it was seen before its first frame.
    pub ready_ns: Option<u64>,
    /// The successor's first frame received: the restart time.
    pub frame_ns: u64,
    /// Dead nodes the cleanup removed.
    pub nodes_removed: usize,
}

/// What the restart section measured.
#[derive(Clone, Debug, PartialEq)]
pub struct RestartRun {
    /// One per kill, in order.
    pub samples: Vec<RestartSample>,
    /// The sensor period, in ns.
    pub period_ns: u64,
    /// Steal the VM reported meanwhile, in ms over all CPUs.
    pub steal_ms: Option<f64>,
}

impl RestartRun {
    /// Kill → first frame of each kill, in ns.
    pub fn restart_ns(&self) -> Vec<u64> {
        self.samples.iter().map(|s| s.frame_ns).collect()
    }

    /// Kill → successor ready of each kill that saw the ready report, in ns.
    pub fn ready_ns(&self) -> Vec<u64> {
        self.samples.iter().filter_map(|s| s.ready_ns).collect()
    }
}

/// The sensor stream of the section: the script's frames on a fixed grid, continued across the
/// kills, and module control kept connected for restarted subscribers.
struct Stream<'a> {
    script: &'a SensorScript,
    tick: u64,
    next_ns: u64,
    control: ModuleControlFrame,
}

impl Stream<'_> {
    /// Publishes every frame whose grid point has passed; returns the next grid point.
    fn pump(&mut self, harness: &ModuleHarness) -> anyhow::Result<u64> {
        let now = ipc::monotonic_ns();
        if now >= self.next_ns {
            let (mut sensors, control) = self.script.at(self.tick);
            if *control != self.control {
                harness.publish_control(control)?;
                self.control = *control;
            }
            // A successor that connected since gets the control in force before its first frame.
            harness.refresh_control()?;
            harness.publish_sensors(&mut sensors)?;
            self.tick += 1;
            self.next_ns += RESTART_PERIOD_NS;
            if self.next_ns <= now {
                // Far behind (a stall): resume on the grid rather than publishing a burst.
                self.next_ns = now + RESTART_PERIOD_NS;
            }
        }
        Ok(self.next_ns)
    }

    /// Runs the stream until `until_ns` or until `done` says so after a wake-up; `done` gets
    /// the harness and returns whether to stop.
    fn run_until(
        &mut self,
        harness: &ModuleHarness,
        until_ns: u64,
        mut done: impl FnMut(&ModuleHarness) -> bool,
    ) -> anyhow::Result<bool> {
        loop {
            let next = self.pump(harness)?;
            if done(harness) {
                return Ok(true);
            }
            let now = ipc::monotonic_ns();
            if now >= until_ns {
                return Ok(false);
            }
            let timeout = Duration::from_nanos(next.min(until_ns).saturating_sub(now));
            if let WaitOutcome::TerminationRequested = harness.wait(timeout, true)? {
                bail!("interrupted");
            }
        }
    }
}

/// Measures `kills` restarts (module slots in turn) on `scenario`, whose spec the module
/// processes load, with `program` (normally the running `pfnav`) as the module binary; with
/// `loaded`, every CPU busy with the hog meanwhile (at nice 19, as in the other loaded sections).
pub fn measure(
    program: &Path,
    scenario_spec: &str,
    scenario: &Scenario,
    kills: usize,
    loaded: bool,
) -> anyhow::Result<RestartRun> {
    let hog = if loaded {
        let cpus = ipc::allowed_cpus().unwrap_or_else(|_| vec![0]);
        Some(super::hog::CpuHog::start(&cpus).context("starting the CPU hog")?)
    } else {
        None
    };
    let result = measure_kills(program, scenario_spec, scenario, kills);
    if let Some(hog) = hog {
        hog.stop();
    }
    result
}

fn measure_kills(
    program: &Path,
    scenario_spec: &str,
    scenario: &Scenario,
    kills: usize,
) -> anyhow::Result<RestartRun> {
    let script = SensorScript::record(scenario, usize::MAX)?;
    let (_, first_control) = script.at(0);
    let mut harness = ModuleHarness::start(program, scenario_spec, first_control)?;
    let window = super::steal::StealWindow::open();
    let mut stream = Stream {
        script: &script,
        tick: 0,
        next_ns: ipc::monotonic_ns(),
        control: *first_control,
    };
    let mut samples = Vec::with_capacity(kills);
    for kill in 0..kills {
        let slot = kill % MODULE_ROLES.len();
        // Steady state first: everything answering, queues drained.
        stream.run_until(&harness, ipc::monotonic_ns() + SETTLE_NS, |h| {
            h.drain_potentials(|_, _| {});
            h.drain_status(|_| {});
            false
        })?;
        let generation = harness
            .generation(slot)
            .context("the slot runs no module")?
            + 1;
        let killed_ns = ipc::monotonic_ns();
        harness.kill(slot)?;
        let reaped_ns = ipc::monotonic_ns();
        let nodes_removed = harness.cleanup_dead_nodes();
        let cleaned_ns = ipc::monotonic_ns();
        harness.restart(slot, generation)?;
        let spawned_ns = ipc::monotonic_ns();
        let pid = harness.pid(slot).context("the successor has no pid")?;
        let mut ready_ns = None;
        let mut frame_ns = None;
        let answered = stream.run_until(
            &harness,
            spawned_ns + RESTART_PATIENCE.as_nanos() as u64,
            |h| {
                h.drain_status(|status| {
                    if status.pid == pid
                        && status.state == NodeState::Ready.code()
                        && ready_ns.is_none()
                    {
                        ready_ns = Some(ipc::monotonic_ns());
                    }
                });
                h.drain_potentials(|s, frame| {
                    if s == slot && frame.header.generation == generation && frame_ns.is_none() {
                        frame_ns = Some(ipc::monotonic_ns());
                    }
                });
                frame_ns.is_some()
            },
        )?;
        let Some(frame_ns) = frame_ns.filter(|_| answered) else {
            bail!(
                "the restarted {} (generation {generation}) sent no frame within \
                 {RESTART_PATIENCE:?}",
                MODULE_ROLES[slot].as_str()
            );
        };
        samples.push(RestartSample {
            module: MODULE_ROLES[slot].as_str().to_owned(),
            reaped_ns: reaped_ns - killed_ns,
            cleaned_ns: cleaned_ns - killed_ns,
            spawned_ns: spawned_ns - killed_ns,
            ready_ns: ready_ns.map(|r| r - killed_ns),
            frame_ns: frame_ns - killed_ns,
            nodes_removed,
        });
    }
    let steal_ms = window.steal_ms();
    drop(harness);
    Ok(RestartRun {
        samples,
        period_ns: RESTART_PERIOD_NS,
        steal_ms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restart_times_are_kill_to_frame_and_ready_times_only_those_seen() {
        let sample = |frame_ns, ready_ns| RestartSample {
            module: "avoid".to_owned(),
            reaped_ns: 100,
            cleaned_ns: 2_000,
            spawned_ns: 3_000,
            ready_ns,
            frame_ns,
            nodes_removed: 1,
        };
        let run = RestartRun {
            samples: vec![sample(40_000, Some(30_000)), sample(50_000, None)],
            period_ns: RESTART_PERIOD_NS,
            steal_ms: None,
        };
        assert_eq!(run.restart_ns(), vec![40_000, 50_000]);
        assert_eq!(run.ready_ns(), vec![30_000]);
    }
}
