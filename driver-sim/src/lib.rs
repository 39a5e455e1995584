//! The simulated robot (the plant): a two-wheel robot with 8 (or N) PSD range sensors, an
//! electronic compass and a landmark sensor, driving through a static world of wall segments.
//!
//! [`Plant::sense`] turns the true state into a [`frames::SensorFrame`]; [`Plant::step`] turns a
//! [`frames::MotorCommand`] into motion, with acceleration limits, wheel slip and collisions.
//! Everything random comes from the seed given to [`Plant::new`], so a seed and a command sequence
//! give bit-identical trajectories. The crate is pure: no clock, no I/O, and it knows nothing of
//! modules or the mission. The geometry ([`geometry`]) and the wall index ([`index`]) are public
//! for other pure code that needs line-of-sight or clearance queries.
//!
//! # Examples
//!
//! ```
//! use driver_sim::{NoiseConfig, Plant, Pose, RobotConfig, Wall, World};
//! use frames::{MotorCommand, TickPeriod};
//!
//! // A corridor 100 cm wide running north, robot in the middle facing north.
//! let world = World {
//!     walls: vec![Wall::new(-50.0, -500.0, -50.0, 500.0), Wall::new(50.0, -500.0, 50.0, 500.0)],
//!     landmarks: vec![],
//! };
//! let noise_free = NoiseConfig {
//!     psd_sd_cm: 0.0,
//!     compass_sd_deg: 0.0,
//!     start_position_sd_cm: 0.0,
//!     start_heading_sd_deg: 0.0,
//!     wheel_slip_sd: 0.0,
//! };
//! let mut plant =
//!     Plant::new(world, RobotConfig::default(), noise_free, Pose::new(0.0, 0.0, 0.0), 7).unwrap();
//!
//! let frame = plant.sense(0);
//! let grid = plant.grid();
//! assert!((frame.ranges()[grid.nearest(std::f64::consts::FRAC_PI_2)] - 50.0).abs() < 1e-9);
//! assert_eq!(frame.ranges()[grid.front()], 80.0); // nothing in reach: the maximum range
//!
//! let forward = MotorCommand { v_cm_s: 20.0, ..MotorCommand::default() };
//! for _ in 0..40 {
//!     plant.step(&forward, TickPeriod::DEFAULT.seconds());
//! }
//! assert!(plant.pose().position.y > 30.0);
//! assert_eq!(plant.collisions(), 0);
//! ```

pub mod config;
pub mod geometry;
pub mod index;
mod noise;
pub mod plant;
pub mod world;

pub use config::{NoiseConfig, RobotConfig};
pub use plant::{Plant, PlantError, StepOutcome, Velocity};
pub use world::{Landmark, Pose, Wall, World};
