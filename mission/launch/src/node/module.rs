//! A behaviour module's process: wakes on each new sensor frame, steps the pure module with the
//! latest module control, publishes its `PotentialFrame` (and MapNavi's events on the events
//! topic, so the supervisor never misses one). The same loop serves lockstep and real time.

use super::{NodeArgs, POLL, Role, Status};
use anyhow::Context;
use frames::{
    MissionEventFrame, ModuleControlFrame, ModuleId, NodeState, PotentialFrame, SensorFrame,
};
use ipc::{IpcNode, Topic, WaitOutcome};
use map::scenario::Scenario;
use modules::{Avoid, Behaviour, Compass, MapNavi, ModuleInput};

pub(super) fn run(
    node: &IpcNode,
    args: &NodeArgs,
    scenario: &Scenario,
    status: &mut Status,
) -> anyhow::Result<()> {
    // The scenario's parameters, as the in-process engine's `ModuleSet::new` takes them: every
    // process of the run loads the same scenario, so every one has the same values.
    let params = &scenario.params.modules;
    let (id, mut behaviour): (ModuleId, Box<dyn Behaviour>) = match args.role {
        Role::Avoid => (ModuleId::AVOID, Box::new(Avoid::new(params.avoid))),
        Role::Compass => (ModuleId::COMPASS, Box::new(Compass::new(params.compass))),
        _ => (ModuleId::MAPNAVI, Box::new(MapNavi::new(params.mapnavi))),
    };
    let sensors = node.subscriber::<SensorFrame>(Topic::Sensors)?;
    let control_sub = node.subscriber::<ModuleControlFrame>(Topic::Control)?;
    let potential = node.publisher::<PotentialFrame>(Topic::Potential(id))?;
    let events = node.publisher::<MissionEventFrame>(Topic::Events)?;
    let waiter = node.waiter(&[Topic::Sensors, Topic::Control])?;
    status.publish(NodeState::Ready);

    let mut control = ModuleControlFrame::default();
    let mut sensor = SensorFrame::empty(frames::DirectionGrid::paper(), 0.0);
    let mut answered: Option<frames::Tick> = None;
    let mut sequence = 0;
    // Lockstep: the next sensor frame usually comes within the spin (see `ipc::Spin`).
    let mut spin = args.spin();
    loop {
        let spinning = spin.again();
        match if spinning {
            WaitOutcome::Ready(ipc::ReadySet::default())
        } else {
            waiter.wait(POLL).context("waiting for sensors")?
        } {
            WaitOutcome::TerminationRequested => return Ok(()),
            WaitOutcome::TimedOut => {
                // A restarted composer only gets our last frame once we send again or update
                // our connections; in lockstep nothing is sent while the run waits for it.
                let _ = potential.update_connections();
                // Then read anyway: a history frame delivered to us (after our own restart)
                // comes without a notification.
            }
            WaitOutcome::Ready(_) => {}
        }
        // Whether or not there is work: a module waiting for control is not a hung one.
        status.heartbeat();
        control_sub.latest_into(&mut control);
        // Without the supervisor's control a module cannot know the mission (a restarted MapNavi
        // resumes from it): wait for it.
        if control.epoch == 0 || !sensors.latest_into(&mut sensor) {
            continue;
        }
        let tick = sensor.header.tick;
        if answered.is_some_and(|done| done >= tick) {
            continue;
        }
        let mut frame = behaviour.step(&ModuleInput {
            sensors: &sensor,
            control: &control,
        });
        frame.header.tick = tick;
        frame.header.sequence = sequence;
        frame.header.generation = args.generation;
        frame.header.stamp_ns = stamp(args, &sensor);
        if let Some(kind) = frame.event() {
            let event = MissionEventFrame {
                header: frame.header,
                kind: kind.code(),
                landmark: frame.event_landmark,
                ..MissionEventFrame::default()
            };
            events.publish(&event).context("publishing an event")?;
        }
        potential.publish(&frame).context("publishing a frame")?;
        sequence += 1;
        answered = Some(tick);
        spin.reset();
        status.tick(tick);
    }
}

/// The frame's timestamp: the clock in real time; in lockstep the sensor's nominal time, so that
/// records of a lockstep run are reproducible.
fn stamp(args: &NodeArgs, sensor: &SensorFrame) -> u64 {
    match args.mode {
        super::Mode::Realtime => ipc::monotonic_ns(),
        super::Mode::Lockstep => sensor.header.stamp_ns,
    }
}
