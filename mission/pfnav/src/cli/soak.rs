//! `pfnav soak`: real-time missions back to back, as `pfnav run --realtime` runs them (with a
//! recorder and a Foxglove bridge, so that every kind of process is there), while random processes
//! are killed with SIGKILL at random moments. It reports what a long life under faults does to
//! the product: kills against restarts, anything unsafe, goals missed, and whether memory, file
//! descriptors or shared-memory entries grow.
//!
//! Each mission is a child `pfnav run` (this same binary), watched from outside through `/proc`:
//! every 250 ms the soak lists the supervisor's children, notes each one's resident memory and
//! open descriptors, and, when the next kill is due and the run has been steady for
//! [`KILL_AFTER_STEADY`], picks one of the processes the launch restarts (never the driver: its
//! death ends the run by design) and kills it. The missions'
//! own summaries (`--json`) give restarts, unsafe commands, collisions and the goal.
//!
//! Growth is judged per process over its own life, on "steady" samples only (every process of
//! the run up and at least [`STEADY_AGE`] old), as the level at its end against the level at
//! its start (each the median of a few samples, so that one sample taken while a restart is in
//! flight is not a change): memory from [`WARM_UP`] into its life, descriptors from once every
//! role killed while it lived has been restarted once (see [`Growth`]). A process that lives
//! through its neighbours' restarts must come out of them with what it went in with. Once a
//! mission ends its processes are judged and their samples let go, so the soak's own memory
//! stays flat however long it runs.

use anyhow::{Context, bail};
use bench::steal::{CpuTimes, read_cpu_times};
use launch::launch::{Launch, RestartPolicy};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{BTreeMap, HashMap};
use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Arguments of `pfnav soak`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Example: pfnav soak --duration 10m --chaos-every 5s

Each mission is `pfnav run --realtime SCENARIO --record ... --foxglove 127.0.0.1:0 --json`; the
scenarios are taken in turn, mission i with seed SEED+i. Processes killed: the modules, the
composer, the recorder and the Foxglove bridge (whatever the launch restarts; the driver never),
each once its run has been steady for 2 s (every process up for at least 1 s): a process that
dies while its run starts fails that run, by design.

Reported: kills, restarts, unsafe_commands, collisions, goals reached of missions,
rss_growth_pct and fd_growth of every process (over its own life, steady samples), shm_growth
(your entries in /dev/shm and your iceoryx2 roots, end against start) and leftover_files (files a
mission's run left behind), with the CPU time the VM lost to its neighbours (steal).

Exit status: 0 every target met (no unsafe command, no collision, every goal reached, RSS growth
under 10 %, fd and shm growth 0, nothing left behind); 3 anything unsafe; 1 another target
missed; 2 an error (a mission that could not run).")]
pub struct SoakArgs {
    /// Scenarios to run in turn: built-in names or files (every built-in one when none).
    pub scenarios: Vec<String>,
    /// How long to start missions for (10m, 1h, 90s); the mission going at the end finishes.
    #[arg(long, default_value = "10m", value_parser = humantime::parse_duration)]
    pub duration: Duration,
    /// The mean time between kills (each gap is drawn uniformly from half to one and a half of
    /// it); 0s for no kills.
    #[arg(long, default_value = "5s", value_parser = humantime::parse_duration)]
    pub chaos_every: Duration,
    /// Seed of the kills (their times and victims) and of the missions (mission i: SEED+i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Decision making of every mission (as `pfnav run --method`).
    #[arg(long, default_value = "pf")]
    pub method: String,
    /// A launch description instead of the built-in one (as `pfnav run --launch`).
    #[arg(long, value_name = "FILE")]
    pub launch: Option<PathBuf>,
    /// Print the report as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// How often the soak looks at the processes (and may kill one).
const SAMPLE_EVERY: Duration = Duration::from_millis(250);
/// A sample counts for growth only when every process of the run is at least this old: a
/// restart in flight changes the supervisor's descriptors for a moment.
pub const STEADY_AGE: Duration = Duration::from_secs(1);
/// A kill falls only on a run that has been steady this long: every process present and past
/// its start. A process that dies while its run starts fails the run by design (the supervisor
/// starts nothing it cannot bring up), which is not what the soak measures.
pub const KILL_AFTER_STEADY: Duration = Duration::from_secs(2);
/// Growth is counted from the first steady sample this far into a process's life, once it has
/// mapped its shared memory and filled its buffers.
pub const WARM_UP: Duration = Duration::from_secs(3);
/// A process's growth is judged only when its steady samples span this long.
pub const MIN_SPAN: Duration = Duration::from_secs(5);
/// The RSS growth allowed to every process, percent.
pub const RSS_GROWTH_LIMIT_PCT: f64 = 10.0;

/// Set by SIGINT or SIGTERM: start no new mission, and report.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_interrupt(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::Relaxed);
}

/// One look at a process: when (since the soak started), its resident memory and descriptors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Since the soak started.
    pub at: Duration,
    /// Resident memory, kB.
    pub rss_kb: u64,
    /// Open file descriptors.
    pub fds: u64,
}

/// A process's life as the soak saw it.
#[derive(Clone, Debug)]
pub struct Life {
    /// What it is: a role (`avoid`, `recorder`, ...), `supervisor` or `janitor`.
    pub role: String,
    /// When the soak first saw it.
    pub born: Duration,
    /// When a process of a role was last killed for the first time in its mission, while it
    /// lived (`None`: no such kill).
    pub first_kill: Option<Duration>,
    /// Its steady samples, in time order.
    pub steady: Vec<Sample>,
}

/// What a process's life shows. Memory counts from its first steady sample after [`WARM_UP`];
/// descriptors from its first steady sample once every role killed while it lived has been
/// restarted once (the supervisor holds two more descriptors after the first restart of each
/// role, and no more after that role's later restarts: measured, 153 → 155 at avoid's first of
/// six restarts; a step per role, not a leak, shown as [`Growth::fd_step`]), to its last.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Growth {
    /// RSS at the first and the last sample, kB.
    pub rss_first_kb: u64,
    pub rss_last_kb: u64,
    /// Descriptors after warm-up, after the first restart and at the last sample.
    pub fds_warm: u64,
    pub fds_settled: u64,
    pub fds_last: u64,
}

impl Growth {
    /// RSS growth, percent of the first sample.
    pub fn rss_pct(&self) -> f64 {
        if self.rss_first_kb == 0 {
            return 0.0;
        }
        (self.rss_last_kb as f64 - self.rss_first_kb as f64) * 100.0 / self.rss_first_kb as f64
    }

    /// Descriptors gained from the first restart of the last role killed for the first time
    /// while it lived (or its warm-up, when none was) to its end (negative: closed): what a
    /// leak, which grows with time or with its neighbours' restarts, shows.
    pub fn fds(&self) -> i64 {
        self.fds_last as i64 - self.fds_settled as i64
    }

    /// Descriptors gained over the first restart of each role while it lived.
    pub fn fd_step(&self) -> i64 {
        self.fds_settled as i64 - self.fds_warm as i64
    }
}

impl Life {
    /// Its growth, or `None` when its steady samples from the first one that counts span less
    /// than [`MIN_SPAN`] (it lived too briefly to tell).
    pub fn growth(&self) -> Option<Growth> {
        let warm = self.born + WARM_UP;
        let warm_from = self.steady.iter().position(|s| s.at >= warm)?;
        let settled_at = self.first_kill.map_or(warm, |kill| kill.max(warm));
        let settled_from = self.steady.iter().position(|s| s.at >= settled_at)?;
        let (settled, last) = (&self.steady[settled_from], self.steady.last()?);
        if last.at.saturating_sub(settled.at) < MIN_SPAN {
            return None;
        }
        let warm = &self.steady[warm_from..];
        let settled = &self.steady[settled_from..];
        let rss = |s: &Sample| s.rss_kb;
        let fds = |s: &Sample| s.fds;
        Some(Growth {
            rss_first_kb: level(head(warm), rss),
            rss_last_kb: level(tail(warm), rss),
            fds_warm: level(head(warm), fds),
            fds_settled: level(head(settled), fds),
            fds_last: level(tail(settled), fds),
        })
    }
}

/// A level is read from this many samples (2 s) at most, so that a restart in flight at one
/// sample (the supervisor's descriptors move by two for a moment) does not read as growth.
const LEVEL_SAMPLES: usize = 8;

/// The first samples of `samples` that make a level: [`LEVEL_SAMPLES`], or half of them when
/// there are fewer than twice that (the first and the last level never share a sample).
fn head(samples: &[Sample]) -> &[Sample] {
    &samples[..(samples.len() / 2).clamp(1, LEVEL_SAMPLES)]
}

/// The last samples of `samples` that make a level (see [`head`]).
fn tail(samples: &[Sample]) -> &[Sample] {
    &samples[samples.len() - (samples.len() / 2).clamp(1, LEVEL_SAMPLES)..]
}

/// The median of `value` over `samples` (the lower middle of an even count).
fn level(samples: &[Sample], value: impl Fn(&Sample) -> u64) -> u64 {
    let mut values = [0u64; LEVEL_SAMPLES];
    for (slot, sample) in values.iter_mut().zip(samples) {
        *slot = value(sample);
    }
    let values = &mut values[..samples.len().min(LEVEL_SAMPLES)];
    values.sort_unstable();
    values[(values.len() - 1) / 2]
}

/// A process once its life is over: what it was and what its life showed (see
/// [`Life::growth`]). Its samples are let go, so that the soak's own memory does not grow with
/// the processes it watches.
#[derive(Clone, Debug)]
pub struct Judged {
    /// As [`Life::role`].
    pub role: String,
    /// Its growth, if it lived long enough to tell.
    pub growth: Option<Growth>,
}

impl From<&Life> for Judged {
    fn from(life: &Life) -> Self {
        Self {
            role: life.role.clone(),
            growth: life.growth(),
        }
    }
}

/// The growth of every process of one role over the soak.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RoleGrowth {
    /// The role.
    pub role: String,
    /// Processes of it seen (every generation of every mission).
    pub processes: u32,
    /// Of those, the ones that lived long enough to judge.
    pub judged: u32,
    /// The largest RSS growth of one of them over its life, percent.
    pub rss_growth_pct: f64,
    /// The most descriptors one of them gained over its life (see [`Growth::fds`]).
    pub fd_growth: i64,
    /// The most descriptors one of them gained over the first restarts of the roles.
    pub fd_step: i64,
    /// RSS of the first judged process at its first sample and of the last at its last, kB:
    /// across the whole soak (different processes, maybe different scenarios).
    pub rss_first_kb: u64,
    pub rss_last_kb: u64,
}

/// Sums lives up by role, in role-name order.
pub fn by_role(lives: &[Judged]) -> Vec<RoleGrowth> {
    let mut roles: BTreeMap<&str, RoleGrowth> = BTreeMap::new();
    for life in lives {
        let entry = roles
            .entry(life.role.as_str())
            .or_insert_with(|| RoleGrowth {
                role: life.role.clone(),
                processes: 0,
                judged: 0,
                rss_growth_pct: 0.0,
                fd_growth: 0,
                fd_step: 0,
                rss_first_kb: 0,
                rss_last_kb: 0,
            });
        entry.processes += 1;
        let Some(growth) = life.growth else {
            continue;
        };
        if entry.judged == 0 {
            entry.rss_first_kb = growth.rss_first_kb;
            entry.rss_growth_pct = growth.rss_pct();
            entry.fd_growth = growth.fds();
            entry.fd_step = growth.fd_step();
        } else {
            entry.rss_growth_pct = entry.rss_growth_pct.max(growth.rss_pct());
            entry.fd_growth = entry.fd_growth.max(growth.fds());
            entry.fd_step = entry.fd_step.max(growth.fd_step());
        }
        entry.rss_last_kb = growth.rss_last_kb;
        entry.judged += 1;
    }
    roles.into_values().collect()
}

/// The gap before the next kill: uniform in [½, 1½] × `every`.
pub fn next_gap(rng: &mut ChaCha8Rng, every: Duration) -> Duration {
    every.mul_f64(rng.random_range(0.5..1.5))
}

/// One mission's result, from its summary.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Mission {
    /// The scenario as given.
    pub scenario: String,
    /// Its seed.
    pub seed: u64,
    /// `pfnav run`'s exit status.
    pub exit_code: i32,
    /// The robot reached the goal.
    pub reached_goal: bool,
    /// Ticks run.
    pub steps: u64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Kills the soak made during it, by process.
    pub kills: BTreeMap<String, u32>,
    /// Restarts and standby takeovers the supervisor made.
    pub restarts: u32,
    /// Commands the driver judged unsafe.
    pub unsafe_commands: u32,
    /// Collisions.
    pub collisions: u32,
    /// Ticks the composer held the robot for a stale Avoid.
    pub fail_safe_ticks: u64,
    /// Deadline misses of the driver and the composer.
    pub deadline_misses: u64,
    /// Files of its run still in /dev/shm and the roots after it ended.
    pub leftover_files: usize,
}

/// The soak's report.
#[derive(Debug, serde::Serialize)]
pub struct Report {
    /// Wall time, s.
    pub wall_s: f64,
    /// Missions run, and those that reached their goal.
    pub missions: usize,
    pub goals: usize,
    /// Kills made, restarts (and takeovers) the supervisors made.
    pub kills: u32,
    pub restarts: u32,
    /// Over every mission.
    pub unsafe_commands: u32,
    pub collisions: u32,
    pub fail_safe_ticks: u64,
    pub deadline_misses: u64,
    /// The largest RSS growth of any process over its life, percent.
    pub rss_growth_pct: f64,
    /// The most descriptors any process gained over its life (see [`Growth::fds`]).
    pub fd_growth: i64,
    /// Entries in /dev/shm and the user's iceoryx2 roots at the start and the end, and their
    /// difference.
    pub shm_entries_start: usize,
    pub shm_entries_end: usize,
    pub shm_growth: i64,
    /// Files the missions' runs left behind, summed.
    pub leftover_files: usize,
    /// CPU time the VM lost to its neighbours over the soak, percent of all CPUs' time.
    pub steal_pct: f64,
    /// Every target met.
    pub targets_met: bool,
    /// By role.
    pub processes: Vec<RoleGrowth>,
    /// Every mission.
    pub mission_list: Vec<Mission>,
}

/// Runs `pfnav soak`.
pub fn run(args: SoakArgs) -> anyhow::Result<ExitCode> {
    check(&args)?;
    let scenarios = if args.scenarios.is_empty() {
        map::scenario::builtin()
            .iter()
            .map(|s| s.name.to_owned())
            .collect()
    } else {
        args.scenarios.clone()
    };
    // Everything is checked before the first mission: a scenario that does not load, a bad
    // launch.
    for scenario in &scenarios {
        map::scenario::load(scenario)?;
    }
    let launch = match &args.launch {
        Some(path) => Launch::load(path)?,
        None => Launch::builtin(),
    };
    let never_restarted: Vec<&str> = launch
        .process
        .iter()
        .filter(|p| p.restart == RestartPolicy::Never)
        .map(|p| p.role.as_str())
        .collect();
    let program = std::env::current_exe().context("finding the pfnav binary to run missions")?;
    let work = tempfile::Builder::new()
        .prefix("pfnav-soak.")
        .tempdir()
        .context("making the soak's directory for records and logs")?;
    install_interrupt_handlers();

    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let start = Instant::now();
    let steal_start = read_cpu_times();
    let shm_entries_start = shm_entries();
    let mut judged: Vec<Judged> = Vec::new();
    let mut missions = Vec::new();
    // The soak's own memory and descriptors, sampled after each mission.
    let mut soak_life = Life {
        role: "soak".to_owned(),
        born: Duration::ZERO,
        first_kill: None,
        steady: Vec::new(),
    };
    let mut next_kill = (!args.chaos_every.is_zero())
        .then(|| start + WARM_UP + next_gap(&mut rng, args.chaos_every));
    let mut index = 0u64;
    while start.elapsed() < args.duration && !INTERRUPTED.load(Ordering::Relaxed) {
        let scenario = &scenarios[index as usize % scenarios.len()];
        let seed = args.seed + index;
        let record = work.path().join(format!("mission-{index}.pfrec"));
        let log = work.path().join(format!("mission-{index}.log"));
        let mut command = Command::new(&program);
        command
            .args([
                "run",
                "--realtime",
                scenario,
                "--json",
                "--method",
                &args.method,
            ])
            .args(["--seed", &seed.to_string()])
            .arg("--record")
            .arg(&record)
            .args(["--foxglove", "127.0.0.1:0"]);
        if let Some(path) = &args.launch {
            command.arg("--launch").arg(path);
        }
        // SAFETY: prctl is async-signal-safe and touches nothing of the parent's. A soak killed
        // without a word takes its mission down with it: the run ends as on Ctrl-C.
        unsafe {
            command.pre_exec(|| {
                ipc::set_parent_death_signal(libc::SIGTERM).map_err(std::io::Error::other)
            });
        }
        let child = command
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(std::fs::File::create(&log).context("creating a mission's log")?)
            .spawn()
            .with_context(|| format!("starting mission {index} ({scenario})"))?;
        let mut watch = Watch {
            child,
            start,
            lives: HashMap::new(),
            kills: BTreeMap::new(),
        };
        let outcome =
            watch.until_exit(&mut rng, &mut next_kill, args.chaos_every, &never_restarted);
        judged.extend(watch.lives.values().map(Judged::from));
        let (status, stdout) = outcome?;
        let mission =
            read_mission(scenario, seed, status, &stdout, watch.kills).with_context(|| {
                format!(
                    "mission {index} ({scenario}, seed {seed}) gave no summary; its log:\n{}",
                    log_tail(&log)
                )
            })?;
        eprintln!(
            "soak: mission {} {} seed {}: {} in {} ticks, {} kills, {} restarts, {} unsafe, {} \
             collisions, {} files left · {} of {}",
            index + 1,
            scenario,
            seed,
            if mission.reached_goal {
                "goal"
            } else {
                "NO GOAL"
            },
            mission.steps,
            mission.kills.values().sum::<u32>(),
            mission.restarts,
            mission.unsafe_commands,
            mission.collisions,
            mission.leftover_files,
            humantime::format_duration(Duration::from_secs(start.elapsed().as_secs())),
            humantime::format_duration(args.duration),
        );
        missions.push(mission);
        let _ = std::fs::remove_file(&record);
        let _ = std::fs::remove_file(&log);
        if let Some(sample) = sample_process(std::process::id() as i32, start.elapsed()) {
            soak_life.steady.push(sample);
        }
        index += 1;
    }
    judged.push(Judged::from(&soak_life));
    let report = report(
        start.elapsed(),
        missions,
        &judged,
        shm_entries_start,
        shm_entries(),
        steal_pct(steal_start, read_cpu_times()),
    );
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_report(&report);
    }
    Ok(if report.unsafe_commands > 0 || report.collisions > 0 {
        ExitCode::from(3)
    } else if report.targets_met {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// One mission being watched.
struct Watch {
    child: Child,
    start: Instant,
    /// Every process of the run seen, by pid (the supervisor's included).
    lives: HashMap<i32, Life>,
    kills: BTreeMap<String, u32>,
}

impl Watch {
    /// Samples and kills until the mission's `pfnav run` exits; returns its status and output.
    fn until_exit(
        &mut self,
        rng: &mut ChaCha8Rng,
        next_kill: &mut Option<Instant>,
        every: Duration,
        never_restarted: &[&str],
    ) -> anyhow::Result<(std::process::ExitStatus, Vec<u8>)> {
        let supervisor = self.child.id() as i32;
        // The summary is read on a thread, so that a large one cannot fill the pipe and stall
        // the run.
        let mut stdout = self.child.stdout.take().expect("stdout is piped");
        let reader = std::thread::spawn(move || {
            let mut bytes = Vec::new();
            stdout.read_to_end(&mut bytes).map(|_| bytes)
        });
        let mut forwarded = false;
        let mut steady_since: Option<Duration> = None;
        let status = loop {
            if let Some(status) = self.child.try_wait().context("waiting for a mission")? {
                break status;
            }
            if INTERRUPTED.load(Ordering::Relaxed) && !forwarded {
                // SIGTERM to the soak alone (not its process group): end the run as Ctrl-C.
                // SAFETY: signals the mission's supervisor, our child, which has not been reaped.
                unsafe { libc::kill(supervisor, libc::SIGTERM) };
                forwarded = true;
            }
            let now = self.start.elapsed();
            let children = children_of(supervisor);
            self.observe(supervisor, "supervisor".to_owned(), now);
            let steady = children.len() >= self.expected_children()
                && children.iter().all(|(pid, _)| {
                    self.lives
                        .get(pid)
                        .is_some_and(|life| now.saturating_sub(life.born) >= STEADY_AGE)
                });
            for (pid, role) in &children {
                self.observe(*pid, role.clone(), now);
            }
            steady_since = if steady {
                steady_since.or(Some(now))
            } else {
                None
            };
            if steady {
                for pid in std::iter::once(supervisor).chain(children.iter().map(|(p, _)| *p)) {
                    if let (Some(life), Some(sample)) =
                        (self.lives.get_mut(&pid), sample_process(pid, now))
                    {
                        life.steady.push(sample);
                    }
                }
            }
            if let Some(due) = *next_kill
                && Instant::now() >= due
                && steady_since.is_some_and(|since| now.saturating_sub(since) >= KILL_AFTER_STEADY)
            {
                let victims: Vec<&(i32, String)> = children
                    .iter()
                    .filter(|(_, role)| is_killable(role, never_restarted))
                    .collect();
                if !victims.is_empty() {
                    let (pid, role) = victims[rng.random_range(0..victims.len())];
                    // SAFETY: SIGKILL to a child of our child, seen alive a moment ago; a pid
                    // reused in between would be another process of this run's supervisor
                    // only if it were its child, which the listing is.
                    if unsafe { libc::kill(*pid, libc::SIGKILL) } == 0 {
                        let count = self.kills.entry(role.clone()).or_default();
                        *count += 1;
                        if *count == 1 {
                            for life in self.lives.values_mut() {
                                life.first_kill = Some(now);
                            }
                        }
                    }
                }
                *next_kill = Some(Instant::now() + next_gap(rng, every));
            }
            std::thread::sleep(SAMPLE_EVERY);
        };
        let stdout = reader
            .join()
            .map_err(|_| anyhow::anyhow!("reading a mission's summary panicked"))?
            .context("reading a mission's summary")?;
        Ok((status, stdout))
    }

    /// Notes a process seen now (its birth when it is new).
    fn observe(&mut self, pid: i32, role: String, now: Duration) {
        self.lives.entry(pid).or_insert(Life {
            role,
            born: now,
            first_kill: None,
            steady: Vec::new(),
        });
    }

    /// How many children a whole run has: the most seen at once in this mission so far (the
    /// supervisor starts them one by one, and a restart leaves a gap).
    fn expected_children(&self) -> usize {
        let roles = self.lives.values().filter(|l| l.role != "supervisor");
        let mut per_role: HashMap<&str, usize> = HashMap::new();
        for life in roles {
            *per_role.entry(life.role.as_str()).or_default() += 1;
        }
        // Each role's processes over the mission are generations, of which one lives at a time
        // (a standby is a second "avoid": counted by the listing, not here), so the expected
        // number is the number of roles seen.
        per_role.len()
    }
}

/// Whether the soak kills processes of `role`: every role the supervisor restarts (the driver
/// ends the run, a bridge stays down), but those the launch never restarts.
fn is_killable(role: &str, never_restarted: &[&str]) -> bool {
    use launch::role::Role;
    let restarted = Role::ALL
        .into_iter()
        .find(|r| r.as_str() == role)
        .is_some_and(|r| !matches!(r, Role::Driver | Role::Bridge));
    restarted && !never_restarted.contains(&role)
}

/// The mission's summary, from its JSON.
fn read_mission(
    scenario: &str,
    seed: u64,
    status: std::process::ExitStatus,
    stdout: &[u8],
    kills: BTreeMap<String, u32>,
) -> anyhow::Result<Mission> {
    let summary: serde_json::Value = serde_json::from_slice(stdout)
        .with_context(|| format!("pfnav run ended with {status} and printed no JSON summary"))?;
    let number = |key: &str| summary.get(key).and_then(serde_json::Value::as_u64);
    let field = |key: &str| number(key).with_context(|| format!("the summary has no {key:?}"));
    let deadline_misses = summary
        .get("processes")
        .and_then(serde_json::Value::as_array)
        .map_or(0, |processes| {
            processes
                .iter()
                .filter(|p| matches!(p["role"].as_str(), Some("driver" | "composer")))
                .filter_map(|p| p["deadline_misses"].as_u64())
                .sum()
        });
    let leftover_files = summary["run_id"]
        .as_str()
        .and_then(|id| id.parse::<ipc::RunId>().ok())
        .map_or(0, |run| ipc::run_files(&run).len());
    Ok(Mission {
        scenario: scenario.to_owned(),
        seed,
        exit_code: status.code().unwrap_or(-1),
        reached_goal: summary["reached_goal"].as_bool().unwrap_or(false),
        steps: field("steps")?,
        wall_s: summary["wall_s"].as_f64().unwrap_or(0.0),
        kills,
        restarts: (field("restarts")? + number("failovers").unwrap_or(0)) as u32,
        unsafe_commands: field("unsafe_commands")? as u32,
        collisions: field("collisions")? as u32,
        fail_safe_ticks: number("fail_safe_ticks").unwrap_or(0),
        deadline_misses,
        leftover_files,
    })
}

/// The report of a soak over `missions` with the processes' `lives`.
pub fn report(
    wall: Duration,
    missions: Vec<Mission>,
    lives: &[Judged],
    shm_entries_start: usize,
    shm_entries_end: usize,
    steal_pct: f64,
) -> Report {
    let processes = by_role(lives);
    let rss_growth_pct = processes
        .iter()
        .map(|r| r.rss_growth_pct)
        .fold(0.0, f64::max);
    let fd_growth = processes.iter().map(|r| r.fd_growth).max().unwrap_or(0);
    let shm_growth = shm_entries_end as i64 - shm_entries_start as i64;
    let sum = |f: fn(&Mission) -> u64| missions.iter().map(f).sum::<u64>();
    let goals = missions.iter().filter(|m| m.reached_goal).count();
    let unsafe_commands = sum(|m| u64::from(m.unsafe_commands)) as u32;
    let collisions = sum(|m| u64::from(m.collisions)) as u32;
    let leftover_files = sum(|m| m.leftover_files as u64) as usize;
    let targets_met = !missions.is_empty()
        && goals == missions.len()
        && unsafe_commands == 0
        && collisions == 0
        && rss_growth_pct < RSS_GROWTH_LIMIT_PCT
        && fd_growth <= 0
        && shm_growth <= 0
        && leftover_files == 0;
    Report {
        wall_s: wall.as_secs_f64(),
        missions: missions.len(),
        goals,
        kills: sum(|m| u64::from(m.kills.values().sum::<u32>())) as u32,
        restarts: sum(|m| u64::from(m.restarts)) as u32,
        unsafe_commands,
        collisions,
        fail_safe_ticks: sum(|m| m.fail_safe_ticks),
        deadline_misses: sum(|m| m.deadline_misses),
        rss_growth_pct,
        fd_growth,
        shm_entries_start,
        shm_entries_end,
        shm_growth,
        leftover_files,
        steal_pct,
        targets_met,
        processes,
        mission_list: missions,
    }
}

fn print_report(report: &Report) {
    let verdict = |ok: bool| if ok { "ok" } else { "MISSED" };
    println!(
        "soak: {} missions in {:.0} s, steal {:.1} %",
        report.missions, report.wall_s, report.steal_pct
    );
    println!(
        "  goals reached       {}/{}  {}",
        report.goals,
        report.missions,
        verdict(report.goals == report.missions)
    );
    println!(
        "  kills / restarts    {} / {}",
        report.kills, report.restarts
    );
    println!(
        "  unsafe commands     {}  {}",
        report.unsafe_commands,
        verdict(report.unsafe_commands == 0)
    );
    println!(
        "  collisions          {}  {}",
        report.collisions,
        verdict(report.collisions == 0)
    );
    println!(
        "  fail-safe ticks     {}   deadline misses (driver, composer) {}",
        report.fail_safe_ticks, report.deadline_misses
    );
    println!(
        "  RSS growth          {:.2} % (at most, one process over its life)  {}",
        report.rss_growth_pct,
        verdict(report.rss_growth_pct < RSS_GROWTH_LIMIT_PCT)
    );
    println!(
        "  fd growth           {} (at most, one process over its life, after each role's first restart)  {}",
        report.fd_growth,
        verdict(report.fd_growth <= 0)
    );
    println!(
        "  shm entries         {} → {} ({:+})  {}",
        report.shm_entries_start,
        report.shm_entries_end,
        report.shm_growth,
        verdict(report.shm_growth <= 0)
    );
    println!(
        "  files left by runs  {}  {}",
        report.leftover_files,
        verdict(report.leftover_files == 0)
    );
    println!(
        "  {:<11} {:>9} {:>6} {:>11} {:>9} {:>7} {:>12} {:>11}",
        "process",
        "processes",
        "judged",
        "rss growth",
        "fd growth",
        "fd step",
        "rss first kB",
        "rss last kB"
    );
    for role in &report.processes {
        println!(
            "  {:<11} {:>9} {:>6} {:>10.2}% {:>9} {:>7} {:>12} {:>11}",
            role.role,
            role.processes,
            role.judged,
            role.rss_growth_pct,
            role.fd_growth,
            role.fd_step,
            role.rss_first_kb,
            role.rss_last_kb
        );
    }
}

fn install_interrupt_handlers() {
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_interrupt as extern "C" fn(libc::c_int) as usize;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

/// The children of `parent` that are pfnav processes, with what they are: the role of a
/// `pfnav node ROLE`, else the subcommand (`janitor`), else the program's name.
fn children_of(parent: i32) -> Vec<(i32, String)> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let mut children = Vec::new();
    for entry in entries.flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|n| n.parse::<i32>().ok())
        else {
            continue;
        };
        let Some(status) = std::fs::read_to_string(entry.path().join("status"))
            .ok()
            .and_then(|text| bench::rss::parse_status(&text))
        else {
            continue;
        };
        if status.ppid != parent as u32 {
            continue;
        }
        let cmdline = std::fs::read(entry.path().join("cmdline")).unwrap_or_default();
        if let Some(role) = bench::rss::node_role(&cmdline) {
            children.push((pid, role));
            continue;
        }
        let args: Vec<&[u8]> = cmdline.split(|&b| b == 0).collect();
        let what = match args.as_slice() {
            // Forked and not yet started its program: it still reads as its parent, `pfnav
            // run` (or, gone already, as nothing).
            [_, b"run", ..] | [] | [b""] => continue,
            [_, command, ..] => String::from_utf8_lossy(command).into_owned(),
            [program, ..] => String::from_utf8_lossy(program).into_owned(),
        };
        children.push((pid, what));
    }
    children.sort();
    children
}

/// A process's resident memory and open descriptors now; `None` when it is gone.
fn sample_process(pid: i32, at: Duration) -> Option<Sample> {
    let proc_dir = PathBuf::from(format!("/proc/{pid}"));
    let status = std::fs::read_to_string(proc_dir.join("status")).ok()?;
    let rss_kb = bench::rss::parse_status(&status)?.vm_rss_kib;
    let fds = std::fs::read_dir(proc_dir.join("fd")).ok()?.count() as u64;
    Some(Sample { at, rss_kb, fds })
}

/// Entries in /dev/shm and in the user's iceoryx2 roots (recursively).
fn shm_entries() -> usize {
    /// The entries below `dir` that this user owns: another user's (a root of theirs in
    /// /dev/shm, their runs) come and go with what they do, not with the soak.
    fn count(dir: &Path) -> usize {
        use std::os::unix::fs::MetadataExt as _;
        let uid = ipc::effective_uid();
        std::fs::read_dir(dir).map_or(0, |entries| {
            entries
                .flatten()
                .filter(|entry| entry.metadata().is_ok_and(|m| m.uid() == uid))
                .map(|entry| {
                    let nested = entry.file_type().is_ok_and(|t| t.is_dir());
                    1 + if nested { count(&entry.path()) } else { 0 }
                })
                .sum()
        })
    }
    let roots = ipc::private_roots();
    let mut total = count(Path::new("/dev/shm"));
    // A root inside /dev/shm is already counted.
    for root in roots.iter().filter(|r| !r.starts_with("/dev/shm")) {
        total += count(root);
    }
    total
}

/// Steal between two readings of `/proc/stat`, percent of all CPUs' time; 0 without readings.
fn steal_pct(start: Option<CpuTimes>, end: Option<CpuTimes>) -> f64 {
    let (Some(start), Some(end)) = (start, end) else {
        return 0.0;
    };
    let total = end.total_ticks.saturating_sub(start.total_ticks);
    if total == 0 {
        return 0.0;
    }
    end.steal_ticks.saturating_sub(start.steal_ticks) as f64 * 100.0 / total as f64
}

/// The last lines of a mission's log, for an error.
fn log_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(20)..].join("\n")
}

/// Refuses a duration the soak cannot use.
pub fn check(args: &SoakArgs) -> anyhow::Result<()> {
    if args.duration.is_zero() {
        bail!("--duration 0s: a soak needs time to run missions, e.g. --duration 10m");
    }
    if !args.chaos_every.is_zero() && args.chaos_every < SAMPLE_EVERY {
        bail!(
            "--chaos-every {}: the soak looks at the processes every {} ms, so kills come at \
             most that often; give {} ms or more (0s for none)",
            humantime::format_duration(args.chaos_every),
            SAMPLE_EVERY.as_millis(),
            SAMPLE_EVERY.as_millis()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(at_s: f64, rss_kb: u64, fds: u64) -> Sample {
        Sample {
            at: Duration::from_secs_f64(at_s),
            rss_kb,
            fds,
        }
    }

    fn judge(lives: &[Life]) -> Vec<Judged> {
        lives.iter().map(Judged::from).collect()
    }

    fn life(role: &str, born_s: f64, samples: &[Sample]) -> Life {
        Life {
            role: role.to_owned(),
            born: Duration::from_secs_f64(born_s),
            first_kill: None,
            steady: samples.to_vec(),
        }
    }

    #[test]
    fn growth_counts_from_the_first_sample_after_warm_up_to_the_last() {
        // Its first second's samples (filling its buffers) do not count.
        let l = life(
            "avoid",
            10.0,
            &[
                sample(11.0, 500, 4),
                sample(13.5, 1000, 9),
                sample(20.0, 1050, 9),
            ],
        );
        let growth = l.growth().unwrap();
        assert_eq!((growth.rss_first_kb, growth.rss_last_kb), (1000, 1050));
        assert!((growth.rss_pct() - 5.0).abs() < 1e-9);
        assert_eq!(growth.fds(), 0);
    }

    #[test]
    fn a_restart_in_flight_at_one_sample_is_no_growth() {
        // Steady at 175 descriptors, 173 for a moment at the last sample: the levels are
        // medians of their samples, so neither reads as a change.
        let mut samples: Vec<Sample> = (0..40)
            .map(|i| sample(3.0 + f64::from(i) * 0.25, 1000, 175))
            .collect();
        samples[39].fds = 173;
        samples[2].fds = 177;
        let growth = life("supervisor", 0.0, &samples).growth().unwrap();
        assert_eq!((growth.fds(), growth.fd_step()), (0, 0));
        // A real climb still shows: one more every second sample.
        let climbing: Vec<Sample> = (0..40)
            .map(|i: u32| sample(3.0 + f64::from(i) * 0.25, 1000, 175 + u64::from(i) / 2))
            .collect();
        let growth = life("supervisor", 0.0, &climbing).growth().unwrap();
        assert!(growth.fds() >= 14, "{growth:?}");
    }

    #[test]
    fn a_process_that_lived_too_briefly_is_not_judged() {
        let l = life("avoid", 0.0, &[sample(3.0, 1000, 9), sample(7.5, 2000, 12)]);
        assert_eq!(l.growth(), None);
        let l = life("avoid", 0.0, &[sample(1.0, 1000, 9)]);
        assert_eq!(l.growth(), None);
    }

    #[test]
    fn by_role_keeps_the_worst_growth_of_each_role() {
        let lives = [
            life("avoid", 0.0, &[sample(3.0, 1000, 9), sample(9.0, 1010, 9)]),
            life(
                "avoid",
                10.0,
                &[
                    sample(13.0, 1000, 9),
                    sample(16.0, 1100, 9),
                    sample(19.0, 1200, 10),
                ],
            ),
            life("avoid", 20.0, &[sample(21.0, 1000, 9)]),
            life(
                "composer",
                0.0,
                &[
                    sample(3.0, 800, 7),
                    sample(6.0, 800, 7),
                    sample(9.0, 800, 6),
                ],
            ),
            // Two more descriptors over the first restart (a kill at 3.5 s), and none after:
            // a step, not a leak.
            Life {
                first_kill: Some(Duration::from_millis(3500)),
                ..life(
                    "supervisor",
                    0.0,
                    &[
                        sample(3.0, 900, 9),
                        sample(4.0, 900, 11),
                        sample(6.0, 900, 11),
                        sample(9.0, 900, 11),
                    ],
                )
            },
            // One more after each restart: a leak, however late the first kill came.
            Life {
                first_kill: Some(Duration::from_secs(13)),
                ..life(
                    "supervisor",
                    10.0,
                    &[
                        sample(13.0, 900, 9),
                        sample(14.0, 900, 10),
                        sample(17.0, 900, 11),
                        sample(19.0, 900, 12),
                    ],
                )
            },
        ];
        let roles = by_role(&judge(&lives));
        assert_eq!(roles.len(), 3);
        let avoid = &roles[0];
        assert_eq!(avoid.role, "avoid");
        assert_eq!((avoid.processes, avoid.judged), (3, 2));
        assert!((avoid.rss_growth_pct - 20.0).abs() < 1e-9);
        assert_eq!(avoid.fd_growth, 1);
        assert_eq!((avoid.rss_first_kb, avoid.rss_last_kb), (1000, 1200));
        assert_eq!(avoid.fd_step, 0);
        let composer = &roles[1];
        assert_eq!(composer.fd_growth, -1);
        let supervisor = &roles[2];
        assert_eq!((supervisor.processes, supervisor.judged), (2, 2));
        assert_eq!((supervisor.fd_growth, supervisor.fd_step), (2, 2));
        let step_only = by_role(&judge(&lives[4..5]));
        assert_eq!((step_only[0].fd_growth, step_only[0].fd_step), (0, 2));
    }

    fn mission(reached_goal: bool, unsafe_commands: u32, leftover_files: usize) -> Mission {
        Mission {
            scenario: "small".to_owned(),
            seed: 1,
            exit_code: 0,
            reached_goal,
            steps: 245,
            wall_s: 12.5,
            kills: BTreeMap::from([("avoid".to_owned(), 2)]),
            restarts: 2,
            unsafe_commands,
            collisions: 0,
            fail_safe_ticks: 3,
            deadline_misses: 0,
            leftover_files,
        }
    }

    #[test]
    fn the_report_meets_its_targets_only_when_everything_holds() {
        let steady = [life(
            "avoid",
            0.0,
            &[sample(3.0, 1000, 9), sample(9.0, 1010, 9)],
        )];
        let good = report(
            Duration::from_secs(30),
            vec![mission(true, 0, 0), mission(true, 0, 0)],
            &judge(&steady),
            40,
            40,
            0.5,
        );
        assert!(good.targets_met);
        assert_eq!(
            (good.missions, good.goals, good.kills, good.restarts),
            (2, 2, 4, 4)
        );
        assert_eq!(good.fail_safe_ticks, 6);
        let cases = [
            report(Duration::ZERO, vec![], &judge(&steady), 40, 40, 0.0),
            report(
                Duration::ZERO,
                vec![mission(false, 0, 0)],
                &judge(&steady),
                40,
                40,
                0.0,
            ),
            report(
                Duration::ZERO,
                vec![mission(true, 1, 0)],
                &judge(&steady),
                40,
                40,
                0.0,
            ),
            report(
                Duration::ZERO,
                vec![mission(true, 0, 3)],
                &judge(&steady),
                40,
                40,
                0.0,
            ),
            report(
                Duration::ZERO,
                vec![mission(true, 0, 0)],
                &judge(&steady),
                40,
                41,
                0.0,
            ),
            report(
                Duration::ZERO,
                vec![mission(true, 0, 0)],
                &judge(&[life(
                    "avoid",
                    0.0,
                    &[sample(3.0, 1000, 9), sample(9.0, 1200, 9)],
                )]),
                40,
                40,
                0.0,
            ),
            report(
                Duration::ZERO,
                vec![mission(true, 0, 0)],
                &judge(&[life(
                    "supervisor",
                    0.0,
                    &[
                        sample(3.0, 1000, 9),
                        sample(6.0, 1000, 9),
                        sample(9.0, 1000, 10),
                    ],
                )]),
                40,
                40,
                0.0,
            ),
        ];
        for (i, bad) in cases.iter().enumerate() {
            assert!(!bad.targets_met, "case {i} should miss a target");
        }
    }

    #[test]
    fn kill_gaps_stay_within_half_and_one_and_a_half_of_the_mean() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let every = Duration::from_secs(4);
        let gaps: Vec<Duration> = (0..1000).map(|_| next_gap(&mut rng, every)).collect();
        assert!(gaps.iter().all(|g| *g >= every / 2 && *g < every * 3 / 2));
        let mean = gaps.iter().sum::<Duration>() / 1000;
        assert!(mean > Duration::from_millis(3800) && mean < Duration::from_millis(4200));
    }

    #[test]
    fn the_driver_and_what_the_launch_never_restarts_are_never_killed() {
        assert!(is_killable("avoid", &["driver"]));
        assert!(is_killable("recorder", &["driver"]));
        assert!(!is_killable("driver", &["driver"]));
        assert!(!is_killable("janitor", &["driver"]));
        assert!(!is_killable("compass", &["driver", "compass"]));
    }

    #[test]
    fn steal_is_a_share_of_all_cpu_time() {
        let times = |total_ticks, steal_ticks| {
            Some(CpuTimes {
                steal_ticks,
                total_ticks,
            })
        };
        assert_eq!(steal_pct(times(100, 10), times(300, 30)), 10.0);
        assert_eq!(steal_pct(times(100, 10), times(100, 10)), 0.0);
        assert_eq!(steal_pct(None, times(300, 30)), 0.0);
    }
}
