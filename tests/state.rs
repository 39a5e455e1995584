//! The state directory of every run of a test binary (`PFNAV_STATE_DIR`: the runs' logs), so
//! that no test writes into the home directory; removed when the binary exits. Shared by the
//! test binaries (`system`, `introspect`).

/// The directory, made on first use.
pub fn state_dir() -> &'static std::path::Path {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        extern "C" fn remove() {
            let _ = std::fs::remove_dir_all(state_dir());
        }
        let binary = std::env::current_exe()
            .ok()
            .and_then(|exe| exe.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .unwrap_or_default();
        let dir = std::env::temp_dir().join(format!("pfnav-{binary}-state-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("creating the tests' state directory");
        // SAFETY: registers a plain function to run at exit; it only removes our directory.
        unsafe { libc::atexit(remove) };
        dir
    })
}
