//! Measures the iceoryx2 layer on this machine: node creation plus opening eight topics, and the
//! one-way latency from `Publisher::publish` to the wake-up of a `Waiter` on another thread.
//!
//! Run with `cargo run --release -p ipc --example ipc_measure`. Prints medians, never asserts.

use frames::{DirectionGrid, ModuleId, PotentialFrame};
use ipc::{IpcNode, RunId, Topic, TypedTopic, WaitOutcome, monotonic_ns, topics};
use std::time::Duration;

const TOPICS: [Topic; 8] = [
    Topic::Sensors,
    Topic::Potential(ModuleId::AVOID),
    Topic::Potential(ModuleId::COMPASS),
    Topic::Potential(ModuleId::MAPNAVI),
    Topic::Command,
    Topic::ActiveSet,
    Topic::Control,
    Topic::Events,
];

fn percentile(sorted: &[u64], p: f64) -> u64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn summary(label: &str, mut samples_ns: Vec<u64>) {
    samples_ns.sort_unstable();
    println!(
        "{label}: n={} p50={:.1} µs p90={:.1} µs p99={:.1} µs max={:.1} µs",
        samples_ns.len(),
        percentile(&samples_ns, 0.5) as f64 / 1e3,
        percentile(&samples_ns, 0.9) as f64 / 1e3,
        percentile(&samples_ns, 0.99) as f64 / 1e3,
        *samples_ns.last().unwrap() as f64 / 1e3,
    );
}

fn measure_setup(rounds: usize) {
    let (mut node_ns, mut services_ns, mut ports_ns) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..rounds {
        let run = RunId::fresh();
        {
            let t0 = monotonic_ns();
            let node = IpcNode::create(&run, "measure").unwrap();
            let t1 = monotonic_ns();
            let services: Vec<_> = TOPICS
                .iter()
                .map(|t| ipc::open_data_service::<PotentialFrame>(node.node(), &run, *t).unwrap())
                .collect();
            let t2 = monotonic_ns();
            let publishers: Vec<_> = TOPICS
                .iter()
                // Potential frames on every topic: this run of its own measures setup costs.
                .map(|t| {
                    node.publisher(TypedTopic::<PotentialFrame>::carrying(*t))
                        .unwrap()
                })
                .collect();
            let t3 = monotonic_ns();
            node_ns.push(t1 - t0);
            services_ns.push(t2 - t0);
            ports_ns.push(t3 - t2);
            drop((publishers, services));
        }
        ipc::remove_run_resources(&run).unwrap();
    }
    summary("node creation", node_ns);
    summary("node creation + 8 pub/sub services created", services_ns);
    summary(
        "8 publishers (open data + event service, publisher + notifier)",
        ports_ns,
    );
}

fn measure_latency(rounds: usize, pin: Option<usize>) {
    let run = RunId::fresh();
    {
        let topic = topics::potential(ModuleId::AVOID);
        let node = IpcNode::create(&run, "reader").unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(topic).unwrap();
        let waiter = node.waiter(&[topic.topic()]).unwrap();
        let writer_run = run.clone();
        if let Some(cpu) = pin {
            ipc::set_affinity(&[cpu]).unwrap();
        }
        let writer = std::thread::spawn(move || {
            if let Some(cpu) = pin {
                ipc::set_affinity(&[cpu]).unwrap();
            }
            let node = IpcNode::create(&writer_run, "writer").unwrap();
            let publisher = node.publisher::<PotentialFrame>(topic).unwrap();
            let mut frame = PotentialFrame::empty(ModuleId::AVOID, DirectionGrid::paper());
            // Let the reader settle into its first wait.
            std::thread::sleep(Duration::from_millis(50));
            for tick in 0..rounds as u64 {
                frame.header.tick = tick;
                frame.header.stamp_ns = monotonic_ns();
                publisher.publish(&frame).unwrap();
                std::thread::sleep(Duration::from_millis(1));
            }
        });
        let mut latencies = Vec::with_capacity(rounds);
        let mut last_tick = None;
        while last_tick != Some(rounds as u64 - 1) {
            match waiter.wait(Duration::from_secs(5)).unwrap() {
                WaitOutcome::Ready(_) => {
                    let woke = monotonic_ns();
                    if let Some(frame) = subscriber.latest() {
                        latencies.push(woke - frame.header.stamp_ns);
                        last_tick = Some(frame.header.tick);
                    }
                }
                WaitOutcome::TimedOut => panic!("no frame for 5 s"),
                WaitOutcome::TerminationRequested => return,
            }
        }
        writer.join().unwrap();
        let label = match pin {
            Some(cpu) => format!("publish -> Waiter wake, two threads both on CPU {cpu}"),
            None => "publish -> Waiter wake, two threads, unpinned".to_owned(),
        };
        summary(&label, latencies);
    }
    ipc::remove_run_resources(&run).unwrap();
}

fn measure_idle_wait(rounds: usize) {
    let run = RunId::fresh();
    {
        let node = IpcNode::create(&run, "idle").unwrap();
        let waiter = node.waiter(&TOPICS[..3]).unwrap();
        let samples = (0..rounds)
            .map(|_| {
                let t0 = monotonic_ns();
                assert_eq!(waiter.wait(Duration::ZERO).unwrap(), WaitOutcome::TimedOut);
                monotonic_ns() - t0
            })
            .collect();
        summary("Waiter::wait(0) on 3 topics, nothing pending", samples);
    }
    ipc::remove_run_resources(&run).unwrap();
}

fn show_files() {
    let run = RunId::fresh();
    {
        let node = IpcNode::create(&run, "files").unwrap();
        let _publisher = node.publisher(topics::SENSORS).unwrap();
        let _subscriber = node.subscriber(topics::SENSORS).unwrap();
        let _waiter = node.waiter(&TOPICS[..1]).unwrap();
        for file in ipc::run_files(&run) {
            println!("  live: {}", file.display());
        }
    }
    for file in ipc::run_files(&run) {
        println!("  after the node ended: {}", file.display());
    }
    println!("  removed: {:?}", ipc::remove_run_resources(&run).unwrap());
}

fn main() {
    if std::env::args().any(|a| a == "--files") {
        show_files();
        return;
    }
    measure_idle_wait(1000);
    measure_setup(30);
    measure_latency(1000, None);
    // Last: pins the main thread.
    measure_latency(1000, Some(0));
}
