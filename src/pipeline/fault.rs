//! Fault injection for the tests of partial writes and killed runs, and the liveness of
//! the writers of temporary folders (a cache entry being written).
//!
//! A writer claims its temporary folder `F` by creating `F.lock` and holding an flock on it
//! for as long as it writes; the kernel drops the lock when the writer dies, and flock
//! works across hosts on a shared file system (NFS emulates it with byte-range locks). The
//! lock file names the writer's host and PID. A folder is taken for dead only when nobody
//! holds its lock and the lock names this host; a folder whose writer is on another host,
//! or unknown (no lock file, or a file system without flock), is taken for dead only once
//! it is older than [`FOREIGN_WRITER_AGE`] — no write into the cache takes that long.
//!
//! Two environment variables, read only here and meant only for tests
//! (`tests/it/outputs_concurrency.rs`); unset, they cost one `getenv` per file written:
//! - `PERCOLATE_TEST_FAIL_WRITE_AFTER=N`: the (N+1)-th file this process writes into a
//!   temporary folder (a cache entry being written, or an output folder being staged) fails
//!   with an I/O error, as a full disk would.
//! - `PERCOLATE_TEST_PAUSE_WRITE_AFTER=N`: before the (N+1)-th such file the process sleeps
//!   for a minute, so that a test can kill it part way through a write.
//!
//! The count is process-wide (one atomic counter): the order of writes in a run is fixed,
//! so N names one point of it.

use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, SystemTime};

static WRITES: AtomicUsize = AtomicUsize::new(0);

fn limit(var: &str) -> Option<usize> {
    std::env::var(var).ok()?.trim().parse().ok()
}

/// Call before writing each file into a temporary folder.
pub fn before_write(path: &std::path::Path) -> io::Result<()> {
    let fail = limit("PERCOLATE_TEST_FAIL_WRITE_AFTER");
    let pause = limit("PERCOLATE_TEST_PAUSE_WRITE_AFTER");
    if fail.is_none() && pause.is_none() {
        return Ok(());
    }
    let done = WRITES.fetch_add(1, Ordering::SeqCst);
    if pause == Some(done) {
        eprintln!("test hook: paused before writing {}", path.display());
        std::thread::sleep(std::time::Duration::from_secs(60));
    }
    match fail {
        Some(n) if done >= n => Err(io::Error::other(format!(
            "injected write failure (PERCOLATE_TEST_FAIL_WRITE_AFTER={n})"
        ))),
        _ => Ok(()),
    }
}

/// Is process `pid` alive on this machine? (A process of another user counts as alive.)
pub fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else {
            return false;
        };
        // SAFETY: signal 0 sends nothing; it only asks whether the process exists.
        let rc = unsafe { libc::kill(pid, 0) };
        rc == 0 || io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// Age past which a temporary folder whose writer cannot be shown alive from here (another
/// host, no lock file, or no flock on the file system) is taken for dead.
pub const FOREIGN_WRITER_AGE: Duration = Duration::from_secs(3600);

/// The lock file that claims the temporary folder `folder`: `folder` + `.lock`.
pub fn lock_path(folder: &Path) -> PathBuf {
    let mut name = folder.as_os_str().to_os_string();
    name.push(".lock");
    PathBuf::from(name)
}

/// This machine's host name (empty if unknown).
pub fn host_name() -> String {
    #[cfg(unix)]
    {
        let mut buf = [0u8; 256];
        // SAFETY: the buffer is valid for its length; the name is NUL-terminated on success.
        let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
        if rc == 0 {
            let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
            return String::from_utf8_lossy(&buf[..end]).into_owned();
        }
    }
    String::new()
}

/// A writer's claim on a temporary folder, held until dropped (the lock file is then
/// removed; a killed writer leaves it unlocked).
pub struct WriterLock {
    _file: File,
    path: PathBuf,
}

impl WriterLock {
    /// Claim `folder` (before creating it): create its lock file, lock it and write this
    /// host and PID into it. `AlreadyExists` means another writer has the name.
    pub fn claim(folder: &Path) -> io::Result<WriterLock> {
        let path = lock_path(folder);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create_new(true)
            .open(&path)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let _ = fs::remove_file(&path);
                return Err(io::Error::from(io::ErrorKind::AlreadyExists));
            }
            // A file system without flock: the host and PID still serve the age fallback.
            Err(TryLockError::Error(_)) => {}
        }
        if let Err(e) = writeln!(file, "{} {}", host_name(), std::process::id()) {
            let _ = fs::remove_file(&path);
            return Err(e);
        }
        Ok(WriterLock { _file: file, path })
    }
}

impl Drop for WriterLock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

/// Who writes a temporary folder, and whether it may still be writing.
#[derive(Clone, Debug)]
pub struct Writer {
    /// `PID 123 on node7`, or what is known of it.
    pub who: String,
    pub alive: bool,
}

/// The writer of the temporary folder `folder`, from its lock file (see the module notes);
/// `name_pid` is the PID in the folder's name.
pub fn writer_of(folder: &Path, name_pid: Option<u32>) -> Writer {
    let old = older_than(folder, FOREIGN_WRITER_AGE);
    let here = host_name();
    let path = lock_path(folder);
    let unknown = |pid: Option<u32>| match pid {
        Some(pid) => format!("PID {pid}"),
        None => "an unknown writer".to_string(),
    };
    let Ok(mut file) = OpenOptions::new().read(true).write(true).open(&path) else {
        // No lock file: written by a version without them, or claimed a moment ago.
        return Writer {
            who: unknown(name_pid),
            alive: !old,
        };
    };
    let owner = read_owner(&mut file);
    let who = match &owner {
        Some((host, pid)) => format!("PID {pid} on {host}"),
        None => unknown(name_pid),
    };
    let local = owner.as_ref().is_some_and(|(host, _)| *host == here);
    let alive = match file.try_lock() {
        Err(TryLockError::WouldBlock) => true,
        // Nobody holds it: the writer is gone, if it was on this host.
        Ok(()) => !(local || old),
        // No flock on this file system: the PID if local, else the age.
        Err(TryLockError::Error(_)) => match owner {
            Some((_, pid)) if local => process_alive(pid),
            _ => !old,
        },
    };
    Writer { who, alive }
}

/// `HOST PID` from a lock file; `None` while the writer has not written it yet.
fn read_owner(file: &mut File) -> Option<(String, u32)> {
    let mut text = String::new();
    Read::by_ref(file)
        .take(1024)
        .read_to_string(&mut text)
        .ok()?;
    let (host, pid) = text.trim().rsplit_once(' ')?;
    Some((host.to_string(), pid.parse().ok()?))
}

/// Was `path` last modified longer ago than `age`? (Unknown times count as recent.)
pub fn older_than(path: &Path, age: Duration) -> bool {
    fs::symlink_metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .is_some_and(|d| d > age)
}
