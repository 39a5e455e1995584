//! The files a command writes: never one of the files it reads, and each written whole or not at
//! all.
//!
//! [`refuse_inputs`] compares every output with every input of the command by what they are on
//! disk (device and inode, links followed), not by their paths, so that a hard link, a symbolic
//! link or another spelling of an input (`./x`, `dir/../x`) is refused as the input itself,
//! before the command does anything. An output that does not exist yet cannot be an input.
//!
//! [`Output`] writes a file into a temporary file beside it (the same directory, so the same
//! file system) and renames that over the destination once it is complete and synced: a command
//! that fails, or is killed, half way leaves the old file whole. The rename keeps the old file's
//! permissions (a new file gets the usual `0666` less the umask) and follows a symbolic link to
//! its target, so the link stays a link. What is not a regular file (`/dev/null`, `/dev/stdout`,
//! a FIFO) is written in place: it has no old contents to keep, and a rename would replace the
//! device or pipe itself.
//!
//! [`OutputDir`] does the same for a directory of files (a ROS 2 bag): written into a temporary
//! directory beside it and renamed into place once whole; it refuses a destination that is a
//! directory with files in it rather than replace or merge into it.

use anyhow::{Context, bail};
use std::fs::File;
use std::io::Write;
use std::os::unix::fs::{MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};

/// What a file is on disk: its device and inode, links followed; `None` when it does not exist
/// (or cannot be looked at: then it cannot be shown to be an input either).
fn identity(path: &Path) -> Option<(u64, u64)> {
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// Where a file that may not exist yet would be: its directory resolved (links and `..`
/// followed) and its name; the path as given when its directory cannot be resolved.
fn destination(path: &Path) -> PathBuf {
    let (Some(name), Some(dir)) = (path.file_name(), path.parent()) else {
        return path.to_owned();
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    std::fs::canonicalize(dir).map_or_else(|_| path.to_owned(), |dir| dir.join(name))
}

/// Whether two outputs would write the same file. Two outputs may share what is not a regular
/// file: `--svg /dev/null --trace /dev/null` throws both away.
fn same_output(a: &Path, b: &Path) -> bool {
    match (identity(a), identity(b)) {
        (Some(id), Some(other)) => id == other && std::fs::metadata(a).is_ok_and(|m| m.is_file()),
        _ => destination(a) == destination(b),
    }
}

/// Refuses, before anything is written, an output that is the same file as an input of the
/// command, or two outputs that are one file. `inputs` are (what it is, path): `("the record",
/// rec.pfrec)`; `outputs` are (option, path): `("--mcap", out.mcap)`. `action` says what is
/// refused: `export`, `run`, ...
pub fn refuse_inputs(
    action: &str,
    inputs: &[(&str, &Path)],
    outputs: &[(&str, &Path)],
) -> anyhow::Result<()> {
    for (i, &(flag, output)) in outputs.iter().enumerate() {
        if let Some(file) = identity(output) {
            for &(what, input) in inputs {
                if identity(input) == Some(file) {
                    bail!(
                        "refusing to {action}: {flag} {} is the same file as {what} {}, which \
                         it reads: give {flag} another file",
                        output.display(),
                        input.display()
                    );
                }
            }
        }
        for &(other_flag, other) in &outputs[..i] {
            if same_output(output, other) {
                bail!(
                    "refusing to {action}: {other_flag} {} and {flag} {} are the same file: give \
                     each its own",
                    other.display(),
                    output.display()
                );
            }
        }
    }
    Ok(())
}

/// The files a scenario spec reads: none for a built-in, else the scenario file and the drawing
/// file it names (`drawing_file`, relative to it), as far as they can be told without loading
/// it (the loader refuses what is wrong with them).
pub fn scenario_files(spec: &str) -> Vec<PathBuf> {
    if map::scenario::find_builtin(spec).is_some() {
        return Vec::new();
    }
    let path = Path::new(spec);
    let mut files = vec![path.to_owned()];
    let readable = std::fs::metadata(path)
        .is_ok_and(|m| m.is_file() && m.len() <= map::bounds::MAX_FILE_BYTES);
    let drawing_file = readable
        .then(|| std::fs::read_to_string(path).ok())
        .flatten()
        .and_then(|text| text.parse::<toml::Table>().ok())
        .and_then(|table| match table.get("drawing_file") {
            Some(toml::Value::String(file)) => Some(file.clone()),
            _ => None,
        });
    if let Some(file) = drawing_file {
        files.push(path.parent().unwrap_or(Path::new("")).join(file));
    }
    files
}

/// A file being written: into a temporary file beside its destination, renamed over it by
/// [`Self::commit`]; dropped without a commit, the temporary file is removed and the
/// destination is as it was. (A process killed before the commit leaves the temporary file,
/// `.NAME.XXXXXX.partial` beside the destination.)
#[derive(Debug)]
pub struct Output {
    /// The path as given, for messages.
    path: PathBuf,
    /// The file the rename replaces: the path, or a symbolic link's target.
    target: PathBuf,
    /// `None` when the destination is written in place (not a regular file).
    temp: Option<tempfile::NamedTempFile>,
}

impl Output {
    /// Starts writing the file at `path`.
    pub fn create(path: &Path) -> anyhow::Result<Self> {
        let existing = std::fs::metadata(path).ok();
        if existing.as_ref().is_some_and(|m| !m.is_file()) {
            return Ok(Self {
                path: path.to_owned(),
                target: path.to_owned(),
                temp: None,
            });
        }
        // A link (or a chain of them) to an existing file: replace its target, keep the link.
        let target = match existing {
            Some(_) => std::fs::canonicalize(path)
                .with_context(|| format!("resolving {}", path.display()))?,
            None => path.to_owned(),
        };
        let name = target
            .file_name()
            .with_context(|| format!("{} names no file", path.display()))?;
        let dir = match target.parent() {
            Some(dir) if !dir.as_os_str().is_empty() => dir,
            _ => Path::new("."),
        };
        let old_mode = existing.map(|m| m.permissions().mode() & 0o7777);
        let temp = tempfile::Builder::new()
            .prefix(&format!(".{}.", name.to_string_lossy()))
            .suffix(".partial")
            // A new file's mode, as open(2) makes it: 0666 less the umask (an old file's is set
            // below).
            .permissions(std::fs::Permissions::from_mode(if old_mode.is_some() {
                0o600
            } else {
                0o666
            }))
            .tempfile_in(dir)
            .with_context(|| {
                format!(
                    "creating a file in {} to write {}",
                    dir.display(),
                    path.display()
                )
            })?;
        if let Some(mode) = old_mode {
            // The old file's permissions exactly, whatever the umask.
            temp.as_file()
                .set_permissions(std::fs::Permissions::from_mode(mode))
                .with_context(|| format!("creating {}", path.display()))?;
        }
        Ok(Self {
            path: path.to_owned(),
            target,
            temp: Some(temp),
        })
    }

    /// The path to write to: the temporary file, or the destination when it is written in
    /// place. For a writer that opens its file by name (the record's).
    pub fn write_path(&self) -> &Path {
        self.temp.as_ref().map_or(&self.path, |temp| temp.path())
    }

    /// A handle on the file to write.
    pub fn file(&self) -> anyhow::Result<File> {
        match &self.temp {
            Some(temp) => temp.as_file().try_clone(),
            None => File::create(&self.path),
        }
        .with_context(|| format!("creating {}", self.path.display()))
    }

    /// Puts the file written in place of the destination: synced, then renamed over it.
    pub fn commit(self) -> anyhow::Result<()> {
        let Some(temp) = self.temp else {
            return Ok(());
        };
        let writing = || format!("writing {}", self.path.display());
        temp.as_file().sync_all().with_context(writing)?;
        temp.persist(&self.target)
            .map_err(|error| error.error)
            .with_context(writing)?;
        // The rename itself, on disk (best effort: not every file system syncs a directory).
        if let Some(dir) = self.target.parent()
            && let Ok(dir) = File::open(if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            })
        {
            let _ = dir.sync_all();
        }
        Ok(())
    }
}

/// Writes `bytes` to the file at `path`, whole or not at all (see [`Output`]).
pub fn write(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let output = Output::create(path)?;
    output
        .file()?
        .write_all(bytes)
        .with_context(|| format!("writing {}", path.display()))?;
    output.commit()
}

/// A directory being written (a ROS 2 bag): into a temporary directory beside it, renamed into
/// its place by [`Self::commit`]; dropped without a commit, the temporary directory and what it
/// holds are removed and nothing is at the destination. The destination must not exist or be an
/// empty directory: a directory with files in it is refused, never merged into or replaced.
#[derive(Debug)]
pub struct OutputDir {
    /// The path as given, for messages.
    path: PathBuf,
    /// The directory the rename makes: the path, or the existing empty directory it names.
    target: PathBuf,
    temp: tempfile::TempDir,
}

impl OutputDir {
    /// Starts writing the directory at `path`; `flag` (`--rosbag2`) names it in a refusal.
    pub fn create(flag: &str, path: &Path) -> anyhow::Result<Self> {
        let existing = std::fs::metadata(path).ok();
        let mut old_mode = None;
        if let Some(metadata) = &existing {
            if !metadata.is_dir() {
                bail!(
                    "refusing to export: {flag} {} exists and is not a directory: give a new \
                     directory",
                    path.display()
                );
            }
            let mut entries = std::fs::read_dir(path)
                .with_context(|| format!("reading directory {}", path.display()))?;
            if entries.next().is_some() {
                bail!(
                    "refusing to export: {flag} {} exists and is not empty: give a new or an \
                     empty directory",
                    path.display()
                );
            }
            old_mode = Some(metadata.permissions().mode() & 0o7777);
        }
        // An existing (empty) directory: the rename replaces what the path resolves to.
        let target = match existing {
            Some(_) => std::fs::canonicalize(path)
                .with_context(|| format!("resolving {}", path.display()))?,
            None => path.to_owned(),
        };
        let name = target
            .file_name()
            .with_context(|| format!("{} names no directory", path.display()))?;
        let dir = match target.parent() {
            Some(dir) if !dir.as_os_str().is_empty() => dir,
            _ => Path::new("."),
        };
        let temp = tempfile::Builder::new()
            .prefix(&format!(".{}.", name.to_string_lossy()))
            .suffix(".partial")
            // A new directory's mode, as mkdir(2) makes it: 0777 less the umask.
            .permissions(std::fs::Permissions::from_mode(0o777))
            .tempdir_in(dir)
            .with_context(|| {
                format!(
                    "creating a directory in {} to write {}",
                    dir.display(),
                    path.display()
                )
            })?;
        if let Some(mode) = old_mode {
            std::fs::set_permissions(temp.path(), std::fs::Permissions::from_mode(mode))
                .with_context(|| format!("creating {}", path.display()))?;
        }
        Ok(Self {
            path: path.to_owned(),
            target,
            temp,
        })
    }

    /// The directory's name (the last part of its path, an existing one's resolved).
    pub fn name(&self) -> String {
        self.target
            .file_name()
            .map_or_else(String::new, |name| name.to_string_lossy().into_owned())
    }

    /// Where the file `name` of the directory is written until the commit.
    pub fn write_path(&self, name: &str) -> PathBuf {
        self.temp.path().join(name)
    }

    /// Where the file `name` will be once committed, for messages.
    pub fn final_path(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Puts the directory in place of the destination: its files and itself synced, then
    /// renamed (over the empty directory that was there, if one was).
    pub fn commit(self) -> anyhow::Result<()> {
        let writing = || format!("writing {}", self.path.display());
        for entry in std::fs::read_dir(self.temp.path()).with_context(writing)? {
            File::open(entry.with_context(writing)?.path())
                .and_then(|file| file.sync_all())
                .with_context(writing)?;
        }
        File::open(self.temp.path())
            .and_then(|dir| dir.sync_all())
            .with_context(writing)?;
        let temp = self.temp.keep();
        if let Err(error) = std::fs::rename(&temp, &self.target) {
            let _ = std::fs::remove_dir_all(&temp);
            return Err(error).with_context(writing);
        }
        if let Some(dir) = self.target.parent()
            && let Ok(dir) = File::open(if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            })
        {
            let _ = dir.sync_all();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;

    /// A fresh directory of its own for each test.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("pfnav-output-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn an_output_that_is_an_input_by_any_name_is_refused_naming_both() {
        let dir = scratch("refuse");
        let input = dir.join("rec.pfrec");
        std::fs::write(&input, b"the record").unwrap();
        std::fs::hard_link(&input, dir.join("hard.pfrec")).unwrap();
        symlink(&input, dir.join("soft.pfrec")).unwrap();
        symlink(dir.join("soft.pfrec"), dir.join("chain.pfrec")).unwrap();
        std::fs::create_dir(dir.join("sub")).unwrap();
        let dotted = dir.join(".").join("rec.pfrec");
        let up = dir.join("sub").join("..").join("rec.pfrec");
        for output in [
            input.clone(),
            dir.join("hard.pfrec"),
            dir.join("soft.pfrec"),
            dir.join("chain.pfrec"),
            dotted,
            up,
        ] {
            let error = refuse_inputs("export", &[("the record", &input)], &[("--mcap", &output)])
                .unwrap_err()
                .to_string();
            assert_eq!(
                error,
                format!(
                    "refusing to export: --mcap {} is the same file as the record {}, which it \
                     reads: give --mcap another file",
                    output.display(),
                    input.display()
                )
            );
        }
        // Another file, one not made yet, and a link to nothing are not the input.
        std::fs::write(dir.join("other.mcap"), b"x").unwrap();
        symlink(dir.join("nowhere"), dir.join("dangling")).unwrap();
        for output in ["other.mcap", "new.mcap", "dangling"] {
            refuse_inputs(
                "export",
                &[("the record", &input)],
                &[("--mcap", &dir.join(output))],
            )
            .unwrap();
        }
        assert_eq!(std::fs::read(&input).unwrap(), b"the record");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn two_outputs_on_one_file_are_refused_existing_or_not() {
        let dir = scratch("two");
        std::fs::create_dir(dir.join("sub")).unwrap();
        let a = dir.join("a.svg");
        let a_again = dir.join("sub").join("..").join("a.svg");
        let error = refuse_inputs("run", &[], &[("--svg", &a), ("--trace", &a_again)])
            .unwrap_err()
            .to_string();
        assert!(error.starts_with("refusing to run: --svg"), "{error}");
        std::fs::write(&a, b"old").unwrap();
        std::fs::hard_link(&a, dir.join("b.csv")).unwrap();
        assert!(
            refuse_inputs(
                "run",
                &[],
                &[("--svg", &a), ("--trace", &dir.join("b.csv"))]
            )
            .is_err()
        );
        refuse_inputs(
            "run",
            &[],
            &[("--svg", &a), ("--trace", &dir.join("c.csv"))],
        )
        .unwrap();
        let null = Path::new("/dev/null");
        refuse_inputs("run", &[], &[("--svg", null), ("--trace", null)]).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_replaces_the_old_file_only_when_committed() {
        let dir = scratch("atomic");
        let path = dir.join("out.svg");
        std::fs::write(&path, b"old contents").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
        {
            let output = Output::create(&path).unwrap();
            output
                .file()
                .unwrap()
                .write_all(b"half of the new")
                .unwrap();
            // Dropped without a commit: a failed command.
        }
        assert_eq!(std::fs::read(&path).unwrap(), b"old contents");
        let output = Output::create(&path).unwrap();
        assert_ne!(output.write_path(), path);
        assert_eq!(output.write_path().parent(), Some(dir.as_path()));
        output.file().unwrap().write_all(b"new").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"old contents");
        output.commit().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o7777;
        assert_eq!(mode, 0o640, "the old file's permissions are kept");
        // Nothing is left beside it.
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["out.svg"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_output_directory_appears_only_when_committed_and_refuses_one_with_files() {
        let dir = scratch("dir");
        let bag = dir.join("bag");
        {
            let output = OutputDir::create("--rosbag2", &bag).unwrap();
            std::fs::write(output.write_path("half.mcap"), b"half").unwrap();
            // Dropped without a commit: a failed export.
        }
        let names = |dir: &Path| -> Vec<String> {
            let mut names: Vec<String> = std::fs::read_dir(dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            names
        };
        assert!(names(&dir).is_empty(), "{:?}", names(&dir));
        let output = OutputDir::create("--rosbag2", &bag).unwrap();
        assert_eq!(output.name(), "bag");
        std::fs::write(output.write_path("bag_0.mcap"), b"whole").unwrap();
        assert!(!bag.exists());
        output.commit().unwrap();
        assert_eq!(names(&bag), ["bag_0.mcap"]);
        let error = OutputDir::create("--rosbag2", &bag)
            .unwrap_err()
            .to_string();
        assert_eq!(
            error,
            format!(
                "refusing to export: --rosbag2 {} exists and is not empty: give a new or an \
                 empty directory",
                bag.display()
            )
        );
        // An empty directory is replaced by the bag, keeping its mode.
        let empty = dir.join("empty");
        std::fs::create_dir(&empty).unwrap();
        std::fs::set_permissions(&empty, std::fs::Permissions::from_mode(0o750)).unwrap();
        let output = OutputDir::create("--rosbag2", &empty).unwrap();
        std::fs::write(output.write_path("metadata.yaml"), b"x").unwrap();
        output.commit().unwrap();
        assert_eq!(names(&empty), ["metadata.yaml"]);
        let mode = std::fs::metadata(&empty).unwrap().permissions().mode() & 0o7777;
        assert_eq!(mode, 0o750);
        assert_eq!(names(&dir), ["bag", "empty"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_link_stays_a_link_and_a_device_is_written_in_place() {
        let dir = scratch("link");
        let target = dir.join("target.csv");
        std::fs::write(&target, b"old").unwrap();
        let link = dir.join("link.csv");
        symlink(&target, &link).unwrap();
        write(&link, b"new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        // /dev/null is no regular file: written in place, and it stays a device.
        write(Path::new("/dev/null"), b"gone").unwrap();
        assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
