//! pfnav on ROS 2's wire, heard by an independent DDS: a real-time run with `--ros2` watched by
//! Eclipse Cyclone DDS's Python binding (`runtime/ros2-dds/tests/listen.py`), which declares
//! the ROS 2 types from their `.msg` files, subscribes to `rt/cmd_vel`, `rt/scan`, `rt/odom`,
//! `rt/tf`, `rt/pfnav/events`, `rt/rosout` as a ROS 2 node does and prints what it receives. The run must arrive at the tick
//! rate, in ROS 2's units and frames, and end without leaving a file. An in-process run with
//! `--ros2` (a thread of the run, at the robot's pace) is heard likewise, tick for tick.
//!
//! Each test has a domain of its own (`ROS_DOMAIN_ID` from the test binary's pid), so parallel
//! tests do not hear each other. Discovery: Cyclone is set to unicast on localhost
//! (`CYCLONEDDS_URI`: the loopback interface, no multicast, peer 127.0.0.1), which works where
//! the loopback interface has no multicast; RustDDS announces itself by unicast to
//! 127.0.0.1's discovery ports as well as by multicast, so it needs no setting.
//!
//! A run whose driver drives a ROS 2 robot (`examples/ros2/launch.toml`) is played against a
//! robot on Cyclone DDS (`runtime/ros2-dds/tests/robot.py`: /scan, /odom and /pfnav/landmark
//! out, /cmd_vel in): forward on a clear scan, no forward motion within two ticks of a wall 15 cm
//! ahead, a zero command once /scan goes silent; the landmark the robot reports is in the run's
//! sensor frames (its record), MapNavi finds it, and it is gone once the robot falls silent; the
//! compass is /odom's, or /imu's when the launch entry says `heading = "imu"`.
//!
//! The Python environment is `target/ros2-venv` from `runtime/ros2/install.sh` (`.ci/run`
//! runs it); without it these tests fail, saying so.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;
mod child;
mod state;
use child::ChildGuard;
use state::test_env;

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav-system");

/// Cyclone DDS on the loopback interface only, discovering by unicast to 127.0.0.1 (the
/// participant indices RustDDS takes, 0 and up, are within the 20 it tries).
const CYCLONE_LOCALHOST: &str = "<CycloneDDS><Domain Id=\"any\"><General><Interfaces>\
    <NetworkInterface address=\"127.0.0.1\"/></Interfaces><AllowMulticast>false</AllowMulticast>\
    </General><Discovery><ParticipantIndex>auto</ParticipantIndex>\
    <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/>\
    </Peers></Discovery></Domain></CycloneDDS>";

/// How long the listener listens once the first message has come, s.
const LISTEN_S: f64 = 3.0;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests package lies in the workspace")
        .to_path_buf()
}

/// The interpreter with Cyclone DDS, from `runtime/ros2/install.sh`.
fn python() -> PathBuf {
    let python = workspace_root().join("target/ros2-venv/bin/python3");
    assert!(
        python.exists(),
        "no Cyclone DDS environment at {}: run runtime/ros2/install.sh first (.ci/run does)",
        python.display()
    );
    python
}

/// A DDS domain for this test binary's test `k`: from the pid, in 1-232 (0 is everyone's).
fn domain(k: u32) -> u16 {
    (1 + (std::process::id() * 2 + k) % 232) as u16
}

fn pfnav(args: &[&str], domain: &str) -> ChildGuard {
    let child = Command::new(PFNAV)
        .args(args)
        .envs(test_env())
        .env("ROS_DOMAIN_ID", domain)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    ChildGuard(Some(child))
}

/// What the listener heard: one JSON object per message, by topic.
struct Heard {
    lines: Vec<Value>,
}

impl Heard {
    fn of(&self, topic: &str) -> Vec<&Value> {
        self.lines.iter().filter(|l| l["topic"] == topic).collect()
    }
}

/// Listens in `domain` for [`LISTEN_S`] and returns what was heard.
fn listen(domain: u16) -> Heard {
    listen_for(domain, LISTEN_S)
}

/// Listens in `domain` for `seconds` from the first message and returns what was heard. Its
/// lines go to a file, not a pipe: a pipe nobody reads while the listener runs would fill and
/// stop it.
fn listen_for(domain: u16, seconds: f64) -> Heard {
    listen_until(domain, seconds, false)
}

/// [`listen_for`], stopping half a second after the run's end event when `until_end`.
fn listen_until(domain: u16, seconds: f64, until_end: bool) -> Heard {
    let mut args = vec![seconds.to_string()];
    args.extend(until_end.then(|| "--until-end".to_owned()));
    Heard {
        lines: run_peer("listen", domain, &args),
    }
}

/// Runs the Cyclone DDS peer `runtime/ros2-dds/tests/<name>.py` in `domain` with `args` to its
/// end, and gives what it printed, one JSON object a line, the last `{"done": true, ...}`.
fn run_peer(name: &str, domain: u16, args: &[String]) -> Vec<Value> {
    let script = workspace_root().join(format!("runtime/ros2-dds/tests/{name}.py"));
    let out = std::env::temp_dir().join(format!(
        "pfnav-ros2-{name}-{}-{domain}.jsonl",
        std::process::id()
    ));
    let child = Command::new(python())
        .arg(script)
        .arg(domain.to_string())
        .args(args)
        .env("CYCLONEDDS_URI", CYCLONE_LOCALHOST)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("starting the Cyclone DDS peer {name}.py: {e}"));
    let output = ChildGuard(Some(child)).wait_with_timeout(Duration::from_secs(90));
    let text = std::fs::read_to_string(&out).unwrap();
    std::fs::remove_file(&out).unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{name}.py failed: {stderr}");
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).expect("the peer prints JSON lines"))
        .collect();
    assert_eq!(
        lines.last().map(|l| &l["done"]),
        Some(&Value::Bool(true)),
        "{name}.py heard nothing or did not finish: {text}\n{stderr}"
    );
    lines
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

#[test]
fn a_realtime_run_with_ros2_publishes_cmd_vel_scan_odom_and_tf_at_20_hz_in_ros_units() {
    let scenario = map::scenario::load("small").unwrap();
    let robot = scenario.robot;
    let domain = domain(0);
    let run = pfnav(
        &["run", "small", "--realtime", "--ros2", "--json"],
        &domain.to_string(),
    );
    let heard = listen(domain);
    let done = heard.lines.last().unwrap();
    // SIGTERM ends the run (its supervisor stops every process and removes the run's files).
    let summary = end_run(run);
    let run_id = summary["run_id"].as_str().unwrap();
    assert!(
        state::run_files(run_id).is_empty(),
        "left: {:?}",
        state::run_files(run_id)
    );
    let ros2 = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["role"] == "ros2")
        .unwrap_or_else(|| panic!("no ros2 process in {summary}"));
    assert_eq!(ros2["restarts"], 0, "{ros2}");
    assert_eq!(summary["collisions"], 0, "{summary}");
    assert_eq!(summary["unsafe_commands"], 0, "{summary}");

    // The rates: each topic's messages over the listener's window, from its first message on.
    let window = LISTEN_S - 0.5;
    let mut rates = Vec::new();
    for topic in ["cmd_vel", "scan", "odom", "tf"] {
        let messages = heard.of(topic);
        assert!(
            !messages.is_empty(),
            "nothing on /{topic}: {}",
            done["counts"]
        );
        let first = f(&messages[0]["rx"]);
        let count = messages
            .iter()
            .filter(|m| f(&m["rx"]) < first + window)
            .count();
        let hz = count as f64 / window;
        rates.push(format!("/{topic} {hz:.1} Hz"));
        // 20 Hz, with room for a loaded machine's late ticks and DDS's batching at the edges.
        assert!(
            (16.0..=24.0).contains(&hz),
            "/{topic}: {count} messages in {window} s ({hz:.1} Hz), expected about 20 Hz"
        );
    }
    eprintln!("received {}: {}", done["counts"], rates.join(", "));

    // /cmd_vel: m/s and rad/s within the robot's limits, a planar twist; the robot moves.
    let max_speed = robot.max_speed_cm_s / 100.0;
    let mut forward = 0;
    for m in heard.of("cmd_vel") {
        let (linear, angular) = (&m["linear"], &m["angular"]);
        let x = f(&linear["x"]);
        assert!(
            x.abs() <= max_speed + 1e-9,
            "linear.x {x} m/s over {max_speed}"
        );
        assert!(f(&angular["z"]).abs() <= robot.max_turn_rad_s + 1e-9, "{m}");
        for zero in [&linear["y"], &linear["z"], &angular["x"], &angular["y"]] {
            assert_eq!(f(zero), 0.0, "{m}");
        }
        forward += usize::from(x > 0.0);
    }
    assert!(forward > 0, "no forward command in {LISTEN_S} s");

    // /scan: N rays round from behind, in metres, inf beyond reach, on the tick grid.
    let n = robot.directions;
    let range_max = (robot.psd_max_range_cm / 100.0) as f32;
    let step = 2.0 * std::f64::consts::PI / n as f64;
    let scans = heard.of("scan");
    let mut finite = 0;
    for m in &scans {
        assert_eq!(m["frame_id"], "base_link");
        assert_eq!(f(&m["angle_min"]) as f32, -std::f32::consts::PI);
        assert_eq!(f(&m["angle_increment"]) as f32, step as f32);
        assert_eq!(
            f(&m["angle_max"]) as f32,
            (-std::f64::consts::PI + step * (n - 1) as f64) as f32
        );
        assert_eq!(f(&m["range_max"]) as f32, range_max);
        assert_eq!(f(&m["scan_time"]) as f32, 0.05);
        let ranges = m["ranges"].as_array().unwrap();
        assert_eq!(ranges.len(), n, "{m}");
        for r in ranges {
            if r == "inf" {
                continue;
            }
            let r = f(r) as f32;
            assert!((0.0..=range_max).contains(&r), "range {r} m: {m}");
            finite += 1;
        }
    }
    assert!(
        finite > 0,
        "no scan saw a wall: the small world's are in reach"
    );
    let stamps: Vec<f64> = scans.iter().map(|m| f(&m["stamp"])).collect();
    for pair in stamps.windows(2) {
        let ticks = (pair[1] - pair[0]) / 0.05;
        assert!(
            ticks > 0.5 && (ticks - ticks.round()).abs() < 1e-3,
            "scan stamps {pair:?} are not whole ticks apart"
        );
    }
    // The run's time line is the wall clock.
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64();
    assert!((now - stamps[0]).abs() < 120.0, "scan stamp {}", stamps[0]);

    // /odom and /tf: odom → base_link in metres, from the start pose, a rotation about z.
    let odom = heard.of("odom");
    let start = &odom[0]["position"];
    let (sx, sy) = (
        scenario.start.position.x / 100.0,
        scenario.start.position.y / 100.0,
    );
    assert!(
        (f(&start["x"]) - sx).hypot(f(&start["y"]) - sy) < 0.5,
        "first /odom at {start}, the start is ({sx}, {sy}) m"
    );
    for m in &odom {
        assert_eq!(m["frame_id"], "odom");
        assert_eq!(m["child_frame_id"], "base_link");
        let q = &m["orientation"];
        let norm = [&q["x"], &q["y"], &q["z"], &q["w"]]
            .iter()
            .map(|v| f(v).powi(2))
            .sum::<f64>();
        assert!((norm - 1.0).abs() < 1e-9 && f(&q["x"]) == 0.0 && f(&q["y"]) == 0.0);
        assert!(f(&m["linear"]["x"]).abs() <= max_speed + 1e-9, "{m}");
    }
    for m in heard.of("tf") {
        let transforms = m["transforms"].as_array().unwrap();
        assert_eq!(transforms.len(), 1, "{m}");
        assert_eq!(transforms[0]["frame_id"], "odom");
        assert_eq!(transforms[0]["child_frame_id"], "base_link");
        let t = &transforms[0]["translation"];
        assert!((f(&t["x"]) - sx).hypot(f(&t["y"]) - sy) < 5.0, "{m}");
    }

    // /pfnav/events: a JSON object per notice, the mission's first ARRIVAL at tick 0 among them
    // though it came before the listener (the topic keeps its history for late joiners); each
    // is on /rosout too, as a line of text.
    let events: Vec<Value> = heard
        .of("pfnav/events")
        .iter()
        .map(|m| serde_json::from_str(m["data"].as_str().unwrap()).unwrap())
        .collect();
    assert!(
        events
            .iter()
            .any(|e| e["kind"] == "event" && e["event"] == "ARRIVAL" && e["tick"] == 0),
        "{events:?}"
    );
    for e in &events {
        assert!(e["tick"].is_u64() && e["kind"].is_string(), "{e}");
    }
    let rosout = heard.of("rosout");
    assert!(
        rosout
            .iter()
            .any(|m| m["name"] == "pfnav" && m["msg"].as_str().unwrap().contains("ARRIVAL")),
        "{rosout:?}"
    );
}

#[test]
fn a_killed_ros2_bridge_is_restarted_and_publishing_resumes() {
    let domain = domain(2);
    let run = pfnav(
        &[
            "run",
            "small",
            "--realtime",
            "--ros2",
            "--chaos",
            "kill:ros2:30",
            "--json",
        ],
        &domain.to_string(),
    );
    let heard = listen_for(domain, 5.0);
    let summary = end_run(run);
    assert!(state::run_files(summary["run_id"].as_str().unwrap()).is_empty());
    let ros2 = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["role"] == "ros2")
        .unwrap();
    assert!(ros2["restarts"].as_u64().unwrap() >= 1, "{ros2}");
    assert_eq!(summary["unsafe_commands"], 0, "{summary}");
    // Over 5 s at 20 Hz: 100 commands; a restart (a new process, a new DDS participant found
    // again) loses a few ticks, never a second.
    let rx: Vec<f64> = heard.of("cmd_vel").iter().map(|m| f(&m["rx"])).collect();
    let gap = rx.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(rx.len() >= 80, "{} commands in 5 s", rx.len());
    assert!(gap < 1.0, "no command for {gap:.2} s");
    eprintln!(
        "{} restarts of the bridge; {} commands in 5 s, the longest gap {gap:.2} s",
        ros2["restarts"],
        rx.len()
    );
}

#[test]
fn an_in_process_run_with_ros2_is_heard_tick_for_tick_at_the_robot_s_pace() {
    let domain = domain(3);
    let dir = state::private_dir(&std::env::temp_dir(), "pfnav-ros2-in-process-");
    let record_path = dir.path().join("run.pfrec");
    let run = pfnav(
        &[
            "run",
            "small",
            "--in-process",
            "--ros2",
            "--record",
            record_path.to_str().unwrap(),
            "--json",
        ],
        &domain.to_string(),
    );
    let heard = listen_until(domain, 120.0, true);
    let output = run.wait_with_timeout(Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stderr}");
    let summary: Value = serde_json::from_slice(&output.stdout).unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    // What the run says it handed over and published: every tick, none dropped (at 50 ms a tick
    // the DDS thread never falls 64 ticks behind), no write refused.
    let published = stderr
        .lines()
        .find(|l| l.starts_with("pfnav: published on ROS 2: "))
        .unwrap_or_else(|| panic!("no count of what was published: {stderr}"));
    assert!(
        published.contains(&format!(
            ": {steps} of {steps} ticks on /cmd_vel, {steps} on /scan"
        )) && published.contains("(0 ticks dropped on a full queue, 0 writes refused by DDS)"),
        "{published}"
    );

    // What the listener heard: every tick from the moment DDS matched it (discovery takes a
    // few ticks, 2 s at most allowed), each command the record's at its tick, in order.
    let record = record::Record::read(&record_path).unwrap();
    let commands: Vec<(f64, f64)> = record
        .ticks()
        .map(|t| (t.command.v_cm_s / 100.0, -t.command.omega_rad_s))
        .collect();
    assert_eq!(commands.len() as u64, steps);
    let cmd_vel: Vec<(f64, f64)> = heard
        .of("cmd_vel")
        .iter()
        .map(|m| (f(&m["linear"]["x"]), f(&m["angular"]["z"])))
        .collect();
    let margin = 40;
    assert!(
        cmd_vel.len() as u64 + margin >= steps,
        "{} of {steps} commands heard",
        cmd_vel.len()
    );
    let same = |a: &(f64, f64), b: &(f64, f64)| (a.0 - b.0).abs() + (a.1 - b.1).abs() < 1e-12;
    let mut at = 0;
    for c in &cmd_vel {
        let found = commands[at..].iter().position(|r| same(r, c));
        at += found.unwrap_or_else(|| panic!("{c:?} is no later command of the record")) + 1;
    }
    for topic in ["scan", "odom", "tf"] {
        let count = heard.of(topic).len() as u64;
        assert!(count + margin >= steps, "{count} of {steps} on /{topic}");
    }
    // The scans' stamps are whole ticks apart on the run's time line, in order.
    let scans = heard.of("scan");
    let stamps: Vec<f64> = scans.iter().map(|m| f(&m["stamp"])).collect();
    for pair in stamps.windows(2) {
        let ticks = (pair[1] - pair[0]) / 0.05;
        assert!(
            ticks > 0.5 && (ticks - ticks.round()).abs() < 1e-3,
            "scan stamps {pair:?} are not whole ticks apart"
        );
    }
    // The mission's events, the first ARRIVAL among them (kept for late joiners), and the end.
    let events: Vec<Value> = heard
        .of("pfnav/events")
        .iter()
        .map(|m| serde_json::from_str(m["data"].as_str().unwrap()).unwrap())
        .collect();
    assert!(
        events
            .iter()
            .any(|e| e["event"] == "ARRIVAL" && e["tick"] == 0),
        "{events:?}"
    );
    let end = events.iter().find(|e| e["kind"] == "end").unwrap();
    assert_eq!(
        (&end["goal"], &end["steps"]),
        (&Value::Bool(true), &summary["steps"])
    );
    eprintln!(
        "{steps} ticks in process; heard {} commands, {} scans; {published}",
        cmd_vel.len(),
        scans.len()
    );
}

/// The ROS 2 robot of `runtime/ros2-dds/tests/robot.py` in `domain`: what it printed, one JSON
/// object a line.
fn play_robot(domain: u16) -> Vec<Value> {
    run_peer("robot", domain, &[])
}

#[test]
fn the_ros2_driver_drives_forward_on_a_clear_scan_stops_at_a_wall_and_when_the_scan_goes_silent() {
    let robot = map::scenario::load("small").unwrap().robot;
    let domain = domain(1);
    let launch = workspace_root().join("examples/ros2/launch.toml");
    let dir = state::private_dir(&std::env::temp_dir(), "pfnav-ros2-robot-");
    let (lines, summary, record) = drive_the_played_robot(&launch, &dir, domain);
    let run_id = summary["run_id"].as_str().unwrap();
    assert!(state::run_files(run_id).is_empty());
    assert_eq!(summary["unsafe_commands"], 0, "{summary}");
    // The robot's two bad rays a scan (NaN, negative) were taken as no reading, and counted.
    let driver = &summary["processes"][0];
    assert_eq!(driver["name"], "driver");
    let faults = driver["faults"].as_u64().unwrap();
    assert!(faults >= 20 && faults.is_multiple_of(2), "{driver}");

    // The commands the robot received in each phase: (s into the phase, linear.x, angular.z).
    let commands = |phase: &str| -> Vec<(f64, f64, f64)> {
        lines
            .iter()
            .filter(|l| l["phase"] == phase && l.get("linear_x").is_some())
            .map(|l| (f(&l["since"]), f(&l["linear_x"]), f(&l["angular_z"])))
            .collect()
    };
    let max_speed = robot.max_speed_cm_s / 100.0;
    let clear = commands("clear");
    assert!(
        clear.iter().filter(|c| c.1 > 0.0).count() >= 5,
        "a clear scan, and the robot was not sent forward: {clear:?}"
    );
    assert!(clear.iter().all(|c| c.1 <= max_speed + 1e-9), "{clear:?}");
    // A wall 15 cm ahead: forward motion ends within two ticks of the run once the driver has
    // the scan that shows it, and does not come back. Seen from the robot, which sends a scan
    // and reads /cmd_vel once a tick of its own: at most one tick until the driver reads the
    // scan, two until its command goes out, one until the robot reads it; 0.10-0.15 s here,
    // 0.20 s allowed for a loaded machine.
    let wall = commands("wall");
    let first_stop = wall
        .iter()
        .find(|c| c.1 <= 0.0)
        .unwrap_or_else(|| panic!("the robot was never stopped at the wall: {wall:?}"));
    assert!(
        first_stop.0 <= 0.2 + 1e-9,
        "stopped only {} s after the wall",
        first_stop.0
    );
    let late: Vec<_> = wall.iter().filter(|c| c.0 > first_stop.0).collect();
    assert!(late.len() >= 20, "{wall:?}");
    assert!(
        late.iter().all(|c| c.1 <= 0.0),
        "forward motion at the wall: {wall:?}"
    );
    // No scan: once the last one is older than the driver's limit (and the command of that
    // tick has come), every command is zero.
    let silent = commands("silent");
    let limit = (launch::node::SCAN_MAX_AGE_TICKS + 2) as f64 * 0.05;
    let stopped: Vec<_> = silent.iter().filter(|c| c.0 > limit).collect();
    assert!(stopped.len() >= 10, "{silent:?}");
    assert!(
        stopped.iter().all(|c| c.1 == 0.0 && c.2 == 0.0),
        "a silent /scan, and the robot was still driven: {silent:?}"
    );
    eprintln!(
        "forward on a clear scan after {:.2} s; stopped {:.2} s after the wall; {} commands, \
         all zero, {limit:.2} s after the scan went silent",
        clear.iter().find(|c| c.1 > 0.0).unwrap().0,
        first_stop.0,
        stopped.len()
    );

    // The landmark sensor: the robot reported landmark 2 at the wall, first by horizontal
    // receiver 1, then from above in its near zone, and nothing before or after. The run's
    // sensor frames (as recorded) carry exactly those readings, no other.
    let readings: Vec<(u64, u8, u8, u8)> = record
        .ticks()
        .filter_map(|t| t.sensors.as_ref())
        .map(|s| (s.header.tick, s.landmark, s.sector, s.near))
        .collect();
    assert!(
        readings.len() >= 60,
        "{} sensor frames recorded",
        readings.len()
    );
    let heard = |sector: u8, near: u8| {
        readings
            .iter()
            .filter(|r| (r.1, r.2, r.3) == (2, sector, near))
            .count()
    };
    let (side, above) = (heard(1, 0), heard(6, 1));
    let none = readings.iter().filter(|r| r.1 == 0xFF).count();
    assert_eq!(side + above + none, readings.len(), "{readings:?}");
    // The wall phase is 2 s, 40 ticks: about 20 of each, fewer on a loaded machine.
    assert!(
        side >= 8 && above >= 8,
        "side {side}, above {above}: {readings:?}"
    );
    // Nothing before the wall; and once /pfnav/landmark is silent longer than the driver's
    // limit, no landmark (the silent phase is 1.5 s, 30 ticks, before the run is stopped).
    assert_eq!(readings[0].1, 0xFF, "{readings:?}");
    let tail = &readings[readings.len() - 10..];
    assert!(tail.iter().all(|r| r.1 == 0xFF), "{tail:?}");
    // MapNavi found it and arrived: FOUND and ARRIVAL about landmark 2, the next on the small
    // scenario's path.
    let events: Vec<(u8, u8)> = record
        .entries
        .iter()
        .filter_map(|e| match e {
            record::RecordEntry::Event(e) => Some((e.kind, e.landmark)),
            _ => None,
        })
        .collect();
    for kind in [
        frames::MissionEventKind::Found,
        frames::MissionEventKind::Arrival,
    ] {
        assert!(events.contains(&(kind.code(), 2)), "{events:?}");
    }
    eprintln!(
        "landmark 2 in {side} sensor frames by receiver 1 and {above} from above, none in \
         {none}; events {events:?}"
    );
    // The compass is the odometry's (the default), not the robot's /imu, which is turned.
    let (odom, imu) = compass_sources(&record);
    assert!(
        odom >= 60 && imu == 0,
        "{odom} frames on /odom's heading, {imu} on /imu's"
    );
}

/// How many recorded ticks after the first second have the compass of `/odom` (the pose's
/// heading, the odometry's) and how many that of robot.py's `/imu`, whose yaw is odometry's
/// plus 0.1 rad (so its heading is 0.1 rad less).
fn compass_sources(record: &record::Record) -> (usize, usize) {
    let mut counts = (0, 0);
    for t in record.ticks().skip(20) {
        let (Some(s), Some(p)) = (&t.sensors, &t.pose) else {
            continue;
        };
        let off = (s.compass_rad - p.heading_rad + std::f64::consts::PI)
            .rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        counts.0 += usize::from(off.abs() < 1e-9);
        counts.1 += usize::from((off + 0.1).abs() < 1e-9);
    }
    counts
}

#[test]
fn the_ros2_driver_takes_its_compass_from_imu_when_its_launch_entry_says_so() {
    let domain = domain(4);
    let dir = state::private_dir(&std::env::temp_dir(), "pfnav-ros2-imu-");
    let launch = dir.path().join("launch.toml");
    let text = std::fs::read_to_string(workspace_root().join("examples/ros2/launch.toml"))
        .unwrap()
        .replace("heading = \"odom\"", "heading = \"imu\"");
    assert!(text.contains("heading = \"imu\""));
    std::fs::write(&launch, text).unwrap();
    let (_, summary, record) = drive_the_played_robot(&launch, &dir, domain);
    assert!(state::run_files(summary["run_id"].as_str().unwrap()).is_empty());
    assert_eq!(summary["unsafe_commands"], 0, "{summary}");
    // The pose is still the odometry's; the compass is /imu's, 0.1 rad less, on nearly every
    // tick (a tick may see one robot tick's /odom and the previous one's /imu, when turning).
    let (odom, imu) = compass_sources(&record);
    assert!(
        imu >= 60 && imu >= 9 * odom,
        "{odom} frames on /odom's heading, {imu} on /imu's"
    );
    eprintln!("{imu} sensor frames with /imu's heading, {odom} with /odom's");
}

#[test]
fn the_landmark_message_s_type_hash_is_the_one_rosbags_computes_from_its_msg_file() {
    let msg = workspace_root().join("runtime/ros2/msg/Landmark.msg");
    let output = Command::new(python())
        .arg("-c")
        .arg(
            "import sys, pathlib\n\
             from rosbags.typesys import Stores, get_typestore, get_types_from_msg\n\
             store = get_typestore(Stores.ROS2_JAZZY)\n\
             store.register(get_types_from_msg(pathlib.Path(sys.argv[1]).read_text(), \
             'pfnav_msgs/msg/Landmark'))\n\
             print(store.hash_rihs01('pfnav_msgs/msg/Landmark'))\n",
        )
        .arg(&msg)
        .output()
        .expect("running rosbags");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    use ros2::msg::RosMessage;
    assert_eq!(
        String::from_utf8_lossy(&output.stdout).trim(),
        ros2::msg::Landmark::TYPE_HASH
    );
}

#[test]
fn a_ros_domain_id_out_of_0_to_232_is_refused_before_anything_starts() {
    for bad in ["233", "-1", "ros"] {
        let output = pfnav(&["run", "small", "--realtime", "--ros2"], bad)
            .wait_with_timeout(Duration::from_secs(30));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{bad}: {stderr}");
        assert!(
            stderr.contains(&format!("ROS_DOMAIN_ID={bad:?}")) && stderr.contains("0 to 232"),
            "{bad}: {stderr}"
        );
        assert!(
            !stderr.contains("logs in"),
            "{bad}: a run started: {stderr}"
        );
    }
}

#[test]
fn a_ros2_robot_in_lockstep_with_ros2_or_in_a_bad_domain_is_refused_before_anything_starts() {
    let launch = workspace_root().join("examples/ros2/launch.toml");
    let launch = launch.to_str().unwrap();
    let lockstep = pfnav(&["run", "small", "--lockstep", "--launch", launch], "1")
        .wait_with_timeout(Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&lockstep.stderr);
    assert_eq!(lockstep.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("process \"driver\" drives a ROS 2 robot (robot = \"ros2\"), which runs in real time only"),
        "{stderr}"
    );
    // The bridge would publish on the robot's own topics.
    let bridged = pfnav(&["run", "small", "--launch", launch, "--ros2"], "1")
        .wait_with_timeout(Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&bridged.stderr);
    assert_eq!(bridged.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--ros2 publishes the run as /cmd_vel, /scan and /odom, and process \"driver\" drives a ROS 2 robot"),
        "{stderr}"
    );
    assert!(!stderr.contains("logs in"), "{stderr}");
    let bad = pfnav(&["run", "small", "--launch", launch], "300")
        .wait_with_timeout(Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("ROS_DOMAIN_ID=\"300\""), "{stderr}");
    // Nothing started: no run, so no log directory was named.
    assert!(!stderr.contains("logs in"), "{stderr}");
}

/// Sends SIGTERM to the run's supervisor (the guard's child).
/// Ends `run` as a user does (SIGTERM: its supervisor stops every process and removes the run's
/// files) and gives its JSON summary.
fn end_run(run: ChildGuard) -> Value {
    sigterm(&run);
    let output = run.wait_with_timeout(Duration::from_secs(30));
    serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "no JSON summary ({e}): {}",
            String::from_utf8_lossy(&output.stderr)
        )
    })
}

/// A recorded real-time run of `small` with `launch` (a ROS 2 robot's) in `domain`, against the
/// robot of `robot.py` until it is done: what the robot printed, the run's summary, its record
/// (written in `dir`).
fn drive_the_played_robot(
    launch: &Path,
    dir: &tempfile::TempDir,
    domain: u16,
) -> (Vec<Value>, Value, record::Record) {
    let record_path = dir.path().join("run.pfrec");
    let run = pfnav(
        &[
            "run",
            "small",
            "--launch",
            launch.to_str().unwrap(),
            "--record",
            record_path.to_str().unwrap(),
            "--json",
        ],
        &domain.to_string(),
    );
    let lines = play_robot(domain);
    let summary = end_run(run);
    let record = record::Record::read(&record_path).unwrap();
    (lines, summary, record)
}

fn sigterm(run: &ChildGuard) {
    let pid = run.0.as_ref().unwrap().id();
    // SAFETY: kill(2) on our own child, not reaped yet.
    unsafe { libc::kill(pid as libc::pid_t, libc::SIGTERM) };
}
