//! End to end: sensor frame published → the composer's command for it in the driver's hands,
//! through the three real module processes and a real composer process, with every CPU loaded by
//! the hog. The harness plays the driver: every 50 ms it publishes the next real sensor frame
//! (taking the clock just before) and waits, woken by the command topic, for the command of that
//! tick.
//!
//! Composers are measured in the same run, one after the other, on the same frames: the former
//! fixed offset (tick k composed 25 ms after sensor frame k, whatever has come) and composing on
//! the modules' answers (as soon as every active module has answered frame k, at the latest
//! 10 ms after it, the default), the latter also with the module processes at SCHED_FIFO 70. A command that does not come within 45 ms is counted
//! as missing, not as a sample.

use super::harness::{MODULE_ROLES, ModuleHarness, SensorScript};
use super::hog::CpuHog;
use anyhow::Context as _;
use frames::{ModuleControlFrame, TickPeriod};
use launch::node::{DEFAULT_COMPOSE_DEADLINE_MS, FORMER_FIXED_OFFSET_MS};
use map::scenario::Scenario;
use std::collections::BTreeMap;
use std::path::Path;

/// Sensor frames published and discarded before measuring (first connections, page faults).
pub const WARMUP_FRAMES: usize = 20;

/// How long after its sensor frame a command may come before it counts as missing.
pub const COMMAND_PATIENCE_NS: u64 = 45_000_000;

/// How the composer under test composes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ComposeSetting {
    /// `--compose` of `pfnav node composer`.
    pub compose: &'static str,
    /// `--compose-deadline-ms`.
    pub deadline_ms: u64,
    /// The module processes' SCHED_FIFO priority (0: the normal scheduler).
    pub module_priority: i32,
    /// The composer's, when not the built-in launch's (80).
    pub composer_priority: Option<i32>,
}

impl ComposeSetting {
    /// The settings compared: the former way first (fixed offset, the modules under the normal
    /// scheduler, as the launch then ran them), then composing on answers with the modules under
    /// the normal scheduler and at SCHED_FIFO 70 (as the built-in launch runs them now), which
    /// shows how much of the tail is the normal scheduler's wake-up of a module beside the hog;
    /// last every process under the normal scheduler, as a user without the right to SCHED_FIFO
    /// runs it (the built-in launch falls back to it, saying so, when SCHED_FIFO is refused).
    pub const COMPARED: [Self; 4] = [
        Self {
            compose: "fixed-offset",
            deadline_ms: FORMER_FIXED_OFFSET_MS,
            module_priority: 0,
            composer_priority: None,
        },
        Self {
            compose: "on-answers",
            deadline_ms: DEFAULT_COMPOSE_DEADLINE_MS,
            module_priority: 0,
            composer_priority: None,
        },
        Self {
            compose: "on-answers",
            deadline_ms: DEFAULT_COMPOSE_DEADLINE_MS,
            module_priority: 70,
            composer_priority: None,
        },
        Self {
            compose: "on-answers",
            deadline_ms: DEFAULT_COMPOSE_DEADLINE_MS,
            module_priority: 0,
            composer_priority: Some(0),
        },
    ];

    /// The key of its figures, e.g. `on_answers_10ms`, `on_answers_10ms_modules_fifo70` or
    /// `on_answers_10ms_unprivileged` (every process under the normal scheduler).
    pub fn key(self) -> String {
        let key = format!("{}_{}ms", self.compose.replace('-', "_"), self.deadline_ms);
        match (self.module_priority, self.composer_priority) {
            (0, Some(0)) => format!("{key}_unprivileged"),
            (0, _) => key,
            (p, _) => format!("{key}_modules_fifo{p}"),
        }
    }
}

/// One composer setting's samples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EndToEndSamples {
    /// The setting's key ([`ComposeSetting::key`]).
    pub key: String,
    /// Sensor publish → command in hand, ns.
    pub latency_ns: Vec<u64>,
    /// CPU time (user + system) of each process of the run over the measured frames, ns, by
    /// process (`composer`, `avoid`, `compass`, `mapnavi`); one that ended meanwhile is left out.
    pub cpu_ns: BTreeMap<String, u64>,
    /// Measured frames whose command did not come within [`COMMAND_PATIENCE_NS`].
    pub missing: u64,
    /// Steal the VM reported meanwhile, ms.
    pub steal_ms: Option<f64>,
}

/// The section's raw figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EndToEndRun {
    /// Measured frames per setting.
    pub frames: usize,
    /// Whether the CPU hog ran on every CPU meanwhile.
    pub loaded: bool,
    /// Per setting, in [`ComposeSetting::COMPARED`] order.
    pub settings: Vec<EndToEndSamples>,
}

/// Measures `frames` sensor frames of `scenario` per setting of [`ComposeSetting::COMPARED`].
pub fn measure(
    program: &Path,
    scenario_spec: &str,
    scenario: &Scenario,
    frames: usize,
) -> anyhow::Result<EndToEndRun> {
    let total = WARMUP_FRAMES + frames;
    let script = SensorScript::record(scenario, total)?;
    let cpus: Vec<usize> =
        (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect();
    let hog = CpuHog::start(&cpus).context("starting the CPU hog")?;
    let mut settings = Vec::new();
    for setting in ComposeSetting::COMPARED {
        match measure_setting(program, scenario_spec, &script, frames, setting) {
            Ok(samples) => settings.push(samples),
            Err(error) => {
                hog.stop();
                return Err(error.context(format!("composer {}", setting.key())));
            }
        }
    }
    let loaded = hog.stop().iter().all(|thread| thread.rounds > 0);
    Ok(EndToEndRun {
        frames,
        loaded,
        settings,
    })
}

fn measure_setting(
    program: &Path,
    scenario_spec: &str,
    script: &SensorScript,
    frames: usize,
    setting: ComposeSetting,
) -> anyhow::Result<EndToEndSamples> {
    let (_, first_control) = script.at(0);
    let mut harness = ModuleHarness::start_with_priority(
        program,
        scenario_spec,
        first_control,
        Some(setting.module_priority),
    )?;
    // Tick 0 a little ahead, so that the composer is in its loop when the first frame comes.
    let start_ns = ipc::monotonic_ns() + 10 * TickPeriod::DEFAULT.ns();
    let mut active_sent = script.active_at(0);
    let composer = harness.start_composer_at(
        setting.compose,
        setting.deadline_ms,
        setting.composer_priority,
        &active_sent,
        start_ns,
    )?;
    let mut processes: Vec<(&str, u32)> = vec![("composer", composer.pid())];
    for (slot, role) in MODULE_ROLES.iter().enumerate() {
        if let Some(pid) = harness.pid(slot) {
            processes.push((role.as_str(), pid));
        }
    }
    let mut window = None;
    let mut cpu_before = BTreeMap::new();
    let mut samples = EndToEndSamples {
        key: setting.key(),
        ..EndToEndSamples::default()
    };
    let mut control_sent: ModuleControlFrame = *first_control;
    for tick in 0..(WARMUP_FRAMES + frames) as u64 {
        let (mut sensors, control) = script.at(tick);
        if *control != control_sent {
            harness.publish_control(control)?;
            control_sent = *control;
        }
        let active = script.active_at(tick);
        if active.epoch != active_sent.epoch {
            composer.publish_active(&active)?;
            active_sent = active;
        }
        if tick as usize == WARMUP_FRAMES {
            window = Some(super::steal::StealWindow::open());
            cpu_before = cpu_of(&processes);
        }
        ipc::sleep_until_ns(start_ns + TickPeriod::DEFAULT.stamp_ns(tick));
        let sent_ns = harness.publish_sensors(&mut sensors)?;
        let received = composer.command_for(tick, sent_ns + COMMAND_PATIENCE_NS)?;
        if tick as usize >= WARMUP_FRAMES {
            match received {
                Some(at_ns) => samples.latency_ns.push(at_ns - sent_ns),
                None => samples.missing += 1,
            }
        }
    }
    samples.steal_ms = window.and_then(|w| w.steal_ms());
    let cpu_after = cpu_of(&processes);
    samples.cpu_ns = cpu_before
        .iter()
        .filter_map(|(name, before)| Some((name.clone(), cpu_after.get(name)? - before)))
        .collect();
    drop(composer);
    drop(harness);
    Ok(samples)
}

/// Each process's CPU time so far, ns, by name (one that is gone is left out).
fn cpu_of(processes: &[(&str, u32)]) -> BTreeMap<String, u64> {
    processes
        .iter()
        .filter_map(|&(name, pid)| Some((name.to_owned(), super::cpu::process_cpu_ns(pid)?)))
        .collect()
}
