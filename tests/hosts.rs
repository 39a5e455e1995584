//! A run over two hosts on one machine: two supervisors, `pfnav run --host robot` and
//! `pfnav run --host gpu` on one launch description, each with an iceoryx2 root of its own
//! (`XDG_RUNTIME_DIR`: no shared memory between them; each also has a run id of its own), linked
//! only by their bridges over Zenoh on 127.0.0.1, at a port of the test's own and without
//! multicast scouting, under a Zenoh run name of the test's own. Guards end both supervisors if a
//! test fails midway.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use zenoh::Wait;
mod child;
// Of the helpers shared by the test binaries, this one uses `nodes_of` only.
#[allow(dead_code)]
mod procs;
mod state;
use child::ChildGuard;
use state::state_dir;

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav-system");

/// A host's own iceoryx2 root: a private temporary `XDG_RUNTIME_DIR`, removed on drop.
struct HostDir(tempfile::TempDir);

impl HostDir {
    fn new(test: &str, host: &str) -> Self {
        Self(state::private_dir(
            Path::new("/tmp"),
            &format!("pfh{test}{host}"),
        ))
    }

    fn path(&self) -> &Path {
        self.0.path()
    }
}

/// A TCP port on 127.0.0.1 that was free a moment ago.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Writes a launch description over the hosts `robot` (listening on `port`) and `gpu`
/// (connecting to it), with the modules named in `on_gpu` on `gpu`, under Zenoh run `run`.
fn write_launch(dir: &Path, run: &str, port: u16, on_gpu: &[&str]) -> PathBuf {
    let host = |name: &str| {
        if on_gpu.contains(&name) {
            "host = \"gpu\"\n"
        } else {
            ""
        }
    };
    let text = format!(
        "[network]\n\
         run = \"{run}\"\n\
         scouting = false\n\
         [[network.host]]\n\
         name = \"robot\"\n\
         listen = [\"tcp/127.0.0.1:{port}\"]\n\
         [[network.host]]\n\
         name = \"gpu\"\n\
         connect = [\"tcp/127.0.0.1:{port}\"]\n\
         [[process]]\n\
         name = \"driver\"\n\
         role = \"driver\"\n\
         restart = \"never\"\n\
         [[process]]\n\
         name = \"avoid\"\n\
         role = \"avoid\"\n\
         on_stale = \"stop\"\n\
         [[process]]\n\
         name = \"compass\"\n\
         role = \"compass\"\n\
         {}\
         [[process]]\n\
         name = \"mapnavi\"\n\
         role = \"mapnavi\"\n\
         {}\
         [[process]]\n\
         name = \"composer\"\n\
         role = \"composer\"\n",
        host("compass"),
        host("mapnavi"),
    );
    let path = dir.join("hosts.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Starts `pfnav run ARGS --host HOST --json` with `root` as its iceoryx2 root.
fn start(root: &HostDir, host: &str, args: &[&str], launch: &Path) -> ChildGuard {
    let child = Command::new(PFNAV)
        .arg("run")
        .args(args)
        .arg("--launch")
        .arg(launch)
        .args(["--host", host, "--json"])
        .env("XDG_RUNTIME_DIR", root.path())
        .env("PFNAV_STATE_DIR", state_dir())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    ChildGuard(Some(child))
}

/// The JSON a run printed, and its exit status.
fn json_of(output: &Output, what: &str) -> (Value, Option<i32>) {
    let stdout = String::from_utf8_lossy(&output.stdout);
    let value = serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "{what} printed no JSON ({e}); status {}, stderr:\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        )
    });
    (value, output.status.code())
}

/// The entry of process `name` in a summary's `processes`.
fn process<'a>(summary: &'a Value, name: &str) -> &'a Value {
    summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .unwrap_or_else(|| panic!("no process {name} in {summary}"))
}

/// The in-process reference run's summary.
fn in_process(args: &[&str]) -> Value {
    let output = Command::new(PFNAV)
        .arg("run")
        .args(args)
        .args(["--in-process", "--json"])
        .output()
        .unwrap();
    json_of(&output, "the in-process run").0
}

/// The mission tick of the run supervised by `supervisor` on the host whose iceoryx2 root is
/// `root`, as `pfnav ps` shows it; `None` while the run has not begun to tick (or `ps` cannot
/// see it yet).
fn mission_tick(root: &HostDir, supervisor: u32) -> Option<u64> {
    let output = Command::new(PFNAV)
        .args(["ps", "--json"])
        .env("XDG_RUNTIME_DIR", root.path())
        .env("PFNAV_STATE_DIR", state_dir())
        .stdin(Stdio::null())
        .output()
        .expect("running pfnav ps");
    let runs: Value = serde_json::from_slice(&output.stdout).ok()?;
    runs.as_array()?
        .iter()
        .find(|run| run["supervisor_pid"] == supervisor)?["mission"]["tick"]
        .as_u64()
}

/// A Zenoh run name of the test's own.
fn run_name(test: &str) -> String {
    format!("t{}-{test}", std::process::id())
}

#[test]
fn lockstep_over_two_hosts_gives_the_in_process_trajectory_and_refuses_foreign_frames() {
    let (robot_root, gpu_root) = (HostDir::new("l", "r"), HostDir::new("l", "g"));
    let run = run_name("lockstep");
    let port = free_port();
    let launch = write_launch(robot_root.path(), &run, port, &["compass", "mapnavi"]);
    let reference = in_process(&["corridor", "--seed", "3"]);
    let args = ["corridor", "--lockstep", "--seed", "3"];

    // The module host first: its bridge keeps trying until the robot's listens.
    let gpu = start(&gpu_root, "gpu", &args, &launch);
    let robot = start(&robot_root, "robot", &args, &launch);

    // Meanwhile a peer of another pfnav version puts MapNavi frames the robot must refuse: a
    // type name of another layout, and the right name on a payload of the wrong size.
    let stop = AtomicBool::new(false);
    let (robot, gpu, foreign) = std::thread::scope(|scope| {
        let foreign = scope.spawn(|| {
            let mut config = zenoh::Config::default();
            config
                .insert_json5("connect/endpoints", &format!("[\"tcp/127.0.0.1:{port}\"]"))
                .unwrap();
            config
                .insert_json5("scouting/multicast/enabled", "false")
                .unwrap();
            let session = zenoh::open(config).wait().unwrap();
            let key = format!("pfnav/{run}/module/mapnavi/potential");
            let mut put = 0;
            while !stop.load(Ordering::Relaxed) {
                let mut wrong_name = b"pfnav.PotentialFrame.v0".to_vec();
                wrong_name.extend_from_slice(&0u64.to_le_bytes());
                let mut right_name = b"pfnav.PotentialFrame.v1".to_vec();
                right_name.extend_from_slice(&0u64.to_le_bytes());
                for (payload, attachment) in
                    [(vec![0xAB; 64], wrong_name), (vec![0; 7], right_name)]
                {
                    session
                        .put(key.as_str(), payload)
                        .attachment(attachment)
                        .wait()
                        .unwrap();
                    put += 2;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            put
        });
        let robot = robot.wait_with_timeout(Duration::from_secs(300));
        stop.store(true, Ordering::Relaxed);
        let gpu = gpu.wait_with_timeout(Duration::from_secs(60));
        (robot, gpu, foreign.join().unwrap())
    });
    let (summary, status) = json_of(&robot, "the robot's host");
    assert_eq!(
        status,
        Some(0),
        "the robot did not reach the goal safely: {summary}"
    );
    for key in [
        "trajectory_hash",
        "steps",
        "collisions",
        "reached_goal",
        "landmarks_visited",
        "events",
    ] {
        assert_eq!(
            summary[key], reference[key],
            "{key} differs between two hosts in lockstep and --in-process"
        );
    }
    // The robot's host ran no module of the other host's.
    let names: Vec<&str> = summary["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["bridge", "driver", "avoid", "composer"],
        "{summary}"
    );
    // It heard of the other host's modules through the bridges.
    let elsewhere: Vec<(&str, &str)> = summary["elsewhere"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| (r["name"].as_str().unwrap(), r["host"].as_str().unwrap()))
        .collect();
    assert_eq!(
        elsewhere,
        [("compass", "gpu"), ("mapnavi", "gpu")],
        "{summary}"
    );
    for remote in summary["elsewhere"].as_array().unwrap() {
        assert!(remote["reports"].as_u64().unwrap() > 0, "{remote}");
        assert_ne!(remote["state"], "never heard", "{remote}");
    }
    // Every foreign frame that reached the bridge was refused and counted, none taken: the
    // trajectory above is the reference's.
    let refused = process(&summary, "bridge")["faults"].as_u64().unwrap();
    assert!(foreign > 0);
    assert!(
        refused > 0 && refused <= foreign,
        "{refused} of {foreign} foreign frames refused"
    );

    let (part, status) = json_of(&gpu, "the gpu host");
    assert_eq!(status, Some(0), "{part}");
    assert_eq!(part["host"], "gpu");
    assert_eq!(part["ended_by"], "run-ended", "{part}");
    let steps = summary["steps"].as_u64().unwrap();
    for module in ["compass", "mapnavi"] {
        // One answer per tick: lockstep waited for each; the sensor frame that follows the
        // last step may be answered too before the end reaches the module.
        let ticks = process(&part, module)["ticks"].as_u64().unwrap();
        assert!(
            ticks == steps || ticks == steps + 1,
            "{module}: {ticks} answers in {steps} steps: {part}"
        );
    }
    assert_eq!(part["restarts"], 0, "{part}");
}

#[test]
fn a_real_time_run_over_two_hosts_survives_the_loss_of_the_link() {
    let (robot_root, gpu_root) = (HostDir::new("t", "r"), HostDir::new("t", "g"));
    let port = free_port();
    let launch = write_launch(robot_root.path(), &run_name("realtime"), port, &["mapnavi"]);
    let args = ["small", "--realtime", "--seed", "5"];
    let robot = start(&robot_root, "robot", &args, &launch);
    let gpu = start(&gpu_root, "gpu", &args, &launch);
    let gpu_pid = gpu.0.as_ref().unwrap().id();
    let robot_pid = robot.0.as_ref().unwrap().id();

    // Once the run drives, kill the gpu host's bridge: the link is lost until its supervisor
    // restarts it. The robot's run ticks only after every module of the other host has reported
    // ready through the link; a second of ticks (20), and MapNavi's answers have come through it.
    let deadline = Instant::now() + Duration::from_secs(120);
    let bridge = loop {
        let driving = mission_tick(&robot_root, robot_pid).is_some_and(|tick| tick >= 20);
        let bridge = procs::nodes_of(gpu_pid)
            .into_iter()
            .find(|n| n.role == "bridge");
        if driving && let Some(bridge) = bridge {
            break bridge;
        }
        assert!(
            Instant::now() < deadline,
            "the run over the two hosts did not drive (robot at tick {:?})",
            mission_tick(&robot_root, robot_pid)
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    // SAFETY: kill(2) on a process of this test's run (the gpu supervisor's child).
    assert_eq!(unsafe { libc::kill(bridge.pid, libc::SIGKILL) }, 0);

    let robot = robot.wait_with_timeout(Duration::from_secs(300));
    let gpu = gpu.wait_with_timeout(Duration::from_secs(60));
    let (summary, status) = json_of(&robot, "the robot's host");
    assert_eq!(
        status,
        Some(0),
        "the robot did not reach the goal safely: {summary}"
    );
    assert_eq!(summary["unsafe_commands"], 0, "{summary}");
    assert_eq!(summary["collisions"], 0, "{summary}");
    assert_eq!(summary["reached_goal"], true, "{summary}");
    // The robot heard nothing of MapNavi while the link was down: longer than its reports'
    // 100 ms.
    let mapnavi = &summary["elsewhere"][0];
    assert_eq!(mapnavi["name"], "mapnavi", "{summary}");
    assert!(
        mapnavi["longest_silence_ms"].as_f64().unwrap() > 150.0,
        "{summary}"
    );
    let (part, status) = json_of(&gpu, "the gpu host");
    assert_eq!(status, Some(0), "{part}");
    assert_eq!(part["ended_by"], "run-ended", "{part}");
    assert!(
        process(&part, "bridge")["restarts"].as_u64().unwrap() >= 1,
        "the killed bridge was not restarted: {part}"
    );
    assert_eq!(process(&part, "mapnavi")["restarts"], 0, "{part}");
}

#[test]
fn the_python_compass_on_the_second_host_keeps_the_rust_compass_trajectory() {
    // The Python module kit's environment (examples/python/install.sh; .ci/run makes it).
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let python = root.join("target/python-venv/bin/python3");
    assert!(
        python.exists(),
        "no Python environment at {}: run examples/python/install.sh first (.ci/run does)",
        python.display()
    );
    let (robot_root, gpu_root) = (HostDir::new("p", "r"), HostDir::new("p", "g"));
    let port = free_port();
    let launch = write_launch(robot_root.path(), &run_name("python"), port, &[]);
    let text = std::fs::read_to_string(&launch).unwrap().replace(
        "name = \"compass\"\nrole = \"compass\"\n",
        &format!(
            "name = \"compass\"\nrole = \"module\"\nmodule = 1\nhost = \"gpu\"\n\
             command = [{:?}, {:?}]\n",
            python.display().to_string(),
            root.join("examples/python/compass.py")
                .display()
                .to_string()
        ),
    );
    std::fs::write(&launch, text).unwrap();
    let reference = in_process(&["corridor", "--seed", "2"]);
    let args = ["corridor", "--lockstep", "--seed", "2"];
    let gpu = start(&gpu_root, "gpu", &args, &launch);
    let robot = start(&robot_root, "robot", &args, &launch);
    let robot = robot.wait_with_timeout(Duration::from_secs(300));
    let gpu = gpu.wait_with_timeout(Duration::from_secs(60));
    let (summary, status) = json_of(&robot, "the robot's host");
    assert_eq!(status, Some(0), "{summary}");
    assert_eq!(
        summary["trajectory_hash"], reference["trajectory_hash"],
        "the Python Compass on another host changed the trajectory: {summary}"
    );
    assert_eq!(summary["elsewhere"][0]["name"], "compass", "{summary}");
    let (part, status) = json_of(&gpu, "the gpu host");
    assert_eq!(status, Some(0), "{part}");
    let compass = process(&part, "compass");
    assert_eq!(compass["role"], "module", "{part}");
    assert!(compass["ticks"].as_u64().unwrap() > 0, "{part}");
}
