//! [`NodeArgs`]: the arguments of every role, declared once. The struct's clap attributes parse
//! the command line; the same declaration writes it back ([`NodeArgs::to_args`]: each field's
//! flag as clap names it, from clap's own `Command`) and describes it for the Python kit
//! ([`NodeArgs::flags`]: `pfnav gen python-args`), so a flag cannot be parsed by one and
//! forgotten by another.

use super::Mode;
use super::bridge::{self, TopicArg};
use super::composer::{Compose, DEFAULT_COMPOSE_DEADLINE_MS, ModulePolicyArg};
use super::driver_ros2::{Heading, Robot};
use crate::role::Role;
use mission::engine::RunMethod;
use std::ffi::OsString;
use std::path::PathBuf;

/// The help heading of the run's arguments. They are always written, even at their defaults:
/// a launch entry's `command` (a module program of the user's own) is given them after its own
/// arguments, and it may parse them with defaults of its own. Every other flag is written only
/// when it differs from its default.
pub const RUN_ARGUMENTS: &str = "Run";

/// What a flag's value is, for a parser in another language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueKind {
    /// A whole number.
    Integer,
    /// Text.
    Text,
    /// No value: the flag is given or not.
    Switch,
}

/// One flag of a command line, as [`NodeArgs::flags`] describes it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FlagSpec {
    /// Its name without the dashes (`run-id`).
    pub long: String,
    /// Its value's kind.
    pub kind: ValueKind,
    /// Whether it may be given more than once, each value kept (in order).
    pub repeated: bool,
    /// Its default value as text, if it has one (a repeated flag's default is none at all).
    pub default: Option<String>,
    /// Whether it must be given.
    pub required: bool,
    /// The only values it takes, if clap knows them.
    pub choices: Vec<String>,
    /// Its help line.
    pub help: String,
}

/// A field of a struct declared with [`command_line!`], as the flags that give it.
pub trait Flags: PartialEq {
    /// Pushes onto `out` the flags that give `self`, the field `id` of `command`: nothing when
    /// it is `default`, unless it is one of the [`RUN_ARGUMENTS`]. A positional argument is left
    /// to the caller.
    fn write(&self, default: &Self, id: &str, command: &clap::Command, out: &mut Vec<OsString>);
    /// Pushes onto `out` the description of its flags.
    fn describe(id: &str, command: &clap::Command, out: &mut Vec<FlagSpec>);
}

/// A value given by one flag, as its text on the command line.
pub trait FlagText: PartialEq {
    /// What the value is.
    const KIND: ValueKind;
    /// Its text, as clap parses it back.
    fn text(&self) -> OsString;
}

macro_rules! display_text {
    ($kind:ident: $($t:ty),*) => {
        $(impl FlagText for $t {
            const KIND: ValueKind = ValueKind::$kind;
            fn text(&self) -> OsString {
                self.to_string().into()
            }
        })*
    };
}

display_text!(Integer: u8, u32, u64, i32, usize);
display_text!(Text: String, ModulePolicyArg, TopicArg);

macro_rules! value_enum_text {
    ($($t:ty),*) => {
        $(impl FlagText for $t {
            const KIND: ValueKind = ValueKind::Text;
            fn text(&self) -> OsString {
                value_name(*self).into()
            }
        })*
    };
}

value_enum_text!(Role, Mode, Compose, Robot, Heading);

impl FlagText for RunMethod {
    const KIND: ValueKind = ValueKind::Text;
    fn text(&self) -> OsString {
        self.name().into()
    }
}

impl FlagText for PathBuf {
    const KIND: ValueKind = ValueKind::Text;
    fn text(&self) -> OsString {
        self.as_os_str().to_owned()
    }
}

/// The name clap gives `value` on the command line.
pub(crate) fn value_name(value: impl clap::ValueEnum) -> String {
    value
        .to_possible_value()
        .expect("no value of ours is hidden from the command line")
        .get_name()
        .to_owned()
}

/// The argument `id` of `command`: every field of a [`command_line!`] struct is one.
fn argument<'a>(command: &'a clap::Command, id: &str) -> &'a clap::Arg {
    command
        .get_arguments()
        .find(|a| a.get_id() == id)
        .unwrap_or_else(|| panic!("field {id} is no argument of `{}`", command.get_name()))
}

/// The flag name of `arg` and whether it is a run argument; `None` for a positional one.
fn flag_of(arg: &clap::Arg) -> Option<(String, bool)> {
    let long = arg.get_long()?;
    Some((
        format!("--{long}"),
        arg.get_help_heading() == Some(RUN_ARGUMENTS),
    ))
}

/// The description of `arg`, a flag with a value of `kind`.
fn spec_of(arg: &clap::Arg, kind: ValueKind, repeated: bool) -> Option<FlagSpec> {
    let long = arg.get_long()?.to_owned();
    let default = arg
        .get_default_values()
        .first()
        .filter(|_| kind != ValueKind::Switch && !repeated)
        .map(|v| v.to_string_lossy().into_owned());
    // A repeated flag that takes a list in one value (`--cpus 0,2`) is text.
    let kind = if arg.get_value_delimiter().is_some() {
        ValueKind::Text
    } else {
        kind
    };
    Some(FlagSpec {
        long,
        kind,
        repeated,
        default,
        required: arg.is_required_set(),
        choices: arg
            .get_possible_values()
            .iter()
            .filter(|v| kind != ValueKind::Switch && !v.is_hide_set())
            .map(|v| v.get_name().to_owned())
            .collect(),
        help: arg.get_help().map(ToString::to_string).unwrap_or_default(),
    })
}

impl<T: FlagText> Flags for T {
    fn write(&self, default: &Self, id: &str, command: &clap::Command, out: &mut Vec<OsString>) {
        if let Some((flag, run)) = flag_of(argument(command, id))
            && (run || self != default)
        {
            out.extend([flag.into(), self.text()]);
        }
    }
    fn describe(id: &str, command: &clap::Command, out: &mut Vec<FlagSpec>) {
        out.extend(spec_of(argument(command, id), T::KIND, false));
    }
}

impl<T: FlagText> Flags for Option<T> {
    fn write(&self, default: &Self, id: &str, command: &clap::Command, out: &mut Vec<OsString>) {
        if let (Some((flag, run)), Some(value)) = (flag_of(argument(command, id)), self)
            && (run || self != default)
        {
            out.extend([flag.into(), value.text()]);
        }
    }
    fn describe(id: &str, command: &clap::Command, out: &mut Vec<FlagSpec>) {
        out.extend(spec_of(argument(command, id), T::KIND, false));
    }
}

impl<T: FlagText> Flags for Vec<T> {
    fn write(&self, default: &Self, id: &str, command: &clap::Command, out: &mut Vec<OsString>) {
        let arg = argument(command, id);
        let Some((flag, run)) = flag_of(arg) else {
            return;
        };
        if self.is_empty() || !(run || self != default) {
            return;
        }
        match arg.get_value_delimiter() {
            // One flag with the list.
            Some(delimiter) => {
                let mut list = OsString::new();
                for (i, value) in self.iter().enumerate() {
                    if i > 0 {
                        list.push(delimiter.to_string());
                    }
                    list.push(value.text());
                }
                out.extend([flag.into(), list]);
            }
            None => {
                for value in self {
                    out.extend([flag.clone().into(), value.text()]);
                }
            }
        }
    }
    fn describe(id: &str, command: &clap::Command, out: &mut Vec<FlagSpec>) {
        out.extend(spec_of(argument(command, id), T::KIND, true));
    }
}

impl Flags for bool {
    fn write(&self, default: &Self, id: &str, command: &clap::Command, out: &mut Vec<OsString>) {
        if let Some((flag, run)) = flag_of(argument(command, id))
            && *self
            && (run || self != default)
        {
            out.push(flag.into());
        }
    }
    fn describe(id: &str, command: &clap::Command, out: &mut Vec<FlagSpec>) {
        out.extend(spec_of(argument(command, id), ValueKind::Switch, false));
    }
}

/// Declares a struct of clap arguments (`#[derive(clap::Args)]` among its attributes) and its
/// [`Flags`]: each field written and described under the flag clap gives it, in declaration
/// order. A `#[command(flatten)]` field is a struct declared the same way. Every field is
/// `pub`.
macro_rules! command_line {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty, )*
        }

        impl $crate::node::args::Flags for $name {
            fn write(
                &self,
                default: &Self,
                _id: &str,
                command: &clap::Command,
                out: &mut Vec<std::ffi::OsString>,
            ) {
                $( $crate::node::args::Flags::write(
                    &self.$field, &default.$field, stringify!($field), command, out,
                ); )*
            }
            fn describe(
                _id: &str,
                command: &clap::Command,
                out: &mut Vec<$crate::node::args::FlagSpec>,
            ) {
                $( <$ty as $crate::node::args::Flags>::describe(
                    stringify!($field), command, out,
                ); )*
            }
        }
    };
}

pub(crate) use command_line;

command_line! {
    /// Arguments every role takes. The supervisor and the bench write them with
    /// [`NodeArgs::to_args`], from this one declaration (see the module's doc), and a unit test
    /// parses every field back.
    #[derive(Debug, Clone, PartialEq, clap::Args)]
    pub struct NodeArgs {
        /// The role to play.
        #[arg(value_enum)]
        pub role: Role,
        /// The run's id: every service name and shared-memory file of the run carries it.
        #[arg(long, help_heading = RUN_ARGUMENTS)]
        pub run_id: String,
        /// The scenario, as given to `pfnav run`.
        #[arg(long, help_heading = RUN_ARGUMENTS)]
        pub scenario: String,
        /// Seed of every noise source.
        #[arg(long, default_value_t = 1, help_heading = RUN_ARGUMENTS)]
        pub seed: u64,
        /// Decision-making method (the composer uses it).
        #[arg(long, default_value = "pf", help_heading = RUN_ARGUMENTS)]
        pub method: RunMethod,
        /// Timing mode.
        #[arg(long, value_enum, default_value = "lockstep", help_heading = RUN_ARGUMENTS)]
        pub mode: Mode,
        /// This process's generation: 0 on the first start, +1 on each restart.
        #[arg(long, default_value_t = 0, help_heading = RUN_ARGUMENTS)]
        pub generation: u32,
        /// SCHED_FIFO priority (1-99) in real time; 0 keeps the normal scheduler (always in
        /// lockstep).
        #[arg(long, default_value_t = 0, help_heading = RUN_ARGUMENTS)]
        pub priority: i32,
        /// Real time: CLOCK_MONOTONIC ns of tick 0 (the supervisor's choice, shared by all
        /// roles).
        #[arg(long, default_value_t = 0, help_heading = RUN_ARGUMENTS)]
        pub start_ns: u64,
        /// The wall clock (Unix ns) of tick 0, for a restarted process (0: from the go).
        #[arg(long, default_value_t = 0, help_heading = RUN_ARGUMENTS)]
        pub start_unix_ns: u64,
        /// Modules with a standby: the descriptor of the module's input log (the supervisor's).
        #[arg(long, value_name = "FD")]
        pub input_log_fd: Option<i32>,
        /// Lockstep: how long a waiting process re-checks its input, giving the CPU away on
        /// every round (`sched_yield`), before it blocks, µs; 0 blocks at once. Real time never
        /// spins.
        #[arg(long, default_value_t = 0)]
        pub spin_us: u64,
        /// CPUs to pin this process to.
        #[arg(long, value_delimiter = ',')]
        pub cpus: Vec<usize>,
        /// Module only: the slot of the scenario's module to play (`[[mission.modules]]`).
        #[arg(long)]
        pub slot: Option<u8>,
        /// Composer only: one module's staleness policy, `SLOT:MAX_AGE_TICKS:drop|stop`.
        #[arg(long = "module")]
        pub modules: Vec<ModulePolicyArg>,
        /// Composer, real time: compose each tick on the modules' answers (at the latest at the
        /// deadline), or at the deadline only.
        #[arg(long, value_enum, default_value = "on-answers")]
        pub compose: Compose,
        /// Composer, real time: the deadline after each sensor frame, ms (1-45).
        #[arg(long, default_value_t = DEFAULT_COMPOSE_DEADLINE_MS,
              value_parser = clap::value_parser!(u64).range(1..=45))]
        pub compose_deadline_ms: u64,
        /// Recorder only: record every tick to this file (a restarted recorder appends to it).
        #[arg(long, value_name = "FILE")]
        pub record: Option<PathBuf>,
        /// Foxglove bridge only: the address to serve Foxglove's WebSocket protocol on,
        /// HOST:PORT.
        #[arg(long, value_name = "HOST:PORT")]
        pub foxglove: Option<String>,
        /// Lockstep: how long to wait for an input before counting a fault, ms.
        #[arg(long, default_value_t = 2000)]
        pub timeout_ms: u64,
        /// The bridge between hosts: its run, topics and endpoints.
        #[command(flatten)]
        pub bridge: bridge::BridgeArgs,
        /// Modules: run as the module's hot standby (follow the primary's input log in shadow,
        /// take over when the supervisor promotes this generation); needs `--input-log-fd`.
        #[arg(long, requires = "input_log_fd")]
        pub standby: bool,
        /// Driver only, lockstep: a recorder records the run; never get more than
        /// `driver::RECORDER_WINDOW_TICKS` ahead of what it has written.
        #[arg(long)]
        pub wait_for_recorder: bool,
        /// Driver only: the robot it drives: the simulator (`sim`), or a ROS 2 robot (`ros2`:
        /// its /scan and /odom in the domain of ROS_DOMAIN_ID, /cmd_vel back; real time only).
        #[arg(long, value_enum, default_value = "sim")]
        pub robot: Robot,
        /// Driver of a ROS 2 robot only: where the compass heading comes from, the robot's
        /// /odom (`odom`) or /imu (`imu`).
        #[arg(long, value_enum, default_value = "odom")]
        pub heading: Heading,
        /// Driver of a ROS 2 robot only: a /scan or /pfnav/landmark reading older than this
        /// many ticks is none (a silent scan stops the robot).
        #[arg(long, default_value_t = super::driver_ros2::SCAN_MAX_AGE_TICKS,
              value_parser = clap::value_parser!(u64).range(1..=super::driver_ros2::SCAN_MAX_AGE_LIMIT_TICKS))]
        pub sensor_max_age_ticks: u64,
    }
}

/// `pfnav node`'s arguments as a command of their own: what [`NodeArgs::new`] parses, what
/// writes and describes them (clap's `Command` of it), and what the tests parse back.
#[derive(Debug, clap::Parser)]
#[command(name = "node")]
pub(super) struct NodeCommand {
    #[command(flatten)]
    pub(super) args: NodeArgs,
}

impl NodeArgs {
    /// A process of `role` in run `run_id` on `scenario` with every other argument at its
    /// default: clap's, parsed here, so the defaults are written once, on the fields above.
    pub fn new(role: Role, run_id: &str, scenario: &str) -> Self {
        let argv: [OsString; 4] = [
            "node".into(),
            role.as_str().into(),
            format!("--run-id={run_id}").into(),
            format!("--scenario={scenario}").into(),
        ];
        <NodeCommand as clap::Parser>::try_parse_from(argv)
            .expect("a role, a run id and a scenario are all pfnav node needs")
            .args
    }

    /// The command line of `pfnav node` for these arguments, after `node`: the role, then
    /// [`NodeArgs::to_run_args`].
    pub fn to_args(&self) -> Vec<OsString> {
        let mut args = vec![OsString::from(self.role.as_str())];
        args.extend(self.to_run_args());
        args
    }

    /// The flags of these arguments, without the role: what a launch entry's `command` (a
    /// module program of the user's own) is given after its own arguments. The
    /// [`RUN_ARGUMENTS`] are always written; the others only when they differ from their
    /// default, as the roles that need them take them.
    pub fn to_run_args(&self) -> Vec<OsString> {
        let command = <NodeCommand as clap::CommandFactory>::command();
        let defaults = Self::new(self.role, &self.run_id, &self.scenario);
        let mut args = Vec::new();
        Flags::write(self, &defaults, "", &command, &mut args);
        args
    }

    /// Every flag [`NodeArgs::to_run_args`] may write, in its order: what the Python kit's
    /// module parses (`pfnav gen python-args`).
    pub fn flags() -> Vec<FlagSpec> {
        let command = <NodeCommand as clap::CommandFactory>::command();
        let mut flags = Vec::new();
        <Self as Flags>::describe("", &command, &mut flags);
        flags
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ::composer::{OnStale, StalenessPolicy};
    use frames::ModuleId;

    fn parse(argv: Vec<OsString>) -> NodeArgs {
        let mut full = vec![OsString::from("node")];
        full.extend(argv);
        <NodeCommand as clap::Parser>::try_parse_from(full)
            .unwrap_or_else(|e| panic!("{e}"))
            .args
    }

    /// Every field away from its default, so that a flag `to_args` forgot, or wrote in a form
    /// clap does not read back, changes what parses.
    fn every_field_set() -> NodeArgs {
        NodeArgs {
            role: Role::Module,
            run_id: "r42".into(),
            scenario: "mission/map/scenarios/x y.toml".into(),
            seed: 7,
            method: RunMethod::PmfOr,
            mode: Mode::Realtime,
            generation: 3,
            start_ns: 11,
            start_unix_ns: 13,
            cpus: vec![0, 2],
            priority: 70,
            slot: Some(5),
            modules: vec![
                ModulePolicyArg {
                    module: ModuleId::AVOID,
                    policy: StalenessPolicy {
                        max_age_ticks: 2,
                        on_stale: OnStale::Stop,
                    },
                },
                ModulePolicyArg {
                    module: ModuleId(5),
                    policy: StalenessPolicy {
                        max_age_ticks: 4,
                        on_stale: OnStale::Drop,
                    },
                },
            ],
            record: Some("/tmp/run 1.pfrec".into()),
            wait_for_recorder: true,
            foxglove: Some("127.0.0.1:8765".into()),
            compose: Compose::FixedOffset,
            compose_deadline_ms: 25,
            robot: Robot::Ros2,
            heading: Heading::Imu,
            sensor_max_age_ticks: 6,
            standby: true,
            input_log_fd: Some(9),
            timeout_ms: 500,
            spin_us: 200,
            bridge: bridge::BridgeArgs {
                bridge_run: Some("demo".into()),
                exports: vec![TopicArg(ipc::Topic::Control), TopicArg(ipc::Topic::Sensors)],
                imports: vec![TopicArg(ipc::Topic::Potential(ModuleId(2)))],
                listen: vec!["tcp/127.0.0.1:7447".into()],
                connect: vec!["tcp/10.0.0.2:7447".into(), "tcp/10.0.0.3:7447".into()],
                no_scouting: true,
            },
        }
    }

    #[test]
    fn to_args_parses_back_to_the_same_arguments_with_every_field_set() {
        let args = every_field_set();
        let defaults = NodeArgs::new(Role::Driver, "other", "other");
        // The fixture really sets every field: each differs from its default.
        let NodeArgs {
            role,
            run_id,
            scenario,
            seed,
            method,
            mode,
            generation,
            start_ns,
            start_unix_ns,
            cpus,
            priority,
            slot,
            modules,
            record,
            wait_for_recorder,
            foxglove,
            compose,
            compose_deadline_ms,
            robot,
            heading,
            sensor_max_age_ticks,
            standby,
            input_log_fd,
            timeout_ms,
            spin_us,
            bridge,
        } = &args;
        let differs = [
            *role != defaults.role,
            *run_id != defaults.run_id,
            *scenario != defaults.scenario,
            *seed != defaults.seed,
            *method != defaults.method,
            *mode != defaults.mode,
            *generation != defaults.generation,
            *start_ns != defaults.start_ns,
            *start_unix_ns != defaults.start_unix_ns,
            *cpus != defaults.cpus,
            *priority != defaults.priority,
            *slot != defaults.slot,
            *modules != defaults.modules,
            *record != defaults.record,
            *wait_for_recorder != defaults.wait_for_recorder,
            *foxglove != defaults.foxglove,
            *compose != defaults.compose,
            *compose_deadline_ms != defaults.compose_deadline_ms,
            *robot != defaults.robot,
            *heading != defaults.heading,
            *sensor_max_age_ticks != defaults.sensor_max_age_ticks,
            *standby != defaults.standby,
            *input_log_fd != defaults.input_log_fd,
            *timeout_ms != defaults.timeout_ms,
            *spin_us != defaults.spin_us,
            *bridge != defaults.bridge,
        ];
        // Every field of the bridge's part, likewise.
        let bridge::BridgeArgs {
            bridge_run,
            exports,
            imports,
            listen,
            connect,
            no_scouting,
        } = bridge;
        let none = bridge::BridgeArgs::default();
        assert!(
            [
                *bridge_run != none.bridge_run,
                *exports != none.exports,
                *imports != none.imports,
                *listen != none.listen,
                *connect != none.connect,
                *no_scouting != none.no_scouting,
            ]
            .iter()
            .all(|d| *d)
        );
        assert!(differs.iter().all(|d| *d), "{differs:?}");
        assert_eq!(parse(args.to_args()), args);
        // Without the role, the flags are what a launch `command` is given.
        assert_eq!(args.to_args()[1..], args.to_run_args()[..]);
        // One list in one flag, the other lists one flag per value.
        let text: Vec<String> = args
            .to_run_args()
            .iter()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        let after = |flag: &str| -> Vec<&str> {
            text.windows(2)
                .filter(|w| w[0] == flag)
                .map(|w| w[1].as_str())
                .collect()
        };
        assert_eq!(after("--cpus"), ["0,2"]);
        assert_eq!(after("--module"), ["0:2:stop", "5:4:drop"]);
    }

    #[test]
    fn a_launch_entry_and_the_command_line_spell_compose_alike() {
        #[derive(serde::Deserialize)]
        struct Entry {
            compose: Compose,
        }
        for compose in <Compose as clap::ValueEnum>::value_variants() {
            let name = value_name(*compose);
            let entry: Entry = toml::from_str(&format!("compose = \"{name}\"")).unwrap();
            assert_eq!(entry.compose, *compose, "{name}");
        }
    }

    #[test]
    fn defaults_parse_back_and_the_run_arguments_are_always_written() {
        for role in Role::ALL {
            let args = NodeArgs::new(role, "r1", "corridor");
            assert_eq!(args.role, role);
            assert_eq!(parse(args.to_args()), args);
            let written: Vec<String> = args
                .to_run_args()
                .iter()
                .map(|a| a.to_string_lossy().into_owned())
                .filter(|a| a.starts_with("--"))
                .collect();
            assert_eq!(
                written,
                [
                    "--run-id",
                    "--scenario",
                    "--seed",
                    "--method",
                    "--mode",
                    "--generation",
                    "--priority",
                    "--start-ns",
                    "--start-unix-ns"
                ]
            );
        }
    }

    #[test]
    fn the_flags_described_are_the_flags_written_with_their_kinds_and_defaults() {
        let flags = NodeArgs::flags();
        // With every field set, every flag is written: once, or once per value in a row.
        let mut written: Vec<String> = every_field_set()
            .to_run_args()
            .iter()
            .map(|a| a.to_string_lossy().into_owned())
            .filter(|a| a.starts_with("--"))
            .collect();
        written.dedup();
        let described: Vec<String> = flags.iter().map(|f| format!("--{}", f.long)).collect();
        assert_eq!(described, written, "every flag, in the order written");
        let by_name = |long: &str| flags.iter().find(|f| f.long == long).unwrap();
        let run_id = by_name("run-id");
        assert!(run_id.required && run_id.kind == ValueKind::Text);
        let seed = by_name("seed");
        assert_eq!(
            (seed.kind, seed.default.as_deref(), seed.required),
            (ValueKind::Integer, Some("1"), false)
        );
        assert_eq!(by_name("mode").choices, ["lockstep", "realtime"]);
        assert_eq!(by_name("slot").default, None);
        let cpus = by_name("cpus");
        assert_eq!((cpus.kind, cpus.repeated), (ValueKind::Text, true));
        assert_eq!(by_name("standby").kind, ValueKind::Switch);
        assert!(by_name("export").repeated);
        assert!(
            seed.help.starts_with("Seed of every noise source"),
            "{}",
            seed.help
        );
    }
}
