//! Cross-process behaviour: a writer killed with SIGKILL and restarted, a waiting process ended
//! by SIGTERM or SIGINT, and the private root directory a process's environment gives it. The
//! test binary spawns itself as the child processes (the variable `PFNAV_IPC_TEST_CHILD` selects
//! the child's role), so it runs without libtest's harness.

mod common;

use common::{potential, remove_and_check};
use frames::{ModuleId, PotentialFrame};
use ipc::{IpcNode, RunId, Topic, TypedTopic, WaitOutcome, topics};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output};
use std::time::{Duration, Instant};

const AVOID: TypedTopic<PotentialFrame> = topics::potential(ModuleId::AVOID);
/// Where a waiting child announces it is ready.
const READY: TypedTopic<PotentialFrame> = topics::potential(ModuleId::COMPASS);
const ROLE: &str = "PFNAV_IPC_TEST_CHILD";
const RUN: &str = "PFNAV_IPC_TEST_RUN";
const GENERATION: &str = "PFNAV_IPC_TEST_GENERATION";
/// Exit code of a waiting child that saw a termination request.
const TERMINATED: i32 = 42;
const PATIENCE: Duration = Duration::from_secs(10);

fn main() {
    if let Ok(role) = std::env::var(ROLE) {
        let run = RunId::new(&std::env::var(RUN).unwrap()).unwrap();
        match role.as_str() {
            "publisher" => child_publisher(&run),
            "waiter" => child_waiter(&run),
            "node" => child_node(&run),
            other => panic!("unknown child role {other:?}"),
        }
        return;
    }
    // A hung case must not hang the test run; the children die with us (PR_SET_PDEATHSIG).
    std::thread::spawn(|| {
        std::thread::sleep(Duration::from_secs(120));
        eprintln!("cross_process: watchdog expired after 120 s");
        std::process::exit(3);
    });
    let cases: [(&str, fn()); 7] = [
        (
            "a_killed_writer_is_cleaned_up_and_its_restart_reaches_the_same_subscriber",
            a_killed_writer_is_cleaned_up_and_its_restart_reaches_the_same_subscriber,
        ),
        (
            "a_connection_left_half_made_by_a_killed_writer_stalls_no_dead_node_cleanup",
            a_connection_left_half_made_by_a_killed_writer_stalls_no_dead_node_cleanup,
        ),
        (
            "a_connection_left_half_made_by_a_killed_writer_stalls_no_run_cleanup",
            a_connection_left_half_made_by_a_killed_writer_stalls_no_run_cleanup,
        ),
        (
            "sigterm_and_sigint_end_a_process_blocked_in_a_waiter",
            sigterm_and_sigint_end_a_process_blocked_in_a_waiter,
        ),
        (
            "another_signal_does_not_end_a_waiter",
            another_signal_does_not_end_a_waiter,
        ),
        (
            "a_node_lives_in_the_users_own_runtime_dir",
            a_node_lives_in_the_users_own_runtime_dir,
        ),
        (
            "a_node_refuses_a_root_that_is_not_private",
            a_node_refuses_a_root_that_is_not_private,
        ),
    ];
    println!("\nrunning {} tests", cases.len());
    for (name, case) in cases {
        case();
        println!("test {name} ... ok");
    }
    println!("\ntest result: ok. {} passed\n", cases.len());
}

/// Publishes a frame of the given generation every 5 ms until killed (30 s at most).
fn child_publisher(run: &RunId) {
    ipc::set_parent_death_signal(libc::SIGKILL).unwrap();
    let generation: u32 = std::env::var(GENERATION).unwrap().parse().unwrap();
    let node = IpcNode::create(run, &format!("child-publisher-{generation}")).unwrap();
    let publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
    let mut timer = ipc::PeriodicTimer::new(5_000_000);
    for tick in 0..6000 {
        timer.wait();
        let mut frame = potential(tick);
        frame.header.generation = generation;
        publisher.publish(&frame).unwrap();
    }
}

/// Blocks in a waiter until termination is requested; exits with [`TERMINATED`] then.
fn child_waiter(run: &RunId) {
    ipc::set_parent_death_signal(libc::SIGKILL).unwrap();
    let node = IpcNode::create(run, "child-waiter").unwrap();
    let waiter = node.waiter(&[Topic::Command]).unwrap();
    // The first wait installs iceoryx2's signal handling: only announce readiness after it.
    assert_eq!(waiter.wait(Duration::ZERO).unwrap(), WaitOutcome::TimedOut);
    let ready = node.publisher::<PotentialFrame>(READY).unwrap();
    ready.publish(&potential(0)).unwrap();
    loop {
        match waiter.wait(Duration::from_secs(60)).unwrap() {
            WaitOutcome::Ready(_) => continue,
            WaitOutcome::TimedOut => std::process::exit(2),
            WaitOutcome::TerminationRequested => std::process::exit(TERMINATED),
        }
    }
}

/// Creates a node and publishes a frame in the private root its environment gives it. Prints
/// `root <path>` and one `file <mode> <path>` line per file of the run, then removes the run and
/// exits 0; or prints `refused: <error>` and exits 1.
fn child_node(run: &RunId) {
    ipc::set_parent_death_signal(libc::SIGKILL).unwrap();
    match IpcNode::create(run, "child-node") {
        Ok(node) => {
            let publisher = node.publisher::<PotentialFrame>(AVOID).unwrap();
            publisher.publish(&potential(1)).unwrap();
            println!("root {}", ipc::private_root().display());
            for file in ipc::run_files(run) {
                let mode = std::fs::symlink_metadata(&file).unwrap().mode() & 0o7777;
                println!("file {mode:o} {}", file.display());
            }
            drop(publisher);
            drop(node);
            remove_and_check(run);
        }
        Err(error) => {
            println!("refused: {error}");
            std::process::exit(1);
        }
    }
}

/// Kills the child on drop, so a failing case leaves no process behind.
struct ChildGuard(Child);

impl ChildGuard {
    fn spawn(role: &str, run: &RunId, generation: u32) -> Self {
        let child = Command::new(std::env::current_exe().unwrap())
            .env(ROLE, role)
            .env(RUN, run.as_str())
            .env(GENERATION, generation.to_string())
            .spawn()
            .unwrap();
        Self(child)
    }

    fn signal(&self, signal: i32) {
        // SAFETY: kill with a pid this process spawned and has not reaped yet.
        let result = unsafe { libc::kill(self.0.id() as libc::pid_t, signal) };
        assert_eq!(result, 0, "kill({}, {signal})", self.0.id());
    }

    fn wait_exit(&mut self, patience: Duration) -> ExitStatus {
        let deadline = Instant::now() + patience;
        loop {
            if let Some(status) = self.0.try_wait().unwrap() {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "child did not exit in {patience:?}"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    fn is_running(&mut self) -> bool {
        self.0.try_wait().unwrap().is_none()
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Waits until a frame satisfying `accept` arrives; returns it.
fn await_frame(
    waiter: &ipc::Waiter,
    subscriber: &ipc::Subscriber<PotentialFrame>,
    accept: impl Fn(&PotentialFrame) -> bool,
) -> PotentialFrame {
    let deadline = Instant::now() + PATIENCE;
    loop {
        if let Some(frame) = subscriber.latest().filter(|f| accept(f)) {
            return frame;
        }
        assert!(
            Instant::now() < deadline,
            "no matching frame in {PATIENCE:?}"
        );
        assert_ne!(
            waiter.wait(Duration::from_millis(200)).unwrap(),
            WaitOutcome::TerminationRequested
        );
    }
}

/// The node directories (named by node id, without the run prefix) holding files of `run`.
fn node_dirs(run: &RunId) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = ipc::run_files(run)
        .into_iter()
        .filter_map(|f| f.parent().map(PathBuf::from))
        .filter(|d| d.parent() == Some(ipc::private_root().join("nodes").as_path()))
        .collect();
    dirs.sort();
    dirs.dedup();
    dirs
}

fn a_killed_writer_is_cleaned_up_and_its_restart_reaches_the_same_subscriber() {
    let run = RunId::fresh();
    {
        let node = IpcNode::create(&run, "parent").unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        let waiter = node.waiter(&[AVOID.topic()]).unwrap();
        let dirs_before = node_dirs(&run);

        let mut first = ChildGuard::spawn("publisher", &run, 0);
        await_frame(&waiter, &subscriber, |f| f.header.generation == 0);
        let child_dirs: Vec<PathBuf> = node_dirs(&run)
            .into_iter()
            .filter(|d| !dirs_before.contains(d))
            .collect();
        assert_eq!(child_dirs.len(), 1, "{child_dirs:?}");

        first.signal(libc::SIGKILL);
        first.wait_exit(PATIENCE);
        // The reader notices nothing: no error, just no frames.
        assert_ne!(
            waiter.wait(Duration::from_millis(50)).unwrap(),
            WaitOutcome::TerminationRequested
        );
        subscriber.latest();
        assert_eq!(
            waiter.wait(Duration::from_millis(50)).unwrap(),
            WaitOutcome::TimedOut
        );
        assert_eq!(subscriber.latest(), None);

        assert_eq!(node.cleanup_dead_nodes(), 1);
        assert!(!child_dirs[0].exists(), "{:?} left behind", child_dirs[0]);

        let _second = ChildGuard::spawn("publisher", &run, 1);
        let frame = await_frame(&waiter, &subscriber, |f| f.header.generation == 1);
        assert_eq!(frame.module, ModuleId::AVOID);
        assert_eq!(subscriber.error_count(), 0, "{:?}", subscriber.last_error());
    }
    remove_and_check(&run);
}

/// A publisher child of `run` connected to `subscriber`, then killed as if it had died while
/// creating its connection to a second subscriber: beside its real connection file it leaves one
/// more, created (mode 0200) and never sized, the state a process killed between iceoryx2's
/// `shm_open` and `ftruncate` leaves. Returns that file.
fn kill_writer_mid_connection(
    run: &RunId,
    waiter: &ipc::Waiter,
    subscriber: &ipc::Subscriber<PotentialFrame>,
) -> PathBuf {
    let mut writer = ChildGuard::spawn("publisher", run, 0);
    await_frame(waiter, subscriber, |_| true);
    let connection = shm_files_of(run)
        .into_iter()
        .find(|name| name.ends_with(".connection"))
        .expect("the writer's connection file");
    // <prefix><sender port>_<receiver port>.connection: the same sender, another receiver.
    let (ports, suffix) = connection.split_at(connection.len() - ".connection".len());
    let (sender, receiver) = ports.rsplit_once('_').expect("sender_receiver");
    let receiver: u128 = receiver.parse().expect("a receiver port id");
    let half_made = Path::new(ipc::SHM_DIR).join(format!("{sender}_{}{suffix}", receiver + 1));
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o200)
        .open(&half_made)
        .unwrap();
    writer.signal(libc::SIGKILL);
    writer.wait_exit(PATIENCE);
    half_made
}

fn a_connection_left_half_made_by_a_killed_writer_stalls_no_dead_node_cleanup() {
    let run = RunId::fresh();
    {
        let node = IpcNode::create(&run, "parent").unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        let waiter = node.waiter(&[AVOID.topic()]).unwrap();
        let half_made = kill_writer_mid_connection(&run, &waiter, &subscriber);
        let started = Instant::now();
        assert_eq!(node.cleanup_dead_nodes(), 1);
        let took = started.elapsed();
        assert!(
            took < ipc::STALE_EMPTY_AGE + Duration::from_secs(2),
            "the dead node's cleanup took {took:?}"
        );
        assert!(!half_made.exists(), "{half_made:?} left behind");
        // The service goes on: the writer's next generation reaches the same subscriber.
        let _second = ChildGuard::spawn("publisher", &run, 1);
        await_frame(&waiter, &subscriber, |f| f.header.generation == 1);
    }
    remove_and_check(&run);
}

fn a_connection_left_half_made_by_a_killed_writer_stalls_no_run_cleanup() {
    let run = RunId::fresh();
    let half_made = {
        let node = IpcNode::create(&run, "parent").unwrap();
        let subscriber = node.subscriber::<PotentialFrame>(AVOID).unwrap();
        let waiter = node.waiter(&[AVOID.topic()]).unwrap();
        kill_writer_mid_connection(&run, &waiter, &subscriber)
    };
    let started = Instant::now();
    let removed = ipc::remove_run_resources(&run).unwrap();
    let took = started.elapsed();
    assert!(
        took < Duration::from_secs(1),
        "the run's cleanup took {took:?}"
    );
    assert_eq!(removed.dead_nodes, 1, "{removed:?}");
    assert!(!half_made.exists(), "{half_made:?} left behind");
    assert_eq!(ipc::run_files(&run), Vec::<PathBuf>::new());
}

fn blocked_waiter_child(run: &RunId) -> ChildGuard {
    let node = IpcNode::create(run, "parent").unwrap();
    let subscriber = node.subscriber::<PotentialFrame>(READY).unwrap();
    let waiter = node.waiter(&[READY.topic()]).unwrap();
    let child = ChildGuard::spawn("waiter", run, 0);
    await_frame(&waiter, &subscriber, |_| true);
    child
}

fn sigterm_and_sigint_end_a_process_blocked_in_a_waiter() {
    for signal in [libc::SIGTERM, libc::SIGINT] {
        let run = RunId::fresh();
        let mut child = blocked_waiter_child(&run);
        // Let it enter its long wait.
        std::thread::sleep(Duration::from_millis(50));
        child.signal(signal);
        let status = child.wait_exit(PATIENCE);
        assert_eq!(
            status.code(),
            Some(TERMINATED),
            "signal {signal}: {status:?}"
        );
        drop(child);
        remove_and_check(&run);
    }
}

fn another_signal_does_not_end_a_waiter() {
    let run = RunId::fresh();
    let mut child = blocked_waiter_child(&run);
    std::thread::sleep(Duration::from_millis(50));
    child.signal(libc::SIGUSR1);
    std::thread::sleep(Duration::from_millis(300));
    assert!(child.is_running(), "SIGUSR1 ended the waiter");
    child.signal(libc::SIGTERM);
    assert_eq!(child.wait_exit(PATIENCE).code(), Some(TERMINATED));
    drop(child);
    remove_and_check(&run);
}

/// A fresh 0700 directory to serve as a child's `XDG_RUNTIME_DIR`, removed on drop. Short, as a
/// user's runtime directory is: a root longer than 30 bytes is refused (its event sockets' paths
/// would pass the 108 bytes of `sun_path`).
fn runtime_dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("px{}", &name[..1]))
        .rand_bytes(6)
        .permissions(std::fs::Permissions::from_mode(0o700))
        .tempdir()
        .unwrap()
}

/// Runs the `node` role in run `run` with `XDG_RUNTIME_DIR` = `runtime_dir`.
fn node_child(run: &RunId, runtime_dir: &Path) -> Output {
    Command::new(std::env::current_exe().unwrap())
        .env(ROLE, "node")
        .env(RUN, run.as_str())
        .env("XDG_RUNTIME_DIR", runtime_dir)
        .output()
        .unwrap()
}

fn shm_files_of(run: &RunId) -> Vec<String> {
    let prefix = ipc::resource_prefix(run);
    std::fs::read_dir(ipc::SHM_DIR)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|name| name.starts_with(&prefix))
        .collect()
}

fn a_node_lives_in_the_users_own_runtime_dir() {
    let runtime_dir = runtime_dir("own");
    let root = runtime_dir.path().join("iceoryx2");
    let run = RunId::fresh();
    let output = node_child(&run, runtime_dir.path());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains(&format!("root {}", root.display())),
        "{stdout}"
    );
    let files: Vec<&str> = stdout.lines().filter(|l| l.starts_with("file ")).collect();
    assert!(files.len() >= 10, "{stdout}");
    for line in files {
        let mut parts = line.splitn(3, ' ').skip(1);
        let mode = u32::from_str_radix(parts.next().unwrap(), 8).unwrap();
        let path = Path::new(parts.next().unwrap());
        assert!(mode == 0o600 || mode == 0o400, "{line}");
        assert!(
            path.starts_with(ipc::SHM_DIR) || path.starts_with(&root),
            "{line}: outside /dev/shm and the runtime dir"
        );
    }
    let mode = std::fs::metadata(&root).unwrap().mode() & 0o7777;
    assert_eq!(mode, 0o700, "{root:?}");
    assert_eq!(shm_files_of(&run), Vec::<String>::new());
}

fn a_node_refuses_a_root_that_is_not_private() {
    let runtime_dir = runtime_dir("refused");
    let root = runtime_dir.path().join("iceoryx2");
    std::fs::create_dir(&root).unwrap();
    let refusal = |expected: &[&str]| {
        let run = RunId::fresh();
        let output = node_child(&run, runtime_dir.path());
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert_eq!(output.status.code(), Some(1), "{stdout}");
        assert!(stdout.starts_with("refused: "), "{stdout}");
        assert!(stdout.contains(&root.display().to_string()), "{stdout}");
        for part in expected {
            assert!(stdout.contains(part), "no {part:?} in {stdout}");
        }
        // Refused before iceoryx2 made anything.
        assert_eq!(shm_files_of(&run), Vec::<String>::new());
    };

    std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o777)).unwrap();
    refusal(&["writable by everyone", "mode 0777"]);
    assert_eq!(std::fs::read_dir(&root).unwrap().count(), 0);

    // SAFETY: geteuid has no preconditions and cannot fail.
    if unsafe { libc::geteuid() } == 0 {
        // A real foreign directory: nobody's, private to nobody.
        std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o700)).unwrap();
        std::os::unix::fs::chown(&root, Some(65534), Some(65534)).unwrap();
        refusal(&["belongs to uid 65534", "mode 0700", "runs as uid 0 (root)"]);
    } else {
        // Without root no foreign directory can be made (the unit tests check the rule with
        // another uid); a symbolic link to a directory of ours is refused all the same.
        std::fs::remove_dir(&root).unwrap();
        let target = runtime_dir.path().join("elsewhere");
        std::fs::create_dir(&target).unwrap();
        std::os::unix::fs::symlink(&target, &root).unwrap();
        refusal(&["symbolic link"]);
    }
}
