//! Tests of `compose`: the paper's worked example exactly, the degenerate cases, and the laws as
//! property tests.

use super::*;
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_4;

const AVOID_PF: [f64; 8] = [0.0, -1.0, -1.0, 0.8, -1.0, 0.6, 0.5, 0.0];
const COMPASS_PF: [f64; 8] = [0.0, 0.0, 0.0, 0.2, 0.5, 1.0, 0.5, 0.2];
const MAPNAVI_PF: [f64; 8] = [0.0, 0.2, 0.5, 1.0, 0.5, 0.2, 0.0, 0.0];
const AVOID_TF: [f64; 8] = [0.0, 0.0, 9.0, 40.0, 20.0, 64.0, 25.0, 0.0];
const COMPASS_TF: [f64; 8] = [0.0, 0.0, 5.0, 75.0, 100.0, 75.0, 5.0, 0.0];
const MAPNAVI_TF: [f64; 8] = [0.0, 0.0, 3.0, 53.0, 70.0, 53.0, 3.0, 0.0];

/// The paper's three modules (Tables 2 and 3), Avoid claiming control when `avoid_claims`, and
/// Compass when `compass_claims`.
fn paper_inputs(avoid_claims: bool, compass_claims: bool) -> [ModuleInput<'static>; 3] {
    [
        ModuleInput::new(ModuleId::AVOID, &AVOID_PF)
            .with_tf(&AVOID_TF)
            .with_claim(avoid_claims),
        ModuleInput::new(ModuleId::COMPASS, &COMPASS_PF)
            .with_tf(&COMPASS_TF)
            .with_claim(compass_claims),
        ModuleInput::new(ModuleId::MAPNAVI, &MAPNAVI_PF).with_tf(&MAPNAVI_TF),
    ]
}

fn compose_paper(config: &ComposerConfig, inputs: [ModuleInput<'static>; 3]) -> Composition {
    let mut out = Composition::new();
    compose(config, DirectionGrid::paper(), inputs, &mut out);
    out
}

fn assert_row(name: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{name}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() < 1e-12, "{name}[{i}] = {g}, want {w}");
    }
}

#[test]
fn the_papers_worked_example_is_reproduced_stage_by_stage() {
    let out = compose_paper(&ComposerConfig::default(), paper_inputs(false, false));
    // Table 2.
    assert_row(
        "F",
        out.activation(),
        &[0.0, 0.2, 0.5, 2.0, 1.0, 1.8, 1.0, 0.2],
    );
    assert_row(
        "F̄",
        out.restraint(),
        &[1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0],
    );
    // Table 4, first row.
    assert_row(
        "F*",
        out.composed(),
        &[0.0, 0.0, 0.0, 2.0, 0.0, 1.8, 1.0, 0.2],
    );
    // Table 3.
    assert_row(
        "G*",
        out.speed_cap().unwrap(),
        &[0.0, 0.0, 3.0, 40.0, 20.0, 53.0, 3.0, 0.0],
    );
    assert!(
        (out.theta_rad() - -0.615).abs() < 1e-3,
        "{}",
        out.theta_rad()
    );
    assert!(out.admissible());
    assert_eq!(out.decided_by(), None);
    assert_eq!(
        out.modules(),
        ModuleMask::of(&[ModuleId::AVOID, ModuleId::COMPASS, ModuleId::MAPNAVI])
    );
}

#[test]
fn each_method_turns_where_the_paper_says() {
    // (method, F* of Table 4, θ from Section 5.5)
    let cases = [
        (Method::Pf, [0.0, 0.0, 0.0, 2.0, 0.0, 1.8, 1.0, 0.2], -0.615),
        (
            Method::PmfOr,
            [0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.5, 0.2],
            0.000,
        ),
        (
            Method::PmfAlgebraic,
            [0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.75, 0.2],
            0.002,
        ),
        (
            Method::PmfLimit,
            [0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.2],
            0.524,
        ),
    ];
    for (method, composed, theta) in cases {
        let out = compose_paper(
            &ComposerConfig::with_method(method),
            paper_inputs(false, false),
        );
        assert_row(method.name(), out.composed(), &composed);
        // Only the activation combination differs: the restraint is Table 2's for every method.
        assert_row(
            method.name(),
            out.restraint(),
            &[1.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 1.0],
        );
        assert!(
            (out.theta_rad() - theta).abs() < 1e-3,
            "{method}: θ = {}, want {theta}",
            out.theta_rad()
        );
    }
}

#[test]
fn the_worked_example_drives_at_k_v_times_the_interpolated_speed_cap() {
    let config = ComposerConfig::default();
    let out = compose_paper(&config, paper_inputs(false, false));
    let theta = out.theta_rad();
    // θ lies between -π/4 (G* = 40) and 0 (G* = 20).
    let t = (theta + FRAC_PI_4) / FRAC_PI_4;
    let phi = 40.0 + (20.0 - 40.0) * t;
    assert!((out.phi().unwrap() - phi).abs() < 1e-9);
    assert!((out.v_cm_s() - 0.5 * phi).abs() < 1e-9);
    assert!((out.omega_rad_s() - 1.5 * theta).abs() < 1e-12);

    let mut command = MotorCommand::default();
    out.steering().write_to(&mut command);
    assert_eq!(command.theta_rad, theta);
    assert_eq!(command.v_cm_s, out.v_cm_s());
    assert_eq!(command.omega_rad_s, out.omega_rad_s());
    assert_eq!(command.phi, out.phi().unwrap());
    assert_eq!(command.admissible, 1);
    assert_eq!(command.composed, out.modules());
}

#[test]
fn speed_and_turn_are_clamped_to_the_robots_limits() {
    let config = ComposerConfig {
        k_v: 10.0,
        k_omega: 10.0,
        ..ComposerConfig::DEFAULT
    };
    let out = compose_paper(&config, paper_inputs(false, false));
    assert_eq!(out.v_cm_s(), 30.0);
    assert_eq!(out.omega_rad_s(), -2.0);
}

#[test]
fn subsumption_lets_the_highest_claiming_layer_decide_alone() {
    // (Avoid claims, Compass claims, decider, its PF, its TF)
    let cases = [
        (true, true, ModuleId::AVOID, AVOID_PF, AVOID_TF),
        (true, false, ModuleId::AVOID, AVOID_PF, AVOID_TF),
        (false, true, ModuleId::COMPASS, COMPASS_PF, COMPASS_TF),
        // Nobody claims: the bottom layer runs.
        (false, false, ModuleId::MAPNAVI, MAPNAVI_PF, MAPNAVI_TF),
    ];
    let config = ComposerConfig::with_method(Method::Subsumption);
    for (avoid_claims, compass_claims, decider, pf, tf) in cases {
        let out = compose_paper(&config, paper_inputs(avoid_claims, compass_claims));
        assert_eq!(out.decided_by(), Some(decider));
        let positive: Vec<f64> = pf.iter().map(|&f| f.max(0.0)).collect();
        assert_row(decider.name(), out.composed(), &positive);
        assert_row(decider.name(), out.speed_cap().unwrap(), &tf);
        assert_eq!(out.modules().len(), 3, "every layer was considered");
    }
}

#[test]
fn subsumption_picks_the_lowest_claiming_id_whatever_the_input_order() {
    let config = ComposerConfig::with_method(Method::Subsumption);
    let [avoid, compass, mapnavi] = paper_inputs(false, true);
    let mapnavi = mapnavi.with_claim(true);
    let out = compose_paper(&config, [mapnavi, compass, avoid]);
    assert_eq!(out.decided_by(), Some(ModuleId::COMPASS));
    let out = compose_paper(&config, [mapnavi.with_claim(false), avoid, compass]);
    assert_eq!(out.decided_by(), Some(ModuleId::COMPASS));
}

#[test]
fn no_module_means_stand_still_without_nan() {
    for method in Method::ALL {
        let mut out = Composition::new();
        compose(
            &ComposerConfig::with_method(method),
            DirectionGrid::paper(),
            [],
            &mut out,
        );
        assert!(!out.admissible());
        assert_eq!(out.theta_rad(), 0.0);
        assert_eq!((out.v_cm_s(), out.omega_rad_s()), (0.0, 0.0));
        assert_eq!(out.phi(), None);
        assert_eq!(out.speed_cap(), None);
        assert_eq!(out.decided_by(), None);
        assert_eq!(out.modules(), ModuleMask::EMPTY);
    }
}

#[test]
fn when_every_wish_is_vetoed_the_robot_rotates_toward_the_less_restrained_side() {
    let grid = DirectionGrid::paper();
    let tf = [50.0; 8];
    // (wishes, vetoes, expected θ)
    let cases: [([f64; 8], [f64; 8], f64); 4] = [
        // Wants straight ahead; the left is walled off, the right half restrained.
        (
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, -1.0, -1.0, -1.0, -1.0, -0.5, -0.5, -0.5],
            FRAC_PI_2,
        ),
        // Mirror image: turn left.
        (
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, -0.5, -0.5, -0.5, -1.0, -1.0, -1.0, -1.0],
            -FRAC_PI_2,
        ),
        // Equal restraint both sides: toward the side with more wishes (left).
        (
            [0.0, 0.0, 0.9, 0.0, 1.0, 0.0, 0.0, 0.0],
            [0.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0],
            -FRAC_PI_2,
        ),
        // A full tie: clockwise, to the right.
        (
            [0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            [-1.0; 8],
            FRAC_PI_2,
        ),
    ];
    for (wishes, vetoes, theta) in cases {
        let mut out = Composition::new();
        let inputs = [
            ModuleInput::new(ModuleId::COMPASS, &wishes).with_tf(&tf),
            ModuleInput::new(ModuleId::AVOID, &vetoes).with_tf(&tf),
        ];
        compose(&ComposerConfig::DEFAULT, grid, inputs, &mut out);
        assert!(!out.admissible());
        assert_eq!(out.theta_rad(), theta, "{wishes:?} vetoed by {vetoes:?}");
        assert_eq!(out.v_cm_s(), 0.0);
        assert_eq!(out.omega_rad_s(), 2.0 * theta.signum());
        assert_eq!(out.phi(), Some(50.0));
    }
}

#[test]
fn a_wish_straight_ahead_with_no_speed_there_turns_the_robot_on_the_spot() {
    // Avoid in Rotate allows no speed (TF 0) and MapNavi wants straight ahead: θ, ω and v
    // would stay 0 for ever. The robot turns toward the side holding more F* instead.
    let grid = DirectionGrid::paper();
    let mapnavi = [0.0, 0.0, 0.0, 0.3, 1.0, 0.1, 0.0, 0.0];
    let avoid = [0.0, 0.0, 0.2, 0.2, 0.2, 0.0, 0.0, 0.0];
    let no_speed = [0.0; 8];
    for method in [Method::Pf, Method::PmfAlgebraic] {
        let config = ComposerConfig {
            method,
            ..ComposerConfig::DEFAULT
        };
        let mut out = Composition::new();
        let inputs = [
            ModuleInput::new(ModuleId::AVOID, &avoid).with_tf(&no_speed),
            ModuleInput::new(ModuleId::MAPNAVI, &mapnavi),
        ];
        compose(&config, grid, inputs, &mut out);
        assert!(out.admissible(), "{method:?}");
        assert_eq!(out.phi(), Some(0.0));
        assert_eq!(out.v_cm_s(), 0.0);
        assert_eq!(
            out.theta_rad(),
            -FRAC_PI_2,
            "{method:?}: more F* on the left"
        );
        assert!(out.omega_rad_s() < 0.0);
    }
    // A wish well off the front is turned toward as it is: the rule is for θ near 0 only.
    let off = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let mut out = Composition::new();
    compose(
        &ComposerConfig::DEFAULT,
        grid,
        [ModuleInput::new(ModuleId::COMPASS, &off).with_tf(&no_speed)],
        &mut out,
    );
    assert_eq!(out.theta_rad(), FRAC_PI_2);
}

#[test]
fn everything_forbidden_and_nothing_wanted_still_turns_but_silence_stands_still() {
    let grid = DirectionGrid::paper();
    let tf = [30.0; 8];
    // Avoid forbids all but the right side (restrained by half) and wants nothing: turn right.
    let avoid = [-1.0, -1.0, -1.0, -1.0, -1.0, -0.5, -0.5, -0.5];
    let mut out = Composition::new();
    compose(
        &ComposerConfig::DEFAULT,
        grid,
        [ModuleInput::new(ModuleId::AVOID, &avoid).with_tf(&tf)],
        &mut out,
    );
    assert!(!out.admissible());
    assert_eq!((out.v_cm_s(), out.theta_rad()), (0.0, FRAC_PI_2));
    // Under SA the same lone decider: the same turn.
    let config = ComposerConfig {
        method: Method::Subsumption,
        ..ComposerConfig::DEFAULT
    };
    let mut out = Composition::new();
    compose(
        &config,
        grid,
        [ModuleInput::new(ModuleId::AVOID, &avoid)
            .with_tf(&tf)
            .with_claim(true)],
        &mut out,
    );
    assert_eq!(out.theta_rad(), FRAC_PI_2);
    // Nobody wants or forbids anything: stand still.
    let silent = [0.0; 8];
    let mut out = Composition::new();
    compose(
        &ComposerConfig::DEFAULT,
        grid,
        [ModuleInput::new(ModuleId::AVOID, &silent).with_tf(&tf)],
        &mut out,
    );
    assert_eq!((out.v_cm_s(), out.omega_rad_s()), (0.0, 0.0));
}

#[test]
fn without_any_tf_there_is_no_speed_cap_and_no_forward_speed() {
    let mut out = Composition::new();
    compose_rows(
        &ComposerConfig::DEFAULT,
        DirectionGrid::paper(),
        &[&AVOID_PF, &COMPASS_PF, &MAPNAVI_PF],
        &[],
        &mut out,
    );
    assert!(out.admissible());
    assert!((out.theta_rad() - -0.615).abs() < 1e-3);
    assert_eq!(out.phi(), None);
    assert_eq!(out.speed_cap(), None);
    assert_eq!(out.v_cm_s(), 0.0);
    assert!(out.omega_rad_s() < 0.0);
}

#[test]
fn a_module_without_tf_does_not_cap_the_speed() {
    let mut out = Composition::new();
    compose_rows(
        &ComposerConfig::DEFAULT,
        DirectionGrid::paper(),
        &[&AVOID_PF, &COMPASS_PF, &MAPNAVI_PF],
        &[&COMPASS_TF],
        &mut out,
    );
    assert_row("G*", out.speed_cap().unwrap(), &COMPASS_TF);
}

#[test]
fn gains_scale_wishes_but_never_vetoes() {
    let grid = DirectionGrid::paper();
    let frames = [
        frame(ModuleId::AVOID, &AVOID_PF, &AVOID_TF),
        frame(ModuleId::COMPASS, &COMPASS_PF, &COMPASS_TF),
        frame(ModuleId::MAPNAVI, &MAPNAVI_PF, &MAPNAVI_TF),
    ];
    let refs = [&frames[0], &frames[1], &frames[2]];
    let mut out = Composition::new();
    // Compass tripled: the right-hand wish at π/4 (0.6 + 3·1.0 + 0.2) now beats -π/4.
    let gains = [1.0, 3.0, 1.0];
    compose_frames(&ComposerConfig::DEFAULT, grid, &refs, &gains, &mut out);
    assert!((out.composed()[5] - 3.8).abs() < 1e-12);
    assert!(out.theta_rad() > 0.0, "{}", out.theta_rad());
    // Avoid's gain 0: its wishes vanish, its walls stay.
    let gains = [0.0, 1.0, 1.0];
    compose_frames(&ComposerConfig::DEFAULT, grid, &refs, &gains, &mut out);
    assert_row(
        "F*",
        out.composed(),
        &[0.0, 0.0, 0.0, 1.2, 0.0, 1.2, 0.5, 0.2],
    );
    // Gains missing from the table read as 1.
    compose_frames(&ComposerConfig::DEFAULT, grid, &refs, &[], &mut out);
    assert_row(
        "F*",
        out.composed(),
        &[0.0, 0.0, 0.0, 2.0, 0.0, 1.8, 1.0, 0.2],
    );
}

fn frame(module: ModuleId, pf: &[f64], tf: &[f64]) -> PotentialFrame {
    let mut frame = PotentialFrame::empty(module, DirectionGrid::paper());
    frame.pf_mut().copy_from_slice(pf);
    frame.tf_mut().copy_from_slice(tf);
    frame
}

#[test]
fn out_of_range_and_nan_inputs_are_read_safely() {
    let pf = [f64::NAN, 5.0, -7.0, 0.5, 1.0, 0.0, 0.0, 0.0];
    let tf = [f64::NAN, -3.0, f64::INFINITY, 10.0, 10.0, 0.0, 0.0, 0.0];
    let mut out = Composition::new();
    compose(
        &ComposerConfig::DEFAULT,
        DirectionGrid::paper(),
        [ModuleInput::new(ModuleId::AVOID, &pf)
            .with_tf(&tf)
            .with_gain(f64::INFINITY)],
        &mut out,
    );
    // NaN forbids, 5 reads as 1, -7 as -1; the infinite gain is clamped to MAX_GAIN.
    assert_row(
        "F̄",
        out.restraint(),
        &[0.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    );
    assert_eq!(out.composed()[1], MAX_GAIN);
    assert_eq!(out.speed_cap().unwrap()[..3], [0.0, 0.0, f64::MAX]);
    assert!(out.theta_rad().is_finite() && out.v_cm_s().is_finite());
}

#[test]
fn a_short_row_reads_as_no_opinion_and_no_speed() {
    let mut out = Composition::new();
    compose_rows(
        &ComposerConfig::DEFAULT,
        DirectionGrid::paper(),
        &[&[0.0, 0.0, 0.0, 0.0, 1.0]],
        &[&[10.0; 3]],
        &mut out,
    );
    // Wanted straight ahead, but the missing TF entries allow no speed there: v = 0 and the
    // robot turns on the spot (a tie of F* on both sides: right).
    assert_eq!(out.v_cm_s(), 0.0);
    assert_eq!(out.theta_rad(), FRAC_PI_2);
    assert_row(
        "G*",
        out.speed_cap().unwrap(),
        &[10.0, 10.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
}

#[test]
fn badd_survives_extreme_lambdas_and_tiny_potentials() {
    let grid = DirectionGrid::paper();
    let tiny = [0.0, 0.0, 0.0, 1e-300, 0.0, 5e-301, 0.0, 0.0];
    for lambda in [0.0, 1.0, 20.0, 1e6, f64::INFINITY, -3.0, f64::NAN] {
        let theta = defuzzify(grid, Defuzz::Badd { lambda }, AngleMean::Linear, &tiny).unwrap();
        assert!(
            (-FRAC_PI_4..=FRAC_PI_4).contains(&theta),
            "λ = {lambda}: {theta}"
        );
    }
    let theta = defuzzify(grid, Defuzz::Badd { lambda: 1e6 }, AngleMean::Linear, &tiny).unwrap();
    assert_eq!(theta, -FRAC_PI_4);
    // λ = 0 averages the admissible directions only, never the inadmissible ones.
    let theta = defuzzify(grid, Defuzz::Badd { lambda: 0.0 }, AngleMean::Linear, &tiny).unwrap();
    assert!(theta.abs() < 1e-12);
}

#[test]
fn mom_averages_the_tied_maxima() {
    let grid = DirectionGrid::paper();
    let composed = [0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.5, 0.2];
    let theta = defuzzify(grid, Defuzz::Mom, AngleMean::Linear, &composed).unwrap();
    assert!(theta.abs() < 1e-12);
    let composed = [0.0, 0.0, 0.0, 2.0, 0.0, 1.8, 1.0, 0.2];
    let theta = defuzzify(grid, Defuzz::Mom, AngleMean::Linear, &composed).unwrap();
    assert_eq!(theta, -FRAC_PI_4);
}

#[test]
fn the_circular_mean_averages_across_the_back_where_the_linear_one_cannot() {
    let grid = DirectionGrid::paper();
    // Equal wishes straight behind (-π) and at 3π/4.
    let composed = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let linear = defuzzify(grid, Defuzz::Mom, AngleMean::Linear, &composed).unwrap();
    let circular = defuzzify(grid, Defuzz::Mom, AngleMean::Circular, &composed).unwrap();
    assert!((linear - -PI / 8.0).abs() < 1e-12, "{linear}");
    assert!((circular - 7.0 * PI / 8.0).abs() < 1e-12, "{circular}");
    // Opposite, equal wishes cancel: the circular mean falls back to the linear one.
    let composed = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let circular = defuzzify(grid, Defuzz::Mom, AngleMean::Circular, &composed).unwrap();
    assert!(circular.abs() < 1e-12);
}

#[test]
fn phi_wraps_between_the_last_direction_and_straight_behind() {
    let grid = DirectionGrid::paper();
    let values = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 30.0];
    // Halfway between 3π/4 and π (= -π).
    assert!((interpolate(grid, &values, 7.0 * PI / 8.0) - 20.0).abs() < 1e-9);
    assert_eq!(interpolate(grid, &values, -PI), 10.0);
    assert_eq!(interpolate(grid, &values, f64::NAN), 0.0);
}

// ---------- laws ----------

/// An even grid size in 4..=64 and `modules` rows of PF and TF values in range on it.
fn scene(modules: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Scene> {
    (2usize..=32, modules).prop_flat_map(|(half, m)| {
        let n = 2 * half;
        (
            Just(n),
            prop::collection::vec(prop::collection::vec(-1.0f64..=1.0, n), m),
            prop::collection::vec(prop::collection::vec(0.0f64..=200.0, n), m),
        )
    })
}

type Scene = (usize, Vec<Vec<f64>>, Vec<Vec<f64>>);

fn any_method() -> impl Strategy<Value = Method> {
    prop::sample::select(Method::ALL.to_vec())
}

fn any_config() -> impl Strategy<Value = ComposerConfig> {
    (
        any_method(),
        prop_oneof![
            (0.0f64..=200.0).prop_map(|lambda| Defuzz::Badd { lambda }),
            Just(Defuzz::Mom)
        ],
        prop::sample::select(vec![AngleMean::Linear, AngleMean::Circular]),
    )
        .prop_map(|(method, defuzz, mean)| ComposerConfig {
            method,
            defuzz,
            mean,
            ..ComposerConfig::DEFAULT
        })
}

fn run(config: &ComposerConfig, (n, pfs, tfs): &Scene, gains: &[f64]) -> Composition {
    let grid = DirectionGrid::new(*n).unwrap();
    let inputs = pfs.iter().zip(tfs).enumerate().map(|(k, (pf, tf))| {
        ModuleInput::new(ModuleId(k as u8), pf)
            .with_tf(tf)
            .with_gain(gains.get(k).copied().unwrap_or(1.0))
            .with_claim(k % 2 == 1)
    });
    let mut out = Composition::new();
    compose(config, grid, inputs, &mut out);
    out
}

proptest! {
    #[test]
    fn composed_potential_lies_in_zero_to_m(config in any_config(), scene in scene(0..=6)) {
        let m = scene.1.len() as f64;
        let out = run(&config, &scene, &[]);
        let upper = match config.method {
            Method::Pf => m,
            Method::Subsumption => m.min(1.0),
            _ => 1.0,
        };
        for &c in out.composed() {
            prop_assert!((0.0..=upper + 1e-12).contains(&c), "{c} outside [0, {upper}]");
        }
        for &r in out.restraint() {
            prop_assert!((0.0..=1.0).contains(&r));
        }
    }

    #[test]
    fn a_single_module_composes_to_its_own_positive_part(
        config in any_config(),
        scene in scene(1..=1),
    ) {
        // Exactly: F* = δ+(f), F̄ = 1 - δ-(f) and G* = g, for every method (a direction is
        // never both wished for and restrained by one module).
        let out = run(&config, &scene, &[]);
        let (_, pfs, tfs) = &scene;
        for i in 0..scene.0 {
            prop_assert_eq!(out.composed()[i], pfs[0][i].max(0.0));
            prop_assert_eq!(out.restraint()[i], 1.0 - (-pfs[0][i]).max(0.0));
            prop_assert_eq!(out.speed_cap().unwrap()[i], tfs[0][i]);
        }
    }

    #[test]
    fn a_full_restraint_forbids_its_direction_whatever_the_others_say(
        config in any_config(),
        scene in scene(1..=6),
        veto in any::<prop::sample::Index>(),
        who in any::<prop::sample::Index>(),
    ) {
        let (n, mut pfs, tfs) = scene;
        let direction = veto.index(n);
        // Under SA only the decider's veto counts, so let the decider veto there.
        let vetoer = if config.method == Method::Subsumption {
            let claimers: Vec<usize> = (0..pfs.len()).filter(|k| k % 2 == 1).collect();
            claimers.first().copied().unwrap_or(pfs.len() - 1)
        } else {
            who.index(pfs.len())
        };
        pfs[vetoer][direction] = -1.0;
        let out = run(&config, &(n, pfs, tfs), &[2.0, 0.5, 1.0]);
        prop_assert_eq!(out.composed()[direction], 0.0);
        prop_assert_eq!(out.restraint()[direction], 0.0);
    }

    #[test]
    fn theta_and_phi_stay_on_the_grid_and_nothing_is_nan(
        config in any_config(),
        scene in scene(0..=6),
        gains in prop::collection::vec(0.0f64..=10.0, 6),
    ) {
        let out = run(&config, &scene, &gains);
        let grid = out.grid();
        let theta = out.theta_rad();
        prop_assert!((-PI..PI).contains(&theta), "θ = {theta}");
        for row in [out.activation(), out.restraint(), out.composed()] {
            prop_assert!(row.iter().all(|x| x.is_finite()));
        }
        prop_assert!(out.v_cm_s().is_finite() && out.omega_rad_s().is_finite());
        prop_assert!((0.0..=config.max_speed_cm_s).contains(&out.v_cm_s()));
        if let (Some(phi), Some(cap)) = (out.phi(), out.speed_cap()) {
            let position = (theta + PI) / grid.spacing_rad();
            let lower = (position.floor() as usize) % grid.len();
            let upper = (lower + 1) % grid.len();
            let (a, b) = (cap[lower], cap[upper]);
            prop_assert!(a.min(b) <= phi && phi <= a.max(b), "φ = {phi} not in [{a}, {b}]");
        } else {
            prop_assert!(scene.1.is_empty());
        }
        prop_assert_eq!(out.admissible(), out.composed().iter().any(|&c| c > 0.0));
        if !out.admissible() {
            prop_assert_eq!(out.v_cm_s(), 0.0);
        }
    }

    #[test]
    fn mom_picks_the_maximal_direction_when_it_is_unique(
        n_half in 2usize..=32,
        values in prop::collection::vec(-1.0f64..=0.99, 64),
        peak in any::<prop::sample::Index>(),
        mean in prop::sample::select(vec![AngleMean::Linear, AngleMean::Circular]),
    ) {
        let grid = DirectionGrid::new(2 * n_half).unwrap();
        let peak = peak.index(grid.len());
        let mut pf = values[..grid.len()].to_vec();
        pf[peak] = 1.0;
        let config = ComposerConfig { defuzz: Defuzz::Mom, mean, ..ComposerConfig::DEFAULT };
        let mut out = Composition::new();
        // A speed everywhere, so θ is the defuzzifier's (not the turn on the spot's).
        let tf = [10.0; 64];
        let input = ModuleInput::new(ModuleId::COMPASS, &pf).with_tf(&tf[..grid.len()]);
        compose(&config, grid, [input], &mut out);
        let error = frames::angle_difference(grid.angle(peak), out.theta_rad()).abs();
        prop_assert!(error < 1e-9, "θ = {}, peak at {}", out.theta_rad(), grid.angle(peak));
    }

    #[test]
    fn interpolation_lies_between_the_neighbouring_values(
        n_half in 2usize..=32,
        values in prop::collection::vec(0.0f64..=1e3, 64),
        angle in -10.0f64..10.0,
    ) {
        let grid = DirectionGrid::new(2 * n_half).unwrap();
        let values = &values[..grid.len()];
        let phi = interpolate(grid, values, angle);
        let wrapped = if (-PI..PI).contains(&angle) { angle } else { wrap_angle(angle) };
        let position = (wrapped + PI) / grid.spacing_rad();
        let lower = (position.floor() as usize) % grid.len();
        let upper = (lower + 1) % grid.len();
        let (a, b) = (values[lower], values[upper]);
        prop_assert!(a.min(b) <= phi && phi <= a.max(b));
    }
}
