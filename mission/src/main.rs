//! `pfnav`: the supervisor binary and command-line interface. A thin `main` over `mission::cli`.

use std::process::ExitCode;

fn main() -> ExitCode {
    mission::cli::main()
}
