//! [`Describe`]: every frame type of a run's topics on one readable line and as JSON with every
//! field, as `pfnav topic echo` prints them.

use super::fields::{
    event_name, head, header_json, landmark_name, list_or_dash, mission_state_name, module_names,
    numbers, path_text, role_name,
};
use frames::{
    ActiveSetFrame, ComposedFrame, FrameHeader, LandmarkReading, MAX_MODULES, MissionEventFrame,
    MissionEventKind, ModuleControlFrame, MotorCommand, NodeState, NodeStatusFrame, NoticeKind,
    PoseFrame, PotentialFrame, RecordProgressFrame, RestartReplyFrame, RestartRequestFrame,
    RunNoticeFrame, SensorFrame,
};
use serde_json::{Value, json};

/// A frame of some topic, as `pfnav topic echo` prints it.
pub trait Describe {
    /// Its header.
    fn header(&self) -> &FrameHeader;
    /// A readable one-line form.
    fn line(&self) -> String;
    /// Every field, as JSON.
    fn json(&self) -> Value;
}

// Every `json` below destructures its frame whole: a field added to a frame does not compile
// until its JSON shows it or says, with `_`, that it does not (reserved bytes, and the arrays
// past the count in use, which the accessors cut).

impl Describe for SensorFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  ranges cm {}  compass {:.1}°  landmark {}{}  motors v {:.1} cm/s ω {:.2} rad/s",
            head(&self.header),
            numbers(self.ranges(), 0),
            self.compass_rad.to_degrees(),
            landmark_name(self.landmark.id),
            if self.landmark.is_near() {
                " (near)"
            } else {
                ""
            },
            self.motor_v_cm_s,
            self.motor_omega_rad_s
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            direction_count: _,
            tick_us,
            ranges_cm: _,
            compass_rad,
            landmark,
            motor_v_cm_s,
            motor_omega_rad_s,
        } = self;
        let LandmarkReading {
            id,
            sector,
            near: _,
            reserved: _,
        } = landmark;
        json!({
            "header": header_json(header),
            "tick_us": tick_us,
            "ranges_cm": self.ranges(),
            "compass_rad": compass_rad,
            "landmark": landmark_name(*id),
            "landmark_sector": sector,
            "landmark_near": landmark.is_near(),
            "motor_v_cm_s": motor_v_cm_s,
            "motor_omega_rad_s": motor_omega_rad_s,
        })
    }
}

fn potential_json(frame: &PotentialFrame) -> Value {
    let PotentialFrame {
        header,
        module,
        state,
        event: _,
        event_landmark,
        claims_control: _,
        reserved: _,
        direction_count: _,
        pf: _,
        tf: _,
    } = frame;
    json!({
        "header": header_json(header),
        "module": module.name(),
        "state": state,
        "event": frame.event().map(MissionEventKind::name),
        "event_landmark": landmark_name(*event_landmark),
        "claims_control": frame.claims(),
        "pf": frame.pf(),
        "tf_cm": frame.tf(),
    })
}

impl Describe for PotentialFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {} state {}{}{}  pf {}  tf cm {}",
            head(&self.header),
            self.module.name(),
            self.state,
            match self.event() {
                Some(kind) => format!(
                    "  event {} {}",
                    kind.name(),
                    landmark_name(self.event_landmark)
                ),
                None => String::new(),
            },
            if self.claims() { "  claims" } else { "" },
            numbers(self.pf(), 2),
            numbers(self.tf(), 0)
        )
    }
    fn json(&self) -> Value {
        potential_json(self)
    }
}

fn command_json(c: &MotorCommand) -> Value {
    let MotorCommand {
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
        reserved: _,
    } = c;
    json!({
        "header": header_json(header),
        "v_cm_s": v_cm_s,
        "omega_rad_s": omega_rad_s,
        "theta_rad": theta_rad,
        "phi": phi,
        "composed": module_names(*composed),
        "stale": module_names(*stale),
        "active_epoch": active_epoch,
        "admissible": *admissible != 0,
        "fail_safe": *fail_safe != 0,
    })
}

impl Describe for MotorCommand {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  v {:.1} cm/s  ω {:.2} rad/s  θ {:.1}°  φ {:.1}  composed {}  stale {}{}{}",
            head(&self.header),
            self.v_cm_s,
            self.omega_rad_s,
            self.theta_rad.to_degrees(),
            self.phi,
            list_or_dash(module_names(self.composed)),
            list_or_dash(module_names(self.stale)),
            if self.admissible == 0 {
                "  no admissible direction"
            } else {
                ""
            },
            if self.fail_safe != 0 {
                "  FAIL-SAFE"
            } else {
                ""
            }
        )
    }
    fn json(&self) -> Value {
        command_json(self)
    }
}

fn active_json(a: &ActiveSetFrame) -> Value {
    let ActiveSetFrame {
        header,
        modules,
        mission_state,
        finished,
        reserved: _,
        gains,
        effective_tick,
        epoch,
        events_handled,
    } = a;
    json!({
        "header": header_json(header),
        "modules": module_names(*modules),
        "mission_state": mission_state_name(*mission_state),
        "finished": *finished != 0,
        "gains": gains,
        "effective_tick": effective_tick,
        "epoch": epoch,
        "events_handled": events_handled,
    })
}

impl Describe for ActiveSetFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {}  modules {}  from tick {}  epoch {}  events handled {}{}",
            head(&self.header),
            mission_state_name(self.mission_state),
            module_names(self.modules).join(","),
            self.effective_tick,
            self.epoch,
            self.events_handled,
            if self.finished != 0 { "  finished" } else { "" }
        )
    }
    fn json(&self) -> Value {
        active_json(self)
    }
}

impl Describe for ModuleControlFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {}  heading {:.1}°  next {}{}  path {} (at {})  epoch {}{}",
            head(&self.header),
            mission_state_name(self.mission_state),
            self.desired_heading_rad.to_degrees(),
            landmark_name(self.next_landmark),
            if self.next_is_goal != 0 {
                " (goal)"
            } else {
                ""
            },
            path_text(self.path()),
            self.path_index,
            self.epoch,
            if self.reset != 0 { "  reset" } else { "" }
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            epoch,
            desired_heading_rad,
            next_landmark,
            next_is_goal,
            reset,
            mission_state,
            path_len: _,
            path_index,
            reserved: _,
            path: _,
        } = self;
        json!({
            "header": header_json(header),
            "epoch": epoch,
            "desired_heading_rad": desired_heading_rad,
            "next_landmark": landmark_name(*next_landmark),
            "next_is_goal": *next_is_goal != 0,
            "reset": *reset != 0,
            "mission_state": mission_state_name(*mission_state),
            "path": self.path().iter().map(ToString::to_string).collect::<Vec<_>>(),
            "path_index": path_index,
        })
    }
}

impl Describe for MissionEventFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {} {}  → {}",
            head(&self.header),
            event_name(self.kind),
            landmark_name(self.landmark),
            mission_state_name(self.new_state)
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            kind,
            landmark,
            new_state,
            reserved: _,
        } = self;
        json!({
            "header": header_json(header),
            "kind": event_name(*kind),
            "landmark": landmark_name(*landmark),
            "new_state": mission_state_name(*new_state),
        })
    }
}

impl Describe for PoseFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  x {:.1} cm  y {:.1} cm  heading {:.1}°  path {:.1} cm  collisions {}  clearance {:.1} cm  unsafe {}",
            head(&self.header),
            self.x_cm,
            self.y_cm,
            self.heading_rad.to_degrees(),
            self.path_length_cm,
            self.collisions,
            self.min_clearance_cm,
            self.unsafe_commands
        )
    }
    fn json(&self) -> Value {
        let Self {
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
        } = self;
        json!({
            "header": header_json(header),
            "x_cm": x_cm,
            "y_cm": y_cm,
            "heading_rad": heading_rad,
            "collisions": collisions,
            "path_length_cm": path_length_cm,
            "min_clearance_cm": min_clearance_cm,
            "trajectory_hash": frames::TrajectoryHash::from(*trajectory_hash).to_string(),
            "wrong_corridor_entries": wrong_corridor_entries,
            "unsafe_commands": unsafe_commands,
            "longest_stall_ticks": longest_stall_ticks,
        })
    }
}

impl Describe for NodeStatusFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {} pid {} {}  ticks {}  misses {}  worst late {:.2} ms  faults {}",
            head(&self.header),
            role_name(self),
            self.pid,
            NodeState::name_of(self.state),
            self.ticks,
            self.deadline_misses,
            self.max_lateness_ns as f64 / 1e6,
            self.faults
        )
    }
    fn json(&self) -> Value {
        let Self {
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
            reserved: _,
        } = self;
        json!({
            "header": header_json(header),
            "name": role_name(self),
            "role": role,
            "module": module,
            "pid": pid,
            "state": NodeState::name_of(*state),
            "ticks": ticks,
            "deadline_misses": deadline_misses,
            "skipped_periods": skipped_periods,
            "max_lateness_ns": max_lateness_ns,
            "faults": faults,
            "fail_safe_ticks": fail_safe_ticks,
            "standby": *standby != 0,
            "loop_ticks": loop_ticks,
            // `null` when the process does not count (a program of one's own, say).
            "loop_allocations": (*allocations_counted != 0).then_some(loop_allocations),
        })
    }
}

impl Describe for RestartRequestFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  request {:x}  {:?} {}",
            head(&self.header),
            self.request_id,
            self.action(),
            self.name()
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            request_id,
            action: _,
            reserved: _,
            name: _,
        } = self;
        json!({
            "header": header_json(header),
            "request_id": request_id,
            "action": format!("{:?}", self.action()),
            "name": self.name(),
        })
    }
}

impl Describe for RestartReplyFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  request {:x}  {:?}  pid {} → {}  generation {}",
            head(&self.header),
            self.request_id,
            self.outcome(),
            self.old_pid,
            self.new_pid,
            self.generation
        )
    }
    fn json(&self) -> Value {
        let Self {
            header,
            request_id,
            outcome: _,
            reserved: _,
            old_pid,
            new_pid,
            generation,
            names: _,
        } = self;
        json!({
            "header": header_json(header),
            "request_id": request_id,
            "outcome": format!("{:?}", self.outcome()),
            "old_pid": old_pid,
            "new_pid": new_pid,
            "generation": generation,
            "names": self.names(),
        })
    }
}

impl Describe for ComposedFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!(
            "{}  {}  active {}  held {}  v {:.1} cm/s  ω {:.2} rad/s  θ {:.1}°  F* {}  late {:.2} ms",
            head(&self.header),
            mission_state_name(self.active.mission_state),
            module_names(self.active.modules).join(","),
            module_names(self.present).join(","),
            self.command.v_cm_s,
            self.command.omega_rad_s,
            self.command.theta_rad.to_degrees(),
            numbers(self.composed(), 2),
            self.lateness_ns as f64 / 1e6
        )
    }
    fn json(&self) -> Value {
        let frames: Vec<Value> = (0..MAX_MODULES)
            .filter_map(|slot| self.frame(slot).map(potential_json))
            .collect();
        let Self {
            header,
            now_ns: _,
            has_now: _,
            has_speed_cap: _,
            reserved: _,
            present: _,
            lateness_ns,
            skipped_periods,
            active,
            command,
            composed: _,
            speed_cap: _,
            frames: _,
        } = self;
        json!({
            "header": header_json(header),
            "now_ns": self.now(),
            "lateness_ns": lateness_ns,
            "skipped_periods": skipped_periods,
            "active": active_json(active),
            "command": command_json(command),
            "composed": self.composed(),
            "speed_cap_cm": self.speed_cap(),
            "frames": frames,
        })
    }
}

impl Describe for RunNoticeFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        let what = match self.kind() {
            Some(NoticeKind::Event) => format!(
                "event {} {}  {} → {}  path {}",
                event_name(self.event),
                landmark_name(self.landmark),
                mission_state_name(self.from_state),
                mission_state_name(self.to_state),
                path_text(self.path())
            ),
            Some(NoticeKind::Restart) => {
                format!("restart {} generation {}", self.name(), self.generation)
            }
            Some(NoticeKind::End) => format!(
                "end  goal {}  steps {}  collisions {}  hash {}",
                self.role != 0,
                self.steps,
                self.collisions,
                frames::TrajectoryHash::from(self.trajectory_hash)
            ),
            None => format!("kind {}", self.kind),
        };
        format!("{}  {what}", head(&self.header))
    }
    fn json(&self) -> Value {
        // `role` and `module` are the restarted process's (its `name` says it) or, in the end
        // notice, whether the goal was reached: that is `line`'s "goal".
        let Self {
            header,
            kind: _,
            event,
            landmark,
            from_state,
            to_state,
            path_len: _,
            role,
            module: _,
            generation,
            reserved: _,
            path: _,
            steps,
            collisions,
            trajectory_hash,
            name: _,
        } = self;
        json!({
            "header": header_json(header),
            "kind": format!("{:?}", self.kind()),
            "event": event_name(*event),
            "landmark": landmark_name(*landmark),
            "from_state": mission_state_name(*from_state),
            "to_state": mission_state_name(*to_state),
            "path": self.path().iter().map(ToString::to_string).collect::<Vec<_>>(),
            "name": self.name(),
            "generation": generation,
            "reached_goal": matches!(self.kind(), Some(NoticeKind::End)) && *role != 0,
            "steps": steps,
            "collisions": collisions,
            "trajectory_hash": frames::TrajectoryHash::from(*trajectory_hash).to_string(),
        })
    }
}

impl Describe for RecordProgressFrame {
    fn header(&self) -> &FrameHeader {
        &self.header
    }
    fn line(&self) -> String {
        format!("{}  written {}", head(&self.header), self.written)
    }
    fn json(&self) -> Value {
        let Self { header, written } = self;
        json!({"header": header_json(header), "written": written})
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use frames::{DirectionGrid, ModuleId, ModuleMask};

    #[test]
    fn a_frame_reads_on_one_line_and_as_json() {
        let mut command = MotorCommand {
            v_cm_s: 12.5,
            omega_rad_s: -0.25,
            composed: ModuleMask::of(&[ModuleId::AVOID, ModuleId::COMPASS]),
            admissible: 1,
            ..MotorCommand::default()
        };
        command.header.tick = 42;
        let line = command.line();
        assert!(!line.contains('\n'));
        assert!(
            line.starts_with("tick 42 gen 0 seq 0  v 12.5 cm/s  ω -0.25 rad/s"),
            "{line}"
        );
        assert!(line.contains("composed avoid,compass"), "{line}");
        let value = command.json();
        assert_eq!(value["header"]["tick"], 42);
        assert_eq!(value["composed"], json!(["avoid", "compass"]));
        let composed = ComposedFrame::empty(DirectionGrid::paper());
        assert!(!composed.line().contains('\n'));
        assert_eq!(composed.json()["frames"], json!([]));
    }
}
