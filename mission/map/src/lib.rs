//! The corridor world as the user draws it: the plain-text map drawing ([`drawing`]) that becomes
//! both the simulated world and the robot's graph map ([`graph`], with its planner), obstacles and
//! the gaps they leave the robot ([`obstacle`]), scenario files and the built-in scenarios
//! ([`scenario`]), the bounds of every number they give ([`bounds`]), the modules' and the
//! composer's parameters they set ([`params`]), random corridor worlds nobody drew
//! ([`random`]), and SVG pictures of a map and robot trajectories
//! ([`render`]). It knows nothing of the modules' behaviour (only their configuration types),
//! the mission state machine or processes, reads no clock and never touches iceoryx2; its only I/O is reading a
//! scenario's or drawing's file, and it returns SVG as text for the caller to write.
//!
//! # Examples
//!
//! ```
//! let scenario = map::scenario::load("small").unwrap();
//! assert_eq!(scenario.name, "small");
//! assert!(scenario.robot_map.is_path(&scenario.path));
//! let svg = map::render::svg(&scenario.layout, &map::render::Overlays::default());
//! assert!(svg.starts_with("<svg"));
//! ```

pub mod bounds;
pub mod drawing;
mod format;
pub mod graph;
pub mod obstacle;
mod options;
pub mod params;
pub mod random;
pub mod render;
pub mod scenario;
