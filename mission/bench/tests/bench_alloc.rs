//! Allocations of one composer tick driven from outside the composer process, counted by a
//! global allocator of this test binary: `TickWork::tick` (read the latest frame of three module
//! topics over iceoryx2, compose, publish the command) must allocate nothing, nor may the
//! composition alone (offer and compose), a publish or a read. (`pfnav bench` counts the real
//! processes' loops: its `allocations` section.)

use bench::tick::bench_active_set;
use bench::tick::{MODULES, TickWork, feed_frame};
use composer::{ComposerConfig, DEFAULT_POLICIES, TickComposer};
use frames::{DirectionGrid, PotentialFrame};
use ipc::{IpcNode, RunId, topics};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts allocations (and reallocations) made by threads that switched counting on.
struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    // Per thread: the tests of this binary run in parallel, each counting its own thread only.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // try_with: the allocator may run while the thread's locals are being torn down.
    if COUNTING.try_with(Cell::get).unwrap_or(false) {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller upholds `alloc`'s contract, which System's shares.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: as for alloc.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as for alloc; `ptr` came from this allocator, which is System's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator, which is System's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Counts the allocations `f` makes on this thread.
fn allocations_of(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get) - before
}

const TICKS: u64 = 1_000;

/// Removes the run's shared memory when the test ends, failed or not (declared before the node,
/// so dropped after it).
struct RunGuard(RunId);

impl Drop for RunGuard {
    fn drop(&mut self) {
        let _ = ipc::remove_run_resources(&self.0);
    }
}

#[test]
fn a_composer_tick_allocates_nothing() {
    let run = RunGuard(RunId::fresh());
    {
        let node = IpcNode::create(&run.0, "bench-alloc").unwrap();
        let mut work = TickWork::open(&node).unwrap();
        let feeds: Vec<_> = MODULES
            .iter()
            .map(|m| {
                node.publisher::<PotentialFrame>(topics::potential(*m))
                    .unwrap()
            })
            .collect();
        let grid = DirectionGrid::paper();
        // Frames for every tick are made beforehand: only the tick itself is counted.
        let frames: Vec<Vec<PotentialFrame>> = (0..TICKS)
            .map(|tick| {
                MODULES
                    .iter()
                    .map(|m| feed_frame(*m, grid, tick, 0))
                    .collect()
            })
            .collect();
        // Warm up once (first connections, lazily created state) outside the count.
        work.tick(0, ipc::monotonic_ns()).unwrap();
        let mut allocations = 0;
        let mut composed = 0;
        for tick in 1..TICKS {
            for (feed, frame) in feeds.iter().zip(&frames[tick as usize - 1]) {
                let mut frame = *frame;
                frame.header.stamp_ns = ipc::monotonic_ns();
                feed.publish(&frame).unwrap();
            }
            let now = ipc::monotonic_ns();
            allocations += allocations_of(|| {
                let command = work.tick(tick, now).unwrap();
                composed += command.composed.len();
            });
        }
        // Every tick composed all three modules: the counted path is the full one.
        assert_eq!(composed, 3 * (TICKS as u32 - 1));
        assert_eq!(work.fresh_frames(), 3 * (TICKS - 1));
        assert_eq!(
            allocations,
            0,
            "{allocations} allocations over {} ticks",
            TICKS - 1
        );
    }
    ipc::remove_run_resources(&run.0).unwrap();
    assert!(ipc::run_files(&run.0).is_empty());
}

#[test]
fn offering_frames_and_composing_a_tick_allocate_nothing() {
    let grid = DirectionGrid::paper();
    let mut composer = TickComposer::new(ComposerConfig::DEFAULT, grid, DEFAULT_POLICIES);
    composer.offer_active_set(&bench_active_set());
    let frames: Vec<PotentialFrame> = (0..TICKS)
        .flat_map(|tick| MODULES.map(|m| feed_frame(m, grid, tick, 0)))
        .collect();
    let mut moving = 0;
    let allocations = allocations_of(|| {
        for (tick, frames) in frames.chunks(3).enumerate() {
            for frame in frames {
                composer.offer(frame);
            }
            if composer.compose(tick as u64, None).v_cm_s > 0.0 {
                moving += 1;
            }
        }
    });
    assert_eq!(allocations, 0);
    assert!(moving > 0, "the compositions drove somewhere");
}

#[test]
fn a_publish_and_a_read_allocate_nothing() {
    let run = RunGuard(RunId::fresh());
    {
        let node = IpcNode::create(&run.0, "bench-alloc-port").unwrap();
        let topic = topics::potential(MODULES[0]);
        let publisher = node.publisher::<PotentialFrame>(topic).unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(topic).unwrap();
        let mut frame = feed_frame(MODULES[0], DirectionGrid::paper(), 0, 0);
        // First connections outside the count.
        publisher.publish(&frame).unwrap();
        assert!(subscriber.latest_into(&mut frame));
        let publishes = allocations_of(|| {
            for _ in 0..100 {
                publisher.publish(&frame).unwrap();
            }
        });
        assert_eq!(publishes, 0, "{publishes} allocations over 100 publishes");
        let mut read = 0;
        let mut reads = 0;
        for _ in 0..100 {
            publisher.publish(&frame).unwrap();
            reads += allocations_of(|| read += u32::from(subscriber.latest_into(&mut frame)));
        }
        assert_eq!(read, 100, "every read found its frame");
        assert_eq!(reads, 0);
    }
    ipc::remove_run_resources(&run.0).unwrap();
}

#[test]
fn the_counter_sees_an_allocation() {
    let counted = allocations_of(|| {
        std::hint::black_box(vec![1u8; 64]);
    });
    assert_eq!(counted, 1);
}
