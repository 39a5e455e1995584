//! What the system tests see of processes, from `/proc`: the `pfnav node` processes of a run
//! (found by their parent, the run's supervisor, and their command line), and the children of
//! a process with their scheduler state (a zombie is `Z`, a stopped process `T`).

/// A running `pfnav node` process.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeProcess {
    /// Its pid.
    pub pid: i32,
    /// Its parent's pid (the supervisor's).
    pub ppid: i32,
    /// Its role.
    pub role: String,
    /// Its run.
    pub run_id: String,
}

/// The state letter and the parent of process `pid`, from `/proc/<pid>/stat` (the command name
/// in parentheses may hold spaces and parentheses: fields are counted after the last `)`).
pub fn stat(pid: i32) -> Option<(char, i32)> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = &text[text.rfind(')')? + 1..];
    let mut fields = after.split_whitespace();
    let state = fields.next()?.chars().next()?;
    let ppid = fields.next()?.parse().ok()?;
    Some((state, ppid))
}

/// When process `pid` started (field 22 of `/proc/<pid>/stat`, clock ticks after boot);
/// `None` when there is no such process. With its pid it names one process: pids are reused,
/// and fast here (`pid_max` is 32768 and the builds sharing the machine churn through them), so
/// a pid alone may name another process by the time a test looks again.
pub fn start_time(pid: i32) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = &text[text.rfind(')')? + 1..];
    after.split_whitespace().nth(19)?.parse().ok()
}

/// Whether the process that had `pid` and started at `start` ([`start_time`], taken while it
/// ran) has ended and been reaped: no process has that pid now, or another one does.
pub fn ended(pid: i32, start: Option<u64>) -> bool {
    start.is_none() || start_time(pid) != start
}

fn pids() -> Vec<i32> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.flatten()
        .filter_map(|e| e.file_name().to_string_lossy().parse::<i32>().ok())
        .collect()
}

/// Every child of `parent`, with its state letter.
pub fn children_of(parent: i32) -> Vec<(i32, char)> {
    pids()
        .into_iter()
        .filter_map(|pid| match stat(pid) {
            Some((state, ppid)) if ppid == parent => Some((pid, state)),
            _ => None,
        })
        .collect()
}

/// Every live (not zombie) `pfnav node ...` process, by its command line.
pub fn node_processes() -> Vec<NodeProcess> {
    let mut found: Vec<NodeProcess> = pids()
        .into_iter()
        .filter_map(|pid| {
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
            let args: Vec<String> = cmdline
                .split(|&b| b == 0)
                .map(|a| String::from_utf8_lossy(a).into_owned())
                .collect();
            let at = args.iter().position(|a| a == "node")?;
            let run_at = args.iter().position(|a| a == "--run-id")?;
            let role = args.get(at + 1)?.clone();
            let run_id = args.get(run_at + 1)?.clone();
            let (state, ppid) = stat(pid)?;
            (state != 'Z').then_some(NodeProcess {
                pid,
                ppid,
                role,
                run_id,
            })
        })
        .collect();
    found.sort_by_key(|n| n.pid);
    found
}

/// The node processes whose parent is `supervisor`.
pub fn nodes_of(supervisor: u32) -> Vec<NodeProcess> {
    node_processes()
        .into_iter()
        .filter(|n| n.ppid == supervisor as i32)
        .collect()
}
