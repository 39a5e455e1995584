//! System tests of the commands that watch and control a running system from outside:
//! `pfnav ps`, `pfnav topic list|echo|hz`, `pfnav top` (on a pseudo-terminal),
//! `pfnav restart --run` and `pfnav stop`. Each test starts its own real-time runs (their own
//! run ids, hence their own shared memory) and names them: other runs of this user may be going
//! on the machine at the same time (other tests, other builds), so no test relies on being the
//! only run. A guard stops every run a test started, whatever happens.

use serde_json::Value;
use std::fs::File;
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::os::unix::process::CommandExt;
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[path = "state.rs"]
mod state;
use state::test_env;

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav-system");

/// How long a run may take to show all its processes running: starting six processes on a
/// loaded 2-vCPU machine that is building other crates can take seconds.
const START_TIMEOUT: Duration = Duration::from_secs(60);

/// A run started by a test: stopped with SIGTERM on drop (the supervisor then removes its
/// files), SIGKILL after 5 s.
struct Run(Option<Child>);

impl Run {
    /// Starts `pfnav run SCENARIO --realtime --json`.
    fn start(scenario: &str, seed: &str) -> Self {
        let child = Command::new(PFNAV)
            .envs(test_env())
            .args(["run", scenario, "--realtime", "--seed", seed, "--json"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starting pfnav run");
        Self(Some(child))
    }

    fn supervisor_pid(&self) -> u32 {
        self.0.as_ref().unwrap().id()
    }

    /// The run's id once its files exist: run ids begin with the supervisor's pid. (Found
    /// without `pfnav ps`, which would join every run of the user, other tests' included.)
    fn run_id(&self) -> Option<String> {
        let prefix = format!("{}-", self.supervisor_pid());
        ipc::runs_with_files()
            .into_iter()
            .map(|run| run.as_str().to_owned())
            .find(|run| run.starts_with(&prefix))
    }

    /// Waits until `pfnav ps --run` shows this run with every process of the default launch
    /// running; returns its id and its `ps` object.
    fn wait_running(&self) -> (String, Value) {
        let deadline = Instant::now() + START_TIMEOUT;
        loop {
            let mut shown = String::new();
            if let Some(id) = self.run_id() {
                let (code, stdout, stderr) = pfnav(&["ps", "--run", &id, "--json"]);
                shown = format!("{stdout}{stderr}");
                if code == Some(0) {
                    let runs: Value = serde_json::from_str(&stdout).expect("ps --json prints JSON");
                    let run = &runs[0];
                    assert_eq!(run["run"], id.as_str(), "{stdout}");
                    assert_eq!(run["supervisor_pid"], self.supervisor_pid(), "{stdout}");
                    let running = run["processes"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .filter(|p| p["state"] == "running")
                        .count();
                    if running == 5 && run["mission"]["tick"].as_u64().is_some_and(|t| t > 0) {
                        return (id, run.clone());
                    }
                }
            }
            assert!(
                Instant::now() < deadline,
                "run of supervisor {} not running within {START_TIMEOUT:?}: {shown}",
                self.supervisor_pid()
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// Waits for the run to end by itself (after `pfnav stop`) and returns its exit status and
    /// summary.
    fn finish(mut self, timeout: Duration) -> (Option<i32>, Value) {
        let mut child = self.0.take().unwrap();
        let deadline = Instant::now() + timeout;
        while child.try_wait().unwrap().is_none() {
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                panic!("the run did not end within {timeout:?}");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let output: Output = child.wait_with_output().unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout);
        let summary = serde_json::from_str(&stdout).unwrap_or_else(|e| {
            panic!(
                "the run printed no JSON ({e}): {stdout}\n{}",
                String::from_utf8_lossy(&output.stderr)
            )
        });
        (output.status.code(), summary)
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        if let Some(child) = &mut self.0 {
            // SAFETY: kill(2) on our own child, not reaped yet.
            unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
            let deadline = Instant::now() + Duration::from_secs(5);
            while matches!(child.try_wait(), Ok(None)) && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Runs `pfnav ARGS` to its end (at most 60 s): exit code, stdout, stderr.
fn pfnav(args: &[&str]) -> (Option<i32>, String, String) {
    let mut child = Command::new(PFNAV)
        .envs(test_env())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    let deadline = Instant::now() + Duration::from_secs(60);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("pfnav {args:?} did not end within 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = child.wait_with_output().unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// The parent of process `pid`, from `/proc/<pid>/stat` (fields after the last `)`).
fn parent_of(pid: u64) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    text[text.rfind(')')? + 1..]
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

fn process<'a>(run: &'a Value, name: &str) -> &'a Value {
    run["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no process {name} in {run}"))
}

#[test]
fn ps_topic_top_restart_and_stop_watch_and_end_a_real_time_run() {
    let guard = Run::start("corridor", "5");
    let (run_id, run) = guard.wait_running();
    let supervisor = u64::from(guard.supervisor_pid());

    // ps: every process with its own pid (a child of the run's supervisor), generation 0.
    assert_eq!(process(&run, "supervisor")["pid"], supervisor, "{run}");
    let mut pids = Vec::new();
    for name in ["driver", "avoid", "compass", "mapnavi", "composer"] {
        let p = process(&run, name);
        let pid = p["pid"].as_u64().unwrap();
        assert_eq!(parent_of(pid), Some(supervisor), "{name}: {p}");
        assert_eq!(p["generation"], 0, "{p}");
        assert!(p["ticks"].as_u64().unwrap() > 0, "{p}");
        pids.push(pid);
    }
    pids.sort_unstable();
    pids.dedup();
    assert_eq!(pids.len(), 5, "{run}");
    assert!(run["mission"]["state"].is_string(), "{run}");
    let (code, table, stderr) = pfnav(&["ps", "--run", &run_id]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(table.starts_with(&format!("run {run_id}  ")), "{table}");
    assert!(table.contains("composer"), "{table}");

    // topic list: the run's topics with their frame types, from iceoryx2's service list.
    let (code, stdout, stderr) = pfnav(&["topic", "list", "--run", &run_id, "--json"]);
    assert_eq!(code, Some(0), "{stderr}");
    let topics: Value = serde_json::from_str(&stdout).unwrap();
    let type_of = |topic: &str| {
        topics
            .as_array()
            .unwrap()
            .iter()
            .find(|t| t["topic"] == topic)
            .map(|t| t["frame_type"].as_str().unwrap().to_owned())
    };
    assert_eq!(type_of("sensors").as_deref(), Some("pfnav.SensorFrame.v2"));
    assert_eq!(
        type_of("module/avoid/potential").as_deref(),
        Some("pfnav.PotentialFrame.v1")
    );
    assert_eq!(
        type_of("composed").as_deref(),
        Some("pfnav.ComposedFrame.v2")
    );

    // topic echo: decoded frames, one per line, consecutive ticks of a 20 Hz topic.
    let (code, stdout, stderr) =
        pfnav(&["topic", "echo", "command", "--run", &run_id, "--count", "5"]);
    assert_eq!(code, Some(0), "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 5, "{stdout}");
    let ticks: Vec<u64> = lines
        .iter()
        .map(|l| {
            assert!(l.contains(" v ") && l.contains("cm/s"), "{l}");
            l.split_whitespace().nth(1).unwrap().parse().unwrap()
        })
        .collect();
    assert!(ticks.windows(2).all(|w| w[1] > w[0]), "{ticks:?}");
    let (code, stdout, stderr) = pfnav(&[
        "topic", "echo", "avoid", "--run", &run_id, "--count", "3", "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    for line in stdout.lines() {
        let frame: Value = serde_json::from_str(line).unwrap();
        assert_eq!(frame["module"], "avoid", "{frame}");
        assert_eq!(frame["pf"].as_array().unwrap().len(), 8, "{frame}");
    }
    assert_eq!(stdout.lines().count(), 3);

    // topic hz: the composer ticks every 50 ms on an absolute grid, so near 20 Hz. The bound is
    // wide because this VM loses the CPU for up to 170 ms at a time (IPC_NOTES.md) and the
    // composer then skips periods, and the machine may be building meanwhile.
    let (code, stdout, stderr) = pfnav(&[
        "topic", "hz", "composed", "--run", &run_id, "--count", "3", "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let last: Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    let rate = last["rate_hz"].as_f64().unwrap();
    assert!((10.0..30.0).contains(&rate), "{stdout}");
    assert!(last["min_s"].as_f64().unwrap() <= last["max_s"].as_f64().unwrap());
    assert!(last["std_dev_s"].as_f64().unwrap() >= 0.0);

    // top, under a real terminal.
    top_under_a_terminal(&run_id);

    // restart through the supervisor, named with --run; ps then shows generation 1.
    let avoid = process(&run, "avoid")["pid"].as_u64().unwrap();
    let (code, stdout, stderr) = pfnav(&["restart", "avoid", "--run", &run_id]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains(&format!(
            "restarted avoid of run {run_id}: pid {avoid} ended"
        )),
        "{stdout}"
    );
    let deadline = Instant::now() + START_TIMEOUT;
    loop {
        let (_, stdout, _) = pfnav(&["ps", "--run", &run_id, "--json"]);
        let runs: Value = serde_json::from_str(&stdout).unwrap();
        let row = process(&runs[0], "avoid");
        if row["generation"] == 1 && row["state"] == "running" {
            assert_ne!(row["pid"].as_u64(), Some(avoid), "{row}");
            assert_eq!(row["restarts"], 1, "{row}");
            break;
        }
        assert!(
            Instant::now() < deadline,
            "avoid never showed generation 1: {stdout}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }

    // stop: the supervisor ends the run as on Ctrl-C and its summary says so.
    let (code, stdout, stderr) = pfnav(&["stop", &run_id]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(
        stdout.trim(),
        format!("stopped run {run_id}: its supervisor stopped every process and left the run")
    );
    let (code, summary) = guard.finish(Duration::from_secs(30));
    assert_eq!(summary["ended_by"], "stopped", "{summary}");
    assert_eq!(summary["reached_goal"], false, "{summary}");
    let unsafe_run =
        summary["collisions"].as_u64() != Some(0) || summary["unsafe_commands"].as_u64() != Some(0);
    assert_eq!(code, Some(if unsafe_run { 3 } else { 1 }), "{summary}");
    let (code, _, stderr) = pfnav(&["ps", "--run", &run_id]);
    assert_eq!(code, Some(2), "the stopped run is still going: {stderr}");
    assert!(
        stderr.contains(&format!("run {run_id} is not going")),
        "{stderr}"
    );
    // It left nothing behind: no watching tool kept its files alive.
    assert!(
        state::run_files(&run_id).is_empty(),
        "files of the stopped run are left"
    );
}

/// Runs `pfnav top RUN` on a pseudo-terminal of the test's own, 120 × 40, its controlling
/// terminal as a shell would give it; checks what it drew, as a terminal would show it
/// ([`Screen`]), and quits it with q, after which it must end at once, leave the alternate
/// screen and give the terminal back in the mode it found it. (The drawing itself is tested
/// on ratatui's TestBackend in the pfnav crate.)
fn top_under_a_terminal(run_id: &str) {
    let (mut master, mut slave) = (-1, -1);
    let size = libc::winsize {
        ws_row: 40,
        ws_col: 120,
        ws_xpixel: 0,
        ws_ypixel: 0,
    };
    // SAFETY: openpty writes the two descriptors it opens; no name buffer, the default terminal
    // settings, and our window size, read only.
    let made = unsafe {
        libc::openpty(
            &mut master,
            &mut slave,
            std::ptr::null_mut(),
            std::ptr::null(),
            &size,
        )
    };
    assert_eq!(made, 0, "openpty: {}", std::io::Error::last_os_error());
    // SAFETY: both descriptors were just opened by openpty and belong to nothing else.
    let (master, slave) = unsafe { (OwnedFd::from_raw_fd(master), OwnedFd::from_raw_fd(slave)) };
    for fd in [&master, &slave] {
        // SAFETY: fcntl on a descriptor we own: no child but the one below gets it, and that
        // one only as its standard streams.
        assert_eq!(
            unsafe { libc::fcntl(fd.as_raw_fd(), libc::F_SETFD, libc::FD_CLOEXEC) },
            0
        );
    }
    let stream = || Stdio::from(slave.try_clone().expect("duplicating the terminal"));
    let mut command = Command::new(PFNAV);
    command
        .envs(test_env())
        .args(["top", run_id])
        .stdin(stream())
        .stdout(stream())
        .stderr(stream());
    // SAFETY: between fork and exec the closure calls only setsid(2) and ioctl(2), which are
    // async-signal-safe, and allocates nothing.
    unsafe {
        command.pre_exec(|| {
            // A session of its own, whose controlling terminal is the one on its stdin.
            if libc::setsid() < 0 || libc::ioctl(0, libc::TIOCSCTTY, 0) < 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let child = command.spawn().expect("starting pfnav top");
    // Only the child holds the terminal now: when it ends, reading the master ends.
    drop(command);
    drop(slave);
    let mut top = Run(Some(child));

    let drawn = Arc::new(Mutex::new(Vec::new()));
    let reader = {
        let drawn = Arc::clone(&drawn);
        let mut master = File::from(master.try_clone().unwrap());
        std::thread::spawn(move || {
            let mut buffer = [0u8; 4096];
            // EIO once the child has closed the terminal.
            while let Ok(read @ 1..) = master.read(&mut buffer) {
                drawn.lock().unwrap().extend_from_slice(&buffer[..read]);
            }
        })
    };
    let screen = || Screen::of(&drawn.lock().unwrap(), 40, 120).text();
    let deadline = Instant::now() + Duration::from_secs(30);
    let shown = loop {
        let shown = screen();
        if shown.contains("composer") && shown.contains("avoid PF") && shown.contains("█") {
            break shown;
        }
        assert!(
            Instant::now() < deadline,
            "pfnav top drew no view:\n{shown}"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(
        shown.contains(&format!("pfnav top: run {run_id}")),
        "{shown}"
    );
    assert!(shown.contains("state "), "{shown}");
    assert!(shown.contains("ticks/s"), "{shown}");

    // q quits and gives the terminal back.
    File::from(master.try_clone().unwrap())
        .write_all(b"q")
        .expect("typing q");
    let child = top.0.as_mut().unwrap();
    let deadline = Instant::now() + Duration::from_secs(10);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(
            Instant::now() < deadline,
            "q did not end pfnav top:\n{}",
            screen()
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    top.0 = None;
    assert!(status.success(), "pfnav top after q: {status}");
    reader.join().unwrap();
    let written = drawn.lock().unwrap().clone();
    let after = |sequence: &[u8]| written.windows(sequence.len()).rposition(|w| w == sequence);
    // It left the alternate screen it had entered.
    let (entered, left) = (after(b"\x1b[?1049h"), after(b"\x1b[?1049l"));
    assert!(
        entered.is_some() && left > entered,
        "the alternate screen was not entered and left: {entered:?} {left:?}"
    );
    // And it left raw mode: the terminal reads lines and echoes again, as it did before.
    // SAFETY: tcgetattr fills the termios we give it, of the terminal of our own descriptor.
    let mut mode: libc::termios = unsafe { std::mem::zeroed() };
    assert_eq!(unsafe { libc::tcgetattr(master.as_raw_fd(), &mut mode) }, 0);
    assert!(
        mode.c_lflag & libc::ICANON != 0 && mode.c_lflag & libc::ECHO != 0,
        "pfnav top left the terminal in raw mode: c_lflag {:#o}",
        mode.c_lflag
    );
}

/// What a terminal shows after a program wrote `bytes`, as far as `pfnav top` needs: printed
/// characters at the cursor, which `ESC [ row ; col H`, `\r` and `\n` move; `ESC [ 2 J` and
/// `ESC [ K` clear. Every other escape sequence (colours, modes, the cursor's visibility) changes
/// nothing shown. Enough for what ratatui's crossterm backend writes: a cell's text and the
/// moves between the cells it changes.
struct Screen(Vec<Vec<char>>);

impl Screen {
    fn of(bytes: &[u8], rows: usize, columns: usize) -> Self {
        let mut cells = vec![vec![' '; columns]; rows];
        let (mut row, mut column) = (0usize, 0usize);
        let text = String::from_utf8_lossy(bytes);
        let mut chars = text.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '\x1b' => match chars.next() {
                    Some('[') => {
                        let mut parameters = String::new();
                        let mut last = None;
                        for c in chars.by_ref() {
                            if ('\x40'..='\x7e').contains(&c) {
                                last = Some(c);
                                break;
                            }
                            parameters.push(c);
                        }
                        let number = |at: usize, default: usize| {
                            parameters
                                .split(';')
                                .nth(at)
                                .and_then(|n| n.parse().ok())
                                .unwrap_or(default)
                        };
                        match last {
                            Some('H' | 'f') => {
                                row = number(0, 1).saturating_sub(1);
                                column = number(1, 1).saturating_sub(1);
                            }
                            Some('J') if number(0, 0) >= 2 => {
                                cells.iter_mut().for_each(|line| line.fill(' '));
                            }
                            Some('K') if number(0, 0) == 0 => {
                                if let Some(line) = cells.get_mut(row) {
                                    line.iter_mut().skip(column).for_each(|cell| *cell = ' ');
                                }
                            }
                            _ => {}
                        }
                    }
                    // An operating system command, up to BEL or ESC \.
                    Some(']') => {
                        while let Some(c) = chars.next() {
                            if c == '\x07' || (c == '\x1b' && chars.next_if_eq(&'\\').is_some()) {
                                break;
                            }
                        }
                    }
                    // ESC, intermediates, final (a character set, a keypad mode).
                    Some(' '..='/') => {
                        chars.next();
                    }
                    _ => {}
                },
                '\r' => column = 0,
                '\n' => row += 1,
                c if c.is_control() => {}
                c => {
                    if let Some(cell) = cells.get_mut(row).and_then(|line| line.get_mut(column)) {
                        *cell = c;
                    }
                    column += 1;
                }
            }
        }
        Self(cells)
    }

    fn text(&self) -> String {
        self.0
            .iter()
            .map(|line| line.iter().collect::<String>().trim_end().to_owned())
            .collect::<Vec<_>>()
            .join("\n")
    }
}

#[test]
fn commands_refuse_several_runs_unnamed_and_name_unknown_runs_topics_and_processes() {
    let first = Run::start("corridor", "6");
    let second = Run::start("corridor", "7");
    let (one, _) = first.wait_running();
    let (two, _) = second.wait_running();

    // Several runs going, none named: refused, naming both (other runs may be going too).
    for args in [
        vec!["stop"],
        vec!["topic", "list"],
        vec!["topic", "hz", "composed"],
        vec!["top"],
        vec!["restart", "avoid"],
    ] {
        let (code, _, stderr) = pfnav(&args);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("runs are going: name one (")
                && stderr.contains(&one)
                && stderr.contains(&two),
            "{args:?}: {stderr}"
        );
    }
    // A run that is not going, a topic and a process the run does not have.
    let (code, _, stderr) = pfnav(&["stop", "1-gone"]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("run 1-gone is not going; live runs: "),
        "{stderr}"
    );
    assert!(stderr.contains(&one), "{stderr}");
    let (code, _, stderr) = pfnav(&["topic", "echo", "nonsense", "--run", &one]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains(&format!(
            "run {one} has no topic \"nonsense\"; its topics are "
        )) && stderr.contains("composed"),
        "{stderr}"
    );
    let (code, _, stderr) = pfnav(&["restart", "bogus", "--run", &one]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains(
            "has no process \"bogus\"; its processes are driver, avoid, compass, mapnavi, composer"
        ),
        "{stderr}"
    );
    // The old spelling still works.
    let (code, _, stderr) = pfnav(&["restart", "bogus", "--run-id", &two]);
    assert_eq!(code, Some(2));
    assert!(stderr.contains("has no process \"bogus\""), "{stderr}");

    // Stopping one leaves the other going.
    let (code, _, stderr) = pfnav(&["stop", &one]);
    assert_eq!(code, Some(0), "{stderr}");
    let (_, summary) = first.finish(Duration::from_secs(30));
    assert_eq!(summary["ended_by"], "stopped", "{summary}");
    let (code, stdout, stderr) = pfnav(&["ps", "--run", &two, "--json"]);
    assert_eq!(code, Some(0), "{stderr}");
    let runs: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(
        process(&runs[0], "composer")["state"],
        "running",
        "{stdout}"
    );
    // A tool still watching when the run ends leaves on the end notice, and the supervisor
    // removes every file of the run (a node of the tool would have kept them).
    let mut watcher = Command::new(PFNAV)
        .envs(test_env())
        .args(["topic", "hz", "composed", "--run", &two])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Its lines as they come: the run is stopped once it has measured a rate (it reports every
    // second), so that it is watching, not still starting, when the run ends.
    let (lines, printed) = std::sync::mpsc::channel();
    let reader = {
        let stdout = std::io::BufReader::new(watcher.stdout.take().unwrap());
        std::thread::spawn(move || {
            use std::io::BufRead;
            for line in stdout.lines().map_while(Result::ok) {
                let _ = lines.send(line);
            }
        })
    };
    let mut stdout = String::new();
    let deadline = Instant::now() + START_TIMEOUT;
    while !stdout.contains("average rate: ") {
        let left = deadline.saturating_duration_since(Instant::now());
        match printed.recv_timeout(left) {
            Ok(line) => stdout.push_str(&format!("{line}\n")),
            Err(error) => panic!(
                "pfnav topic hz measured no rate within {START_TIMEOUT:?} ({error}): {stdout}"
            ),
        }
    }
    let (code, _, stderr) = pfnav(&["stop", &two]);
    assert_eq!(code, Some(0), "{stderr}");
    let (_, summary) = second.finish(Duration::from_secs(30));
    assert_eq!(summary["ended_by"], "stopped", "{summary}");
    let deadline = Instant::now() + Duration::from_secs(10);
    while watcher.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = watcher.kill();
            let _ = watcher.wait();
            panic!("pfnav topic hz did not end with the run");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = watcher.wait_with_output().unwrap();
    reader.join().unwrap();
    stdout.extend(printed.try_iter().map(|line| format!("{line}\n")));
    assert!(
        String::from_utf8_lossy(&output.stderr).contains(&format!("run {two} has ended")),
        "{output:?}\n{stdout}"
    );
    assert!(
        state::run_files(&two).is_empty(),
        "files of the stopped run are left"
    );
}
