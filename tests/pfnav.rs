//! The `pfnav` binary as the system tests spawn it: the same thin main over `pfnav::cli`.

use std::process::ExitCode;

fn main() -> ExitCode {
    pfnav::cli::main()
}
