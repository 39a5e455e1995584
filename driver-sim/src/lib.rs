//! The simulated robot (work in progress): the world it lives in and, to come, the plant.

pub mod config;
pub mod world;

pub use config::{NoiseConfig, RobotConfig};
pub use world::{Landmark, Pose, Wall, World};
