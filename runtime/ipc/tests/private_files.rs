//! Every file and directory a run makes is its user's alone: files 0600 or 0400, directories
//! 0700, the root directory the user's own, nothing world-writable in `/dev/shm`.

mod common;

use common::{potential, remove_and_check};
use frames::{ModuleId, PotentialFrame};
use ipc::{IpcNode, RunId, TypedTopic, topics};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

const AVOID: TypedTopic<PotentialFrame> = topics::potential(ModuleId::AVOID);

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// `(owner, permission bits, is a directory)` of `path`, without following links.
fn stat(path: &Path) -> (u32, u32, bool) {
    let meta = std::fs::symlink_metadata(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    (meta.uid(), meta.mode() & 0o7777, meta.is_dir())
}

/// Asserts that `path` is this user's and that neither group nor others have any permission
/// on it: 0700 for a directory, 0600 or 0400 for anything else.
fn assert_private(path: &Path) {
    let (owner, mode, is_dir) = stat(path);
    assert_eq!(owner, euid(), "{path:?} belongs to uid {owner}");
    if is_dir {
        assert_eq!(mode, 0o700, "directory {path:?} has mode {mode:04o}");
    } else {
        assert!(
            mode == 0o600 || mode == 0o400,
            "file {path:?} has mode {mode:04o}"
        );
    }
}

/// Every directory between `root` (included) and `file` (excluded).
fn dirs_between(root: &Path, file: &Path) -> Vec<PathBuf> {
    file.ancestors()
        .skip(1)
        .take_while(|dir| dir.starts_with(root))
        .map(Path::to_path_buf)
        .collect()
}

#[test]
fn every_file_and_directory_of_a_run_is_private_to_its_user() {
    let run = RunId::fresh();
    let root = ipc::private_root();
    {
        let first = IpcNode::create(&run, "first").unwrap();
        let publisher = first.publisher::<PotentialFrame>(AVOID).unwrap();
        let waiter = first.waiter(&[AVOID.topic()]).unwrap();
        // A second node of the run opens the management segment the first one made.
        let second = IpcNode::create(&run, "second").unwrap();
        let subscriber = second.subscriber::<PotentialFrame>(AVOID).unwrap();
        publisher.publish(&potential(1)).unwrap();
        assert_eq!(subscriber.latest().map(|f| f.header.tick), Some(1));
        drop(waiter);

        for dir in [root.clone(), root.join("nodes"), root.join("services")] {
            assert_private(&dir);
        }
        let files = ipc::run_files(&run);
        // The private root itself lies in /dev/shm when the user has no runtime directory
        // (`ipc::fallback_root`): its files are the root's, not iceoryx2's segments beside it.
        let in_root = files.iter().filter(|f| f.starts_with(&root)).count();
        let in_shm = files
            .iter()
            .filter(|f| f.starts_with(ipc::SHM_DIR) && !f.starts_with(&root))
            .count();
        assert!(in_shm >= 4 && in_root >= 8, "{files:#?}");
        assert_eq!(in_shm + in_root, files.len(), "{files:#?}");
        for file in &files {
            assert_private(file);
            for dir in dirs_between(&root, file) {
                assert_private(&dir);
            }
        }
        // The management segment (0666 in /dev/shm with iceoryx2's own ipc service) lies in the
        // private root, 0600.
        let mgmt: Vec<&PathBuf> = files
            .iter()
            .filter(|f| f.to_string_lossy().ends_with(".global_mgmt"))
            .collect();
        assert_eq!(mgmt.len(), 1, "{files:#?}");
        assert_eq!(mgmt[0].parent(), Some(root.as_path()));
        assert_eq!(stat(mgmt[0]).1, 0o600);
    }
    // What outlives the nodes is private too, until it is removed.
    for file in ipc::run_files(&run) {
        assert_private(&file);
    }
    remove_and_check(&run);
}

#[test]
fn cleanup_lists_only_this_users_runs() {
    let run = RunId::fresh();
    {
        let _node = IpcNode::create(&run, "listed").unwrap();
        assert!(ipc::runs_with_files().contains(&run));
    }
    remove_and_check(&run);
    assert!(!ipc::runs_with_files().contains(&run));
    // A /dev/shm file of another user under a run prefix is not this user's run: as root, make
    // one for nobody and see that it is neither listed nor removed.
    if euid() == 0 {
        let foreign = RunId::fresh();
        let path =
            Path::new(ipc::SHM_DIR).join(format!("{}x.data", ipc::resource_prefix(&foreign)));
        std::fs::write(&path, b"").unwrap();
        std::os::unix::fs::chown(&path, Some(65534), Some(65534)).unwrap();
        let listed = ipc::runs_with_files().contains(&foreign);
        let removed = ipc::remove_run_resources(&foreign);
        let still_there = path.exists();
        std::fs::remove_file(&path).unwrap();
        assert!(!listed, "another user's file was listed as a run of ours");
        assert_eq!(removed.unwrap().files, 0);
        assert!(still_there, "cleanup removed another user's file");
    }
}
