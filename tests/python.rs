//! The Python module kit of `examples/python` against the Rust runtime:
//!
//! - its ctypes frames (`pfnav gen python`) have the Rust frames' layouts: every frame's type
//!   name, size and alignment, and every field's name, offset, size and kind as ctypes makes
//!   them, compared with `frames::layout` (`size_of` and `offset_of!` of the Rust frames), every
//!   difference named;
//! - its node helper takes every flag a module process is given (`pfnav gen python-args`);
//! - its node helper joins a run as `ipc` does: the config's prefix and root, every topic's
//!   service names and QoS; its built-in scenario names are `map`'s;
//! - a lockstep run whose Compass is the Python one (`examples/python/launch.toml`) reaches the
//!   goal, and drives the very trajectory of the run with pfnav's own Compass (with the default
//!   parameters and with `[modules.compass]` set); killed, the Python Compass is restarted;
//! - a fifth module in Python in a slot of its own (`examples/python/fifth`: an external module
//!   of its scenario, started by its launch) reaches the goal in lockstep and moves the robot;
//!   the in-process engine and a launch without its command refuse it.
//!
//! The Python environment comes from `examples/python/install.sh` (`.ci/run` runs it): a virtual
//! environment in `target/python-venv` with iceoryx2 0.10.0 (`PFNAV_PYTHON` names another
//! interpreter). Without it these tests fail, saying so; they never skip.

use frames::layout::{CType, StructLayout};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Duration;
mod child;
mod state;
use child::ChildGuard;
use state::{state_dir, test_env};

const PFNAV: &str = env!("CARGO_BIN_EXE_pfnav-system");

/// Where the Python classes live, for the messages.
const PYTHON_FRAMES: &str = "examples/python/pfnav/frames.py";

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests package lies in the workspace")
        .to_path_buf()
}

/// The interpreter of the Python modules: `PFNAV_PYTHON`, else the environment that
/// `examples/python/install.sh` makes (the one `examples/python/launch.toml` names).
fn python() -> PathBuf {
    let python = std::env::var_os("PFNAV_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target/python-venv/bin/python3"));
    assert!(
        python.exists(),
        "no Python environment at {}: run examples/python/install.sh first (.ci/run does)",
        python.display()
    );
    python
}

/// Runs the Python modules' interpreter with `args` in `examples/python` and returns its
/// output, once it has succeeded (else fails the test, saying which `what` failed and its
/// stderr).
fn run_python<I, S>(args: I, what: &str) -> std::process::Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    let output = Command::new(python())
        .args(args)
        .current_dir(workspace_root().join("examples/python"))
        .output()
        .unwrap_or_else(|error| panic!("running {what}: {error}"));
    assert!(
        output.status.success(),
        "{what} failed ({}):\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

// ---------------------------------------------------------------------------------------------
// Layouts

/// How the Python side writes a field's type (`layout.py`'s `kind_of`): scalars by their Rust
/// name, a newtype over one integer as that integer (its `#[repr(C)]` layout), arrays as Rust
/// writes them, structures by name.
fn kind(c_type: &CType) -> String {
    match c_type {
        CType::U8 => "u8".to_owned(),
        CType::U32 => "u32".to_owned(),
        CType::U64 => "u64".to_owned(),
        CType::F64 => "f64".to_owned(),
        CType::Newtype(_, inner) => kind(inner),
        CType::Struct(layout) => layout.name.to_owned(),
        CType::Array(inner, len) => format!("[{}; {len}]", kind(inner)),
    }
}

/// A Rust structure's layout (`frames::layout`, made from the struct's declaration with
/// `size_of` and `offset_of!`) in the JSON form `python3 -m pfnav.layout` prints, without
/// `structs`.
fn layout_json(layout: &StructLayout) -> Value {
    let fields: Vec<Value> = layout
        .fields
        .iter()
        .map(|f| {
            json!({
                "name": f.name,
                "offset": f.offset,
                "size": f.size,
                "kind": kind(&f.c_type),
            })
        })
        .collect();
    json!({ "size": layout.size, "align": layout.align, "fields": fields })
}

/// A Rust frame's type name, struct name and layout.
type FrameLayout = (&'static str, &'static str, Value);

/// Every Rust frame's layout, and the structures nested in frames by name.
fn rust_layouts() -> (Vec<FrameLayout>, Vec<(&'static str, Value)>) {
    let all = frames::layouts();
    let frames = all
        .iter()
        .filter_map(|l| Some((l.type_name?, l.name, layout_json(l))))
        .collect();
    let structs = all
        .iter()
        .filter(|l| l.type_name.is_none())
        .map(|l| (l.name, layout_json(l)))
        .collect();
    (frames, structs)
}

/// Every difference between the Rust layout `rust` of `what` and the Python one `python`
/// (`class` in frames.py), one line each.
fn compare_layout(what: &str, class: &str, rust: &Value, python: &Value, out: &mut Vec<String>) {
    let at = format!("{what} (class {class} in {PYTHON_FRAMES})");
    for key in ["size", "align"] {
        if rust[key] != python[key] {
            out.push(format!(
                "{at}: {key} is {} in Rust, {} in Python",
                rust[key], python[key]
            ));
        }
    }
    let empty = Vec::new();
    let rust_fields = rust["fields"].as_array().unwrap_or(&empty);
    let python_fields = python["fields"].as_array().unwrap_or(&empty);
    for (i, r) in rust_fields.iter().enumerate() {
        let Some(p) = python_fields.get(i) else {
            out.push(format!(
                "{at}: field {} (`{}`, offset {}) is missing in Python: it has {} fields",
                i + 1,
                r["name"].as_str().unwrap_or("?"),
                r["offset"],
                python_fields.len()
            ));
            continue;
        };
        let name = r["name"].as_str().unwrap_or("?");
        if r["name"] != p["name"] {
            out.push(format!(
                "{at}: field {} is `{name}` in Rust, `{}` in Python",
                i + 1,
                p["name"].as_str().unwrap_or("?")
            ));
            continue;
        }
        for key in ["offset", "size", "kind"] {
            if r[key] != p[key] {
                out.push(format!(
                    "{at}: field `{name}`: {key} is {} in Rust, {} in Python",
                    r[key], p[key]
                ));
            }
        }
    }
    for p in python_fields.iter().skip(rust_fields.len()) {
        out.push(format!(
            "{at}: field `{}` is in Python only",
            p["name"].as_str().unwrap_or("?")
        ));
    }
}

/// Every difference between the Rust frames and `python`, the JSON `python3 -m pfnav.layout`
/// prints.
fn layout_differences(python: &Value) -> Vec<String> {
    let (frames, structs) = rust_layouts();
    let mut out = Vec::new();
    let empty = serde_json::Map::new();
    let by_name = python.as_object().unwrap_or(&empty);
    for (type_name, class, rust) in &frames {
        match by_name.get(*type_name) {
            Some(p) => compare_layout(type_name, class, rust, p, &mut out),
            None => {
                let found = by_name
                    .keys()
                    .find(|k| k.split('.').nth(1) == type_name.split('.').nth(1));
                out.push(match found {
                    Some(other) => format!(
                        "{type_name}: Python's class {class} is {other} (run `pfnav gen \
                         python > {PYTHON_FRAMES}`)"
                    ),
                    None => format!("{type_name}: no class in {PYTHON_FRAMES} has this type name"),
                });
            }
        }
    }
    for name in by_name.keys() {
        if !frames.iter().any(|(t, _, _)| t == name) {
            out.push(format!(
                "{name}: a frame of {PYTHON_FRAMES} that Rust does not have"
            ));
        }
    }
    // The structures nested in frames, as every frame that holds one describes it (each line
    // once: the frames share one class).
    for (name, rust) in &structs {
        let nested: Vec<&Value> = by_name
            .values()
            .filter_map(|frame| frame["structs"].get(*name))
            .collect();
        if nested.is_empty() {
            out.push(format!("{name}: no frame of {PYTHON_FRAMES} holds one"));
        }
        for p in nested {
            let mut found = Vec::new();
            compare_layout(name, name, rust, p, &mut found);
            for line in found {
                if !out.contains(&line) {
                    out.push(line);
                }
            }
        }
    }
    out
}

fn python_layouts() -> Value {
    let output = run_python(["-m", "pfnav.layout"], "python -m pfnav.layout");
    serde_json::from_slice(&output.stdout).expect("pfnav.layout prints JSON")
}

#[test]
fn the_python_frames_have_the_rust_frames_layouts_and_type_names() {
    let python = python_layouts();
    let differences = layout_differences(&python);
    assert!(
        differences.is_empty(),
        "the Python frames differ from the Rust frames (runtime/frames/src/frame.rs); run `pfnav \
         gen python > {PYTHON_FRAMES}`:\n{}",
        differences.join("\n")
    );
    // Every Rust frame was compared, not only the ones Python happens to have.
    assert_eq!(python.as_object().unwrap().len(), rust_layouts().0.len());
}

#[test]
fn a_layout_difference_is_named_by_its_frame_and_field() {
    let good = python_layouts();
    let mut moved = good.clone();
    moved["pfnav.SensorFrame.v2"]["fields"][4]["offset"] = json!(9999);
    assert_eq!(
        layout_differences(&moved),
        [format!(
            "pfnav.SensorFrame.v2 (class SensorFrame in {PYTHON_FRAMES}): field `compass_rad`: \
             offset is 552 in Rust, 9999 in Python"
        )]
    );
    // The status frame's present version, whichever it is, renamed to an older one.
    let current = <frames::NodeStatusFrame as frames::layout::HasLayout>::layout()
        .type_name
        .unwrap();
    let older = "pfnav.NodeStatusFrame.v0";
    let mut renamed = good.clone();
    let status = renamed.as_object_mut().unwrap().remove(current).unwrap();
    renamed[older] = status;
    let differences = layout_differences(&renamed);
    assert!(
        differences[0].starts_with(&format!(
            "{current}: Python's class NodeStatusFrame is {older}"
        )),
        "{differences:?}"
    );
    let mut header = good;
    header["pfnav.PoseFrame.v2"]["structs"]["FrameHeader"]["fields"][3]["kind"] = json!("u64");
    assert!(
        layout_differences(&header)
            .iter()
            .any(|d| d.contains("FrameHeader") && d.contains("field `generation`: kind")),
        "{:?}",
        layout_differences(&header)
    );
}

#[test]
fn the_python_modules_take_every_flag_a_module_process_is_given() {
    use launch::node::{Mode, NodeArgs};
    let mut args = NodeArgs::new(launch::role::Role::Module, "r42", "small");
    args.seed = 7;
    args.method = mission::engine::RunMethod::Sa;
    args.mode = Mode::Realtime;
    args.generation = 3;
    args.priority = 70;
    args.start_ns = 11;
    args.start_unix_ns = 13;
    args.cpus = vec![0, 1];
    args.slot = Some(4);
    args.spin_us = 200;
    args.timeout_ms = 500;
    args.input_log_fd = Some(9);
    args.standby = true;
    args.record = Some("/tmp/a b.pfrec".into());
    args.bridge.connect = vec!["tcp/10.0.0.2:7447".into(), "tcp/10.0.0.3:7447".into()];
    args.bridge.no_scouting = true;
    let script = "import json, sys\n\
        from pfnav import node\n\
        print(json.dumps(vars(node.parse_args(sys.argv[1:]))))\n";
    let output = run_python(
        [std::ffi::OsString::from("-c"), script.into()]
            .into_iter()
            .chain(args.to_run_args()),
        "examples/python/pfnav/node.py: parse_args of a module process's flags",
    );
    let python: Value = serde_json::from_slice(&output.stdout).expect("the helper prints JSON");
    let expected = json!({
        "run_id": "r42", "scenario": "small", "seed": 7, "method": "sa", "mode": "realtime",
        "generation": 3, "priority": 70, "start_ns": 11, "start_unix_ns": 13, "cpus": ["0,1"],
        "slot": 4, "spin_us": 200, "timeout_ms": 500, "input_log_fd": 9, "standby": true,
        "record": "/tmp/a b.pfrec", "connect": ["tcp/10.0.0.2:7447", "tcp/10.0.0.3:7447"],
        "no_scouting": true, "foxglove": null, "compose": "on-answers", "export": [],
        "wait_for_recorder": false,
    });
    for (key, value) in expected.as_object().unwrap() {
        assert_eq!(&python[key], value, "node.parse_args: {key}");
    }
    // Every flag of NodeArgs, none else.
    let mut dests: Vec<String> = NodeArgs::flags()
        .iter()
        .map(|f| f.long.replace('-', "_"))
        .collect();
    let mut parsed: Vec<String> = python.as_object().unwrap().keys().cloned().collect();
    dests.sort();
    parsed.sort();
    assert_eq!(parsed, dests);
}

/// What `examples/python/pfnav/node.py` makes of run `run` and the topics with `paths`: its
/// config prefix and root, service names, QoS and the frame type of each topic.
fn python_joining(run: &str, paths: &[String]) -> Value {
    let script = "import json, sys\n\
        from pfnav import frames, node\n\
        run, paths = sys.argv[1], sys.argv[2:]\n\
        potential = [node.topic_path('potential', s) for s in range(frames.MAX_MODULES)]\n\
        print(json.dumps({\n\
            'prefix': node.resource_prefix(run),\n\
            'root': str(node.private_root()),\n\
            'answers': node.answers_service_name(run),\n\
            'answer_ids': [node.answer_event_id(s) for s in range(frames.MAX_MODULES)],\n\
            'answer_any_slot': node.ANSWER_ANY_SLOT,\n\
            'answer_event_id_max': node.ANSWER_EVENT_ID_MAX,\n\
            'potential': [[node.service_name(run, 'potential', s),\n\
                           node.service_name(run, 'potential', s, event=True)] for s in range(frames.MAX_MODULES)],\n\
            'names': {p: [node.service_name(run, p), node.service_name(run, p, event=True)]\n\
                      for p in paths},\n\
            'qos': {p: node.qos_of(p) for p in paths + potential},\n\
            'frames': {t: c.TYPE_NAME for t, c in node.TOPIC_FRAMES.items()},\n\
        }))\n";
    let output = run_python(
        ["-c", script, run]
            .into_iter()
            .chain(paths.iter().map(String::as_str)),
        "the Python helper",
    );
    serde_json::from_slice(&output.stdout).expect("the helper prints JSON")
}

#[test]
fn the_python_modules_join_a_run_with_the_config_names_and_qos_of_ipc() {
    use ipc::{ServiceKind, Topic};
    let run = ipc::RunId::new("r42").unwrap();
    let topics = Topic::all();
    let paths: Vec<String> = topics
        .iter()
        .filter(|t| !matches!(t, Topic::Potential(_)))
        .map(|t| t.path())
        .collect();
    let python = python_joining(run.as_str(), &paths);
    let at = "examples/python/pfnav/node.py";
    assert_eq!(
        python["prefix"],
        ipc::resource_prefix(&run),
        "{at}: resource_prefix"
    );
    assert_eq!(
        python["root"],
        ipc::private_root().display().to_string(),
        "{at}: private_root"
    );
    assert_eq!(
        python["answers"],
        ipc::answers_service_name(&run),
        "{at}: answers_service_name"
    );
    // Each slot's answers event id, which the composer reads the slot's topic by, and the id
    // that names none.
    let ids: Vec<usize> = (0..frames::MAX_MODULES as u8)
        .map(|slot| ipc::answer_event_id(frames::ModuleId(slot)))
        .collect();
    assert_eq!(python["answer_ids"], json!(ids), "{at}: answer_event_id");
    assert_eq!(
        python["answer_any_slot"],
        ipc::ANSWER_ANY_SLOT,
        "{at}: ANSWER_ANY_SLOT"
    );
    assert_eq!(
        python["answer_event_id_max"],
        ipc::ANSWER_EVENT_ID_MAX,
        "{at}: ANSWER_EVENT_ID_MAX"
    );
    for topic in topics {
        let names = match topic {
            Topic::Potential(m) => &python["potential"][m.index()],
            _ => &python["names"][topic.path()],
        };
        for (i, kind) in [ServiceKind::Data, ServiceKind::Event]
            .into_iter()
            .enumerate()
        {
            assert_eq!(
                names[i],
                ipc::service_name(&run, topic, kind),
                "{at}: the {kind:?} service name of {topic:?}"
            );
        }
        let qos = ipc::qos_of(topic);
        let rust = json!({
            "max_publishers": qos.max_publishers,
            "max_subscribers": qos.max_subscribers,
            "max_nodes": qos.max_nodes,
            "subscriber_max_buffer_size": qos.subscriber_max_buffer_size,
            "subscriber_max_borrowed_samples": qos.subscriber_max_borrowed_samples,
            "history_size": qos.history_size,
            "safe_overflow": qos.safe_overflow,
            "max_notifiers": qos.max_notifiers,
            "max_listeners": qos.max_listeners,
        });
        assert_eq!(
            python["qos"][topic.path()],
            rust,
            "{at}: qos_of({:?}) is not ipc::qos_of({topic:?})",
            topic.path()
        );
        // The frame type: the typed topic's (ipc::topics), by the name Python knows it by.
        let name = match topic {
            Topic::Potential(_) => "potential".to_owned(),
            _ => topic.path(),
        };
        assert_eq!(
            python["frames"][&name],
            topic.frame_type_name(),
            "{at}: TOPIC_FRAMES[{name:?}] is not the frame of ipc::topics for {topic:?}"
        );
    }
    // And no topic Python knows but those.
    assert_eq!(
        python["frames"].as_object().map(|m| m.len()),
        Some(Topic::all().len() - (frames::MAX_MODULES - 1)),
        "{at}: TOPIC_FRAMES names a topic ipc does not have: {}",
        python["frames"]
    );
}

#[test]
fn a_python_modules_answer_wakes_the_composer_with_its_slot() {
    // The real-time composer reads only the topics of the slots whose answers woke it: the
    // Python kit's potential publisher must name its slot, after the frame is sent.
    let run = ipc::RunId::fresh();
    {
        let node = ipc::IpcNode::create(&run, "composer").unwrap();
        let answers = node.answer_listener().unwrap();
        let slot = frames::ModuleId(3);
        let script = "import sys\n\
            from pfnav import frames, node\n\
            n = node.Node(sys.argv[1], 'python-module')\n\
            p = n.publisher('potential', 3)\n\
            frame = frames.PotentialFrame()\n\
            frame.module = 3\n\
            frame.header.tick = 7\n\
            p.publish(frame)\n";
        run_python(["-c", script, run.as_str()], "the Python helper");
        let woken = answers.try_wait().unwrap();
        assert_eq!(
            woken.slots(),
            frames::ModuleMask::of(&[slot]),
            "examples/python/pfnav/node.py: Publisher.publish does not name its slot: {woken:?}"
        );
        assert!(!woken.any_slot(), "{woken:?}");
    }
    ipc::remove_run_resources(&run).unwrap();
}

#[test]
fn the_python_modules_know_the_built_in_scenarios_by_the_rust_names() {
    let output = run_python(["-m", "pfnav.scenario"], "python -m pfnav.scenario");
    let python: Vec<String> = serde_json::from_slice(&output.stdout).expect("a JSON list");
    let rust: Vec<&str> = map::scenario::builtin().iter().map(|s| s.name).collect();
    assert_eq!(
        python, rust,
        "BUILT_IN_SCENARIOS in examples/python/pfnav/scenario.py is not mission/map/src/scenario.rs's \
         BUILTIN"
    );
    for name in rust {
        let file = workspace_root().join(format!("mission/map/scenarios/{name}.toml"));
        let source = map::scenario::find_builtin(name).unwrap().source;
        assert_eq!(
            std::fs::read_to_string(&file).ok().as_deref(),
            Some(source),
            "built-in scenario {name} is not the file {} that the Python modules read",
            file.display()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// A run with the Python Compass

/// `pfnav run ... --json` from the workspace root (the launch's `command` paths are relative
/// to it), with the Python environment's interpreter; the summary, its exit status checked.
fn run_json(args: &[&str]) -> Value {
    // The launch file names target/python-venv's interpreter; PFNAV_PYTHON cannot change that,
    // so insist on the environment being where the launch looks.
    let _ = python();
    let child = Command::new(PFNAV)
        .args(args)
        .arg("--json")
        .current_dir(workspace_root())
        .envs(test_env())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    // Debug builds run the corridor in about 7 s in lockstep; 240 s leaves room for a machine
    // shared with other builds.
    let output = ChildGuard(Some(child)).wait_with_timeout(Duration::from_secs(240));
    let run: Value = serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "pfnav {args:?} printed no JSON ({e}); status {}, stderr:\n{}",
            output.status,
            String::from_utf8_lossy(&output.stderr)
        )
    });
    let reached = run["reached_goal"] == true;
    let safe = run["collisions"] == 0 && run["unsafe_commands"] == 0;
    let expected = if !safe {
        3
    } else if reached {
        0
    } else {
        1
    };
    assert_eq!(
        output.status.code(),
        Some(expected),
        "pfnav {args:?}: the exit status does not say how the run ended: {run}"
    );
    run
}

#[test]
fn a_lockstep_run_with_the_python_compass_reaches_the_goal_on_the_rust_compass_trajectory() {
    let common = ["run", "corridor", "--lockstep", "--seed", "2"];
    let python = run_json(&[&common[..], &["--launch", "examples/python/launch.toml"]].concat());
    assert_eq!(
        python["reached_goal"], true,
        "the run with the Python Compass did not reach the goal: {python}"
    );
    assert_eq!(python["collisions"], 0, "{python}");
    // The compass process is the Python one, and the composer took its frames.
    let compass = python["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "compass")
        .expect("a process named compass");
    assert_eq!(compass["role"], "module", "{compass}");
    assert!(compass["ticks"].as_u64().unwrap() > 0, "{compass}");
    assert!(
        python["mode_checks"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["commanded"]
                .as_array()
                .unwrap()
                .contains(&json!("compass"))),
        "no tick composed Compass's frames: {}",
        python["mode_checks"]
    );
    let run_id = python["run_id"].as_str().unwrap();
    let log = std::fs::read_to_string(state_dir().join("runs").join(run_id).join("compass.log"))
        .expect("the compass process's log");
    assert!(
        log.contains("pfnav module compass: ended after"),
        "the Python Compass did not end normally: {log}"
    );
    let files = state::run_files(run_id);
    assert!(files.is_empty(), "the run left files behind: {files:?}");

    // The Python Compass computes what modules/src/compass.rs computes with the same IEEE
    // operations (no libm function but fmod, which is exact), so the whole run is the same.
    let rust = run_json(&common);
    same_run(&python, &rust, "corridor");

    // With Compass's parameters changed in the scenario, both Compasses use them.
    let dir = state_dir().join("python-params");
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("corridor-compass.toml");
    let corridor = map::scenario::find_builtin("corridor").unwrap().source;
    std::fs::write(
        &scenario,
        format!(
            "{corridor}\n[modules.compass]\ntf_cm = [80, 60, 5, 0, 0]\n\
             pf_fall_off = [1.0, 0.6, 0.2, 0.0, 0.0]\n"
        ),
    )
    .unwrap();
    let scenario = scenario.to_str().unwrap();
    let args = ["run", scenario, "--lockstep", "--seed", "2"];
    let python_params =
        run_json(&[&args[..], &["--launch", "examples/python/launch.toml"]].concat());
    let rust_params = run_json(&args);
    same_run(
        &python_params,
        &rust_params,
        "corridor with [modules.compass]",
    );
    assert_ne!(
        python_params["trajectory_hash"], python["trajectory_hash"],
        "[modules.compass] changed nothing: the test's parameters must change the run"
    );
}

/// Asserts that two runs of `what` drove the same trajectory.
fn same_run(python: &Value, rust: &Value, what: &str) {
    for key in [
        "trajectory_hash",
        "steps",
        "reached_goal",
        "landmarks_visited",
    ] {
        assert_eq!(
            python[key], rust[key],
            "{what}: {key} differs between the Python Compass and pfnav's own"
        );
    }
}

#[test]
fn a_killed_python_compass_is_restarted_and_the_run_goes_on_safely() {
    let run = run_json(&[
        "run",
        "small",
        "--lockstep",
        "--seed",
        "4",
        "--launch",
        "examples/python/launch.toml",
        "--chaos",
        "kill:compass:30",
    ]);
    assert_eq!(run["reached_goal"], true, "{run}");
    assert_eq!(run["collisions"], 0, "{run}");
    assert_eq!(run["unsafe_commands"], 0, "{run}");
    let compass = run["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "compass")
        .expect("a process named compass");
    assert!(
        compass["restarts"].as_u64().unwrap() >= 1,
        "the Python Compass was never restarted: {compass}"
    );
    // The last generation reported its ticks: it joined the run and answered.
    assert!(compass["ticks"].as_u64().unwrap() > 0, "{compass}");
    let run_id = run["run_id"].as_str().unwrap();
    let files = state::run_files(run_id);
    assert!(files.is_empty(), "the run left files behind: {files:?}");
}

// ---------------------------------------------------------------------------------------------
// A fifth module in Python, in a slot of its own

const FIFTH: &str = "examples/python/fifth/scenario.toml";
const FIFTH_LAUNCH: &str = "examples/python/fifth/launch.toml";

#[test]
fn a_fifth_module_in_python_in_slot_3_reaches_the_goal_in_lockstep_and_moves_the_robot() {
    let run = run_json(&["run", FIFTH, "--lockstep", "--launch", FIFTH_LAUNCH]);
    assert_eq!(run["reached_goal"], true, "{run}");
    assert_eq!(run["collisions"], 0, "{run}");
    assert_eq!(run["unsafe_commands"], 0, "{run}");
    // Its process is the Python program of the launch, in slot 3, and answered every tick (the
    // last one the driver published too, maybe).
    let fifth = run["processes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "fifth")
        .unwrap_or_else(|| panic!("no process named fifth: {run}"));
    assert_eq!(fifth["role"], "module", "{fifth}");
    assert!(
        fifth["ticks"].as_u64().unwrap() >= run["steps"].as_u64().unwrap(),
        "{fifth}"
    );
    // The composer took slot 3's frames in Next LM, beside the three built-in modules.
    let next_lm: Vec<&Value> = run["mode_checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["state"] == "Next LM")
        .collect();
    assert!(!next_lm.is_empty(), "{run}");
    for check in next_lm {
        assert_eq!(
            check["commanded"],
            json!(["avoid", "compass", "mapnavi", "module3"]),
            "{check}"
        );
    }
    let run_id = run["run_id"].as_str().unwrap();
    let log = std::fs::read_to_string(state_dir().join("runs").join(run_id).join("fifth.log"))
        .expect("the fifth process's log");
    assert!(
        log.contains("pfnav module fifth: ended after"),
        "the fifth module did not end normally: {log}"
    );
    let files = state::run_files(run_id);
    assert!(files.is_empty(), "the run left files behind: {files:?}");

    // Its PF moved the robot: never active, the run is `small`'s, which the scenario is.
    let dir = state_dir().join("python-fifth");
    std::fs::create_dir_all(&dir).unwrap();
    let idle = dir.join("idle.toml");
    let source = std::fs::read_to_string(workspace_root().join(FIFTH)).unwrap();
    let without = source.replace(", \"fifth\"]", "]");
    assert_ne!(
        without, source,
        "the scenario's active sets name the fifth module"
    );
    std::fs::write(&idle, without).unwrap();
    let idle = idle.to_str().unwrap();
    let idle_run = run_json(&["run", idle, "--lockstep", "--launch", FIFTH_LAUNCH]);
    let small = run_json(&["run", "small", "--lockstep"]);
    same_run(
        &idle_run,
        &small,
        "the fifth scenario with the fifth module idle",
    );
    assert_ne!(
        run["trajectory_hash"], small["trajectory_hash"],
        "the fifth module, active in Next LM and Lost, changed nothing"
    );
}

/// `pfnav ARGS` from the workspace root, which must fail with exit 2; its stderr.
fn refusal(args: &[&str]) -> String {
    let child = Command::new(PFNAV)
        .args(args)
        .current_dir(workspace_root())
        .envs(test_env())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting pfnav");
    let output = ChildGuard(Some(child)).wait_with_timeout(Duration::from_secs(60));
    assert_eq!(output.status.code(), Some(2), "pfnav {args:?}: {output:?}");
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn an_external_module_is_refused_in_process_and_without_a_command_naming_where() {
    let in_process = format!(
        "{FIFTH}: line 28, column 8: module \"fifth\" is external (a program of its own): the \
         in-process engine cannot run it; run the scenario as a process set (--lockstep, or real \
         time) with a launch description whose process for slot 3 gives its command"
    );
    for args in [
        &["run", FIFTH, "--in-process"][..],
        &["run", FIFTH, "--in-process", "--dry-run"],
        &["experiment", FIFTH, "--trials", "1"],
    ] {
        let stderr = refusal(args);
        assert!(stderr.contains(&in_process), "{args:?}: {stderr}");
    }
    // A process run needs the launch's process with its program: the built-in launch has none.
    let stderr = refusal(&["run", FIFTH, "--lockstep"]);
    assert!(
        stderr.contains(
            "runtime/launch/default.toml (built in): process \"fifth\": the scenario's module \
             \"fifth\" (slot 3) is external, a program of its own: it needs a process with its \
             `command` (role = \"module\", module = 3, command = [...]) in a launch description \
             (--launch)"
        ),
        "{stderr}"
    );
}
