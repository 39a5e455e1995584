"""The layouts of the ctypes frames (`pfnav.frames`), as JSON: `python3 -m pfnav.layout` prints
each frame's size, alignment and every field's name, offset, size and kind, as ctypes makes
them. `cargo test -p system-tests --test python` compares them with the Rust frames' layouts.

Only ctypes and the standard library: runs with any Python 3, without iceoryx2.
"""

import ctypes
import json
import sys

from .frames import FRAMES

_SCALARS = {
    ctypes.c_uint8: "u8",
    ctypes.c_uint16: "u16",
    ctypes.c_uint32: "u32",
    ctypes.c_uint64: "u64",
    ctypes.c_int32: "i32",
    ctypes.c_int64: "i64",
    ctypes.c_double: "f64",
}


def kind_of(t) -> str:
    """A field type as Rust writes it: `u8`, `[f64; 64]`, or a structure's name."""
    if t in _SCALARS:
        return _SCALARS[t]
    if issubclass(t, ctypes.Array):
        return f"[{kind_of(t._type_)}; {t._length_}]"
    return t.__name__


def layout(t) -> dict:
    """A structure's layout: size, alignment and each field's offset, size and kind; nested
    structures' own layouts under `structs`."""
    fields = []
    structs = {}
    for name, field_type in t._fields_:
        descriptor = getattr(t, name)
        fields.append(
            {
                "name": name,
                "offset": descriptor.offset,
                "size": descriptor.size,
                "kind": kind_of(field_type),
            }
        )
        inner = field_type
        while issubclass(inner, ctypes.Array):
            inner = inner._type_
        if issubclass(inner, ctypes.Structure):
            structs[inner.__name__] = layout(inner)
            structs.update(structs[inner.__name__].pop("structs"))
    return {
        "size": ctypes.sizeof(t),
        "align": ctypes.alignment(t),
        "fields": fields,
        "structs": structs,
    }


def layouts() -> dict:
    """Every frame's layout by its type name."""
    return {frame.type_name(): layout(frame) for frame in FRAMES}


if __name__ == "__main__":
    json.dump(layouts(), sys.stdout, indent=1)
    sys.stdout.write("\n")
