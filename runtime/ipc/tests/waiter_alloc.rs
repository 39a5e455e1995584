//! Allocations of the waits, counted per thread by a global allocator of this test binary. A
//! real-time composer waits for its modules' answers every tick on an [`ipc::AnswerListener`], so
//! that wait (woken by frames, or timing out) must allocate nothing, nor must reading the topics
//! of the slots it names. Nor may an [`ipc::Waiter`] (the driver and modules every tick, the lockstep
//! composer, the recorder, the supervisor): it waits in an epoll of its own, since iceoryx2 0.10's
//! `WaitSet` collected the triggered descriptors into a fresh `Vec` on every wake-up.

mod common;

use common::{in_fresh_run, potential};
use frames::{ModuleId, ModuleMask, PotentialFrame};
use ipc::{IpcNode, Topic, WaitOutcome, topics};
use std::time::Duration;

/// Allocations made by this thread while `body` runs (the `allocation-counter` crate's global
/// allocator, installed in this test binary).
fn allocations_of(body: impl FnOnce()) -> u64 {
    allocation_counter::measure(body).count_total
}

#[test]
fn an_answer_wait_woken_by_a_frame_or_timing_out_allocates_nothing() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "answers-alloc").unwrap();
        // Two modules answer each tick, as in a run: the wait reports both slots (gathered into a
        // mask on the stack) and the composer reads the two topics it names.
        let slots = [ModuleId::COMPASS, ModuleId(17)];
        let ports: Vec<_> = slots
            .iter()
            .map(|slot| {
                let topic = topics::potential(*slot);
                (
                    node.publisher::<PotentialFrame>(topic).unwrap(),
                    node.subscriber::<PotentialFrame>(topic).unwrap(),
                )
            })
            .collect();
        let answers = node.answer_listener().unwrap();
        let mut frame = potential(0);
        let publish = |tick| {
            for (publisher, _) in &ports {
                publisher.publish(&potential(tick)).unwrap();
            }
        };
        // Warm-up: first connections and lazily built state are not the loop's.
        for tick in 0..3 {
            publish(tick);
            assert!(!answers.wait(Duration::from_secs(5)).unwrap().is_empty());
            for (_, subscriber) in &ports {
                assert!(subscriber.latest_into(&mut frame));
            }
        }
        for tick in 3..20 {
            publish(tick);
            let mut notified = ipc::Answers::default();
            let mut read = 0;
            let woken = allocations_of(|| {
                notified = answers.wait(Duration::from_secs(5)).unwrap();
                for module in notified.to_read(ModuleMask::of(&slots)).iter() {
                    let (_, subscriber) = &ports[usize::from(module != slots[0])];
                    read += u32::from(subscriber.latest_into(&mut frame));
                }
            });
            assert_eq!(
                notified.slots(),
                ModuleMask::of(&slots),
                "tick {tick}: the frames did not wake the wait with their slots"
            );
            assert_eq!(read, 2, "tick {tick}");
            assert_eq!(frame.header.tick, tick);
            assert_eq!(
                woken, 0,
                "an answer wait woken by tick {tick}'s frames allocated"
            );
            let timed_out = allocations_of(|| {
                notified = answers.wait(Duration::from_micros(200)).unwrap();
            });
            assert!(notified.is_empty());
            assert_eq!(timed_out, 0, "an answer wait that timed out allocated");
        }
        // With nothing published the wait blocks for its timeout: it does not return early and
        // leave the composer spinning (at SCHED_FIFO) until its deadline.
        let asked = std::time::Instant::now();
        assert!(answers.wait(Duration::from_millis(30)).unwrap().is_empty());
        let waited = asked.elapsed();
        assert!(
            waited >= Duration::from_millis(29),
            "returned after {waited:?}"
        );
    });
}

#[test]
fn a_waiter_woken_by_a_frame_or_timing_out_allocates_nothing() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "waiter-alloc").unwrap();
        let topics = [
            Topic::ActiveSet,
            Topic::Potential(ModuleId::AVOID),
            Topic::Potential(ModuleId::COMPASS),
            Topic::Potential(ModuleId::MAPNAVI),
        ];
        let avoid = topics::potential(ModuleId::AVOID);
        let publisher = node.publisher::<PotentialFrame>(avoid).unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(avoid).unwrap();
        let waiter = node.waiter(&topics).unwrap();
        let mut frame = potential(0);
        for tick in 0..3 {
            publisher.publish(&potential(tick)).unwrap();
            assert!(matches!(
                waiter.wait(Duration::from_secs(5)).unwrap(),
                WaitOutcome::Ready(_)
            ));
            assert!(subscriber.latest_into(&mut frame));
        }
        for tick in 3..20 {
            publisher.publish(&potential(tick)).unwrap();
            let mut outcome = None;
            let woken = allocations_of(|| {
                outcome = Some(waiter.wait(Duration::from_secs(5)).unwrap());
            });
            assert!(matches!(outcome, Some(WaitOutcome::Ready(r)) if r.contains(1)));
            assert_eq!(woken, 0, "a wait woken by tick {tick}'s frame allocated");
            let timed_out = allocations_of(|| {
                outcome = Some(waiter.wait(Duration::from_micros(200)).unwrap());
            });
            assert_eq!(outcome, Some(WaitOutcome::TimedOut));
            assert_eq!(timed_out, 0, "a wait that timed out allocated");
            assert!(subscriber.latest_into(&mut frame));
        }
    });
}
