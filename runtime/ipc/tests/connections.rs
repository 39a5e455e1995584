//! A port that sends seldom holds no descriptor of a peer that is gone once it updates its
//! connections: the supervisor publishes module control and the active set only on the
//! mission's events, and its processes are killed and restarted meanwhile. The only test of
//! this binary, so that the descriptors counted are this test's alone.

mod common;

use common::in_fresh_run;
use frames::ModuleControlFrame;
use ipc::{IpcNode, Topic, topics};

/// This process's open file descriptors.
fn open_fds() -> usize {
    std::fs::read_dir("/proc/self/fd").unwrap().count()
}

#[test]
fn a_publisher_updating_its_connections_lets_go_of_readers_that_are_gone() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "seldom-writer").unwrap();
        let control = node
            .publisher::<ModuleControlFrame>(topics::CONTROL)
            .unwrap();
        control.update_connections().unwrap();
        let alone = open_fds();
        for round in 0..3 {
            let reader = IpcNode::create(run, "reader").unwrap();
            let subscriber = reader
                .subscriber::<ModuleControlFrame>(topics::CONTROL)
                .unwrap();
            let waiter = reader.waiter(&[Topic::Control]).unwrap();
            // Sent while the reader lives (as the supervisor's control is, to a module that is
            // killed later): the writer connects to its subscriber and to its listener.
            control.publish(&ModuleControlFrame::default()).unwrap();
            let connected = open_fds();
            assert!(
                connected > alone,
                "round {round}: connecting a reader opened no descriptor ({alone} → {connected})"
            );
            drop((subscriber, waiter, reader));
            control.update_connections().unwrap();
            assert_eq!(
                open_fds(),
                alone,
                "round {round}: the writer still holds descriptors of its reader that is gone \
                 (its data connection or its listener's)"
            );
        }
    });
}
