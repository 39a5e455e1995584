//! The machine a benchmark ran on: CPUs, CPU model, kernel, and the load average at the start and
//! the end of the run (other work on the machine shows there, and it moves every figure).

use serde::Serialize;

/// What the benchmark knows of its machine.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Machine {
    /// CPUs available to the benchmark.
    pub cpus: usize,
    /// `model name` of the first CPU in `/proc/cpuinfo`.
    pub model: Option<String>,
    /// The kernel release (`/proc/sys/kernel/osrelease`).
    pub kernel: Option<String>,
    /// 1, 5 and 15 minute load averages when the benchmark began.
    pub load_at_start: Option<[f64; 3]>,
    /// The same when it ended.
    pub load_at_end: Option<[f64; 3]>,
}

/// The first `model name` of a `/proc/cpuinfo` text.
pub fn parse_model(cpuinfo: &str) -> Option<String> {
    cpuinfo.lines().find_map(|line| {
        let (key, value) = line.split_once(':')?;
        (key.trim() == "model name").then(|| value.trim().to_owned())
    })
}

/// The three load averages of a `/proc/loadavg` text.
pub fn parse_loadavg(text: &str) -> Option<[f64; 3]> {
    let mut fields = text.split_whitespace().map(str::parse::<f64>);
    let mut next = || fields.next()?.ok();
    Some([next()?, next()?, next()?])
}

/// The load averages now.
pub fn load_now() -> Option<[f64; 3]> {
    parse_loadavg(&std::fs::read_to_string("/proc/loadavg").ok()?)
}

impl Machine {
    /// Reads the machine now (the load as `load_at_start`).
    pub fn now() -> Self {
        let read = |path: &str| std::fs::read_to_string(path).ok();
        Self {
            cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
            model: read("/proc/cpuinfo").as_deref().and_then(parse_model),
            kernel: read("/proc/sys/kernel/osrelease").map(|k| k.trim().to_owned()),
            load_at_start: load_now(),
            load_at_end: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_model_name_is_the_model() {
        let cpuinfo = "processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) \
                       Processor\n\nprocessor\t: 1\nmodel name\t: Other\n";
        assert_eq!(
            parse_model(cpuinfo).as_deref(),
            Some("Intel(R) Xeon(R) Processor")
        );
        assert_eq!(parse_model("processor\t: 0\n"), None);
    }

    #[test]
    fn load_averages_are_the_first_three_fields() {
        assert_eq!(
            parse_loadavg("2.02 2.10 1.56 2/143 22607\n"),
            Some([2.02, 2.10, 1.56])
        );
        assert_eq!(parse_loadavg("2.02 x 1.56"), None);
        assert_eq!(parse_loadavg(""), None);
    }

    #[test]
    fn this_machine_has_cpus_and_a_load() {
        let machine = Machine::now();
        assert!(machine.cpus >= 1);
        assert!(machine.load_at_start.is_some());
    }
}
