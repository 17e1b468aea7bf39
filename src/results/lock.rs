//! One run per output directory. A run holds an exclusive advisory lock
//! (`flock`) on `DIR/.reach.lock` from before it writes `spec.ron` until its
//! last file is written; the file says who holds it (process id, host,
//! start time, command line). A second run into the same directory is
//! refused up front, naming the holder. The kernel drops the lock when its
//! process ends, however it ends, so a crashed run's leftover file never
//! blocks the next one.

use std::fs::File;
use std::io::{Read as _, Seek as _, Write as _};
use std::os::unix::io::AsRawFd as _;
use std::path::{Path, PathBuf};

use crate::diag::{codes, Diagnostic};

/// The lock file's name in an output directory.
pub const LOCK_FILE: &str = ".reach.lock";

/// An output directory held by this process; dropping it lets go (and
/// removes the lock file).
#[derive(Debug)]
pub struct DirLock {
    file: File,
    path: PathBuf,
}

/// `(device, inode)` of an open file or a path, to tell whether the locked
/// file is still the one the path names.
fn identity(m: &std::fs::Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt as _;
    (m.dev(), m.ino())
}

/// UTC `YYYY-MM-DDTHH:MM:SSZ` for seconds since the Unix epoch.
pub fn utc(secs: u64) -> String {
    let (days, rest) = (secs / 86_400, secs % 86_400);
    // Howard Hinnant's civil_from_days
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest % 3600 / 60,
        rest % 60
    )
}

/// This machine's name.
fn hostname() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname NUL-terminates
    // within it or truncates.
    let ok = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) } == 0;
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    if ok && end > 0 {
        String::from_utf8_lossy(&buf[..end]).into_owned()
    } else {
        "unknown".into()
    }
}

/// What the lock file says: who holds the directory.
fn holder_text() -> String {
    let started = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let command: Vec<String> = std::env::args().collect();
    format!(
        "pid: {}\nhost: {}\nstarted: {}\ncommand: {}\n",
        std::process::id(),
        hostname(),
        utc(started),
        command.join(" ").replace('\n', " ")
    )
}

/// The holder as one phrase: `pid 12 on host h, started …, running `…``.
fn describe_holder(text: &str) -> String {
    let field = |key: &str| {
        text.lines()
            .find_map(|l| l.strip_prefix(key).and_then(|v| v.strip_prefix(": ")))
            .map(str::trim)
            .filter(|v| !v.is_empty())
    };
    match (field("pid"), field("host"), field("started"), field("command")) {
        (Some(pid), Some(host), Some(started), command) => {
            let mut s = format!("process {pid} on host `{host}`, started {started}");
            if let Some(c) = command {
                s.push_str(&format!(", running `{c}`"));
            }
            s
        }
        // the holder is between taking the lock and writing who it is
        _ => "another process (it is starting and has not yet said who it is)".into(),
    }
}

fn locked_error(dir: &Path, holder: &str) -> Diagnostic {
    Diagnostic::error(
        codes::OUTPUT_LOCKED,
        format!(
            "the output directory {} is in use by another reach run: {}",
            dir.display(),
            describe_holder(holder)
        ),
    )
    .help("wait for that run to finish, or write this one elsewhere with --out DIR")
    .note(format!(
        "two runs into one directory would overwrite each other's results; the lock is {}",
        dir.join(LOCK_FILE).display()
    ))
}

fn io_error(dir: &Path, what: &str, e: &std::io::Error) -> Diagnostic {
    Diagnostic::error(
        codes::RUN,
        format!("cannot {what} the lock of the output directory {}: {e}", dir.display()),
    )
}

impl DirLock {
    /// Take the lock of `dir` (which must exist), or say who holds it.
    pub fn acquire(dir: &Path) -> Result<DirLock, Diagnostic> {
        let path = dir.join(LOCK_FILE);
        // A holder that lets go removes the file; a waiter may then hold a
        // lock on a file no longer in the directory. Retry until the
        // locked file is the one the path names.
        for _ in 0..64 {
            let mut file = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| io_error(dir, "open", &e))?;
            // SAFETY: a valid open file descriptor.
            if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) } != 0 {
                let e = std::io::Error::last_os_error();
                if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    return Err(locked_error(dir, &holder));
                }
                return Err(io_error(dir, "take", &e));
            }
            let same = match (file.metadata(), std::fs::metadata(&path)) {
                (Ok(a), Ok(b)) => identity(&a) == identity(&b),
                _ => false,
            };
            if !same {
                continue;
            }
            // a crashed holder's text is replaced by ours
            let text = holder_text();
            file.set_len(0)
                .and_then(|()| file.rewind())
                .and_then(|()| file.write_all(text.as_bytes()))
                .and_then(|()| file.sync_all())
                .map_err(|e| io_error(dir, "write", &e))?;
            // a killed run's temporary files are nobody's now
            crate::durable::sweep_temps(dir);
            if let Ok(entries) = std::fs::read_dir(dir) {
                for sub in entries.flatten().filter(|e| e.file_type().is_ok_and(|t| t.is_dir())) {
                    crate::durable::sweep_temps(&sub.path());
                }
            }
            return Ok(DirLock { file, path });
        }
        Err(io_error(
            dir,
            "take",
            &std::io::Error::other("its lock file keeps being replaced"),
        ))
    }

    /// Whether `dir` could be locked now: `Ok` if no run holds it (taking
    /// and letting go at once), else who does.
    pub fn check(dir: &Path) -> Result<(), Diagnostic> {
        DirLock::acquire(dir).map(drop)
    }

    /// The directory held.
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // removed while still locked, so no other run can lock this file
        // after it is gone from the directory unnoticed (see `acquire`)
        let _ = std::fs::remove_file(&self.path);
        // SAFETY: a valid open file descriptor; closing would unlock too.
        unsafe { libc::flock(self.file.as_raw_fd(), libc::LOCK_UN) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("reach-lock-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("scratch dir");
        dir
    }

    #[test]
    fn a_held_directory_is_refused_naming_its_holder() {
        let dir = scratch("held");
        let held = DirLock::acquire(&dir).expect("free");
        // another open file description conflicts, even in this process
        let e = DirLock::acquire(&dir).expect_err("held");
        assert_eq!(e.code, codes::OUTPUT_LOCKED);
        assert!(
            e.message.contains(&format!("process {} on host", std::process::id())),
            "{}",
            e.message
        );
        assert!(DirLock::check(&dir).is_err());
        drop(held);
        assert!(!dir.join(LOCK_FILE).exists(), "removed when let go");
        DirLock::check(&dir).expect("free again");
    }

    #[test]
    fn a_stale_lock_file_does_not_block() {
        let dir = scratch("stale");
        // a crashed run's file: no process holds the flock
        std::fs::write(
            dir.join(LOCK_FILE),
            "pid: 1\nhost: gone\nstarted: then\ncommand: reach run\n",
        )
        .expect("stale file");
        std::fs::write(dir.join(".metrics.csv.1-0.reach-tmp"), "half a file").expect("temp");
        let lock = DirLock::acquire(&dir).expect("a stale lock does not block");
        let text = std::fs::read_to_string(dir.join(LOCK_FILE)).expect("lock text");
        assert!(text.starts_with(&format!("pid: {}\n", std::process::id())), "{text}");
        assert!(!dir.join(".metrics.csv.1-0.reach-tmp").exists(), "swept");
        assert_eq!(lock.dir(), dir.as_path());
        drop(lock);
        // a run killed between creating the file and writing its holder
        std::fs::write(dir.join(LOCK_FILE), "").expect("empty stale file");
        let lock = DirLock::acquire(&dir).expect("an empty stale lock does not block");
        let text = std::fs::read_to_string(dir.join(LOCK_FILE)).expect("lock text");
        assert!(text.starts_with(&format!("pid: {}\n", std::process::id())), "{text}");
        drop(lock);
    }

    #[test]
    fn dates_are_utc() {
        assert_eq!(utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc(1_798_761_599), "2026-12-31T23:59:59Z");
    }
}
