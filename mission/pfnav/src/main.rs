//! `pfnav`: the supervisor binary and command-line interface. A thin `main` over `pfnav::cli`.

use std::process::ExitCode;

/// Every process of a run is this binary: each role reports the allocations its loop makes from
/// this count (`ipc::allocation_count`, in its status frames), and `pfnav bench` prints them.
#[global_allocator]
static GLOBAL: pfnav::CountingAllocator = pfnav::CountingAllocator;

fn main() -> ExitCode {
    pfnav::cli::main()
}
