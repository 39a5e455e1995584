//! The `pfnav` command line: one module per subcommand in [`cli`], each parsing its arguments,
//! calling the library crates (map, mission, record, launch, experiment, bench) and printing or
//! writing what they return. It is the edge where errors become `anyhow` messages and exit codes;
//! it holds no algorithm or state machine of its own and starts or signals no process (`pfnav
//! restart` asks the run's supervisor, which restarts its own child), and the binary's `main` is
//! a thin shell over [`cli::main`].

pub mod cli;

/// The binaries' global allocator, which counts allocations for the roles' status reports (see
/// [`ipc::allocation_count`]): `main.rs` and the system tests' thin binary install it.
pub use ipc::CountingAllocator;
