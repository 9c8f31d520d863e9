//! Publishing an output folder as one unit.
//!
//! A run never writes into its output folder `DIR`. It takes an advisory lock on
//! `PARENT/.NAME.lock` (a second run into `DIR` waits for it, saying once which process it
//! waits for), writes everything into a new sibling `PARENT/.NAME.new-PID`, and then swaps
//! that folder in: on Linux one `renameat2(RENAME_EXCHANGE)` exchanges the two folders, so
//! `DIR` is at every instant either wholly the old run or wholly the new one; elsewhere (or
//! on a file system without exchange) the old folder is renamed aside and the new one
//! renamed in, leaving a moment in which `DIR` does not exist, but never a mixed folder.
//! The old folder is then deleted. A failure before the swap deletes the staging folder and
//! leaves `DIR` untouched; a killed run leaves its staging folder, which the next run into
//! `DIR` deletes (it holds the lock, so every staging folder it finds is dead).
//!
//! Files in `DIR` that no run wrote (they are not in its `.percolate-outputs.json`) are
//! carried into the new folder as hard links (copies across file systems), so notes kept
//! next to a report survive a rerun. An existing folder that percolate did not write (not
//! empty and without that list) is refused rather than replaced, and so is a folder holding
//! what a replacement must not touch: a mount point (another file system) or a symbolic
//! link that leads out of it. The old folder is deleted without crossing into another file
//! system, so even a mount made after the check keeps its contents.
//!
//! Because `DIR` is replaced, not rewritten, a program that holds it open keeps the old
//! one: a shell whose working directory is `DIR` sits in a deleted folder until it runs
//! `cd "$PWD"`, and an open `report.md` shows the old run until it is reopened.

use std::ffi::OsString;
use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::{self, Read, Seek, Write};
use std::path::{Component, Path, PathBuf};

use super::fault;

/// The list of files the last run wrote into its output folder.
pub const OUTPUTS_LIST: &str = ".percolate-outputs.json";

/// An output folder, resolved to an absolute path whose parent exists or will be created.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Target {
    /// The folder itself.
    pub dir: PathBuf,
    parent: PathBuf,
    name: OsString,
}

impl Target {
    /// Resolve `dir` without creating anything: symbolic links and `.`/`..` of the part that
    /// exists are resolved, so two spellings of one folder give one target.
    pub fn resolve(dir: &Path) -> Result<Target, String> {
        let absolute = if dir.is_absolute() {
            dir.to_path_buf()
        } else {
            std::env::current_dir()
                .map_err(|e| format!("cannot read the working directory: {e}"))?
                .join(dir)
        };
        // Canonicalise the longest existing ancestor, then apply the rest lexically.
        let parts: Vec<Component> = absolute.components().collect();
        let (mut full, rest) = (0..=parts.len())
            .rev()
            .find_map(|split| {
                let prefix: PathBuf = parts[..split].iter().collect();
                prefix.canonicalize().ok().map(|c| (c, &parts[split..]))
            })
            .ok_or_else(|| format!("{}: not a usable output folder", dir.display()))?;
        for part in rest {
            match part {
                Component::ParentDir => {
                    full.pop();
                }
                Component::Normal(name) => full.push(name),
                _ => {}
            }
        }
        let (Some(parent), Some(name)) = (full.parent(), full.file_name()) else {
            return Err(format!(
                "{}: the output folder cannot be the file system root",
                dir.display()
            ));
        };
        Ok(Target {
            parent: parent.to_path_buf(),
            name: name.to_os_string(),
            dir: full.clone(),
        })
    }

    fn sibling(&self, tag: &str) -> PathBuf {
        let mut name = OsString::from(".");
        name.push(&self.name);
        name.push(tag);
        self.parent.join(name)
    }

    /// The advisory lock file beside the folder: `PARENT/.NAME.lock`.
    pub fn lock_path(&self) -> PathBuf {
        self.sibling(".lock")
    }

    /// Can a run publish here? Checked before any work: the path is not a file; an existing
    /// non-empty folder is one that percolate wrote and holds no mount point and no symbolic
    /// link out of it; and the folder it goes in can be written.
    pub fn check(&self) -> Result<(), String> {
        let shown = self.dir.display();
        match fs::symlink_metadata(&self.dir) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(format!("{shown}: {e}")),
            Ok(m) if !m.is_dir() => {
                return Err(format!(
                    "{shown} exists and is not a folder; choose another --out or remove it"
                ));
            }
            Ok(_) => {
                let mut entries = fs::read_dir(&self.dir).map_err(|e| format!("{shown}: {e}"))?;
                if entries.next().is_some() && !self.dir.join(OUTPUTS_LIST).exists() {
                    return Err(format!(
                        "{shown} is a folder that percolate did not write (it has no \
                         {OUTPUTS_LIST}); a run replaces its output folder as a whole, so \
                         choose a new or empty folder with --out"
                    ));
                }
                if let Some(why) = untouchable_inside(&self.dir) {
                    return Err(format!(
                        "{shown} cannot be republished: {why}; a run replaces its output \
                         folder as a whole and would leave it behind or empty it, so move it \
                         out of the folder, or choose another --out"
                    ));
                }
            }
        }
        // The nearest existing ancestor must be a folder, and writable.
        let mut ancestor = self.parent.as_path();
        loop {
            match fs::metadata(ancestor) {
                Ok(m) if m.is_dir() => return probe_writable(ancestor, &self.name, &shown),
                Ok(_) => {
                    return Err(format!(
                        "{shown}: {} is a file, not a folder",
                        ancestor.display()
                    ));
                }
                Err(_) => match ancestor.parent() {
                    Some(p) => ancestor = p,
                    None => return Ok(()),
                },
            }
        }
    }
}

/// The first thing inside `dir` that replacing it must not touch: a mount point (a folder on
/// another file system) or a symbolic link that resolves outside `dir`. Links are not
/// followed; a dangling link is carried over as it is.
fn untouchable_inside(dir: &Path) -> Option<String> {
    #[cfg(unix)]
    use std::os::unix::fs::MetadataExt;
    #[cfg(unix)]
    let device = fs::symlink_metadata(dir).ok()?.dev();
    let root = dir.canonicalize().ok()?;
    let mut pending = vec![dir.to_path_buf()];
    while let Some(folder) = pending.pop() {
        let Ok(entries) = fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let Ok(meta) = fs::symlink_metadata(&path) else {
                continue;
            };
            if meta.file_type().is_symlink() {
                if let Ok(target) = path.canonicalize()
                    && !target.starts_with(&root)
                {
                    return Some(format!(
                        "{} is a symbolic link to {}, outside it",
                        path.display(),
                        target.display()
                    ));
                }
            } else if meta.is_dir() {
                #[cfg(unix)]
                if meta.dev() != device {
                    return Some(format!(
                        "{} is a mount point (another file system)",
                        path.display()
                    ));
                }
                pending.push(path);
            }
        }
    }
    None
}

/// Can the folder that receives the outputs (or the nearest existing ancestor, where its
/// parents will be created) be written? A probe folder is created there and removed.
fn probe_writable(
    folder: &Path,
    name: &std::ffi::OsStr,
    shown: &std::path::Display,
) -> Result<(), String> {
    let mut probe_name = OsString::from(".");
    probe_name.push(name);
    probe_name.push(format!(".probe-{}", std::process::id()));
    let probe = folder.join(probe_name);
    match fs::create_dir(&probe) {
        Ok(()) => {
            let _ = fs::remove_dir(&probe);
            Ok(())
        }
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(format!(
            "{shown} cannot be written: {} refuses new files ({e}); choose another --out",
            folder.display()
        )),
    }
}

/// Delete a folder tree without following symbolic links or entering another file system:
/// a mount point inside is left (with its contents) and reported as an error.
fn remove_tree(path: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let device = fs::symlink_metadata(path)?.dev();
        let mut blocked = None;
        remove_on_device(path, device, &mut blocked)?;
        match blocked {
            None => Ok(()),
            Some(mount) => Err(io::Error::other(format!(
                "{} is on another file system; left in place",
                mount.display()
            ))),
        }
    }
    #[cfg(not(unix))]
    {
        fs::remove_dir_all(path)
    }
}

#[cfg(unix)]
fn remove_on_device(path: &Path, device: u64, blocked: &mut Option<PathBuf>) -> io::Result<()> {
    use std::os::unix::fs::MetadataExt;
    let meta = fs::symlink_metadata(path)?;
    if !meta.is_dir() {
        return fs::remove_file(path);
    }
    if meta.dev() != device {
        *blocked = Some(path.to_path_buf());
        return Ok(());
    }
    for entry in fs::read_dir(path)? {
        remove_on_device(&entry?.path(), device, blocked)?;
    }
    match fs::remove_dir(path) {
        // Not empty: it holds a mount point, already reported.
        Err(_) if blocked.is_some() => Ok(()),
        other => other,
    }
}

/// The lock on one output folder, held until dropped (the kernel also releases it when the
/// process dies, so a killed run never leaves a folder locked).
pub struct FolderLock {
    _file: File,
}

impl FolderLock {
    /// Take the lock, waiting for the holder if there is one; `on_wait` is called once with
    /// the message naming it.
    pub fn acquire(target: &Target, on_wait: impl FnOnce(&str)) -> Result<FolderLock, String> {
        let path = target.lock_path();
        let fail = |e: io::Error| format!("{}: {e}", path.display());
        fs::create_dir_all(&target.parent)
            .map_err(|e| format!("{}: {e}", target.parent.display()))?;
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(fail)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let who = holder(&mut file);
                on_wait(&format!(
                    "waiting for {who}, which is writing {} (lock {})",
                    target.dir.display(),
                    path.display()
                ));
                file.lock().map_err(fail)?;
            }
            Err(TryLockError::Error(e)) => return Err(fail(e)),
        }
        // Say who holds it, for the next one that waits.
        file.set_len(0)
            .and_then(|_| file.rewind())
            .and_then(|_| write!(file, "{}", std::process::id()))
            .map_err(fail)?;
        Ok(FolderLock { _file: file })
    }
}

/// Who holds the lock, from the PID its holder writes into the file. A holder that has
/// just taken the lock may not have written it yet (the file names the previous holder,
/// no longer alive): then read once more.
fn holder(file: &mut File) -> String {
    for attempt in 0..2 {
        let mut text = String::new();
        let _ = file.rewind().and_then(|_| file.read_to_string(&mut text));
        if let Ok(pid) = text.trim().parse::<u32>()
            && (fault::process_alive(pid) || attempt == 1)
        {
            return format!("PID {pid}");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    "another percolate process".to_string()
}

/// Write an output folder with `write` (called with the staging folder, returning the paths
/// it wrote there) and publish it as `out_dir`; returns the published paths.
pub fn publish(
    out_dir: &Path,
    write: impl FnOnce(&Path) -> Result<Vec<PathBuf>, String>,
) -> Result<Vec<PathBuf>, String> {
    let target = Target::resolve(out_dir)?;
    target.check()?;
    let _lock = FolderLock::acquire(&target, |message| {
        eprintln!("{}", crate::diag::escape_controls_in_lines(message))
    })?;
    remove_dead_staging(&target);
    let staging = target.sibling(&format!(".new-{}", std::process::id()));
    fs::create_dir(&staging).map_err(|e| format!("{}: {e}", staging.display()))?;
    let result = write(&staging).and_then(|written| {
        finish_staging(&target, &staging, &written)?;
        Ok(written)
    });
    let written = match result {
        Ok(w) => w,
        Err(e) => {
            let _ = fs::remove_dir_all(&staging);
            return Err(e);
        }
    };
    swap_in(&target, &staging)?;
    Ok(written
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| target.dir.join(n))
        .collect())
}

/// Staging and set-aside folders of runs into this folder that died: whoever holds the lock
/// is the only live writer, so every one found is dead.
fn remove_dead_staging(target: &Target) {
    let Ok(entries) = fs::read_dir(&target.parent) else {
        return;
    };
    let mut prefix = OsString::from(".");
    prefix.push(&target.name);
    let (new, old) = (
        format!("{}.new-", prefix.to_string_lossy()),
        format!("{}.old-", prefix.to_string_lossy()),
    );
    for entry in entries.flatten() {
        let name = entry.file_name();
        let name = name.to_string_lossy();
        // `.NAME.new-PID` exactly (not the staging folder of a folder `NAME.new-x`).
        let pid = name.strip_prefix(&new).or_else(|| name.strip_prefix(&old));
        if pid.is_some_and(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit())) {
            let _ = remove_tree(&entry.path());
        }
    }
}

/// Complete the staging folder: carry over the files of the old folder that no run wrote,
/// and write the list of what this run wrote.
fn finish_staging(target: &Target, staging: &Path, written: &[PathBuf]) -> Result<(), String> {
    let names: Vec<String> = written
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    if target.dir.is_dir() {
        let ours: Vec<String> = fs::read(target.dir.join(OUTPUTS_LIST))
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
            .unwrap_or_default();
        let entries =
            fs::read_dir(&target.dir).map_err(|e| format!("{}: {e}", target.dir.display()))?;
        for entry in entries {
            let entry = entry.map_err(|e| format!("{}: {e}", target.dir.display()))?;
            let name = entry.file_name();
            let text = name.to_string_lossy();
            // Our own files, the list, and temporary files of an older version's writes.
            let temporary = text.starts_with('.') && text.ends_with(".tmp");
            if ours.iter().any(|o| *o == text)
                || text == OUTPUTS_LIST
                || temporary
                || staging.join(&name).exists()
            {
                continue;
            }
            link_tree(&entry.path(), &staging.join(&name))
                .map_err(|e| format!("carrying {} over: {e}", entry.path().display()))?;
        }
    }
    let list = staging.join(OUTPUTS_LIST);
    let json = serde_json::to_vec_pretty(&names).map_err(|e| e.to_string())?;
    fs::write(&list, json).map_err(|e| format!("{}: {e}", list.display()))?;
    // The new folder keeps the old one's permissions (e.g. a group-writable folder).
    if let Ok(meta) = fs::metadata(&target.dir) {
        let _ = fs::set_permissions(staging, meta.permissions());
    }
    Ok(())
}

/// Recreate `from` at `to`: folders recursively, files as hard links (copies when links are
/// impossible), symbolic links as links.
fn link_tree(from: &Path, to: &Path) -> io::Result<()> {
    let meta = fs::symlink_metadata(from)?;
    if meta.is_dir() {
        fs::create_dir(to)?;
        for entry in fs::read_dir(from)? {
            let entry = entry?;
            link_tree(&entry.path(), &to.join(entry.file_name()))?;
        }
        Ok(())
    } else if meta.file_type().is_symlink() {
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(fs::read_link(from)?, to)
        }
        #[cfg(not(unix))]
        {
            fs::copy(from, to).map(|_| ())
        }
    } else {
        fs::hard_link(from, to).or_else(|_| fs::copy(from, to).map(|_| ()))
    }
}

/// Replace `target.dir` by `staging`, then delete the old folder.
fn swap_in(target: &Target, staging: &Path) -> Result<(), String> {
    let shown = target.dir.display();
    if !target.dir.exists() {
        return fs::rename(staging, &target.dir).map_err(|e| {
            let _ = fs::remove_dir_all(staging);
            format!("moving the new outputs into {shown}: {e}")
        });
    }
    // `staging` holds the old folder after an exchange.
    let old = match exchange(staging, &target.dir) {
        Ok(()) => staging.to_path_buf(),
        Err(_) => {
            let aside = target.sibling(&format!(".old-{}", std::process::id()));
            if let Err(e) = fs::rename(&target.dir, &aside) {
                let _ = fs::remove_dir_all(staging);
                return Err(format!(
                    "cannot replace {shown} ({e}); is it a mount point, or open in a program \
                     that locks it? The previous outputs are unchanged"
                ));
            }
            if let Err(e) = fs::rename(staging, &target.dir) {
                let _ = fs::rename(&aside, &target.dir);
                let _ = fs::remove_dir_all(staging);
                return Err(format!("moving the new outputs into {shown}: {e}"));
            }
            aside
        }
    };
    // The new folder is in place; a failure to delete the old one only leaves it for the
    // next run into this folder to delete.
    if let Err(e) = remove_tree(&old) {
        eprintln!(
            "{}",
            crate::diag::escape_controls_in_lines(&format!(
                "warning: deleting the previous outputs {}: {e}",
                old.display()
            ))
        );
    }
    Ok(())
}

/// Exchange two paths atomically (Linux `renameat2(RENAME_EXCHANGE)`).
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let a = CString::new(a.as_os_str().as_bytes()).map_err(io::Error::other)?;
    let b = CString::new(b.as_os_str().as_bytes()).map_err(io::Error::other)?;
    // SAFETY: both are valid NUL-terminated paths; AT_FDCWD resolves them as given.
    let rc = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> io::Result<()> {
    Err(io::Error::from(io::ErrorKind::Unsupported))
}

/// Write one file into a staging folder (through the test fault hook). A path that climbs
/// out (`..`) is refused: whatever its origin, an output stays in its folder.
pub fn write_staged(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if path.components().any(|c| matches!(c, Component::ParentDir)) {
        return Err(format!(
            "{}: an output file name may not climb out of its folder",
            path.display()
        ));
    }
    fault::before_write(path)
        .and_then(|_| crate::tables::write_atomic(path, bytes))
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_spellings_of_one_folder_are_one_target() {
        let base = std::env::temp_dir().join(format!("percolate-publish-{}", std::process::id()));
        fs::create_dir_all(base.join("a")).unwrap();
        let direct = Target::resolve(&base.join("out")).unwrap();
        let detour = Target::resolve(&base.join("a/../out")).unwrap();
        let missing = Target::resolve(&base.join("nope/../out")).unwrap();
        assert_eq!(direct, detour);
        assert_eq!(direct, missing);
        assert_eq!(direct.lock_path(), direct.parent.join(".out.lock"));
        assert!(Target::resolve(Path::new("/")).is_err());
        let _ = fs::remove_dir_all(&base);
    }
}
