//! Resident memory per process of a run: the benchmark starts `pfnav run <scenario> --lockstep
//! --json` as a child (the supervisor) and, while it runs, samples `/proc/PID/status` of that
//! child and of its children (the driver, module and composer processes, recognised by their
//! command line `pfnav node <role> ...`) every [`SAMPLE_PERIOD`]. Each process's figure is its
//! largest VmRSS sampled, with the split of that sample (anonymous, file-backed, shared memory).
//!
//! VmRSS counts every page mapped and resident, shared ones included: the binary's text and the
//! run's iceoryx2 segments are counted in every process that maps them. RssAnon is each process's
//! own memory.

use anyhow::{Context as _, bail};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How often the processes are sampled.
pub const SAMPLE_PERIOD: Duration = Duration::from_millis(2);

/// How long the run may take before the section gives up.
pub const RUN_PATIENCE: Duration = Duration::from_secs(120);

/// The memory fields of one `/proc/PID/status`, in KiB.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryStatus {
    /// The parent's pid.
    pub ppid: u32,
    /// Resident set.
    pub vm_rss_kib: u64,
    /// Peak resident set so far.
    pub vm_hwm_kib: u64,
    /// Resident anonymous memory.
    pub rss_anon_kib: u64,
    /// Resident file mappings.
    pub rss_file_kib: u64,
    /// Resident shared memory (POSIX shm, tmpfs).
    pub rss_shmem_kib: u64,
}

/// Parses the fields of [`MemoryStatus`] from a `/proc/PID/status` text; `None` without `PPid`
/// or `VmRSS` (a kernel thread has no VmRSS).
pub fn parse_status(text: &str) -> Option<MemoryStatus> {
    let mut status = MemoryStatus::default();
    let (mut have_ppid, mut have_rss) = (false, false);
    for line in text.lines() {
        let Some((key, value)) = line.split_once(':') else {
            continue;
        };
        let number = || {
            value
                .split_whitespace()
                .next()
                .and_then(|n| n.parse::<u64>().ok())
        };
        match key {
            "PPid" => {
                status.ppid = number()? as u32;
                have_ppid = true;
            }
            "VmRSS" => {
                status.vm_rss_kib = number()?;
                have_rss = true;
            }
            "VmHWM" => status.vm_hwm_kib = number()?,
            "RssAnon" => status.rss_anon_kib = number()?,
            "RssFile" => status.rss_file_kib = number()?,
            "RssShmem" => status.rss_shmem_kib = number()?,
            _ => {}
        }
    }
    (have_ppid && have_rss).then_some(status)
}

/// The role of a `pfnav node <role> ...` command line (`/proc/PID/cmdline`: NUL-separated
/// arguments); `None` for any other command.
pub fn node_role(cmdline: &[u8]) -> Option<String> {
    let mut args = cmdline.split(|b| *b == 0);
    let _program = args.next()?;
    if args.next()? != b"node" {
        return None;
    }
    let role = std::str::from_utf8(args.next()?).ok()?;
    (!role.is_empty() && !role.starts_with('-')).then(|| role.to_owned())
}

/// One process's largest sample.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProcessMemory {
    /// `supervisor`, or the node role.
    pub name: String,
    /// Its pid.
    pub pid: u32,
    /// The sample with the largest VmRSS.
    pub peak: MemoryStatus,
    /// Samples taken of it.
    pub samples: u64,
}

/// What the RSS section measured.
#[derive(Clone, Debug, PartialEq)]
pub struct RssRun {
    /// The scenario run.
    pub scenario: String,
    /// The run's processes, by name.
    pub processes: Vec<ProcessMemory>,
    /// Sampling rounds over the run.
    pub rounds: u64,
}

impl RssRun {
    /// Process name → largest VmRSS, in KiB.
    pub fn vm_rss_kib(&self) -> BTreeMap<String, u64> {
        self.processes
            .iter()
            .map(|p| (p.name.clone(), p.peak.vm_rss_kib))
            .collect()
    }
}

/// Keeps `status` for process `pid` called `name` if its VmRSS is the largest seen.
pub fn keep_peak(
    seen: &mut BTreeMap<u32, ProcessMemory>,
    pid: u32,
    name: &str,
    status: MemoryStatus,
) {
    let entry = seen.entry(pid).or_insert_with(|| ProcessMemory {
        name: name.to_owned(),
        pid,
        peak: status,
        samples: 0,
    });
    entry.samples += 1;
    if status.vm_rss_kib > entry.peak.vm_rss_kib {
        entry.peak = status;
    }
}

fn read_status(pid: u32) -> Option<MemoryStatus> {
    parse_status(&std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?)
}

/// One sampling round: the supervisor `root` and every process whose parent it is.
fn sample_round(root: u32, seen: &mut BTreeMap<u32, ProcessMemory>) {
    if let Some(status) = read_status(root) {
        keep_peak(seen, root, "supervisor", status);
    }
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return;
    };
    for entry in entries.flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<u32>().ok())
        else {
            continue;
        };
        let Some(status) = read_status(pid).filter(|s| s.ppid == root) else {
            continue;
        };
        let Some(role) = std::fs::read(format!("/proc/{pid}/cmdline"))
            .ok()
            .and_then(|c| node_role(&c))
        else {
            continue;
        };
        keep_peak(seen, pid, &role, status);
    }
}

/// Runs `program run <scenario_spec> --lockstep --json` and samples its processes until it ends.
pub fn measure(program: &Path, scenario_spec: &str) -> anyhow::Result<RssRun> {
    let mut child = Command::new(program)
        .args(["run", scenario_spec, "--lockstep", "--json"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .context("starting pfnav run --lockstep")?;
    let root = child.id();
    let deadline = Instant::now() + RUN_PATIENCE;
    let mut seen = BTreeMap::new();
    let mut rounds = 0;
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            bail!("the run did not end within {RUN_PATIENCE:?}");
        }
        sample_round(root, &mut seen);
        rounds += 1;
        std::thread::sleep(SAMPLE_PERIOD);
    };
    // Exit 1 (goal not reached) is a finished run too; 2 is an error.
    if status.code().is_none_or(|code| code > 1) {
        bail!("pfnav run --lockstep ended with {status}");
    }
    let mut processes: Vec<ProcessMemory> = seen.into_values().collect();
    disambiguate(&mut processes);
    Ok(RssRun {
        scenario: scenario_spec.to_owned(),
        processes,
        rounds,
    })
}

/// Names used by two processes (a restarted role) get their pid appended.
fn disambiguate(processes: &mut [ProcessMemory]) {
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for p in processes.iter() {
        *counts.entry(p.name.clone()).or_default() += 1;
    }
    for p in processes.iter_mut() {
        if counts[&p.name] > 1 {
            p.name = format!("{}-{}", p.name, p.pid);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STATUS: &str = "Name:\tpfnav\nUmask:\t0022\nState:\tS (sleeping)\nPid:\t4242\n\
                          PPid:\t4200\nVmPeak:\t  300000 kB\nVmHWM:\t    9000 kB\n\
                          VmRSS:\t    8500 kB\nRssAnon:\t    2100 kB\nRssFile:\t    5400 kB\n\
                          RssShmem:\t    1000 kB\nThreads:\t1\n";

    #[test]
    fn the_memory_fields_of_proc_status_are_read_in_kib() {
        assert_eq!(
            parse_status(STATUS),
            Some(MemoryStatus {
                ppid: 4200,
                vm_rss_kib: 8500,
                vm_hwm_kib: 9000,
                rss_anon_kib: 2100,
                rss_file_kib: 5400,
                rss_shmem_kib: 1000,
            })
        );
    }

    #[test]
    fn a_kernel_thread_without_vmrss_has_no_memory_status() {
        assert_eq!(
            parse_status("Name:\tkthreadd\nPPid:\t0\nThreads:\t1\n"),
            None
        );
    }

    #[test]
    fn only_pfnav_node_command_lines_have_a_role() {
        let cases: &[(&[u8], Option<&str>)] = &[
            (b"/x/pfnav\0node\0avoid\0--run-id\0r\0", Some("avoid")),
            (b"pfnav\0node\0composer\0", Some("composer")),
            (b"pfnav\0run\0corridor\0", None),
            (b"pfnav\0node\0--run-id\0r\0", None),
            (b"pfnav\0", None),
            (b"", None),
        ];
        for (cmdline, role) in cases {
            assert_eq!(node_role(cmdline).as_deref(), *role, "{cmdline:?}");
        }
    }

    #[test]
    fn the_peak_sample_of_each_process_is_kept_and_every_sample_counted() {
        let mut seen = BTreeMap::new();
        let at = |vm_rss_kib| MemoryStatus {
            vm_rss_kib,
            ..MemoryStatus::default()
        };
        keep_peak(&mut seen, 7, "driver", at(100));
        keep_peak(&mut seen, 7, "driver", at(300));
        keep_peak(&mut seen, 7, "driver", at(200));
        keep_peak(&mut seen, 8, "avoid", at(50));
        assert_eq!(seen[&7].peak.vm_rss_kib, 300);
        assert_eq!(seen[&7].samples, 3);
        let run = RssRun {
            scenario: "corridor".to_owned(),
            processes: seen.into_values().collect(),
            rounds: 3,
        };
        let rss = run.vm_rss_kib();
        assert_eq!(rss["driver"], 300);
        assert_eq!(rss["avoid"], 50);
    }

    #[test]
    fn a_name_used_twice_gets_its_pid() {
        let process = |name: &str, pid| ProcessMemory {
            name: name.to_owned(),
            pid,
            peak: MemoryStatus::default(),
            samples: 1,
        };
        let mut processes = vec![
            process("avoid", 1),
            process("avoid", 2),
            process("driver", 3),
        ];
        disambiguate(&mut processes);
        let names: Vec<&str> = processes.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["avoid-1", "avoid-2", "driver"]);
    }
}
