//! The files the pfnav binary writes and reads, as a user trying to break it would give them:
//! no output option of `run`, `replay` or `export` ever writes one of the command's inputs, by
//! whatever name (the same path, `./x` for `x`, a hard link, a symbolic link), and the input is
//! left byte for byte; a normal output still works, and a failed one leaves the old file whole;
//! a record path that is a FIFO or `/dev/zero` is refused at once, and a frame claiming a huge
//! size is refused naming the file, the offset and the size.

use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav");

/// A fresh directory for `name`, in the temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfnav-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs pfnav with `args` in `dir` (its logs there too), killed if it takes over `limit`.
fn pfnav_within(dir: &Path, args: &[&str], limit: Duration) -> Output {
    let mut child = Command::new(PFNAV)
        .args(args)
        .current_dir(dir)
        .env("PFNAV_STATE_DIR", dir.join("state"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            child.kill().unwrap();
            let output = child.wait_with_output().unwrap();
            panic!(
                "pfnav {args:?} took over {limit:?}: {}",
                String::from_utf8_lossy(&output.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn pfnav(dir: &Path, args: &[&str]) -> Output {
    pfnav_within(dir, args, Duration::from_secs(120))
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// The files of `dir` (not `state`), sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name != "state")
        .collect();
    names.sort();
    names
}

/// Writes `small` as a scenario file `s.toml` with its drawing inline, and as `d.toml` with its
/// drawing in `d.map` (`drawing_file`).
fn write_scenarios(dir: &Path) {
    let source = map::scenario::find_builtin("small").unwrap().source;
    std::fs::write(dir.join("s.toml"), source).unwrap();
    let mut table: toml::Table = source.parse().unwrap();
    let Some(toml::Value::String(drawing)) = table.remove("drawing") else {
        panic!("small has an inline drawing");
    };
    std::fs::write(dir.join("d.map"), drawing).unwrap();
    table.insert("drawing_file".into(), toml::Value::String("d.map".into()));
    std::fs::write(dir.join("d.toml"), toml::to_string(&table).unwrap()).unwrap();
}

/// Makes a record `rec.pfrec` of an in-process run of `s.toml` (named by its absolute path).
fn write_record(dir: &Path) {
    let scenario = dir.join("s.toml");
    let output = pfnav(
        dir,
        &[
            "run",
            scenario.to_str().unwrap(),
            "--in-process",
            "--record",
            "rec.pfrec",
        ],
    );
    assert!(output.status.code().unwrap() < 2, "{}", stderr(&output));
}

/// Each name of `input` (in `dir`) a user might give for it as an output: the same path, with
/// `./` and through `sub/..`, a hard link and a symbolic link (made now).
fn aliases(dir: &Path, input: &str) -> Vec<String> {
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let hard = format!("hard-{input}");
    let soft = format!("soft-{input}");
    let _ = std::fs::remove_file(dir.join(&hard));
    let _ = std::fs::remove_file(dir.join(&soft));
    std::fs::hard_link(dir.join(input), dir.join(&hard)).unwrap();
    symlink(dir.join(input), dir.join(&soft)).unwrap();
    vec![
        input.to_owned(),
        format!("./{input}"),
        format!("sub/../{input}"),
        dir.join(input).display().to_string(),
        hard,
        soft,
    ]
}

#[test]
fn no_output_option_writes_an_input_by_any_name_and_the_input_is_unchanged() {
    let dir = scratch("refused");
    write_scenarios(&dir);
    write_record(&dir);
    std::fs::write(dir.join("l.toml"), "# a launch description\n").unwrap();
    let recorded_as = dir.join("s.toml").display().to_string();
    // (the input, the command with OUT for the output, the input as the message names it)
    let cases: Vec<(&str, Vec<&str>, String)> = vec![
        (
            "rec.pfrec",
            vec!["export", "rec.pfrec", "--mcap", "OUT"],
            "the record rec.pfrec".into(),
        ),
        (
            "rec.pfrec",
            vec!["replay", "rec.pfrec", "--svg", "OUT"],
            "the record rec.pfrec".into(),
        ),
        (
            "s.toml",
            vec!["replay", "rec.pfrec", "--svg", "OUT"],
            format!("the record's scenario file {recorded_as}"),
        ),
        (
            "s.toml",
            vec!["run", "s.toml", "--in-process", "--record", "OUT"],
            "the scenario s.toml".into(),
        ),
        (
            "s.toml",
            vec!["run", "s.toml", "--in-process", "--trace", "OUT"],
            "the scenario s.toml".into(),
        ),
        (
            "s.toml",
            vec!["run", "s.toml", "--in-process", "--svg", "OUT"],
            "the scenario s.toml".into(),
        ),
        (
            "d.map",
            vec!["run", "d.toml", "--in-process", "--svg", "OUT"],
            "the scenario's drawing file d.map".into(),
        ),
        (
            "s.toml",
            vec![
                "run",
                "s.toml",
                "--in-process",
                "--dry-run",
                "--record",
                "OUT",
            ],
            "the scenario s.toml".into(),
        ),
        (
            "s.toml",
            vec!["run", "s.toml", "--lockstep", "--record", "OUT"],
            "the scenario s.toml".into(),
        ),
        (
            "l.toml",
            vec![
                "run",
                "small",
                "--lockstep",
                "--launch",
                "l.toml",
                "--record",
                "OUT",
            ],
            "the launch description l.toml".into(),
        ),
    ];
    for (input, command, named) in cases {
        let before = std::fs::read(dir.join(input)).unwrap();
        for alias in aliases(&dir, input) {
            let args: Vec<&str> = command
                .iter()
                .map(|&a| if a == "OUT" { alias.as_str() } else { a })
                .collect();
            let output = pfnav(&dir, &args);
            let message = stderr(&output);
            assert_eq!(output.status.code(), Some(2), "{args:?}: {message}");
            let flag = command[command.iter().position(|&a| a == "OUT").unwrap() - 1];
            assert!(
                message.contains(&format!(
                    "refusing to {}: {flag} {alias} is the same file as {named}, which it reads",
                    command[0]
                )),
                "{args:?}: {message}"
            );
            assert_eq!(std::fs::read(dir.join(input)).unwrap(), before, "{args:?}");
        }
    }
    // Nothing was left beside them.
    assert!(
        files(&dir).iter().all(|f| !f.ends_with(".partial")),
        "{:?}",
        files(&dir)
    );
    assert!(!dir.join("s.csv").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn normal_outputs_are_written_and_replace_old_files_whole() {
    let dir = scratch("normal");
    write_scenarios(&dir);
    write_record(&dir);
    for name in ["out.mcap", "replay.svg", "run.svg", "run.csv", "run.pfrec"] {
        std::fs::write(dir.join(name), b"old").unwrap();
    }
    // A link to an old output: its target is replaced, the link stays.
    symlink(dir.join("run.svg"), dir.join("link.svg")).unwrap();
    let output = pfnav(&dir, &["export", "rec.pfrec", "--mcap", "out.mcap"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(
        std::fs::read(dir.join("out.mcap"))
            .unwrap()
            .starts_with(b"\x89MCAP0\r\n")
    );
    let output = pfnav(
        &dir,
        &["replay", "rec.pfrec", "--verify", "--svg", "replay.svg"],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(
        String::from_utf8(std::fs::read(dir.join("replay.svg")).unwrap())
            .unwrap()
            .contains("<svg")
    );
    let output = pfnav(
        &dir,
        &[
            "run",
            "s.toml",
            "--in-process",
            "--record",
            "run.pfrec",
            "--trace",
            "run.csv",
            "--svg",
            "link.svg",
        ],
    );
    assert!(output.status.code().unwrap() < 2, "{}", stderr(&output));
    assert!(
        std::fs::symlink_metadata(dir.join("link.svg"))
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        String::from_utf8(std::fs::read(dir.join("run.svg")).unwrap())
            .unwrap()
            .contains("<svg")
    );
    assert!(
        std::fs::read_to_string(dir.join("run.csv"))
            .unwrap()
            .starts_with("tick,")
    );
    let output = pfnav(&dir, &["inspect", "run.pfrec", "--json"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let inspection: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(inspection["complete"], true, "{inspection}");
    assert!(
        files(&dir).iter().all(|f| !f.ends_with(".partial")),
        "{:?}",
        files(&dir)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failed_export_leaves_the_old_output_whole() {
    let dir = scratch("failed");
    write_scenarios(&dir);
    write_record(&dir);
    // The record with a byte of its last entries changed: it is refused part way.
    let mut bytes = std::fs::read(dir.join("rec.pfrec")).unwrap();
    let at = bytes.len() - 200;
    bytes[at] = bytes[at].wrapping_add(1).max(1);
    std::fs::write(dir.join("bad.pfrec"), &bytes).unwrap();
    std::fs::write(dir.join("out.mcap"), b"the old export").unwrap();
    let output = pfnav(&dir, &["export", "bad.pfrec", "--mcap", "out.mcap"]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("corrupt record"),
        "{}",
        stderr(&output)
    );
    assert_eq!(
        std::fs::read(dir.join("out.mcap")).unwrap(),
        b"the old export"
    );
    assert!(
        files(&dir).iter().all(|f| !f.ends_with(".partial")),
        "{:?}",
        files(&dir)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_fifo_or_dev_zero_as_a_record_is_refused_at_once() {
    let dir = scratch("fifo");
    let fifo = dir.join("f.pfrec");
    let c_path = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path; mkfifo only makes the file.
    assert_eq!(unsafe { libc::mkfifo(c_path.as_ptr(), 0o600) }, 0);
    symlink("/dev/zero", dir.join("z.pfrec")).unwrap();
    for (file, kind) in [("f.pfrec", "FIFO"), ("z.pfrec", "character device")] {
        for command in [
            vec!["inspect", file],
            vec!["replay", file, "--verify"],
            vec!["export", file, "--mcap", "out.mcap"],
        ] {
            let started = Instant::now();
            let output = pfnav_within(&dir, &command, Duration::from_secs(20));
            assert_eq!(
                output.status.code(),
                Some(2),
                "{command:?}: {}",
                stderr(&output)
            );
            assert!(
                stderr(&output).contains(&format!("{file} is a {kind}, not a record file")),
                "{command:?}: {}",
                stderr(&output)
            );
            assert!(started.elapsed() < Duration::from_secs(10), "{command:?}");
        }
    }
    assert!(!dir.join("out.mcap").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_entry_claiming_a_huge_size_is_refused_naming_the_file_its_offset_and_the_size() {
    let dir = scratch("huge");
    write_scenarios(&dir);
    write_record(&dir);
    let bytes = std::fs::read(dir.join("rec.pfrec")).unwrap();
    // After the header and two entries: a frame whose seal claims 2^40 bytes of body.
    let ends: Vec<usize> = (10..bytes.len())
        .filter(|&i| bytes[i] == 0)
        .map(|i| i + 1)
        .collect();
    let at = ends[2];
    let mut file = bytes[..at].to_vec();
    file.extend_from_slice(&[10, 0x80, 0x80, 0x80, 0x80, 0x80, 0x20, 1, 2, 3, 0]);
    std::fs::write(dir.join("huge.pfrec"), &file).unwrap();
    for command in [
        vec!["inspect", "huge.pfrec"],
        vec!["replay", "huge.pfrec"],
        vec!["export", "huge.pfrec", "--mcap", "out.mcap"],
    ] {
        let output = pfnav(&dir, &command);
        assert_eq!(output.status.code(), Some(2));
        assert!(
            stderr(&output).contains(&format!(
                "reading record huge.pfrec: corrupt record: entry 2 at byte {at}: the frame \
                 claims a body of 1099511627776 bytes but is 11 bytes long"
            )),
            "{command:?}: {}",
            stderr(&output)
        );
    }
    assert!(!dir.join("out.mcap").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
