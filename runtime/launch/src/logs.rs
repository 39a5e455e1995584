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
//! `/tmp/pfnav-<uid>`. Every directory pfnav makes there is 0700 and every file 0600.
//!
//! **Whose.** The state directory may lie where others can write (`/tmp`), so what is there is
//! checked before anything is written: the state directory, its `runs` and each run's directory
//! are opened one from the other without following links (`openat`, `O_NOFOLLOW |
//! O_DIRECTORY`), made with `mkdirat` (which makes nothing where anything is) and refused, with
//! their owner and what to do, unless they are directories of this process's effective uid. A
//! looser directory of ours is made 0700, but a state directory the user named keeps its mode
//! and is refused only when its group or others can write it. The log files are made 0600 in the
//! run directory's checked descriptor (`openat`, `O_NOFOLLOW | O_CREAT`), which the supervisor
//! holds while the run lives; the children inherit theirs as stdout and stderr. A link swapped in
//! after a check therefore redirects nothing, and a refused directory gets nothing written.
//!
//! **How many.** Each run start keeps the newest [`KEPT_RUNS`] run directories and removes the
//! older ones (never a run whose supervisor still runs).

use anyhow::Context;
use ipc::RunId;
use rustix::fs::{AtFlags, Dir, FileType, Mode, OFlags};
use rustix::io::Errno;
use std::ffi::OsStr;
use std::fs::{DirBuilder, File};
use std::io::{Read, Write};
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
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

/// Directives that go with the default level: RustDDS (the ROS 2 bridge's DDS) says at info
/// what is routine for it, e.g. a line per queued event as a participant leaves its domain.
const DEFAULT_QUIETER: &str = "rustdds=warn";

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
        (None, None) => format!("{DEFAULT_LEVEL},{DEFAULT_QUIETER}"),
        (None, Some(env)) => format!("{DEFAULT_LEVEL},{DEFAULT_QUIETER},{env}"),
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
/// `owner_of` tells a path's owner. Chooses only; [`RunLog::start`] makes and checks it.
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

/// Whether the state directory is one the user named ([`STATE_DIR_ENV`]) rather than one of
/// pfnav's defaults: a named one keeps its mode (see [`DirRule::Named`]).
fn state_dir_is_named() -> bool {
    std::env::var_os(STATE_DIR_ENV).is_some_and(|dir| !dir.is_empty())
}

/// What a directory of the state tree must be besides a real directory (never reached through
/// a symbolic link) of this process's effective uid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DirRule {
    /// The state directory the user named: it keeps its mode, but is refused when its group or
    /// others can write it (they could have put links or directories of theirs in it).
    Named,
    /// A directory of pfnav's own (a default state directory, `runs`, a run's): made 0700, and
    /// one of ours with a looser mode made 0700.
    Private,
}

/// How every directory of the state tree is opened; `NOFOLLOW` is added for the checked ones.
const DIR_FLAGS: OFlags = OFlags::RDONLY
    .union(OFlags::DIRECTORY)
    .union(OFlags::CLOEXEC);

/// A directory of the state tree, checked and held open. Everything pfnav makes or opens in it
/// goes through this descriptor (`mkdirat`, `openat` with `O_NOFOLLOW`), never through its path:
/// a link or a foreign directory put in place of the path after the check redirects nothing.
#[derive(Debug)]
struct CheckedDir {
    fd: OwnedFd,
    /// Its path, for messages.
    path: PathBuf,
}

impl CheckedDir {
    /// Opens the state directory `state` (checked by `rule`), making it 0700 when it is missing,
    /// and its missing parents 0700 too. The path up to its parent is followed as given: those
    /// directories are the user's to choose (a home of theirs, a directory they named, `/tmp`);
    /// the state directory itself and everything below it are never reached through a link.
    fn open_state(state: &Path, rule: DirRule) -> anyhow::Result<Self> {
        let (Some(parent), Some(name)) = (state.parent(), state.file_name()) else {
            anyhow::bail!(
                "{} cannot be a state directory: set {STATE_DIR_ENV} to a directory of your own",
                state.display()
            );
        };
        let parent = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        if !parent.is_dir() {
            DirBuilder::new()
                .recursive(true)
                .mode(0o700)
                .create(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
        }
        let parent_fd = rustix::fs::openat(rustix::fs::CWD, parent, DIR_FLAGS, Mode::empty())
            .map_err(std::io::Error::from)
            .with_context(|| format!("opening {}", parent.display()))?;
        Self::open_in(parent_fd.as_fd(), state.to_path_buf(), name, rule)
    }

    /// Opens the directory `name` in this one (0700, made when missing).
    fn open_child(&self, name: &str) -> anyhow::Result<Self> {
        Self::open_in(
            self.fd.as_fd(),
            self.path.join(name),
            OsStr::new(name),
            DirRule::Private,
        )
    }

    /// Opens the directory `name` in `parent` (whose path with `name` is `path`): makes it 0700
    /// when nothing is there, refuses whatever is not a directory of this user's (by `rule`).
    fn open_in(
        parent: BorrowedFd<'_>,
        path: PathBuf,
        name: &OsStr,
        rule: DirRule,
    ) -> anyhow::Result<Self> {
        // mkdirat makes nothing where anything already is, a dangling link included, so nothing
        // is ever made through a link; what is there is checked on the descriptor below.
        match rustix::fs::mkdirat(parent, name, Mode::RWXU) {
            Ok(()) | Err(Errno::EXIST) => {}
            Err(error) => {
                return Err(std::io::Error::from(error))
                    .with_context(|| format!("creating {}", path.display()));
            }
        }
        let fd = match rustix::fs::openat(parent, name, DIR_FLAGS | OFlags::NOFOLLOW, Mode::empty())
        {
            Ok(fd) => fd,
            Err(Errno::LOOP | Errno::NOTDIR) => return Err(not_a_directory(parent, name, &path)),
            Err(error) => {
                return Err(std::io::Error::from(error))
                    .with_context(|| format!("opening {}", path.display()));
            }
        };
        let stat = rustix::fs::fstat(&fd)
            .map_err(std::io::Error::from)
            .with_context(|| format!("checking {}", path.display()))?;
        let uid = ipc::effective_uid();
        let mode = stat.st_mode & 0o7777;
        if stat.st_uid != uid {
            anyhow::bail!(
                "{} belongs to uid {} (mode {mode:04o}), not to you (uid {uid}): remove it or set \
                 {STATE_DIR_ENV} to a directory of your own",
                path.display(),
                stat.st_uid
            );
        }
        match rule {
            DirRule::Named if mode & 0o022 != 0 => anyhow::bail!(
                "{} is yours, but its group or others can write it (mode {mode:04o}): make it \
                 private (chmod 700 {}) or set {STATE_DIR_ENV} to another directory",
                path.display(),
                path.display()
            ),
            // Ours, and not a link (checked on this descriptor): it may be made private. What
            // others may have put in it while it was open is checked as it is reached.
            DirRule::Private if mode != 0o700 => rustix::fs::fchmod(&fd, Mode::RWXU)
                .map_err(std::io::Error::from)
                .with_context(|| format!("making {} private (0700)", path.display()))?,
            DirRule::Named | DirRule::Private => {}
        }
        Ok(Self { fd, path })
    }

    /// Opens the file `name` in this directory to append to it, creating it 0600 (an existing
    /// one is made 0600). A link is refused (never followed), and so is anything but a regular
    /// file of this user's; the open does not wait on a FIFO put there.
    fn open_append(&self, name: &str) -> anyhow::Result<File> {
        let flags = OFlags::WRONLY
            | OFlags::APPEND
            | OFlags::CREATE
            | OFlags::NOFOLLOW
            | OFlags::NOCTTY
            | OFlags::NONBLOCK
            | OFlags::CLOEXEC;
        let file = self.open_file(name, flags, Mode::RUSR | Mode::WUSR)?;
        let path = self.path.join(name);
        let mode = file
            .metadata()
            .with_context(|| format!("checking {}", path.display()))?
            .mode();
        if mode & 0o7777 != 0o600 {
            file.set_permissions(std::fs::Permissions::from_mode(0o600))
                .with_context(|| format!("making {} private (0600)", path.display()))?;
        }
        // Writes block as usual: O_NONBLOCK was for the open only.
        rustix::fs::fcntl_getfl(&file)
            .and_then(|flags| rustix::fs::fcntl_setfl(&file, flags - OFlags::NONBLOCK))
            .map_err(std::io::Error::from)
            .with_context(|| format!("opening {}", path.display()))?;
        Ok(file)
    }

    /// The contents of the file `name` in this directory (a regular file of this user's, not
    /// reached through a link).
    fn read(&self, name: &str) -> anyhow::Result<Vec<u8>> {
        let flags = OFlags::RDONLY | OFlags::NOFOLLOW | OFlags::NONBLOCK | OFlags::CLOEXEC;
        let mut file = self.open_file(name, flags, Mode::empty())?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes)
            .with_context(|| format!("reading {}", self.path.join(name).display()))?;
        Ok(bytes)
    }

    /// Opens the file `name` in this directory with `flags` (which hold `O_NOFOLLOW`), and
    /// refuses it unless it is a regular file of this user's.
    fn open_file(&self, name: &str, flags: OFlags, mode: Mode) -> anyhow::Result<File> {
        let path = self.path.join(name);
        let fd = match rustix::fs::openat(&self.fd, name, flags, mode) {
            Ok(fd) => fd,
            Err(Errno::LOOP) => {
                anyhow::bail!(
                    "{} is a symbolic link: pfnav never follows one there; remove it",
                    path.display()
                )
            }
            Err(error) => {
                return Err(std::io::Error::from(error))
                    .with_context(|| format!("opening {}", path.display()));
            }
        };
        let file = File::from(fd);
        let meta = file
            .metadata()
            .with_context(|| format!("checking {}", path.display()))?;
        let uid = ipc::effective_uid();
        if !meta.is_file() || meta.uid() != uid {
            anyhow::bail!(
                "{} is not a regular file of yours (uid {uid}) but a {} of uid {}: remove it",
                path.display(),
                kind_of(meta.mode()),
                meta.uid()
            );
        }
        Ok(file)
    }
}

/// What a file of mode `st_mode` is, for messages.
fn kind_of(st_mode: u32) -> &'static str {
    match FileType::from_raw_mode(st_mode) {
        FileType::RegularFile => "regular file",
        FileType::Directory => "directory",
        FileType::Symlink => "symbolic link",
        FileType::Fifo => "FIFO",
        FileType::Socket => "socket",
        _ => "device",
    }
}

/// The error for `name` in `parent` (at `path`), which is not a directory: what it is, whose,
/// and what to do.
fn not_a_directory(parent: BorrowedFd<'_>, name: &OsStr, path: &Path) -> anyhow::Error {
    let advice = format!("remove it or set {STATE_DIR_ENV} to a directory of your own");
    let Ok(stat) = rustix::fs::statat(parent, name, AtFlags::SYMLINK_NOFOLLOW) else {
        return anyhow::anyhow!("{} is not a directory: {advice}", path.display());
    };
    if FileType::from_raw_mode(stat.st_mode) == FileType::Symlink {
        let target = rustix::fs::readlinkat(parent, name, Vec::new())
            .map(|target| format!(" to {}", target.to_string_lossy()))
            .unwrap_or_default();
        return anyhow::anyhow!(
            "{} is a symbolic link{target} (the link belongs to uid {}), not a directory: pfnav \
             never follows a link there; {advice}",
            path.display(),
            stat.st_uid
        );
    }
    anyhow::anyhow!(
        "{} is a {} of uid {}, not a directory: {advice}",
        path.display(),
        kind_of(stat.st_mode),
        stat.st_uid
    )
}

/// Opens (making what is missing) the state directory `state`, its `runs` and the directory of
/// run `run` in it, each checked (see [`CheckedDir`]): returns `runs` and the run's directory.
fn open_run_dirs(
    state: &Path,
    rule: DirRule,
    run: &str,
) -> anyhow::Result<(CheckedDir, CheckedDir)> {
    let runs = CheckedDir::open_state(state, rule)?.open_child("runs")?;
    let dir = runs.open_child(run)?;
    Ok((runs, dir))
}

/// The directory of the run this process supervises, held open while its [`RunLog`] lives:
/// the children's log files are opened in it (they inherit them as stdout and stderr, and open
/// nothing of the state tree themselves).
struct LiveRunDir {
    run: String,
    dir: CheckedDir,
}

static LIVE_RUN_DIR: Mutex<Option<LiveRunDir>> = Mutex::new(None);

/// Runs `f` on the checked directory of `run` when it is the run this process supervises.
fn with_live_run_dir<T>(run: &RunId, f: impl FnOnce(&CheckedDir) -> Option<T>) -> Option<T> {
    let live = LIVE_RUN_DIR
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    live.as_ref()
        .filter(|live| live.run == run.as_str())
        .and_then(|live| f(&live.dir))
}

/// The run directory of a run this process supervises: made at the run's start, it holds the
/// supervisor's log (this process's log goes there while the value lives) and each child's.
#[derive(Debug)]
pub struct RunLog {
    dir: PathBuf,
}

impl RunLog {
    /// Makes `run`'s directory, removes the run directories beyond the newest [`KEPT_RUNS`],
    /// and sends this process's log to its `supervisor.log`. Refuses (writing nothing) a state
    /// directory, `runs` or run directory that is a link, not a directory, or not this user's.
    pub fn start(run: &RunId) -> anyhow::Result<Self> {
        let rule = if state_dir_is_named() {
            DirRule::Named
        } else {
            DirRule::Private
        };
        let (runs, dir) = open_run_dirs(&state_dir(), rule, run.as_str())?;
        let file = dir.open_append(SUPERVISOR_LOG)?;
        prune_runs(&runs, KEPT_RUNS, &crate::runs::live_runs());
        let path = dir.path.clone();
        *LIVE_RUN_DIR
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(LiveRunDir {
            run: run.as_str().to_owned(),
            dir,
        });
        *RUN_LOG
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(file);
        Ok(Self { dir: path })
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
        *LIVE_RUN_DIR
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

/// The log file of process `name` of `run`, opened to append (0600) in the run's checked
/// directory, for the child's stdout and stderr (the child inherits it and opens no file of
/// its own there); `None` when `run` is not the run this process supervises with a directory
/// (it could not be made: the supervisor said so) or `name` cannot be a file name.
pub fn open_process_log(run: &RunId, name: &str) -> Option<File> {
    if !is_file_name(name) || name == "supervisor" {
        return None;
    }
    with_live_run_dir(run, |dir| match dir.open_append(&format!("{name}.log")) {
        Ok(file) => Some(file),
        Err(error) => {
            tracing::warn!(
                process = name,
                "cannot open the process's log file: {error:#}"
            );
            None
        }
    })
}

/// The error a child of `run` (the run this process supervises) ended with, from its log: the
/// last `pfnav: error:` line (what `pfnav node` prints on failure), else the last line of a
/// panic; `None` when there is none.
pub fn last_error(run: &RunId, name: &str) -> Option<String> {
    if !is_file_name(name) {
        return None;
    }
    let text = with_live_run_dir(run, |dir| dir.read(&format!("{name}.log")).ok())?;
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
            Some(RunDir {
                started_ns: started_or_changed_ns(&id, meta.ctime()),
                dir: entry.path(),
                id,
            })
        })
        .collect();
    dirs.sort_by(|a, b| (a.started_ns, &a.id).cmp(&(b.started_ns, &b.id)));
    dirs
}

/// The run directories in the checked directory `runs`, oldest first (as [`run_dirs_in`]).
fn run_dirs_at(runs: &CheckedDir) -> Vec<RunDir> {
    let Ok(entries) = Dir::read_from(&runs.fd) else {
        return Vec::new();
    };
    let mut dirs: Vec<RunDir> = entries
        .filter_map(Result::ok)
        .filter_map(|entry| {
            let id = entry.file_name().to_str().ok()?.to_owned();
            RunId::new(&id).ok()?;
            let stat =
                rustix::fs::statat(&runs.fd, entry.file_name(), AtFlags::SYMLINK_NOFOLLOW).ok()?;
            if FileType::from_raw_mode(stat.st_mode) != FileType::Directory {
                return None;
            }
            #[allow(
                clippy::useless_conversion,
                reason = "st_ctime is a C long, i32 on 32-bit targets"
            )]
            let ctime_s = i64::from(stat.st_ctime);
            Some(RunDir {
                started_ns: started_or_changed_ns(&id, ctime_s),
                dir: runs.path.join(&id),
                id,
            })
        })
        .collect();
    dirs.sort_by(|a, b| (a.started_ns, &a.id).cmp(&(b.started_ns, &b.id)));
    dirs
}

/// The start of run `id` from its id, else its directory's change time `ctime_s` (s).
fn started_or_changed_ns(id: &str, ctime_s: i64) -> u64 {
    started_ns(id).unwrap_or_else(|| {
        u64::try_from(ctime_s)
            .unwrap_or(0)
            .saturating_mul(1_000_000_000)
    })
}

/// Removes the run directories in `runs` beyond the newest `keep`, but those of `live` runs.
/// Returns how many were removed. Another run start may remove the same ones at once: a
/// directory already gone is not an error. Everything is removed relative to `runs`'s
/// descriptor, without following a link.
fn prune_runs(runs: &CheckedDir, keep: usize, live: &[RunId]) -> usize {
    let dirs = run_dirs_at(runs);
    let old = dirs.len().saturating_sub(keep);
    let mut removed = 0;
    for run in &dirs[..old] {
        if live.iter().any(|l| l.as_str() == run.id) {
            continue;
        }
        match remove_tree_at(runs.fd.as_fd(), OsStr::new(&run.id)) {
            Ok(()) => removed += 1,
            Err(Errno::NOENT) => {}
            Err(error) => {
                tracing::warn!(dir = %run.dir.display(), error = %std::io::Error::from(error), "cannot remove an old run's logs")
            }
        }
    }
    removed
}

/// Removes the directory `name` in `parent` and everything in it, reaching each entry through
/// its directory's descriptor and following no link (a link is removed, not its target).
fn remove_tree_at(parent: BorrowedFd<'_>, name: &OsStr) -> rustix::io::Result<()> {
    let dir = rustix::fs::openat(parent, name, DIR_FLAGS | OFlags::NOFOLLOW, Mode::empty())?;
    // The names first: removing entries while reading the directory may skip some.
    let names: Vec<std::ffi::CString> = Dir::read_from(&dir)?
        .filter_map(Result::ok)
        .map(|entry| entry.file_name().to_owned())
        .filter(|name| name.as_bytes() != b"." && name.as_bytes() != b"..")
        .collect();
    for entry in &names {
        match rustix::fs::unlinkat(&dir, entry.as_c_str(), AtFlags::empty()) {
            Ok(()) | Err(Errno::NOENT) => {}
            Err(Errno::ISDIR) => {
                remove_tree_at(dir.as_fd(), OsStr::from_bytes(entry.as_bytes()))?;
            }
            Err(error) => return Err(error),
        }
    }
    rustix::fs::unlinkat(parent, name, AtFlags::REMOVEDIR)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_level_wins_over_a_bare_level_in_rust_log() {
        // (-v count, -q count, RUST_LOG, filter)
        let cases = [
            (0, 0, None, "info,rustdds=warn"),
            (1, 0, None, "debug"),
            (2, 0, None, "trace"),
            (5, 0, None, "trace"),
            (0, 1, None, "error"),
            (0, 0, Some("warn"), "info,rustdds=warn,warn"),
            (0, 0, Some("  "), "info,rustdds=warn"),
            (0, 0, Some("ipc=debug"), "info,rustdds=warn,ipc=debug"),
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
    fn rustdds_says_only_warnings_by_default_and_what_rust_log_asks_for() {
        use tracing_subscriber::layer::SubscriberExt;
        let rustdds_info = |spec: &str| {
            let subscriber =
                tracing_subscriber::registry().with(EnvFilter::builder().parse(spec).unwrap());
            tracing::subscriber::with_default(subscriber, || {
                [
                    tracing::enabled!(target: "rustdds::rtps", tracing::Level::INFO),
                    tracing::enabled!(target: "rustdds::rtps", tracing::Level::WARN),
                ]
            })
        };
        assert_eq!(rustdds_info(&filter_spec(0, 0, None)), [false, true]);
        assert_eq!(
            rustdds_info(&filter_spec(0, 0, Some("rustdds=info"))),
            [true, true]
        );
        assert_eq!(rustdds_info(&filter_spec(1, 0, None)), [true, true]);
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
    fn temp_dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("pfnav-logs-test-{name}-"))
            .tempdir()
            .unwrap()
    }

    #[test]
    fn old_run_directories_are_removed_but_the_newest_and_live_ones() {
        let temp = temp_dir("prune");
        let runs = temp.path().join("runs");
        let ids: Vec<String> = (1..=6u64).map(|i| format!("77-{:x}", i * 1000)).collect();
        for id in &ids {
            std::fs::create_dir_all(runs.join(id).join("sub")).unwrap();
            std::fs::write(runs.join(id).join("avoid.log"), "x\n").unwrap();
            std::fs::write(runs.join(id).join("sub").join("deeper.log"), "x\n").unwrap();
        }
        std::fs::create_dir_all(runs.join("not a run")).unwrap();
        // A link named like the oldest run: neither it nor what it points to is removed.
        let elsewhere = temp_dir("prune-elsewhere");
        std::fs::write(elsewhere.path().join("keep.log"), "x\n").unwrap();
        std::os::unix::fs::symlink(elsewhere.path(), runs.join("77-1")).unwrap();
        let checked = CheckedDir::open_state(temp.path(), DirRule::Named)
            .unwrap()
            .open_child("runs")
            .unwrap();
        let live = [RunId::new(&ids[0]).unwrap()];
        assert_eq!(prune_runs(&checked, 3, &live), 2);
        let left: Vec<String> = run_dirs_in(&runs).into_iter().map(|r| r.id).collect();
        assert_eq!(left, [&*ids[0], &ids[3], &ids[4], &ids[5]]);
        assert!(
            runs.join("not a run").is_dir(),
            "only run directories are touched"
        );
        assert!(
            elsewhere.path().join("keep.log").is_file(),
            "no link is followed"
        );
        assert_eq!(prune_runs(&checked, 3, &live), 0);
    }

    fn mode(path: &Path) -> u32 {
        std::fs::symlink_metadata(path).unwrap().mode() & 0o7777
    }

    /// The names in `dir`: what pfnav made there.
    fn entries(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    }

    /// The hostile user of these tests (`nobody`).
    const OTHER_UID: u32 = 65534;

    /// Whether this process can give files away to [`OTHER_UID`] (it runs as root).
    fn can_chown() -> bool {
        ipc::effective_uid() == 0
    }

    fn give_away(path: &Path) {
        std::os::unix::fs::chown(path, Some(OTHER_UID), Some(OTHER_UID)).unwrap();
    }

    #[test]
    fn log_directories_are_0700_and_log_files_0600() {
        let temp = temp_dir("modes");
        // A fresh default state directory: everything is made, 0700 and 0600.
        let state = temp.path().join("a").join("state");
        let (runs, dir) = open_run_dirs(&state, DirRule::Private, "1-2").unwrap();
        for path in [&temp.path().join("a"), &state, &runs.path, &dir.path] {
            assert_eq!(mode(path), 0o700, "{}", path.display());
        }
        assert_eq!(dir.path, state.join("runs").join("1-2"));
        let mut file = dir.open_append("avoid.log").unwrap();
        file.write_all(b"generation 0\n").unwrap();
        let log = dir.path.join("avoid.log");
        assert_eq!(mode(&log), 0o600);
        // An existing file is appended to and made 0600; a looser directory of ours 0700.
        std::fs::set_permissions(&log, std::fs::Permissions::from_mode(0o644)).unwrap();
        std::fs::set_permissions(&dir.path, std::fs::Permissions::from_mode(0o755)).unwrap();
        std::fs::set_permissions(&state, std::fs::Permissions::from_mode(0o777)).unwrap();
        let (_, dir) = open_run_dirs(&state, DirRule::Private, "1-2").unwrap();
        assert_eq!(mode(&state), 0o700);
        assert_eq!(mode(&dir.path), 0o700);
        let mut file = dir.open_append("avoid.log").unwrap();
        file.write_all(b"generation 1\n").unwrap();
        assert_eq!(mode(&log), 0o600);
        assert_eq!(
            dir.read("avoid.log").unwrap(),
            b"generation 0\ngeneration 1\n",
            "a new generation appends"
        );

        // The state directory the user named keeps its mode, unless others can write it.
        let named = temp.path().join("named");
        std::fs::create_dir(&named).unwrap();
        std::fs::set_permissions(&named, std::fs::Permissions::from_mode(0o775)).unwrap();
        let error = format!(
            "{:#}",
            open_run_dirs(&named, DirRule::Named, "1-2").unwrap_err()
        );
        assert!(
            error.contains(&format!("{} is yours, but its group", named.display()))
                && error.contains("mode 0775"),
            "{error}"
        );
        assert!(entries(&named).is_empty(), "nothing is made in it");
        std::fs::set_permissions(&named, std::fs::Permissions::from_mode(0o755)).unwrap();
        let (runs, _) = open_run_dirs(&named, DirRule::Named, "1-2").unwrap();
        assert_eq!(mode(&named), 0o755);
        assert_eq!(mode(&runs.path), 0o700);
    }

    /// `mkdir -m777 /tmp/pfnav-0; ln -s /any/dir /tmp/pfnav-0/runs` by another user: the state
    /// directory is refused for its owner before `runs` is looked at, and nothing is made at the
    /// link's target.
    #[test]
    fn a_foreign_world_writable_state_directory_is_refused() {
        let temp = temp_dir("foreign-777");
        let state = temp.path().join("pfnav-0");
        let target = temp.path().join("target");
        std::fs::create_dir(&state).unwrap();
        std::fs::create_dir(&target).unwrap();
        std::fs::set_permissions(&state, std::fs::Permissions::from_mode(0o777)).unwrap();
        std::os::unix::fs::symlink(&target, state.join("runs")).unwrap();
        if can_chown() {
            give_away(&state);
            give_away(&target);
            for rule in [DirRule::Private, DirRule::Named] {
                let error = format!("{:#}", open_run_dirs(&state, rule, "1-2").unwrap_err());
                assert!(
                    error.contains(&format!(
                        "{} belongs to uid {OTHER_UID} (mode 0777), not to you (uid {})",
                        state.display(),
                        ipc::effective_uid()
                    )) && error.contains("set PFNAV_STATE_DIR to a directory of your own"),
                    "{error}"
                );
                assert_eq!(mode(&state), 0o777, "a foreign directory is left as it is");
            }
        } else {
            // Not root: the directory cannot be given to another user, so this checks what an
            // unprivileged test can, a world-writable state directory of ours with the link in
            // it: the directory is made 0700 and the link refused (the foreign owner is checked
            // when the tests run as root).
            let error = format!(
                "{:#}",
                open_run_dirs(&state, DirRule::Private, "1-2").unwrap_err()
            );
            assert!(error.contains("is a symbolic link"), "{error}");
        }
        assert!(entries(&target).is_empty(), "nothing is made at the target");
        assert_eq!(entries(&state), ["runs"]);
    }

    /// The state directory is ours, but its `runs` is a link (to a directory of anyone's).
    #[test]
    fn a_symlinked_runs_directory_is_refused() {
        let temp = temp_dir("runs-link");
        let state = temp.path().join("state");
        let target = temp.path().join("target");
        std::fs::create_dir(&state).unwrap();
        std::fs::create_dir(&target).unwrap();
        let runs = state.join("runs");
        std::os::unix::fs::symlink(&target, &runs).unwrap();
        let owner = if can_chown() {
            give_away(&target);
            std::os::unix::fs::lchown(&runs, Some(OTHER_UID), Some(OTHER_UID)).unwrap();
            OTHER_UID
        } else {
            ipc::effective_uid()
        };
        for rule in [DirRule::Private, DirRule::Named] {
            let error = format!("{:#}", open_run_dirs(&state, rule, "1-2").unwrap_err());
            assert!(
                error.contains(&format!(
                    "{} is a symbolic link to {} (the link belongs to uid {owner}), not a directory",
                    runs.display(),
                    target.display()
                )),
                "{error}"
            );
        }
        assert!(entries(&target).is_empty(), "nothing is made at the target");
        // A run directory that is a link is refused the same way.
        std::fs::remove_file(&runs).unwrap();
        std::fs::create_dir(&runs).unwrap();
        std::os::unix::fs::symlink(&target, runs.join("1-2")).unwrap();
        let error = format!(
            "{:#}",
            open_run_dirs(&state, DirRule::Private, "1-2").unwrap_err()
        );
        assert!(
            error.contains(&format!(
                "{} is a symbolic link",
                runs.join("1-2").display()
            )),
            "{error}"
        );
        assert!(entries(&target).is_empty(), "nothing is made at the target");
    }

    /// `/tmp/pfnav-0` is a link: to a directory, or to nothing yet (which would be made).
    #[test]
    fn a_symlinked_state_directory_is_refused() {
        let temp = temp_dir("state-link");
        let target = temp.path().join("target");
        std::fs::create_dir(&target).unwrap();
        let state = temp.path().join("pfnav-0");
        std::os::unix::fs::symlink(&target, &state).unwrap();
        if can_chown() {
            std::os::unix::fs::lchown(&state, Some(OTHER_UID), Some(OTHER_UID)).unwrap();
        }
        for rule in [DirRule::Private, DirRule::Named] {
            let error = format!("{:#}", open_run_dirs(&state, rule, "1-2").unwrap_err());
            assert!(
                error.contains(&format!(
                    "{} is a symbolic link to {}",
                    state.display(),
                    target.display()
                )) && error.contains("(the link belongs to uid "),
                "{error}"
            );
        }
        assert!(entries(&target).is_empty(), "nothing is made at the target");
        let dangling = temp.path().join("pfnav-1");
        let nowhere = temp.path().join("nowhere");
        std::os::unix::fs::symlink(&nowhere, &dangling).unwrap();
        let error = format!(
            "{:#}",
            open_run_dirs(&dangling, DirRule::Private, "1-2").unwrap_err()
        );
        assert!(error.contains("is a symbolic link"), "{error}");
        assert!(!nowhere.exists(), "a dangling link's target is not made");
    }

    /// `/tmp/pfnav-0` is somebody else's, with a mode that looks private.
    #[test]
    fn a_state_directory_of_another_user_is_refused() {
        let temp = temp_dir("foreign");
        let state = temp.path().join("pfnav-0");
        std::fs::create_dir(&state).unwrap();
        if !can_chown() {
            // Not root: no directory can be given to another user, so a directory that is
            // already someone else's stands in for it: `/usr`, root's (where an unprivileged
            // test can make nothing anyway).
            let usr = Path::new("/usr");
            let owner = std::fs::metadata(usr).unwrap().uid();
            let error = format!(
                "{:#}",
                open_run_dirs(usr, DirRule::Named, "1-2").unwrap_err()
            );
            assert!(
                error.contains(&format!("/usr belongs to uid {owner} (mode ")),
                "{error}"
            );
            return;
        }
        give_away(&state);
        for permissions in [0o700, 0o755] {
            std::fs::set_permissions(&state, std::fs::Permissions::from_mode(permissions)).unwrap();
            for rule in [DirRule::Private, DirRule::Named] {
                let error = format!("{:#}", open_run_dirs(&state, rule, "1-2").unwrap_err());
                assert!(
                    error.contains(&format!(
                        "{} belongs to uid {OTHER_UID} (mode {permissions:04o}), not to you",
                        state.display()
                    )),
                    "{error}"
                );
            }
            assert!(entries(&state).is_empty(), "nothing is made in it");
        }
        // A foreign `runs` in a state directory of ours, and a foreign run directory.
        let ours = temp.path().join("ours");
        std::fs::create_dir_all(ours.join("runs").join("1-2")).unwrap();
        give_away(&ours.join("runs").join("1-2"));
        let error = format!(
            "{:#}",
            open_run_dirs(&ours, DirRule::Private, "1-2").unwrap_err()
        );
        assert!(
            error.contains(&format!(
                "{} belongs to uid {OTHER_UID}",
                ours.join("runs").join("1-2").display()
            )),
            "{error}"
        );
        give_away(&ours.join("runs"));
        let error = format!(
            "{:#}",
            open_run_dirs(&ours, DirRule::Private, "1-2").unwrap_err()
        );
        assert!(
            error.contains(&format!(
                "{} belongs to uid {OTHER_UID}",
                ours.join("runs").display()
            )),
            "{error}"
        );
    }

    /// The children's log files are made in the directory that was checked, through its
    /// descriptor: a link put in place of its path afterwards redirects nothing, and a link in
    /// place of a log file is refused.
    #[test]
    fn log_files_are_made_in_the_checked_directory_whatever_its_path_becomes() {
        let temp = temp_dir("swap");
        let target = temp.path().join("target");
        std::fs::create_dir(&target).unwrap();
        let state = temp.path().join("state");
        let run = RunId::new("4242-1").unwrap();
        let (_, dir) = open_run_dirs(&state, DirRule::Private, run.as_str()).unwrap();
        let checked = dir.path.clone();
        let moved = temp.path().join("moved");
        std::fs::rename(&checked, &moved).unwrap();
        std::os::unix::fs::symlink(&target, &checked).unwrap();
        *LIVE_RUN_DIR.lock().unwrap() = Some(LiveRunDir {
            run: run.as_str().to_owned(),
            dir,
        });
        let mut log = open_process_log(&run, "avoid").expect("the log of a live run opens");
        log.write_all(b"pfnav: error: boom\n").unwrap();
        assert!(entries(&target).is_empty(), "nothing is made at the target");
        assert_eq!(entries(&moved), ["avoid.log"]);
        assert_eq!(mode(&moved.join("avoid.log")), 0o600);
        assert_eq!(last_error(&run, "avoid").as_deref(), Some("boom"));
        assert!(open_process_log(&RunId::new("4242-2").unwrap(), "avoid").is_none());
        std::os::unix::fs::symlink(target.join("x"), moved.join("compass.log")).unwrap();
        assert!(open_process_log(&run, "compass").is_none());
        assert!(!target.join("x").exists(), "a link is not written through");
        *LIVE_RUN_DIR.lock().unwrap() = None;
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
