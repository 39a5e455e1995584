//! The ROS 2 section of `pfnav bench`, quick, through the real pfnav binary: a real-time run of
//! `small` without the ROS 2 bridge and one with it (`pfnav run small --realtime [--ros2]`, in
//! a DDS domain of the test's own), the bench hearing `/cmd_vel` over DDS on localhost. The
//! bridge's Twists are heard and told to be the composer's commands, within bounds a working
//! bridge keeps; every figure the report promises is there; and the runs leave no process and
//! no shared-memory file behind.

use bench::report::{BenchData, BenchReport, render_text};
use std::path::Path;
use std::time::{Duration, Instant};

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav");

/// The processes whose command line names one of `runs` (every process of a run is given
/// `--run <id>`), waiting up to 10 s for them to go (a supervisor's janitor may still be
/// ending).
fn processes_of(runs: &[String]) -> Vec<String> {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let found: Vec<String> = std::fs::read_dir("/proc")
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let cmdline = std::fs::read(e.path().join("cmdline")).ok()?;
                let line = String::from_utf8_lossy(&cmdline).replace('\0', " ");
                runs.iter()
                    .any(|run| line.contains(run.as_str()))
                    .then_some(line)
            })
            .collect();
        if found.is_empty() || Instant::now() > deadline {
            return found;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn the_ros2_section_hears_the_bridge_s_cmd_vel_and_measures_its_cost_beside_the_run_without_it() {
    let runs_before = ipc::runs_with_files();
    let run = bench::ros2::measure(Path::new(PFNAV), 1).unwrap_or_else(|error| panic!("{error:#}"));
    assert_eq!((run.without.runs, run.with.runs), (1, 1), "{run:?}");
    assert!(!run.without.bridge && run.with.bridge);
    // The window is ticks 40-220 of each run: about 180 ticks, a snapshot every 20.
    for setting in [&run.without, &run.with] {
        assert!((100..=200).contains(&setting.ticks), "{setting:?}");
        assert_eq!(setting.restarts, 0, "{setting:?}");
    }
    // Without the bridge no process called ros2 runs, and no command is heard.
    assert!(
        !run.without.cpu_ns.contains_key("ros2"),
        "{:?}",
        run.without
    );
    assert_eq!(run.without.sent, 0);

    let data = BenchData {
        ros2: Some(run.clone()),
        ..BenchData::default()
    };
    let report = BenchReport::from_data(&data);
    let json = serde_json::to_value(&report).unwrap();
    let section = &json["ros2"];
    for key in [
        "bridge_cpu_per_tick_us",
        "bridge_allocations_per_tick",
        "composer_cpu_per_tick_us_without",
        "composer_cpu_per_tick_us_with",
        "composer_misses_without",
        "composer_misses_with",
        "cmd_vel_latency_p50_us",
        "cmd_vel_latency_p99_us",
        "cmd_vel_latency_max_us",
        "bridge_write_p50_us",
        "heard",
        "sent",
        "steal_ms",
    ] {
        assert!(section[key].is_number(), "{key}: {section}");
    }
    for process in [
        "supervisor",
        "driver",
        "avoid",
        "compass",
        "mapnavi",
        "composer",
    ] {
        for setting in ["cpu_per_tick_us_without", "cpu_per_tick_us_with"] {
            let us = section[setting][process].as_f64();
            assert!(
                us.is_some_and(|us| us > 0.0),
                "{setting} {process}: {section}"
            );
        }
    }
    let number = |key: &str| section[key].as_f64().unwrap();
    // The bridge works for its ticks: it is charged CPU and allocates (its messages are built
    // anew every tick), and RustDDS refused none of its writes.
    assert!(number("bridge_cpu_per_tick_us") > 0.0, "{section}");
    assert!(number("bridge_allocations_per_tick") > 0.0, "{section}");
    assert_eq!(section["bridge_faults"], 0, "{section}");
    assert!(number("composer_cpu_per_tick_us_with") > 0.0, "{section}");
    // Nearly every command of the window is heard, each told to be its command.
    let (heard, sent) = (number("heard"), number("sent"));
    assert!(sent >= 100.0, "{section}");
    assert!(heard >= 0.9 * sent, "{section}");
    assert_eq!(section["unmatched"], 0, "{section}");
    // A Twist comes after its command, the median within a tick (50 ms) on localhost; the
    // tail is the shared machine's, so it is only ordered, and under a second.
    let (p50, p99, max) = (
        number("cmd_vel_latency_p50_us"),
        number("cmd_vel_latency_p99_us"),
        number("cmd_vel_latency_max_us"),
    );
    assert!(
        0.0 < p50 && p50 < 50_000.0 && p50 <= p99 && p99 <= max && max < 1_000_000.0,
        "{section}"
    );
    // The bridge's write comes before the bench has the sample in hand.
    assert!(number("bridge_write_p50_us") <= p50, "{section}");
    let text = render_text(&report, &data);
    assert!(text.contains("ros2 /cmd_vel (command → DDS)"), "{text}");
    assert!(
        text.contains("composer without / with the bridge"),
        "{text}"
    );

    let left: Vec<_> = ipc::runs_with_files()
        .into_iter()
        .filter(|run| !runs_before.contains(run))
        .collect();
    assert!(left.is_empty(), "runs left files: {left:?}");
    assert_eq!(run.run_ids.len(), 2, "{run:?}");
    let left = processes_of(&run.run_ids);
    assert!(left.is_empty(), "processes left: {left:?}");
}
