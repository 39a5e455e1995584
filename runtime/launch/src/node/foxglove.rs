//! The Foxglove bridge process (`--foxglove [HOST:PORT]`): serves the run live over Foxglove's
//! WebSocket protocol (the Foxglove SDK's server), on the same channels as `pfnav export`
//! (`record::view`). A subscriber like any other: it reads the composed ticks, sensors, pose and
//! the supervisor's notices from shared memory with safe overflow, so a slow, stuck or absent
//! viewer can only make it skip ticks, never delay the composer; the server drops what a slow
//! client cannot take. The supervisor restarts it like any process, and its death never ends
//! the run.

use super::{NodeArgs, POLL, Status};
use anyhow::{Context, bail};
use foxglove::messages::log::Level;
use frames::{
    ComposedFrame, MAX_MODULES, NodeState, NoticeKind, PoseFrame, PotentialFrame, RunNoticeFrame,
    SensorFrame, Tick,
};
use ipc::{IpcNode, Topic, WaitOutcome, topics};
use map::scenario::Scenario;
use mission::mission::MissionState;
use record::view::{FoxgloveView, MissionEvent, Restart, TickView};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// The address `--foxglove` serves on by default: Foxglove's own default, loopback only.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// How often the static scene is sent again, for viewers that connect during the run.
const SCENE_PERIOD: Duration = Duration::from_secs(1);

/// Sensor and pose frames kept to match a composed tick with its own.
const JOIN_WINDOW: usize = ipc::RECORDER_BUFFER;

/// Splits `HOST:PORT` (the port may be 0: any free one).
pub fn parse_addr(addr: &str) -> anyhow::Result<(String, u16)> {
    let Some((host, port)) = addr.rsplit_once(':') else {
        bail!("--foxglove {addr:?}: expected HOST:PORT, e.g. {DEFAULT_ADDR}");
    };
    let port = port
        .parse::<u16>()
        .with_context(|| format!("--foxglove {addr:?}: {port:?} is not a port number"))?;
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() {
        bail!("--foxglove {addr:?}: no host (e.g. 127.0.0.1)");
    }
    Ok((host.to_owned(), port))
}

/// Starts the Foxglove WebSocket server for `view`'s channels on `addr`.
///
/// The view comes first because its channels (the fixed ones and the modules') must exist
/// before any client connects: the SDK (0.30) sends a new channel's advertisement to connected
/// clients before it records the channel as theirs, so a client that subscribes at once can be
/// refused ("Unknown channel ID") and get nothing on it for the whole run. A client that
/// connects later has every channel advertised before the server reads its first message.
pub fn serve(view: &FoxgloveView, addr: &str) -> anyhow::Result<foxglove::WebSocketServerHandle> {
    let (host, port) = parse_addr(addr)?;
    foxglove::WebSocketServer::new()
        .name("pfnav")
        .bind(host, port)
        .context(view.context())
        .start_blocking()
        .with_context(|| format!("serving Foxglove's WebSocket protocol on {addr}"))
}

pub(super) fn run(
    node: &IpcNode,
    args: &NodeArgs,
    scenario: &Scenario,
    status: &mut Status,
) -> anyhow::Result<()> {
    let addr = args.foxglove.as_deref().unwrap_or(DEFAULT_ADDR);
    let mut view = FoxgloveView::new(&foxglove::Context::new(), 0, scenario.tick_period)
        .with_module_channels(scenario.module_sets.present());
    let server = serve(&view, addr)?;
    let (host, _) = parse_addr(addr)?;
    // Once, before the run starts: where to point Foxglove (the port may have been 0).
    eprintln!(
        "pfnav: serving the run to Foxglove on ws://{host}:{} (in Foxglove: Open connection, \
         Foxglove WebSocket)",
        server.port()
    );
    let composed = node.subscriber::<ComposedFrame>(topics::COMPOSED)?;
    let sensors = node.recording_subscriber::<SensorFrame>(topics::SENSORS)?;
    let pose = node.recording_subscriber::<PoseFrame>(topics::POSE)?;
    let notices = node.recording_subscriber::<RunNoticeFrame>(topics::NOTICES)?;
    let active = node.subscriber::<frames::ActiveSetFrame>(topics::ACTIVE_SET)?;
    let waiter = node.waiter(&[Topic::Composed, Topic::Notices, Topic::ActiveSet])?;
    status.publish(NodeState::Ready);
    let Some(go) = super::wait_for_go(&active, &waiter, status)? else {
        return Ok(());
    };
    status.publish(NodeState::Running);
    view.set_start_unix_ns(super::start_unix_ns(args, &go));
    let scene = record::scene_of(scenario);
    view.scene(&scene, 0);
    let mut scene_sent = Instant::now();
    let mut path: Vec<u8> = scene.path.clone();
    let mut sensor_ring: VecDeque<SensorFrame> = VecDeque::new();
    let mut pose_ring: VecDeque<PoseFrame> = VecDeque::new();
    let mut last_tick: Tick = 0;
    let mut held = Vec::with_capacity(MAX_MODULES);
    loop {
        if let WaitOutcome::TerminationRequested = waiter.wait(POLL)? {
            break;
        }
        status.heartbeat();
        notices.drain(|n| notice(&mut view, n, &mut path));
        sensors.drain(|s| sensor_ring.push_back(*s));
        pose.drain(|p| pose_ring.push_back(*p));
        while sensor_ring.len() > JOIN_WINDOW {
            sensor_ring.pop_front();
        }
        while pose_ring.len() > JOIN_WINDOW {
            pose_ring.pop_front();
        }
        if let Some(c) = composed.latest() {
            let tick = c.header.tick;
            last_tick = tick;
            held.clear();
            held.extend((0..MAX_MODULES).filter_map(|slot| c.frame(slot)).copied());
            let held: &[PotentialFrame] = &held;
            view.tick(&TickView {
                tick,
                pose: pose_ring.iter().find(|p| p.header.tick == tick),
                sensors: sensor_ring.iter().find(|s| s.header.tick == tick),
                frames: held,
                composed: Some(c.composed()),
                speed_cap: c.speed_cap(),
                command: &c.command,
                active: &c.active,
            });
            status.tick(tick);
        }
        if scene_sent.elapsed() > SCENE_PERIOD {
            // For viewers that connected since: the scene again, and the path in force.
            view.scene(&scene, last_tick);
            view.path(&path, last_tick);
            scene_sent = Instant::now();
        }
    }
    server.stop().wait_blocking();
    Ok(())
}

/// Logs a supervisor's notice.
fn notice(view: &mut FoxgloveView, n: &RunNoticeFrame, path: &mut Vec<u8>) {
    let state = |code: u8| {
        MissionState::from_code(code).map_or_else(|| format!("state {code}"), |s| s.name().into())
    };
    match n.kind() {
        Some(NoticeKind::Event) => {
            let new_path: Vec<u8> = n.path().iter().map(|id| id.0).collect();
            let changed = new_path != *path;
            path.clone_from(&new_path);
            view.event(
                &MissionEvent {
                    tick: n.header.tick,
                    event: frames::MissionEventKind::from_code(n.event)
                        .map_or_else(|| format!("event {}", n.event), |k| k.name().to_owned()),
                    landmark: n.landmark.to_string(),
                    from: state(n.from_state),
                    to: state(n.to_state),
                    path: n
                        .path()
                        .iter()
                        .map(ToString::to_string)
                        .collect::<Vec<_>>()
                        .join(" "),
                },
                &new_path,
                changed,
            );
        }
        Some(NoticeKind::Restart) => view.restart(&Restart {
            tick: n.header.tick,
            process: n.name(),
            generation: n.generation,
        }),
        Some(NoticeKind::End) => view.log(
            Level::Info,
            "mission",
            &format!(
                "end of the run: goal {}, {} steps, {} collisions",
                if n.role != 0 {
                    "reached"
                } else {
                    "not reached"
                },
                n.steps,
                n.collisions
            ),
            n.header.tick,
        ),
        None => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn foxglove_addresses_are_host_and_port() {
        assert_eq!(
            parse_addr("127.0.0.1:8765").unwrap(),
            ("127.0.0.1".to_owned(), 8765)
        );
        assert_eq!(parse_addr("[::1]:0").unwrap(), ("::1".to_owned(), 0));
        for bad in ["8765", "127.0.0.1:", "127.0.0.1:http", ":8765"] {
            assert!(parse_addr(bad).is_err(), "{bad}");
        }
    }
}
