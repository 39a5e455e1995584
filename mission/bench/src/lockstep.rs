//! Lockstep throughput through the full process set: supervised lockstep runs
//! ([`launch::supervisor::supervise`], the built-in launch) of the default scenario, ticks per
//! second of wall time, in two settings run one after the other in the same section: every
//! process spinning briefly before it blocks ([`Setting::Spin`], the default,
//! `ipc::Spin`) and every process blocking at once ([`Setting::Block`], the former way).
//!
//! The headline is the whole run: steps over the wall time of a supervised run, start and stop
//! of the six processes included. To tell the two apart, short runs of a second scenario are
//! interleaved with the long ones and `wall_s = start-up + steps / rate` is fitted over all runs
//! of a setting by least squares ([`fit_wall`]): the slope is the start-up-free rate, the
//! intercept the fixed cost of a run. Each run also counts the context switches and the CPU time
//! of its processes (`getrusage(RUSAGE_CHILDREN)` before and after: the supervisor runs in this
//! process and reaps every child), so a tick's wake-ups are counted, not guessed.

use anyhow::Context as _;
use launch::launch::Launch;
use launch::node::Mode;
use launch::supervisor::{SuperviseOptions, supervise};
use mission::engine::RunMethod;

/// The short scenario whose runs separate the fixed cost from the per-tick one.
pub const SHORT_SCENARIO: &str = "small";

/// How the processes of a lockstep run wait.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Setting {
    /// Re-check the input for up to [`launch::supervisor::DEFAULT_LOCKSTEP_SPIN_US`] (yielding
    /// the CPU each round) before blocking: the default.
    Spin,
    /// Block in the iceoryx2 wait at once: the former way.
    Block,
}

impl Setting {
    /// Both, in the order they run.
    pub const ALL: [Self; 2] = [Self::Spin, Self::Block];

    /// Short name for tables and keys.
    pub fn name(self) -> &'static str {
        match self {
            Self::Spin => "spin",
            Self::Block => "block",
        }
    }

    /// The spin budget given to the supervisor, µs.
    pub fn spin_us(self) -> u64 {
        match self {
            Self::Spin => launch::supervisor::DEFAULT_LOCKSTEP_SPIN_US,
            Self::Block => 0,
        }
    }
}

/// What the children of this process used: context switches and CPU time
/// (`getrusage(RUSAGE_CHILDREN)`, children reaped so far).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct ChildUsage {
    voluntary: u64,
    involuntary: u64,
    cpu_s: f64,
}

impl ChildUsage {
    fn now() -> Self {
        // SAFETY: getrusage writes one rusage struct we own; RUSAGE_CHILDREN is a valid target.
        let usage = unsafe {
            let mut usage = std::mem::zeroed::<libc::rusage>();
            if libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) != 0 {
                return Self::default();
            }
            usage
        };
        let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        Self {
            voluntary: usage.ru_nvcsw as u64,
            involuntary: usage.ru_nivcsw as u64,
            cpu_s: seconds(usage.ru_utime) + seconds(usage.ru_stime),
        }
    }

    fn since(self, before: Self) -> Self {
        Self {
            voluntary: self.voluntary.saturating_sub(before.voluntary),
            involuntary: self.involuntary.saturating_sub(before.involuntary),
            cpu_s: (self.cpu_s - before.cpu_s).max(0.0),
        }
    }
}

/// One supervised run.
#[derive(Clone, Debug, PartialEq)]
pub struct LockstepRun {
    /// How its processes waited.
    pub setting: Setting,
    /// The scenario.
    pub scenario: String,
    /// Ticks run.
    pub steps: u64,
    /// Wall time of the whole supervised run (start, ticks, stop), in s.
    pub wall_s: f64,
    /// Whether the robot reached the goal (a run that did not is still a valid timing).
    pub reached_goal: bool,
    /// Its trajectory hash (both settings must drive the same trajectory).
    pub trajectory_hash: String,
    /// Voluntary context switches of its processes (each a block that was woken).
    pub voluntary_switches: u64,
    /// Involuntary ones (preempted).
    pub involuntary_switches: u64,
    /// CPU time of its processes, user and system, in s.
    pub cpu_s: f64,
}

/// The least-squares line `wall_s = startup_s + steps / ticks_per_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallFit {
    /// Fixed cost of a run (start and stop of the process set), in s.
    pub startup_s: f64,
    /// Ticks per second once running.
    pub ticks_per_s: f64,
}

/// Fits `wall = a + b · steps` to `(steps, wall_s)` points by least squares; `None` with fewer
/// than two distinct step counts or a slope that is not positive (no rate to speak of).
pub fn fit_wall(points: &[(u64, f64)]) -> Option<WallFit> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mean_x = points.iter().map(|p| p.0 as f64).sum::<f64>() / n;
    let mean_y = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 as f64 - mean_x).powi(2)).sum();
    let sxy: f64 = points
        .iter()
        .map(|p| (p.0 as f64 - mean_x) * (p.1 - mean_y))
        .sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    if slope <= 0.0 {
        return None;
    }
    Some(WallFit {
        startup_s: mean_y - slope * mean_x,
        ticks_per_s: 1.0 / slope,
    })
}

/// What the lockstep section measured.
#[derive(Clone, Debug, PartialEq)]
pub struct LockstepThroughput {
    /// The main scenario.
    pub scenario: String,
    /// Every run, in order.
    pub runs: Vec<LockstepRun>,
    /// Steal the VM reported meanwhile, in ms over all CPUs.
    pub steal_ms: Option<f64>,
}

/// The figures of one setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettingFigures {
    /// Steps over wall time of the main scenario's runs, start and stop included.
    pub ticks_per_s: f64,
    /// Runs of the main scenario.
    pub runs: usize,
    /// The fit over every run of the setting ([`fit_wall`]).
    pub fit: Option<WallFit>,
    /// Context switches (voluntary, involuntary) of the processes per tick, main scenario.
    pub voluntary_per_tick: f64,
    /// Involuntary context switches per tick.
    pub involuntary_per_tick: f64,
    /// CPU time of the processes per tick, µs (over 2 CPUs it may exceed the wall time).
    pub cpu_us_per_tick: f64,
    /// Whether every run of the main scenario drove the same trajectory hash.
    pub same_hash: bool,
}

impl LockstepThroughput {
    fn main_of(&self, setting: Setting) -> impl Iterator<Item = &LockstepRun> {
        self.runs
            .iter()
            .filter(move |r| r.setting == setting && r.scenario == self.scenario)
    }

    /// Steps over wall time of the main scenario's runs in `setting`, start-up included.
    pub fn ticks_per_s(&self, setting: Setting) -> Option<f64> {
        let (steps, wall) = self
            .main_of(setting)
            .fold((0, 0.0), |(s, w), r| (s + r.steps, w + r.wall_s));
        (wall > 0.0).then(|| steps as f64 / wall)
    }

    /// The fit over every run of `setting` ([`fit_wall`]).
    pub fn fit(&self, setting: Setting) -> Option<WallFit> {
        let points: Vec<(u64, f64)> = self
            .runs
            .iter()
            .filter(|r| r.setting == setting)
            .map(|r| (r.steps, r.wall_s))
            .collect();
        fit_wall(&points)
    }

    /// Runs of the main scenario in `setting`.
    pub fn main_runs(&self, setting: Setting) -> usize {
        self.main_of(setting).count()
    }

    /// Whether every run of the main scenario, in every setting, drove the same trajectory.
    pub fn same_hash(&self) -> bool {
        let mut main = self.runs.iter().filter(|r| r.scenario == self.scenario);
        let first = main.next().map(|r| r.trajectory_hash.clone());
        main.all(|r| Some(&r.trajectory_hash) == first.as_ref())
    }

    /// Every figure of `setting`; `None` when it has no run of the main scenario.
    pub fn figures(&self, setting: Setting) -> Option<SettingFigures> {
        let runs: Vec<&LockstepRun> = self.main_of(setting).collect();
        let steps: u64 = runs.iter().map(|r| r.steps).sum();
        if runs.is_empty() || steps == 0 {
            return None;
        }
        let per_tick = |v: f64| v / steps as f64;
        Some(SettingFigures {
            ticks_per_s: self.ticks_per_s(setting)?,
            runs: runs.len(),
            fit: self.fit(setting),
            voluntary_per_tick: per_tick(runs.iter().map(|r| r.voluntary_switches as f64).sum()),
            involuntary_per_tick: per_tick(
                runs.iter().map(|r| r.involuntary_switches as f64).sum(),
            ),
            cpu_us_per_tick: per_tick(runs.iter().map(|r| r.cpu_s).sum::<f64>() * 1e6),
            same_hash: runs
                .iter()
                .all(|r| r.trajectory_hash == runs[0].trajectory_hash),
        })
    }
}

/// Runs `runs` supervised lockstep runs of `scenario_spec` and as many of [`SHORT_SCENARIO`]
/// in every [`Setting`], interleaved (every seed is the same seed 1, so that every run of a
/// scenario drives the same trajectory). Needs the running binary to be `pfnav` (the
/// supervisor starts `current_exe node ...`).
pub fn measure(scenario_spec: &str, runs: u32) -> anyhow::Result<LockstepThroughput> {
    let launch = Launch::builtin();
    let window = super::steal::StealWindow::open();
    let mut measured = Vec::new();
    let seed = 1;
    for _ in 0..runs {
        for spec in [scenario_spec, SHORT_SCENARIO] {
            let scenario = map::scenario::load(spec)?;
            for setting in Setting::ALL {
                let options = SuperviseOptions {
                    scenario_spec: spec.to_owned(),
                    method: RunMethod::Pf,
                    seed,
                    mode: Mode::Lockstep,
                    progress: false,
                    chaos: Vec::new(),
                    record: None,
                    foxglove: None,
                    ros2: false,
                    lockstep_spin_us: setting.spin_us(),
                    host: None,
                };
                let before = ChildUsage::now();
                let run = supervise(&scenario, &launch, &options).with_context(|| {
                    format!(
                        "supervised lockstep run of {spec}, seed {seed}, {}",
                        setting.name()
                    )
                })?;
                let usage = ChildUsage::now().since(before);
                measured.push(LockstepRun {
                    setting,
                    scenario: spec.to_owned(),
                    steps: run.summary.steps,
                    wall_s: run.wall_s,
                    reached_goal: run.summary.reached_goal,
                    trajectory_hash: run.summary.trajectory_hash.clone(),
                    voluntary_switches: usage.voluntary,
                    involuntary_switches: usage.involuntary,
                    cpu_s: usage.cpu_s,
                });
            }
        }
    }
    Ok(LockstepThroughput {
        scenario: scenario_spec.to_owned(),
        runs: measured,
        steal_ms: window.steal_ms(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fixed_start_up_and_a_constant_rate_are_recovered_exactly() {
        // 0.15 s of start-up, 6,000 ticks/s.
        let wall = |steps: u64| 0.15 + steps as f64 / 6_000.0;
        let points = [(2_600, wall(2_600)), (250, wall(250)), (2_700, wall(2_700))];
        let fit = fit_wall(&points).unwrap();
        assert!((fit.startup_s - 0.15).abs() < 1e-9, "{fit:?}");
        assert!((fit.ticks_per_s - 6_000.0).abs() < 1e-6, "{fit:?}");
    }

    #[test]
    fn no_fit_without_two_step_counts_or_with_time_going_down() {
        assert_eq!(fit_wall(&[]), None);
        assert_eq!(fit_wall(&[(100, 1.0)]), None);
        assert_eq!(fit_wall(&[(100, 1.0), (100, 1.2)]), None);
        assert_eq!(fit_wall(&[(100, 1.0), (200, 0.5)]), None);
    }

    #[test]
    fn the_figures_of_a_setting_count_only_its_runs_of_the_main_scenario() {
        let run = |setting, scenario: &str, steps, wall_s, hash: &str| LockstepRun {
            setting,
            scenario: scenario.to_owned(),
            steps,
            wall_s,
            reached_goal: true,
            trajectory_hash: hash.to_owned(),
            voluntary_switches: steps * 6,
            involuntary_switches: steps,
            cpu_s: steps as f64 * 1e-4,
        };
        let figures = LockstepThroughput {
            scenario: "corridor".to_owned(),
            runs: vec![
                run(Setting::Spin, "corridor", 3_000, 0.3, "a"),
                run(Setting::Block, "corridor", 3_000, 0.6, "a"),
                run(Setting::Spin, "small", 250, 0.05, "b"),
                run(Setting::Block, "small", 250, 0.15, "b"),
                run(Setting::Spin, "corridor", 3_000, 0.3, "a"),
                run(Setting::Block, "corridor", 3_000, 0.4, "c"),
            ],
            steal_ms: None,
        };
        assert_eq!(figures.ticks_per_s(Setting::Spin), Some(10_000.0));
        assert_eq!(figures.ticks_per_s(Setting::Block), Some(6_000.0));
        assert_eq!(figures.main_runs(Setting::Spin), 2);
        let spin = figures.figures(Setting::Spin).unwrap();
        assert_eq!(spin.voluntary_per_tick, 6.0);
        assert_eq!(spin.involuntary_per_tick, 1.0);
        assert!((spin.cpu_us_per_tick - 100.0).abs() < 1e-9);
        assert!(spin.same_hash);
        assert!(spin.fit.is_some());
        assert!(!figures.figures(Setting::Block).unwrap().same_hash);
        let empty = LockstepThroughput {
            runs: Vec::new(),
            ..figures
        };
        assert_eq!(empty.figures(Setting::Spin), None);
    }
}
