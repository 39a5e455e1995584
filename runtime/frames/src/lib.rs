//! The shared vocabulary of pfnav: the direction grid, the fixed-size frames every process
//! exchanges through shared memory, and time.
//!
//! Every frame is `#[repr(C)]`, `Copy`, holds no pointer, and derives `ZeroCopySend` with a
//! versioned type name (`pfnav.XxxFrame.vN`). iceoryx2 compares only the name, size and alignment
//! of a payload, so any change to a frame's layout must bump its version: a process built against
//! the old layout then fails to connect instead of misreading memory.
//!
//! Directional arrays have a compile-time capacity of [`MAX_DIRECTIONS`] slots and a count; slot
//! `i` holds the value for θ_i of the run's [`DirectionGrid`].
//!
//! This crate knows no behaviour, no iceoryx2 port or service, no clock and no file.
//!
//! # Examples
//!
//! ```
//! use frames::{DirectionGrid, ModuleId, PotentialFrame};
//!
//! let grid = DirectionGrid::paper();
//! let mut frame = PotentialFrame::empty(ModuleId::COMPASS, grid);
//! frame.pf_mut()[grid.front()] = 1.0;
//! assert_eq!(frame.pf().len(), 8);
//! assert_eq!(frame.pf()[4], 1.0);
//! ```

mod code;
mod frame;
mod grid;
mod hash;
pub mod layout;
mod time;

pub use frame::*;
pub use grid::{
    DEFAULT_DIRECTIONS, DirectionGrid, GridError, MAX_DIRECTIONS, angle_difference, wrap_angle,
};
pub use hash::TrajectoryHash;
pub use time::{Tick, TickPeriod};
