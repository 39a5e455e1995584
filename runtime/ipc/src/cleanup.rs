//! Removing what dead processes leave behind: the resources of one dead node (after a crash or
//! kill -9, during a run) and every file of a whole run (after it ends).
//!
//! A user's runs keep their files in `/dev/shm` and in the user's private roots
//! ([`crate::private_roots`]); whole-run cleanup looks in exactly those places, and touches
//! only what belongs to this process's user: another user's runs in `/dev/shm` are neither
//! listed nor removed (root could remove them, and would break that user's live run), and a
//! root directory that is not the user's own is never entered.

use crate::error::CleanupError;
use crate::isolation::{resource_prefix, run_config_in};
use crate::root_dir::{effective_uid, private_roots, root_of};
use crate::run_id::RunId;
use crate::service::PrivateIpc;
use iceoryx2::config::Config;
use iceoryx2::node::{Node, NodeState};
use iceoryx2::prelude::CallbackProgression;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

/// Where POSIX shared memory objects appear as files on Linux.
pub const SHM_DIR: &str = "/dev/shm";

/// How long a file of a run may stay created but empty (mode 0200, size 0) before it is taken
/// for what a process killed while creating it left. A live process truncates the file it has
/// just created within microseconds; one killed between the two calls leaves it so for ever, and
/// iceoryx2 0.10 waits without a timeout for such a file to be sized (`posix_shared_memory`
/// storage: a zero-size mapping is retried, never timed out), inside its dead-node cleanup.
pub const STALE_EMPTY_AGE: Duration = Duration::from_secs(1);

/// The longest [`cleanup_dead_nodes`] waits for iceoryx2's cleanup; past it, the caller goes on
/// and the cleanup finishes (or not) on its own thread.
pub const DEAD_NODE_CLEANUP_DEADLINE: Duration = Duration::from_secs(5);

/// Removes the stale resources of every dead node under `config` (the run's config, during the
/// run: the dead node's ports must leave the services' lists for its next generation to take
/// their places); returns how many nodes were removed. Nodes that cannot be removed (another
/// process is cleaning them, missing permissions) are skipped with a warning. Takes 1-4 ms per
/// dead node on this machine.
///
/// It cannot hang: iceoryx2's cleanup runs on a thread of its own; while it takes longer than
/// a moment, files of the run left created but empty for [`STALE_EMPTY_AGE`] are removed (the
/// one leftover iceoryx2 waits on for ever), and after [`DEAD_NODE_CLEANUP_DEADLINE`] the
/// caller goes on without it.
pub fn cleanup_dead_nodes(config: &Config) -> usize {
    let (done, result) = std::sync::mpsc::channel();
    let worker_config = config.clone();
    let spawned = std::thread::Builder::new()
        .name("ipc-cleanup".into())
        .spawn(move || {
            let _ = done.send(cleanup_dead_nodes_now(&worker_config));
        });
    if let Err(error) = spawned {
        tracing::warn!(%error, "cannot start the dead-node cleanup");
        return 0;
    }
    let prefix = config.global.prefix.to_string();
    let root = root_of(config);
    let started = Instant::now();
    loop {
        match result.recv_timeout(Duration::from_millis(50)) {
            Ok(removed) => return removed,
            Err(RecvTimeoutError::Disconnected) => return 0,
            Err(RecvTimeoutError::Timeout) => {}
        }
        let swept = remove_stale_empty_files(&prefix, &root, STALE_EMPTY_AGE);
        if swept > 0 {
            tracing::warn!(swept, "removed files a killed process left half-created");
        }
        if started.elapsed() > DEAD_NODE_CLEANUP_DEADLINE {
            tracing::warn!(
                "the dead-node cleanup takes longer than {DEAD_NODE_CLEANUP_DEADLINE:?}: going on without it"
            );
            return 0;
        }
    }
}

fn cleanup_dead_nodes_now(config: &Config) -> usize {
    let mut dead = Vec::new();
    let listed = Node::<PrivateIpc>::list(config, |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    if let Err(error) = listed {
        tracing::warn!(?error, "cannot list iceoryx2 nodes for cleanup");
    }
    let mut removed = 0;
    for view in dead {
        match view.try_remove_stale_resources() {
            Ok(()) => removed += 1,
            Err(error) => tracing::warn!(?error, "cannot remove a dead iceoryx2 node"),
        }
    }
    removed
}

/// Removes this user's files named with `prefix` (in `/dev/shm` and under `root`) that have
/// been created but left empty and unreadable for at least `age`: see [`STALE_EMPTY_AGE`].
/// Returns how many were removed.
fn remove_stale_empty_files(prefix: &str, root: &Path, age: Duration) -> usize {
    let uid = effective_uid();
    let mut found = Vec::new();
    collect_prefixed(Path::new(SHM_DIR), prefix, false, Some(uid), &mut found);
    collect_prefixed(root, prefix, true, Some(uid), &mut found);
    let now = std::time::SystemTime::now();
    found
        .iter()
        .filter(|path| {
            std::fs::symlink_metadata(path).is_ok_and(|meta| {
                meta.is_file()
                    && meta.len() == 0
                    && meta.mode() & 0o400 == 0
                    && meta
                        .modified()
                        .is_ok_and(|at| now.duration_since(at).is_ok_and(|old| old >= age))
            })
        })
        .filter(|path| std::fs::remove_file(path).is_ok())
        .count()
}

/// What [`remove_run_resources`] removed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RemovedResources {
    /// Dead nodes of the run (their files are among `files`).
    pub dead_nodes: usize,
    /// Files of the run removed afterwards (persistent segments, leftovers of crashes).
    pub files: usize,
}

/// Removes every iceoryx2 resource of run `run` once all its processes have ended, so that
/// `/dev/shm` and the user's private roots hold nothing of it.
///
/// Every file of this user whose name begins with the run's [`resource_prefix`] is deleted by
/// name (this includes the run's management segment, which iceoryx2 never removes itself), with
/// the node directories this leaves empty. Nothing is opened through iceoryx2: a whole dead run
/// needs none of its bookkeeping, and a file a killed process left half-made (which iceoryx2's
/// own cleanup would wait on for ever) goes like any other. Looks in every private root of the
/// user ([`crate::private_roots`]) that exists and is theirs. Refuses with
/// [`CleanupError::RunStillAlive`] while a node of the run is alive in any of them, since
/// removing its files would break it (iceoryx2's list of nodes reads each node's lock without
/// waiting).
pub fn remove_run_resources(run: &RunId) -> Result<RemovedResources, CleanupError> {
    let configs: Vec<Config> = own_roots()
        .iter()
        .map(|root| run_config_in(run, root))
        .collect();
    let mut alive = 0;
    let mut dead_nodes = 0;
    for config in &configs {
        Node::<PrivateIpc>::list(config, |state| {
            match state {
                NodeState::Alive(_) => alive += 1,
                NodeState::Dead(_) => dead_nodes += 1,
                NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
            }
            CallbackProgression::Continue
        })
        .map_err(CleanupError::ListNodes)?;
    }
    if alive > 0 {
        return Err(CleanupError::RunStillAlive { alive });
    }
    let prefix = resource_prefix(run);
    let uid = effective_uid();
    let mut files = remove_prefixed_files(Path::new(SHM_DIR), &prefix, false, uid)?;
    for config in &configs {
        files += remove_prefixed_files(&root_of(config), &prefix, true, uid)?;
    }
    Ok(RemovedResources { dead_nodes, files })
}

/// Every file of run `run` still present in `/dev/shm` (whoever owns it) and in the user's
/// private roots.
pub fn run_files(run: &RunId) -> Vec<PathBuf> {
    let prefix = resource_prefix(run);
    let mut found = Vec::new();
    collect_prefixed(Path::new(SHM_DIR), &prefix, false, None, &mut found);
    for root in own_roots() {
        collect_prefixed(&root, &prefix, true, None, &mut found);
    }
    found
}

/// Every run of this user with files in `/dev/shm` or the user's private roots, alive or not
/// (the caller decides which are leftovers), in id order. Other users' runs are not listed.
pub fn runs_with_files() -> Vec<RunId> {
    let uid = effective_uid();
    let mut found = Vec::new();
    collect_prefixed(Path::new(SHM_DIR), "pfnav.", false, Some(uid), &mut found);
    for root in own_roots() {
        collect_prefixed(&root, "pfnav.", true, Some(uid), &mut found);
    }
    let mut runs: Vec<RunId> = found
        .iter()
        .filter_map(|path| {
            let name = path.file_name()?.to_string_lossy().into_owned();
            let id = name.strip_prefix("pfnav.")?.split('.').next()?.to_owned();
            RunId::new(&id).ok()
        })
        .collect();
    runs.sort_by(|a, b| a.as_str().cmp(b.as_str()));
    runs.dedup();
    runs
}

/// The user's private roots that exist and are theirs, not writable by others: cleanup never
/// makes a root, and never enters one it would refuse to run in.
pub(crate) fn own_roots() -> Vec<PathBuf> {
    let uid = effective_uid();
    private_roots()
        .into_iter()
        .filter(|root| {
            std::fs::symlink_metadata(root)
                .is_ok_and(|meta| meta.is_dir() && meta.uid() == uid && meta.mode() & 0o022 == 0)
        })
        .collect()
}

/// Collects the entries of `dir` (and, if `recursive`, of its subdirectories) whose names begin
/// with `prefix`, and, if `owner` is given, that belong to that uid.
fn collect_prefixed(
    dir: &Path,
    prefix: &str,
    recursive: bool,
    owner: Option<u32>,
    found: &mut Vec<PathBuf>,
) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        // Not followed: a symbolic link is an entry like any other.
        let Ok(meta) = entry.metadata() else {
            continue;
        };
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            if owner.is_none_or(|uid| meta.uid() == uid) {
                found.push(path);
            }
        } else if recursive && meta.is_dir() {
            collect_prefixed(&path, prefix, recursive, owner, found);
        }
    }
}

fn remove_prefixed_files(
    dir: &Path,
    prefix: &str,
    recursive: bool,
    owner: u32,
) -> Result<usize, CleanupError> {
    let mut found = Vec::new();
    collect_prefixed(dir, prefix, recursive, Some(owner), &mut found);
    for path in &found {
        let is_dir = std::fs::symlink_metadata(path).is_ok_and(|meta| meta.is_dir());
        let result = if is_dir {
            std::fs::remove_dir_all(path)
        } else {
            std::fs::remove_file(path)
        };
        match result {
            Ok(()) => {}
            // Removed meanwhile by someone else: the goal is reached.
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => {
                return Err(CleanupError::Io {
                    path: path.clone(),
                    source,
                });
            }
        }
    }
    // A node's files live in a directory named by its node id alone (no prefix): remove the
    // directories that held files of the run once they are empty.
    let mut parents: Vec<&Path> = found
        .iter()
        .filter_map(|path| path.parent())
        .filter(|parent| *parent != dir)
        .collect();
    parents.sort();
    parents.dedup();
    for parent in parents {
        // Fails, as it should, while files of other runs remain in it.
        let _ = std::fs::remove_dir(parent);
    }
    Ok(found.len())
}
