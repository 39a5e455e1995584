//! The generated modules of the Python kit (`examples/python/pfnav`), made from the Rust
//! declarations they mirror: `frames.py` from the frames' layouts (`frames::layouts`), `args.py`
//! from a module process's command line ([`NodeArgs::flags`]). `pfnav gen python` and `pfnav
//! gen python-args` print them; a test of the `pfnav` crate fails while a checked-in file is
//! not what its command prints.

use crate::node::{FlagSpec, HEARTBEAT_NS, NodeArgs, ValueKind};
use crate::role::USER_MODULE_ROLE;
use frames::layout::{CType, FieldLayout, StructLayout};
use frames::{LandmarkId, MAX_MODULES, MissionEventKind, ModuleId, NodeState};
use std::fmt::Write;

/// The capacities the frames' arrays are declared with, by the names the Rust source gives
/// them, which the generated classes use too.
const CAPACITIES: [(&str, usize); 5] = [
    ("MAX_DIRECTIONS", frames::MAX_DIRECTIONS),
    ("MAX_MODULES", frames::MAX_MODULES),
    ("MAX_PATH", frames::MAX_PATH),
    ("PROCESS_NAME_LEN", frames::PROCESS_NAME_LEN),
    ("PROCESS_NAMES_LEN", frames::PROCESS_NAMES_LEN),
];

/// A Python string literal of `text` (JSON's escapes are Python's).
fn python_string(text: &str) -> String {
    serde_json::to_string(text).expect("a string is JSON")
}

fn scalar_name(c_type: &CType) -> &'static str {
    match c_type {
        CType::U8 => "u8",
        CType::U32 => "u32",
        CType::U64 => "u64",
        CType::F64 => "f64",
        CType::Newtype(..) | CType::Struct(_) | CType::Array(..) => {
            unreachable!("not a scalar: {c_type:?}")
        }
    }
}

/// The ctypes type of a value of `c_type`; `length_name` names an array's length.
fn python_type(c_type: &CType, length_name: Option<&str>) -> String {
    match c_type {
        CType::Newtype(name, _) => (*name).to_owned(),
        CType::Struct(layout) => layout.name.to_owned(),
        CType::Array(inner, len) => {
            let len = length_name.map_or_else(|| len.to_string(), str::to_owned);
            format!("{} * {len}", python_type(inner, None))
        }
        scalar => scalar_name(scalar).to_owned(),
    }
}

/// The capacity a field's array is declared with in Rust (`[f64; MAX_DIRECTIONS]`), when it is
/// one of [`CAPACITIES`] and holds that many.
fn length_name(field: &FieldLayout) -> Option<&'static str> {
    let CType::Array(_, len) = field.c_type else {
        return None;
    };
    let declared = field
        .rust_type
        .rsplit_once(';')?
        .1
        .trim_end_matches(']')
        .trim();
    CAPACITIES
        .iter()
        .find(|(name, value)| *name == declared && *value == len)
        .map(|(name, _)| *name)
}

/// Every newtype the layouts hold, with the scalar it is stored as, in first use.
fn newtypes(layouts: &[StructLayout]) -> Vec<(&'static str, &'static str)> {
    let mut found: Vec<(&str, &str)> = Vec::new();
    for field in layouts.iter().flat_map(|l| &l.fields) {
        let mut c_type = &field.c_type;
        while let CType::Array(inner, _) = c_type {
            c_type = inner;
        }
        if let CType::Newtype(name, inner) = c_type
            && !found.iter().any(|(n, _)| n == name)
        {
            found.push((
                name,
                scalar_name(inner.scalar().expect("a newtype of a scalar")),
            ));
        }
    }
    found
}

/// `examples/python/pfnav/frames.py`: every frame as a ctypes structure, what `pfnav gen
/// python` prints.
pub fn frames_module() -> String {
    let layouts = frames::layouts();
    let mut out = String::from(FRAMES_HEAD);
    out.push_str("\nimport ctypes\n\n# The capacities of the frames' arrays (runtime/frames).\n");
    for (name, value) in CAPACITIES {
        writeln!(out, "{name} = {value}").unwrap();
    }
    out.push_str(
        "\nu8 = ctypes.c_uint8\nu32 = ctypes.c_uint32\nu64 = ctypes.c_uint64\n\
         f64 = ctypes.c_double\n\n\
         # The Rust newtypes (`#[repr(C)]` over one integer) are their integer here.\n",
    );
    for (name, scalar) in newtypes(&layouts) {
        writeln!(out, "{name} = {scalar}").unwrap();
    }
    writeln!(
        out,
        "\n# \"No landmark\" in frames (LandmarkId::NONE), and the module slot of a process \
         that\n# plays no module.\nLANDMARK_NONE = 0x{:X}\nMODULE_NONE = 0xFF",
        LandmarkId::NONE.0
    )
    .unwrap();
    let names: Vec<String> = (0..MAX_MODULES as u8)
        .map(|slot| python_string(ModuleId(slot).name()))
        .collect();
    writeln!(
        out,
        "# Each slot's module name (ModuleId::name): a built-in module's, else module<N>.\n\
         MODULE_NAMES = [\n    {},\n]",
        names.join(",\n    ")
    )
    .unwrap();
    out.push_str(FRAME_CLASS);
    for layout in &layouts {
        let base = if layout.type_name.is_some() {
            "Frame"
        } else {
            "ctypes.Structure"
        };
        write!(out, "\n\nclass {}({base}):\n", layout.name).unwrap();
        if let Some(type_name) = layout.type_name {
            writeln!(out, "    TYPE_NAME = {}", python_string(type_name)).unwrap();
        }
        out.push_str("    _fields_ = [\n");
        for field in &layout.fields {
            let kind = python_type(&field.c_type, length_name(field));
            writeln!(out, "        ({}, {kind}),", python_string(field.name)).unwrap();
        }
        out.push_str("    ]\n");
    }
    out.push_str("\n\n# Every frame, in frame.rs order.\nFRAMES = [\n");
    for layout in layouts.iter().filter(|l| l.type_name.is_some()) {
        writeln!(out, "    {},", layout.name).unwrap();
    }
    out.push_str("]\n\n# Codes stored in frames (frames: NodeState, MissionEventKind).\n");
    for state in NodeState::ALL {
        let name = state.name().to_uppercase();
        writeln!(out, "NODE_{name} = {}", state.code()).unwrap();
    }
    for kind in MissionEventKind::ALL {
        writeln!(out, "EVENT_{} = {}", kind.name(), kind.code()).unwrap();
    }
    out
}

const FRAMES_HEAD: &str = r#""""pfnav's frames as ctypes structures: the same layout, field for field, as the Rust frames in
runtime/frames/src/frame.rs, and the same versioned type names (iceoryx2 connects a Python port
to a Rust one only when the payload's type name, size and alignment agree).

Generated by `pfnav gen python` from the Rust frames' layouts (frames::layouts): do not edit.
When a Rust frame changes, run `pfnav gen python > examples/python/pfnav/frames.py`; a test of
the pfnav crate fails while this file is not what the command prints, and `cargo test -p
system-tests --test python` compares every layout below, as ctypes makes it, with the Rust one.

Only ctypes: this module imports nothing of iceoryx2, so `python3 -m pfnav.layout` prints the
layouts with any Python 3.
"""
"#;

const FRAME_CLASS: &str = r#"

class Frame(ctypes.Structure):
    """A frame: a ctypes structure with iceoryx2's type name (`type_name()`)."""

    TYPE_NAME = ""

    @classmethod
    def type_name(cls) -> str:
        """The name iceoryx2 compares (the Rust `#[type_name(...)]`)."""
        return cls.TYPE_NAME
"#;

/// A flag's description as a Python `Flag(...)`.
fn python_flag(flag: &FlagSpec) -> String {
    let kind = match flag.kind {
        ValueKind::Integer => "int",
        ValueKind::Text => "text",
        ValueKind::Switch => "switch",
    };
    let default = match (&flag.default, flag.kind) {
        (None, _) => "None".to_owned(),
        (Some(value), ValueKind::Integer) => value.clone(),
        (Some(value), _) => python_string(value),
    };
    let choices: Vec<String> = flag.choices.iter().map(|c| python_string(c)).collect();
    let python_bool = |b: bool| if b { "True" } else { "False" };
    format!(
        "Flag({}, {}, {default}, {}, {}, [{}], {})",
        python_string(&format!("--{}", flag.long)),
        python_string(kind),
        python_bool(flag.required),
        python_bool(flag.repeated),
        choices.join(", "),
        python_string(&flag.help)
    )
}

/// `examples/python/pfnav/args.py`: the command line a module process is given, what `pfnav
/// gen python-args` prints.
pub fn args_module() -> String {
    let mut out = String::from(ARGS_HEAD);
    out.push_str("\nFLAGS = [\n");
    for flag in NodeArgs::flags() {
        writeln!(out, "    {},", python_flag(&flag)).unwrap();
    }
    writeln!(
        out,
        "]\n\n# The role code of a module process of the user's own in status frames\n\
         # (launch::role::USER_MODULE_ROLE).\nUSER_MODULE_ROLE = 0x{USER_MODULE_ROLE:X}\n\
         # Every process publishes its status at least this often, ns (launch::node::HEARTBEAT_NS).\n\
         HEARTBEAT_NS = {HEARTBEAT_NS}"
    )
    .unwrap();
    out
}

const ARGS_HEAD: &str = r#""""The command line of a pfnav module process: every flag the supervisor may append to a launch
`command` (NodeArgs in runtime/launch/src/node/args.rs), which `pfnav.node.parse_args` takes.

Generated by `pfnav gen python-args` from NodeArgs: do not edit. When a flag changes, run
`pfnav gen python-args > examples/python/pfnav/args.py`; a test of the pfnav crate fails while
this file is not what the command prints.
"""

from collections import namedtuple

# A flag: its name; its value's kind ("int", "text" or "switch": given or not); its default
# (None: none); whether it must be given; whether it may be given more than once (its values
# kept in a list, in order); the only values it takes (empty: any); its help.
Flag = namedtuple("Flag", "name kind default required repeated choices help")
"#;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_are_declared_with_the_rust_capacity_that_holds_them() {
        let layout = <frames::SensorFrame as frames::layout::HasLayout>::layout();
        let ranges = layout
            .fields
            .iter()
            .find(|f| f.name == "ranges_cm")
            .unwrap();
        assert_eq!(length_name(ranges), Some("MAX_DIRECTIONS"));
        assert_eq!(
            python_type(&ranges.c_type, length_name(ranges)),
            "f64 * MAX_DIRECTIONS"
        );
        let reserved = FieldLayout {
            name: "reserved",
            offset: 0,
            size: 5,
            c_type: CType::Array(Box::new(CType::U8), 5),
            rust_type: "[u8; 5]",
        };
        assert_eq!(
            python_type(&reserved.c_type, length_name(&reserved)),
            "u8 * 5"
        );
        // A capacity of another value is written as the number.
        let odd = FieldLayout {
            c_type: CType::Array(Box::new(CType::U8), 3),
            rust_type: "[u8; MAX_PATH]",
            ..reserved
        };
        assert_eq!(length_name(&odd), None);
    }

    #[test]
    fn every_frame_and_flag_is_in_the_modules() {
        let frames_py = frames_module();
        for layout in frames::layouts() {
            assert!(frames_py.contains(&format!("\nclass {}(", layout.name)));
        }
        assert!(frames_py.contains("(\"module\", ModuleId),"), "{frames_py}");
        assert!(frames_py.contains("NODE_READY = 1\n"));
        assert!(frames_py.contains("EVENT_GOAL = 5\n"));
        let args_py = args_module();
        for flag in NodeArgs::flags() {
            assert!(args_py.contains(&format!("Flag(\"--{}\", ", flag.long)));
        }
        assert!(args_py.contains("Flag(\"--seed\", \"int\", 1, False, False, [], "));
    }
}
