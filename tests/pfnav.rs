//! The `pfnav` binary as the system tests spawn it: the same thin main over `mission::cli`.

use std::process::ExitCode;

fn main() -> ExitCode {
    mission::cli::main()
}
