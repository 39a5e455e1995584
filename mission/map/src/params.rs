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
        toml::Value::Float(x) => crate::bounds::number(*x),
        toml::Value::Array(items) => {
            let items: Vec<String> = items.iter().map(value_text).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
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
