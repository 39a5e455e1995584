//! The parameters of a run: the behaviour modules' and the composer's configuration, as a
//! scenario's `[modules.avoid]`, `[modules.compass]`, `[modules.mapnavi]` and `[composer]`
//! sections give them. Every key is optional and defaults to the compiled-in value, so a
//! scenario that sets none runs exactly as before; an unknown key is refused with the known ones.
//!
//! ```toml
//! [modules.avoid]          # modules::AvoidConfig: distances _cm, angles _rad, ticks _ticks, ...
//! reaction_cm = 50
//! stop_margin_cm = 4
//! [modules.compass]        # modules::CompassConfig: pf_fall_off, tf_cm (values at 0°, 45°, ... 180°)
//! [modules.mapnavi]        # modules::MapNaviConfig: pf_fall_off, tf_cm, arrival_tf_scale, ...
//! [modules.mapnavi.heading] # modules::HeadingParams: compass_sd_deg (0: off), wheel_slip_sd, ...
//! [composer]               # composer::ComposerParams
//! lambda = 20              # BADD's exponent (unused with --method pf-mom)
//! k_v = 0.5                # 1/s: cm/s of speed per cm of safe distance φ
//! k_omega = 1.5            # 1/s: rad/s of turn per rad of θ
//! max_speed_cm_s = 30      # default: the robot's robot.max_speed_cm_s, and at most that
//! max_turn_rad_s = 2       # default: the robot's robot.max_turn_rad_s, and at most that
//! mean = "linear"          # or "circular"
//! ```
//!
//! Each section *is* the module's own configuration struct (serde, `deny_unknown_fields`), so a
//! field is written once, in its module, and the file's keys are its field names. Those end in
//! their unit, which is how [`crate::bounds::check_parameters`] finds each one's bound without a
//! second list of fields; the module's own `validate` adds the rules between fields (Avoid's
//! Rotate must begin beyond its stop margin, ...). The map crate reads these structs as it reads
//! the robot's (`driver_sim::RobotConfig`): it knows no module's behaviour, only the shape of
//! its configuration.
//!
//! Parameters live in the scenario, not in the launch description, so that every mode reads the
//! same values from the same file: the in-process engine, every process of a process run (each
//! loads the scenario), the experiment runner, and a record, whose header keeps the scenario's
//! text and the composer configuration built from it.

use composer::ComposerParams;
use driver_sim::RobotConfig;
use frames::{MAX_MODULES, ModuleId, ModuleMask};
use modules::{AvoidConfig, CompassConfig, MapNaviConfig};
use serde::{Deserialize, Serialize};

/// The `[modules.*]` sections.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModuleParams {
    /// `[modules.avoid]`.
    pub avoid: AvoidConfig,
    /// `[modules.compass]`.
    pub compass: CompassConfig,
    /// `[modules.mapnavi]`.
    pub mapnavi: MapNaviConfig,
}

/// Every parameter of a run, checked ([`crate::bounds::check_parameters`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Parameters {
    /// The modules' configurations.
    pub modules: ModuleParams,
    /// The composer's numbers (the method is the run's choice).
    pub composer: ComposerParams,
}

/// One parameter as a run uses it, for `pfnav map check` and `pfnav run --dry-run`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Setting {
    /// Its section: `modules.avoid`, `modules.compass`, `modules.mapnavi` or `composer`.
    pub section: &'static str,
    /// Its key in the section.
    pub key: String,
    /// The value in force ([`value_text`] writes it as a scenario file would).
    pub value: toml::Value,
    /// The default, when the value in force is not it.
    pub default: Option<toml::Value>,
}

/// The section names, in the order they are shown.
pub const SECTIONS: [&str; 4] = [
    "modules.avoid",
    "modules.compass",
    "modules.mapnavi",
    "composer",
];

impl Parameters {
    /// Each section as a TOML table of its keys, in [`SECTIONS`] order, the composer's limits
    /// filled in from `robot` (what a run with that robot composes with).
    pub fn tables(&self, robot: &RobotConfig) -> [(&'static str, toml::Table); 4] {
        let composer = self
            .composer
            .resolved(robot.max_speed_cm_s, robot.max_turn_rad_s);
        [
            (SECTIONS[0], table_of(&self.modules.avoid)),
            (SECTIONS[1], table_of(&self.modules.compass)),
            (SECTIONS[2], table_of(&self.modules.mapnavi)),
            (SECTIONS[3], table_of(&composer)),
        ]
    }

    /// Every parameter in force for `robot`, section by section, each marked with its default
    /// when it is not that.
    pub fn settings(&self, robot: &RobotConfig) -> Vec<Setting> {
        let defaults = Self::default().tables(robot);
        let mut settings = Vec::new();
        for ((section, table), (_, default)) in self.tables(robot).into_iter().zip(defaults) {
            for (key, value) in &table {
                // Nested tables (MapNavi's mission state codes) are not parameters.
                if value.is_table() {
                    continue;
                }
                let default = default.get(key).filter(|d| *d != value).cloned();
                settings.push(Setting {
                    section,
                    key: key.clone(),
                    value: value.clone(),
                    default,
                });
            }
        }
        settings
    }
}

/// `settings` as a scenario file would write them, section by section, indented by two spaces;
/// a value that is not the default is marked `*` and followed by its default:
///
/// ```text
///   [modules.avoid]
///     pass_tolerance_cm = 2
///   * reaction_cm = 40  # default 60
/// ```
///
/// Keys come in alphabetical order within a section.
pub fn settings_text(settings: &[Setting]) -> String {
    let mut out = String::new();
    let mut section = "";
    for setting in settings {
        if setting.section != section {
            section = setting.section;
            out.push_str(&format!("  [{section}]\n"));
        }
        let value = value_text(&setting.value);
        match &setting.default {
            None => out.push_str(&format!("    {} = {value}\n", setting.key)),
            Some(default) => out.push_str(&format!(
                "  * {} = {value}  # default {}\n",
                setting.key,
                value_text(default)
            )),
        }
    }
    out
}

/// A configuration as a TOML table. Anything read from TOML serialises back (its integers are
/// TOML's, within i64); a value that would not is shown as an empty table.
fn table_of<T: Serialize>(config: &T) -> toml::Table {
    toml::Table::try_from(config).unwrap_or_default()
}

/// A value as a scenario file writes it: `20`, `0.5`, `[1, 0.5, 0.2, 0, 0]`, `"linear"`.
pub fn value_text(value: &toml::Value) -> String {
    match value {
        toml::Value::Float(x) => crate::format::number(*x),
        toml::Value::Array(items) => {
            let items: Vec<String> = items.iter().map(value_text).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

/// The mission states' keys in `[mission.active]`, in the order of their frame codes (1-5:
/// Arrival, Next LM, Found, Lost, Goal; `mission::MissionState::code`).
pub const STATE_KEYS: [&str; 5] = ["arrival", "next_lm", "found", "lost", "goal"];

/// The states (their [`STATE_KEYS`]) in which the robot drives forward, where the fail-safe
/// module (Avoid) must be active: in Arrival MapNavi turns the robot on the spot (its TF is 0
/// there) and in Goal it stops. `launch::MOVING_STATES` is the same rule (a test checks it).
pub const MOVING_STATE_KEYS: [&str; 3] = ["next_lm", "found", "lost"];

/// The built-in modules and their fixed slots (`frames::ModuleId::BUILT_IN`).
pub const BUILT_IN_MODULES: [(&str, ModuleId); 3] = [
    ("avoid", ModuleId::AVOID),
    ("compass", ModuleId::COMPASS),
    ("mapnavi", ModuleId::MAPNAVI),
];

/// The paper's active set of each state, in [`STATE_KEYS`] order (Fig. 9): Arrival and Goal
/// MapNavi alone, Next LM and Lost all three, Found Avoid and MapNavi.
pub const PAPER_ACTIVE_SETS: [ModuleMask; 5] = {
    let avoid = ModuleId::AVOID.bit();
    let compass = ModuleId::COMPASS.bit();
    let mapnavi = ModuleId::MAPNAVI.bit();
    [
        ModuleMask(mapnavi),
        ModuleMask(avoid | compass | mapnavi),
        ModuleMask(avoid | mapnavi),
        ModuleMask(avoid | compass | mapnavi),
        ModuleMask(mapnavi),
    ]
};

/// Longest module name: it is the default process name of its module in a process run.
pub const MODULE_NAME_LEN: usize = 24;

/// One module of a run, as `[[mission.modules]]` declares it.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleDecl {
    /// Its name: a built-in (`avoid`, `compass`, `mapnavi`) or one a registry knows.
    pub name: String,
    /// Its slot: its bit in the active sets, its topic, and its SA layer (lower slots are
    /// higher layers). The built-in modules keep theirs (0, 1, 2); others take 3-31.
    pub slot: ModuleId,
    /// Its own parameters, for a module of the user's own: its `[modules.<name>]` section, or
    /// (the same, inline) `params = { ... }` in its entry; the built-in modules take theirs from
    /// `[modules.avoid]`, ... (always empty for them). Every number whose key ends in a unit
    /// (`_cm`, `_rad`, ...) is within that unit's bound ([`crate::bounds`]); the module's own
    /// constructor may bound them more.
    pub params: toml::Table,
    /// Played by a program of its own (`external = true`: Python, or any program a launch
    /// description's `command` names), not built by a registry: the in-process engine cannot
    /// run it, a process run starts the launch's process for its slot. Never a built-in module.
    pub external: bool,
    /// 1-based line and column of its name in the scenario file (none for the default set).
    pub at: Option<(usize, usize)>,
}

/// The `[mission]` section: the modules of a run and the active set of each mission state
/// (Fig. 9 for PF and PMF; under SA the same sets are stacked as layers by slot, Fig. 10).
/// Without the section, the paper's sets ([`ModuleSets::paper`]).
///
/// ```toml
/// [[mission.modules]]           # every module of the run; without any, the three built-ins
/// name = "avoid"                # built-in: slot 0 (1 compass, 2 mapnavi), parameters in
/// [[mission.modules]]           # [modules.avoid] ...
/// name = "mapnavi"
/// [[mission.modules]]
/// name = "centring"             # a module a registry knows
/// slot = 3                      # 3-31; lower slots are higher SA layers
/// params = { gain = 0.5 }       # its own parameters, handed to its constructor
/// [[mission.modules]]
/// name = "fifth"                # a program of its own (Python, ...): a launch's `command`
/// slot = 4
/// external = true
/// [modules.fifth]               # its parameters as a section (the same as `params`)
/// reach_cm = 70
/// [mission.active]              # a state not given takes the paper's set (of the declared)
/// next_lm = ["avoid", "mapnavi", "centring", "fifth"]
/// ```
///
/// Checked at load: every name declared once with a slot of its own within
/// `frames::MAX_MODULES`, Avoid and MapNavi declared, every name in `[mission.active]` declared,
/// Avoid active in every state in which the robot moves ([`MOVING_STATE_KEYS`]), a module's
/// parameters given once (`params` or `[modules.<name>]`) and bounded by their units. Whether a
/// name that is not built in is known is the registry's question (`mission::registry`), asked
/// by the engine and the process run before anything starts, with the name's line and column;
/// an external module is no registry's: a process run needs a launch process with its
/// `command` in its slot, and the in-process engine refuses it.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleSets {
    /// The modules, in slot order.
    pub modules: Vec<ModuleDecl>,
    /// The active set of each state, in [`STATE_KEYS`] order.
    pub active: [ModuleMask; 5],
}

impl Default for ModuleSets {
    fn default() -> Self {
        Self::paper()
    }
}

impl ModuleSets {
    /// The paper's sets: Arrival and Goal MapNavi alone, Next LM and Lost all three, Found Avoid
    /// and MapNavi (Fig. 9).
    pub fn paper() -> Self {
        Self {
            modules: BUILT_IN_MODULES
                .iter()
                .map(|&(name, slot)| ModuleDecl {
                    name: name.to_owned(),
                    slot,
                    params: toml::Table::new(),
                    external: false,
                    at: None,
                })
                .collect(),
            active: PAPER_ACTIVE_SETS,
        }
    }

    /// Every module's slot.
    pub fn present(&self) -> ModuleMask {
        self.modules
            .iter()
            .fold(ModuleMask::EMPTY, |mask, m| mask.with(m.slot))
    }

    /// The module in `slot`.
    pub fn by_slot(&self, slot: ModuleId) -> Option<&ModuleDecl> {
        self.modules.iter().find(|m| m.slot == slot)
    }

    /// The module named `name`.
    pub fn by_name(&self, name: &str) -> Option<&ModuleDecl> {
        self.modules.iter().find(|m| m.name == name)
    }

    /// The active set of the state with frame code `code` (1-5); empty for any other.
    pub fn active_of_code(&self, code: u8) -> ModuleMask {
        (code as usize)
            .checked_sub(1)
            .and_then(|i| self.active.get(i))
            .copied()
            .unwrap_or(ModuleMask::EMPTY)
    }

    /// The names of the modules in `mask`, in slot order.
    pub fn names(&self, mask: ModuleMask) -> Vec<&str> {
        mask.iter()
            .filter_map(|slot| self.by_slot(slot).map(|m| m.name.as_str()))
            .collect()
    }
}

/// `[mission]` as written.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MissionFile {
    #[serde(default)]
    modules: Option<toml::Spanned<Vec<toml::Spanned<ModuleEntryFile>>>>,
    #[serde(default)]
    active: ActiveFile,
}

/// One `[[mission.modules]]` entry as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModuleEntryFile {
    name: toml::Spanned<String>,
    slot: Option<toml::Spanned<i64>>,
    params: Option<toml::Spanned<toml::Table>>,
    external: Option<toml::Spanned<bool>>,
}

/// `[mission.active]` as written: each state's list of module names.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActiveFile {
    arrival: Option<toml::Spanned<Vec<toml::Spanned<String>>>>,
    next_lm: Option<toml::Spanned<Vec<toml::Spanned<String>>>>,
    found: Option<toml::Spanned<Vec<toml::Spanned<String>>>>,
    lost: Option<toml::Spanned<Vec<toml::Spanned<String>>>>,
    goal: Option<toml::Spanned<Vec<toml::Spanned<String>>>>,
}

/// A refusal of the `[mission]` section: where (a byte offset in the file, when it has one), the
/// dotted key, and what is wrong.
pub(crate) type MissionRefusal = (Option<usize>, String, String);

impl MissionFile {
    /// The section resolved and checked; `at` turns a byte offset into line and column.
    pub(crate) fn resolve(
        self,
        at: impl Fn(usize) -> (usize, usize),
    ) -> Result<ModuleSets, MissionRefusal> {
        let paper = ModuleSets::paper();
        let fail = |offset: Option<usize>, key: &str, message: String| {
            Err((offset, key.to_owned(), format!("{key}: {message}")))
        };
        let modules = match self.modules {
            None => paper.modules.clone(),
            Some(list) => {
                let offset = list.span().start;
                let mut modules: Vec<ModuleDecl> = Vec::new();
                for entry in list.into_inner() {
                    let entry = entry.into_inner();
                    let name_offset = entry.name.span().start;
                    let name = entry.name.into_inner();
                    let key = "mission.modules.name";
                    if let Some(problem) = name_problem(&name) {
                        return fail(Some(name_offset), key, problem);
                    }
                    if modules.iter().any(|m| m.name == name) {
                        return fail(
                            Some(name_offset),
                            key,
                            format!("module {name:?} is declared twice"),
                        );
                    }
                    let built_in = BUILT_IN_MODULES.iter().find(|(n, _)| *n == name);
                    let slot = match (built_in, entry.slot) {
                        (Some(&(_, fixed)), None) => fixed,
                        (Some(&(_, fixed)), Some(slot))
                            if *slot.get_ref() == i64::from(fixed.0) =>
                        {
                            fixed
                        }
                        (Some(&(_, fixed)), Some(slot)) => {
                            return fail(
                                Some(slot.span().start),
                                "mission.modules.slot",
                                format!(
                                    "{name} is built in, in slot {}: its slot cannot be {} (leave \
                                     `slot` out)",
                                    fixed.0,
                                    slot.get_ref()
                                ),
                            );
                        }
                        (None, None) => {
                            return fail(
                                Some(name_offset),
                                "mission.modules.slot",
                                format!(
                                    "module {name:?} needs a `slot`, 3 to {} (0-2 are the \
                                     built-in modules')",
                                    MAX_MODULES - 1
                                ),
                            );
                        }
                        (None, Some(slot)) => {
                            let value = *slot.get_ref();
                            if !(3..MAX_MODULES as i64).contains(&value) {
                                return fail(
                                    Some(slot.span().start),
                                    "mission.modules.slot",
                                    format!(
                                        "slot {value} of module {name:?} is not 3 to {}: a run \
                                         has {MAX_MODULES} module slots and 0-2 are the \
                                         built-in modules'",
                                        MAX_MODULES - 1
                                    ),
                                );
                            }
                            ModuleId(value as u8)
                        }
                    };
                    if let Some(other) = modules.iter().find(|m| m.slot == slot) {
                        return fail(
                            Some(name_offset),
                            "mission.modules.slot",
                            format!(
                                "slot {} of module {name:?} is already module {:?}'s",
                                slot.0, other.name
                            ),
                        );
                    }
                    let params = match entry.params {
                        Some(params) if built_in.is_some() => {
                            return fail(
                                Some(params.span().start),
                                "mission.modules.params",
                                format!(
                                    "{name} is built in: its parameters are set in \
                                     [modules.{name}]"
                                ),
                            );
                        }
                        Some(params) => params.into_inner(),
                        None => toml::Table::new(),
                    };
                    let external = match entry.external {
                        Some(external) if built_in.is_some() && *external.get_ref() => {
                            return fail(
                                Some(external.span().start),
                                "mission.modules.external",
                                format!(
                                    "{name} is built in: a program of your own plays its slot \
                                     through a launch description's process (role = \"module\", \
                                     module = {}, command = [...]), not as an external module",
                                    slot.0
                                ),
                            );
                        }
                        Some(external) => external.into_inner(),
                        None => false,
                    };
                    modules.push(ModuleDecl {
                        name,
                        slot,
                        params,
                        external,
                        at: Some(at(name_offset)),
                    });
                }
                for (needed, why) in [
                    (
                        "avoid",
                        "it is the fail-safe module: without it nothing stops the robot before \
                         a wall",
                    ),
                    (
                        "mapnavi",
                        "it leads the mission: its events drive the states",
                    ),
                ] {
                    if !modules.iter().any(|m| m.name == needed) {
                        return fail(
                            Some(offset),
                            "mission.modules",
                            format!("{needed} is not declared: every run needs it ({why})"),
                        );
                    }
                }
                modules.sort_by_key(|m| m.slot);
                modules
            }
        };
        let lists = [
            self.active.arrival,
            self.active.next_lm,
            self.active.found,
            self.active.lost,
            self.active.goal,
        ];
        let mut active = [ModuleMask::EMPTY; 5];
        let declared = modules
            .iter()
            .fold(ModuleMask::EMPTY, |m, d| m.with(d.slot));
        let names = || {
            modules
                .iter()
                .map(|m| m.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        for (i, list) in lists.into_iter().enumerate() {
            let key = format!("mission.active.{}", STATE_KEYS[i]);
            let Some(list) = list else {
                // The paper's set, of the modules declared.
                active[i] = ModuleMask(paper.active[i].0 & declared.0);
                continue;
            };
            let offset = list.span().start;
            let mut mask = ModuleMask::EMPTY;
            for name in list.into_inner() {
                match modules.iter().find(|m| m.name == *name.get_ref()) {
                    Some(module) => mask = mask.with(module.slot),
                    None => {
                        return fail(
                            Some(name.span().start),
                            &key,
                            format!(
                                "unknown module {:?}: the run's modules are {} (declare others \
                                 in [[mission.modules]])",
                                name.get_ref(),
                                names()
                            ),
                        );
                    }
                }
            }
            if MOVING_STATE_KEYS.contains(&STATE_KEYS[i]) && !mask.contains(ModuleId::AVOID) {
                return fail(
                    Some(offset),
                    &key,
                    "the robot moves in this state, so Avoid, the fail-safe module, must be \
                     active in it"
                        .to_owned(),
                );
            }
            active[i] = mask;
        }
        Ok(ModuleSets { modules, active })
    }
}

/// `[modules.*]` as written: the built-in modules' configurations, and the sections of the
/// modules of the user's own (`[modules.<name>]`, a table handed to the module as it is), each
/// with its name and where that stands in the file. Read key by key so that a built-in's section
/// is refused (unknown key, wrong type) at its place, as a struct of its own would be.
#[derive(Debug, Default)]
pub(crate) struct ModulesFile {
    /// `[modules.avoid]`, `[modules.compass]`, `[modules.mapnavi]`.
    pub(crate) builtin: ModuleParams,
    /// The other sections, in file order.
    own: Vec<(toml::Spanned<String>, toml::Table)>,
}

impl<'de> Deserialize<'de> for ModulesFile {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = ModulesFile;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table of module sections ([modules.avoid], [modules.<name>])")
            }

            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<ModulesFile, A::Error> {
                let mut file = ModulesFile::default();
                while let Some(name) = map.next_key::<toml::Spanned<String>>()? {
                    match name.get_ref().as_str() {
                        "avoid" => file.builtin.avoid = map.next_value()?,
                        "compass" => file.builtin.compass = map.next_value()?,
                        "mapnavi" => file.builtin.mapnavi = map.next_value()?,
                        _ => {
                            let table = map.next_value()?;
                            file.own.push((name, table));
                        }
                    }
                }
                Ok(file)
            }
        }
        deserializer.deserialize_map(Visitor)
    }
}

impl ModulesFile {
    /// Hands each section of a module of the user's own to its declaration in `sets`: refused
    /// for a name `[[mission.modules]]` does not declare, or a module whose entry has `params`
    /// too.
    pub(crate) fn attach(self, sets: &mut ModuleSets) -> Result<(), MissionRefusal> {
        for (name, table) in self.own {
            let offset = name.span().start;
            let name = name.into_inner();
            let key = format!("modules.{name}");
            let Some(decl) = sets.modules.iter_mut().find(|m| m.name == name) else {
                let declared: Vec<&str> = sets
                    .modules
                    .iter()
                    .filter(|m| !BUILT_IN_MODULES.iter().any(|(n, _)| *n == m.name))
                    .map(|m| m.name.as_str())
                    .collect();
                let message = format!(
                    "{key}: no module {name:?} is declared: [modules.NAME] sets the parameters \
                     of avoid, compass, mapnavi{}{} (declare others in [[mission.modules]])",
                    if declared.is_empty() { "" } else { " and " },
                    declared.join(", ")
                );
                return Err((Some(offset), key, message));
            };
            if !decl.params.is_empty() {
                let message = format!(
                    "{key}: module {name:?} has `params` in its [[mission.modules]] entry \
                     already: give its parameters in one place"
                );
                return Err((Some(offset), key, message));
            }
            decl.params = table;
        }
        Ok(())
    }
}

/// What is wrong with a module's name, if anything.
fn name_problem(name: &str) -> Option<String> {
    let starts_with_letter = name.chars().next().is_some_and(|c| c.is_ascii_lowercase());
    if !starts_with_letter
        || name.len() > MODULE_NAME_LEN
        || !name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
    {
        Some(format!(
            "{name:?} is not a module name: a lowercase letter, then lowercase letters, digits \
             and '-', at most {MODULE_NAME_LEN} characters"
        ))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_show_every_key_and_mark_none() {
        let settings = Parameters::default().settings(&RobotConfig::default());
        assert!(settings.iter().all(|s| s.default.is_none()));
        let find = |section: &str, key: &str| {
            settings
                .iter()
                .find(|s| s.section == section && s.key == key)
                .map(|s| value_text(&s.value))
        };
        assert_eq!(find("modules.avoid", "reaction_cm").as_deref(), Some("60"));
        assert_eq!(
            find("modules.compass", "tf_cm").as_deref(),
            Some("[100, 75, 5, 0, 0]")
        );
        assert_eq!(find("modules.mapnavi", "lost_ticks").as_deref(), Some("40"));
        assert_eq!(find("composer", "max_speed_cm_s").as_deref(), Some("30"));
        assert_eq!(find("composer", "mean").as_deref(), Some("\"linear\""));
        assert_eq!(find("modules.mapnavi", "mission_states"), None);
    }

    #[test]
    fn a_changed_value_is_marked_with_its_default() {
        let mut params = Parameters::default();
        params.modules.avoid.reaction_cm = 45.0;
        params.composer.k_v = 0.75;
        let changed: Vec<(String, String, Option<String>)> = params
            .settings(&RobotConfig::default())
            .into_iter()
            .filter(|s| s.default.is_some())
            .map(|s| {
                (
                    format!("{}.{}", s.section, s.key),
                    value_text(&s.value),
                    s.default.as_ref().map(value_text),
                )
            })
            .collect();
        assert_eq!(
            changed,
            [
                (
                    "modules.avoid.reaction_cm".to_owned(),
                    "45".to_owned(),
                    Some("60".to_owned())
                ),
                (
                    "composer.k_v".to_owned(),
                    "0.75".to_owned(),
                    Some("0.5".to_owned())
                ),
            ]
        );
        let text = settings_text(&params.settings(&RobotConfig::default()));
        // Keys in alphabetical order, as TOML tables keep them.
        assert!(
            text.starts_with("  [modules.avoid]\n    align_patience_ticks = 40\n"),
            "{text}"
        );
        assert!(
            text.contains("\n  * reaction_cm = 45  # default 60\n"),
            "{text}"
        );
        assert!(
            text.contains("\n  [composer]\n    k_omega = 1.5\n  * k_v = 0.75  # default 0.5\n"),
            "{text}"
        );
        // What the text shows is a scenario's sections: parsed back, they are the parameters.
        let written: String = text.replace("  * ", "").replace("  # default 60", "");
        let written = written.replace("  # default 0.5", "");
        let back: ModuleParams = toml::from_str(
            &written[..written.find("  [composer]").unwrap()].replace("[modules.", "["),
        )
        .unwrap();
        assert_eq!(back, params.modules);
    }
}
