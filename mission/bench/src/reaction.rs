//! Module reaction: how long the three real module processes take to answer a sensor frame.
//!
//! The harness ([`super::harness::ModuleHarness`]) plays the driver: every period it publishes the
//! next real sensor frame and takes the clock (CLOCK_MONOTONIC, system-wide, so comparable across
//! processes) just before the publish. Each module process wakes on it, steps its module and
//! stamps its `PotentialFrame` with the clock just before publishing it (real-time mode). Per
//! module, two figures:
//!
//! - **published**: sensor publish → the module's stamp. One hop plus the module's work: the
//!   figure to set beside the transport's one-way floor.
//! - **received**: sensor publish → the frame in the harness's hands (woken by a blocking
//!   [`ipc::Waiter`], as the composer would be). A round trip plus the work: the figure to set
//!   beside twice the one-way floor.
//!
//! Everything runs under SCHED_OTHER, unpinned, as the built-in launch runs the modules. Two
//! figures of the same section explain the result: each module's work alone (its `step` on the
//! same frames, timed in this process), and the iceoryx2 floor paced like the sensor frames (a
//! ping-pong with the same period, so both sides sleep between messages as the modules do; a
//! back-to-back ping-pong keeps its CPUs awake and hot, which the modules' CPUs are not).

use super::harness::{MODULE_ROLES, ModuleHarness, SensorScript};
use super::stats::LatencyStats;
use anyhow::Context as _;
use frames::ModuleControlFrame;
use ipc::WaitOutcome;
use map::scenario::Scenario;
use modules::{
    Avoid, AvoidConfig, Behaviour, Compass, CompassConfig, MapNavi, MapNaviConfig, ModuleInput,
};
use std::path::Path;
use std::time::Duration;

/// Sensor frames published and discarded before measuring (first connections, page faults).
pub const WARMUP_FRAMES: usize = 20;

/// Most round trips of the paced floor (at 50 ms each they are costly).
pub const PACED_FLOOR_MAX: usize = 1_000;

/// How long the harness waits for the three answers to one frame before counting the missing
/// ones and moving on.
pub const ANSWER_PATIENCE: Duration = Duration::from_secs(1);

/// How much to measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReactionOptions {
    /// Measured sensor frames.
    pub frames: usize,
    /// Period of the sensor frames, in ns.
    pub period_ns: u64,
}

/// One module's samples.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ModuleSamples {
    /// The module's role name (`avoid`, `compass`, `mapnavi`).
    pub module: String,
    /// Sensor publish → the module's frame stamped at its publish, ns.
    pub published_ns: Vec<u64>,
    /// Sensor publish → the frame received by the harness, ns.
    pub received_ns: Vec<u64>,
    /// Measured sensor frames it did not answer within [`ANSWER_PATIENCE`].
    pub missed: u64,
    /// Its `step` alone on the same frames, timed in the benchmark's process, ns.
    pub work_ns: Vec<u64>,
}

/// What the module-reaction section measured.
#[derive(Clone, Debug, PartialEq)]
pub struct ReactionRun {
    /// Period of the sensor frames, in ns.
    pub period_ns: u64,
    /// Measured sensor frames.
    pub frames: usize,
    /// One entry per module, in [`MODULE_ROLES`] order.
    pub modules: Vec<ModuleSamples>,
    /// The iceoryx2 floor at the same period: one-way latencies (round trip / 2), ns.
    pub paced_floor_one_way_ns: Vec<u64>,
    /// Steal the VM reported meanwhile, in ms over all CPUs.
    pub steal_ms: Option<f64>,
}

/// One module's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleStats {
    /// The module's role name.
    pub module: String,
    /// Of [`ModuleSamples::published_ns`].
    pub published: LatencyStats,
    /// Of [`ModuleSamples::received_ns`].
    pub received: LatencyStats,
    /// Of [`ModuleSamples::work_ns`], if timed.
    pub work: Option<LatencyStats>,
    /// Unanswered frames.
    pub missed: u64,
}

/// Per module that answered at least once: the statistics of its samples.
pub fn module_stats(run: &ReactionRun) -> Vec<ModuleStats> {
    run.modules
        .iter()
        .filter_map(|m| {
            Some(ModuleStats {
                module: m.module.clone(),
                published: LatencyStats::from_ns(&m.published_ns)?,
                received: LatencyStats::from_ns(&m.received_ns)?,
                work: LatencyStats::from_ns(&m.work_ns),
                missed: m.missed,
            })
        })
        .collect()
}

/// The answer to one sensor frame, from one module: its stamp and when the harness had it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Answer {
    /// The module's stamp (clock at its publish), ns.
    pub stamped_ns: u64,
    /// When the harness had the frame, ns.
    pub received_ns: u64,
}

/// Adds one frame's answers to `samples` (one per module, in slot order): sent at `sent_ns`;
/// an unanswered module counts a miss. A stamp before the send (it cannot be, on one clock) is
/// clamped to 0 rather than wrapped.
pub fn record_answers(samples: &mut [ModuleSamples], sent_ns: u64, answers: &[Option<Answer>]) {
    for (module, answer) in samples.iter_mut().zip(answers) {
        match answer {
            Some(a) => {
                module
                    .published_ns
                    .push(a.stamped_ns.saturating_sub(sent_ns));
                module
                    .received_ns
                    .push(a.received_ns.saturating_sub(sent_ns));
            }
            None => module.missed += 1,
        }
    }
}

/// Measures module reaction on `scenario` (whose spec the module processes load): starts the
/// three module processes under a run of their own with `program` (normally the running
/// `pfnav`), then publishes [`WARMUP_FRAMES`] + `options.frames` sensor frames of the scenario,
/// one per `options.period_ns` on an absolute grid, waiting after each for the three answers.
pub fn measure(
    program: &Path,
    scenario_spec: &str,
    scenario: &Scenario,
    options: ReactionOptions,
) -> anyhow::Result<ReactionRun> {
    let total = WARMUP_FRAMES + options.frames;
    let script = SensorScript::record(scenario, total)?;
    let work = module_work(&script, total);
    let paced_floor_one_way_ns = super::transport::measure_paced_iceoryx2(
        program,
        options.frames.min(PACED_FLOOR_MAX),
        options.period_ns,
    )
    .context("measuring the paced iceoryx2 floor")?;
    let (_, first_control) = script.at(0);
    let harness = ModuleHarness::start(program, scenario_spec, first_control)?;
    let window = super::steal::StealWindow::open();
    let mut samples: Vec<ModuleSamples> = MODULE_ROLES
        .iter()
        .zip(work)
        .map(|(role, work_ns)| ModuleSamples {
            module: role.as_str().to_owned(),
            work_ns,
            ..ModuleSamples::default()
        })
        .collect();
    let mut control_sent: ModuleControlFrame = *first_control;
    let start_ns = ipc::monotonic_ns() + options.period_ns;
    for tick in 0..total as u64 {
        let (mut sensors, control) = script.at(tick);
        // A new control goes out a period ahead of its sensors: its wake-up is not measured.
        if *control != control_sent {
            harness.publish_control(control)?;
            control_sent = *control;
        }
        ipc::sleep_until_ns(start_ns + tick * options.period_ns);
        let sent_ns = harness.publish_sensors(&mut sensors)?;
        let answers = collect_answers(&harness, tick)?;
        if tick as usize >= WARMUP_FRAMES {
            record_answers(&mut samples, sent_ns, &answers);
        }
    }
    let steal_ms = window.steal_ms();
    drop(harness);
    Ok(ReactionRun {
        period_ns: options.period_ns,
        frames: options.frames,
        modules: samples,
        paced_floor_one_way_ns,
        steal_ms,
    })
}

/// Each module's `step` on the script's first `ticks` frames, timed one by one (after the
/// warm-up frames), in [`MODULE_ROLES`] order, ns.
fn module_work(script: &SensorScript, ticks: usize) -> [Vec<u64>; 3] {
    let mut behaviours: [Box<dyn Behaviour>; 3] = [
        Box::new(Avoid::new(AvoidConfig::DEFAULT)),
        Box::new(Compass::new(CompassConfig::DEFAULT)),
        Box::new(MapNavi::new(MapNaviConfig::DEFAULT)),
    ];
    let mut work: [Vec<u64>; 3] = Default::default();
    for tick in 0..ticks as u64 {
        let (sensors, control) = script.at(tick);
        let input = ModuleInput {
            sensors: &sensors,
            control,
        };
        for (behaviour, samples) in behaviours.iter_mut().zip(work.iter_mut()) {
            let started = ipc::monotonic_ns();
            std::hint::black_box(behaviour.step(std::hint::black_box(&input)));
            let done = ipc::monotonic_ns();
            if tick as usize >= WARMUP_FRAMES {
                samples.push(done - started);
            }
        }
    }
    work
}

/// Waits for the three modules' frames of `tick`, each taken with the clock as it is drained.
fn collect_answers(harness: &ModuleHarness, tick: u64) -> anyhow::Result<[Option<Answer>; 3]> {
    let mut answers = [None; 3];
    let deadline_ns = ipc::monotonic_ns() + ANSWER_PATIENCE.as_nanos() as u64;
    loop {
        harness.drain_potentials(|slot, frame| {
            if frame.header.tick == tick && answers[slot].is_none() {
                answers[slot] = Some(Answer {
                    stamped_ns: frame.header.stamp_ns,
                    received_ns: ipc::monotonic_ns(),
                });
            }
        });
        if answers.iter().all(Option::is_some) {
            return Ok(answers);
        }
        let now = ipc::monotonic_ns();
        if now >= deadline_ns {
            return Ok(answers);
        }
        let outcome = harness
            .wait(Duration::from_nanos(deadline_ns - now), false)
            .context("waiting for module frames")?;
        if let WaitOutcome::TerminationRequested = outcome {
            anyhow::bail!("interrupted");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples() -> Vec<ModuleSamples> {
        ["avoid", "compass", "mapnavi"]
            .iter()
            .map(|m| ModuleSamples {
                module: (*m).to_owned(),
                ..ModuleSamples::default()
            })
            .collect()
    }

    #[test]
    fn answers_become_published_and_received_latencies_and_silence_a_miss() {
        let mut samples = samples();
        let answer = |stamped_ns, received_ns| {
            Some(Answer {
                stamped_ns,
                received_ns,
            })
        };
        record_answers(
            &mut samples,
            1_000,
            &[answer(1_030, 1_050), None, answer(1_100, 1_160)],
        );
        assert_eq!(samples[0].published_ns, vec![30]);
        assert_eq!(samples[0].received_ns, vec![50]);
        assert_eq!(samples[1].missed, 1);
        assert!(samples[1].published_ns.is_empty());
        assert_eq!(samples[2].received_ns, vec![160]);
    }

    #[test]
    fn a_stamp_before_the_send_is_zero_not_a_huge_number() {
        let mut samples = samples();
        let early = Some(Answer {
            stamped_ns: 900,
            received_ns: 1_200,
        });
        record_answers(&mut samples, 1_000, &[early, early, early]);
        assert_eq!(samples[0].published_ns, vec![0]);
        assert_eq!(samples[0].received_ns, vec![200]);
    }

    #[test]
    fn statistics_leave_out_a_module_that_never_answered() {
        let mut samples = samples();
        let answer = Some(Answer {
            stamped_ns: 2_000,
            received_ns: 3_000,
        });
        record_answers(&mut samples, 1_000, &[answer, None, answer]);
        samples[0].work_ns = vec![500];
        let run = ReactionRun {
            period_ns: 5_000_000,
            frames: 1,
            modules: samples,
            paced_floor_one_way_ns: vec![],
            steal_ms: None,
        };
        let stats = module_stats(&run);
        let names: Vec<&str> = stats.iter().map(|s| s.module.as_str()).collect();
        assert_eq!(names, ["avoid", "mapnavi"]);
        assert_eq!(stats[0].published.p50_us, 1.0);
        assert_eq!(stats[0].received.p50_us, 2.0);
        assert_eq!(stats[0].work.map(|w| w.p50_us), Some(0.5));
        assert_eq!(stats[1].work, None);
    }
}
