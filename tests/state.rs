//! Where the runs of a test binary keep their state: one state directory per binary
//! (`PFNAV_STATE_DIR`: the runs' logs), so that no test writes into the home directory, and one
//! iceoryx2 root per test (`XDG_RUNTIME_DIR`), so that no test's leftovers (a run killed while
//! its processes were making their ports) can touch another test's runs. Both are removed when
//! they are done with. Shared by the test binaries (`system`, `introspect`, `plugins`, `python`,
//! `hosts`), each of which uses a part.

#![allow(dead_code)]

use std::cell::OnceCell;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The state directory, made on first use.
pub fn state_dir() -> &'static Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir =
            std::env::temp_dir().join(format!("pfnav-{}-state-{}", binary(), std::process::id()));
        std::fs::create_dir_all(&dir).expect("creating the tests' state directory");
        remove_at_exit(dir.clone());
        dir
    })
}

/// The environment every pfnav a test starts gets: the binary's state directory and the test's
/// own iceoryx2 root.
pub fn test_env() -> [(&'static str, PathBuf); 2] {
    [
        ("PFNAV_STATE_DIR", state_dir().to_path_buf()),
        ("XDG_RUNTIME_DIR", runtime_dir()),
    ]
}

/// This test's `XDG_RUNTIME_DIR`, a 0700 directory in `/dev/shm` (a tmpfs, as a user's runtime
/// directory is) made on first use by the test's thread, refused if pfnav would not take it as a
/// runtime directory (so that no test falls back on the user's shared root unawares); its `iceoryx2` is the root of every run
/// the test starts. libtest runs each test on a thread of its own, so each test has its own;
/// it is removed when the thread ends (and, for any left, when the binary exits).
pub fn runtime_dir() -> PathBuf {
    thread_local! {
        static DIR: OnceCell<RuntimeDir> = const { OnceCell::new() };
    }
    DIR.with(|dir| dir.get_or_init(RuntimeDir::new).0.path().to_path_buf())
}

/// The test's iceoryx2 root (inside [`runtime_dir`]).
pub fn ipc_root() -> PathBuf {
    runtime_dir().join("iceoryx2")
}

/// Every file of run `run_id` left in `/dev/shm` or in this test's iceoryx2 root.
pub fn run_files(run_id: &str) -> Vec<PathBuf> {
    let prefix = format!("pfnav.{run_id}.");
    let mut found = Vec::new();
    collect(Path::new("/dev/shm"), &prefix, false, &mut found);
    collect(&ipc_root(), &prefix, true, &mut found);
    found
}

fn collect(dir: &Path, prefix: &str, recursive: bool, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path);
        } else if recursive && entry.file_type().is_ok_and(|t| t.is_dir()) {
            collect(&path, prefix, recursive, found);
        }
    }
}

/// A fresh 0700 directory in `parent` named `prefix` and a few random characters, removed on
/// drop: every test's scratch and runtime directories. Short names: a directory that serves as
/// an iceoryx2 root's parent must stay under 30 bytes (its event sockets' paths are at most 108).
pub fn private_dir(parent: &Path, prefix: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(prefix)
        .rand_bytes(6)
        .permissions(std::fs::Permissions::from_mode(0o700))
        .tempdir_in(parent)
        .unwrap_or_else(|e| panic!("making a directory {prefix}* in {parent:?}: {e}"))
}

struct RuntimeDir(tempfile::TempDir);

impl RuntimeDir {
    fn new() -> Self {
        let dir = private_dir(Path::new("/dev/shm"), "pt");
        assert_eq!(
            ipc::root_for(Some(dir.path()), ipc::effective_uid()),
            dir.path().join("iceoryx2"),
            "pfnav would not use {dir:?} as a runtime directory"
        );
        // A thread-local is not dropped on every path out of a test binary.
        remove_at_exit(dir.path().to_path_buf());
        Self(dir)
    }
}

/// The test binary's name without its hash, for the state directory's name.
fn binary() -> String {
    std::env::current_exe()
        .ok()
        .and_then(|exe| exe.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .map(|stem| stem.split('-').next().unwrap_or_default().to_owned())
        .unwrap_or_default()
}

/// Removes `dir` when the binary exits, whatever is left in it.
fn remove_at_exit(dir: PathBuf) {
    static DIRS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
    static REGISTERED: std::sync::Once = std::sync::Once::new();
    extern "C" fn remove_all() {
        if let Ok(dirs) = DIRS.lock() {
            for dir in dirs.iter() {
                let _ = std::fs::remove_dir_all(dir);
            }
        }
    }
    DIRS.lock().unwrap().push(dir);
    // SAFETY: registers a plain function to run at exit; it only removes our directories.
    REGISTERED.call_once(|| unsafe {
        libc::atexit(remove_all);
    });
}
