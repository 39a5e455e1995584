//! How messages print a number ([`number`], re-exported by [`crate::bounds`]): below both the
//! bounds, whose refusals print the value and the limits, and the parameters
//! ([`crate::params`]), whose listings print the values, so that the parameters need not reach
//! into the bounds that check them.

/// A number for a message: plain decimals for everyday values, an exponent for huge or tiny
/// ones (`1e300`, not three hundred digits), `NaN` and `inf` as Rust writes them.
pub fn number(value: f64) -> String {
    let magnitude = value.abs();
    if value.is_finite() && value != 0.0 && !(1e-4..1e9).contains(&magnitude) {
        format!("{value:e}")
    } else {
        format!("{value}")
    }
}
