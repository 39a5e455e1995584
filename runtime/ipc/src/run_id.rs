//! The run id: the name every process of one run shares, and the key that keeps concurrent runs
//! (and parallel tests) apart in iceoryx2's shared resources.

use std::fmt;
use std::str::FromStr;
use std::sync::atomic::{AtomicU64, Ordering};

/// Longest run id accepted, in bytes. Service names and file prefixes must stay well inside
/// iceoryx2's 255-byte limits.
pub const MAX_RUN_ID_LEN: usize = 40;

/// Why a string is not a valid [`RunId`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RunIdError {
    /// The string is empty.
    #[error("run id is empty")]
    Empty,
    /// The string is longer than [`MAX_RUN_ID_LEN`] bytes.
    #[error("run id is {0} bytes long, at most {MAX_RUN_ID_LEN} are allowed")]
    TooLong(usize),
    /// The string holds a character outside `[A-Za-z0-9_-]`.
    #[error("run id holds {0:?}, only [A-Za-z0-9_-] is allowed")]
    InvalidCharacter(char),
}

/// A validated run id: 1 to [`MAX_RUN_ID_LEN`] characters of `[A-Za-z0-9_-]`.
///
/// The alphabet keeps it safe inside service names (`/` separates segments) and file names
/// (`.` ends it in the resource prefix, see [`crate::resource_prefix`]).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RunId(String);

impl RunId {
    /// Validates `id`.
    pub fn new(id: &str) -> Result<Self, RunIdError> {
        if id.is_empty() {
            return Err(RunIdError::Empty);
        }
        if id.len() > MAX_RUN_ID_LEN {
            return Err(RunIdError::TooLong(id.len()));
        }
        if let Some(bad) = id
            .chars()
            .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
        {
            return Err(RunIdError::InvalidCharacter(bad));
        }
        Ok(Self(id.to_owned()))
    }

    /// The run id for a process `pid` starting at `nanos` (any clock, in ns): `<pid>-<nanos hex>`.
    /// Pure; two calls with the same arguments give the same id.
    pub fn generate(pid: u32, nanos: u64) -> Self {
        // At most 10 + 1 + 16 = 27 characters of the allowed alphabet.
        Self(format!("{pid}-{nanos:x}"))
    }

    /// A run id that no other call in any process on this machine returns: this process's pid and
    /// the realtime clock in ns, made strictly increasing within the process.
    pub fn fresh() -> Self {
        static LAST_NANOS: AtomicU64 = AtomicU64::new(0);
        let now = crate::rt::realtime_ns();
        let mut previous = LAST_NANOS.load(Ordering::Relaxed);
        let nanos = loop {
            let candidate = now.max(previous + 1);
            match LAST_NANOS.compare_exchange_weak(
                previous,
                candidate,
                Ordering::Relaxed,
                Ordering::Relaxed,
            ) {
                Ok(_) => break candidate,
                Err(actual) => previous = actual,
            }
        };
        Self::generate(std::process::id(), nanos)
    }

    /// The id as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for RunId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl FromStr for RunId {
    type Err = RunIdError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::new(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn run_id_rejects_what_would_break_names_or_files() {
        let cases: &[(&str, Result<(), RunIdError>)] = &[
            ("r1", Ok(())),
            ("A-b_9", Ok(())),
            ("", Err(RunIdError::Empty)),
            ("a/b", Err(RunIdError::InvalidCharacter('/'))),
            ("a.b", Err(RunIdError::InvalidCharacter('.'))),
            ("a b", Err(RunIdError::InvalidCharacter(' '))),
            ("é", Err(RunIdError::InvalidCharacter('é'))),
            (&"x".repeat(40), Ok(())),
            (&"x".repeat(41), Err(RunIdError::TooLong(41))),
        ];
        for (input, expected) in cases {
            assert_eq!(RunId::new(input).map(|_| ()), *expected, "input {input:?}");
        }
    }

    #[test]
    fn fresh_run_ids_are_distinct_within_a_process() {
        let ids: std::collections::HashSet<RunId> = (0..1000).map(|_| RunId::fresh()).collect();
        assert_eq!(ids.len(), 1000);
    }

    proptest! {
        #[test]
        fn generated_run_ids_are_always_valid(pid: u32, nanos: u64) {
            let id = RunId::generate(pid, nanos);
            prop_assert_eq!(RunId::new(id.as_str()), Ok(id.clone()));
        }

        #[test]
        fn generated_run_ids_differ_when_their_inputs_differ(
            a: (u32, u64), b: (u32, u64)
        ) {
            prop_assume!(a != b);
            prop_assert_ne!(RunId::generate(a.0, a.1), RunId::generate(b.0, b.1));
        }
    }
}
