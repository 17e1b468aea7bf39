//! Files that are whole or absent. Every result reach writes (CSV,
//! `spec.ron`, plots, checkpoints) goes through [`write_atomic`] or
//! [`write_all_atomic`]: the bytes are staged in a temporary file in the
//! target's directory and flushed to disk (`fsync`), and only then renamed
//! over the target, and the directory is flushed too. A reader, a killed
//! run or a full disk never leaves half a file.
//!
//! On Linux the staged file is created without a name (`O_TMPFILE`) and
//! linked under its temporary name only once it is complete, so even a
//! SIGKILL leaves no partial temporary file; elsewhere, or on a file system
//! without `O_TMPFILE`, it is an ordinary file created under its
//! temporary name. Temporary names are unique per process and write
//! (`.NAME.PID-N.reach-tmp`), never fixed, so two writers never share one.
//!
//! Invariant: a leaf (uses only `std` and `libc`).

use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// What every temporary name ends with ([`is_temp_name`]).
pub const TEMP_SUFFIX: &str = ".reach-tmp";

/// A write that failed: the file and the reason.
#[derive(Debug)]
pub struct WriteError {
    pub path: PathBuf,
    pub error: std::io::Error,
}

impl std::fmt::Display for WriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}: {}", self.path.display(), self.error)
    }
}

impl std::error::Error for WriteError {}

fn fail(path: &Path, error: std::io::Error) -> WriteError {
    WriteError {
        path: path.to_path_buf(),
        error,
    }
}

/// A name no other write of any process uses: `.NAME.PID-N.reach-tmp`
/// beside `path` (process id, and a counter of this process).
pub fn temp_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    path.with_file_name(format!(".{name}.{}-{n}{TEMP_SUFFIX}", std::process::id()))
}

/// Whether a file name is one of [`temp_path`]'s.
pub fn is_temp_name(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(TEMP_SUFFIX)
}

/// The directory a path lives in (`.` for a bare name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Where the bytes for `path` really go: a symlink's target (as a plain
/// write would follow it), refusing a target that exists and is not a
/// regular file (a directory, a device such as `/dev/full`, a FIFO) — a
/// rename would replace it.
pub fn target_of(path: &Path) -> std::io::Result<PathBuf> {
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path)?,
        _ => path.to_path_buf(),
    };
    match std::fs::metadata(&path) {
        Ok(m) if !m.is_file() => Err(std::io::Error::other(format!(
            "it exists and is not a regular file ({})",
            kind_of(&m)
        ))),
        _ => Ok(path),
    }
}

/// What a non-regular file is, in words.
pub fn kind_of(m: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    let t = m.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_file() {
        "a regular file"
    } else {
        "not a regular file"
    }
}

/// A complete, flushed file under a temporary name beside `target`.
fn stage(target: &Path, bytes: &[u8]) -> std::io::Result<PathBuf> {
    let tmp = temp_path(target);
    #[cfg(target_os = "linux")]
    if let Some(staged) = stage_unnamed(target, &tmp, bytes) {
        return staged.map(|()| tmp);
    }
    let written = (|| {
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    match written {
        Ok(()) => Ok(tmp),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Linux: write the bytes into an unnamed file (`O_TMPFILE`) in the
/// target's directory, flush it, and only then give it the name `tmp`.
/// `None` when the file system or kernel has no `O_TMPFILE` (or `/proc`
/// is missing): the caller falls back to a named temporary file.
#[cfg(target_os = "linux")]
fn stage_unnamed(target: &Path, tmp: &Path, bytes: &[u8]) -> Option<std::io::Result<()>> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt as _;
    use std::os::unix::fs::OpenOptionsExt as _;
    use std::os::unix::io::AsRawFd as _;
    let dir = parent_of(target);
    let mut f = match std::fs::OpenOptions::new()
        .write(true)
        .custom_flags(libc::O_TMPFILE)
        .mode(0o666)
        .open(dir)
    {
        Ok(f) => f,
        // no O_TMPFILE here: EOPNOTSUPP, EISDIR (old kernels), EINVAL
        Err(e) if matches!(e.raw_os_error(), Some(libc::EOPNOTSUPP | libc::EISDIR | libc::EINVAL)) => return None,
        Err(e) => return Some(Err(e)),
    };
    if let Err(e) = f.write_all(bytes).and_then(|()| f.sync_all()) {
        return Some(Err(e));
    }
    let from = CString::new(format!("/proc/self/fd/{}", f.as_raw_fd())).ok()?;
    let to = CString::new(tmp.as_os_str().as_bytes()).ok()?;
    // SAFETY: both are valid NUL-terminated paths; linkat does not keep them.
    let linked = unsafe {
        libc::linkat(
            libc::AT_FDCWD,
            from.as_ptr(),
            libc::AT_FDCWD,
            to.as_ptr(),
            libc::AT_SYMLINK_FOLLOW,
        )
    };
    if linked != 0 {
        let e = std::io::Error::last_os_error();
        // no /proc: a named temporary file still works
        return match e.raw_os_error() {
            Some(libc::ENOENT) if !Path::new("/proc/self/fd").exists() => None,
            _ => Some(Err(e)),
        };
    }
    Some(Ok(()))
}

/// Flush a directory's entries (the renames in it) to disk.
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Write `bytes` to `path`: whole or not at all (see the module's text).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    write_all_atomic(&[(path, bytes)])
}

/// Write several files so that none is replaced unless every one could be
/// written: each is staged and flushed first; if any fails, the staged ones
/// are removed and every target keeps its old content. Then all are renamed
/// into place, one after another, and their directories flushed.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<(), WriteError> {
    let mut targets = Vec::with_capacity(files.len());
    for (path, _) in files {
        targets.push(target_of(path).map_err(|e| fail(path, e))?);
    }
    let mut staged: Vec<PathBuf> = Vec::with_capacity(files.len());
    let cleanup = |staged: &[PathBuf]| {
        for tmp in staged {
            let _ = std::fs::remove_file(tmp);
        }
    };
    for ((path, bytes), target) in files.iter().zip(&targets) {
        match stage(target, bytes) {
            Ok(tmp) => staged.push(tmp),
            Err(e) => {
                cleanup(&staged);
                return Err(fail(path, e));
            }
        }
    }
    for (k, (tmp, target)) in staged.iter().zip(&targets).enumerate() {
        if let Err(e) = std::fs::rename(tmp, target) {
            cleanup(&staged[k..]);
            return Err(fail(files[k].0, e));
        }
    }
    let mut dirs: Vec<&Path> = targets.iter().map(|t| parent_of(t)).collect();
    dirs.dedup();
    for dir in dirs {
        sync_dir(dir).map_err(|e| fail(dir, e))?;
    }
    Ok(())
}

/// Remove the temporary files a killed writer left in `dir` (not in its
/// subdirectories). Only for a directory this process holds exclusively
/// (the results' lock): another writer's temporary files would go too.
/// Returns how many were removed.
pub fn sweep_temps(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file && name.to_str().is_some_and(is_temp_name) && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("reach-durable-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch dir");
        dir
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .expect("dir")
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn temporary_names_are_unique_and_recognised() {
        let a = temp_path(Path::new("d/metrics.csv"));
        let b = temp_path(Path::new("d/metrics.csv"));
        assert_ne!(a, b);
        let name = a.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        assert!(name.starts_with(".metrics.csv.") && is_temp_name(name), "{name}");
        assert!(name.contains(&std::process::id().to_string()), "{name}");
        assert!(!is_temp_name("metrics.csv") && !is_temp_name(".metrics.csv.tmp"));
    }

    #[test]
    fn writes_replace_whole_files_and_leave_no_temporary_file() {
        let dir = scratch("whole");
        let path = dir.join("a.csv");
        write_atomic(&path, b"one\n").expect("write");
        write_atomic(&path, b"two\n").expect("rewrite");
        assert_eq!(std::fs::read(&path).expect("read"), b"two\n");
        assert_eq!(names(&dir), ["a.csv"]);
    }

    #[test]
    fn a_failing_file_leaves_every_other_file_as_it_was() {
        let dir = scratch("all");
        let (a, b) = (dir.join("metrics.csv"), dir.join("episodes.csv"));
        write_all_atomic(&[(&a, b"old a\n"), (&b, b"old b\n")]).expect("first");
        // the second target cannot be written: a directory where a file should be
        let c = dir.join("blocked");
        std::fs::create_dir_all(&c).expect("dir");
        let e = write_all_atomic(&[(&a, b"new a\n"), (&c, b"new c\n")]).expect_err("a directory is refused");
        assert_eq!(e.path, c);
        assert_eq!(std::fs::read(&a).expect("a"), b"old a\n", "nothing renamed");
        assert_eq!(names(&dir), ["blocked", "episodes.csv", "metrics.csv"]);
    }

    #[test]
    fn a_special_file_is_never_replaced() {
        use std::os::unix::ffi::OsStrExt as _;
        let dir = scratch("fifo");
        let fifo = dir.join("pipe");
        let c = std::ffi::CString::new(fifo.as_os_str().as_bytes()).expect("path");
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo");
        let e = write_atomic(&fifo, b"x").expect_err("a FIFO is refused");
        assert!(e.to_string().contains("a FIFO"), "{e}");
        assert!(
            std::fs::symlink_metadata(&fifo).is_ok_and(|m| !m.is_file()),
            "still the FIFO"
        );
        assert_eq!(names(&dir), ["pipe"]);
    }

    #[test]
    fn sweeping_removes_only_temporary_files() {
        let dir = scratch("sweep");
        std::fs::write(dir.join(".metrics.csv.99-0.reach-tmp"), b"half").expect("temp");
        std::fs::write(dir.join("metrics.csv"), b"whole").expect("file");
        std::fs::write(dir.join(".hidden"), b"mine").expect("other");
        assert_eq!(sweep_temps(&dir), 1);
        assert_eq!(names(&dir), [".hidden", "metrics.csv"]);
    }
}
