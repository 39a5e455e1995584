//! Publish-subscribe, waking, isolation and cleanup within one process. Each test runs under a
//! run id of its own, so the tests run in parallel without crossing.

mod common;

use common::{in_fresh_run, potential, remove_and_check};
use frames::{ModuleId, PotentialFrame, SensorFrame};
use ipc::{CleanupError, IpcNode, OpenError, RunId, Topic, TypedTopic, WaitOutcome, topics};
use std::time::{Duration, Instant};

const AVOID: TypedTopic<PotentialFrame> = topics::potential(ModuleId::AVOID);
const PATIENCE: Duration = Duration::from_secs(5);

#[test]
fn a_publisher_and_a_subscriber_exchange_a_potential_frame() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "pubsub").unwrap();
        let publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        let sent = potential(11);
        publisher.publish(&sent).unwrap();
        assert_eq!(subscriber.latest(), Some(sent));
        assert_eq!(subscriber.latest(), None);
        assert_eq!(subscriber.error_count(), 0);
    });
}

#[test]
fn latest_returns_the_newest_of_several_frames() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "latest").unwrap();
        let publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        for tick in 1..=45 {
            publisher.publish(&potential(tick)).unwrap();
        }
        assert_eq!(subscriber.latest().map(|f| f.header.tick), Some(45));
        assert_eq!(subscriber.latest(), None);
    });
}

#[test]
fn latest_into_writes_only_when_a_frame_arrived() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "latest-into").unwrap();
        let publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        let mut out = potential(0);
        assert!(!subscriber.latest_into(&mut out));
        assert_eq!(out, potential(0));
        publisher.publish(&potential(3)).unwrap();
        publisher.publish(&potential(4)).unwrap();
        assert!(subscriber.latest_into(&mut out));
        assert_eq!(out, potential(4));
        assert!(!subscriber.latest_into(&mut out));
        assert_eq!(out, potential(4));
    });
}

#[test]
fn a_late_subscriber_receives_the_history_frame() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "history").unwrap();
        let publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
        publisher.publish(&potential(1)).unwrap();
        publisher.publish(&potential(2)).unwrap();
        let late = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        // History lives in the publisher: it hands it over on its next send or connection update.
        publisher.update_connections().unwrap();
        assert_eq!(late.latest().map(|f| f.header.tick), Some(2));
    });
}

#[test]
fn a_waiter_wakes_on_publish_and_times_out_otherwise() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "waiter").unwrap();
        let publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
        let waiter = node.waiter(&[AVOID.topic()]).unwrap();

        let started = Instant::now();
        assert_eq!(
            waiter.wait(Duration::from_millis(30)).unwrap(),
            WaitOutcome::TimedOut
        );
        assert!(started.elapsed() >= Duration::from_millis(30));

        publisher.publish(&potential(1)).unwrap();
        match waiter.wait(PATIENCE).unwrap() {
            WaitOutcome::Ready(ready) => assert!(ready.contains(0)),
            other => panic!("expected a wake, got {other:?}"),
        }
        // The notification was consumed: the next wait sleeps again.
        assert_eq!(waiter.wait(Duration::ZERO).unwrap(), WaitOutcome::TimedOut);
    });
}

#[test]
fn a_waiter_is_woken_by_a_publisher_on_another_thread() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "waiter-thread").unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        let waiter = node.waiter(&[AVOID.topic()]).unwrap();
        let writer_run = run.clone();
        let (read_tx, read_rx) = std::sync::mpsc::channel::<()>();
        let writer = std::thread::spawn(move || {
            let node = IpcNode::create(&writer_run, "writer-thread").unwrap();
            let publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
            // Most likely the reader is asleep in its wait by now; if it is not, the wake
            // is still pending for it, and the test holds either way.
            std::thread::sleep(Duration::from_millis(20));
            publisher.publish(&potential(9)).unwrap();
            // The frame lives in the publisher's memory: keep the port until the reader says
            // it has read (or gave up: its end of the channel is dropped).
            let _ = read_rx.recv();
        });
        let woken = waiter.wait(PATIENCE).unwrap();
        let read = subscriber.latest().map(|f| f.header.tick);
        drop(read_tx);
        assert!(matches!(woken, WaitOutcome::Ready(_)), "{woken:?}");
        assert_eq!(read, Some(9));
        writer.join().unwrap();
    });
}

#[test]
fn a_waiter_reports_which_of_its_topics_were_published() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "waiter-many").unwrap();
        let topics = [
            AVOID.topic(),
            Topic::Potential(ModuleId::COMPASS),
            Topic::Sensors,
        ];
        let compass = node
            .publisher::<PotentialFrame>(topics::potential(ModuleId::COMPASS))
            .unwrap();
        let waiter = node.waiter(&topics).unwrap();
        compass.publish(&potential(1)).unwrap();
        match waiter.wait(PATIENCE).unwrap() {
            WaitOutcome::Ready(ready) => assert_eq!(ready.iter().collect::<Vec<_>>(), vec![1]),
            other => panic!("expected a wake, got {other:?}"),
        }
    });
}

#[test]
fn a_composer_waiter_watches_the_active_set_and_every_module_slot() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "waiter-every-slot").unwrap();
        // What a composer of a run with every slot taken waits on: 1 + MAX_MODULES topics.
        let mut topics = vec![Topic::ActiveSet];
        topics.extend((0..frames::MAX_MODULES as u8).map(|m| Topic::Potential(ModuleId(m))));
        assert_eq!(topics.len(), 33);
        let last = ModuleId(frames::MAX_MODULES as u8 - 1);
        let publisher = node
            .publisher::<PotentialFrame>(topics::potential(last))
            .unwrap();
        let waiter = node.waiter(&topics).unwrap();
        publisher.publish(&potential(1)).unwrap();
        match waiter.wait(PATIENCE).unwrap() {
            WaitOutcome::Ready(ready) => assert_eq!(ready.iter().collect::<Vec<_>>(), vec![32]),
            other => panic!("expected a wake, got {other:?}"),
        }
    });
}

#[test]
fn a_waiter_needs_at_least_one_topic() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "waiter-none").unwrap();
        assert!(matches!(
            node.waiter(&[]),
            Err(OpenError::WaitTopicCount { requested: 0 })
        ));
    });
}

#[test]
fn two_runs_do_not_see_each_others_frames() {
    let (run_a, run_b) = (RunId::fresh(), RunId::fresh());
    {
        let node_a = IpcNode::create(&run_a, "run-a").unwrap();
        let node_b = IpcNode::create(&run_b, "run-b").unwrap();
        let publisher_a = node_a.publisher::<PotentialFrame>(AVOID).unwrap();
        let subscriber_a = node_a.subscriber::<PotentialFrame>(AVOID).unwrap();
        let subscriber_b = node_b.subscriber::<PotentialFrame>(AVOID).unwrap();
        let waiter_b = node_b.waiter(&[AVOID.topic()]).unwrap();
        publisher_a.publish(&potential(5)).unwrap();
        assert_eq!(subscriber_a.latest().map(|f| f.header.tick), Some(5));
        assert_eq!(subscriber_b.latest(), None);
        assert_eq!(
            waiter_b.wait(Duration::from_millis(20)).unwrap(),
            WaitOutcome::TimedOut
        );
        // Removing run B while run A is alive must leave run A intact.
        assert!(matches!(
            ipc::remove_run_resources(&run_b),
            Err(CleanupError::RunStillAlive { alive: 1 })
        ));
        drop((subscriber_b, waiter_b, node_b));
        remove_and_check(&run_b);
        assert!(!ipc::run_files(&run_a).is_empty());
        publisher_a.publish(&potential(6)).unwrap();
        assert_eq!(subscriber_a.latest().map(|f| f.header.tick), Some(6));
    }
    remove_and_check(&run_a);
}

#[test]
fn cleanup_removes_every_file_of_the_run_and_only_after_it_ended() {
    let run = RunId::fresh();
    {
        let node = IpcNode::create(&run, "cleanup").unwrap();
        let _publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
        let _subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        let _waiter = node.waiter(&[AVOID.topic()]).unwrap();
        let files = ipc::run_files(&run);
        assert!(
            files
                .iter()
                .any(|f| f.parent() == Some(std::path::Path::new(ipc::SHM_DIR))),
            "{files:?}"
        );
        assert!(
            files.iter().any(|f| f.starts_with(ipc::private_root())),
            "{files:?}"
        );
        assert!(matches!(
            ipc::remove_run_resources(&run),
            Err(CleanupError::RunStillAlive { .. })
        ));
    }
    let removed = ipc::remove_run_resources(&run).unwrap();
    assert_eq!(removed.dead_nodes, 0);
    assert!(ipc::run_files(&run).is_empty());
}

/// A port of the wrong frame type on a typed topic does not compile (`ipc::topics`); iceoryx2
/// still refuses one at run time, for a peer the compiler never saw (another program, the
/// Python kit), here one opened through [`TypedTopic::carrying`].
#[test]
fn one_topic_refuses_a_second_frame_type() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "types").unwrap();
        let foreign = TypedTopic::<PotentialFrame>::carrying(Topic::Sensors);
        let _potential = node.subscriber(foreign).unwrap();
        assert!(matches!(
            node.subscriber::<SensorFrame>(topics::SENSORS),
            Err(OpenError::PublishSubscribe { .. })
        ));
    });
}

#[test]
fn a_restarted_writer_can_open_its_topic_beside_the_old_one() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "two-writers").unwrap();
        let old = node.publisher::<PotentialFrame>(AVOID).unwrap();
        let new = node.publisher::<PotentialFrame>(AVOID).unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        old.publish(&potential(1)).unwrap();
        new.publish(&potential(2)).unwrap();
        let mut seen = Vec::new();
        subscriber.drain(|f| seen.push(f.header.tick));
        seen.sort();
        assert_eq!(seen, vec![1, 2]);
    });
}
