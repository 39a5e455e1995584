//! The sizes that turn a drawing into a world ([`DrawingOptions`], re-exported by
//! [`crate::drawing`]): below both the drawing parser that uses them and the bounds that check
//! them ([`crate::bounds::check_options`]), so that neither module needs the other for them.

/// Sizes that turn a drawing into a world, in cm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawingOptions {
    /// Width and height of one character cell, cm.
    pub cell_cm: f64,
    /// Free width of every corridor, cm.
    pub corridor_width_cm: f64,
    /// Side of an obstacle's square block, cm.
    pub obstacle_cm: f64,
    /// Landmark observable radius, cm (paper: observable only from its neighbourhood).
    pub landmark_observable_cm: f64,
    /// Landmark near-zone radius, cm.
    pub landmark_near_cm: f64,
}

impl Default for DrawingOptions {
    fn default() -> Self {
        Self {
            cell_cm: 50.0,
            corridor_width_cm: 100.0,
            obstacle_cm: 20.0,
            landmark_observable_cm: 150.0,
            landmark_near_cm: 20.0,
        }
    }
}
