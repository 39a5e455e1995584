//! The composition mathematics of pfnav (paper 5.1-5.3): combine the behaviour modules' potential
//! functions (PF) into one priority per direction, read a direction θ off it, cap the speed with
//! the composed transform function (TF), and turn θ and φ into a motor command.
//!
//! Methods: the paper's PF (activations summed, Eq. 7), the fuzzy PMF baselines (algebraic sum,
//! logical OR, limiting sum) and layered subsumption (SA). Defuzzifiers: BADD (Eq. 10) and MOM,
//! each with the paper's linear mean of angles or a circular one.
//!
//! The crate is pure: no I/O, no clock, no iceoryx2, and [`compose`] allocates nothing. It is
//! what the composer process, the in-process engine and `pfnav compose` share.
//!
//! # Examples
//!
//! The paper's worked example (Tables 2-4): PF turns left, to θ ≈ -0.615 rad.
//!
//! ```
//! use composer::{ComposerConfig, Composition, compose_rows};
//! use frames::DirectionGrid;
//!
//! let avoid = [0.0, -1.0, -1.0, 0.8, -1.0, 0.6, 0.5, 0.0];
//! let compass = [0.0, 0.0, 0.0, 0.2, 0.5, 1.0, 0.5, 0.2];
//! let mapnavi = [0.0, 0.2, 0.5, 1.0, 0.5, 0.2, 0.0, 0.0];
//! let tfs: [&[f64]; 3] = [
//!     &[0.0, 0.0, 9.0, 40.0, 20.0, 64.0, 25.0, 0.0],
//!     &[0.0, 0.0, 5.0, 75.0, 100.0, 75.0, 5.0, 0.0],
//!     &[0.0, 0.0, 3.0, 53.0, 70.0, 53.0, 3.0, 0.0],
//! ];
//! let mut out = Composition::new();
//! compose_rows(
//!     &ComposerConfig::default(),
//!     DirectionGrid::paper(),
//!     &[&avoid, &compass, &mapnavi],
//!     &tfs,
//!     &mut out,
//! );
//! assert_eq!(out.composed(), &[0.0, 0.0, 0.0, 2.0, 0.0, 1.8, 1.0, 0.2]);
//! assert!((out.theta_rad() - -0.615).abs() < 1e-3);
//! assert!(out.admissible());
//! // φ lies between G*(-π/4) = 40 and G*(0) = 20; v = K_v φ.
//! let phi = out.phi().unwrap();
//! assert!(phi > 20.0 && phi < 40.0);
//! assert!((out.v_cm_s() - 0.5 * phi).abs() < 1e-12);
//! ```

mod compose;
mod config;
mod method;
mod tick;

pub use compose::{
    Composition, MAX_GAIN, MOM_RELATIVE_TOLERANCE, ModuleInput, Steering, compose, compose_frames,
    compose_rows, defuzzify, interpolate,
};
pub use config::{ComposerConfig, ComposerParams, ConfigError};
pub use method::{AngleMean, Defuzz, Method, ParseNameError};
pub use tick::{DEFAULT_POLICIES, OnStale, StalenessPolicy, TickComposer, TickCounters};
