//! Per-run isolation of iceoryx2's machine-wide resources.
//!
//! iceoryx2 keeps its state in files shared by every process on the machine: shared memory under
//! `/dev/shm` and service, node and event files under its root path (`/tmp/iceoryx2`). Every file
//! name starts with the `global.prefix` of the [`Config`] (default `iox2_`). A run gets its own
//! prefix, `pfnav.<run-id>.`, so its files are told apart from every other run's by name alone:
//! the run id has no `.`, so no run's prefix is the beginning of another's.
//!
//! Every process of a run must use the same config, hence [`run_config`] derives it from the run
//! id only (and ignores any iceoryx2 config file, which also avoids the "No config file was
//! loaded" warning).

use crate::run_id::RunId;
use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, SemanticString};

/// The iceoryx2 file-name prefix of run `run`: `pfnav.<run-id>.`.
pub fn resource_prefix(run: &RunId) -> String {
    format!("{}.{run}.", crate::names::SERVICE_PREFIX)
}

/// The iceoryx2 config every process of run `run` uses: defaults, with the run's own
/// [`resource_prefix`].
pub fn run_config(run: &RunId) -> Config {
    let mut config = Config::default();
    // A RunId is at most 40 characters of [A-Za-z0-9_-], so the prefix is always a valid file
    // name far inside the 255-byte limit.
    config.global.prefix = FileName::new(resource_prefix(run).as_bytes())
        .expect("a run prefix is always a valid file name");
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
}
