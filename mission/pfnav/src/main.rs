//! `pfnav`: the supervisor binary and command-line interface. A thin `main` over `pfnav::cli`.

use std::process::ExitCode;

fn main() -> ExitCode {
    pfnav::cli::main()
}
