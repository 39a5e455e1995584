//! The launch description: which processes a run starts, where they run, how the composer treats
//! their frames when they are late, and what happens when one dies. A built-in default covers the
//! five roles; a user may write their own (TOML) to pin CPUs, change priorities or add a module
//! process of their own.

use crate::node::{ModulePolicyArg, Role};
use composer::{OnStale, StalenessPolicy};
use frames::{MAX_MODULES, ModuleId};
use serde::Deserialize;
use std::collections::BTreeSet;

/// The built-in launch description.
pub(crate) const DEFAULT_LAUNCH: &str = include_str!("../default.toml");

/// When a dead process is started again.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RestartPolicy {
    /// Never: its death ends the run.
    Never,
    /// When it did not exit with status 0.
    #[default]
    OnFailure,
    /// Whatever its exit status.
    Always,
}

/// What the composer does with a stale frame, as written in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnStaleName {
    /// Compose without it.
    Drop,
    /// No forward motion.
    Stop,
}

/// One process of the launch.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessSpec {
    /// A unique name (used by `--chaos` and in the summary).
    pub name: String,
    /// The role it plays.
    pub role: RoleName,
    /// Optional program and arguments replacing `pfnav node <role>`; the run's arguments
    /// (`--run-id`, `--scenario`, ...) are appended. For a module process of the user's own.
    #[serde(default)]
    pub command: Vec<String>,
    /// CPUs to pin it to (empty: any).
    #[serde(default)]
    pub cpus: Vec<usize>,
    /// SCHED_FIFO priority 1-99, 0 for the normal scheduler.
    #[serde(default)]
    pub priority: i32,
    /// Modules: how many ticks late its frame may be.
    #[serde(default = "default_max_age")]
    pub max_age_ticks: u64,
    /// Modules: what the composer does past that.
    #[serde(default = "default_on_stale")]
    pub on_stale: OnStaleName,
    /// Modules of the user's own: the slot (3-7) its frames carry.
    #[serde(default)]
    pub module: Option<u8>,
    /// When to restart it.
    #[serde(default)]
    pub restart: RestartPolicy,
    /// Wait before a restart, ms (doubled for each restart within the window).
    #[serde(default = "default_backoff")]
    pub backoff_ms: u64,
    /// At most this many restarts within `window_s`; one more ends the run.
    #[serde(default = "default_max_restarts")]
    pub max_restarts: u32,
    /// The restart window, s.
    #[serde(default = "default_window")]
    pub window_s: u64,
}

fn default_max_age() -> u64 {
    2
}
fn default_on_stale() -> OnStaleName {
    OnStaleName::Drop
}
fn default_backoff() -> u64 {
    0
}
fn default_max_restarts() -> u32 {
    100
}
fn default_window() -> u64 {
    60
}

/// A role as written in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoleName {
    /// The simulated robot.
    Driver,
    /// Avoid.
    Avoid,
    /// Compass.
    Compass,
    /// MapNavi.
    Mapnavi,
    /// The composer.
    Composer,
    /// A module process of the user's own (needs `command` and `module`).
    Module,
}

/// The whole description.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Launch {
    /// The processes, started in this order.
    pub process: Vec<ProcessSpec>,
}

/// Why a launch description was refused.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    /// Not valid TOML for a launch description.
    #[error("{0}")]
    Toml(#[from] toml::de::Error),
    /// A rule is broken.
    #[error("process {name:?}: {problem}")]
    Invalid {
        /// The process concerned.
        name: String,
        /// What is wrong.
        problem: String,
    },
    /// A role every run needs is missing.
    #[error("no process has role {0}: every run needs a driver, a composer and mapnavi")]
    Missing(&'static str),
}

impl Launch {
    /// Parses and validates a description.
    pub fn parse(source: &str) -> Result<Self, LaunchError> {
        let launch: Launch = toml::from_str(source)?;
        launch.validate()?;
        Ok(launch)
    }

    /// The built-in description.
    pub fn builtin() -> Self {
        Self::parse(DEFAULT_LAUNCH).expect("the built-in launch description is valid")
    }

    fn validate(&self) -> Result<(), LaunchError> {
        let mut names = BTreeSet::new();
        let mut slots = BTreeSet::new();
        for p in &self.process {
            let invalid = |problem: String| LaunchError::Invalid {
                name: p.name.clone(),
                problem,
            };
            if p.name.is_empty()
                || !p
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-')
            {
                return Err(invalid("a name is letters, digits and '-'".into()));
            }
            if !names.insert(p.name.clone()) {
                return Err(invalid("the name is used twice".into()));
            }
            if !(0..=99).contains(&p.priority) {
                return Err(invalid(format!("priority {} is not 0-99", p.priority)));
            }
            let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
            if let Some(cpu) = p.cpus.iter().find(|&&c| c >= cpus) {
                return Err(invalid(format!(
                    "cpu {cpu} does not exist (this machine has {cpus})"
                )));
            }
            if let Some(slot) = self.slot(p)
                && !slots.insert(slot)
            {
                return Err(invalid(format!("module slot {slot} is used twice")));
            }
            if p.role == RoleName::Module {
                match p.module {
                    Some(slot) if (3..MAX_MODULES as u8).contains(&slot) => {}
                    _ => {
                        return Err(invalid(format!(
                            "a user module needs `module` = 3 to {}",
                            MAX_MODULES - 1
                        )));
                    }
                }
                if p.command.is_empty() {
                    return Err(invalid("a user module needs a `command`".into()));
                }
            }
        }
        for (role, name) in [
            (RoleName::Driver, "driver"),
            (RoleName::Composer, "composer"),
            (RoleName::Mapnavi, "mapnavi"),
        ] {
            if !self.process.iter().any(|p| p.role == role) {
                return Err(LaunchError::Missing(name));
            }
        }
        Ok(())
    }

    /// The module slot of a module process.
    pub fn slot(&self, p: &ProcessSpec) -> Option<u8> {
        match p.role {
            RoleName::Avoid => Some(ModuleId::AVOID.0),
            RoleName::Compass => Some(ModuleId::COMPASS.0),
            RoleName::Mapnavi => Some(ModuleId::MAPNAVI.0),
            RoleName::Module => p.module,
            RoleName::Driver | RoleName::Composer => None,
        }
    }

    /// The composer's `--module` arguments: every module process's slot and staleness policy.
    pub fn module_policies(&self) -> Vec<ModulePolicyArg> {
        self.process
            .iter()
            .filter_map(|p| {
                let slot = self.slot(p)?;
                Some(ModulePolicyArg {
                    module: ModuleId(slot),
                    policy: StalenessPolicy {
                        max_age_ticks: p.max_age_ticks,
                        on_stale: match p.on_stale {
                            OnStaleName::Drop => OnStale::Drop,
                            OnStaleName::Stop => OnStale::Stop,
                        },
                    },
                })
            })
            .collect()
    }
}

impl RoleName {
    /// The node role for a built-in role.
    pub fn node_role(self) -> Option<Role> {
        match self {
            Self::Driver => Some(Role::Driver),
            Self::Avoid => Some(Role::Avoid),
            Self::Compass => Some(Role::Compass),
            Self::Mapnavi => Some(Role::Mapnavi),
            Self::Composer => Some(Role::Composer),
            Self::Module => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_launch_has_the_five_roles_and_avoid_fails_safe() {
        let launch = Launch::builtin();
        assert_eq!(launch.process.len(), 5);
        let policies = launch.module_policies();
        assert_eq!(policies.len(), 3);
        let avoid = policies
            .iter()
            .find(|p| p.module == ModuleId::AVOID)
            .unwrap();
        assert_eq!(avoid.policy.on_stale, OnStale::Stop);
    }

    #[test]
    fn bad_launch_descriptions_are_refused_with_the_process_named() {
        let base = "[[process]]\nname = \"driver\"\nrole = \"driver\"\n[[process]]\nname = \"composer\"\nrole = \"composer\"\n[[process]]\nname = \"mapnavi\"\nrole = \"mapnavi\"\n";
        let cases = [
            (
                format!("{base}[[process]]\nname = \"driver\"\nrole = \"avoid\"\n"),
                "process \"driver\": the name is used twice",
            ),
            (
                format!("{base}[[process]]\nname = \"a\"\nrole = \"avoid\"\npriority = 120\n"),
                "process \"a\": priority 120 is not 0-99",
            ),
            (
                format!(
                    "{base}[[process]]\nname = \"x\"\nrole = \"module\"\nmodule = 1\ncommand = [\"x\"]\n"
                ),
                "process \"x\": a user module needs `module` = 3 to 7",
            ),
            (
                format!("{base}[[process]]\nname = \"x\"\nrole = \"module\"\nmodule = 4\n"),
                "process \"x\": a user module needs a `command`",
            ),
            (
                format!("{base}[[process]]\nname = \"a\"\nrole = \"avoid\"\ncpus = [99]\n"),
                "process \"a\": cpu 99 does not exist",
            ),
            (
                "[[process]]\nname = \"driver\"\nrole = \"driver\"\n".to_owned(),
                "no process has role composer",
            ),
            (
                format!("{base}[[process]]\nname = \"a\"\nrole = \"avoid\"\nspeed = 3\n"),
                "unknown field `speed`",
            ),
        ];
        for (source, expected) in cases {
            let message = Launch::parse(&source).unwrap_err().to_string();
            assert!(
                message.contains(expected),
                "expected {expected:?} in {message:?}"
            );
        }
    }
}
