//! Throughput of the plant: sense + step per second, over a city-block world of 260 walls with the
//! paper's 8 PSDs and default noise, driven by a simple reactive controller. Run with
//! `cargo bench -p driver-sim`; prints steps per second after about a second of stepping.

use driver_sim::{NoiseConfig, Plant, Pose, RobotConfig, Wall, World};
use frames::{MotorCommand, TickPeriod};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// An 8 × 8 grid of 200 cm square blocks with 100 cm corridors between them, inside a box.
fn city_blocks() -> World {
    let (blocks, block, corridor) = (8, 200.0, 100.0);
    let pitch = block + corridor;
    let side = blocks as f64 * pitch + corridor;
    let mut walls = square(0.0, 0.0, side);
    for i in 0..blocks {
        for j in 0..blocks {
            let x = corridor + i as f64 * pitch;
            let y = corridor + j as f64 * pitch;
            walls.extend(square(x, y, block));
        }
    }
    World {
        walls,
        landmarks: vec![],
    }
}

fn square(x: f64, y: f64, side: f64) -> Vec<Wall> {
    vec![
        Wall::new(x, y, x + side, y),
        Wall::new(x + side, y, x + side, y + side),
        Wall::new(x + side, y + side, x, y + side),
        Wall::new(x, y + side, x, y),
    ]
}

fn main() {
    let world = city_blocks();
    let wall_count = world.walls.len();
    let mut plant = Plant::new(
        world,
        RobotConfig::default(),
        NoiseConfig::default(),
        Pose::new(50.0, 50.0, 0.0),
        1,
    )
    .expect("the start is in a corridor");
    let grid = plant.grid();
    let (left, right) = (
        grid.nearest(-std::f64::consts::FRAC_PI_2),
        grid.nearest(std::f64::consts::FRAC_PI_2),
    );

    let started = Instant::now();
    let mut steps: u64 = 0;
    while started.elapsed() < Duration::from_secs(1) {
        for _ in 0..10_000 {
            let frame = plant.sense(steps);
            let ranges = frame.ranges();
            let command = if ranges[grid.front()] < 45.0 {
                let turn = if ranges[right] >= ranges[left] {
                    2.0
                } else {
                    -2.0
                };
                MotorCommand {
                    v_cm_s: 0.0,
                    omega_rad_s: turn,
                    ..MotorCommand::default()
                }
            } else {
                let centring = (0.02 * (ranges[right] - ranges[left])).clamp(-1.0, 1.0);
                MotorCommand {
                    v_cm_s: 30.0,
                    omega_rad_s: centring,
                    ..MotorCommand::default()
                }
            };
            black_box(plant.step(&command, TickPeriod::DEFAULT.seconds()));
            steps += 1;
        }
    }
    let seconds = started.elapsed().as_secs_f64();
    println!(
        "driver-sim: {:.0} sense+step per second ({steps} steps in {seconds:.2} s, {wall_count} walls, \
         {} PSDs; travelled {:.0} m, {} collisions, min clearance {:.1} cm)",
        steps as f64 / seconds,
        grid.len(),
        plant.path_length_cm() / 100.0,
        plant.collisions(),
        plant.min_clearance_cm(),
    );
}
