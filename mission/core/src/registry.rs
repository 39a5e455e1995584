//! The module registry: which module names a program knows, and how each is built from a
//! scenario. The in-process engine and the module process of a process run (`pfnav node module`)
//! build their modules through the same registry from the same scenario, which is what keeps a
//! lockstep process run identical to the engine's.
//!
//! A new Rust module is one file (its [`Behaviour`] and a [`Constructor`]) plus one registry
//! entry in the program that runs it (`pfnav::cli::main_with`), and the scenario that names it
//! (`[[mission.modules]]`, with its slot and its own parameters); a launch description needs no
//! entry for it (the supervisor starts a process for each module the scenario names), but may
//! give one to pin it or set its staleness policy. A module the scenario marks `external` is a
//! program of its own, no registry's: [`Registry::build`] refuses it (the in-process engine
//! cannot run it) and a process run builds only the others ([`Registry::build_internal`]).
//!
//! A constructor reads its parameters with [`ModuleContext::params`] and bounds each number
//! with [`bounded`]; a refusal is a [`ParamError`] naming the key, the value and the bound, to
//! which the registry adds the scenario file, line and column.
//!
//! ```
//! use mission::registry::Registry;
//!
//! let scenario = map::scenario::load("small").unwrap();
//! let modules = Registry::builtin().build_all(&scenario).unwrap();
//! let slots: Vec<u8> = modules.iter().map(|m| m.id().0).collect();
//! assert_eq!(slots, [0, 1, 2]);
//! ```

use map::bounds::Bound;
use map::params::ModuleDecl;
use map::scenario::Scenario;
use modules::{Avoid, Behaviour, Compass, MapNavi};
use std::fmt;

/// What a constructor is given: the scenario (its `[modules.*]` parameters, its robot) and the
/// module's own declaration (its slot and parameters).
#[derive(Clone, Copy, Debug)]
pub struct ModuleContext<'a> {
    /// The scenario of the run.
    pub scenario: &'a Scenario,
    /// The module as the scenario declares it.
    pub decl: &'a ModuleDecl,
}

impl ModuleContext<'_> {
    /// The module's parameters (its `[modules.<name>]` section or `params`) as its configuration
    /// `T`, by serde: a key `T` does not have (with `deny_unknown_fields`) or a value of the
    /// wrong type is a [`ParamError::Shape`].
    pub fn params<T: serde::de::DeserializeOwned>(&self) -> Result<T, ParamError> {
        toml::Value::Table(self.decl.params.clone())
            .try_into()
            .map_err(|error: toml::de::Error| ParamError::Shape {
                message: error.message().trim_end().to_owned(),
            })
    }
}

/// Why a module's parameters are refused: what a [`Constructor`] returns. The registry puts the
/// scenario file, the line and column of the module's name and the module's name in front.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A number outside its bound ([`bounded`]).
    #[error("{key} {}", outside(*value, bound))]
    OutOfBounds {
        /// The parameter's key.
        key: String,
        /// Its value.
        value: f64,
        /// The range it must lie in.
        bound: Bound,
    },
    /// The parameters do not have the module's shape: an unknown key, a value of the wrong type.
    #[error("params: {message}")]
    Shape {
        /// What serde found wrong.
        message: String,
    },
    /// A rule between parameters does not hold, or any other refusal; the message names the
    /// keys.
    #[error("{message}")]
    Invalid {
        /// What is wrong.
        message: String,
    },
}

impl From<String> for ParamError {
    fn from(message: String) -> Self {
        Self::Invalid { message }
    }
}

impl From<&str> for ParamError {
    fn from(message: &str) -> Self {
        Self::Invalid {
            message: message.to_owned(),
        }
    }
}

/// `value` of the parameter `key` if it lies within `bound`, else a [`ParamError::OutOfBounds`]
/// naming the key, the value and the bound (`reach_cm is 900: it must be at most 300 cm`).
pub fn bounded(key: &str, value: f64, bound: Bound) -> Result<f64, ParamError> {
    bound.check(value).map_err(|_| ParamError::OutOfBounds {
        key: key.to_owned(),
        value,
        bound,
    })
}

/// Builds a module; `Err` says what is wrong with its parameters (the registry adds where).
pub type Constructor = fn(&ModuleContext<'_>) -> Result<Box<dyn Behaviour>, ParamError>;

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
        "{origin}: {}unknown module {name:?}: this program knows {known} (a module that is a \
         program of its own is declared with `external = true`)",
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
    /// The module's constructor refused its parameters.
    #[error("{origin}: {}module {name:?}: {problem}", located(*.at))]
    Refused {
        /// The scenario.
        origin: String,
        /// Line and column of the name.
        at: Option<(usize, usize)>,
        /// The name.
        name: String,
        /// What is wrong (boxed: an error stays small on the success path).
        problem: Box<ParamError>,
    },
    /// The module's constructor built a module for another slot than the declared one.
    #[error(
        "{origin}: {}module {name:?}: its constructor built a module for slot {built}, not the \
         declared {declared}",
        located(*.at)
    )]
    WrongSlot {
        /// The scenario.
        origin: String,
        /// Line and column of the name.
        at: Option<(usize, usize)>,
        /// The name.
        name: String,
        /// The slot of the module built.
        built: u8,
        /// The declared slot.
        declared: u8,
    },
    /// The module is external (`external = true`): a program of its own, which only a process
    /// run can start.
    #[error(
        "{origin}: {}module {name:?} is external (a program of its own): the in-process engine \
         cannot run it; run the scenario as a process set (--lockstep, or real time) with a \
         launch description whose process for slot {slot} gives its command",
        located(*.at)
    )]
    External {
        /// The scenario.
        origin: String,
        /// Line and column of the name.
        at: Option<(usize, usize)>,
        /// The name.
        name: String,
        /// Its slot.
        slot: u8,
    },
}

/// What is wrong with `value` against `bound`: `is 900: it must be at most 300 cm`.
fn outside(value: f64, bound: &Bound) -> String {
    bound
        .check(value)
        .err()
        .unwrap_or_else(|| format!("is {}: it must be from {bound}", map::bounds::number(value)))
}

fn located(at: Option<(usize, usize)>) -> String {
    at.map(|(line, column)| format!("line {line}, column {column}: "))
        .unwrap_or_default()
}

fn no_params(ctx: &ModuleContext<'_>) -> Result<(), ParamError> {
    match ctx.decl.params.keys().next() {
        None => Ok(()),
        Some(key) => Err(format!(
            "unknown parameter {key:?}: a built-in module's parameters are set in \
             [modules.{}]",
            ctx.decl.name
        )
        .into()),
    }
}

fn avoid(ctx: &ModuleContext<'_>) -> Result<Box<dyn Behaviour>, ParamError> {
    no_params(ctx)?;
    Ok(Box::new(Avoid::new(ctx.scenario.params.modules.avoid)))
}

fn compass(ctx: &ModuleContext<'_>) -> Result<Box<dyn Behaviour>, ParamError> {
    no_params(ctx)?;
    Ok(Box::new(Compass::new(ctx.scenario.params.modules.compass)))
}

fn mapnavi(ctx: &ModuleContext<'_>) -> Result<Box<dyn Behaviour>, ParamError> {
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

    /// Builds the module `decl` of `scenario`. Refused when it is external, the name is unknown,
    /// its constructor refuses, or the module it builds says another slot than the declared one.
    pub fn build(
        &self,
        scenario: &Scenario,
        decl: &ModuleDecl,
    ) -> Result<Box<dyn Behaviour>, RegistryError> {
        let origin = || scenario.origin.clone();
        let name = || decl.name.clone();
        if decl.external {
            return Err(RegistryError::External {
                origin: origin(),
                at: decl.at,
                name: name(),
                slot: decl.slot.0,
            });
        }
        let Some((_, constructor)) = self.entries.iter().find(|(n, _)| *n == decl.name) else {
            return Err(RegistryError::Unknown {
                origin: origin(),
                at: decl.at,
                name: name(),
                known: self.names().join(", "),
            });
        };
        let module = constructor(&ModuleContext { scenario, decl }).map_err(|problem| {
            RegistryError::Refused {
                origin: origin(),
                at: decl.at,
                name: name(),
                problem: Box::new(problem),
            }
        })?;
        if module.id() != decl.slot {
            return Err(RegistryError::WrongSlot {
                origin: origin(),
                at: decl.at,
                name: name(),
                built: module.id().0,
                declared: decl.slot.0,
            });
        }
        Ok(module)
    }

    /// Every module of `scenario`, in slot order: what the in-process engine runs. Refused if
    /// any is external.
    pub fn build_all(&self, scenario: &Scenario) -> Result<Vec<Box<dyn Behaviour>>, RegistryError> {
        scenario
            .module_sets
            .modules
            .iter()
            .map(|decl| self.build(scenario, decl))
            .collect()
    }

    /// Every module of `scenario` but the external ones, in slot order: what this program's
    /// processes build in a process run (a launch's `command` plays an external one).
    pub fn build_internal(
        &self,
        scenario: &Scenario,
    ) -> Result<Vec<Box<dyn Behaviour>>, RegistryError> {
        scenario
            .module_sets
            .modules
            .iter()
            .filter(|decl| !decl.external)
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
                     mapnavi (a module that is a program of its own is declared with `external = \
                     true`)"
                ),
            "{text}"
        );
    }

    #[test]
    fn an_external_module_is_refused_in_process_and_left_to_its_program_in_a_process_run() {
        let scenario = with_module(&FOURTH.replace("params = { pull = 2 }", "external = true"));
        let registry = Registry::builtin().with("fourth", |ctx| Ok(Box::new(Still(ctx.decl.slot))));
        let text = registry.build_all(&scenario).unwrap_err().to_string();
        assert!(
            text.starts_with("extra.toml: line ")
                && text.ends_with(
                    ", column 8: module \"fourth\" is external (a program of its own): the \
                     in-process engine cannot run it; run the scenario as a process set \
                     (--lockstep, or real time) with a launch description whose process for \
                     slot 4 gives its command"
                ),
            "{text}"
        );
        // A process run builds the others only, known or not to this program.
        let slots: Vec<u8> = Registry::builtin()
            .build_internal(&scenario)
            .unwrap()
            .iter()
            .map(|m| m.id().0)
            .collect();
        assert_eq!(slots, [0, 2]);
    }

    #[derive(serde::Deserialize, Debug, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Pull {
        pull: f64,
    }

    #[test]
    fn parameters_are_read_as_the_modules_configuration_or_refused_by_their_shape() {
        let scenario = with_module(FOURTH);
        let decl = scenario.module_sets.by_name("fourth").unwrap();
        let ctx = ModuleContext {
            scenario: &scenario,
            decl,
        };
        assert_eq!(ctx.params::<Pull>(), Ok(Pull { pull: 2.0 }));
        let wrong = with_module(&FOURTH.replace("pull = 2", "push = 2"));
        let decl = wrong.module_sets.by_name("fourth").unwrap();
        let error = ModuleContext {
            scenario: &wrong,
            decl,
        }
        .params::<Pull>()
        .unwrap_err();
        assert!(
            matches!(&error, ParamError::Shape { message } if message.contains("unknown field `push`")),
            "{error:?}"
        );
        // A bound's refusal names the key, the value and the bound, whichever side is passed.
        let cm = Bound::new(1.0, 300.0, "cm");
        assert_eq!(bounded("reach_cm", 40.0, cm), Ok(40.0));
        assert_eq!(
            bounded("reach_cm", 900.0, cm).unwrap_err().to_string(),
            "reach_cm is 900: it must be at most 300 cm"
        );
        assert_eq!(
            bounded("reach_cm", 0.5, cm).unwrap_err().to_string(),
            "reach_cm is 0.5: it must be at least 1 cm"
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
                other => Err(format!("pull is {other:?}").into()),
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
        // A parameter out of its bound: typed, and the text names the key, value and bound.
        let bounding = Registry::builtin().with("fourth", |ctx| {
            let pull = ctx
                .decl
                .params
                .get("pull")
                .and_then(toml::Value::as_integer)
                .unwrap_or(0) as f64;
            bounded("pull", pull, Bound::new(0.0, 1.0, ""))?;
            Ok(Box::new(Still(ctx.decl.slot)))
        });
        let error = bounding.build_all(&scenario).unwrap_err();
        let RegistryError::Refused {
            problem,
            at: Some(_),
            ..
        } = &error
        else {
            panic!("not a refusal at the module's line: {error:?}");
        };
        assert_eq!(
            **problem,
            ParamError::OutOfBounds {
                key: "pull".into(),
                value: 2.0,
                bound: Bound::new(0.0, 1.0, "")
            }
        );
        let text = error.to_string();
        assert!(
            text.starts_with("extra.toml: line ")
                && text.ends_with(", column 8: module \"fourth\": pull is 2: it must be at most 1"),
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
