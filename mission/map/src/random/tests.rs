use super::*;
use crate::obstacle;
use std::collections::BTreeSet;

/// The seeds every test tries.
const SEEDS: std::ops::Range<u64> = 0..200;

#[test]
fn every_seed_gives_a_world_the_scenario_loader_accepts_the_same_every_time() {
    for noisy in [false, true] {
        for seed in SEEDS {
            let world = generate(seed, noisy).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert_eq!(world.choices.attempt, 0, "seed {seed} noisy {noisy}");
            let again = generate(seed, noisy).unwrap();
            assert_eq!(world, again, "seed {seed} noisy {noisy}");
            let scenario = scenario::parse(&world.toml, &format!("random-{seed}"))
                .unwrap_or_else(|e| panic!("{e}\n{}", world.toml));
            let choices = &world.choices;
            assert_eq!(scenario.name, choices.name());
            assert_eq!(scenario.layout.graph.nodes().len(), choices.landmarks);
            assert_eq!(scenario.layout.graph.arcs().len(), choices.arcs);
            assert_eq!(scenario.layout.obstacles.len(), choices.obstacles);
            assert_eq!(
                scenario.layout.options.corridor_width_cm,
                choices.corridor_width_cm
            );
            assert_eq!(scenario.max_steps, choices.max_steps);
            // The mission starts at the landmark beside the start and ends at the goal, along
            // the route the generator measured.
            let name = |id: frames::LandmarkId| id.to_string().chars().next().unwrap();
            assert_eq!(name(scenario.path[0]), choices.start_landmark);
            assert_eq!(name(*scenario.path.last().unwrap()), choices.goal);
            let route = scenario.layout.graph.path_length(&scenario.path).unwrap();
            assert!((route - choices.route_cm).abs() < 1e-6, "seed {seed}");
            assert_eq!(scenario.layout.start.between[0].1, 50.0);
            // Every block leaves a way past it (the loader checks it too).
            obstacle::check(&scenario.layout, scenario.robot.radius_cm).unwrap();
        }
    }
}

#[test]
fn clean_worlds_have_the_default_noise_and_no_rotation_and_noisy_ones_their_own() {
    for seed in SEEDS.take(50) {
        let clean = scenario::parse(&generate(seed, false).unwrap().toml, "clean").unwrap();
        assert_eq!(clean.noise, NoiseConfig::default());
        assert_eq!(clean.map_rotation_rad, 0.0);
        assert!(!generate(seed, false).unwrap().toml.contains("[noise]"));

        let world = generate(seed, true).unwrap();
        let noisy = scenario::parse(&world.toml, "noisy").unwrap();
        let noise = noisy.noise;
        assert_eq!(Some(noise), world.choices.noise);
        assert!((1.5..=3.0).contains(&noise.psd_sd_cm));
        assert!((2.0..=4.0).contains(&noise.compass_sd_deg));
        assert!((0.04..=0.08).contains(&noise.wheel_slip_sd));
        assert_eq!(noise.start_position_sd_cm, 5.0);
        assert_eq!(noise.start_heading_sd_deg, 5.0);
        assert!(noisy.map_rotation_rad.to_degrees().abs() <= 10.0 + 1e-9);
        // The clean and noisy worlds of a seed are the same map.
        assert_eq!(noisy.layout.world, clean.layout.world);
        assert_eq!(noisy.layout.graph, clean.layout.graph);
    }
}

#[test]
fn worlds_vary_from_seed_to_seed() {
    let worlds: Vec<Choices> = SEEDS
        .map(|seed| generate(seed, true).unwrap().choices)
        .collect();
    let grids: BTreeSet<(usize, usize)> = worlds.iter().map(|c| (c.columns, c.rows)).collect();
    let widths: BTreeSet<u64> = worlds.iter().map(|c| c.corridor_width_cm as u64).collect();
    let blocks: BTreeSet<usize> = worlds.iter().map(|c| c.obstacles).collect();
    let rotations: BTreeSet<i64> = worlds
        .iter()
        .map(|c| (c.map_rotation_deg * 10.0).round() as i64)
        .collect();
    let arrows: BTreeSet<char> = worlds.iter().map(|c| c.start_arrow).collect();
    assert_eq!(grids.len(), 9, "{grids:?}");
    assert_eq!(widths.len(), 9, "{widths:?}");
    assert_eq!(blocks, BTreeSet::from([0, 1, 2, 3]));
    assert!(rotations.len() > 50, "{rotations:?}");
    assert_eq!(arrows.len(), 4);
    // Some worlds leave grid nodes out, some carry lines straight through unnamed nodes.
    assert!(worlds.iter().any(|c| c.nodes < c.columns * c.rows));
    assert!(worlds.iter().any(|c| c.landmarks < c.nodes));
    let texts: BTreeSet<String> = SEEDS
        .map(|seed| generate(seed, false).unwrap().toml)
        .collect();
    assert_eq!(texts.len(), SEEDS.count());
}

#[test]
fn blocks_stand_off_landmarks_the_start_and_each_other_and_leave_forty_centimetres() {
    for seed in SEEDS {
        let world = generate(seed, false).unwrap();
        let scenario = scenario::parse(&world.toml, "blocks").unwrap();
        let layout = &scenario.layout;
        let cell = layout.options.cell_cm;
        let width = layout.options.corridor_width_cm;
        for (i, block) in layout.obstacles.iter().enumerate() {
            assert!((width - block.width_cm) / 2.0 >= 40.0, "seed {seed}");
            for node in layout.graph.nodes() {
                let d = block.centre - node.position;
                assert!(d.x.abs() + d.y.abs() >= 2.0 * cell - 1e-9, "seed {seed}");
            }
            let d = block.centre - layout.start.position;
            assert!(d.x.abs() + d.y.abs() >= 2.0 * cell - 1e-9, "seed {seed}");
            for other in &layout.obstacles[i + 1..] {
                let d = block.centre - other.centre;
                assert!(d.x.abs() + d.y.abs() >= 2.0 * cell - 1e-9, "seed {seed}");
            }
        }
    }
}

#[test]
fn the_text_says_how_it_was_made() {
    let world = generate(7, true).unwrap();
    assert!(
        world
            .toml
            .starts_with("# Generated by `pfnav map random --seed 7 --noisy`: a corridor world"),
        "{}",
        world.toml
    );
    assert!(world.toml.contains("# seed 7: "), "{}", world.toml);
    assert!(world.toml.contains("\n[noise]\n"), "{}", world.toml);
    let clean = generate(7, false).unwrap();
    assert!(
        clean
            .toml
            .starts_with("# Generated by `pfnav map random --seed 7`: ")
    );
    assert_eq!(clean.choices.name(), "random-7");
    assert_eq!(world.choices.name(), "random-7-noisy");
    // Every comment line of the header is short enough to read.
    for line in world.toml.lines().take_while(|line| line.starts_with('#')) {
        assert!(line.chars().count() <= 100, "{line}");
    }
}
