//! The process run: the launch description ([`launch`]: which processes a run starts, where, how
//! the composer treats their late frames, when a dead or silent one restarts; the built-in one is
//! `runtime/launch/default.toml`; a description that is not safe by construction is refused), the
//! supervisor ([`supervisor`]) that starts, watches, switches and restarts them, its restart
//! policy ([`restart_policy`]: window, most restarts, backoff, as a pure type), the request to
//! a running supervisor to restart one of them ([`control`], for `pfnav restart`), and the
//! process roles ([`node`]) that `pfnav node <role>` runs, each a thin loop over the pure crates
//! and `ipc`, named once by [`role::Role`] for the launch file, the command line and the status
//! frames, and the generated modules of the Python kit ([`python`]). Only the supervisor starts or stops processes, and only it decides the active set;
//! the composer role's real-time loop does no allocation of its own, no lock, no blocking call
//! and no logging.

pub mod control;
pub mod introspect;
pub mod janitor;
pub mod launch;
pub mod logs;
pub mod node;
pub mod python;
pub mod restart_policy;
pub mod role;
pub mod runs;
pub mod status;
pub mod supervisor;
