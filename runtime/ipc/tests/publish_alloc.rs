//! Allocations of the publish path, counted per thread by a global allocator of this test binary
//! (the `allocation-counter` crate). Every role publishes every tick, so after a loop's first
//! publish a [`ipc::Publisher::publish`] (loan, write, send, notify) must allocate nothing, of
//! any frame size, nor may reading it back.
//!
//! iceoryx2 0.10 makes a shared-state object for every loaned sample through the service
//! variant's `ArcThreadSafetyPolicy`. `ipc::Service`'s, `SingleThreaded`, is an `Rc`: one 48-byte
//! allocation per publish, which the last test pins. [`ipc::PrivateIpc`] uses
//! [`ipc::PooledRc`], the same count in a block reused from a per-thread free list.

mod common;

use common::{in_fresh_run, potential};
use frames::{ComposedFrame, DirectionGrid, ModuleId, MotorCommand, SensorFrame};
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_cal::arc_sync_policy::ArcSyncPolicy;
use iceoryx2_cal::arc_sync_policy::single_threaded::SingleThreaded;
use ipc::{Frame, IpcNode, PooledRc, TypedTopic, topics};
use std::ptr::NonNull;

/// Allocations made by this thread while `body` runs.
fn allocations_of(body: impl FnOnce()) -> u64 {
    allocation_counter::measure(body).count_total
}

const PUBLISHES: u64 = 200;

/// Publishes `frame` on `topic` [`PUBLISHES`] times after a warm-up, reading each back; returns
/// the allocations of the publishes and of the reads.
fn count_publish_and_read<T: Frame + PartialEq>(
    run: &ipc::RunId,
    topic: TypedTopic<T>,
    frame: T,
) -> (u64, u64) {
    let node = IpcNode::create(run, "publish-alloc").unwrap();
    let publisher = node.publisher::<T>(topic).unwrap();
    let subscriber = node.subscriber::<T>(topic).unwrap();
    let mut read = frame;
    // Warm-up: the first connections and the first pooled block are the start's, not a loop's.
    for _ in 0..3 {
        publisher.publish(&frame).unwrap();
        assert!(subscriber.latest_into(&mut read));
    }
    let (mut publishes, mut reads) = (0, 0);
    for _ in 0..PUBLISHES {
        publishes += allocations_of(|| publisher.publish(&frame).unwrap());
        let mut fresh = false;
        reads += allocations_of(|| fresh = subscriber.latest_into(&mut read));
        assert!(fresh, "every publish reached the subscriber");
        assert_eq!(read, frame);
    }
    (publishes, reads)
}

#[test]
fn a_publish_and_its_read_allocate_nothing_once_the_loop_runs() {
    in_fresh_run(|run| {
        let grid = DirectionGrid::paper();
        let command = MotorCommand {
            v_cm_s: 12.0,
            ..MotorCommand::default()
        };
        let cases = [
            (
                "potential",
                count_publish_and_read(run, topics::potential(ModuleId::COMPASS), potential(4)),
            ),
            (
                "command",
                count_publish_and_read(run, topics::COMMAND, command),
            ),
            (
                "sensors",
                count_publish_and_read(run, topics::SENSORS, SensorFrame::empty(grid, 30.0)),
            ),
            (
                "composed",
                count_publish_and_read(run, topics::COMPOSED, ComposedFrame::empty(grid)),
            ),
        ];
        for (name, (publishes, reads)) in cases {
            assert_eq!(
                publishes, 0,
                "{name}: {PUBLISHES} publishes allocated {publishes} times"
            );
            assert_eq!(
                reads, 0,
                "{name}: {PUBLISHES} reads allocated {reads} times"
            );
        }
    });
}

/// A 40-byte value like the sample's shared state (its block is 48 bytes with the count).
#[derive(Debug)]
struct State([u64; 5]);

impl Abandonable for State {
    unsafe fn abandon_in_place(_: NonNull<Self>) {}
}

#[test]
fn iceoryx2s_own_policy_allocates_per_object_and_the_pooled_one_only_at_first() {
    let single = allocations_of(|| {
        for i in 0..PUBLISHES {
            drop(SingleThreaded::new(State([i; 5])).unwrap());
        }
    });
    assert_eq!(single, PUBLISHES, "SingleThreaded: one Rc per object");
    let pooled = allocations_of(|| {
        for i in 0..PUBLISHES {
            let state = PooledRc::new(State([i; 5])).unwrap();
            let copy = state.clone();
            assert_eq!(copy.lock().0[0], i);
        }
    });
    assert!(
        pooled <= 1,
        "PooledRc: {pooled} allocations, at most the first block's"
    );
}
