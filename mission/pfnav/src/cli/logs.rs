//! `pfnav logs [RUN] [PROCESS] [--follow]`: the logs of a process run, one file per process in
//! the run's directory (`launch::logs`): the supervisor's and each child's, every generation
//! appended.
//!
//! Without RUN, the only live run, else the newest. With PROCESS, that process's log as it is;
//! without, every process's log merged in time order, each line after its process's name.
//! `--list` lists the files instead. `--follow` prints what comes next, as `tail -f` does, until
//! the run ends (its supervisor is gone) or Ctrl-C.

use anyhow::{Context, bail};
use launch::logs::{self, RunDir};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

/// Arguments of `pfnav logs`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
Examples:
  pfnav logs                       every log of the newest run (the live one if one runs), merged
  pfnav logs avoid --follow        the newest run's avoid.log, then what it writes next
  pfnav logs 1234-18f2f9 composer  one process of one run
  pfnav logs --list                the runs kept and the files of the newest

Where: $PFNAV_STATE_DIR, else $XDG_STATE_HOME/pfnav, else ~/.local/state/pfnav (else
/tmp/pfnav-UID), under runs/RUN-ID/; each run start keeps the newest 20 runs. What is logged:
-q errors, default info, -v debug, -vv trace, and RUST_LOG's directives (e.g.
RUST_LOG=ipc=debug,iceoryx2=warn), given to `pfnav run`.")]
pub struct LogsArgs {
    /// The run id (as `pfnav run` prints it), or a process name of the default run.
    pub run: Option<String>,
    /// The process: supervisor, or a launch name (driver, avoid, compass, mapnavi, composer,
    /// recorder, bridge, ...).
    pub process: Option<String>,
    /// Keep printing what the logs get, until the run ends or Ctrl-C.
    #[arg(short, long)]
    pub follow: bool,
    /// List the runs kept and the run's log files instead of printing them.
    #[arg(long, conflicts_with = "follow")]
    pub list: bool,
}

/// How often `--follow` looks for more.
const FOLLOW_POLL: Duration = Duration::from_millis(200);

/// Runs `pfnav logs`. A reader that stops reading (`| head`) ends it without an error.
pub fn run(args: LogsArgs) -> anyhow::Result<ExitCode> {
    match show(args) {
        Err(error)
            if error
                .downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            Ok(ExitCode::SUCCESS)
        }
        result => result,
    }
}

fn show(args: LogsArgs) -> anyhow::Result<ExitCode> {
    let runs_dir = logs::runs_dir();
    let runs = logs::run_dirs_in(&runs_dir);
    let live: Vec<String> = launch::runs::live_runs()
        .iter()
        .map(|r| r.as_str().to_owned())
        .collect();
    let run_named = args
        .run
        .as_ref()
        .is_some_and(|r| runs.iter().any(|d| &d.id == r));
    let (run, process) = choose(&runs_dir, &runs, &live, args.run, args.process)?;
    let files = log_files(&run.dir)?;
    if args.list {
        list(&runs, &live, run, &files);
        return Ok(ExitCode::SUCCESS);
    }
    let chosen: Vec<(String, PathBuf)> = match &process {
        Some(name) => match files.iter().find(|(n, _)| n == name) {
            Some(file) => vec![file.clone()],
            None => bail!(
                "run {} has no log of process {name:?}; it has: {}{}",
                run.id,
                names(&files),
                if run_named {
                    String::new()
                } else {
                    format!(" (and {name:?} is no run id: {})", known_runs(&runs, &live))
                }
            ),
        },
        None => files.clone(),
    };
    let out = std::io::stdout();
    let mut out = out.lock();
    let mut tails: Vec<Tail> = Vec::new();
    let mut texts = Vec::new();
    for (name, path) in &chosen {
        let mut tail = Tail::new(name, path);
        texts.push((name.clone(), tail.read_new()?));
        tails.push(tail);
    }
    if process.is_some() {
        for (_, text) in &texts {
            out.write_all(text.as_bytes())?;
        }
    } else {
        for line in merge(&texts) {
            writeln!(out, "{line}")?;
        }
    }
    out.flush()?;
    if args.follow {
        follow(run, process.as_deref(), &mut tails, &mut out)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The run and the process asked for. One positional argument is the run when a run has that
/// id, else a process of the default run.
fn choose<'a>(
    runs_dir: &Path,
    runs: &'a [RunDir],
    live: &[String],
    first: Option<String>,
    second: Option<String>,
) -> anyhow::Result<(&'a RunDir, Option<String>)> {
    let by_id = |id: &str| runs.iter().find(|r| r.id == id);
    let (run, process) = match (first, second) {
        (Some(run), process) if by_id(&run).is_some() || process.is_some() => match by_id(&run) {
            Some(found) => (found, process),
            None => bail!(
                "no run {run:?} in {}: {}",
                runs_dir.display(),
                known_runs(runs, live)
            ),
        },
        (process, _) => (default_run(runs_dir, runs, live)?, process),
    };
    Ok((run, process))
}

/// The only live run, else the newest.
fn default_run<'a>(
    runs_dir: &Path,
    runs: &'a [RunDir],
    live: &[String],
) -> anyhow::Result<&'a RunDir> {
    let live_here: Vec<&RunDir> = runs.iter().filter(|r| live.contains(&r.id)).collect();
    if let [only] = live_here[..] {
        return Ok(only);
    }
    runs.last().with_context(|| {
        format!(
            "no run has logged in {} yet (`pfnav run --lockstep` or `--realtime` makes one)",
            runs_dir.display()
        )
    })
}

/// "the runs kept are A (live), B, C", newest first.
fn known_runs(runs: &[RunDir], live: &[String]) -> String {
    if runs.is_empty() {
        return "no run has logged there yet".to_owned();
    }
    let list: Vec<String> = runs
        .iter()
        .rev()
        .map(|r| {
            if live.contains(&r.id) {
                format!("{} (live)", r.id)
            } else {
                r.id.clone()
            }
        })
        .collect();
    format!("the runs kept are, newest first: {}", list.join(", "))
}

/// The log files of a run directory, by process name, the supervisor first, then by name.
fn log_files(dir: &Path) -> anyhow::Result<Vec<(String, PathBuf)>> {
    let mut files: Vec<(String, PathBuf)> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(Result::ok)
        .filter_map(|entry| {
            let name = entry.file_name().into_string().ok()?;
            let process = name.strip_suffix(".log")?.to_owned();
            Some((process, entry.path()))
        })
        .collect();
    files.sort_by_key(|(name, _)| (name != "supervisor", name.clone()));
    Ok(files)
}

fn names(files: &[(String, PathBuf)]) -> String {
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    if names.is_empty() {
        "no log at all".to_owned()
    } else {
        names.join(", ")
    }
}

fn list(runs: &[RunDir], live: &[String], run: &RunDir, files: &[(String, PathBuf)]) {
    println!(
        "run {}{}",
        run.id,
        if live.contains(&run.id) {
            " (live)"
        } else {
            ""
        }
    );
    println!("dir {}", run.dir.display());
    for (name, path) in files {
        let (lines, bytes) = std::fs::read(path)
            .map(|text| (text.iter().filter(|&&b| b == b'\n').count(), text.len()))
            .unwrap_or((0, 0));
        println!("  {name:<12} {lines:>7} lines {bytes:>10} bytes");
    }
    println!("{}", known_runs(runs, live));
}

/// The time stamp a log line starts with (`2026-12-20T13:25:50.123456Z`), when it has one.
fn stamp(line: &str) -> Option<&str> {
    let stamp = line.split(' ').next()?;
    let b = stamp.as_bytes();
    (b.len() >= 20 && b[4] == b'-' && b[10] == b'T' && stamp.ends_with('Z')).then_some(stamp)
}

/// Every line of `texts` (process name, log text), each after its process's name, in time
/// order. A line without a time stamp (a panic, the last error) stays after the line before it
/// in its file; the stamps are UTC and of one width, so they sort as text.
fn merge(texts: &[(String, String)]) -> Vec<String> {
    let width = texts.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
    // (stamp of the entry, process index, order in the file, line)
    let mut lines: Vec<(&str, usize, usize, String)> = Vec::new();
    for (index, (name, text)) in texts.iter().enumerate() {
        let mut current = "";
        for (order, line) in text.lines().enumerate() {
            if let Some(s) = stamp(line) {
                current = s;
            }
            lines.push((current, index, order, format!("{name:<width$} | {line}")));
        }
    }
    lines.sort_by(|a, b| (a.0, a.1, a.2).cmp(&(b.0, b.1, b.2)));
    lines.into_iter().map(|(_, _, _, line)| line).collect()
}

/// A log file read as it grows.
struct Tail {
    name: String,
    path: PathBuf,
    offset: u64,
    /// A last line not ended yet.
    partial: String,
}

impl Tail {
    fn new(name: &str, path: &Path) -> Self {
        Self {
            name: name.to_owned(),
            path: path.to_path_buf(),
            offset: 0,
            partial: String::new(),
        }
    }

    /// What the file got since the last call, in whole lines.
    fn read_new(&mut self) -> anyhow::Result<String> {
        let mut file = match std::fs::File::open(&self.path) {
            Ok(file) => file,
            // Pruned or not there yet: nothing new.
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => return Ok(String::new()),
            Err(error) => {
                return Err(error).with_context(|| format!("reading {}", self.path.display()));
            }
        };
        let len = file.metadata()?.len();
        if len < self.offset {
            self.offset = 0;
        }
        file.seek(SeekFrom::Start(self.offset))?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes)?;
        self.offset += bytes.len() as u64;
        self.partial.push_str(&String::from_utf8_lossy(&bytes));
        let Some(end) = self.partial.rfind('\n') else {
            return Ok(String::new());
        };
        let rest = self.partial.split_off(end + 1);
        Ok(std::mem::replace(&mut self.partial, rest))
    }
}

/// Prints what the logs get until the run ends: its supervisor says so in its log, or is gone
/// (it crashed, or logged nothing at info). A process log that appears meanwhile (a
/// recorder started later) is followed too when every process's log is.
fn follow(
    run: &RunDir,
    process: Option<&str>,
    tails: &mut Vec<Tail>,
    out: &mut impl Write,
) -> anyhow::Result<()> {
    let width = |tails: &[Tail]| tails.iter().map(|t| t.name.len()).max().unwrap_or(0);
    let mut ended = false;
    loop {
        let running = !ended && supervisor_runs(&run.id);
        if process.is_none() {
            for (name, path) in log_files(&run.dir).unwrap_or_default() {
                if !tails.iter().any(|t| t.name == name) {
                    tails.push(Tail::new(&name, &path));
                }
            }
        }
        let w = width(tails);
        for tail in tails.iter_mut() {
            let text = tail.read_new()?;
            ended |= tail.name == "supervisor" && text.lines().any(is_end_of_run);
            for line in text.lines() {
                match process {
                    Some(_) => writeln!(out, "{line}")?,
                    None => writeln!(out, "{:<w$} | {line}", tail.name)?,
                }
            }
        }
        out.flush()?;
        // Read once more after the run ended, then stop.
        if !running {
            return Ok(());
        }
        std::thread::sleep(FOLLOW_POLL);
    }
}

/// Whether the supervisor of run `id` (the pid its id begins with) is still there.
fn supervisor_runs(id: &str) -> bool {
    id.split('-')
        .next()
        .and_then(|pid| pid.parse::<u32>().ok())
        .is_some_and(|pid| Path::new(&format!("/proc/{pid}")).exists())
}

/// Whether a supervisor's log line says that the run is over (see `launch::supervisor`).
fn is_end_of_run(line: &str) -> bool {
    line.contains("launch::supervisor: run ended")
        || line.contains(&format!("{}: run failed", logs::FILE_ONLY_TARGET))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_logs_of_a_run_merge_in_time_order_with_unstamped_lines_kept_in_place() {
        let texts = [
            (
                "supervisor".to_owned(),
                "2026-12-20T13:00:00.000001Z  INFO run started\n\
                 2026-12-20T13:00:00.000300Z  INFO ended\n"
                    .to_owned(),
            ),
            (
                "avoid".to_owned(),
                "2026-12-20T13:00:00.000200Z  INFO started\n\
                 thread 'main' panicked at x.rs:1:1:\n\
                 boom\n"
                    .to_owned(),
            ),
        ];
        assert_eq!(
            merge(&texts),
            [
                "supervisor | 2026-12-20T13:00:00.000001Z  INFO run started",
                "avoid      | 2026-12-20T13:00:00.000200Z  INFO started",
                "avoid      | thread 'main' panicked at x.rs:1:1:",
                "avoid      | boom",
                "supervisor | 2026-12-20T13:00:00.000300Z  INFO ended",
            ]
        );
    }

    fn run_dir(id: &str, started_ns: u64) -> RunDir {
        RunDir {
            id: id.to_owned(),
            dir: PathBuf::from(format!("/state/runs/{id}")),
            started_ns,
        }
    }

    #[test]
    fn the_run_is_the_one_named_the_only_live_one_or_the_newest() {
        let runs = [run_dir("1-a", 10), run_dir("2-b", 20), run_dir("3-c", 30)];
        let dir = Path::new("/state/runs");
        let pick = |live: &[&str], first: Option<&str>, second: Option<&str>| {
            let live: Vec<String> = live.iter().map(|s| (*s).to_owned()).collect();
            choose(
                dir,
                &runs,
                &live,
                first.map(str::to_owned),
                second.map(str::to_owned),
            )
            .map(|(run, process)| (run.id.clone(), process))
            .map_err(|e| e.to_string())
        };
        let s = |s: &str| s.to_owned();
        assert_eq!(pick(&[], None, None), Ok((s("3-c"), None)));
        assert_eq!(pick(&["1-a"], None, None), Ok((s("1-a"), None)));
        assert_eq!(pick(&["1-a", "2-b"], None, None), Ok((s("3-c"), None)));
        assert_eq!(
            pick(&[], Some("avoid"), None),
            Ok((s("3-c"), Some(s("avoid"))))
        );
        assert_eq!(pick(&[], Some("2-b"), None), Ok((s("2-b"), None)));
        assert_eq!(
            pick(&[], Some("2-b"), Some("avoid")),
            Ok((s("2-b"), Some(s("avoid"))))
        );
        assert_eq!(
            pick(&["2-b"], Some("9-z"), Some("avoid")),
            Err(s(
                "no run \"9-z\" in /state/runs: the runs kept are, newest first: 3-c, 2-b (live), 1-a"
            ))
        );
        let none = choose(dir, &[], &[], None, None).unwrap_err().to_string();
        assert!(
            none.starts_with("no run has logged in /state/runs yet"),
            "{none}"
        );
    }

    #[test]
    fn only_time_stamped_lines_start_an_entry() {
        assert_eq!(
            stamp("2026-12-20T13:25:50.123456Z  INFO x"),
            Some("2026-12-20T13:25:50.123456Z")
        );
        assert_eq!(stamp("pfnav: error: x"), None);
        assert_eq!(stamp(""), None);
    }
}
