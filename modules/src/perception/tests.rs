//! Unit tests of the echo memory: fusion of one spot's echoes, and what stays apart.

use super::*;
use crate::AvoidConfig;
use frames::DirectionGrid;
use std::f64::consts::PI;

/// A frame on the 8-grid reading the PSD maximum everywhere.
fn sensors(n: usize, range: impl Fn(f64) -> f64) -> SensorFrame {
    let grid = DirectionGrid::new(n).unwrap();
    let mut frame = SensorFrame::empty(grid, 80.0);
    for (i, slot) in frame.ranges_mut().iter_mut().enumerate() {
        *slot = range(grid.angle(i));
    }
    frame
}

/// A standard normal draw from a small xorshift stream (Box-Muller), for noisy readings that are
/// the same on every run (the heading filter's tests draw from it too).
pub(super) fn normal(state: &mut u64) -> f64 {
    let mut uniform = || {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        ((*state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let (u, v) = (uniform(), uniform());
    (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
}

/// Feeds the memory `ticks` readings of a standing robot whose PSDs read `truth` with Gaussian
/// noise of `sd_cm`; returns the memory and the last tick's ranges as the memory left them.
fn standing_memory(
    config: &EchoParams,
    truth: &[f64; 8],
    sd_cm: f64,
    ticks: u64,
) -> (EchoMemory, [f64; 8]) {
    let mut memory = EchoMemory::new();
    let mut state = 0x9E37_79B9_7F4A_7C15;
    let mut last = [0.0; 8];
    for tick in 0..ticks {
        let mut frame = sensors(8, |_| 80.0);
        frame.header.tick = tick;
        for (slot, &range) in frame.ranges_mut().iter_mut().zip(truth) {
            *slot = if range < 80.0 {
                range + sd_cm * normal(&mut state)
            } else {
                80.0
            };
        }
        let mut ranges = [0.0; 8];
        ranges.copy_from_slice(frame.ranges());
        memory.update(config, &frame, &mut ranges);
        last = ranges;
    }
    (memory, last)
}

#[test]
fn echoes_of_one_spot_fuse_into_their_mean_and_the_nearest_no_longer_reads_the_noise_tail() {
    // A face 40 cm ahead, walls 45 cm to either side; PSD noise σ = 4 cm, 60 ticks standing.
    let truth = [80.0, 80.0, 45.0, 80.0, 40.0, 80.0, 45.0, 80.0];
    let front = DirectionGrid::paper().front();
    let config = AvoidConfig::default().echo_params();
    let (fused, ranges) = standing_memory(&config, &truth, 4.0, 60);
    // One point for each ray that sees something, each the mean of its echoes.
    assert_eq!(fused.points().len(), 3, "{:?}", fused.points());
    let ahead = |memory: &EchoMemory| {
        memory
            .points()
            .iter()
            .filter(|p| p.y.abs() < 2.0 && p.x > 0.0)
            .map(|p| p.x)
            .fold(f64::INFINITY, f64::min)
    };
    assert!((ahead(&fused) - 40.0).abs() < 2.0, "{}", ahead(&fused));
    // The range handed on is the fused one, not the last echo.
    assert!((ranges[front] - 40.0).abs() < 2.0, "{}", ranges[front]);

    // Without fusion every echo is a point and the nearest of them lies in the noise's tail.
    let raw = EchoParams {
        fuse_across_cm: 0.0,
        ..config
    };
    let (unfused, _) = standing_memory(&raw, &truth, 4.0, 60);
    assert_eq!(unfused.points().len(), 180);
    assert!(ahead(&unfused) < 33.0, "{}", ahead(&unfused));
}

#[test]
fn echoes_of_different_rays_or_depths_stay_apart() {
    // The same face seen by neighbouring rays, and a far wall behind a near one along one ray:
    // nothing fuses across rays or across a depth jump beyond the gate.
    let config = AvoidConfig::default().echo_params();
    let near_then_far = |tick: u64| if tick < 10 { 30.0 } else { 60.0 };
    let mut memory = EchoMemory::new();
    for tick in 0..20 {
        let mut frame = sensors(8, |_| 80.0);
        frame.header.tick = tick;
        let front = DirectionGrid::paper().front();
        frame.ranges_mut()[front] = near_then_far(tick);
        frame.ranges_mut()[front + 1] = 40.0;
        let mut ranges = [0.0; 8];
        ranges.copy_from_slice(frame.ranges());
        memory.update(&config, &frame, &mut ranges);
        assert_eq!(ranges[front], near_then_far(tick), "tick {tick}");
    }
    // 30 cm ahead, 60 cm ahead, 40 cm on the diagonal: three points.
    assert_eq!(memory.points().len(), 3, "{:?}", memory.points());
}

#[test]
fn a_remembered_echo_moves_by_the_speed_over_the_frames_own_tick_period() {
    // One echo 60 cm ahead; the robot then drives 20 cm/s for one tick, with nothing in reach.
    let config = AvoidConfig::default().echo_params();
    let moved_over = |tick_us: u32| {
        let mut memory = EchoMemory::new();
        let mut first = sensors(8, |angle| if angle == 0.0 { 60.0 } else { 80.0 });
        first.tick_us = tick_us;
        let mut ranges = [0.0; 8];
        ranges.copy_from_slice(first.ranges());
        memory.update(&config, &first, &mut ranges);
        let mut next = sensors(8, |_| 80.0);
        next.tick_us = tick_us;
        next.header.tick = 1;
        next.motor_v_cm_s = 20.0;
        ranges.copy_from_slice(next.ranges());
        memory.update(&config, &next, &mut ranges);
        60.0 - memory.points()[0].x
    };
    assert!(
        (moved_over(50_000) - 1.0).abs() < 1e-9,
        "{}",
        moved_over(50_000)
    );
    assert!(
        (moved_over(10_000) - 0.2).abs() < 1e-9,
        "{}",
        moved_over(10_000)
    );
    // A frame of a writer that knows no period reads as the paper's 50 ms.
    assert!((moved_over(0) - 1.0).abs() < 1e-9, "{}", moved_over(0));
}
