//! The C layout of every frame, written once: `c_struct!` declares a `#[repr(C)]` struct
//! and its [`StructLayout`] (every field's name, offset, size and C type) from the one field
//! list, so a mirror in another language made from the layouts (`pfnav gen python`: the ctypes
//! frames of the Python kit) cannot miss a field or misplace one.

/// How a value is stored in C: what a foreign mirror (Python's ctypes) declares it as.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CType {
    /// `uint8_t`.
    U8,
    /// `uint32_t`.
    U32,
    /// `uint64_t`.
    U64,
    /// `double`.
    F64,
    /// A `#[repr(C)]` newtype over one value, by its Rust name (`ModuleId` over `u8`): stored as
    /// that value.
    Newtype(&'static str, Box<CType>),
    /// A `#[repr(C)]` struct declared by `c_struct!`.
    Struct(Box<StructLayout>),
    /// `[T; N]`.
    Array(Box<CType>, usize),
}

impl CType {
    /// Its size in bytes, by C's rules.
    pub fn size(&self) -> usize {
        match self {
            Self::U8 => 1,
            Self::U32 => 4,
            Self::U64 | Self::F64 => 8,
            Self::Newtype(_, inner) => inner.size(),
            Self::Struct(layout) => layout.size,
            Self::Array(inner, len) => inner.size() * len,
        }
    }

    /// Its alignment in bytes, by C's rules (on the 64-bit targets pfnav runs on).
    pub fn align(&self) -> usize {
        match self {
            Self::U8 | Self::U32 | Self::U64 | Self::F64 => self.size(),
            Self::Newtype(_, inner) | Self::Array(inner, _) => inner.align(),
            Self::Struct(layout) => layout.align,
        }
    }

    /// The scalar at the bottom of this type: itself for a scalar, a newtype's or an array
    /// element's scalar, `None` for a struct.
    pub fn scalar(&self) -> Option<&CType> {
        match self {
            Self::U8 | Self::U32 | Self::U64 | Self::F64 => Some(self),
            Self::Newtype(_, inner) | Self::Array(inner, _) => inner.scalar(),
            Self::Struct(_) => None,
        }
    }
}

/// A type whose C form is known.
pub trait HasCType {
    /// How a value of it is stored.
    fn c_type() -> CType;
}

macro_rules! scalars {
    ($($t:ty => $c:ident),* $(,)?) => {
        $(impl HasCType for $t {
            fn c_type() -> CType {
                CType::$c
            }
        })*
    };
}

scalars!(u8 => U8, u32 => U32, u64 => U64, f64 => F64);

impl<T: HasCType, const N: usize> HasCType for [T; N] {
    fn c_type() -> CType {
        CType::Array(Box::new(T::c_type()), N)
    }
}

/// One field of a [`StructLayout`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldLayout {
    /// Its Rust name.
    pub name: &'static str,
    /// Bytes from the start of the struct (`offset_of!`).
    pub offset: usize,
    /// Its size in bytes (`size_of`).
    pub size: usize,
    /// How it is stored.
    pub c_type: CType,
    /// Its type as the Rust source writes it (`[f64; MAX_DIRECTIONS]`), for readable mirrors.
    pub rust_type: &'static str,
}

/// A `#[repr(C)]` struct's layout: every field in declaration order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StructLayout {
    /// The Rust name of the struct.
    pub name: &'static str,
    /// A frame's versioned type name (`pfnav.SensorFrame.v2`), which iceoryx2 compares; `None`
    /// for a struct only ever inside frames.
    pub type_name: Option<&'static str>,
    /// `size_of`.
    pub size: usize,
    /// `align_of`.
    pub align: usize,
    /// Every field, in declaration (and offset) order.
    pub fields: Vec<FieldLayout>,
}

/// A struct declared by `c_struct!`.
pub trait HasLayout: HasCType {
    /// Its layout, every field in declaration order.
    fn layout() -> StructLayout;
}

/// Declares a `#[repr(C)]` struct and its [`HasLayout`] from one field list. A frame begins
/// with `#[type_name("pfnav.XxxFrame.vN")]` before its docs (the macro hands it to
/// `ZeroCopySend`'s derive and to the layout). Every field is `pub`.
macro_rules! c_struct {
    (
        #[type_name($type_name:literal)]
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $crate::layout::c_struct!(@emit Some($type_name), [#[type_name($type_name)]]
            $(#[$meta])* pub struct $name { $( $(#[$field_meta])* pub $field: $ty ),* });
    };
    (
        @emit $type_name:expr, [$($extra:tt)*]
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty ),*
        }
    ) => {
        #[repr(C)]
        $(#[$meta])*
        $($extra)*
        pub struct $name {
            $( $(#[$field_meta])* pub $field: $ty, )*
        }

        impl $crate::layout::HasCType for $name {
            fn c_type() -> $crate::layout::CType {
                $crate::layout::CType::Struct(Box::new(
                    <Self as $crate::layout::HasLayout>::layout(),
                ))
            }
        }

        impl $crate::layout::HasLayout for $name {
            fn layout() -> $crate::layout::StructLayout {
                $crate::layout::StructLayout {
                    name: stringify!($name),
                    type_name: $type_name,
                    size: ::core::mem::size_of::<Self>(),
                    align: ::core::mem::align_of::<Self>(),
                    fields: vec![$(
                        $crate::layout::FieldLayout {
                            name: stringify!($field),
                            offset: ::core::mem::offset_of!(Self, $field),
                            size: ::core::mem::size_of::<$ty>(),
                            c_type: <$ty as $crate::layout::HasCType>::c_type(),
                            rust_type: stringify!($ty),
                        }
                    ),*],
                }
            }
        }
    };
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$field_meta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $crate::layout::c_struct!(@emit None, []
            $(#[$meta])* pub struct $name { $( $(#[$field_meta])* pub $field: $ty ),* });
    };
}

pub(crate) use c_struct;

#[cfg(test)]
mod tests {
    use super::*;
    use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

    /// Where C would put `layout`'s fields, given only their C types in order: each at its
    /// alignment after the one before, the whole padded to the largest alignment. Every
    /// difference from the Rust layout, one line each.
    fn c_layout_differences(layout: &StructLayout) -> Vec<String> {
        let mut out = Vec::new();
        let mut end = 0_usize;
        let mut align = 1_usize;
        for field in &layout.fields {
            let (size, field_align) = (field.c_type.size(), field.c_type.align());
            let offset = end.next_multiple_of(field_align);
            if (offset, size) != (field.offset, field.size) {
                out.push(format!(
                    "{}.{}: C puts {} bytes at {offset}, Rust {} at {}",
                    layout.name, field.name, size, field.size, field.offset
                ));
            }
            end = field.offset + field.size;
            align = align.max(field_align);
        }
        if (end.next_multiple_of(align), align) != (layout.size, layout.align) {
            out.push(format!(
                "{}: C gives size {} align {align}, Rust {} align {}",
                layout.name,
                end.next_multiple_of(align),
                layout.size,
                layout.align
            ));
        }
        out
    }

    #[test]
    fn every_layout_is_the_c_layout_of_its_fields_c_types() {
        let differences: Vec<String> = crate::layouts()
            .iter()
            .flat_map(c_layout_differences)
            .collect();
        assert!(differences.is_empty(), "{differences:#?}");
        // Nested structs come before the structs that hold them (a mirror can declare them in
        // this order), and each name once.
        let mut seen: Vec<&str> = Vec::new();
        for layout in crate::layouts() {
            for field in &layout.fields {
                let mut c_type = &field.c_type;
                while let CType::Array(inner, _) = c_type {
                    c_type = inner;
                }
                if let CType::Struct(inner) = c_type {
                    assert!(
                        seen.contains(&inner.name),
                        "{} before {}",
                        inner.name,
                        layout.name
                    );
                }
            }
            assert!(!seen.contains(&layout.name), "{} twice", layout.name);
            seen.push(layout.name);
        }
    }

    #[test]
    fn a_field_of_the_wrong_c_type_is_found() {
        let mut layout = crate::SensorFrame::layout();
        layout.fields[1].c_type = CType::U64;
        assert_eq!(
            c_layout_differences(&layout),
            ["SensorFrame.direction_count: C puts 8 bytes at 32, Rust 4 at 32"]
        );
        let mut layout = crate::RecordProgressFrame::layout();
        layout.fields.pop();
        assert_eq!(
            c_layout_differences(&layout),
            ["RecordProgressFrame: C gives size 32 align 8, Rust 40 align 8"]
        );
    }

    fn type_name_of<T: ZeroCopySend>() -> &'static str {
        // SAFETY: type_name only returns the static name the derive attached.
        unsafe { <T as ZeroCopySend>::type_name() }
    }

    #[test]
    fn a_layouts_type_name_is_the_one_iceoryx2_compares() {
        assert_eq!(
            crate::SensorFrame::layout().type_name,
            Some(type_name_of::<crate::SensorFrame>())
        );
        assert_eq!(
            crate::RecordProgressFrame::layout().type_name,
            Some(type_name_of::<crate::RecordProgressFrame>())
        );
        assert_eq!(crate::FrameHeader::layout().type_name, None);
        let frames = crate::layouts()
            .iter()
            .filter(|l| l.type_name.is_some())
            .count();
        assert_eq!(frames, crate::layouts().len() - 2);
    }
}
