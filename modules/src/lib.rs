//! Behaviour modules (work in progress).
