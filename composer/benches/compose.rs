//! Criterion micro-benchmarks of one composition, per grid size N = 8, 16, 32, 64 directions:
//! `compose_frames` alone (three modules, the paper's PF with BADD λ = 20), and a composer tick
//! as the composer process runs it (`TickComposer::offer` of three frames, then `compose`).
//!
//! `cargo bench -p composer --bench compose`. The inputs change every iteration (the wished
//! direction turns), so that branch prediction does not learn one answer.

use composer::{ComposerConfig, Composition, DEFAULT_POLICIES, TickComposer, compose_frames};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use frames::{ActiveSetFrame, DirectionGrid, MAX_MODULES, ModuleId, ModuleMask, PotentialFrame};
use std::hint::black_box;

const GRIDS: [usize; 4] = [8, 16, 32, 64];
const MODULES: [ModuleId; 3] = ModuleId::BUILT_IN;
/// Distinct input sets cycled through.
const VARIANTS: usize = 64;

/// Module `module`'s frame for variant `k`: a smooth wish toward a turning direction; Avoid
/// restrains what lies behind. Every TF is a plausible free distance in cm.
fn frame(module: ModuleId, grid: DirectionGrid, k: usize) -> PotentialFrame {
    let mut frame = PotentialFrame::empty(module, grid);
    frame.header.tick = k as u64;
    let wanted = k as f64 * std::f64::consts::TAU / VARIANTS as f64 + f64::from(module.0);
    for i in 0..grid.len() {
        let angle = grid.angle(i);
        frame.pf_mut()[i] = if module == ModuleId::AVOID && angle.abs() > 2.5 {
            -0.8
        } else {
            0.5 + 0.5 * (angle - wanted).cos()
        };
        frame.tf_mut()[i] = 40.0 + 30.0 * (angle * 2.0 + k as f64 * 0.1).sin().abs();
    }
    frame
}

fn inputs(n: usize) -> (DirectionGrid, Vec<[PotentialFrame; 3]>) {
    let grid = DirectionGrid::new(n).expect("a valid grid size");
    let sets = (0..VARIANTS)
        .map(|k| MODULES.map(|module| frame(module, grid, k)))
        .collect();
    (grid, sets)
}

fn compose_frames_per_grid(c: &mut Criterion) {
    let mut group = c.benchmark_group("compose_frames_pf_badd_3_modules");
    let config = ComposerConfig::DEFAULT;
    let gains = [1.0; MAX_MODULES];
    for n in GRIDS {
        let (grid, sets) = inputs(n);
        let mut out = Composition::new();
        let mut k = 0;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                let set = &sets[k % VARIANTS];
                k += 1;
                let frames = [&set[0], &set[1], &set[2]];
                compose_frames(&config, grid, black_box(&frames), &gains, &mut out);
                black_box(out.theta_rad())
            });
        });
    }
    group.finish();
}

fn tick_composer_per_grid(c: &mut Criterion) {
    let mut group = c.benchmark_group("tick_composer_offer_3_and_compose");
    for n in GRIDS {
        let (grid, sets) = inputs(n);
        let mut composer = TickComposer::new(ComposerConfig::DEFAULT, grid, DEFAULT_POLICIES);
        composer.offer_active_set(&ActiveSetFrame {
            modules: ModuleMask::of(&MODULES),
            gains: [1.0; MAX_MODULES],
            epoch: 1,
            effective_tick: 0,
            ..ActiveSetFrame::default()
        });
        let mut tick = 0u64;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                let set = &sets[tick as usize % VARIANTS];
                for frame in set {
                    let mut frame = *frame;
                    frame.header.tick = tick;
                    composer.offer(black_box(&frame));
                }
                let command = composer.compose(tick, None);
                tick += 1;
                black_box(command)
            });
        });
    }
    group.finish();
}

criterion_group!(benches, compose_frames_per_grid, tick_composer_per_grid);
criterion_main!(benches);
