//! How the fields shared by several outputs read: a process by the role its status frame
//! reports, a node without its generation, modules, landmarks, mission events and states by
//! their names, landmark paths and number lists as text, the frame header as text and JSON.

use crate::role::{Role, USER_MODULE_ROLE};
use frames::{FrameHeader, LandmarkId, MissionEventKind, ModuleId, ModuleMask, NodeStatusFrame};
use mission::mission::MissionState;
use serde_json::{Value, json};

/// The name of the process that reports `status`.
pub(super) fn role_name(status: &NodeStatusFrame) -> String {
    match Role::from_code(status.role) {
        Some(role) => role.as_str().to_owned(),
        None if status.role == USER_MODULE_ROLE || status.module != 0xFF => {
            ModuleId(status.module).name().to_owned()
        }
        None => format!("role{}", status.role),
    }
}

/// A node name without its `-<generation>` suffix.
pub(super) fn node_base(name: &str) -> &str {
    match name.rsplit_once('-') {
        Some((base, digits))
            if !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) =>
        {
            base
        }
        _ => name,
    }
}

pub(super) fn list_or_dash(names: Vec<&str>) -> String {
    if names.is_empty() {
        "-".to_owned()
    } else {
        names.join(",")
    }
}

pub(super) fn module_names(mask: ModuleMask) -> Vec<&'static str> {
    mask.iter().map(ModuleId::name).collect()
}

/// The header's fields as JSON. Destructured whole, as every
/// [`Describe::json`](super::Describe::json) destructures its frame: a field added to the header
/// does not compile until it shows here.
pub(super) fn header_json(h: &FrameHeader) -> Value {
    let FrameHeader {
        tick,
        sequence,
        stamp_ns,
        generation,
        reserved: _,
    } = *h;
    json!({
        "tick": tick,
        "sequence": sequence,
        "stamp_ns": stamp_ns,
        "generation": generation,
    })
}

pub(super) fn head(h: &FrameHeader) -> String {
    format!("tick {} gen {} seq {}", h.tick, h.generation, h.sequence)
}

pub(super) fn landmark_name(id: LandmarkId) -> String {
    if id.get().is_some() {
        id.to_string()
    } else {
        "-".to_owned()
    }
}

pub(super) fn event_name(code: u8) -> &'static str {
    MissionEventKind::from_code(code).map_or("none", MissionEventKind::name)
}

pub(super) fn mission_state_name(code: u8) -> &'static str {
    MissionState::from_code(code).map_or("none", MissionState::name)
}

pub(super) fn path_text(path: &[LandmarkId]) -> String {
    path.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("→")
}

pub(super) fn numbers(values: &[f64], digits: usize) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:.digits$}")).collect();
    format!("[{}]", parts.join(" "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_names_lose_their_generation_and_roles_name_the_process() {
        assert_eq!(node_base("avoid-3"), "avoid");
        assert_eq!(node_base("supervisor"), "supervisor");
        assert_eq!(node_base("observer-1234"), "observer");
        assert_eq!(node_base("odd-name-x"), "odd-name-x");
        let mut status = NodeStatusFrame {
            role: Role::Composer.code(),
            module: 0xFF,
            ..NodeStatusFrame::default()
        };
        assert_eq!(role_name(&status), "composer");
        status.role = USER_MODULE_ROLE;
        status.module = 5;
        assert_eq!(role_name(&status), "module");
    }
}
