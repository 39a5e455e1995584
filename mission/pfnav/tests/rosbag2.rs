//! `pfnav export RECORD --rosbag2 DIR` as a ROS 2 user meets it: the bag of a recorded run reads
//! with `rosbags` (a reader that shares no code with pfnav; `runtime/ros2/install.sh` puts it in
//! `target/ros2-venv`) as one message per tick on each tick topic at the tick's time and one per
//! event, with the record's values in ROS units, Jazzy's type hashes and definitions; and the
//! export refuses the record by any name and a directory with files in it, and leaves no
//! directory when it fails.

use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav");

/// The tick period of the run's time line, ns.
const TICK_NS: u64 = 50_000_000;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("the pfnav package lies in the workspace")
}

/// The interpreter with `rosbags`: `PFNAV_ROS2_PYTHON`, else the environment that
/// `runtime/ros2/install.sh` makes in the workspace's `target/`.
fn python() -> PathBuf {
    let python = std::env::var_os("PFNAV_ROS2_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target/ros2-venv/bin/python3"));
    assert!(
        python.exists(),
        "no Python environment with rosbags at {}: run runtime/ros2/install.sh first (.ci/run does)",
        python.display()
    );
    python
}

/// A fresh directory for `name`, in the temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfnav-rosbag2-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs pfnav with `args` in `dir`.
fn pfnav(dir: &Path, args: &[&str]) -> Output {
    Command::new(PFNAV)
        .args(args)
        .current_dir(dir)
        .env("PFNAV_STATE_DIR", dir.join("state"))
        .stdin(Stdio::null())
        .output()
        .expect("starting pfnav")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Records an in-process run of `small` as `rec.pfrec` in `dir`, and reads the record back.
fn write_record(dir: &Path) -> record::Record {
    let output = pfnav(
        dir,
        &["run", "small", "--in-process", "--record", "rec.pfrec"],
    );
    assert!(
        output.status.code().unwrap() < 2,
        "{}",
        text(&output.stderr)
    );
    record::Record::from_bytes(&std::fs::read(dir.join("rec.pfrec")).unwrap()).unwrap()
}

fn ticks(record: &record::Record) -> Vec<&record::TickRecord> {
    record
        .entries
        .iter()
        .filter_map(|e| match e {
            record::RecordEntry::Tick(t) => Some(&**t),
            _ => None,
        })
        .collect()
}

fn events(record: &record::Record) -> Vec<&record::MissionEventRecord> {
    record
        .entries
        .iter()
        .filter_map(|e| match e {
            record::RecordEntry::Event(e) => Some(e),
            _ => None,
        })
        .collect()
}

/// What `runtime/ros2/tests/read_bag.py` read of the bag `dir`.
fn read_with_rosbags(dir: &Path) -> serde_json::Value {
    let script = workspace_root().join("runtime/ros2/tests/read_bag.py");
    let output = Command::new(python())
        .arg(&script)
        .arg(dir)
        .output()
        .expect("starting python");
    assert!(
        output.status.success(),
        "rosbags could not read {}: {}",
        dir.display(),
        text(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

/// Floats the script sent as their bits (JSON's decimal text need not parse back exactly).
fn f64s(value: &serde_json::Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap()
        .iter()
        .map(|v| f64::from_bits(v.as_u64().unwrap()))
        .collect()
}

#[test]
fn a_bag_of_a_recorded_run_reads_with_rosbags_as_the_records_ticks_events_and_values() {
    // Fails at once, saying what to run, without the reader.
    python();
    let dir = scratch("read");
    let record = write_record(&dir);
    let ticks = ticks(&record);
    let events = events(&record);
    let n = ticks.len();
    assert!(n > 100, "{n} ticks");
    let output = pfnav(&dir, &["export", "rec.pfrec", "--rosbag2", "run_bag"]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    assert!(
        stdout.contains(&format!(
            "wrote a ROS 2 bag of {n} ticks and {} events to run_bag (run_bag_0.mcap",
            events.len()
        )),
        "{stdout}"
    );
    let mut names: Vec<String> = std::fs::read_dir(dir.join("run_bag"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["metadata.yaml", "run_bag_0.mcap"]);

    let bag = read_with_rosbags(&dir.join("run_bag"));
    let start = record.header.start_unix_ns;
    let tick_times: Vec<u64> = ticks.iter().map(|t| start + t.tick * TICK_NS).collect();
    for (topic, type_name) in [
        ("/cmd_vel", "geometry_msgs/msg/Twist"),
        ("/scan", "sensor_msgs/msg/LaserScan"),
        ("/odom", "nav_msgs/msg/Odometry"),
        ("/tf", "tf2_msgs/msg/TFMessage"),
        ("/pfnav/events", "std_msgs/msg/String"),
    ] {
        let t = &bag["topics"][topic];
        assert_eq!(t["type"], type_name, "{topic}: {t}");
        assert_eq!(t["definition_format"], "MSG", "{topic}");
        // The metadata's hash, the hash of the definitions in the bag and Jazzy's are one.
        assert!(t["jazzy_hash"].as_str().unwrap().starts_with("RIHS01_"));
        assert_eq!(t["metadata_hash"], t["jazzy_hash"], "{topic}");
        assert_eq!(t["own_definition_hash"], t["jazzy_hash"], "{topic}");
        assert_eq!(t["same_with_own_definitions"], true, "{topic}");
        // rosbags writes each message back to the same bytes: the CDR is ROS 2's.
        assert!(t.get("reserialised_differently").is_none(), "{topic}: {t}");
        assert_eq!(t["qos"], serde_json::json!(["RELIABLE"]), "{topic}");
        let expected = if topic == "/pfnav/events" {
            events.len()
        } else {
            n
        };
        assert_eq!(t["count"], expected, "{topic}");
        assert_eq!(t["metadata_count"], expected, "{topic}");
        if topic != "/pfnav/events" {
            let times: Vec<u64> = t["times"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap())
                .collect();
            assert_eq!(times, tick_times, "{topic}");
        }
    }
    assert_eq!(bag["message_count"], 4 * n + events.len());
    assert_eq!(bag["start_time"], tick_times[0]);
    // rosbags counts the last nanosecond in.
    assert_eq!(bag["duration"], tick_times[n - 1] - tick_times[0] + 1);
    assert_eq!(bag["ros_distro"], "jazzy");

    // Every command in m/s and counter-clockwise rad/s, every position in metres.
    let commands = bag["topics"]["/cmd_vel"]["series"].as_array().unwrap();
    let positions = bag["topics"]["/odom"]["series"].as_array().unwrap();
    for (i, tick) in ticks.iter().enumerate() {
        assert_eq!(
            f64s(&commands[i]),
            [tick.command.v_cm_s / 100.0, -tick.command.omega_rad_s],
            "tick {}",
            tick.tick
        );
        let pose = tick.pose.as_ref().unwrap();
        assert_eq!(
            f64s(&positions[i]),
            [pose.x_cm / 100.0, pose.y_cm / 100.0],
            "tick {}",
            tick.tick
        );
    }
    assert!(
        ticks.iter().any(|t| t.command.v_cm_s > 1.0),
        "the robot moves"
    );
    let scan = &bag["topics"]["/scan"]["first"];
    let sensors = ticks[0].sensors.as_ref().unwrap();
    assert_eq!(scan["frame_id"], "base_link");
    assert_eq!(
        scan["ranges"].as_array().unwrap().len(),
        sensors.ranges_cm.len()
    );
    // (Decimal text: equal to well within a float32's precision.)
    let range_max = scan["range_max"].as_f64().unwrap();
    assert!((range_max - record.header.scene.max_range_cm / 100.0).abs() < 1e-6);
    assert_eq!(
        scan["stamp"],
        serde_json::json!([tick_times[0] / 1_000_000_000, tick_times[0] % 1_000_000_000])
    );
    let tf = &bag["topics"]["/tf"]["first"];
    assert_eq!(
        (&tf["frame_id"], &tf["child_frame_id"]),
        (&"odom".into(), &"base_link".into())
    );
    let x = tf["x"].as_f64().unwrap();
    assert!((x - ticks[0].pose.as_ref().unwrap().x_cm / 100.0).abs() < 1e-12);

    // One JSON object per event: its tick, kind, landmark and new state.
    let texts = bag["events"].as_array().unwrap();
    assert_eq!(texts.len(), events.len());
    for (text, event) in texts.iter().zip(&events) {
        let json: serde_json::Value = serde_json::from_str(text.as_str().unwrap()).unwrap();
        assert_eq!(json["tick"], event.tick, "{json}");
        let kind = frames::MissionEventKind::from_code(event.kind).unwrap();
        assert_eq!(json["kind"], kind.name(), "{json}");
        assert_eq!(
            json["landmark"],
            frames::LandmarkId(event.landmark).to_string()
        );
        let state = mission::mission::MissionState::from_code(event.to_state).unwrap();
        assert_eq!(json["state"], state.name(), "{json}");
    }
    assert_eq!(
        events.last().map(|e| e.kind),
        Some(frames::MissionEventKind::Goal.code())
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rosbag2_refuses_the_record_by_any_name_and_a_directory_with_files_and_a_failure_leaves_nothing()
{
    let dir = scratch("refused");
    write_record(&dir);
    let before = std::fs::read(dir.join("rec.pfrec")).unwrap();
    std::fs::create_dir(dir.join("sub")).unwrap();
    std::fs::hard_link(dir.join("rec.pfrec"), dir.join("hard.pfrec")).unwrap();
    symlink(dir.join("rec.pfrec"), dir.join("soft.pfrec")).unwrap();
    for alias in [
        "rec.pfrec",
        "./rec.pfrec",
        "sub/../rec.pfrec",
        "hard.pfrec",
        "soft.pfrec",
    ] {
        let output = pfnav(&dir, &["export", "rec.pfrec", "--rosbag2", alias]);
        assert_eq!(output.status.code(), Some(2), "{alias}");
        let message = text(&output.stderr);
        assert!(
            message.contains(&format!(
                "refusing to export: --rosbag2 {alias} is the same file as the record rec.pfrec, \
                 which it reads"
            )),
            "{alias}: {message}"
        );
        assert_eq!(std::fs::read(dir.join("rec.pfrec")).unwrap(), before);
    }
    // A directory with a file in it is refused, naming it, and left as it was.
    std::fs::create_dir(dir.join("full")).unwrap();
    std::fs::write(dir.join("full/notes.txt"), b"mine").unwrap();
    let output = pfnav(&dir, &["export", "rec.pfrec", "--rosbag2", "full"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        text(&output.stderr).contains(
            "refusing to export: --rosbag2 full exists and is not empty: give a new or an empty \
             directory"
        ),
        "{}",
        text(&output.stderr)
    );
    let names: Vec<_> = std::fs::read_dir(dir.join("full"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["notes.txt"]);
    // An empty directory takes the bag, named after it.
    std::fs::create_dir(dir.join("empty")).unwrap();
    let output = pfnav(&dir, &["export", "rec.pfrec", "--rosbag2", "empty"]);
    assert!(output.status.success(), "{}", text(&output.stderr));
    assert!(dir.join("empty/empty_0.mcap").is_file());
    assert!(
        std::fs::read_to_string(dir.join("empty/metadata.yaml"))
            .unwrap()
            .contains("  relative_file_paths:\n    - \"empty_0.mcap\"\n")
    );
    // A record refused part way leaves no bag and nothing beside it.
    let mut bytes = before.clone();
    let at = bytes.len() - 200;
    bytes[at] = bytes[at].wrapping_add(1).max(1);
    std::fs::write(dir.join("bad.pfrec"), &bytes).unwrap();
    let output = pfnav(&dir, &["export", "bad.pfrec", "--rosbag2", "bad_bag"]);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output.stderr));
    assert!(
        text(&output.stderr).contains("corrupt record"),
        "{}",
        text(&output.stderr)
    );
    assert!(!dir.join("bad_bag").exists());
    let partial: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".partial"))
        .collect();
    assert!(partial.is_empty(), "{partial:?}");
    // Neither output given is a usage error.
    let output = pfnav(&dir, &["export", "rec.pfrec"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        text(&output.stderr).contains("--rosbag2"),
        "{}",
        text(&output.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
