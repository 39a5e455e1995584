//! The roles of a run's processes, listed once: the launch file's `role = "..."` (serde), the
//! `pfnav node <role>` argument (clap), the role code of status frames and notices, and the
//! name `ps` and `top` show all come from [`Role`]. A new role is one variant here; every match
//! on it that does not compile then shows what else it needs.
//!
//! Records name processes by their own type, `record::ProcessRole`, since the `record` crate
//! is pure and cannot depend on this one; [`Role::process_role`] is the one conversion, and the
//! recorder goes through it.

use frames::ModuleId;
use record::ProcessRole;
use serde::Deserialize;

/// The role code of a module that is not built in (`role = "module"`: a registered module,
/// [`Role::Module`], or a program of the user's own given as `command`) in status frames and
/// notices; its slot says which module it is.
pub const USER_MODULE_ROLE: u8 = 0xFE;

/// The role a process plays in a run: as a launch file writes it (`role = "avoid"`), as
/// `pfnav node <role>` takes it, and by its code in status frames and notices.
///
/// The variants are in the launch file's order, which serde's "expected one of" lists and
/// `pfnav node --help` shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Role {
    /// The simulated robot: plant, sensors, ground-truth metrics.
    Driver,
    /// The Avoid module.
    Avoid,
    /// The Compass module.
    Compass,
    /// The MapNavi module.
    Mapnavi,
    /// The composer.
    Composer,
    /// A module that is not built in (a launch entry needs `module`, its slot): the scenario's
    /// module in that slot, built by the program's registry (`pfnav node module --slot N`,
    /// `node::main_with`), or a program of one's own (`command`).
    Module,
    /// The recorder: writes the run's record from the topics (`pfnav run --record`).
    Recorder,
    /// The Foxglove bridge: serves the run over Foxglove's WebSocket protocol (`pfnav run
    /// --foxglove`).
    Foxglove,
    /// The bridge between hosts: carries the topics another host needs over Zenoh, and the
    /// other hosts' frames into this host's shared memory (a launch over hosts, `pfnav run
    /// --host`; `node::bridge`).
    Bridge,
    /// The ROS 2 bridge: publishes the run on ROS 2 topics over DDS (`pfnav run --ros2`;
    /// `node::ros2_bridge`).
    Ros2,
}

impl Role {
    /// Every role, in declaration order.
    pub const ALL: [Role; 10] = [
        Self::Driver,
        Self::Avoid,
        Self::Compass,
        Self::Mapnavi,
        Self::Composer,
        Self::Module,
        Self::Recorder,
        Self::Foxglove,
        Self::Bridge,
        Self::Ros2,
    ];

    /// The role's code in status frames and notices. The codes are part of the frames'
    /// meaning (the Python kit writes [`USER_MODULE_ROLE`] too), so they never change.
    pub const fn code(self) -> u8 {
        match self {
            Self::Driver => 0,
            Self::Avoid => 1,
            Self::Compass => 2,
            Self::Mapnavi => 3,
            Self::Composer => 4,
            Self::Recorder => 5,
            Self::Foxglove => 6,
            Self::Bridge => 7,
            Self::Ros2 => 8,
            Self::Module => USER_MODULE_ROLE,
        }
    }

    /// The role with `code`.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.code() == code)
    }

    /// The role's name, as the launch file and the command line write it.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Driver => "driver",
            Self::Avoid => "avoid",
            Self::Compass => "compass",
            Self::Mapnavi => "mapnavi",
            Self::Composer => "composer",
            Self::Module => "module",
            Self::Recorder => "recorder",
            Self::Foxglove => "foxglove",
            Self::Bridge => "bridge",
            Self::Ros2 => "ros2",
        }
    }

    /// The slot of a built-in module's role (Avoid, Compass, MapNavi); `None` for the others,
    /// [`Role::Module`] included, whose slot a launch entry or `--slot` gives.
    pub const fn builtin_module(self) -> Option<ModuleId> {
        match self {
            Self::Avoid => Some(ModuleId::AVOID),
            Self::Compass => Some(ModuleId::COMPASS),
            Self::Mapnavi => Some(ModuleId::MAPNAVI),
            Self::Driver
            | Self::Composer
            | Self::Module
            | Self::Recorder
            | Self::Foxglove
            | Self::Bridge
            | Self::Ros2 => None,
        }
    }

    /// Whether a run has exactly one process of this role (the driver, the composer and the
    /// observers); of the module roles it has one per slot, of bridges one per host.
    pub const fn is_single(self) -> bool {
        matches!(
            self,
            Self::Driver | Self::Composer | Self::Recorder | Self::Foxglove | Self::Ros2
        )
    }

    /// How a record names a process of this role; `module` is the slot of a module process
    /// ([`Role::Module`]'s; the built-ins' carry their own, [`Role::builtin_module`]).
    pub const fn process_role(self, module: u8) -> ProcessRole {
        match self {
            Self::Driver => ProcessRole::Driver,
            Self::Composer => ProcessRole::Composer,
            Self::Recorder => ProcessRole::Recorder,
            Self::Foxglove => ProcessRole::Foxglove,
            Self::Bridge => ProcessRole::Bridge,
            Self::Ros2 => ProcessRole::Ros2,
            Self::Avoid | Self::Compass | Self::Mapnavi | Self::Module => {
                ProcessRole::Module(module)
            }
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn every_role_has_its_code_name_and_slot_once() {
        // The codes of status frames and notices, fixed.
        let codes: Vec<u8> = Role::ALL.iter().map(|r| r.code()).collect();
        assert_eq!(codes, [0, 1, 2, 3, 4, USER_MODULE_ROLE, 5, 6, 7, 8]);
        for role in Role::ALL {
            assert_eq!(Role::from_code(role.code()), Some(role));
            assert_eq!(role.to_string(), role.as_str());
        }
        assert_eq!(Role::from_code(9), None);
        assert_eq!(Role::from_code(0xFF), None);
        // ALL lists every variant (clap's list is the declaration's).
        assert_eq!(Role::value_variants(), Role::ALL);
        let slots: Vec<_> = Role::ALL
            .iter()
            .filter_map(|r| r.builtin_module())
            .collect();
        assert_eq!(
            slots,
            [ModuleId::AVOID, ModuleId::COMPASS, ModuleId::MAPNAVI]
        );
    }

    #[test]
    fn the_launch_file_and_the_command_line_spell_a_role_alike() {
        #[derive(Deserialize)]
        struct Entry {
            role: Role,
        }
        for role in Role::ALL {
            let entry: Entry = toml::from_str(&format!("role = \"{}\"", role.as_str())).unwrap();
            assert_eq!(entry.role, role);
            assert_eq!(Role::from_str(role.as_str(), false), Ok(role));
            let value = role.to_possible_value().unwrap();
            assert_eq!(value.get_name(), role.as_str());
        }
        let refused = toml::from_str::<Entry>("role = \"planner\"").err().unwrap();
        assert!(
            refused.to_string().contains(
                "unknown variant `planner`, expected one of `driver`, `avoid`, `compass`, \
                 `mapnavi`, `composer`, `module`, `recorder`, `foxglove`, `bridge`, `ros2`"
            ),
            "{refused}"
        );
    }

    #[test]
    fn records_name_every_role_through_one_conversion() {
        let cases = [
            (Role::Driver, 0xFF, ProcessRole::Driver),
            (Role::Avoid, 0, ProcessRole::Module(0)),
            (Role::Compass, 1, ProcessRole::Module(1)),
            (Role::Mapnavi, 2, ProcessRole::Module(2)),
            (Role::Composer, 0xFF, ProcessRole::Composer),
            (Role::Module, 5, ProcessRole::Module(5)),
            (Role::Recorder, 0xFF, ProcessRole::Recorder),
            (Role::Foxglove, 0xFF, ProcessRole::Foxglove),
            (Role::Bridge, 0xFF, ProcessRole::Bridge),
            (Role::Ros2, 0xFF, ProcessRole::Ros2),
        ];
        for (role, module, expected) in cases {
            assert_eq!(role.process_role(module), expected, "{role}");
        }
    }
}
