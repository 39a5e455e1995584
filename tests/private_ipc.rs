//! Private IPC across users: every file of a run is its user's alone, and two users run pfnav
//! side by side.
//!
//! Run as root (as here), the test starts a real-time run as root, then, as user `nobody`
//! (through `setpriv --reuid=nobody --regid=nogroup --clear-groups`: util-linux's `setpriv`
//! execs in place, so the pid it is given is the process itself and the guard kills it; Debian 12
//! also has `runuser`, which forks under a PAM session), tries to list root's iceoryx2 root
//! directory, to create a file in it and to read, write and delete every file of root's run in
//! `/dev/shm` and in that directory: all of it must be refused. Then it starts a second run as
//! `nobody` beside root's run, sees both run at once with their files in their own users' roots,
//! and sees both reach the goal and leave no file behind.
//!
//! Run as any other user, nothing can be tried as a second user: the test then checks what the
//! current user can, on one run of theirs: every file of the run belongs to them with no
//! permission for group or others (0600 or 0400), every directory is 0700, the root directory
//! is `/dev/shm/iceoryx2-<uid>` and 0700, and the run leaves no file behind.
//!
//! The binary `nobody` executes must be reachable by `nobody`: when some directory above the
//! build's binary is not searchable by others (a private home or work directory), it is copied
//! to a temporary 0755 directory first. Here `/work` and the target directory are 0755, so it
//! is used in place.
//!
//! Runs are started without `XDG_RUNTIME_DIR`, so each user's root is `/dev/shm/iceoryx2-<uid>`.

use super::{ChildGuard, PFNAV, wait_until};
use serde_json::Value;
use std::ffi::CString;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;

const SHM: &str = "/dev/shm";
const PATIENCE: Duration = Duration::from_secs(60);
const RUN_TIMEOUT: Duration = Duration::from_secs(240);

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// The uid of user `name`, from the user database.
fn uid_of(name: &str) -> u32 {
    let name = CString::new(name).unwrap();
    // SAFETY: getpwnam reads a NUL-terminated name; the returned entry is read at once, before
    // any other user-database call of this thread could overwrite it.
    let entry = unsafe { libc::getpwnam(name.as_ptr()) };
    assert!(!entry.is_null(), "no user {name:?}");
    // SAFETY: checked non-null above.
    unsafe { (*entry).pw_uid }
}

/// The gid of group `name`, from the group database.
fn gid_of(name: &str) -> u32 {
    let name = CString::new(name).unwrap();
    // SAFETY: as in `uid_of`, for the group database.
    let entry = unsafe { libc::getgrnam(name.as_ptr()) };
    assert!(!entry.is_null(), "no group {name:?}");
    // SAFETY: checked non-null above.
    unsafe { (*entry).gr_gid }
}

/// The iceoryx2 root of user `uid` when `XDG_RUNTIME_DIR` is not set.
fn root_of(uid: u32) -> PathBuf {
    PathBuf::from(format!("/dev/shm/iceoryx2-{uid}"))
}

/// Every file of run `run_id` in `/dev/shm` and under `root`, and the directories under `root`
/// that hold them.
fn run_files(run_id: &str, root: &Path) -> (Vec<PathBuf>, Vec<PathBuf>) {
    fn walk(dir: &Path, prefix: &str, files: &mut Vec<PathBuf>, dirs: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
            if entry.file_name().to_string_lossy().starts_with(prefix) {
                files.push(path);
                if !dirs.contains(&dir.to_path_buf()) {
                    dirs.push(dir.to_path_buf());
                }
            } else if is_dir {
                walk(&path, prefix, files, dirs);
            }
        }
    }
    let prefix = format!("pfnav.{run_id}.");
    let (mut files, mut dirs) = (Vec::new(), Vec::new());
    // The shared-memory objects lie directly in /dev/shm; the root (which may itself be in
    // /dev/shm: /dev/shm/iceoryx2-<uid>) is walked on its own, so no file is counted twice.
    if let Ok(entries) = std::fs::read_dir(SHM) {
        files.extend(
            entries
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
                .map(|e| e.path()),
        );
    }
    walk(root, &prefix, &mut files, &mut dirs);
    (files, dirs)
}

/// Asserts that `uid` owns every file of run `run_id` (in `/dev/shm` and in `root`), that group
/// and others have no permission on any of them (0600 or 0400), and that `root` and every
/// directory under it that holds them are `uid`'s and 0700. Returns the files.
fn assert_run_is_private(run_id: &str, root: &Path, uid: u32) -> Vec<PathBuf> {
    let (files, dirs) = run_files(run_id, root);
    let in_shm = files
        .iter()
        .filter(|f| f.parent() == Some(Path::new(SHM)))
        .count();
    assert!(
        in_shm >= 10 && files.len() - in_shm >= 20,
        "too few files of run {run_id}: {files:#?}"
    );
    for file in &files {
        let meta = std::fs::symlink_metadata(file).unwrap();
        let mode = meta.mode() & 0o7777;
        assert_eq!(meta.uid(), uid, "{file:?} belongs to uid {}", meta.uid());
        assert!(
            mode == 0o600 || mode == 0o400,
            "{file:?} has mode {mode:04o}"
        );
    }
    for dir in std::iter::once(&root.to_path_buf()).chain(&dirs) {
        let meta = std::fs::symlink_metadata(dir).unwrap();
        assert!(meta.is_dir(), "{dir:?}");
        assert_eq!(meta.uid(), uid, "{dir:?} belongs to uid {}", meta.uid());
        assert_eq!(
            meta.mode() & 0o7777,
            0o700,
            "{dir:?} has mode {:04o}",
            meta.mode() & 0o7777
        );
    }
    files
}

/// Removes, on drop, every file the runs it was told about may have left (after a failure; a run
/// that ends well removes its own). Declared before the guards of the processes, so it drops
/// after they have been killed.
#[derive(Default)]
struct RemoveRunFiles(Vec<(String, PathBuf)>);

impl Drop for RemoveRunFiles {
    fn drop(&mut self) {
        for (run_id, root) in &self.0 {
            // The killed supervisor's children end by their parent-death signal, a moment later.
            let deadline = std::time::Instant::now() + Duration::from_secs(10);
            while running_processes_of(run_id) > 0 && std::time::Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(20));
            }
            let (files, dirs) = run_files(run_id, root);
            for file in files {
                let _ = std::fs::remove_file(&file).or_else(|_| std::fs::remove_dir_all(&file));
            }
            for dir in dirs
                .into_iter()
                .filter(|d| d.starts_with(root.join("nodes")))
            {
                let _ = std::fs::remove_dir(dir);
            }
        }
    }
}

/// How user `nobody` runs a command: setpriv with nobody's ids and no supplementary groups.
fn as_nobody(program: &Path) -> Command {
    let mut command = Command::new("setpriv");
    command
        .args(["--reuid=nobody", "--regid=nogroup", "--clear-groups", "--"])
        .arg(program);
    command
}

/// Starts `pfnav run ... --json` through `command`, without `XDG_RUNTIME_DIR`, in `/`.
fn start_run(mut command: Command, args: &[&str]) -> ChildGuard {
    let child = command
        .args(["run"])
        .args(args)
        .arg("--json")
        .env_remove("XDG_RUNTIME_DIR")
        .env("PFNAV_STATE_DIR", super::state::state_dir())
        .current_dir("/")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    ChildGuard(Some(child))
}

/// Waits for the run of `guard` to end and returns its JSON summary.
fn finish_run(guard: ChildGuard, who: &str) -> Value {
    let output = guard.wait_with_timeout(RUN_TIMEOUT);
    serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "{who}'s run printed no JSON ({e}); status {}, stderr:\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        )
    })
}

/// The run id of the run whose supervisor is `guard`, once its five processes run and every
/// node of it (the supervisor's and the five processes') is made and its files have settled.
/// A file iceoryx2 is making is 0200 for a moment, and a node's directory is 0750 until
/// `IpcNode::create` returns (both unreachable inside the private root): checks wait for that.
fn run_id_once_running(guard: &ChildGuard, root: &Path) -> String {
    let supervisor = guard.0.as_ref().unwrap().id();
    // Run ids begin with the supervisor's pid.
    let prefix = format!("{supervisor}-");
    let nodes = || {
        super::procs::node_processes()
            .into_iter()
            .filter(|n| n.run_id.starts_with(&prefix))
            .collect::<Vec<_>>()
    };
    wait_until("the run's five processes run", PATIENCE, || {
        nodes().len() == 5
    });
    let run_id = nodes()[0].run_id.clone();
    let snapshot = || {
        let (files, dirs) = run_files(&run_id, root);
        let mut modes: Vec<(PathBuf, u32)> = files
            .into_iter()
            .chain(dirs)
            .filter_map(|p| Some((p.clone(), std::fs::symlink_metadata(&p).ok()?.mode())))
            .collect();
        modes.sort();
        modes
    };
    let made_nodes = |modes: &[(PathBuf, u32)]| {
        modes
            .iter()
            .filter(|(p, _)| p.to_string_lossy().ends_with(".node.details"))
            .count()
    };
    let mut last = snapshot();
    wait_until(
        "the run's six nodes are made and its files settle",
        PATIENCE,
        || {
            std::thread::sleep(Duration::from_millis(300));
            let now = snapshot();
            let settled = now == last && made_nodes(&now) == 6;
            last = now;
            settled
        },
    );
    run_id
}

fn running_processes_of(run_id: &str) -> usize {
    super::procs::node_processes()
        .into_iter()
        .filter(|n| n.run_id == run_id)
        .count()
}

/// Whether user "others" can reach and execute `path`: every directory above it searchable by
/// others and the file executable by them.
fn reachable_by_others(path: &Path) -> bool {
    // The x bit for others: search on a directory, execute on the file.
    path.ancestors()
        .all(|p| std::fs::metadata(p).is_ok_and(|m| m.permissions().mode() & 0o001 != 0))
}

/// The pfnav binary as `nobody` can execute it: the build's own when reachable, else a copy in a
/// temporary 0755 directory (removed on drop).
struct BinaryForNobody {
    path: PathBuf,
    copy_dir: Option<PathBuf>,
}

impl BinaryForNobody {
    fn new() -> Self {
        let built = PathBuf::from(PFNAV);
        if reachable_by_others(&built) {
            return Self {
                path: built,
                copy_dir: None,
            };
        }
        let dir = std::env::temp_dir().join(format!("pfnav-nobody-bin-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
        let path = dir.join("pfnav");
        std::fs::copy(&built, &path).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
        assert!(reachable_by_others(&path), "{path:?}");
        Self {
            path,
            copy_dir: Some(dir),
        }
    }
}

impl Drop for BinaryForNobody {
    fn drop(&mut self) {
        if let Some(dir) = &self.copy_dir {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

/// As `nobody`: prints `id <uid> <groups>`, then one line for every access that succeeded:
/// `LISTED`/`CREATED` for the root directory, `READ`/`WROTE`/`DELETED` for each file.
const PROBE: &str = r#"
root=$1; shift
echo "id $(id -u) $(id -G)"
ls -- "$root" >/dev/null 2>&1 && echo "LISTED $root"
( : > "$root/intruder" ) 2>/dev/null && echo "CREATED $root/intruder"
for f do
    cat -- "$f" >/dev/null 2>&1 && echo "READ $f"
    ( : >> "$f" ) 2>/dev/null && echo "WROTE $f"
    rm -f -- "$f" 2>/dev/null && echo "DELETED $f"
done
exit 0
"#;

#[test]
fn a_run_is_private_to_its_user_and_another_user_runs_beside_it() {
    if euid() != 0 {
        return a_run_is_private_to_its_user();
    }
    let nobody = uid_of("nobody");
    let nogroup = gid_of("nogroup");
    let binary = BinaryForNobody::new();
    let mut cleanup = RemoveRunFiles::default();

    // Root's run: real time, so that it lasts while nobody tries its files and runs beside it.
    let root_run = start_run(Command::new(PFNAV), &["loop", "--realtime", "--seed", "11"]);
    let root_run_id = run_id_once_running(&root_run, &root_of(0));
    cleanup.0.push((root_run_id.clone(), root_of(0)));
    let root_files = assert_run_is_private(&root_run_id, &root_of(0), 0);

    // Nobody can neither list nor add to root's root directory, nor read, write or delete any
    // file of root's run.
    let probe = as_nobody(Path::new("/bin/sh"))
        .args(["-c", PROBE, "probe"])
        .arg(root_of(0))
        .args(&root_files)
        .current_dir("/")
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&probe.stdout);
    assert!(probe.status.success(), "{report}{probe:?}");
    assert_eq!(
        report.lines().next(),
        Some(format!("id {nobody} {nogroup}").as_str()),
        "the probe did not run as nobody with no other group: {report}"
    );
    let granted: Vec<&str> = report.lines().skip(1).collect();
    assert!(
        granted.is_empty(),
        "nobody got access to root's run: {granted:#?}"
    );
    for file in &root_files {
        assert!(file.exists(), "{file:?} disappeared");
    }
    assert!(!root_of(0).join("intruder").exists());

    // Nobody's run beside root's: both run at once, each in its own user's root.
    let nobody_run = start_run(
        as_nobody(&binary.path),
        &["small", "--realtime", "--seed", "12"],
    );
    let nobody_run_id = run_id_once_running(&nobody_run, &root_of(nobody));
    cleanup.0.push((nobody_run_id.clone(), root_of(nobody)));
    assert_eq!(
        running_processes_of(&root_run_id),
        5,
        "root's run ended before nobody's was up: they did not run side by side"
    );
    assert_run_is_private(&nobody_run_id, &root_of(nobody), nobody);
    assert_run_is_private(&root_run_id, &root_of(0), 0);

    let nobody_summary = finish_run(nobody_run, "nobody");
    let root_summary = finish_run(root_run, "root");
    for (who, summary, run_id) in [
        ("nobody", &nobody_summary, &nobody_run_id),
        ("root", &root_summary, &root_run_id),
    ] {
        assert_eq!(summary["reached_goal"], true, "{who}: {summary}");
        assert_eq!(summary["run_id"], run_id.as_str(), "{who}: {summary}");
    }
    for (run_id, root) in [
        (&root_run_id, root_of(0)),
        (&nobody_run_id, root_of(nobody)),
    ] {
        let (left, _) = run_files(run_id, &root);
        assert!(left.is_empty(), "run {run_id} left files behind: {left:#?}");
    }
}

/// What the test checks when it is not run as root (see the module docs).
fn a_run_is_private_to_its_user() {
    let uid = euid();
    let mut cleanup = RemoveRunFiles::default();
    let run = start_run(
        Command::new(PFNAV),
        &["small", "--realtime", "--seed", "11"],
    );
    let run_id = run_id_once_running(&run, &root_of(uid));
    cleanup.0.push((run_id.clone(), root_of(uid)));
    assert_run_is_private(&run_id, &root_of(uid), uid);
    let summary = finish_run(run, "this user");
    assert_eq!(summary["reached_goal"], true, "{summary}");
    let (left, _) = run_files(&run_id, &root_of(uid));
    assert!(left.is_empty(), "run {run_id} left files behind: {left:#?}");
}
