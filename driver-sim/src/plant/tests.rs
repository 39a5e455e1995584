//! Unit tests of the plant: sensors against known geometry, kinematics, collisions, determinism.

use super::*;
use crate::world::{Landmark, Wall};
use frames::TickPeriod;

/// The paper's step, s.
const TICK_SECONDS: f64 = 0.05;
use nalgebra::Point2;
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

const QUIET: NoiseConfig = NoiseConfig {
    psd_sd_cm: 0.0,
    compass_sd_deg: 0.0,
    start_position_sd_cm: 0.0,
    start_heading_sd_deg: 0.0,
    wheel_slip_sd: 0.0,
};

/// A corridor 100 cm wide along the y axis, from y = -1000 to 1000, open at both ends.
fn corridor() -> World {
    World {
        walls: vec![
            Wall::new(-50.0, -1000.0, -50.0, 1000.0),
            Wall::new(50.0, -1000.0, 50.0, 1000.0),
        ],
        landmarks: vec![],
    }
}

/// A closed box from (-w, -h) to (w, h).
fn boxed(w: f64, h: f64) -> Vec<Wall> {
    vec![
        Wall::new(-w, -h, w, -h),
        Wall::new(w, -h, w, h),
        Wall::new(w, h, -w, h),
        Wall::new(-w, h, -w, -h),
    ]
}

/// A robot that reaches any velocity in one tick, so kinematics tests start at steady state fast.
fn nimble() -> RobotConfig {
    RobotConfig {
        max_accel_cm_s2: 1e6,
        max_turn_accel_rad_s2: 1e6,
        ..RobotConfig::default()
    }
}

fn quiet_plant(world: World, robot: RobotConfig, start: Pose) -> Plant {
    Plant::new(world, robot, QUIET, start, 1).unwrap()
}

fn command(v_cm_s: f64, omega_rad_s: f64) -> MotorCommand {
    MotorCommand {
        v_cm_s,
        omega_rad_s,
        ..MotorCommand::default()
    }
}

fn landmark(id: u8, x: f64, y: f64) -> Landmark {
    Landmark {
        id: LandmarkId(id),
        position: Point2::new(x, y),
        observable_radius_cm: 150.0,
        near_radius_cm: 15.0,
    }
}

fn assert_close(got: f64, want: f64, tolerance: f64, what: &str) {
    assert!(
        (got - want).abs() <= tolerance,
        "{what}: got {got}, want {want}"
    );
}

#[test]
fn psds_on_a_16_direction_grid_read_a_100_cm_corridor_exactly() {
    let robot = RobotConfig {
        directions: 16,
        ..RobotConfig::default()
    };
    let mut plant = quiet_plant(corridor(), robot, Pose::new(0.0, 0.0, 0.0));
    let frame = plant.sense(0);
    assert_eq!(frame.ranges().len(), 16);
    for (i, &range) in frame.ranges().iter().enumerate() {
        let theta = plant.grid().angle(i);
        let to_side_wall = 50.0 / theta.sin().abs();
        let want = to_side_wall.clamp(10.0, 80.0);
        assert_close(range, want, 1e-9, &format!("psd {i} at {theta:.3} rad"));
    }
    assert_close(frame.ranges()[4], 50.0, 1e-9, "left side");
    assert_close(frame.ranges()[12], 50.0, 1e-9, "right side");
    assert_eq!(frame.ranges()[8], 80.0, "straight ahead is open");
}

#[test]
fn psds_read_a_wall_ahead_and_clamp_to_the_sensor_range() {
    // (wall distance ahead, robot radius, expected front reading)
    let cases = [
        (30.0, 12.0, 30.0),
        (79.5, 12.0, 79.5),
        (120.0, 12.0, 80.0),
        (7.0, 5.0, 10.0),
    ];
    for (ahead, radius_cm, want) in cases {
        let mut world = corridor();
        world.walls.push(Wall::new(-50.0, ahead, 50.0, ahead));
        let robot = RobotConfig {
            radius_cm,
            ..RobotConfig::default()
        };
        let mut plant = quiet_plant(world, robot, Pose::new(0.0, 0.0, 0.0));
        let frame = plant.sense(0);
        assert_close(
            frame.ranges()[plant.grid().front()],
            want,
            1e-9,
            &format!("wall at {ahead}"),
        );
    }
}

#[test]
fn psds_turn_with_the_robot() {
    // Facing east in the north-running corridor: the front PSD sees the east wall.
    let mut plant = quiet_plant(
        corridor(),
        RobotConfig::default(),
        Pose::new(0.0, 0.0, FRAC_PI_2),
    );
    let frame = plant.sense(0);
    let grid = plant.grid();
    assert_close(frame.ranges()[grid.front()], 50.0, 1e-9, "front");
    assert_close(frame.ranges()[0], 50.0, 1e-9, "behind");
    assert_eq!(
        frame.ranges()[grid.nearest(FRAC_PI_2)],
        80.0,
        "right faces south, open"
    );
}

#[test]
fn psd_noise_is_applied_before_clamping() {
    let noise = NoiseConfig {
        psd_sd_cm: 5.0,
        ..QUIET
    };
    let mut plant = Plant::new(
        corridor(),
        RobotConfig::default(),
        noise,
        Pose::new(0.0, 0.0, 0.0),
        3,
    )
    .unwrap();
    let mut side_readings = Vec::new();
    for tick in 0..200 {
        let frame = plant.sense(tick);
        assert_eq!(
            frame.ranges()[plant.grid().front()],
            80.0,
            "open reads max despite noise"
        );
        for &r in frame.ranges() {
            assert!((10.0..=80.0).contains(&r));
        }
        side_readings.push(frame.ranges()[2]);
    }
    let mean = side_readings.iter().sum::<f64>() / side_readings.len() as f64;
    assert_close(mean, 50.0, 1.5, "mean of noisy side readings");
    assert!(side_readings.iter().any(|&r| r != 50.0));
}

#[test]
fn compass_reads_the_true_heading_wrapped_to_half_open_range() {
    for (heading, want) in [(0.3, 0.3), (3.5, 3.5 - 2.0 * PI), (-PI, -PI), (PI, -PI)] {
        let mut plant = quiet_plant(
            corridor(),
            RobotConfig::default(),
            Pose::new(0.0, 0.0, heading),
        );
        assert_close(
            plant.sense(0).compass_rad,
            want,
            1e-12,
            &format!("heading {heading}"),
        );
    }
    let noise = NoiseConfig {
        compass_sd_deg: 10.0,
        ..QUIET
    };
    let mut plant = Plant::new(
        corridor(),
        RobotConfig::default(),
        noise,
        Pose::new(0.0, 0.0, PI - 0.01),
        9,
    )
    .unwrap();
    let readings: Vec<f64> = (0..200).map(|t| plant.sense(t).compass_rad).collect();
    assert!(readings.iter().all(|r| (-PI..PI).contains(r)));
    assert!(
        readings.iter().any(|&r| r < 0.0),
        "noise carries some readings across ±π"
    );
}

#[test]
fn sensor_frame_header_carries_the_tick_and_its_nominal_time() {
    let mut plant = quiet_plant(corridor(), RobotConfig::default(), Pose::new(0.0, 0.0, 0.0));
    let frame = plant.sense(7);
    assert_eq!(frame.header.tick, 7);
    assert_eq!(frame.header.stamp_ns, 7 * 50_000_000);
    assert_eq!(frame.tick_us, 50_000);
    let pose = plant.pose_frame(7);
    assert_eq!(
        (pose.header.tick, pose.x_cm, pose.y_cm, pose.collisions),
        (7, 0.0, 0.0, 0)
    );

    // At a 2 ms period the same tick is 14 ms into the run, and the frame says its period.
    let mut fast = quiet_plant(corridor(), RobotConfig::default(), Pose::new(0.0, 0.0, 0.0))
        .with_tick_period(TickPeriod::from_ms(2).unwrap());
    let frame = fast.sense(7);
    assert_eq!(frame.header.stamp_ns, 14_000_000);
    assert_eq!(frame.tick_period(), TickPeriod::from_ms(2).unwrap());
    assert_eq!(fast.pose_frame(7).header.stamp_ns, 14_000_000);
}

#[test]
fn landmark_sector_is_the_receiver_facing_its_bearing() {
    // (bearing of the landmark from the robot, clockwise from north; robot heading; sector)
    let cases = [
        (0.0, 0.0, 0),
        (29.0, 0.0, 0),
        (-29.0, 0.0, 0),
        (50.0, 0.0, 1),
        (60.0, 0.0, 1),
        (100.0, 0.0, 2),
        (120.0, 0.0, 2),
        (180.0, 0.0, 3),
        (-170.0, 0.0, 3),
        (-120.0, 0.0, 4),
        (-60.0, 0.0, 5),
        (-50.0, 0.0, 5),
        // The robot faces east: a landmark due north is to its left.
        (10.0, 90.0, 5),
        (90.0, 90.0, 0),
        (-70.0, 170.0, 2),
    ];
    for (bearing_deg, heading_deg, want) in cases {
        let offset = bearing_vector(f64::to_radians(bearing_deg)) * 100.0;
        let world = World {
            walls: vec![],
            landmarks: vec![landmark(0xA, offset.x, offset.y)],
        };
        let plant = quiet_plant(
            world,
            RobotConfig::default(),
            Pose::new(0.0, 0.0, f64::to_radians(heading_deg)),
        );
        let reading = plant.landmark_reading();
        assert_eq!(reading.landmark(), Some(LandmarkId(0xA)));
        assert_eq!(
            reading.sector, want,
            "bearing {bearing_deg}°, heading {heading_deg}°"
        );
        assert!(!reading.is_near());
    }
}

#[test]
fn landmark_near_zone_is_heard_from_above() {
    let world = World {
        walls: vec![],
        landmarks: vec![landmark(3, 10.0, 5.0)],
    };
    let plant = quiet_plant(world, RobotConfig::default(), Pose::new(0.0, 0.0, 0.0));
    let reading = plant.landmark_reading();
    assert_eq!(reading.landmark(), Some(LandmarkId(3)));
    assert_eq!(reading.sector, LandmarkReading::SECTOR_ABOVE);
    assert!(reading.is_near());
    assert_eq!(reading.bearing_rad(), None);
}

#[test]
fn landmark_beyond_its_observable_radius_is_not_heard() {
    let world = World {
        walls: vec![],
        landmarks: vec![landmark(3, 0.0, 151.0)],
    };
    let mut plant = quiet_plant(world, RobotConfig::default(), Pose::new(0.0, 0.0, 0.0));
    assert_eq!(plant.sense(0).landmark, LandmarkReading::NOTHING);
}

#[test]
fn a_wall_between_robot_and_landmark_blocks_it_and_the_nearest_visible_one_wins() {
    // Landmark 1 is nearer but behind a wall; landmark 2 is further and in sight.
    let world = World {
        walls: vec![Wall::new(-20.0, 30.0, 20.0, 30.0)],
        landmarks: vec![landmark(1, 0.0, 60.0), landmark(2, 100.0, -20.0)],
    };
    let plant = quiet_plant(
        world.clone(),
        RobotConfig::default(),
        Pose::new(0.0, 0.0, 0.0),
    );
    let reading = plant.landmark_reading();
    assert_eq!(reading.landmark(), Some(LandmarkId(2)));
    assert_eq!(reading.sector, 2, "about 101° to the right: receiver 2");

    let mut open = world;
    open.walls.clear();
    let plant = quiet_plant(open, RobotConfig::default(), Pose::new(0.0, 0.0, 0.0));
    assert_eq!(plant.landmark_reading().landmark(), Some(LandmarkId(1)));
}

#[test]
fn a_landmark_mounted_on_a_wall_is_seen_from_the_corridor() {
    let mut world = corridor();
    world.walls.push(Wall::new(-50.0, 100.0, 50.0, 100.0));
    world.landmarks.push(landmark(5, 0.0, 100.0));
    let plant = quiet_plant(world, RobotConfig::default(), Pose::new(0.0, 0.0, 0.0));
    assert_eq!(plant.landmark_reading().landmark(), Some(LandmarkId(5)));
}

#[test]
fn a_straight_run_at_v_for_one_second_moves_v_cm() {
    let mut plant = quiet_plant(corridor(), nimble(), Pose::new(0.0, 0.0, 0.0));
    let forward = command(20.0, 0.0);
    plant.step(&forward, TICK_SECONDS);
    let before = plant.pose();
    let length_before = plant.path_length_cm();
    for _ in 0..20 {
        plant.step(&forward, TICK_SECONDS);
    }
    let after = plant.pose();
    assert_close(
        after.position.y - before.position.y,
        20.0,
        1e-9,
        "distance north",
    );
    assert_close(after.position.x, 0.0, 1e-12, "no drift east");
    assert_close(
        plant.path_length_cm() - length_before,
        20.0,
        1e-9,
        "path length",
    );
    assert_eq!(after.heading_rad, 0.0);
}

#[test]
fn turning_at_omega_changes_heading_by_omega_t_clockwise() {
    let mut plant = quiet_plant(corridor(), nimble(), Pose::new(0.0, 0.0, 0.0));
    for _ in 0..10 {
        plant.step(&command(0.0, 1.5), TICK_SECONDS);
    }
    assert_close(
        plant.pose().heading_rad,
        1.5 * 0.5,
        1e-12,
        "heading after 0.5 s",
    );
    assert_close(plant.sense(0).compass_rad, 0.75, 1e-12, "compass follows");
    assert_eq!(
        plant.pose().position,
        Point2::new(0.0, 0.0),
        "turning in place"
    );
    // Keep turning: the heading wraps.
    for _ in 0..40 {
        plant.step(&command(0.0, 1.5), TICK_SECONDS);
    }
    assert_close(
        plant.pose().heading_rad,
        wrap_angle(1.5 * 2.5),
        1e-9,
        "heading after 2.5 s",
    );
}

#[test]
fn a_clockwise_arc_curves_to_the_right_exactly() {
    // v = 20 cm/s, ω = π/4 rad/s: radius 80/π cm; after 2 s a quarter turn, now facing east.
    let world = World::default();
    let mut plant = quiet_plant(world, nimble(), Pose::new(0.0, 0.0, 0.0));
    let arc = command(20.0, FRAC_PI_4);
    for _ in 0..40 {
        plant.step(&arc, TICK_SECONDS);
    }
    let radius = 20.0 / FRAC_PI_4;
    let pose = plant.pose();
    assert_close(pose.heading_rad, FRAC_PI_2, 1e-12, "heading");
    assert_close(pose.position.x, radius, 1e-9, "east");
    assert_close(pose.position.y, radius, 1e-9, "north");
    assert_close(plant.path_length_cm(), 40.0, 1e-9, "arc length");
}

#[test]
fn acceleration_and_speed_limits_shape_the_velocity() {
    let robot = RobotConfig {
        max_speed_cm_s: 30.0,
        max_accel_cm_s2: 60.0,
        max_turn_rad_s: 2.0,
        max_turn_accel_rad_s2: 10.0,
        ..RobotConfig::default()
    };
    let mut plant = quiet_plant(corridor(), robot, Pose::new(0.0, 0.0, 0.0));
    let flat_out = command(100.0, 100.0);
    plant.step(&flat_out, TICK_SECONDS);
    assert_close(plant.velocity().v_cm_s, 3.0, 1e-12, "v after one tick");
    assert_close(plant.velocity().omega_rad_s, 0.5, 1e-12, "ω after one tick");
    assert_close(
        plant.pose().position.coords.norm(),
        0.0,
        0.16,
        "first tick moves little",
    );
    for _ in 0..20 {
        plant.step(&flat_out, TICK_SECONDS);
    }
    assert_eq!(plant.velocity().v_cm_s, 30.0, "speed limit");
    assert_eq!(plant.velocity().omega_rad_s, 2.0, "turn limit");
    plant.step(&command(-100.0, f64::NAN), TICK_SECONDS);
    assert_close(
        plant.velocity().v_cm_s,
        27.0,
        1e-12,
        "braking is limited too",
    );
    assert_close(
        plant.velocity().omega_rad_s,
        1.5,
        1e-12,
        "a NaN turn command means 0",
    );
}

#[test]
fn a_wall_stops_the_robot_and_pushing_on_counts_one_collision() {
    // A box 200 cm deep: the robot drives north into the top wall and keeps pushing.
    let world = World {
        walls: boxed(50.0, 100.0),
        landmarks: vec![],
    };
    let mut plant = quiet_plant(world, RobotConfig::default(), Pose::new(0.0, 0.0, 0.0));
    let forward = command(30.0, 0.0);
    let mut first_block = None;
    for tick in 0..300 {
        let outcome = plant.step(&forward, TICK_SECONDS);
        assert!(outcome.clearance_cm >= 0.0, "tick {tick}: overlap");
        if outcome.blocked && first_block.is_none() {
            first_block = Some(tick);
            assert!(outcome.new_collision);
            assert_eq!(plant.velocity().v_cm_s, 0.0);
        }
    }
    assert!(first_block.is_some());
    assert_eq!(plant.collisions(), 1, "one contact, however long");
    assert!(plant.in_contact());
    let y = plant.pose().position.y;
    assert!(
        y <= 88.0 && y > 88.0 - MAX_SUBSTEP_CM,
        "stopped at the wall: y = {y}"
    );
    assert!(plant.min_clearance_cm() >= 0.0 && plant.min_clearance_cm() < MAX_SUBSTEP_CM);

    // Back off beyond the release distance and drive in again: a second collision.
    for _ in 0..20 {
        plant.step(&command(-30.0, 0.0), TICK_SECONDS);
    }
    assert!(!plant.in_contact());
    for _ in 0..100 {
        plant.step(&forward, TICK_SECONDS);
    }
    assert_eq!(plant.collisions(), 2);
    assert_eq!(plant.pose_frame(0).collisions, 2);
}

#[test]
fn a_blocked_robot_can_still_turn_away() {
    let world = World {
        walls: boxed(50.0, 100.0),
        landmarks: vec![],
    };
    let mut plant = quiet_plant(world, nimble(), Pose::new(0.0, 80.0, 0.0));
    let outcome = plant.step(&command(30.0, 1.0), 0.5);
    assert!(outcome.blocked);
    assert_close(
        plant.pose().heading_rad,
        0.5,
        1e-12,
        "the turn is not blocked",
    );
}

#[test]
fn a_huge_step_cannot_tunnel_through_a_wall() {
    let world = World {
        walls: vec![Wall::new(-50.0, 40.0, 50.0, 40.0)],
        landmarks: vec![],
    };
    let mut plant = quiet_plant(world, nimble(), Pose::new(0.0, 0.0, 0.0));
    plant.step(&command(30.0, 0.0), 100.0);
    assert!(plant.pose().position.y < 40.0 - 12.0 + 1e-9);
    assert_eq!(plant.collisions(), 1);
}

#[test]
fn noise_free_start_is_the_nominal_pose_and_noisy_start_differs_by_seed() {
    let nominal = Pose::new(3.0, -4.0, 0.2);
    let plant = quiet_plant(corridor(), RobotConfig::default(), nominal);
    assert_eq!(plant.pose(), nominal);
    assert_eq!(plant.velocity(), Velocity::default());

    let noisy = |seed| {
        Plant::new(
            corridor(),
            RobotConfig::default(),
            NoiseConfig::default(),
            nominal,
            seed,
        )
        .unwrap()
        .pose()
    };
    assert_eq!(noisy(5), noisy(5));
    assert_ne!(noisy(5), noisy(6));
    let offset = (noisy(5).position - nominal.position).norm();
    assert!(offset > 0.0 && offset < 30.0);
}

#[test]
fn start_noise_never_puts_the_robot_in_a_wall() {
    // A corridor just wider than the robot: large start noise must not push it into the walls.
    let world = World {
        walls: vec![
            Wall::new(-13.0, -500.0, -13.0, 500.0),
            Wall::new(13.0, -500.0, 13.0, 500.0),
        ],
        landmarks: vec![],
    };
    let noise = NoiseConfig {
        start_position_sd_cm: 50.0,
        ..QUIET
    };
    for seed in 0..50 {
        let plant = Plant::new(
            world.clone(),
            RobotConfig::default(),
            noise,
            Pose::new(0.0, 0.0, 0.0),
            seed,
        )
        .unwrap();
        assert!(plant.pose().position.x.abs() <= 1.0 + 1e-9, "seed {seed}");
        assert!(plant.min_clearance_cm() >= 0.0);
    }
}

#[test]
fn new_refuses_bad_grids_bad_parameters_and_starts_inside_walls() {
    let start = Pose::new(0.0, 0.0, 0.0);
    let odd = RobotConfig {
        directions: 7,
        ..RobotConfig::default()
    };
    assert_eq!(
        Plant::new(corridor(), odd, QUIET, start, 0).unwrap_err(),
        PlantError::Directions(GridError { requested: 7 })
    );
    let zero_radius = RobotConfig {
        radius_cm: 0.0,
        ..RobotConfig::default()
    };
    assert!(matches!(
        Plant::new(corridor(), zero_radius, QUIET, start, 0),
        Err(PlantError::Robot {
            field: "radius_cm",
            ..
        })
    ));
    let negative = NoiseConfig {
        psd_sd_cm: -1.0,
        ..QUIET
    };
    assert!(matches!(
        Plant::new(corridor(), RobotConfig::default(), negative, start, 0),
        Err(PlantError::Noise {
            field: "psd_sd_cm",
            ..
        })
    ));
    let against_wall = Pose::new(45.0, 0.0, 0.0);
    let error = Plant::new(corridor(), RobotConfig::default(), QUIET, against_wall, 0).unwrap_err();
    assert!(
        matches!(error, PlantError::StartInsideWall { distance_cm, .. } if (distance_cm - 5.0).abs() < 1e-9)
    );
    assert_eq!(
        error.to_string(),
        "the start position (45.0, 0.0) cm is 5.0 cm from a wall, less than the robot's radius"
    );
    assert_eq!(
        Plant::new(
            corridor(),
            RobotConfig::default(),
            QUIET,
            Pose::new(f64::NAN, 0.0, 0.0),
            0
        )
        .unwrap_err(),
        PlantError::StartNotFinite
    );
}

/// A run of `ticks` steps through a box with an obstacle, under noise, with a fixed command
/// pattern; returns every pose.
fn noisy_run(seed: u64, ticks: usize) -> Vec<Pose> {
    let mut walls = boxed(300.0, 300.0);
    walls.extend(
        boxed(40.0, 40.0)
            .into_iter()
            .map(|w| Wall::new(w.a.x + 100.0, w.a.y + 100.0, w.b.x + 100.0, w.b.y + 100.0)),
    );
    let world = World {
        walls,
        landmarks: vec![landmark(1, 0.0, 200.0)],
    };
    let mut plant = Plant::new(
        world,
        RobotConfig::default(),
        NoiseConfig::default(),
        Pose::new(0.0, 0.0, 0.0),
        seed,
    )
    .unwrap();
    let mut poses = Vec::with_capacity(ticks);
    for tick in 0..ticks as u64 {
        let frame = plant.sense(tick);
        let front = frame.ranges()[plant.grid().front()];
        let cmd = if front < 40.0 {
            command(0.0, 1.5)
        } else {
            command(30.0, 0.2)
        };
        plant.step(&cmd, TICK_SECONDS);
        poses.push(plant.pose());
    }
    poses
}

fn bits(poses: &[Pose]) -> Vec<[u64; 3]> {
    poses
        .iter()
        .map(|p| {
            [
                p.position.x.to_bits(),
                p.position.y.to_bits(),
                p.heading_rad.to_bits(),
            ]
        })
        .collect()
}

#[test]
fn same_seed_gives_a_bit_identical_trajectory_and_another_seed_differs() {
    let a = noisy_run(42, 400);
    let b = noisy_run(42, 400);
    let c = noisy_run(43, 400);
    assert_eq!(bits(&a), bits(&b));
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn wheel_slip_perturbs_a_straight_run() {
    let noise = NoiseConfig {
        wheel_slip_sd: 0.05,
        ..QUIET
    };
    let mut plant = Plant::new(corridor(), nimble(), noise, Pose::new(0.0, 0.0, 0.0), 11).unwrap();
    for _ in 0..40 {
        plant.step(&command(20.0, 0.0), TICK_SECONDS);
    }
    let pose = plant.pose();
    assert!(pose.heading_rad != 0.0, "unequal slip turns the robot");
    assert_close(pose.position.y, 40.0, 4.0, "still about v·t");
}

proptest! {
    #[test]
    fn the_robot_never_ends_a_step_overlapping_a_wall(
        commands in prop::collection::vec((-40.0..40.0_f64, -3.0..3.0_f64, 0.01..0.5_f64), 1..120),
        seed in 0..1000_u64,
    ) {
        let mut walls = boxed(120.0, 120.0);
        walls.push(Wall::new(-30.0, 40.0, 40.0, 10.0));
        walls.push(Wall::new(-60.0, -60.0, -60.0, -20.0));
        let world = World { walls, landmarks: vec![] };
        let all_walls = world.walls.clone();
        let robot = RobotConfig { max_accel_cm_s2: 400.0, ..RobotConfig::default() };
        let mut plant = Plant::new(world, robot, NoiseConfig::default(), Pose::new(0.0, -80.0, 0.0), seed).unwrap();
        for (v, omega, dt) in commands {
            plant.step(&command(v, omega), dt);
            let p = plant.pose().position;
            let nearest = all_walls
                .iter()
                .map(|w| crate::geometry::point_segment_distance(p, w.a, w.b))
                .fold(f64::INFINITY, f64::min);
            prop_assert!(nearest >= robot.radius_cm, "overlap: {nearest} at {p}");
            prop_assert!(plant.min_clearance_cm() >= 0.0);
        }
    }
}
