//! The `pfnav` binary as the system tests spawn it: the same thin main over `pfnav::cli`, with
//! the same counting global allocator (the roles' loops report their allocations from it).

use std::process::ExitCode;

#[global_allocator]
static GLOBAL: pfnav::CountingAllocator = pfnav::CountingAllocator;

fn main() -> ExitCode {
    pfnav::cli::main()
}
