//! The simulated world: wall segments, landmarks and the robot's start, in centimetres.
//!
//! World coordinates: x east, y north, in cm. Headings are compass bearings: clockwise from
//! north, in radians, so a robot with heading h faces the unit vector (sin h, cos h), and a
//! direction θ relative to its front (clockwise-positive, as on the direction grid) points along
//! the bearing h + θ.
//!
//! The world is built once (from a map drawing, by the mission crate) and never changes during a
//! run. It knows nothing of modules or of the mission.

use frames::LandmarkId;
use nalgebra::{Point2, Vector2};

/// A wall: the segment from `a` to `b`, in cm. Obstacles are walls too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// One end.
    pub a: Point2<f64>,
    /// The other end.
    pub b: Point2<f64>,
}

impl Wall {
    /// The wall from (ax, ay) to (bx, by), in cm.
    pub fn new(ax_cm: f64, ay_cm: f64, bx_cm: f64, by_cm: f64) -> Self {
        Self {
            a: Point2::new(ax_cm, ay_cm),
            b: Point2::new(bx_cm, by_cm),
        }
    }
}

/// A landmark emitting its infrared ID.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landmark {
    /// The ID it emits.
    pub id: LandmarkId,
    /// Where it is, in cm.
    pub position: Point2<f64>,
    /// The robot hears it horizontally within this distance (cm), with a clear line of sight.
    pub observable_radius_cm: f64,
    /// Within this distance (cm) the upward receiver hears it: the near zone.
    pub near_radius_cm: f64,
}

/// A pose in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position in cm.
    pub position: Point2<f64>,
    /// Compass bearing of the front, clockwise from north, radians.
    pub heading_rad: f64,
}

impl Pose {
    /// The pose at (x, y) cm with compass heading `heading_rad`.
    pub fn new(x_cm: f64, y_cm: f64, heading_rad: f64) -> Self {
        Self {
            position: Point2::new(x_cm, y_cm),
            heading_rad,
        }
    }

    /// Unit vector the front faces.
    pub fn forward(&self) -> Vector2<f64> {
        Vector2::new(self.heading_rad.sin(), self.heading_rad.cos())
    }
}

/// The static world the plant simulates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct World {
    /// Every wall and obstacle edge.
    pub walls: Vec<Wall>,
    /// Every landmark.
    pub landmarks: Vec<Landmark>,
}
