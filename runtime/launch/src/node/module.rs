//! A behaviour module's process: wakes on each new sensor frame, steps the pure module with the
//! latest module control, publishes its `PotentialFrame` (and MapNavi's events on the events
//! topic, so the supervisor never misses one). The same loop serves lockstep and real time, and
//! every module: the built-in ones, a registered one and a program of one's own
//! (`super::run_module`). With a standby (`--input-log-fd`) it commits each tick's inputs to the
//! module's input log before stepping, and starts by replaying that log, or by standing by
//! (`--standby`): see `standby.rs`.

use super::{NodeArgs, POLL, Status, standby};
use anyhow::Context;
use frames::{MissionEventFrame, ModuleControlFrame, NodeState, PotentialFrame, SensorFrame};
use ipc::{IpcNode, Topic, WaitOutcome, topics};
use modules::{Behaviour, ModuleInput};

/// Real time: how long a module waits in one call. A sensor frame wakes it every tick; the wait
/// times out only for its heartbeat ([`super::HEARTBEAT_NS`]) while no frame comes, and a
/// shorter one costs wake-ups for nothing: at [`POLL`], two more in each 50 ms tick.
const REALTIME_POLL: std::time::Duration = std::time::Duration::from_nanos(super::HEARTBEAT_NS / 2);

/// Serves `behaviour` (built from the scenario's parameters by the same registry as the
/// in-process engine's modules: every process of the run loads the same scenario, so every one
/// has the same values) until the run ends.
pub(super) fn run(
    node: &IpcNode,
    args: &NodeArgs,
    mut behaviour: Box<dyn Behaviour>,
    status: &mut Status,
) -> anyhow::Result<()> {
    let id = behaviour.id();
    let sensors = node.subscriber::<SensorFrame>(topics::SENSORS)?;
    let control_sub = node.subscriber::<ModuleControlFrame>(topics::CONTROL)?;
    let potential = node.publisher::<PotentialFrame>(topics::potential(id))?;
    let events = node.publisher::<MissionEventFrame>(topics::EVENTS)?;
    let waiter = node.waiter(&[Topic::Sensors, Topic::Control])?;
    let mut log = args.input_log_fd.map(standby::InputLog::open).transpose()?;
    let mut answered: Option<frames::Tick> = None;
    let mut sequence = 0;
    if let Some(log) = &log {
        // Replay the log (a restarted primary), or stand by until promoted (a standby): either
        // way the module's state is then the one its last primary had.
        let Some(resume) = standby::prepare(node, args, id, log, behaviour.as_mut(), status)?
        else {
            return Ok(());
        };
        if let Some(resume) = resume {
            let mut frame = resume.frame;
            frame.header.sequence = sequence;
            frame.header.generation = args.generation;
            if args.mode == super::Mode::Realtime {
                frame.header.stamp_ns = ipc::monotonic_ns();
            }
            if resume.publish_event {
                publish_event(&events, &frame)?;
                log.mark_event_published();
            }
            potential.publish(&frame).context("publishing a frame")?;
            sequence += 1;
            answered = Some(frame.header.tick);
        }
    }
    status.publish(NodeState::Ready);

    let mut control = ModuleControlFrame::default();
    let mut sensor = SensorFrame::empty(frames::DirectionGrid::paper(), 0.0);
    // Lockstep: the next sensor frame usually comes within the spin (see `ipc::Spin`).
    let mut spin = args.spin();
    let poll = match args.mode {
        super::Mode::Lockstep => POLL,
        super::Mode::Realtime => REALTIME_POLL,
    };
    let mut connected = false;
    loop {
        // A round of the spin reads the topics as a wake-up would.
        let outcome = if spin.again() {
            WaitOutcome::Ready(ipc::ReadySet::default())
        } else {
            waiter.wait(poll).context("waiting for sensors")?
        };
        match outcome {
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
        if !connected {
            // A sensor frame comes only after the go: every peer is there.
            super::connect_before_the_first_tick(
                status,
                &[&sensors, &control_sub, &potential, &events],
            );
            connected = true;
        }
        if let Some(log) = &mut log {
            // Committed before the step: a tick the standby has is one we stepped or were about
            // to; a full log (past the step limit) only leaves the standby behind.
            log.append(&sensor, &control);
        }
        let mut frame = behaviour.step(&ModuleInput {
            sensors: &sensor,
            control: &control,
        });
        frame.header.tick = tick;
        frame.header.sequence = sequence;
        frame.header.generation = args.generation;
        frame.header.stamp_ns = stamp(args, &sensor);
        if publish_event(&events, &frame)?
            && let Some(log) = &log
        {
            log.mark_event_published();
        }
        potential.publish(&frame).context("publishing a frame")?;
        sequence += 1;
        answered = Some(tick);
        spin.reset();
        status.tick(tick);
    }
}

/// Publishes the frame's event, if it has one (before the frame: the supervisor never misses
/// one); whether it had.
fn publish_event(
    events: &ipc::Publisher<MissionEventFrame>,
    frame: &PotentialFrame,
) -> anyhow::Result<bool> {
    let Some(kind) = frame.event() else {
        return Ok(false);
    };
    let event = MissionEventFrame {
        header: frame.header,
        kind: kind.code(),
        landmark: frame.event_landmark,
        ..MissionEventFrame::default()
    };
    events.publish(&event).context("publishing an event")?;
    Ok(true)
}

/// The frame's timestamp: the clock in real time; in lockstep the sensor's nominal time, so that
/// records of a lockstep run are reproducible.
fn stamp(args: &NodeArgs, sensor: &SensorFrame) -> u64 {
    match args.mode {
        super::Mode::Realtime => ipc::monotonic_ns(),
        super::Mode::Lockstep => sensor.header.stamp_ns,
    }
}
