//! Every field of a recorded frame survives the record, checked from the frame's own layout
//! (`frames::layout`): the record's mirrors are written by hand, and a field one of them
//! forgets, or sets from the wrong field, comes back different here.

use super::{ActiveSetRecord, CommandRecord, FrameRecord, PoseRecord, SensorRecord};
use frames::layout::{CType, HasLayout, StructLayout};
use frames::{ActiveSetFrame, MotorCommand, PoseFrame, PotentialFrame, SensorFrame};

/// Directions in use in the frames filled: fewer than the grid's maximum, so that a mirror
/// that kept the unused tail, or lost part of the used one, shows.
const DIRECTIONS: u32 = 16;

/// A `T` with every field but the reserved ones set to a value no other field has, and the
/// arrays of a frame with a direction count filled up to that count only, zero past it (the
/// record keeps the directions in use and gives back zeros past them).
fn filled<T: HasLayout + Copy>() -> T {
    // SAFETY: all zeros is a value of every frame (see below).
    let mut frame: T = unsafe { std::mem::zeroed() };
    let layout = T::layout();
    assert_eq!(layout.size, std::mem::size_of::<T>());
    // SAFETY: every frame is `#[repr(C)]`, `Copy` and pointer-free, and made only of integers,
    // doubles and arrays and structs of them (its layout says so), for which every bit pattern
    // is a value; the slice covers exactly the frame.
    let bytes =
        unsafe { std::slice::from_raw_parts_mut((&mut frame as *mut T).cast::<u8>(), layout.size) };
    let mut next = 1_u64;
    fill(&layout, 0, bytes, &mut next);
    frame
}

fn fill(layout: &StructLayout, base: usize, bytes: &mut [u8], next: &mut u64) {
    let has_directions = layout.fields.iter().any(|f| f.name == "direction_count");
    for field in &layout.fields {
        let at = base + field.offset;
        if field.name.starts_with("reserved") {
            continue;
        }
        if field.name == "direction_count" {
            bytes[at..at + 4].copy_from_slice(&DIRECTIONS.to_le_bytes());
            continue;
        }
        match &field.c_type {
            CType::Struct(inner) => fill(inner, at, bytes, next),
            CType::Array(element, len) => {
                let used = if has_directions {
                    DIRECTIONS as usize
                } else {
                    *len
                };
                for i in 0..used {
                    scalar(element, at + i * element.size(), bytes, next);
                }
            }
            other => scalar(other, at, bytes, next),
        }
    }
}

fn scalar(c_type: &CType, at: usize, bytes: &mut [u8], next: &mut u64) {
    let value = *next;
    *next += 1;
    match c_type.scalar().expect("a field of scalars") {
        CType::U8 => bytes[at] = (value % 250) as u8 + 1,
        CType::U32 => bytes[at..at + 4].copy_from_slice(&(value as u32).to_le_bytes()),
        CType::U64 => bytes[at..at + 8].copy_from_slice(&value.to_le_bytes()),
        CType::F64 => bytes[at..at + 8].copy_from_slice(&(value as f64 + 0.25).to_le_bytes()),
        other => unreachable!("{other:?} is no scalar"),
    }
}

/// The fields of `T` whose values differ between `a` and `b`, by the layout.
fn differences<T: HasLayout>(a: &T, b: &T) -> Vec<&'static str> {
    let layout = T::layout();
    // SAFETY: as in `filled`: a frame read as its bytes.
    let bytes = |t: &T| unsafe {
        std::slice::from_raw_parts((t as *const T).cast::<u8>(), layout.size).to_vec()
    };
    let (a, b) = (bytes(a), bytes(b));
    layout
        .fields
        .iter()
        .filter(|f| a[f.offset..f.offset + f.size] != b[f.offset..f.offset + f.size])
        .map(|f| f.name)
        .collect()
}

#[test]
fn a_module_frame_comes_back_from_its_record_with_every_field() {
    let frame = filled::<PotentialFrame>();
    let back = FrameRecord::from_frame(&frame, frame.header.tick).to_frame();
    assert_eq!(differences(&frame, &back), Vec::<&str>::new());
}

#[test]
fn a_command_comes_back_from_its_record_with_every_field() {
    let frame = filled::<MotorCommand>();
    let back = CommandRecord::from(&frame).to_frame();
    assert_eq!(differences(&frame, &back), Vec::<&str>::new());
}

#[test]
fn a_sensor_frame_comes_back_from_its_record_with_every_field() {
    let frame = filled::<SensorFrame>();
    let back = SensorRecord::from(&frame).to_frame();
    assert_eq!(differences(&frame, &back), Vec::<&str>::new());
}

#[test]
fn a_pose_comes_back_from_its_record_with_every_field() {
    let frame = filled::<PoseFrame>();
    let back = PoseRecord::from(&frame).to_frame();
    assert_eq!(differences(&frame, &back), Vec::<&str>::new());
}

#[test]
fn an_active_set_comes_back_from_its_record_with_every_field() {
    let frame = filled::<ActiveSetFrame>();
    let back = ActiveSetRecord::from(&frame).to_frame();
    assert_eq!(differences(&frame, &back), Vec::<&str>::new());
}

#[test]
fn a_field_the_record_drops_is_found() {
    // The check itself: a command whose record lost its turn rate differs in that field alone.
    let frame = filled::<MotorCommand>();
    let mut record = CommandRecord::from(&frame);
    record.omega_rad_s = 0.0;
    assert_eq!(differences(&frame, &record.to_frame()), ["omega_rad_s"]);
}
