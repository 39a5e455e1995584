//! Unit tests of Avoid (being rewritten for the current design).

use super::*;
