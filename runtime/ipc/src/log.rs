//! iceoryx2's own log, routed through `tracing`.
//!
//! The workspace builds iceoryx2 with its `tracing` feature: its default logger
//! (`iceoryx2-bb-loggers`) turns every message into a `tracing` event (target
//! `iceoryx2_bb_loggers::tracing`, the object that logged it in the field `origin`), so whatever
//! subscriber the process installs gets them. iceoryx2 first drops every message below its own
//! level (Info unless `IOX2_LOG_LEVEL` says otherwise), before formatting it: that level must
//! be lowered too, or `-v` and `RUST_LOG=iceoryx2=debug` would never see its debug messages.

use iceoryx2::prelude::LogLevel;
use tracing::level_filters::LevelFilter;

/// Sets iceoryx2's own level to `level`, the most verbose level the process's `tracing` filter
/// lets through (`LevelFilter::OFF` keeps only its fatal messages, which it cannot turn off), so
/// that iceoryx2 formats exactly the messages that may be written.
pub fn set_iceoryx2_log_level(level: LevelFilter) {
    iceoryx2::prelude::set_log_level(iceoryx2_level(level));
}

/// The iceoryx2 level that lets through what `level` lets through.
fn iceoryx2_level(level: LevelFilter) -> LogLevel {
    match level.into_level() {
        None => LogLevel::Fatal,
        Some(tracing::Level::ERROR) => LogLevel::Error,
        Some(tracing::Level::WARN) => LogLevel::Warn,
        Some(tracing::Level::INFO) => LogLevel::Info,
        Some(tracing::Level::DEBUG) => LogLevel::Debug,
        Some(tracing::Level::TRACE) => LogLevel::Trace,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_tracing_level_lets_the_same_iceoryx2_messages_through() {
        let cases = [
            (LevelFilter::OFF, LogLevel::Fatal),
            (LevelFilter::ERROR, LogLevel::Error),
            (LevelFilter::WARN, LogLevel::Warn),
            (LevelFilter::INFO, LogLevel::Info),
            (LevelFilter::DEBUG, LogLevel::Debug),
            (LevelFilter::TRACE, LogLevel::Trace),
        ];
        for (filter, expected) in cases {
            assert_eq!(iceoryx2_level(filter) as u8, expected as u8, "{filter}");
        }
    }
}
