//! One `percolate` child run the way a user runs it, observed from outside: exit code or
//! signal (`wait4`), its own peak memory, a wall-time cap, and the files it leaves behind.

use std::collections::BTreeMap;
use std::fs::File;
use std::os::unix::fs::MetadataExt;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Address-space cap of every child: an input that asks for terabytes fails at once (an
/// abort the harness reports) instead of driving the shared machine out of memory.
pub const ADDRESS_SPACE_CAP: u64 = 4 << 30;

/// What one child did.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub code: Option<i32>,
    pub signal: Option<i32>,
    /// Killed by the harness at its wall-time cap.
    pub timed_out: bool,
    /// Peak resident memory of the child's own program: `VmHWM` of /proc/PID/status,
    /// sampled every 1–10 ms. (`ru_maxrss` from `wait4` would also count the harness's own
    /// pages, which the child holds between fork and exec.)
    pub max_rss_bytes: u64,
    pub stdout: String,
    pub stderr: String,
    pub wall: Duration,
}

impl Outcome {
    /// The command line and what came back, for a finding's record.
    pub fn describe(&self) -> String {
        format!(
            "exit code {:?}, signal {:?}, timed out {}, peak RSS {} kB, wall {:.2} s\n--- stdout\n{}\n--- stderr\n{}\n",
            self.code,
            self.signal,
            self.timed_out,
            self.max_rss_bytes / 1024,
            self.wall.as_secs_f64(),
            self.stdout,
            self.stderr
        )
    }
}

/// How a child is started: its working folder, arguments and environment changes.
pub struct Invocation<'a> {
    pub cwd: &'a Path,
    pub args: Vec<String>,
    /// `Some(v)` sets `PERCOLATE_CACHE=v`; `None` removes it from the environment.
    pub cache_env: Option<&'a str>,
    pub limit: Duration,
    /// Folder for the child's stdout/stderr files (outside every watched folder).
    pub logs: &'a Path,
}

/// Most bytes of a child's stdout or stderr the harness reads.
const OUTPUT_CAP: u64 = 16 << 20;

/// Starts the real binary, waits for it with `wait4` (so the peak memory is this child's
/// own) and kills it with SIGKILL at `limit`.
pub fn run(inv: &Invocation) -> Outcome {
    let out_path = inv.logs.join("child.stdout");
    let err_path = inv.logs.join("child.stderr");
    let stdout = File::create(&out_path).expect("create stdout log");
    let stderr = File::create(&err_path).expect("create stderr log");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_percolate"));
    cmd.args(&inv.args)
        .current_dir(inv.cwd)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE");
    match inv.cache_env {
        Some(v) => cmd.env("PERCOLATE_CACHE", v),
        None => cmd.env_remove("PERCOLATE_CACHE"),
    };
    // SAFETY: only async-signal-safe calls (setrlimit) between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let cap = libc::rlimit {
                rlim_cur: ADDRESS_SPACE_CAP as libc::rlim_t,
                rlim_max: ADDRESS_SPACE_CAP as libc::rlim_t,
            };
            libc::setrlimit(libc::RLIMIT_AS, &cap);
            Ok(())
        });
    }
    let start = Instant::now();
    let child = cmd.spawn().expect("start percolate");
    let pid = child.id() as libc::pid_t;
    // The child is reaped by wait4 below; std's handle must not try again.
    drop(child);
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain old data.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let mut timed_out = false;
    let mut polls = 0u32;
    let status_file = format!("/proc/{pid}/status");
    let mut peak_kb = 0u64;
    loop {
        if let Some(kb) = std::fs::read_to_string(&status_file).ok().and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        }) {
            peak_kb = peak_kb.max(kb);
        }
        // SAFETY: pid is our own child, the pointers are to live locals.
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        if r == pid {
            break;
        }
        if r < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() == std::io::ErrorKind::Interrupted {
                continue;
            }
            panic!("wait4 on child {pid}: {e}");
        }
        if !timed_out && start.elapsed() > inv.limit {
            // SAFETY: signalling our own, not yet reaped child.
            unsafe { libc::kill(pid, libc::SIGKILL) };
            timed_out = true;
        }
        polls += 1;
        std::thread::sleep(Duration::from_millis(if polls < 100 { 1 } else { 10 }));
    }
    let wall = start.elapsed();
    let (code, signal) = if libc::WIFEXITED(status) {
        (Some(libc::WEXITSTATUS(status)), None)
    } else if libc::WIFSIGNALED(status) {
        (None, Some(libc::WTERMSIG(status)))
    } else {
        (None, None)
    };
    // At most OUTPUT_CAP bytes of each stream: a 30-minute run's harness was killed for
    // memory at 23 GB, and unbounded reads of child output are one way there. A longer
    // stream is cut with a marker that names its size (so that a flood of output is itself
    // visible in the finding's text).
    let read = |p: &Path| {
        use std::io::Read;
        let size = std::fs::metadata(p).map_or(0, |m| m.len());
        let mut bytes = Vec::new();
        if let Ok(f) = std::fs::File::open(p) {
            let _ = f.take(OUTPUT_CAP).read_to_end(&mut bytes);
        }
        let mut text = String::from_utf8_lossy(&bytes).into_owned();
        if size > OUTPUT_CAP {
            text.push_str(&format!("\n[output cut: {size} bytes in all]\n"));
        }
        text
    };
    Outcome {
        code,
        signal,
        timed_out,
        max_rss_bytes: peak_kb * 1024,
        stdout: read(&out_path),
        stderr: read(&err_path),
        wall,
    }
}

/// A folder's contents by relative path: kind, size and modification time, symlinks not
/// followed, so that a child's writes (and only those) show as a difference.
pub type Listing = BTreeMap<PathBuf, (char, u64, i64, i64)>;

pub fn listing(root: &Path) -> Listing {
    let mut found = Listing::new();
    walk(root, root, &mut found);
    found
}

fn walk(root: &Path, dir: &Path, found: &mut Listing) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let Ok(meta) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let kind = if meta.file_type().is_symlink() {
            'l'
        } else if meta.is_dir() {
            'd'
        } else {
            'f'
        };
        let rel = path.strip_prefix(root).unwrap_or(&path).to_path_buf();
        let size = if kind == 'd' { 0 } else { meta.len() };
        found.insert(rel, (kind, size, meta.mtime(), meta.mtime_nsec()));
        if kind == 'd' {
            walk(root, &path, found);
        }
    }
}

/// Paths added, removed or changed between two listings, except those under `allowed`.
pub fn changes(before: &Listing, after: &Listing, allowed: &[&Path]) -> Vec<String> {
    let ok = |p: &Path| allowed.iter().any(|a| p.starts_with(a));
    let mut changed = Vec::new();
    for (p, meta) in after {
        if ok(p) {
            continue;
        }
        match before.get(p) {
            None => changed.push(format!("added {}", p.display())),
            Some(old) if old != meta && meta.0 != 'd' => {
                changed.push(format!("changed {}", p.display()))
            }
            _ => {}
        }
    }
    for p in before.keys() {
        if !ok(p) && !after.contains_key(p) {
            changed.push(format!("removed {}", p.display()));
        }
    }
    changed
}
