//! The pfnav module SDK: everything a behaviour module of one's own needs, from one crate. A
//! plug-in implements [`Behaviour`] (one `step` per sensor tick: a PF and a TF over the
//! direction grid), writes a [`Constructor`] that reads its parameters from the scenario
//! ([`ModuleContext::params`], each number bounded with [`bounded`] and a [`Bound`]), registers
//! it beside the built-in modules ([`Registry::builtin`]`().with(NAME, constructor)`), and makes
//! its program `pfnav` with that registry ([`main_with`]): every subcommand then knows the
//! module (`run --in-process`, `experiment`, and `node module --slot N`, the module's process
//! in a process run: the Rust counterpart of the Python kit's `run_module`). A scenario names it
//! in `[[mission.modules]]` with a slot of 3-31 and its parameters in `[modules.<name>]` (or
//! `params = { ... }`).
//!
//! A refused parameter is a [`ParamError`]; the registry adds the scenario file and the line
//! and column of the module's name: `w.toml: line 30, column 8: module "wall-follow":
//! distance_cm is 900: it must be at most 500 cm`. Keys that end in a unit (`_cm`, `_rad`,
//! `_ticks`, ...) are bounded by that unit when the scenario loads, before any constructor.
//!
//! `examples/wall-follow` is a whole plug-in of one file.
//!
//! # Examples
//!
//! ```
//! use pfnav_sdk::{
//!     Behaviour, Bound, ModuleContext, ModuleId, ModuleInput, ParamError, PotentialFrame,
//!     Registry, RegistryError, bounded, scenario,
//! };
//!
//! /// Wants straight ahead, as much as `gain` says.
//! #[derive(Debug)]
//! struct Ahead {
//!     slot: ModuleId,
//!     gain: f64,
//! }
//!
//! impl Behaviour for Ahead {
//!     fn id(&self) -> ModuleId {
//!         self.slot
//!     }
//!     fn step(&mut self, input: &ModuleInput<'_>) -> PotentialFrame {
//!         let grid = input.sensors.grid();
//!         let mut frame = PotentialFrame::empty(self.slot, grid);
//!         frame.header.tick = input.sensors.header.tick;
//!         frame.pf_mut()[grid.front()] = self.gain;
//!         frame
//!     }
//!     fn reset(&mut self) {}
//!     fn state_code(&self) -> u8 {
//!         0
//!     }
//!     fn state_name(&self) -> &'static str {
//!         "ahead"
//!     }
//! }
//!
//! #[derive(serde::Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct AheadConfig {
//!     gain: f64,
//! }
//!
//! fn ahead(ctx: &ModuleContext<'_>) -> Result<Box<dyn Behaviour>, ParamError> {
//!     let config: AheadConfig = ctx.params()?;
//!     let gain = bounded("gain", config.gain, Bound::new(0.0, 0.5, ""))?;
//!     Ok(Box::new(Ahead { slot: ctx.decl.slot, gain }))
//! }
//!
//! let registry = Registry::builtin().with("ahead", ahead);
//! let source = |gain: &str| {
//!     format!(
//!         "{}\n[[mission.modules]]\nname = \"avoid\"\n[[mission.modules]]\nname = \"mapnavi\"\n\
//!          [[mission.modules]]\nname = \"ahead\"\nslot = 3\n[modules.ahead]\ngain = {gain}\n",
//!         scenario::find_builtin("small").unwrap().source
//!     )
//! };
//! let fine = scenario::parse(&source("0.2"), "ahead.toml").unwrap();
//! assert_eq!(registry.build_all(&fine).unwrap().len(), 3);
//! let strong = scenario::parse(&source("0.9"), "ahead.toml").unwrap();
//! let error = registry.build_all(&strong).unwrap_err();
//! let RegistryError::Refused { problem, .. } = &error else { panic!("{error}") };
//! assert!(matches!(&**problem, ParamError::OutOfBounds { key, .. } if key == "gain"));
//! assert!(error.to_string().ends_with("module \"ahead\": gain is 0.9: it must be at most 0.5"));
//! ```
//!
//! The program, `src/main.rs`:
//!
//! ```no_run
//! fn main() -> std::process::ExitCode {
//!     pfnav_sdk::main_with(pfnav_sdk::Registry::builtin())
//! }
//! ```

/// The frames a module reads and writes, and the direction grid.
pub use frames::{
    DirectionGrid, LandmarkId, MissionEventKind, ModuleControlFrame, ModuleId, PotentialFrame,
    SensorFrame, angle_difference, wrap_angle,
};
/// The bound of a number: its range and unit.
pub use map::bounds::Bound;
/// A module as the scenario declares it: name, slot, parameters.
pub use map::params::ModuleDecl;
/// Scenarios: `scenario::load` (a built-in name or a file), `scenario::parse` (text).
pub use map::scenario::{self, Scenario};
/// The registry, what a constructor is given and returns, and the bounds of its parameters.
pub use mission::registry::{
    Constructor, ModuleContext, ParamError, Registry, RegistryError, bounded,
};
/// The one way to write a module, and what it reads each tick.
pub use modules::{Behaviour, ModuleInput};
/// pfnav with `registry`'s modules: every subcommand, and the module processes of a process run.
pub use pfnav::cli::main_with;

/// The crates behind the SDK, for what the names above do not cover (every frame, the built-in
/// modules' configurations, the engine for a module's own in-process tests).
pub mod crates {
    pub use ::frames;
    pub use ::map;
    pub use ::mission;
    pub use ::modules;
}
