//! One tick of composition: the modules' PFs and TFs in, the direction θ, the distance φ and the
//! motor command out (paper 5.2-5.3).
//!
//! [`compose`] is total and allocation-free: it writes every stage into a caller-owned, fixed-size
//! [`Composition`], for every input, and never produces NaN. Values out of range are read safely:
//! a PF is clamped to [-1, 1] and NaN reads as -1 (a broken module forbids rather than invites);
//! a TF is clamped to [0, f64::MAX] and NaN reads as 0 (no speed); a gain is clamped to
//! [0, [`MAX_GAIN`]] and NaN reads as 0. A row shorter than the grid reads 0 for the missing
//! directions (no opinion, no speed); extra entries are ignored. The composer process should
//! still refuse a frame whose direction count differs from the run's grid.

use crate::config::ComposerConfig;
use crate::method::{AngleMean, Defuzz, Method};
use frames::{
    DirectionGrid, MAX_DIRECTIONS, ModuleId, ModuleMask, MotorCommand, PotentialFrame, wrap_angle,
};
use std::f64::consts::{FRAC_PI_2, PI};

/// The largest per-module activation gain; larger gains are clamped to it.
pub const MAX_GAIN: f64 = 1000.0;

/// When θ admits no forward speed (φ = 0) and lies closer to straight ahead than this, the robot
/// turns a quarter (±π/2) instead: see [`compose`].
pub const MIN_IN_PLACE_TURN_RAD: f64 = 0.1;

/// MOM takes every direction whose F* is within this relative distance of the maximum, so that
/// sums that differ only by rounding count as equal.
pub const MOM_RELATIVE_TOLERANCE: f64 = 1e-9;

/// One module's contribution to a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModuleInput<'a> {
    /// Which module: its SA layer (lower id = higher layer) and its bit in the composed mask.
    pub module: ModuleId,
    /// f(θ_i) in [-1, 1], in grid order.
    pub pf: &'a [f64],
    /// g(θ_i) ≥ 0 in grid order (cm), or `None` when the module sets no speed cap.
    pub tf: Option<&'a [f64]>,
    /// Activation gain (1.0 = the paper): multiplies δ+(f). Restraint is never scaled: a gain
    /// changes how much a module wants something, not what it forbids.
    pub gain: f64,
    /// Whether the module claims control under SA; ignored by the other methods.
    pub claims: bool,
}

impl<'a> ModuleInput<'a> {
    /// A module with a PF only, gain 1, not claiming.
    pub const fn new(module: ModuleId, pf: &'a [f64]) -> Self {
        Self {
            module,
            pf,
            tf: None,
            gain: 1.0,
            claims: false,
        }
    }

    /// The same input with a TF.
    pub const fn with_tf(self, tf: &'a [f64]) -> Self {
        Self {
            tf: Some(tf),
            ..self
        }
    }

    /// The same input with an activation gain.
    pub const fn with_gain(self, gain: f64) -> Self {
        Self { gain, ..self }
    }

    /// The same input, claiming control (or not) under SA.
    pub const fn with_claim(self, claims: bool) -> Self {
        Self { claims, ..self }
    }

    /// A module frame's PF, TF and SA claim, with `gain`.
    pub fn from_frame(frame: &'a PotentialFrame, gain: f64) -> Self {
        Self {
            module: frame.module,
            pf: frame.pf(),
            tf: Some(frame.tf()),
            gain,
            claims: frame.claims(),
        }
    }
}

/// Every stage of one tick's composition, fixed-size. Slot i of each array is θ_i of `grid()`;
/// the accessors return the first N slots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Composition {
    grid: DirectionGrid,
    activation: [f64; MAX_DIRECTIONS],
    restraint: [f64; MAX_DIRECTIONS],
    composed: [f64; MAX_DIRECTIONS],
    speed_cap: [f64; MAX_DIRECTIONS],
    has_speed_cap: bool,
    theta_rad: f64,
    phi: Option<f64>,
    v_cm_s: f64,
    omega_rad_s: f64,
    admissible: bool,
    decided_by: Option<ModuleId>,
    modules: ModuleMask,
}

impl Composition {
    /// An empty composition on the paper's grid: nothing composed, not admissible, stopped.
    pub const fn new() -> Self {
        Self {
            grid: DirectionGrid::paper(),
            activation: [0.0; MAX_DIRECTIONS],
            restraint: [1.0; MAX_DIRECTIONS],
            composed: [0.0; MAX_DIRECTIONS],
            speed_cap: [0.0; MAX_DIRECTIONS],
            has_speed_cap: false,
            theta_rad: 0.0,
            phi: None,
            v_cm_s: 0.0,
            omega_rad_s: 0.0,
            admissible: false,
            decided_by: None,
            modules: ModuleMask::EMPTY,
        }
    }

    /// The grid composed on.
    pub const fn grid(&self) -> DirectionGrid {
        self.grid
    }

    /// F(θ_i): the combined activation (Eq. 7 for PF; the fuzzy combination for PMF).
    pub fn activation(&self) -> &[f64] {
        &self.activation[..self.grid.len()]
    }

    /// F̄(θ_i) = Π_j (1 - δ-(f_j(θ_i))) in [0, 1] (Eq. 8).
    pub fn restraint(&self) -> &[f64] {
        &self.restraint[..self.grid.len()]
    }

    /// F*(θ_i) = F(θ_i) · F̄(θ_i) (Eq. 9): in [0, m] for PF with unit gains, [0, 1] for PMF.
    pub fn composed(&self) -> &[f64] {
        &self.composed[..self.grid.len()]
    }

    /// G*(θ_i) = min_j g_j(θ_i) (Eq. 12), in the TF's unit (cm); `None` when no module gave a TF.
    pub fn speed_cap(&self) -> Option<&[f64]> {
        self.has_speed_cap
            .then(|| &self.speed_cap[..self.grid.len()])
    }

    /// The chosen direction θ in radians, in [-π, π), clockwise-positive. When no direction is
    /// admissible, the rotate direction (see [`compose`]).
    pub const fn theta_rad(&self) -> f64 {
        self.theta_rad
    }

    /// φ = G* at θ, interpolated linearly between the two neighbouring grid directions (cm);
    /// `None` when no module gave a TF.
    pub const fn phi(&self) -> Option<f64> {
        self.phi
    }

    /// Forward speed v in cm/s (Eq. 15, clamped); 0 when not admissible or without a TF.
    pub const fn v_cm_s(&self) -> f64 {
        self.v_cm_s
    }

    /// Turning rate ω in rad/s, clockwise-positive (Eq. 15, clamped).
    pub const fn omega_rad_s(&self) -> f64 {
        self.omega_rad_s
    }

    /// Whether some direction had F* > 0. When false the robot stops and rotates.
    pub const fn admissible(&self) -> bool {
        self.admissible
    }

    /// Under SA, the module that decided; `None` for the other methods or with no module.
    pub const fn decided_by(&self) -> Option<ModuleId> {
        self.decided_by
    }

    /// Every module given to `compose` (for SA too: all were considered).
    pub const fn modules(&self) -> ModuleMask {
        self.modules
    }

    /// The motor command's decision fields.
    pub const fn steering(&self) -> Steering {
        Steering {
            v_cm_s: self.v_cm_s,
            omega_rad_s: self.omega_rad_s,
            theta_rad: self.theta_rad,
            phi: self.phi,
            composed: self.modules,
            admissible: self.admissible,
        }
    }

    /// Clears every stage for a new tick on `grid`: no activation, no restraint (F̄ = 1), no TF
    /// yet (G* = +∞ until one arrives).
    fn reset(&mut self, grid: DirectionGrid) {
        *self = Self {
            grid,
            speed_cap: [f64::INFINITY; MAX_DIRECTIONS],
            ..Self::new()
        };
    }

    /// Adds one module to F, F̄ and G* with `method`'s combination.
    fn accumulate(&mut self, method: Method, input: &ModuleInput<'_>) {
        let gain = sanitize_gain(input.gain);
        for i in 0..self.grid.len() {
            let f = sanitize_pf(input.pf.get(i).copied().unwrap_or(0.0));
            self.activation[i] = method.combine(self.activation[i], gain * positive_part(f));
            self.restraint[i] *= 1.0 - negative_part(f);
        }
        if let Some(tf) = input.tf {
            self.has_speed_cap = true;
            for i in 0..self.grid.len() {
                let g = sanitize_tf(tf.get(i).copied().unwrap_or(0.0));
                self.speed_cap[i] = self.speed_cap[i].min(g);
            }
        }
    }
}

impl Default for Composition {
    fn default() -> Self {
        Self::new()
    }
}

/// The decision fields of a [`MotorCommand`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Steering {
    /// Forward speed in cm/s.
    pub v_cm_s: f64,
    /// Turning rate in rad/s, clockwise-positive.
    pub omega_rad_s: f64,
    /// Chosen direction θ in radians.
    pub theta_rad: f64,
    /// φ in the TF's unit (cm), `None` without a TF.
    pub phi: Option<f64>,
    /// The modules composed.
    pub composed: ModuleMask,
    /// Whether some direction was admissible.
    pub admissible: bool,
}

impl Steering {
    /// Writes v, ω, θ, φ (0 without a TF), the composed mask and the admissible flag into
    /// `command`; its header, stale mask, epoch and fail-safe flag are the caller's.
    pub fn write_to(&self, command: &mut MotorCommand) {
        command.v_cm_s = self.v_cm_s;
        command.omega_rad_s = self.omega_rad_s;
        command.theta_rad = self.theta_rad;
        command.phi = self.phi.unwrap_or(0.0);
        command.composed = self.composed;
        command.admissible = u8::from(self.admissible);
    }
}

/// Composes one tick: combines the modules' PFs into F, F̄ and F*, picks θ by `config.defuzz`,
/// takes G* and φ from the TFs, and applies the speed law. Writes everything into `out`.
///
/// - PF and PMF compose every input; SA lets one decide (see [`Method::Subsumption`]): the
///   lowest-id input that claims, else the highest-id input. Equal ids: the first one given.
/// - **No admissible direction** (F* = 0 everywhere): `admissible()` is false and v = 0. If no
///   module says anything (F = 0 and F̄ = 1 everywhere), θ = 0: stand still. Otherwise (some
///   module wants or forbids something) the robot rotates in place toward a side, θ = -π/2
///   (left) or +π/2 (right): the side whose directions (strictly between behind and ahead) are
///   least restrained (larger Σ F̄), then the side with more activation Σ F, then, on a full tie,
///   right (clockwise). ω = K_ω θ is then clamped as usual. Every direction forbidden with
///   nothing wanted is no reason to freeze: turning on the spot finds the way out.
/// - **No TF** from any module: G* and φ are `None` and v = 0: nothing vouched for a safe speed.
/// - **No forward motion along θ** (φ = 0, or no TF) while some direction is admissible: the
///   robot turns on the spot toward θ. When θ lies within [`MIN_IN_PLACE_TURN_RAD`] of straight
///   ahead that turn would never end, so θ becomes ±π/2 toward the side holding more F* (then
///   less restrained, then right). A wish that stays ahead while the way ahead stays shut (Avoid
///   in Rotate, a module that allows no speed) turns the robot instead of freezing it.
///
/// Allocation-free; `inputs` is typically an array or a filtered iterator over frames.
pub fn compose<'a, I>(
    config: &ComposerConfig,
    grid: DirectionGrid,
    inputs: I,
    out: &mut Composition,
) where
    I: IntoIterator<Item = ModuleInput<'a>>,
{
    out.reset(grid);
    let mut sa_claimer: Option<ModuleInput<'a>> = None;
    let mut sa_bottom: Option<ModuleInput<'a>> = None;
    for input in inputs {
        if input.module.index() < 32 {
            out.modules = out.modules.with(input.module);
        }
        if config.method == Method::Subsumption {
            if input.claims && sa_claimer.is_none_or(|c| input.module < c.module) {
                sa_claimer = Some(input);
            }
            if sa_bottom.is_none_or(|b| input.module > b.module) {
                sa_bottom = Some(input);
            }
        } else {
            out.accumulate(config.method, &input);
        }
    }
    if let Some(decider) = sa_claimer.or(sa_bottom) {
        out.accumulate(Method::Subsumption, &decider);
        out.decided_by = Some(decider.module);
    }

    let n = grid.len();
    for i in 0..n {
        out.composed[i] = out.activation[i] * out.restraint[i];
    }
    if !out.has_speed_cap {
        out.speed_cap = [0.0; MAX_DIRECTIONS];
    }

    let (theta, admissible) = match defuzzify(grid, config.defuzz, config.mean, out.composed()) {
        Some(theta) => (theta, true),
        None => (
            rotate_direction(grid, out.activation(), out.restraint()),
            false,
        ),
    };
    let phi = out
        .speed_cap()
        .map(|speed_cap| interpolate(grid, speed_cap, theta));
    // A direction the robot may turn toward but not drive along: it turns on the spot. Nearly
    // straight ahead that turn would never end (the wish stays ahead, the way stays shut), so
    // the robot turns a quarter toward the side that holds more of the wish.
    let theta =
        if admissible && phi.is_none_or(|phi| phi <= 0.0) && theta.abs() < MIN_IN_PLACE_TURN_RAD {
            let side = side_of_more(grid, out.composed(), out.restraint());
            side * FRAC_PI_2
        } else {
            theta
        };
    out.theta_rad = theta;
    out.admissible = admissible;
    out.phi = out
        .speed_cap()
        .map(|speed_cap| interpolate(grid, speed_cap, theta));
    out.v_cm_s = match out.phi {
        Some(phi) if admissible => limit(config.k_v * phi, 0.0, config.max_speed_cm_s),
        _ => 0.0,
    };
    out.omega_rad_s = limit(
        config.k_omega * theta,
        -config.max_turn_rad_s,
        config.max_turn_rad_s,
    );
}

/// Composes module frames: each frame's PF, TF and claim, with its gain from `gains` indexed by
/// [`ModuleId::index`] (1.0 for an id beyond `gains`). Pass `&active_set.gains`.
pub fn compose_frames(
    config: &ComposerConfig,
    grid: DirectionGrid,
    frames: &[&PotentialFrame],
    gains: &[f64],
    out: &mut Composition,
) {
    let inputs = frames.iter().map(|frame| {
        let gain = gains.get(frame.module.index()).copied().unwrap_or(1.0);
        ModuleInput::from_frame(frame, gain)
    });
    compose(config, grid, inputs, out);
}

/// Composes plain rows: module k has PF `pf_rows[k]`, TF `tf_rows[k]` if there is one (pass `&[]`
/// for no TF at all), id `ModuleId(k)`, gain 1, and no SA claim (so SA lets the last row decide).
pub fn compose_rows(
    config: &ComposerConfig,
    grid: DirectionGrid,
    pf_rows: &[&[f64]],
    tf_rows: &[&[f64]],
    out: &mut Composition,
) {
    let inputs = pf_rows.iter().enumerate().map(|(k, pf)| ModuleInput {
        tf: tf_rows.get(k).copied(),
        ..ModuleInput::new(ModuleId(k.min(u8::MAX as usize) as u8), pf)
    });
    compose(config, grid, inputs, out);
}

/// θ from F* by `defuzz` and `mean`, or `None` when F* is 0 everywhere. Weights are computed
/// relative to max F*, so BADD's power neither overflows nor underflows to NaN.
pub fn defuzzify(
    grid: DirectionGrid,
    defuzz: Defuzz,
    mean: AngleMean,
    composed: &[f64],
) -> Option<f64> {
    let n = grid.len().min(composed.len());
    let max = composed[..n]
        .iter()
        .copied()
        .filter(|c| c.is_finite())
        .fold(0.0, f64::max);
    if max <= 0.0 {
        return None;
    }
    let weight = |c: f64| -> f64 {
        if !(c > 0.0 && c.is_finite()) {
            return 0.0;
        }
        match defuzz {
            Defuzz::Badd { lambda } => {
                let lambda = if lambda >= 0.0 { lambda } else { 0.0 };
                (c / max).powf(lambda)
            }
            Defuzz::Mom => {
                if c >= max * (1.0 - MOM_RELATIVE_TOLERANCE) {
                    1.0
                } else {
                    0.0
                }
            }
        }
    };
    let (mut total, mut linear, mut sin, mut cos) = (0.0, 0.0, 0.0, 0.0);
    for (i, &c) in composed[..n].iter().enumerate() {
        let w = weight(c);
        let angle = grid.angle(i);
        total += w;
        linear += w * angle;
        sin += w * angle.sin();
        cos += w * angle.cos();
    }
    // The maximum has weight exactly 1, so total ≥ 1.
    let linear = (linear / total).clamp(grid.angle(0), grid.angle(grid.len() - 1));
    match mean {
        AngleMean::Linear => Some(linear),
        AngleMean::Circular if sin.hypot(cos) > 1e-9 * total => Some(wrap_angle(sin.atan2(cos))),
        AngleMean::Circular => Some(linear),
    }
}

/// The direction to rotate toward when nothing is admissible; see [`compose`].
fn rotate_direction(grid: DirectionGrid, activation: &[f64], restraint: &[f64]) -> f64 {
    let n = grid.len();
    if activation[..n].iter().all(|&a| a <= 0.0) && restraint[..n].iter().all(|&r| r >= 1.0) {
        return 0.0;
    }
    side_of_more(grid, restraint, activation) * FRAC_PI_2
}

/// -1 (left) or 1 (right): the side whose directions (strictly between behind and ahead) hold
/// more of `first`, then of `second`; on a full tie, right.
fn side_of_more(grid: DirectionGrid, first: &[f64], second: &[f64]) -> f64 {
    let front = grid.front();
    let side_sums = |values: &[f64]| -> (f64, f64) {
        let left = values[1..front].iter().sum();
        let right = values[front + 1..].iter().sum();
        (left, right)
    };
    let (first_left, first_right) = side_sums(first);
    let (second_left, second_right) = side_sums(second);
    let left = if (first_left - first_right).abs() > 1e-12 {
        first_left > first_right
    } else {
        second_left > second_right + 1e-12
    };
    if left { -1.0 } else { 1.0 }
}

/// `values` (one per grid direction) at `angle_rad`, interpolated linearly between the two
/// neighbouring grid directions, wrapping at ±π. The result lies between those two values.
pub fn interpolate(grid: DirectionGrid, values: &[f64], angle_rad: f64) -> f64 {
    let n = grid.len().min(values.len());
    if n == 0 {
        return 0.0;
    }
    let angle = match angle_rad {
        a if (-PI..PI).contains(&a) => a,
        a if a.is_finite() => wrap_angle(a),
        _ => 0.0,
    };
    let position = (angle + PI) / grid.spacing_rad();
    let floor = position.floor();
    let lower = (floor as usize) % n;
    let upper = (lower + 1) % n;
    let t = (position - floor).clamp(0.0, 1.0);
    let (a, b) = (values[lower], values[upper]);
    (a + (b - a) * t).clamp(a.min(b), a.max(b))
}

/// δ+ (Eq. 5).
fn positive_part(f: f64) -> f64 {
    if f > 0.0 { f } else { 0.0 }
}

/// δ- (Eq. 6).
fn negative_part(f: f64) -> f64 {
    if f < 0.0 { -f } else { 0.0 }
}

fn sanitize_pf(f: f64) -> f64 {
    if f.is_nan() { -1.0 } else { f.clamp(-1.0, 1.0) }
}

fn sanitize_tf(g: f64) -> f64 {
    if g.is_nan() {
        0.0
    } else {
        g.clamp(0.0, f64::MAX)
    }
}

fn sanitize_gain(gain: f64) -> f64 {
    if gain.is_nan() {
        0.0
    } else {
        gain.clamp(0.0, MAX_GAIN)
    }
}

/// `value` limited to [low, high] without panicking: NaN reads as 0, NaN limits are ignored.
fn limit(value: f64, low: f64, high: f64) -> f64 {
    if value.is_nan() {
        0.0
    } else {
        value.max(low).min(high)
    }
}

#[cfg(test)]
mod tests;
