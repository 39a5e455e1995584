//! The user's private iceoryx2 root directory: where iceoryx2 keeps a run's node, service and
//! event files and (with [`crate::PrivateIpc`]) the run's management segment.
//!
//! iceoryx2's default root, `/tmp/iceoryx2`, is one directory for every user of the machine: the
//! first user to run creates it (0750) and from then on no other user can run at all (node
//! creation fails with an unexplained `InternalError`). pfnav gives every user a root of their
//! own ([`private_root`]):
//!
//! - `$XDG_RUNTIME_DIR/iceoryx2` when `XDG_RUNTIME_DIR` is an absolute directory that belongs to
//!   this process's effective uid and that neither its group nor others can write (what
//!   systemd-logind makes, 0700);
//! - else `/dev/shm/iceoryx2-<uid>`: a tmpfs, like the runtime directory. iceoryx2 writes and
//!   `fsync`s a file for every node, service and port it makes (about 200 per run), which costs
//!   nothing on a tmpfs and 1-9 ms each on a disk busy with other work: with the root in `/tmp`
//!   (a disk here) a run of `small` took 1.0-1.4 s with the machine's builds going, 0.34-0.39
//!   s with the root on a tmpfs. Runs made by earlier versions in `/tmp/iceoryx2-<uid>` are
//!   still cleaned up ([`private_roots`]).
//!
//! Before every node creation, [`ensure_private_dir`] makes the root (and its `nodes` and
//! `services` directories) 0700 if it is missing, and refuses it unless it is a real directory
//! (not a symbolic link) of this uid that neither its group nor others can write. A directory of
//! ours that others can merely read or enter is made 0700. In `/dev/shm` (sticky, like `/tmp`) nobody else can
//! rename or remove our directory once it is checked, so the check cannot be raced; a directory
//! somebody else made first under our name is refused with its owner and mode, never used.
//!
//! Every process of a run chooses the same root: the supervisor's children inherit its
//! environment and its uid. Cleanup looks in every root this user may have used
//! ([`private_roots`]).

use iceoryx2::config::Config;
use iceoryx2::prelude::SemanticString;
use std::ffi::CStr;
use std::fs::{DirBuilder, OpenOptions, Permissions};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{DirBuilderExt, FileTypeExt, MetadataExt, OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

/// Where per-user roots go when `XDG_RUNTIME_DIR` is not usable: a tmpfs (see the module
/// documentation for why not `/tmp`).
pub const FALLBACK_PARENT: &str = "/dev/shm";

/// Where earlier versions put the per-user roots: still cleaned up.
pub const LEGACY_FALLBACK_PARENT: &str = "/tmp";

/// The root's name inside `XDG_RUNTIME_DIR`.
pub const ROOT_IN_RUNTIME_DIR: &str = "iceoryx2";

/// Longest root path accepted, in bytes. Each event listener of a run is a Unix datagram socket
/// named `<root>/<prefix><listener id>.event`, and a socket's path is at most 107 bytes
/// (`sun_path`, 108 with its NUL): the prefix of a run is at most 31 bytes (`pfnav.`, a pid of up
/// to 7 digits, `-`, 16 hex digits, `.`), a listener id up to 39 (a u128 in decimal), the suffix
/// 6, the slash 1; 30 bytes are left for the root. A longer root let some listeners be made and
/// others not, by the length of their random ids (`ResourceCreationFailed`).
pub(crate) const MAX_ROOT_LEN: usize = 30;

/// This process's effective uid: the owner of every file it creates.
pub fn effective_uid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// This process's private iceoryx2 root: [`root_for`] this process's `XDG_RUNTIME_DIR` and
/// effective uid. Chooses only; [`ensure_private_dir`] makes and checks it.
pub fn private_root() -> PathBuf {
    let runtime_dir = std::env::var_os("XDG_RUNTIME_DIR");
    root_for(runtime_dir.as_deref().map(Path::new), effective_uid())
}

/// The private root of user `uid` given `XDG_RUNTIME_DIR` = `runtime_dir`:
/// `<runtime_dir>/iceoryx2` when `runtime_dir` is an absolute directory owned by `uid` that
/// neither its group nor others can write (and short enough for iceoryx2's paths), else
/// [`fallback_root`].
pub fn root_for(runtime_dir: Option<&Path>, uid: u32) -> PathBuf {
    match runtime_dir {
        Some(dir) if is_users_runtime_dir(dir, uid) => dir.join(ROOT_IN_RUNTIME_DIR),
        _ => fallback_root(uid),
    }
}

/// `/dev/shm/iceoryx2-<uid>`: the private root of user `uid` without a usable
/// `XDG_RUNTIME_DIR`.
pub fn fallback_root(uid: u32) -> PathBuf {
    Path::new(FALLBACK_PARENT).join(format!("iceoryx2-{uid}"))
}

/// `/tmp/iceoryx2-<uid>`: where earlier versions put [`fallback_root`].
pub fn legacy_fallback_root(uid: u32) -> PathBuf {
    Path::new(LEGACY_FALLBACK_PARENT).join(format!("iceoryx2-{uid}"))
}

/// Every root where runs of this process's user may have files: [`private_root`], then
/// [`fallback_root`] when that is another one (a run started from a shell without
/// `XDG_RUNTIME_DIR`, such as under sudo, used it), then [`legacy_fallback_root`] (runs of
/// earlier versions).
pub fn private_roots() -> Vec<PathBuf> {
    let mut roots = vec![private_root()];
    for root in [
        fallback_root(effective_uid()),
        legacy_fallback_root(effective_uid()),
    ] {
        if !roots.contains(&root) {
            roots.push(root);
        }
    }
    roots
}

fn is_users_runtime_dir(dir: &Path, uid: u32) -> bool {
    let root = dir.join(ROOT_IN_RUNTIME_DIR);
    dir.is_absolute()
        && root.as_os_str().len() <= MAX_ROOT_LEN
        && iceoryx2::prelude::Path::new(root.as_os_str().as_bytes()).is_ok()
        && std::fs::metadata(dir)
            .is_ok_and(|meta| meta.is_dir() && meta.uid() == uid && meta.mode() & 0o022 == 0)
}

/// Makes `path` a private directory of user `uid`, or says why it cannot be one.
///
/// Creates it 0700 when it is missing (its parent must exist). Refuses it when it is not a
/// directory (a symbolic link is refused, never followed), belongs to another uid, or is
/// writable by its group or others. Otherwise sets its mode to 0700 when it is anything else
/// (a directory of ours that others could read or enter). Checks and changes the directory
/// through one file descriptor, so what is checked is what is changed.
pub fn ensure_private_dir(path: &Path, uid: u32) -> Result<(), PrivateRootError> {
    let io = |action, source| PrivateRootError::Io {
        action,
        path: path.to_path_buf(),
        source,
    };
    match DirBuilder::new().mode(0o700).create(path) {
        Ok(()) => {}
        Err(error) if error.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(source) => return Err(io("create", source)),
    }
    let dir = match OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_DIRECTORY | libc::O_NOFOLLOW)
        .open(path)
    {
        Ok(dir) => dir,
        Err(error) if matches!(error.raw_os_error(), Some(libc::ELOOP | libc::ENOTDIR)) => {
            return Err(not_a_directory(path).unwrap_or_else(|source| io("open", source)));
        }
        Err(source) => return Err(io("open", source)),
    };
    let meta = dir.metadata().map_err(|source| io("open", source))?;
    let mode = meta.mode() & 0o7777;
    if meta.uid() != uid {
        return Err(PrivateRootError::Foreign {
            path: path.to_path_buf(),
            owner: meta.uid(),
            mode,
            uid,
        });
    }
    if mode & 0o022 != 0 {
        return Err(PrivateRootError::OpenToOthers {
            path: path.to_path_buf(),
            owner: meta.uid(),
            mode,
        });
    }
    if mode != 0o700 {
        dir.set_permissions(Permissions::from_mode(0o700))
            .map_err(|source| io("make private", source))?;
    }
    Ok(())
}

fn not_a_directory(path: &Path) -> std::io::Result<PrivateRootError> {
    let meta = std::fs::symlink_metadata(path)?;
    let file_type = meta.file_type();
    let kind = if file_type.is_symlink() {
        "symbolic link"
    } else if file_type.is_file() {
        "regular file"
    } else if file_type.is_socket() {
        "socket"
    } else if file_type.is_fifo() {
        "FIFO"
    } else {
        "device"
    };
    Ok(PrivateRootError::NotADirectory {
        path: path.to_path_buf(),
        kind,
        owner: meta.uid(),
        mode: meta.mode() & 0o7777,
    })
}

/// The root directory of `config`.
pub(crate) fn root_of(config: &Config) -> PathBuf {
    PathBuf::from(config.global.root_path().to_string())
}

/// Makes the root of `config` and its `services` and `nodes` directories private directories
/// of this process's user (see [`ensure_private_dir`]). iceoryx2 skips directories that exist,
/// so it never makes these 0750 itself.
pub(crate) fn prepare(config: &Config) -> Result<(), PrivateRootError> {
    let uid = effective_uid();
    ensure_private_dir(&root_of(config), uid)?;
    ensure_private_dir(Path::new(&config.global.service_dir().to_string()), uid)?;
    ensure_private_dir(Path::new(&config.global.node_dir().to_string()), uid)
}

/// Takes the group and other permission bits off what iceoryx2 has just made for the node
/// `node_id` of `config`'s run: the run's management segment (which iceoryx2 always makes 0666,
/// see [`crate::PrivateIpc`]) and the node's directory `nodes/<node id>` (made 0750). Both lie
/// inside the private root, which no one else can enter, so this is for the mode bits to say
/// what is true rather than a protection of its own. Failures are logged, not returned: the
/// root's mode already protects the files.
pub(crate) fn tighten_after_node_creation(config: &Config, node_id: u128) {
    let root = root_of(config);
    let prefix = config.global.prefix.as_bytes();
    let suffix = config.global.node.global_mgmt_suffix.as_bytes();
    if let Ok(entries) = std::fs::read_dir(&root) {
        for entry in entries.flatten() {
            let name = entry.file_name();
            let name = name.as_bytes();
            if name.starts_with(prefix) && name.ends_with(suffix) {
                remove_group_and_other_bits(&entry.path());
            }
        }
    }
    let node_dir = PathBuf::from(config.global.node_dir().to_string()).join(node_id.to_string());
    remove_group_and_other_bits(&node_dir);
}

fn remove_group_and_other_bits(path: &Path) {
    let result = std::fs::symlink_metadata(path).and_then(|meta| {
        let mode = meta.mode() & 0o7777;
        if mode & 0o077 == 0 || meta.file_type().is_symlink() {
            return Ok(());
        }
        std::fs::set_permissions(path, Permissions::from_mode(mode & 0o700))
    });
    match result {
        Ok(()) => {}
        // Removed meanwhile (a node that ended at once): nothing to tighten.
        Err(error) if error.kind() == std::io::ErrorKind::NotFound => {}
        Err(error) => {
            tracing::warn!(path = %path.display(), %error, "cannot make an iceoryx2 file private")
        }
    }
}

/// Why the user's private iceoryx2 root directory (see [`crate::private_root`]) cannot be used.
///
/// Every message names the directory, its owner and its mode, and what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum PrivateRootError {
    /// The directory belongs to another user: its files are not ours to share or to remove.
    #[error(
        "refusing the iceoryx2 root directory {path}: it belongs to {}, mode {mode:04o}, but \
         pfnav runs as {}; remove it (as its owner or root) or set XDG_RUNTIME_DIR to a \
         directory of your own",
        user_label(*owner),
        user_label(*uid)
    )]
    Foreign {
        /// The directory.
        path: std::path::PathBuf,
        /// Its owner's uid.
        owner: u32,
        /// Its permission bits.
        mode: u32,
        /// The effective uid of this process.
        uid: u32,
    },
    /// The directory is writable by its group or by everyone: others may have planted files in
    /// it.
    #[error(
        "refusing the iceoryx2 root directory {path}: it is writable by {} (owner {}, mode \
         {mode:04o}); remove it or make it private (chmod 700) if you trust what is in it",
        if *mode & 0o002 != 0 { "everyone" } else { "its group" },
        user_label(*owner)
    )]
    OpenToOthers {
        /// The directory.
        path: std::path::PathBuf,
        /// Its owner's uid.
        owner: u32,
        /// Its permission bits.
        mode: u32,
    },
    /// Something other than a directory (a symbolic link, a file) stands at the path.
    #[error(
        "refusing the iceoryx2 root directory {path}: it is not a directory but a {kind} \
         (owner {}, mode {mode:04o}); remove it",
        user_label(*owner)
    )]
    NotADirectory {
        /// The path.
        path: std::path::PathBuf,
        /// What stands there: "symbolic link", "regular file", ...
        kind: &'static str,
        /// Its owner's uid.
        owner: u32,
        /// Its permission bits.
        mode: u32,
    },
    /// The directory could not be created, opened or made private.
    #[error("cannot {action} the iceoryx2 root directory {path}: {source}")]
    Io {
        /// What was being done: "create", "open", "make private".
        action: &'static str,
        /// The directory.
        path: std::path::PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// `uid 0 (root)`, or `uid 1234` when the user database has no name for it.
fn user_label(uid: u32) -> String {
    match user_name(uid) {
        Some(name) => format!("uid {uid} ({name})"),
        None => format!("uid {uid}"),
    }
}

/// The user database's name of `uid`, for error messages.
fn user_name(uid: u32) -> Option<String> {
    let mut buffer = vec![0 as libc::c_char; 1024];
    loop {
        // SAFETY: all-zero is a valid passwd (null pointers, zero ids); getpwuid_r fills it.
        let mut entry: libc::passwd = unsafe { std::mem::zeroed() };
        let mut found: *mut libc::passwd = std::ptr::null_mut();
        // SAFETY: every pointer is valid for the call and `buffer.len()` is the buffer's size;
        // getpwuid_r writes only into `entry`, `buffer` and `found`.
        let status = unsafe {
            libc::getpwuid_r(
                uid,
                &mut entry,
                buffer.as_mut_ptr(),
                buffer.len(),
                &mut found,
            )
        };
        if status == libc::ERANGE && buffer.len() < 1 << 16 {
            buffer.resize(buffer.len() * 2, 0);
            continue;
        }
        if status != 0 || found.is_null() || entry.pw_name.is_null() {
            return None;
        }
        // SAFETY: on success pw_name points to a NUL-terminated string inside `buffer`, which
        // outlives this borrow.
        let name = unsafe { CStr::from_ptr(entry.pw_name) };
        return Some(name.to_string_lossy().into_owned());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;

    /// A fresh directory of this test process to build cases in, removed on drop. Short
    /// (`/tmp/pr<n>` and six random characters), so that a root inside it is within
    /// [`MAX_ROOT_LEN`].
    fn scratch(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("pr{}", &name[..1]))
            .rand_bytes(6)
            .tempdir()
            .unwrap()
    }

    fn mode_of(path: &Path) -> u32 {
        std::fs::symlink_metadata(path).unwrap().mode() & 0o7777
    }

    fn chmod(path: &Path, mode: u32) {
        std::fs::set_permissions(path, Permissions::from_mode(mode)).unwrap();
    }

    #[test]
    fn a_missing_root_is_made_0700() {
        let scratch = scratch("missing");
        let root = scratch.path().join("iceoryx2");
        ensure_private_dir(&root, effective_uid()).unwrap();
        assert_eq!(mode_of(&root), 0o700);
        // Made again: nothing changes, nothing fails.
        ensure_private_dir(&root, effective_uid()).unwrap();
        assert_eq!(mode_of(&root), 0o700);
    }

    #[test]
    fn a_root_of_ours_that_others_can_read_is_made_0700() {
        let scratch = scratch("readable");
        for mode in [0o755, 0o750, 0o711, 0o2700] {
            chmod(scratch.path(), mode);
            ensure_private_dir(scratch.path(), effective_uid()).unwrap();
            assert_eq!(mode_of(scratch.path()), 0o700, "from {mode:o}");
        }
    }

    #[test]
    fn a_world_or_group_writable_root_is_refused_with_path_owner_and_mode() {
        let scratch = scratch("writable");
        for (mode, who) in [
            (0o777, "everyone"),
            (0o1777, "everyone"),
            (0o770, "its group"),
        ] {
            chmod(scratch.path(), mode);
            let error = ensure_private_dir(scratch.path(), effective_uid()).unwrap_err();
            assert!(
                matches!(error, PrivateRootError::OpenToOthers { mode: m, .. } if m == mode),
                "{error:?}"
            );
            let message = error.to_string();
            assert!(
                message.contains(&scratch.path().display().to_string()),
                "{message}"
            );
            assert!(message.contains(&format!("{mode:04o}")), "{message}");
            assert!(
                message.contains(&format!("uid {}", effective_uid())),
                "{message}"
            );
            assert!(message.contains(who), "{message}");
            // Refused, not repaired: the mode is left as it was.
            assert_eq!(mode_of(scratch.path()), mode);
        }
    }

    #[test]
    fn someone_elses_root_is_refused_with_path_owner_and_mode() {
        let scratch = scratch("foreign");
        chmod(scratch.path(), 0o700);
        let me = effective_uid();
        // The directory is ours; to the check it is foreign when we claim to be another uid
        // (the system test makes a real one: root's root as seen by nobody).
        let other = if me == 0 { 65534 } else { me + 1 };
        let error = ensure_private_dir(scratch.path(), other).unwrap_err();
        match &error {
            PrivateRootError::Foreign {
                path,
                owner,
                mode,
                uid,
            } => {
                assert_eq!(
                    (path, *owner, *mode, *uid),
                    (&scratch.path().to_path_buf(), me, 0o700, other)
                );
            }
            other => panic!("{other:?}"),
        }
        let message = error.to_string();
        assert!(
            message.contains(&scratch.path().display().to_string()),
            "{message}"
        );
        assert!(
            message.contains(&format!("belongs to uid {me}")),
            "{message}"
        );
        assert!(message.contains("mode 0700"), "{message}");
        assert!(
            message.contains(&format!("runs as uid {other}")),
            "{message}"
        );
        if me == 0 {
            // The user database names root.
            assert!(message.contains("uid 0 (root)"), "{message}");
        }
    }

    #[test]
    fn a_symbolic_link_or_a_file_is_refused_never_followed() {
        let scratch = scratch("link");
        let target = scratch.path().join("target");
        std::fs::create_dir(&target).unwrap();
        chmod(&target, 0o755);
        let link = scratch.path().join("iceoryx2");
        symlink(&target, &link).unwrap();
        let error = ensure_private_dir(&link, effective_uid()).unwrap_err();
        assert!(
            matches!(
                error,
                PrivateRootError::NotADirectory {
                    kind: "symbolic link",
                    ..
                }
            ),
            "{error:?}"
        );
        assert!(error.to_string().contains("symbolic link"), "{error}");
        // The link's target was not touched.
        assert_eq!(mode_of(&target), 0o755);

        let file = scratch.path().join("file");
        std::fs::write(&file, b"").unwrap();
        let error = ensure_private_dir(&file, effective_uid()).unwrap_err();
        assert!(
            matches!(
                error,
                PrivateRootError::NotADirectory {
                    kind: "regular file",
                    ..
                }
            ),
            "{error:?}"
        );
    }

    #[test]
    fn the_root_is_in_the_runtime_dir_only_when_that_is_the_users_own() {
        let me = effective_uid();
        let scratch = scratch("xdg");
        chmod(scratch.path(), 0o700);
        assert_eq!(
            root_for(Some(scratch.path()), me),
            scratch.path().join("iceoryx2"),
            "the user's own 0700 runtime dir"
        );
        assert_eq!(root_for(None, me), fallback_root(me), "unset");
        assert_eq!(
            fallback_root(me),
            PathBuf::from(format!("/dev/shm/iceoryx2-{me}"))
        );
        let other = if me == 0 { 65534 } else { me + 1 };
        assert_eq!(
            root_for(Some(scratch.path()), other),
            fallback_root(other),
            "someone else's runtime dir"
        );
        assert_eq!(
            root_for(Some(Path::new("relative/dir")), me),
            fallback_root(me),
            "a relative path"
        );
        assert_eq!(
            root_for(Some(&scratch.path().join("missing")), me),
            fallback_root(me),
            "a missing directory"
        );
        chmod(scratch.path(), 0o777);
        assert_eq!(
            root_for(Some(scratch.path()), me),
            fallback_root(me),
            "a world-writable runtime dir"
        );
        chmod(scratch.path(), 0o700);
        let long = scratch.path().join("x".repeat(MAX_ROOT_LEN));
        std::fs::create_dir(&long).unwrap();
        assert_eq!(root_for(Some(&long), me), fallback_root(me), "too long");
    }

    #[test]
    fn the_fallback_root_is_among_the_places_cleanup_looks() {
        let roots = private_roots();
        assert_eq!(roots[0], private_root());
        assert!(roots.contains(&fallback_root(effective_uid())));
        assert!(roots.contains(&legacy_fallback_root(effective_uid())));
    }
}
