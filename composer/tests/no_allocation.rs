//! `compose` must not allocate: it runs in the composer's real-time loop. A counting global
//! allocator measures the bytes allocated by this thread while composing.

use composer::{
    AngleMean, ComposerConfig, Composition, Defuzz, Method, ModuleInput, compose, compose_frames,
    compose_rows,
};
use frames::{DirectionGrid, ModuleId, MotorCommand, PotentialFrame};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct CountingAllocator;

thread_local! {
    // Const-initialised, no destructor: reading these never allocates.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATED_BYTES: Cell<usize> = const { Cell::new(0) };
}

fn record(bytes: usize) {
    // `try_with`: the thread-locals may be gone while a thread shuts down.
    let _ = COUNTING.try_with(|counting| {
        if counting.get() {
            let _ = ALLOCATED_BYTES.try_with(|total| total.set(total.get() + bytes));
        }
    });
}

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: the caller upholds `alloc`'s contract, which `System` shares.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        // SAFETY: as for `alloc`; `ptr` came from this allocator, hence from `System`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, hence from `System`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Bytes allocated on this thread while running `work`.
fn bytes_allocated_by(work: impl FnOnce()) -> usize {
    ALLOCATED_BYTES.with(|total| total.set(0));
    COUNTING.with(|counting| counting.set(true));
    work();
    COUNTING.with(|counting| counting.set(false));
    ALLOCATED_BYTES.with(Cell::get)
}

fn frame(module: ModuleId, grid: DirectionGrid, seed: usize) -> PotentialFrame {
    let mut frame = PotentialFrame::empty(module, grid);
    for (i, f) in frame.pf_mut().iter_mut().enumerate() {
        *f = (((i * 7 + seed * 3) % 21) as f64 - 10.0) / 10.0;
    }
    for (i, g) in frame.tf_mut().iter_mut().enumerate() {
        *g = ((i * 13 + seed) % 90) as f64;
    }
    frame.claims_control = u8::from(seed == 1);
    frame
}

#[test]
fn compose_allocates_nothing_per_call() {
    let mut configs = Vec::new();
    for method in Method::ALL {
        for defuzz in [Defuzz::paper(), Defuzz::Mom] {
            for mean in [AngleMean::Linear, AngleMean::Circular] {
                configs.push(ComposerConfig {
                    method,
                    defuzz,
                    mean,
                    ..ComposerConfig::DEFAULT
                });
            }
        }
    }
    let grids = [4, 8, 16, 64].map(|n| DirectionGrid::new(n).unwrap());
    let mut out = Composition::new();
    let mut command = MotorCommand::default();
    let mut checksum = 0.0;

    for grid in grids {
        let frames = ModuleId::BUILT_IN.map(|m| frame(m, grid, m.index()));
        let refs = [&frames[0], &frames[1], &frames[2]];
        let gains = [1.0, 0.5, 2.0];
        let pf_rows = [frames[0].pf(), frames[1].pf(), frames[2].pf()];
        let tf_rows = [frames[0].tf(), frames[1].tf(), frames[2].tf()];
        for config in &configs {
            let bytes = bytes_allocated_by(|| {
                for _ in 0..100 {
                    compose_frames(config, grid, &refs, &gains, &mut out);
                    out.steering().write_to(&mut command);
                    checksum += command.theta_rad;
                    compose_rows(config, grid, &pf_rows, &tf_rows, &mut out);
                    checksum += out.theta_rad();
                    let inputs = refs
                        .iter()
                        .filter(|f| f.module != ModuleId::COMPASS)
                        .map(|f| ModuleInput::from_frame(f, 1.0));
                    compose(config, grid, inputs, &mut out);
                    checksum += out.v_cm_s();
                }
            });
            assert_eq!(bytes, 0, "{config:?} on {} directions", grid.len());
        }
    }
    assert!(checksum.is_finite());
}

#[test]
fn the_counting_allocator_does_see_allocations() {
    let bytes = bytes_allocated_by(|| {
        let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3, 4]);
        assert_eq!(v.len(), 4);
    });
    assert!(bytes >= 32, "{bytes}");
}
