//! `pfnav-wall-follow`: pfnav with the wall follower registered beside the built-in modules.
//!
//! ```text
//! cargo run -p pfnav-example-wall-follow -- run examples/wall-follow/wall-follow.toml --in-process
//! cargo run -p pfnav-example-wall-follow -- run examples/wall-follow/wall-follow.toml --lockstep
//! ```

use std::process::ExitCode;

fn main() -> ExitCode {
    pfnav_sdk::main_with(wall_follow::registry())
}
