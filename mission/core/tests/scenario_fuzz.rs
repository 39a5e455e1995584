//! Fuzzing scenario files: whatever the TOML says, the loader (`pfnav map check`, and
//! every command that loads a scenario) answers with a scenario or an error, never a panic or a
//! hang; and a scenario it accepts is one the run accepts: within every bound, its engine (the
//! plant and the mission) starts and steps. This is the law that makes `map check` the one
//! validator: nothing `pfnav run` refuses passes it.

use map::bounds::{self, MAP_ROTATION_DEG};
use map::scenario::{self, Scenario, ScenarioError};
use mission::engine::{Engine, RunMethod, RunOptions};
use proptest::prelude::*;
use std::time::{Duration, Instant};

/// The longest a load and a short run may take, even in a debug build on a loaded machine: far
/// above what any case needs (milliseconds), far below a hang.
const PATIENCE: Duration = Duration::from_secs(10);

/// A number as a mistake might write it in TOML: anything, often out of range or absurd.
fn wild_number() -> BoxedStrategy<String> {
    prop_oneof![
        3 => (-100.0..300.0f64).prop_map(|v| format!("{v:?}")),
        2 => (0i64..1500).prop_map(|v| v.to_string()),
        2 => prop::sample::select(vec![
            "nan", "inf", "-inf", "1e300", "-1e300", "0", "-0.0", "5e-324", "-1", "1e9", "0.5",
            "\"12\"", "[1, 2]",
        ])
        .prop_map(str::to_owned),
    ]
    .boxed()
}

/// A value for a key with plausible values from `low` to `high` (whole numbers when `whole`):
/// mostly plausible, sometimes wild.
fn value(low: f64, high: f64, whole: bool) -> BoxedStrategy<String> {
    let plausible = (low..=high).prop_map(move |v| {
        if whole {
            format!("{}", v.round() as i64)
        } else {
            format!("{v:?}")
        }
    });
    prop_oneof![3 => plausible, 1 => wild_number()].boxed()
}

/// A setting of a scenario: its key, and plausible values (whole numbers when marked).
type Key = (&'static str, f64, f64, bool);

/// `key = value` lines for a random few of `keys` (each given one time in six).
fn settings(keys: &'static [Key]) -> BoxedStrategy<String> {
    let lines: Vec<_> = keys
        .iter()
        .map(|&(key, low, high, whole)| {
            prop::option::weighted(1.0 / 6.0, value(low, high, whole))
                .prop_map(move |value| value.map(|value| format!("{key} = {value}\n")))
        })
        .collect();
    lines
        .prop_map(|lines| lines.into_iter().flatten().collect())
        .boxed()
}

/// A landmark name as a path might give it.
fn name() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "1", "2", "3", "4", "5", "6", "7", "8", "9", "A", "C", "S", "a", "10", "", "\u{a0}",
    ])
    .prop_map(|name| format!("\"{name}\""))
}

/// The drawing and path (or goal) of a built-in scenario, or a path of random names.
fn drawing_and_path() -> impl Strategy<Value = String> {
    let builtin = (0..scenario::builtin().len()).prop_map(|index| {
        let source = scenario::builtin()[index].source;
        let start = source.find("drawing = '''").unwrap();
        let end = start + 13 + source[start + 13..].find("'''").unwrap() + 3;
        let route = source
            .lines()
            .find(|line| line.starts_with("path = ") || line.starts_with("goal = "))
            .unwrap();
        (route.to_owned(), source[start..end].to_owned())
    });
    let path = prop_oneof![
        4 => Just(None),
        1 => prop::collection::vec(name(), 0..6)
            .prop_map(|names| Some(format!("path = [{}]", names.join(", ")))),
        1 => name().prop_map(|name| Some(format!("goal = {name}"))),
    ];
    (builtin, path)
        .prop_map(|((route, drawing), path)| format!("{}\n{drawing}\n", path.unwrap_or(route)))
}

/// `[[obstacles]]` entries, at landmarks or drawn cells, with random offsets and sizes.
fn obstacles() -> impl Strategy<Value = String> {
    let entry = (
        prop_oneof![
            name().prop_map(|name| format!("at = {name}")),
            (0usize..40, 0usize..40)
                .prop_map(|(line, column)| format!("line = {line}\ncolumn = {column}")),
        ],
        prop::option::of((value(-60.0, 60.0, false), value(-60.0, 60.0, false))),
        prop::option::of(value(5.0, 40.0, false)),
    )
        .prop_map(|(place, offset, size)| {
            let mut entry = format!("[[obstacles]]\n{place}\n");
            if let Some((x, y)) = offset {
                entry.push_str(&format!("offset_cm = [{x}, {y}]\n"));
            }
            if let Some(size) = size {
                entry.push_str(&format!("size_cm = {size}\n"));
            }
            entry
        });
    let entries = prop_oneof![3 => Just(0usize..1), 1 => Just(1usize..3)]
        .prop_flat_map(move |count| prop::collection::vec(entry.clone(), count));
    entries.prop_map(|entries| entries.concat())
}

/// A whole scenario file: random top-level sizes, a built-in drawing, a path, the start, robot
/// and noise tables, parameters, obstacles.
fn scenario_text() -> impl Strategy<Value = String> {
    (
        settings(&[
            ("cell_cm", 20.0, 100.0, false),
            ("corridor_width_cm", 40.0, 200.0, false),
            ("obstacle_cm", 5.0, 40.0, false),
            ("landmark_observable_cm", 100.0, 300.0, false),
            ("landmark_near_cm", 5.0, 50.0, false),
            ("map_rotation_deg", -30.0, 30.0, false),
            ("max_steps", 1.0, 3000.0, true),
        ]),
        drawing_and_path(),
        settings(&[("heading_deg", -360.0, 360.0, false)]),
        settings(&[
            ("radius_cm", 5.0, 20.0, false),
            ("wheel_base_cm", 5.0, 20.0, false),
            ("max_speed_cm_s", 5.0, 100.0, false),
            ("max_accel_cm_s2", 10.0, 500.0, false),
            ("max_turn_rad_s", 0.5, 5.0, false),
            ("max_turn_accel_rad_s2", 1.0, 50.0, false),
            ("directions", 4.0, 16.0, true),
            ("psd_min_range_cm", 1.0, 30.0, false),
            ("psd_max_range_cm", 40.0, 200.0, false),
        ]),
        settings(&[
            ("psd_sd_cm", 0.0, 10.0, false),
            ("compass_sd_deg", 0.0, 10.0, false),
            ("start_position_sd_cm", 0.0, 10.0, false),
            ("start_heading_sd_deg", 0.0, 10.0, false),
            ("wheel_slip_sd", 0.0, 0.2, false),
        ]),
        obstacles(),
        settings(&[
            ("reaction_cm", 20.0, 100.0, false),
            ("stop_margin_cm", 2.0, 6.0, false),
            ("rotate_enter_front_cm", 6.0, 20.0, false),
            ("memory_ticks", 0.0, 400.0, true),
            ("pass_abandon_rad", 1.0, 3.0, false),
            ("centre_gain", 0.0, 1.0, false),
        ]),
        settings(&[("lost_ticks", 10.0, 100.0, true)]),
        settings(&[
            ("lambda", 1.0, 50.0, false),
            ("k_v", 0.2, 1.5, false),
            ("k_omega", 0.5, 3.0, false),
            ("max_speed_cm_s", 5.0, 30.0, false),
        ]),
    )
        .prop_map(
            |(top, route, start, robot, noise, obstacles, avoid, mapnavi, composer)| {
                format!(
                    "{top}{route}[start]\n{start}[robot]\n{robot}[noise]\n{noise}\
                     [modules.avoid]\n{avoid}[modules.mapnavi]\n{mapnavi}[composer]\n\
                     {composer}{obstacles}"
                )
            },
        )
}

/// What an accepted scenario must be: within every bound, and runnable: its engine starts (the
/// plant's and the mission's own checks) and steps with a finite pose.
fn check_accepted(scenario: &Scenario, seed: u64, method: RunMethod) -> Result<(), TestCaseError> {
    prop_assert!(bounds::check_options(&scenario.layout.options).is_ok());
    prop_assert!(bounds::check_robot(&scenario.robot).is_ok());
    prop_assert!(bounds::check_noise(&scenario.noise).is_ok());
    prop_assert!(bounds::check_parameters(&scenario.params, &scenario.robot).is_ok());
    prop_assert!(bounds::max_steps(scenario.tick_period).contains(&scenario.max_steps));
    prop_assert!(
        MAP_ROTATION_DEG
            .check(scenario.map_rotation_rad.to_degrees())
            .is_ok()
    );
    prop_assert!(scenario.layout.graph.check_path(&scenario.path).is_ok());
    let options = RunOptions {
        method,
        seed,
        keep_trajectory: false,
    };
    let mut engine = Engine::new(scenario, options)
        .map_err(|error| TestCaseError::fail(format!("the run refused it: {error}")))?;
    for _ in 0..40 {
        if engine.is_done() {
            break;
        }
        engine.step();
        let pose = engine.plant().pose();
        prop_assert!(pose.position.x.is_finite() && pose.position.y.is_finite());
    }
    Ok(())
}

/// Loads `text`, checks what came back, and that it came back in time.
fn load_and_check(text: &str, seed: u64, method: RunMethod) -> Result<(), TestCaseError> {
    let started = Instant::now();
    match scenario::parse(text, "fuzz.toml") {
        Ok(scenario) => check_accepted(&scenario, seed, method)?,
        Err(error) => {
            let message = error.to_string();
            prop_assert!(message.starts_with("fuzz.toml: "), "{}", message);
            // The simulator's refusal is the loader's last resort: reaching it means a check
            // of the loader's own, with its better message, is missing.
            prop_assert!(!matches!(error, ScenarioError::Plant { .. }), "{}", message);
        }
    }
    prop_assert!(started.elapsed() < PATIENCE, "took {:?}", started.elapsed());
    Ok(())
}

fn method() -> impl Strategy<Value = RunMethod> {
    prop::sample::select(RunMethod::ALL.to_vec())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Random sizes, robots, noise, paths and obstacles on the built-in drawings.
    #[test]
    fn a_scenario_that_loads_is_within_every_bound_and_runs(
        text in scenario_text(),
        seed in any::<u64>(),
        method in method(),
    ) {
        load_and_check(&text, seed, method)?;
    }

    /// A built-in scenario file with characters inserted, deleted or replaced anywhere.
    #[test]
    fn a_built_in_scenario_with_characters_changed_loads_or_is_refused_never_panics(
        which in 0..scenario::builtin().len(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), 0u8..3, any::<char>()), 1..8),
        seed in any::<u64>(),
        method in method(),
    ) {
        let mut text: Vec<char> = scenario::builtin()[which].source.chars().collect();
        for (at, kind, c) in edits {
            let at = at.index(text.len());
            match kind {
                0 => text.insert(at, c),
                1 => { text.remove(at); }
                _ => text[at] = c,
            }
        }
        let text: String = text.into_iter().collect();
        load_and_check(&text, seed, method)?;
    }
}

/// The generator reaches both sides: some generated scenarios load, many are refused, so the
/// properties above are not vacuous.
#[test]
fn the_generated_scenarios_are_both_accepted_and_refused() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = scenario_text();
    let (mut accepted, mut refused) = (0, 0);
    for _ in 0..200 {
        let text = strategy.new_tree(&mut runner).unwrap().current();
        match scenario::parse(&text, "fuzz.toml") {
            Ok(_) => accepted += 1,
            Err(_) => refused += 1,
        }
    }
    assert!(
        accepted >= 20 && refused >= 20,
        "{accepted} accepted, {refused} refused"
    );
}
