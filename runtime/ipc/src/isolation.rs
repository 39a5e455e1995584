//! Per-run isolation of iceoryx2's machine-wide resources.
//!
//! iceoryx2 keeps its state in files: shared memory under `/dev/shm` and service, node and event
//! files under its root path. Every file name starts with the `global.prefix` of the [`Config`]
//! (default `iox2_`). A run gets its own prefix, `pfnav.<run-id>.`, so its files are told apart
//! from every other run's by name alone: the run id has no `.`, so no run's prefix is the
//! beginning of another's. And a user gets a root path of their own
//! ([`crate::private_root`]) instead of iceoryx2's machine-wide `/tmp/iceoryx2`.
//!
//! Every process of a run must use the same config, hence [`run_config`] derives it from the run
//! id and the user's private root only (and ignores any iceoryx2 config file, which also avoids
//! the "No config file was loaded" warning).

use crate::root_dir::private_root;
use crate::run_id::RunId;
use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, SemanticString};
use std::os::unix::ffi::OsStrExt;
use std::path::Path;

/// The iceoryx2 file-name prefix of run `run`: `pfnav.<run-id>.`.
pub fn resource_prefix(run: &RunId) -> String {
    format!("{}.{run}.", crate::names::SERVICE_PREFIX)
}

/// The iceoryx2 config every process of run `run` uses: defaults, with the run's own
/// [`resource_prefix`] and this user's [`private_root`] as root path, and no dead-node cleanup
/// of iceoryx2's own accord.
///
/// iceoryx2 cleans dead nodes whenever a node is created or dropped and a service opened; that
/// cleanup waits without a timeout on a connection a process was killed while creating (see
/// [`crate::STALE_EMPTY_AGE`]), so one kill at the wrong moment would hang the next process of
/// the run to start or to end. Dead nodes are cleaned only where pfnav asks
/// ([`crate::cleanup_dead_nodes`], which cannot hang: the supervisor calls it after every
/// restart), and a whole run's files go by name when it ends ([`crate::remove_run_resources`]).
///
/// Only chooses the root; [`crate::IpcNode::create`] makes and checks it before iceoryx2 uses it.
pub fn run_config(run: &RunId) -> Config {
    run_config_in(run, &private_root())
}

/// [`run_config`] with the root path `root` (for cleanup, which looks in every root the user may
/// have used). `root` must be a valid iceoryx2 path, as every [`crate::private_root`] is.
pub(crate) fn run_config_in(run: &RunId, root: &Path) -> Config {
    let mut config = Config::default();
    // A RunId is at most 40 characters of [A-Za-z0-9_-], so the prefix is always a valid file
    // name far inside the 255-byte limit.
    config.global.prefix = FileName::new(resource_prefix(run).as_bytes())
        .expect("a run prefix is always a valid file name");
    let root = iceoryx2::prelude::Path::new(root.as_os_str().as_bytes())
        .expect("a private root is always a valid iceoryx2 path");
    config.global.set_root_path(&root);
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    config.global.service.cleanup_dead_nodes_on_open = false;
    config
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_prefixes_never_begin_one_another() {
        let short = resource_prefix(&RunId::new("ab").unwrap());
        let long = resource_prefix(&RunId::new("ab_c").unwrap());
        assert!(!long.starts_with(&short));
        assert!(!short.starts_with(&long));
    }

    #[test]
    fn run_config_carries_the_run_prefix() {
        let run = RunId::new("cfg-test").unwrap();
        let config = run_config(&run);
        assert_eq!(config.global.prefix.as_bytes(), b"pfnav.cfg-test.");
        assert_eq!(config, run_config(&run));
    }

    #[test]
    fn run_config_roots_the_run_in_the_users_private_root() {
        let config = run_config(&RunId::new("cfg-root").unwrap());
        assert_eq!(crate::root_dir::root_of(&config), crate::private_root());
        assert_ne!(
            config.global.root_path(),
            Config::default().global.root_path()
        );
    }
}
