//! The ROS 2 bridge process (`pfnav run --ros2`): publishes the run on ROS 2 topics over DDS
//! (`ros2_dds::Bridge`) in the domain of its `ROS_DOMAIN_ID`: `/cmd_vel` every composed tick,
//! `/scan` every sensor frame, `/odom` and `/tf` every pose, `/pfnav/events` and `/rosout` every
//! supervisor notice. A subscriber like the recorder: it reads shared memory with safe overflow
//! and drains what came since its last wake, so a slow DDS peer can only make it fall behind
//! (at worst skip what the recorded topics' buffers no longer hold), never delay the composer.
//! The supervisor restarts it like any process, and its death never ends the run.

use super::{NodeArgs, POLL, Status};
use anyhow::Context;
use frames::{ComposedFrame, NodeState, NoticeKind, PoseFrame, RunNoticeFrame, SensorFrame, Tick};
use ipc::{IpcNode, Topic, WaitOutcome, topics};
use map::scenario::Scenario;
use mission::mission::MissionState;
use ros2::msg::{Log, Time};

pub(super) fn run(
    node: &IpcNode,
    args: &NodeArgs,
    scenario: &Scenario,
    status: &mut Status,
) -> anyhow::Result<()> {
    let domain = ros2_dds::domain_id_from_env()?;
    let mut dds = ros2_dds::Bridge::open(domain, scenario.robot.psd_max_range_cm)
        .with_context(|| format!("joining ROS 2 domain {domain}"))?;
    tracing::info!(domain, "publishing the run on ROS 2");
    let composed = node.recording_subscriber::<ComposedFrame>(topics::COMPOSED)?;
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
    if args.generation > 0 {
        // A restarted bridge finds the recorded topics' history waiting: ticks its predecessor
        // sent already, or that are past. A command or scan sent again late would be a stale
        // one to a ROS 2 node, so it starts from the next tick. (The notices' history is the
        // mission so far: it is sent again, for the late joiners the topic keeps it for.)
        composed.drain(|_| {});
        sensors.drain(|_| {});
        pose.drain(|_| {});
    }
    // The stamp of tick k: the wall clock of tick 0 plus k ticks, the time line a record and
    // the Foxglove view use.
    let start_unix_ns = super::start_unix_ns(args, &go);
    let period = scenario.tick_period;
    let stamp = |tick: Tick| Time::from_ns(start_unix_ns + period.stamp_ns(tick));
    let mut last_tick: Option<Tick> = None;
    loop {
        if let WaitOutcome::TerminationRequested = waiter.wait(POLL)? {
            break;
        }
        status.heartbeat();
        // The command before the pose of its tick, so that /odom's twist is the command in force.
        composed.drain(|c| {
            dds.command(&c.command);
            last_tick = Some(c.header.tick);
        });
        sensors.drain(|s| dds.sensors(s, stamp(s.header.tick)));
        pose.drain(|p| dds.pose(p, stamp(p.header.tick)));
        notices.drain(|n| publish_notice(&mut dds, n, stamp(n.header.tick)));
        // A write RustDDS refused is this process's fault count.
        status.counters().faults = dds.counts().failed;
        if let Some(tick) = last_tick.take() {
            status.tick(tick);
        }
    }
    let counts = dds.counts();
    tracing::info!(
        cmd_vel = counts.cmd_vel,
        scan = counts.scan,
        odom = counts.odom,
        events = counts.events,
        rosout = counts.rosout,
        failed = counts.failed,
        "published on ROS 2"
    );
    Ok(())
}

/// A supervisor's notice `n` on `/pfnav/events` (a JSON object) and `/rosout` (a line of text),
/// stamped `stamp`: what the bridge process sends, and an in-process run's `--ros2` thread.
pub fn publish_notice(dds: &mut ros2_dds::Bridge, n: &RunNoticeFrame, stamp: Time) {
    if let Some((json, text)) = describe(n) {
        dds.event(json);
        dds.log(Log {
            stamp,
            level: Log::INFO,
            name: "pfnav".into(),
            msg: text,
            file: file!().into(),
            function: "publish_notice".into(),
            line: line!(),
        });
    }
}

/// A supervisor's notice as the JSON object of `/pfnav/events` and a line of text for `/rosout`.
fn describe(n: &RunNoticeFrame) -> Option<(String, String)> {
    let state = |code: u8| MissionState::from_code(code).map_or("unknown", |s| s.name());
    let json = match n.kind()? {
        NoticeKind::Event => serde_json::json!({
            "kind": "event",
            "tick": n.header.tick,
            "event": frames::MissionEventKind::from_code(n.event).map_or("unknown", |k| k.name()),
            "landmark": n.landmark.to_string(),
            "from": state(n.from_state),
            "to": state(n.to_state),
            "path": n.path().iter().map(ToString::to_string).collect::<Vec<_>>(),
        }),
        NoticeKind::Restart => serde_json::json!({
            "kind": "restart",
            "tick": n.header.tick,
            "process": n.name(),
            "generation": n.generation,
        }),
        NoticeKind::End => serde_json::json!({
            "kind": "end",
            "tick": n.header.tick,
            "goal": n.role != 0,
            "steps": n.steps,
            "collisions": n.collisions,
        }),
    };
    let text = match n.kind()? {
        NoticeKind::Event => format!(
            "tick {}: {} at {}: {} -> {}",
            json["tick"], json["event"], json["landmark"], json["from"], json["to"]
        ),
        NoticeKind::Restart => format!(
            "tick {}: {} restarted (generation {})",
            json["tick"], json["process"], json["generation"]
        ),
        NoticeKind::End => format!(
            "tick {}: end of the run: goal {}, {} steps, {} collisions",
            json["tick"], json["goal"], json["steps"], json["collisions"]
        ),
    };
    Some((json.to_string(), text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_notice_is_one_json_object_with_its_tick_event_states_and_path() {
        let mut n = RunNoticeFrame {
            kind: NoticeKind::Event.code(),
            event: frames::MissionEventKind::Arrival.code(),
            from_state: MissionState::NextLm.code(),
            to_state: MissionState::Arrival.code(),
            ..RunNoticeFrame::default()
        };
        n.header.tick = 42;
        let (json, text) = describe(&n).unwrap();
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(value["kind"], "event");
        assert_eq!(value["tick"], 42);
        assert_eq!(value["event"], frames::MissionEventKind::Arrival.name());
        assert_eq!(value["from"], MissionState::NextLm.name());
        assert_eq!(value["to"], MissionState::Arrival.name());
        assert!(value["path"].is_array());
        assert!(text.starts_with("tick 42: "), "{text}");
        assert!(describe(&RunNoticeFrame::default()).is_none());
    }
}
