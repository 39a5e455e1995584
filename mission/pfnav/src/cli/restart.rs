//! `pfnav restart MODULE`: hot-restarts one process of a running system, for example after
//! rebuilding it. It ends the process with SIGKILL; the run's supervisor notices, cleans its
//! shared-memory ports and starts the next generation, which gets the mission back from the
//! supervisor. The robot stays safe meanwhile (Avoid gone: no forward motion).

use anyhow::bail;
use std::process::ExitCode;

/// Arguments of `pfnav restart`.
#[derive(Debug, clap::Args)]
pub struct RestartArgs {
    /// The process to restart: avoid, compass, mapnavi or composer.
    pub process: String,
    /// The run it belongs to (as printed by `pfnav run`); needed when several runs are going.
    #[arg(long)]
    pub run_id: Option<String>,
}

/// A running `pfnav node` process.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeProcess {
    /// Its pid.
    pub pid: i32,
    /// Its role.
    pub role: String,
    /// Its run.
    pub run_id: String,
}

/// Every running `pfnav node ...` process, from /proc.
pub fn node_processes() -> Vec<NodeProcess> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let mut found = Vec::new();
    for entry in dir.flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let args: Vec<String> = cmdline
            .split(|&b| b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        if let Some(node) = parse_node_command(pid, &args) {
            found.push(node);
        }
    }
    found.sort_by_key(|n| n.pid);
    found
}

fn parse_node_command(pid: i32, args: &[String]) -> Option<NodeProcess> {
    let at = args.iter().position(|a| a == "node")?;
    let role = args.get(at + 1)?.clone();
    let run_at = args.iter().position(|a| a == "--run-id")?;
    Some(NodeProcess {
        pid,
        role,
        run_id: args.get(run_at + 1)?.clone(),
    })
}

/// Runs `pfnav restart`.
pub fn run(args: RestartArgs) -> anyhow::Result<ExitCode> {
    const RESTARTABLE: [&str; 4] = ["avoid", "compass", "mapnavi", "composer"];
    if !RESTARTABLE.contains(&args.process.as_str()) {
        bail!(
            "{:?} cannot be restarted: choose one of {} (the driver is the robot)",
            args.process,
            RESTARTABLE.join(", ")
        );
    }
    let matching: Vec<NodeProcess> = node_processes()
        .into_iter()
        .filter(|n| n.role == args.process)
        .filter(|n| args.run_id.as_ref().is_none_or(|id| &n.run_id == id))
        .collect();
    let runs: std::collections::BTreeSet<&str> =
        matching.iter().map(|n| n.run_id.as_str()).collect();
    match (matching.as_slice(), runs.len()) {
        ([], _) => bail!(
            "no running {} process found (is a run going?)",
            args.process
        ),
        (_, n) if n > 1 => bail!(
            "{n} runs have a {} process: name one with --run-id ({})",
            args.process,
            runs.into_iter().collect::<Vec<_>>().join(", ")
        ),
        (nodes, _) => {
            for node in nodes {
                // SAFETY: kill(2) on a pid read from /proc; at worst it names a process that
                // has just ended, and the call fails.
                if unsafe { libc::kill(node.pid, libc::SIGKILL) } != 0 {
                    bail!(
                        "could not end {} (pid {}): {}",
                        node.role,
                        node.pid,
                        std::io::Error::last_os_error()
                    );
                }
                println!(
                    "ended {} (pid {}) of run {}: its supervisor starts the next generation",
                    node.role, node.pid, node.run_id
                );
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_command_lines_are_recognised_and_others_are_not() {
        let args: Vec<String> = [
            "/x/pfnav", "node", "avoid", "--run-id", "12-ab", "--seed", "1",
        ]
        .map(String::from)
        .to_vec();
        assert_eq!(
            parse_node_command(7, &args),
            Some(NodeProcess {
                pid: 7,
                role: "avoid".into(),
                run_id: "12-ab".into()
            })
        );
        let other: Vec<String> = ["/bin/bash", "-c", "node"].map(String::from).to_vec();
        assert_eq!(parse_node_command(8, &other), None);
    }
}
