//! A scenario's parameters (`[modules.*]`, `[composer]`) reach the in-process engine: a changed
//! value changes the trajectory, the defaults written out change nothing, and the composer the
//! engine builds (the one a record's header keeps) has the values given.

use map::scenario::{self, Scenario};
use mission::engine::{Engine, RunMethod, RunOptions};

/// The built-in `small` scenario with `extra` appended.
fn small_with(extra: &str) -> Scenario {
    let source = format!(
        "{}\n{extra}\n",
        scenario::find_builtin("small").unwrap().source
    );
    scenario::parse(&source, "small-with-parameters.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn hash(scenario: &Scenario, method: RunMethod) -> String {
    let options = RunOptions {
        method,
        seed: 1,
        keep_trajectory: false,
    };
    let summary = Engine::new(scenario, options).unwrap().run_to_end().0;
    assert!(summary.reached_goal, "{}: {summary:?}", scenario.name);
    summary.trajectory_hash
}

#[test]
fn each_section_changes_the_trajectory_and_the_defaults_written_out_do_not() {
    let reference = hash(&small_with(""), RunMethod::Pf);
    assert_eq!(
        reference,
        hash(&scenario::load("small").unwrap(), RunMethod::Pf)
    );
    // Every default written out is no change at all.
    let defaults = small_with(
        "[modules.avoid]\nreaction_cm = 60\nstop_margin_cm = 5\n[modules.mapnavi]\nlost_ticks = 40\n\
         [modules.mapnavi.heading]\ncompass_sd_deg = 0\n[modules.compass.heading]\n\
         wheel_slip_sd = 0.08\nwheel_base_cm = 20\n\
         [composer]\nlambda = 20\nk_v = 0.5\nk_omega = 1.5\nmax_speed_cm_s = 30\n",
    );
    assert_eq!(hash(&defaults, RunMethod::Pf), reference);
    for extra in [
        "[modules.avoid]\nreaction_cm = 40",
        "[modules.avoid]\nstop_margin_cm = 6",
        "[composer]\nk_v = 0.6",
        "[composer]\nk_omega = 1.0",
        "[modules.mapnavi]\ntf_cm = [60, 45, 3, 0, 0]",
        "[modules.compass.heading]\ncompass_sd_deg = 4",
        "[modules.mapnavi.heading]\ncompass_sd_deg = 4",
    ] {
        assert_ne!(
            hash(&small_with(extra), RunMethod::Pf),
            reference,
            "{extra} changed nothing"
        );
    }
}

#[test]
fn the_engines_composer_has_the_scenarios_composer_parameters() {
    let scenario =
        small_with("[composer]\nlambda = 8\nk_v = 0.6\nmax_turn_rad_s = 1.5\nmean = \"circular\"");
    let config = RunMethod::Pf.composer_config(&scenario);
    assert_eq!(config.defuzz, composer::Defuzz::Badd { lambda: 8.0 });
    assert_eq!(config.k_v, 0.6);
    assert_eq!(config.k_omega, composer::ComposerConfig::DEFAULT.k_omega);
    assert_eq!(config.max_speed_cm_s, scenario.robot.max_speed_cm_s);
    assert_eq!(config.max_turn_rad_s, 1.5);
    assert_eq!(config.mean, composer::AngleMean::Circular);
    // Mean of maxima has no λ.
    let mom = RunMethod::PfMom.composer_config(&scenario);
    assert_eq!(mom.defuzz, composer::Defuzz::Mom);
    assert_eq!(mom.k_v, 0.6);
}
