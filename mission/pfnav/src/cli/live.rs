//! `pfnav run --in-process --foxglove`: the live view of an in-process run. The engine's loop
//! hands each tick (a copy of what it sensed, composed and commanded) to a bridge thread over a
//! bounded channel without waiting (a full channel drops the tick for the viewer only); the
//! thread logs it on the same Foxglove channels as the bridge process of a process run and
//! `pfnav export` (`record::view`), served by the Foxglove SDK's WebSocket server. With a live
//! view the run goes at the robot's pace, 50 ms a tick, so that there is something to watch.

use anyhow::Context;
use composer::{Composition, compose_frames};
use frames::{
    ActiveSetFrame, DirectionGrid, LandmarkId, MotorCommand, PoseFrame, PotentialFrame,
    SensorFrame, Tick,
};
use map::scenario::Scenario;
use mission::engine::{Engine, RunMethod};
use record::view::{FoxgloveView, MissionEvent, TickView};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Ticks the channel to the bridge thread holds.
const QUEUE: usize = 64;

/// One tick as the engine had it.
struct Snapshot {
    tick: Tick,
    pose: PoseFrame,
    sensors: SensorFrame,
    /// The modules' frames, in slot order (a copy per tick: 20 a second, off the engine's
    /// composer).
    frames: Vec<PotentialFrame>,
    command: MotorCommand,
    active: ActiveSetFrame,
    /// A mission event of this tick: (kind, landmark, from state, to state, path after).
    event: Option<(u8, LandmarkId, u8, u8, Vec<u8>)>,
}

/// The live view of an in-process run: the server, the bridge thread and the engine's pace.
#[derive(Debug)]
pub struct LiveView {
    sender: Option<SyncSender<Snapshot>>,
    thread: Option<JoinHandle<()>>,
    server: Option<foxglove::WebSocketServerHandle>,
    started: Instant,
    dropped: u64,
}

impl LiveView {
    /// Serves on `addr` and starts the bridge thread.
    pub fn start(
        addr: &str,
        scenario: &Scenario,
        method: RunMethod,
        start_unix_ns: u64,
    ) -> anyhow::Result<Self> {
        let period = scenario.tick_period;
        let view = FoxgloveView::new(&foxglove::Context::new(), start_unix_ns, period)
            .with_module_channels(scenario.module_sets.present());
        let server = launch::node::serve_foxglove(&view, addr)?;
        let (host, _) = launch::node::parse_foxglove_addr(addr)?;
        eprintln!(
            "pfnav: serving the run to Foxglove on ws://{host}:{} (in Foxglove: Open connection, \
             Foxglove WebSocket)",
            server.port()
        );
        let (sender, receiver) = sync_channel(QUEUE);
        let scene = record::scene_of(scenario);
        let config = method.composer_config(scenario);
        let grid = DirectionGrid::new(scenario.robot.directions).context("robot.directions")?;
        let thread = std::thread::Builder::new()
            .name("pfnav-foxglove".to_owned())
            .spawn(move || bridge(view, &scene, config, grid, &receiver))
            .context("starting the Foxglove bridge thread")?;
        Ok(Self {
            sender: Some(sender),
            thread: Some(thread),
            server: Some(server),
            started: Instant::now(),
            dropped: 0,
        })
    }

    /// Runs one tick of `engine` at the robot's pace, and hands it to the viewer.
    pub fn step(&mut self, engine: &mut Engine, step: &mut dyn FnMut(&mut Engine) -> bool) -> bool {
        let tick = engine.tick();
        at_the_robots_pace(self.started, engine.plant().tick_period(), tick);
        let pose = engine.plant().pose_frame(tick);
        let active = *engine.mission().active_set();
        let from_state = engine.mission().state().code();
        if !step(engine) {
            return false;
        }
        let frames = engine.last_frames().to_vec();
        let event = frames.iter().find_map(|f| {
            f.event().map(|_| {
                (
                    f.event,
                    f.event_landmark,
                    from_state,
                    engine.mission().state().code(),
                    engine.mission().path().iter().map(|id| id.0).collect(),
                )
            })
        });
        let snapshot = Snapshot {
            tick,
            pose,
            sensors: *engine.last_sensors(),
            frames,
            command: *engine.last_command(),
            active,
            event,
        };
        if let Some(sender) = &self.sender
            && let Err(TrySendError::Full(_)) = sender.try_send(snapshot)
        {
            self.dropped += 1;
        }
        true
    }

    /// Stops the bridge thread and the server.
    pub fn finish(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        drop(self.sender.take());
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
    }
}

/// Sleeps until `tick` is due, `started` being tick 0's time: an in-process run that others
/// watch live goes at the robot's pace (a tick per `period`), not as fast as it can.
pub(super) fn at_the_robots_pace(started: Instant, period: frames::TickPeriod, tick: Tick) {
    let due = started + Duration::from_nanos(period.stamp_ns(tick));
    if let Some(wait) = due.checked_duration_since(Instant::now()) {
        std::thread::sleep(wait);
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The bridge thread: logs every snapshot until the engine's side hangs up.
fn bridge(
    mut view: FoxgloveView,
    scene: &record::SceneRecord,
    config: composer::ComposerConfig,
    grid: DirectionGrid,
    receiver: &Receiver<Snapshot>,
) {
    view.scene(scene, 0);
    let mut scene_sent = Instant::now();
    let mut path = scene.path.clone();
    let mut composition = Composition::new();
    while let Ok(s) = receiver.recv() {
        if scene_sent.elapsed() > Duration::from_secs(1) {
            view.scene(scene, s.tick);
            view.path(&path, s.tick);
            scene_sent = Instant::now();
        }
        // F* and G* of the active modules' frames, as the engine composed them.
        let active: Vec<&PotentialFrame> = s
            .frames
            .iter()
            .filter(|f| s.active.modules.contains(f.module))
            .collect();
        compose_frames(&config, grid, &active, &s.active.gains, &mut composition);
        view.tick(&TickView {
            tick: s.tick,
            pose: Some(&s.pose),
            sensors: Some(&s.sensors),
            frames: &s.frames,
            composed: Some(composition.composed()),
            speed_cap: composition.speed_cap(),
            command: &s.command,
            active: &s.active,
        });
        if let Some((kind, landmark, from, to, new_path)) = s.event {
            let state = |code: u8| {
                mission::mission::MissionState::from_code(code)
                    .map_or_else(|| format!("state {code}"), |st| st.name().to_owned())
            };
            let changed = new_path != path;
            view.event(
                &MissionEvent {
                    tick: s.tick,
                    event: frames::MissionEventKind::from_code(kind)
                        .map_or_else(|| format!("event {kind}"), |k| k.name().to_owned()),
                    landmark: landmark.to_string(),
                    from: state(from),
                    to: state(to),
                    path: new_path
                        .iter()
                        .map(|&id| LandmarkId(id).to_string())
                        .collect::<Vec<_>>()
                        .join(" "),
                },
                &new_path,
                changed,
            );
            path = new_path;
        }
    }
}
