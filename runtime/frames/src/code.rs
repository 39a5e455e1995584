//! Enums stored in frames as a `u8` code: one list gives the enum, its code, the enum of a code
//! and every variant, so that a variant cannot be added to one and forgotten in another.

/// Declares a `Copy` enum whose variants are stored in frames as the `u8` codes written beside
/// them, with `code()`, `from_code()` (`None` for a code of no variant) and `ALL` (every
/// variant, in the order written):
///
/// ```
/// frames::code_enum! {
///     /// A light.
///     pub enum Light {
///         /// Stop.
///         Red = 1,
///         /// Go.
///         Green = 2,
///     }
/// }
/// assert_eq!(Light::Green.code(), 2);
/// assert_eq!(Light::from_code(1), Some(Light::Red));
/// assert_eq!(Light::from_code(0), None);
/// assert_eq!(Light::ALL, [Light::Red, Light::Green]);
/// ```
#[macro_export]
macro_rules! code_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $( $(#[$variant_meta:meta])* $variant:ident = $code:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        $vis enum $name {
            $( $(#[$variant_meta])* $variant ),+
        }

        impl $name {
            /// Every variant, in the order of the declaration.
            pub const ALL: [Self; [$($code),+].len()] = [$(Self::$variant),+];

            /// The code stored in frames.
            pub const fn code(self) -> u8 {
                match self {
                    $(Self::$variant => $code),+
                }
            }

            /// The variant of a frame's code; `None` for a code of no variant.
            pub const fn from_code(code: u8) -> Option<Self> {
                match code {
                    $($code => Some(Self::$variant),)+
                    _ => None,
                }
            }
        }
    };
}

#[cfg(test)]
mod tests {
    code_enum! {
        /// Codes with a gap, not starting at 0.
        enum Sparse {
            /// One.
            One = 1,
            /// Five.
            Five = 5,
            /// Two.
            Two = 2,
        }
    }

    #[test]
    fn every_variant_round_trips_through_its_code_and_other_codes_are_none() {
        for variant in Sparse::ALL {
            assert_eq!(Sparse::from_code(variant.code()), Some(variant));
        }
        assert_eq!(Sparse::ALL, [Sparse::One, Sparse::Five, Sparse::Two]);
        let known: Vec<u8> = Sparse::ALL.iter().map(|v| v.code()).collect();
        for code in 0..=u8::MAX {
            assert_eq!(
                Sparse::from_code(code).is_some(),
                known.contains(&code),
                "{code}"
            );
        }
    }
}
