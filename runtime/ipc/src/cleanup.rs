//! Removing what dead processes leave behind: the resources of one dead node (after a crash or
//! kill -9, during a run) and every file of a whole run (after it ends).

use crate::error::CleanupError;
use crate::isolation::{resource_prefix, run_config};
use crate::run_id::RunId;
use crate::service::PrivateIpc;
use iceoryx2::config::Config;
use iceoryx2::node::{Node, NodeState};
use iceoryx2::prelude::CallbackProgression;
use std::path::{Path, PathBuf};

/// Where POSIX shared memory objects appear as files on Linux.
pub const SHM_DIR: &str = "/dev/shm";

/// Removes the stale resources of every dead node under `config` (the run's config); returns how
/// many nodes were removed. Nodes that cannot be removed (another process is cleaning them,
/// missing permissions) are skipped with a warning. Takes 1-4 ms per dead node on this machine.
pub fn cleanup_dead_nodes(config: &Config) -> usize {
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

/// What [`remove_run_resources`] removed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RemovedResources {
    /// Dead nodes removed through iceoryx2.
    pub dead_nodes: usize,
    /// Files of the run removed afterwards (persistent segments, leftovers of crashes).
    pub files: usize,
}

/// Removes every iceoryx2 resource of run `run` once all its processes have ended, so that
/// `/dev/shm` and iceoryx2's root directory hold nothing of it.
///
/// Dead nodes are cleaned through iceoryx2 first; then every file whose name begins with the
/// run's [`resource_prefix`] is deleted (this includes the per-prefix management segment that
/// iceoryx2 never removes itself), with the node directories this leaves empty. Refuses with [`CleanupError::RunStillAlive`] while a node of
/// the run is alive, since removing its files would break it.
pub fn remove_run_resources(run: &RunId) -> Result<RemovedResources, CleanupError> {
    let config = run_config(run);
    let mut alive = 0;
    Node::<PrivateIpc>::list(&config, |state| {
        if let NodeState::Alive(_) = state {
            alive += 1;
        }
        CallbackProgression::Continue
    })
    .map_err(CleanupError::ListNodes)?;
    if alive > 0 {
        return Err(CleanupError::RunStillAlive { alive });
    }
    let dead_nodes = cleanup_dead_nodes(&config);
    let prefix = resource_prefix(run);
    let mut files = remove_prefixed_files(Path::new(SHM_DIR), &prefix, false)?;
    files += remove_prefixed_files(&iceoryx_root(&config), &prefix, true)?;
    Ok(RemovedResources { dead_nodes, files })
}

/// Every file of run `run` still present in `/dev/shm` and iceoryx2's root directory.
pub fn run_files(run: &RunId) -> Vec<PathBuf> {
    let prefix = resource_prefix(run);
    let mut found = Vec::new();
    collect_prefixed(Path::new(SHM_DIR), &prefix, false, &mut found);
    collect_prefixed(&iceoryx_root(&run_config(run)), &prefix, true, &mut found);
    found
}

/// Every run with files in `/dev/shm` or iceoryx2's root directory, alive or not (the caller
/// decides which are leftovers), in id order.
pub fn runs_with_files() -> Vec<RunId> {
    let mut found = Vec::new();
    collect_prefixed(Path::new(SHM_DIR), "pfnav.", false, &mut found);
    collect_prefixed(
        &iceoryx_root(&Config::default()),
        "pfnav.",
        true,
        &mut found,
    );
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

fn iceoryx_root(config: &Config) -> PathBuf {
    PathBuf::from(config.global.root_path().to_string())
}

fn collect_prefixed(dir: &Path, prefix: &str, recursive: bool, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path);
        } else if recursive && is_dir {
            collect_prefixed(&path, prefix, recursive, found);
        }
    }
}

fn remove_prefixed_files(dir: &Path, prefix: &str, recursive: bool) -> Result<usize, CleanupError> {
    let mut found = Vec::new();
    collect_prefixed(dir, prefix, recursive, &mut found);
    for path in &found {
        let result = if path.is_dir() {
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
