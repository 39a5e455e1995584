//! The Python module kit of `examples/python` against the Rust runtime:
//!
//! - its ctypes frames have the Rust frames' layouts: every frame's type name, size and
//!   alignment, and every field's name, offset, size and kind, compared with `size_of` and
//!   `offset_of!` of the Rust frames, every difference named;
//! - its node helper joins a run as `ipc` does: the config's prefix and root, every topic's
//!   service names and QoS; its built-in scenario names are `map`'s;
//! - a lockstep run whose Compass is the Python one (`examples/python/launch.toml`) reaches the
//!   goal, and drives the very trajectory of the run with pfnav's own Compass (with the default
//!   parameters and with `[modules.compass]` set); killed, the Python Compass is restarted.
//!
//! The Python environment comes from `examples/python/install.sh` (`.ci/run` runs it): a virtual
//! environment in `target/python-venv` with iceoryx2 0.10.0 (`PFNAV_PYTHON` names another
//! interpreter). Without it these tests fail, saying so; they never skip.

use frames::{
    ActiveSetFrame, ComposedFrame, FrameHeader, LandmarkId, LandmarkReading, MissionEventFrame,
    ModuleControlFrame, ModuleId, ModuleMask, MotorCommand, NodeStatusFrame, PoseFrame,
    PotentialFrame, RecordProgressFrame, RestartReplyFrame, RestartRequestFrame, RunNoticeFrame,
    SensorFrame,
};
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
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

// ---------------------------------------------------------------------------------------------
// Layouts

/// How Rust writes a field's type, as `frames.py`'s `kind_of` writes the ctypes one: the
/// newtypes over one integer are that integer (their `#[repr(C)]` layout), structures are named.
trait Kind {
    fn kind() -> String;
}

macro_rules! kinds {
    ($($t:ty => $name:expr),* $(,)?) => {
        $(impl Kind for $t {
            fn kind() -> String {
                $name.to_owned()
            }
        })*
    };
}

kinds! {
    u8 => "u8", u32 => "u32", u64 => "u64", f64 => "f64",
    ModuleId => "u8", ModuleMask => "u32", LandmarkId => "u8",
    FrameHeader => "FrameHeader", LandmarkReading => "LandmarkReading",
    ActiveSetFrame => "ActiveSetFrame", MotorCommand => "MotorCommand",
    PotentialFrame => "PotentialFrame",
}

impl<T: Kind, const N: usize> Kind for [T; N] {
    fn kind() -> String {
        format!("[{}; {N}]", T::kind())
    }
}

/// The size and kind of the field `_field` reaches in a `T`.
fn field_of<T, F: Kind>(_field: fn(&T) -> &F) -> (usize, String) {
    (std::mem::size_of::<F>(), F::kind())
}

/// A Rust structure's layout in the JSON form `frames.py` prints (without `structs`), every
/// field listed in declaration order. The destructuring pattern names every field without `..`:
/// a field added to the Rust struct and not here does not compile.
macro_rules! layout {
    ($t:ident { $($field:ident),* $(,)? }) => {{
        #[allow(dead_code)]
        fn every_field_is_listed(value: $t) {
            let $t { $($field: _),* } = value;
        }
        let fields: Vec<Value> = vec![$({
            let (size, kind) = field_of(|v: &$t| &v.$field);
            json!({
                "name": stringify!($field),
                "offset": std::mem::offset_of!($t, $field),
                "size": size,
                "kind": kind,
            })
        }),*];
        json!({
            "size": std::mem::size_of::<$t>(),
            "align": std::mem::align_of::<$t>(),
            "fields": fields,
        })
    }};
}

fn type_name_of<T: ZeroCopySend>() -> &'static str {
    // SAFETY: type_name only returns the static name the derive attached.
    unsafe { <T as ZeroCopySend>::type_name() }
}

/// A Rust frame's type name, struct name and layout.
type FrameLayout = (&'static str, &'static str, Value);

/// Every Rust frame's layout, and the structures nested in frames by name.
fn rust_layouts() -> (Vec<FrameLayout>, Vec<(&'static str, Value)>) {
    macro_rules! frame {
        ($t:ident { $($field:ident),* $(,)? }) => {
            (type_name_of::<$t>(), stringify!($t), layout!($t { $($field),* }))
        };
    }
    let frames = vec![
        frame!(SensorFrame {
            header,
            direction_count,
            reserved,
            ranges_cm,
            compass_rad,
            landmark,
            motor_v_cm_s,
            motor_omega_rad_s,
        }),
        frame!(PotentialFrame {
            header,
            module,
            state,
            event,
            event_landmark,
            claims_control,
            reserved,
            direction_count,
            pf,
            tf,
        }),
        frame!(MotorCommand {
            header,
            v_cm_s,
            omega_rad_s,
            theta_rad,
            phi,
            composed,
            stale,
            active_epoch,
            admissible,
            fail_safe,
            reserved,
        }),
        frame!(ActiveSetFrame {
            header,
            modules,
            mission_state,
            finished,
            reserved,
            gains,
            effective_tick,
            epoch,
            events_handled,
        }),
        frame!(ModuleControlFrame {
            header,
            epoch,
            desired_heading_rad,
            next_landmark,
            next_is_goal,
            reset,
            mission_state,
            path_len,
            path_index,
            reserved,
            path,
        }),
        frame!(MissionEventFrame {
            header,
            kind,
            landmark,
            new_state,
            reserved,
        }),
        frame!(PoseFrame {
            header,
            x_cm,
            y_cm,
            heading_rad,
            collisions,
            path_length_cm,
            min_clearance_cm,
            trajectory_hash,
            wrong_corridor_entries,
            unsafe_commands,
            longest_stall_ticks,
        }),
        frame!(NodeStatusFrame {
            header,
            role,
            state,
            module,
            standby,
            pid,
            ticks,
            deadline_misses,
            skipped_periods,
            max_lateness_ns,
            faults,
            fail_safe_ticks,
            loop_ticks,
            loop_allocations,
            allocations_counted,
            reserved,
        }),
        frame!(RestartRequestFrame {
            header,
            request_id,
            action,
            reserved,
            name,
        }),
        frame!(RestartReplyFrame {
            header,
            request_id,
            outcome,
            reserved,
            old_pid,
            new_pid,
            generation,
            names,
        }),
        frame!(ComposedFrame {
            header,
            now_ns,
            has_now,
            has_speed_cap,
            reserved,
            present,
            lateness_ns,
            skipped_periods,
            active,
            command,
            composed,
            speed_cap,
            frames,
        }),
        frame!(RunNoticeFrame {
            header,
            kind,
            event,
            landmark,
            from_state,
            to_state,
            path_len,
            role,
            module,
            generation,
            reserved,
            path,
            steps,
            collisions,
            trajectory_hash,
            name,
        }),
        frame!(RecordProgressFrame { header, written }),
    ];
    let structs = vec![
        (
            "FrameHeader",
            layout!(FrameHeader {
                tick,
                sequence,
                stamp_ns,
                generation,
                reserved,
            }),
        ),
        (
            "LandmarkReading",
            layout!(LandmarkReading {
                id,
                sector,
                near,
                reserved,
            }),
        ),
    ];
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

/// Every difference between the Rust frames and `python`, the JSON `python3 -m pfnav.frames`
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
                        "{type_name}: Python's class {class} is {other} (bump its TYPE_NAME \
                         in {PYTHON_FRAMES} with its layout)"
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
    let output = Command::new(python())
        .args(["-m", "pfnav.frames"])
        .current_dir(workspace_root().join("examples/python"))
        .output()
        .expect("running python -m pfnav.frames");
    assert!(
        output.status.success(),
        "python -m pfnav.frames failed ({}):\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("pfnav.frames prints JSON")
}

#[test]
fn the_python_frames_have_the_rust_frames_layouts_and_type_names() {
    let python = python_layouts();
    let differences = layout_differences(&python);
    assert!(
        differences.is_empty(),
        "the Python frames differ from the Rust frames (runtime/frames/src/frame.rs):\n{}",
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
    let current = type_name_of::<frames::NodeStatusFrame>();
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

/// What `examples/python/pfnav/node.py` makes of run `run` and the topics with `paths`: its
/// config prefix and root, service names, QoS and the frame type of each topic.
fn python_joining(run: &str, paths: &[String]) -> Value {
    let script = "import json, sys\n\
        from pfnav import node\n\
        run, paths = sys.argv[1], sys.argv[2:]\n\
        potential = [node.topic_path('potential', s) for s in range(8)]\n\
        print(json.dumps({\n\
            'prefix': node.resource_prefix(run),\n\
            'root': str(node.private_root()),\n\
            'answers': node.answers_service_name(run),\n\
            'potential': [[node.service_name(run, 'potential', s),\n\
                           node.service_name(run, 'potential', s, event=True)] for s in range(8)],\n\
            'names': {p: [node.service_name(run, p), node.service_name(run, p, event=True)]\n\
                      for p in paths},\n\
            'qos': {p: node.qos_of(p) for p in paths + potential},\n\
            'frames': {t: c.TYPE_NAME for t, c in node.TOPIC_FRAMES.items()},\n\
        }))\n";
    let output = Command::new(python())
        .args(["-c", script, run])
        .args(paths)
        .current_dir(workspace_root().join("examples/python"))
        .output()
        .expect("running the Python helper");
    assert!(
        output.status.success(),
        "the Python helper failed ({}):\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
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
fn the_python_modules_know_the_built_in_scenarios_by_the_rust_names() {
    let output = Command::new(python())
        .args(["-m", "pfnav.scenario"])
        .current_dir(workspace_root().join("examples/python"))
        .output()
        .expect("running python -m pfnav.scenario");
    assert!(output.status.success(), "{output:?}");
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
