//! The module registry: which module names a program knows, and how each is built from a
//! scenario. The in-process engine and the module process of a process run (`pfnav node module`)
//! build their modules through the same registry from the same scenario, which is what keeps a
//! lockstep process run identical to the engine's.
//!
//! A new Rust module is one file (its [`Behaviour`] and a [`Constructor`]) plus one registry
//! entry in the program that runs it (`pfnav::cli::main_with`), and the scenario that names it
//! (`[[mission.modules]]`, with its slot and its own `params`); a launch description needs no
//! entry for it (the supervisor starts a process for each module the scenario names), but may
//! give one to pin it or set its staleness policy.
//!
//! ```
//! use mission::registry::Registry;
//!
//! let scenario = map::scenario::load("small").unwrap();
//! let modules = Registry::builtin().build_all(&scenario).unwrap();
//! let slots: Vec<u8> = modules.iter().map(|m| m.id().0).collect();
//! assert_eq!(slots, [0, 1, 2]);
//! ```

use map::params::ModuleDecl;
use map::scenario::Scenario;
use modules::{Avoid, Behaviour, Compass, MapNavi};
use std::fmt;

/// What a constructor is given: the scenario (its `[modules.*]` parameters, its robot) and the
/// module's own declaration (its slot and `params`).
#[derive(Clone, Copy, Debug)]
pub struct ModuleContext<'a> {
    /// The scenario of the run.
    pub scenario: &'a Scenario,
    /// The module as the scenario declares it.
    pub decl: &'a ModuleDecl,
}

/// Builds a module; `Err` says what is wrong with its parameters (the registry adds where).
pub type Constructor = fn(&ModuleContext<'_>) -> Result<Box<dyn Behaviour>, String>;

/// Module names and their constructors.
#[derive(Clone)]
pub struct Registry {
    entries: Vec<(&'static str, Constructor)>,
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Registry")
            .field("names", &self.names())
            .finish()
    }
}

impl Default for Registry {
    fn default() -> Self {
        Self::builtin()
    }
}

/// Why a scenario's modules could not be built. Each names the scenario file, and the line and
/// column of the module's name where the file declares it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RegistryError {
    /// The scenario names a module this program does not know.
    #[error(
        "{origin}: {}unknown module {name:?}: this program knows {known}",
        located(*.at)
    )]
    Unknown {
        /// The scenario.
        origin: String,
        /// Line and column of the name.
        at: Option<(usize, usize)>,
        /// The name.
        name: String,
        /// The names the registry knows, comma-separated.
        known: String,
    },
    /// The module's constructor refused its parameters, or built a module for another slot.
    #[error("{origin}: {}module {name:?}: {message}", located(*.at))]
    Refused {
        /// The scenario.
        origin: String,
        /// Line and column of the name.
        at: Option<(usize, usize)>,
        /// The name.
        name: String,
        /// What is wrong.
        message: String,
    },
}

fn located(at: Option<(usize, usize)>) -> String {
    at.map(|(line, column)| format!("line {line}, column {column}: "))
        .unwrap_or_default()
}

fn no_params(ctx: &ModuleContext<'_>) -> Result<(), String> {
    match ctx.decl.params.keys().next() {
        None => Ok(()),
        Some(key) => Err(format!(
            "unknown parameter {key:?}: a built-in module's parameters are set in \
             [modules.{}]",
            ctx.decl.name
        )),
    }
}

fn avoid(ctx: &ModuleContext<'_>) -> Result<Box<dyn Behaviour>, String> {
    no_params(ctx)?;
    Ok(Box::new(Avoid::new(ctx.scenario.params.modules.avoid)))
}

fn compass(ctx: &ModuleContext<'_>) -> Result<Box<dyn Behaviour>, String> {
    no_params(ctx)?;
    Ok(Box::new(Compass::new(ctx.scenario.params.modules.compass)))
}

fn mapnavi(ctx: &ModuleContext<'_>) -> Result<Box<dyn Behaviour>, String> {
    no_params(ctx)?;
    Ok(Box::new(MapNavi::new(ctx.scenario.params.modules.mapnavi)))
}

impl Registry {
    /// The built-in modules: `avoid`, `compass`, `mapnavi`, from the scenario's
    /// `[modules.avoid]`, `[modules.compass]` and `[modules.mapnavi]`.
    pub fn builtin() -> Self {
        Self {
            entries: vec![
                ("avoid", avoid as Constructor),
                ("compass", compass),
                ("mapnavi", mapnavi),
            ],
        }
    }

    /// This registry with `name` built by `constructor` (replacing an entry of that name).
    pub fn with(mut self, name: &'static str, constructor: Constructor) -> Self {
        self.entries.retain(|(n, _)| *n != name);
        self.entries.push((name, constructor));
        self
    }

    /// The names known, in registration order.
    pub fn names(&self) -> Vec<&'static str> {
        self.entries.iter().map(|(n, _)| *n).collect()
    }

    /// Builds the module `decl` of `scenario`. Refused when the name is unknown, its constructor
    /// refuses, or the module it builds says another slot than the declared one.
    pub fn build(
        &self,
        scenario: &Scenario,
        decl: &ModuleDecl,
    ) -> Result<Box<dyn Behaviour>, RegistryError> {
        let Some((_, constructor)) = self.entries.iter().find(|(n, _)| *n == decl.name) else {
            return Err(RegistryError::Unknown {
                origin: scenario.origin.clone(),
                at: decl.at,
                name: decl.name.clone(),
                known: self.names().join(", "),
            });
        };
        let refused = |message| RegistryError::Refused {
            origin: scenario.origin.clone(),
            at: decl.at,
            name: decl.name.clone(),
            message,
        };
        let module = constructor(&ModuleContext { scenario, decl }).map_err(refused)?;
        if module.id() != decl.slot {
            return Err(refused(format!(
                "its constructor built a module for slot {}, not the declared {}",
                module.id().0,
                decl.slot.0
            )));
        }
        Ok(module)
    }

    /// Every module of `scenario`, in slot order.
    pub fn build_all(&self, scenario: &Scenario) -> Result<Vec<Box<dyn Behaviour>>, RegistryError> {
        scenario
            .module_sets
            .modules
            .iter()
            .map(|decl| self.build(scenario, decl))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_module(extra: &str) -> Scenario {
        let mut source = map::scenario::find_builtin("small")
            .unwrap()
            .source
            .to_owned();
        source.push_str(extra);
        map::scenario::parse(&source, "extra.toml").unwrap()
    }

    const FOURTH: &str = "
[[mission.modules]]
name = \"avoid\"
[[mission.modules]]
name = \"mapnavi\"
[[mission.modules]]
name = \"fourth\"
slot = 4
params = { pull = 2 }
";

    #[test]
    fn an_unknown_name_is_refused_where_the_scenario_declares_it() {
        let scenario = with_module(FOURTH);
        let error = Registry::builtin().build_all(&scenario).unwrap_err();
        let text = error.to_string();
        assert!(
            text.starts_with("extra.toml: line ")
                && text.ends_with(
                    ", column 8: unknown module \"fourth\": this program knows avoid, compass, \
                     mapnavi"
                ),
            "{text}"
        );
    }

    #[derive(Debug)]
    struct Still(frames::ModuleId);

    impl Behaviour for Still {
        fn id(&self) -> frames::ModuleId {
            self.0
        }
        fn step(&mut self, input: &modules::ModuleInput<'_>) -> frames::PotentialFrame {
            let mut frame = frames::PotentialFrame::empty(self.0, input.sensors.grid());
            frame.header.tick = input.sensors.header.tick;
            frame
        }
        fn reset(&mut self) {}
        fn state_code(&self) -> u8 {
            0
        }
        fn state_name(&self) -> &'static str {
            "still"
        }
    }

    #[test]
    fn a_registered_module_is_built_with_its_slot_and_params() {
        let scenario = with_module(FOURTH);
        let registry = Registry::builtin().with("fourth", |ctx| {
            match ctx
                .decl
                .params
                .get("pull")
                .and_then(toml::Value::as_integer)
            {
                Some(2) => Ok(Box::new(Still(ctx.decl.slot))),
                other => Err(format!("pull is {other:?}")),
            }
        });
        let modules = registry.build_all(&scenario).unwrap();
        let slots: Vec<u8> = modules.iter().map(|m| m.id().0).collect();
        assert_eq!(slots, [0, 2, 4]);
        // A constructor's refusal, and a module for another slot, are named at the declaration.
        let refusing = Registry::builtin().with("fourth", |_| Err("no".into()));
        let text = refusing.build_all(&scenario).unwrap_err().to_string();
        assert!(
            text.ends_with(", column 8: module \"fourth\": no"),
            "{text}"
        );
        let elsewhere =
            Registry::builtin().with("fourth", |_| Ok(Box::new(Still(frames::ModuleId(6)))));
        let text = elsewhere.build_all(&scenario).unwrap_err().to_string();
        assert!(
            text.ends_with("its constructor built a module for slot 6, not the declared 4"),
            "{text}"
        );
    }
}
