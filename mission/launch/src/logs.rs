//! Logging: the `tracing` subscriber of every pfnav process, and the run directories where each
//! process of a process run logs to a file of its own.
//!
//! **What is logged.** One filter decides, in every process: the level given on the command line
//! (`-q` errors only, default info, `-v` debug, `-vv` trace) and the directives of `RUST_LOG`
//! (tracing-subscriber's `EnvFilter` syntax, e.g. `RUST_LOG=ipc=debug,iceoryx2=warn`). A level
//! given on the command line wins over a bare level in `RUST_LOG`; `RUST_LOG`'s per-target
//! directives always apply. The supervisor hands the filter it resolved to its children
//! ([`FILTER_ENV`]), so every process of a run logs alike. iceoryx2's own messages come through
//! `tracing` too (see `ipc::set_iceoryx2_log_level`).
//!
//! **Where.** A process run has a directory, [`runs_dir`]`/<run-id>/`: the supervisor's log is
//! `supervisor.log`, each child's is `<launch name>.log` (`avoid.log`, `composer.log`, ...) and
//! holds everything the child writes to stdout or stderr (its log, a panic, its last error);
//! every generation of a process appends to the same file. Outside a run's supervision the log
//! goes to stderr; while the CLI supervises a run, only warnings and errors also reach its stderr,
//! beside the status line. The state directory is `$PFNAV_STATE_DIR` when set, else
//! `$XDG_STATE_HOME/pfnav`, else `~/.local/state/pfnav`, else (no home of this user's)
//! `/tmp/pfnav-<uid>`. Every directory pfnav makes there is 0700 and every file 0600; a directory
//! that is not this user's own, or a state directory that others can write, is refused, as for
//! the iceoryx2 root (issue 15). (A state directory the user named keeps its own mode.)
//!
//! **How many.** Each run start keeps the newest [`KEPT_RUNS`] run directories and removes the
//! older ones (never a run whose supervisor still runs).

use anyhow::Context;
use ipc::RunId;
use std::ffi::OsStr;
use std::fs::{DirBuilder, File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use tracing_subscriber::EnvFilter;
use tracing_subscriber::fmt::MakeWriter;

/// The environment variable naming the state directory (tests point it at a temporary one).
pub const STATE_DIR_ENV: &str = "PFNAV_STATE_DIR";

/// The environment variable by which the supervisor hands its resolved filter to its children
/// (internal: when it is set, `-v`, `-q` and `RUST_LOG` are not read).
pub const FILTER_ENV: &str = "PFNAV_LOG";

/// The level logged when neither `-v`/`-q` nor `RUST_LOG` says otherwise.
pub const DEFAULT_LEVEL: &str = "info";

/// Run directories kept: each run start removes the older ones.
pub const KEPT_RUNS: usize = 20;

/// The target of the events that go to the run log only, never to the terminal: what the
/// command line prints there itself (a run's failure).
pub const FILE_ONLY_TARGET: &str = "launch::supervisor::outcome";

/// The supervisor's own log file in a run directory.
pub const SUPERVISOR_LOG: &str = "supervisor.log";

/// The filter in force in this process, in `EnvFilter` syntax (handed to the children).
static FILTER: OnceLock<String> = OnceLock::new();

/// The run log this process writes to while it supervises a run (`supervisor.log`).
static RUN_LOG: Mutex<Option<File>> = Mutex::new(None);

/// The filter for `-v` given `verbose` times, `-q` given `quiet` times, and `RUST_LOG` =
/// `rust_log`, in `EnvFilter` syntax. Of two bare levels the later wins, so the command line's
/// level goes after `RUST_LOG` and the default before it.
pub fn filter_spec(verbose: u8, quiet: u8, rust_log: Option<&str>) -> String {
    let flag = match (verbose, quiet) {
        (0, 0) => None,
        (0, _) => Some("error"),
        (1, _) => Some("debug"),
        _ => Some("trace"),
    };
    let rust_log = rust_log.map(str::trim).filter(|s| !s.is_empty());
    match (flag, rust_log) {
        (None, None) => DEFAULT_LEVEL.to_owned(),
        (None, Some(env)) => format!("{DEFAULT_LEVEL},{env}"),
        (Some(level), None) => level.to_owned(),
        (Some(level), Some(env)) => format!("{env},{level}"),
    }
}

/// The filter this process logs with (the default level before [`init`]).
pub fn filter_in_force() -> &'static str {
    FILTER.get().map_or(DEFAULT_LEVEL, String::as_str)
}

/// Installs this process's subscriber: the filter of [`FILTER_ENV`] when the supervisor set it,
/// else of `-v` × `verbose`, `-q` × `quiet` and `RUST_LOG`; lines without colour, with a UTC
/// time stamp (so that the logs of a run merge in time order, see `pfnav logs`). Sets
/// iceoryx2's level to match. A `RUST_LOG` that does not parse is reported and its bad
/// directives ignored. Called once, first thing in `main`.
pub fn init(verbose: u8, quiet: u8) {
    let spec = match std::env::var(FILTER_ENV) {
        Ok(spec) if !spec.trim().is_empty() => spec,
        _ => filter_spec(verbose, quiet, std::env::var("RUST_LOG").ok().as_deref()),
    };
    // Each directive that does not parse is reported and left out (`parse_lossy` would say so
    // without naming RUST_LOG).
    let good: Vec<&str> = spec
        .split(',')
        .filter(|directive| match EnvFilter::builder().parse(directive) {
            Ok(_) => true,
            Err(error) => {
                eprintln!("pfnav: warning: RUST_LOG: ignoring {directive:?}: {error}");
                false
            }
        })
        .collect();
    let spec = good.join(",");
    let filter = EnvFilter::builder().parse_lossy(&spec);
    if let Some(level) = filter.max_level_hint() {
        ipc::set_iceoryx2_log_level(level);
    }
    let _ = FILTER.set(spec);
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(false)
        .with_writer(ProcessWriter)
        .try_init();
}

/// Where this process's log lines go: to the run log while one is open (warnings and errors to
/// stderr as well), else to stderr.
struct ProcessWriter;

impl<'a> MakeWriter<'a> for ProcessWriter {
    type Writer = LineWriter;

    fn make_writer(&'a self) -> Self::Writer {
        LineWriter { also_stderr: true }
    }

    fn make_writer_for(&'a self, meta: &tracing::Metadata<'_>) -> Self::Writer {
        LineWriter {
            also_stderr: *meta.level() <= tracing::Level::WARN && meta.target() != FILE_ONLY_TARGET,
        }
    }
}

/// Writes one formatted event (the fmt layer writes each in one `write_all`).
struct LineWriter {
    also_stderr: bool,
}

impl Write for LineWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let mut run_log = RUN_LOG
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        match run_log.as_mut() {
            Some(file) => {
                // A log line that cannot be written is lost, never an error of the run.
                let _ = file.write_all(buf);
                if self.also_stderr {
                    let _ = std::io::stderr().write_all(buf);
                }
            }
            None => std::io::stderr().write_all(buf)?,
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// The state directory for `PFNAV_STATE_DIR` = `state`, `XDG_STATE_HOME` = `xdg` and `HOME` =
/// `home`, for user `uid`: see the module docs. `XDG_STATE_HOME` and `HOME` count only when
/// absolute and this user's own (run under another uid, `HOME` may still be the other user's);
/// `owner_of` tells a path's owner. Chooses only; [`ensure_private_dirs`] makes it.
pub fn state_dir_for(
    state: Option<&OsStr>,
    xdg: Option<&OsStr>,
    home: Option<&OsStr>,
    uid: u32,
    owner_of: impl Fn(&Path) -> Option<u32>,
) -> PathBuf {
    let usable = |dir: Option<&OsStr>| -> Option<PathBuf> {
        dir.map(Path::new)
            .filter(|dir| dir.is_absolute() && owner_of(dir) == Some(uid))
            .map(Path::to_path_buf)
    };
    if let Some(state) = state.map(Path::new).filter(|p| !p.as_os_str().is_empty()) {
        return state.to_path_buf();
    }
    if let Some(xdg) = usable(xdg) {
        return xdg.join("pfnav");
    }
    if let Some(home) = usable(home) {
        return home.join(".local").join("state").join("pfnav");
    }
    Path::new("/tmp").join(format!("pfnav-{uid}"))
}

/// This process's state directory (see the module docs).
pub fn state_dir() -> PathBuf {
    state_dir_for(
        std::env::var_os(STATE_DIR_ENV).as_deref(),
        std::env::var_os("XDG_STATE_HOME").as_deref(),
        std::env::var_os("HOME").as_deref(),
        ipc::effective_uid(),
        |path| std::fs::metadata(path).ok().map(|meta| meta.uid()),
    )
}

/// Where the run directories are: `<state dir>/runs`.
pub fn runs_dir() -> PathBuf {
    state_dir().join("runs")
}

/// The directory of `run`'s logs (it may not exist).
pub fn run_dir(run: &RunId) -> PathBuf {
    runs_dir().join(run.as_str())
}

/// Makes `dir` and every missing parent 0700, then refuses `dir`, `<dir>/..` up to `top` unless
/// each is a real directory (no symbolic link) of this user's, and makes each below `top` 0700.
/// `top` itself (the state directory, which the user may have named) keeps its mode, but is
/// refused when its group or others can write it.
fn ensure_private_dirs(top: &Path, dir: &Path) -> anyhow::Result<()> {
    DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
        .with_context(|| format!("creating the log directory {}", dir.display()))?;
    let uid = ipc::effective_uid();
    for path in dir.ancestors().take_while(|p| p.starts_with(top)) {
        let meta = std::fs::symlink_metadata(path)
            .with_context(|| format!("checking the log directory {}", path.display()))?;
        if !meta.is_dir() {
            anyhow::bail!(
                "refusing the log directory {}: it is not a directory (a symbolic link is \
                 never followed)",
                path.display()
            );
        }
        if meta.uid() != uid {
            anyhow::bail!(
                "refusing the log directory {}: it belongs to uid {}, but pfnav runs as uid \
                 {uid}; set {STATE_DIR_ENV} to a directory of your own",
                path.display(),
                meta.uid()
            );
        }
        if path == top {
            if meta.mode() & 0o022 != 0 {
                anyhow::bail!(
                    "refusing the log directory {}: its group or others can write it (mode \
                     {:04o}); make it private (chmod 700) or set {STATE_DIR_ENV} to another",
                    path.display(),
                    meta.mode() & 0o7777
                );
            }
        } else if meta.mode() & 0o777 != 0o700 {
            std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o700))
                .with_context(|| format!("making {} private (0700)", path.display()))?;
        }
    }
    Ok(())
}

/// Opens `path` to append to it, creating it 0600 (an existing file is made 0600 too).
fn open_append(path: &Path) -> std::io::Result<File> {
    let file = OpenOptions::new()
        .create(true)
        .append(true)
        .mode(0o600)
        .custom_flags(libc::O_NOFOLLOW)
        .open(path)?;
    if file.metadata()?.mode() & 0o777 != 0o600 {
        file.set_permissions(std::fs::Permissions::from_mode(0o600))?;
    }
    Ok(file)
}

/// The run directory of a run this process supervises: made at the run's start, it holds the
/// supervisor's log (this process's log goes there while the value lives) and each child's.
#[derive(Debug)]
pub struct RunLog {
    dir: PathBuf,
}

impl RunLog {
    /// Makes `run`'s directory, removes the run directories beyond the newest [`KEPT_RUNS`],
    /// and sends this process's log to its `supervisor.log`.
    pub fn start(run: &RunId) -> anyhow::Result<Self> {
        let state = state_dir();
        let dir = state.join("runs").join(run.as_str());
        ensure_private_dirs(&state, &dir)?;
        let path = dir.join(SUPERVISOR_LOG);
        let file = open_append(&path).with_context(|| format!("creating {}", path.display()))?;
        prune_runs(
            &state.join("runs"),
            KEPT_RUNS,
            &crate::supervisor::live_runs(),
        );
        *RUN_LOG
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(file);
        Ok(Self { dir })
    }

    /// The run directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for RunLog {
    /// The log goes back to stderr.
    fn drop(&mut self) {
        *RUN_LOG
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner()) = None;
    }
}

/// Whether `name` can be a log file's name: a launch name of `[A-Za-z0-9_-]`.
fn is_file_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// The log file of process `name` of `run`, opened to append (0600), for the child's stdout and
/// stderr; `None` when the run has no directory (it could not be made: the supervisor said so)
/// or `name` cannot be a file name.
pub fn open_process_log(run: &RunId, name: &str) -> Option<File> {
    if !is_file_name(name) || name == "supervisor" {
        return None;
    }
    let dir = run_dir(run);
    if !dir.is_dir() {
        return None;
    }
    match open_append(&dir.join(format!("{name}.log"))) {
        Ok(file) => Some(file),
        Err(error) => {
            tracing::warn!(process = name, %error, "cannot open the process's log file");
            None
        }
    }
}

/// The error a child of `run` ended with, from its log: the last `pfnav: error:` line (what
/// `pfnav node` prints on failure), else the last line of a panic; `None` when there is none.
pub fn last_error(run: &RunId, name: &str) -> Option<String> {
    if !is_file_name(name) {
        return None;
    }
    let text = std::fs::read(run_dir(run).join(format!("{name}.log"))).ok()?;
    // The tail is enough: the error is the last thing a failing process writes.
    let tail = String::from_utf8_lossy(&text[text.len().saturating_sub(64 * 1024)..]).into_owned();
    last_error_in(&tail)
}

fn last_error_in(log: &str) -> Option<String> {
    let lines: Vec<&str> = log.lines().collect();
    if let Some(error) = lines
        .iter()
        .rev()
        .find_map(|line| line.split_once("pfnav: error: ").map(|(_, e)| e))
    {
        return Some(error.to_owned());
    }
    let at = lines
        .iter()
        .rposition(|line| line.contains("panicked at"))?;
    Some(match lines.get(at + 1) {
        Some(message) => format!("{} {message}", lines[at]),
        None => lines[at].to_owned(),
    })
}

/// The start time of a run (realtime ns) from its id, `<pid>-<ns in hex>` (see `RunId::fresh`).
pub fn started_ns(run: &str) -> Option<u64> {
    let (_, hex) = run.rsplit_once('-')?;
    u64::from_str_radix(hex, 16).ok()
}

/// A run directory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunDir {
    /// The run id.
    pub id: String,
    /// The directory.
    pub dir: PathBuf,
    /// The run's start, realtime ns: from its id, else the directory's change time.
    pub started_ns: u64,
}

/// The run directories in `runs`, oldest first.
pub fn run_dirs_in(runs: &Path) -> Vec<RunDir> {
    let Ok(entries) = std::fs::read_dir(runs) else {
        return Vec::new();
    };
    let mut dirs: Vec<RunDir> = entries
        .filter_map(Result::ok)
        .filter_map(|entry| {
            let id = entry.file_name().into_string().ok()?;
            RunId::new(&id).ok()?;
            let meta = entry.metadata().ok().filter(|m| m.is_dir())?;
            let started_ns = started_ns(&id).unwrap_or_else(|| {
                u64::try_from(meta.ctime())
                    .unwrap_or(0)
                    .saturating_mul(1_000_000_000)
            });
            Some(RunDir {
                dir: entry.path(),
                id,
                started_ns,
            })
        })
        .collect();
    dirs.sort_by(|a, b| (a.started_ns, &a.id).cmp(&(b.started_ns, &b.id)));
    dirs
}

/// Removes the run directories in `runs` beyond the newest `keep`, but those of `live` runs.
/// Returns how many were removed. Another run start may remove the same ones at once: a
/// directory already gone is not an error.
pub fn prune_runs(runs: &Path, keep: usize, live: &[RunId]) -> usize {
    let dirs = run_dirs_in(runs);
    let old = dirs.len().saturating_sub(keep);
    let mut removed = 0;
    for run in &dirs[..old] {
        if live.iter().any(|l| l.as_str() == run.id) {
            continue;
        }
        match std::fs::remove_dir_all(&run.dir) {
            Ok(()) => removed += 1,
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => {}
            Err(error) => {
                tracing::warn!(dir = %run.dir.display(), %error, "cannot remove an old run's logs")
            }
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_level_wins_over_a_bare_level_in_rust_log() {
        // (-v count, -q count, RUST_LOG, filter)
        let cases = [
            (0, 0, None, "info"),
            (1, 0, None, "debug"),
            (2, 0, None, "trace"),
            (5, 0, None, "trace"),
            (0, 1, None, "error"),
            (0, 0, Some("warn"), "info,warn"),
            (0, 0, Some("  "), "info"),
            (0, 0, Some("ipc=debug"), "info,ipc=debug"),
            (1, 0, Some("warn,ipc=trace"), "warn,ipc=trace,debug"),
            (0, 2, Some("debug"), "debug,error"),
        ];
        for (verbose, quiet, rust_log, expected) in cases {
            assert_eq!(
                filter_spec(verbose, quiet, rust_log),
                expected,
                "-v × {verbose}, -q × {quiet}, RUST_LOG={rust_log:?}"
            );
        }
    }

    /// What each filter lets through, as tracing-subscriber reads it: the later bare level wins.
    #[test]
    fn the_filters_mean_what_the_docs_say() {
        let max = |spec: &str| EnvFilter::builder().parse(spec).unwrap().max_level_hint();
        assert_eq!(max("info"), Some(tracing::Level::INFO.into()));
        let filter = |spec: &str| {
            let subscriber =
                tracing_subscriber::registry().with(EnvFilter::builder().parse(spec).unwrap());
            tracing::subscriber::with_default(subscriber, || {
                [
                    tracing::enabled!(tracing::Level::DEBUG),
                    tracing::enabled!(tracing::Level::INFO),
                    tracing::enabled!(tracing::Level::WARN),
                ]
            })
        };
        use tracing_subscriber::layer::SubscriberExt;
        assert_eq!(filter(&filter_spec(0, 0, None)), [false, true, true]);
        assert_eq!(filter(&filter_spec(1, 0, None)), [true, true, true]);
        assert_eq!(filter(&filter_spec(0, 1, None)), [false, false, false]);
        assert_eq!(
            filter(&filter_spec(0, 0, Some("warn"))),
            [false, false, true]
        );
        assert_eq!(filter(&filter_spec(1, 0, Some("warn"))), [true, true, true]);
    }

    #[test]
    fn the_state_directory_is_the_users_own() {
        let uid = 1000;
        let owner = |path: &Path| match path.to_str() {
            Some("/home/me" | "/home/me/.state") => Some(1000),
            Some("/root") => Some(0),
            _ => None,
        };
        let os = |s: &'static str| Some(OsStr::new(s));
        let cases = [
            (
                os("/tmp/t"),
                os("/home/me/.state"),
                os("/home/me"),
                "/tmp/t",
            ),
            (
                None,
                os("/home/me/.state"),
                os("/home/me"),
                "/home/me/.state/pfnav",
            ),
            (
                None,
                os("relative"),
                os("/home/me"),
                "/home/me/.local/state/pfnav",
            ),
            (None, None, os("/home/me"), "/home/me/.local/state/pfnav"),
            // Run as another user (setpriv keeps HOME): not this user's home.
            (None, None, os("/root"), "/tmp/pfnav-1000"),
            (None, None, None, "/tmp/pfnav-1000"),
            (os(""), None, None, "/tmp/pfnav-1000"),
        ];
        for (state, xdg, home, expected) in cases {
            assert_eq!(
                state_dir_for(state, xdg, home, uid, owner),
                Path::new(expected),
                "{state:?} {xdg:?} {home:?}"
            );
        }
    }

    /// A fresh directory under the system's temporary directory, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> Self {
            let dir = std::env::temp_dir().join(format!(
                "pfnav-logs-test-{name}-{}-{}",
                std::process::id(),
                ipc::monotonic_ns()
            ));
            std::fs::create_dir_all(&dir).unwrap();
            Self(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn old_run_directories_are_removed_but_the_newest_and_live_ones() {
        let temp = TempDir::new("prune");
        let runs = temp.0.join("runs");
        let ids: Vec<String> = (1..=6u64).map(|i| format!("77-{:x}", i * 1000)).collect();
        for id in &ids {
            std::fs::create_dir_all(runs.join(id)).unwrap();
            std::fs::write(runs.join(id).join("avoid.log"), "x\n").unwrap();
        }
        std::fs::create_dir_all(runs.join("not a run")).unwrap();
        let live = [RunId::new(&ids[0]).unwrap()];
        assert_eq!(prune_runs(&runs, 3, &live), 2);
        let left: Vec<String> = run_dirs_in(&runs).into_iter().map(|r| r.id).collect();
        assert_eq!(left, [&*ids[0], &ids[3], &ids[4], &ids[5]]);
        assert!(
            runs.join("not a run").is_dir(),
            "only run directories are touched"
        );
        assert_eq!(prune_runs(&runs, 3, &live), 0);
    }

    #[test]
    fn log_directories_are_0700_and_log_files_0600() {
        let temp = TempDir::new("modes");
        let mode = |path: &Path| std::fs::metadata(path).unwrap().mode() & 0o777;
        std::fs::set_permissions(&temp.0, std::fs::Permissions::from_mode(0o775)).unwrap();
        let dir = temp.0.join("runs").join("1-2");
        let error = ensure_private_dirs(&temp.0, &dir).unwrap_err().to_string();
        assert!(
            error.contains("its group or others can write it"),
            "{error}"
        );
        // The state directory the user named keeps its mode; what pfnav makes in it is 0700.
        std::fs::set_permissions(&temp.0, std::fs::Permissions::from_mode(0o755)).unwrap();
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
        ensure_private_dirs(&temp.0, &dir).unwrap();
        assert_eq!(mode(&temp.0), 0o755);
        for path in [&temp.0.join("runs"), &dir] {
            assert_eq!(mode(path), 0o700, "{}", path.display());
        }
        let log = dir.join("avoid.log");
        std::fs::write(&log, "generation 0\n").unwrap();
        std::fs::set_permissions(&log, std::fs::Permissions::from_mode(0o644)).unwrap();
        let mut file = open_append(&log).unwrap();
        file.write_all(b"generation 1\n").unwrap();
        assert_eq!(std::fs::metadata(&log).unwrap().mode() & 0o777, 0o600);
        assert_eq!(
            std::fs::read_to_string(&log).unwrap(),
            "generation 0\ngeneration 1\n",
            "a new generation appends"
        );
        let link = temp.0.join("link");
        std::os::unix::fs::symlink(&dir, &link).unwrap();
        let error = ensure_private_dirs(&temp.0, &link).unwrap_err().to_string();
        assert!(error.contains("not a directory"), "{error}");
    }

    #[test]
    fn a_process_last_error_is_found_in_its_log() {
        let log = "2026-12-20T13:00:00.000001Z  INFO launch::node: started\n\
                   pfnav: error: writing record /dev/full: No space left on device (os error 28)\n";
        assert_eq!(
            last_error_in(log).as_deref(),
            Some("writing record /dev/full: No space left on device (os error 28)")
        );
        let panic =
            "a\nthread 'main' panicked at src/x.rs:3:5:\nboom\nnote: run with RUST_BACKTRACE\n";
        assert_eq!(
            last_error_in(panic).as_deref(),
            Some("thread 'main' panicked at src/x.rs:3:5: boom")
        );
        assert_eq!(last_error_in("2026-12-20T13:00:00Z  INFO started\n"), None);
    }

    #[test]
    fn a_run_starts_when_its_id_says() {
        assert_eq!(
            started_ns("17658-18f2f9394f5cc0f4"),
            Some(0x18f2f9394f5cc0f4)
        );
        assert_eq!(started_ns("run"), None);
    }
}
