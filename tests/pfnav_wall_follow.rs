//! `pfnav` with the example wall follower registered, as tests/plugins.rs spawns it: the same
//! thin main as examples/wall-follow/src/main.rs, built by this package so that `cargo test`
//! builds the binary it spawns.

use std::process::ExitCode;

fn main() -> ExitCode {
    pfnav::cli::main_with(wall_follow::registry())
}
