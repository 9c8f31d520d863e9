//! The content-addressed store: one folder per stage key under the cache root.
//!
//! An entry is written into a temporary folder and renamed into place, so a reader sees
//! either nothing or a complete entry. Its `manifest.json` lists every file with its
//! blake3; a reader verifies all of them, and a mismatch makes the entry a miss (with a
//! warning) that the runner recomputes and replaces — a corrupt entry is never trusted.
//!
//! Everything in the cache is untrusted input: a manifest is parsed and validated by
//! [`Manifest::parse`] (bounded size and file count, plain file names, well-formed hashes)
//! before any name in it becomes a path, and anything at an entry's or a shard's place that
//! is not a real folder (a file, a symbolic link, a loop, a folder without a manifest) is
//! damage: the entry is a miss that the next write repairs by removing the damage — renamed
//! aside, then deleted without following symbolic links — so it warns once, not every run.
//!
//! Concurrent runs on one cache are safe: equal keys mean equal content, so when two
//! writers race the first rename wins and the second verifies the winner's entry and drops
//! its own; entries are removed only by renaming them aside first (`.trash-…`), so a reader
//! never sees a half-deleted entry; and the temporary folders of dead writers (see
//! [`fault::writer_of`]: a lock file held with flock, else host and age) are deleted by the
//! next run. A hit touches the manifest's modification
//! time, which is the "last use" of `percolate cache ls` and `gc`.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::fault;
use super::key::StageKey;

/// The outputs of one stage: named files (Parquet tables, JSON values).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Artifacts {
    pub files: BTreeMap<String, Vec<u8>>,
    /// Seconds the stage took when it was computed (kept in the manifest, so a cache hit
    /// reports the original compute time as `wall_s`).
    pub compute_seconds: f64,
}

impl Artifacts {
    pub fn insert(&mut self, name: &str, bytes: Vec<u8>) {
        self.files.insert(name.to_string(), bytes);
    }
    pub fn get(&self, name: &str) -> Option<&[u8]> {
        self.files.get(name).map(Vec::as_slice)
    }
}

/// The file of an entry that lists the others.
const MANIFEST: &str = "manifest.json";
/// Bounds of a manifest read from the cache: far above any real one (a stage writes a few
/// tables), low enough that a crafted one cannot exhaust memory.
const MANIFEST_MAX_BYTES: u64 = 1 << 20;
const MANIFEST_MAX_FILES: usize = 1000;
const NAME_MAX_BYTES: usize = 255;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    stage: String,
    key: String,
    compute_seconds: f64,
    /// file name → blake3 hex of its bytes.
    files: BTreeMap<String, String>,
}

impl Manifest {
    /// Parse a manifest read from the entry of `key`, and validate it as data: the one way
    /// a manifest's names become paths.
    fn parse(bytes: &[u8], key: &str) -> Result<Manifest, String> {
        let manifest: Manifest =
            serde_json::from_slice(bytes).map_err(|e| format!("unreadable manifest ({e})"))?;
        if manifest.key != key {
            return Err("manifest names another key".into());
        }
        if manifest.stage.is_empty()
            || manifest.stage.len() > NAME_MAX_BYTES
            || manifest.stage.chars().any(char::is_control)
        {
            return Err("manifest has no valid stage name".into());
        }
        if !(manifest.compute_seconds.is_finite() && manifest.compute_seconds >= 0.0) {
            return Err("manifest's compute time is not a finite non-negative number".into());
        }
        if manifest.files.len() > MANIFEST_MAX_FILES {
            return Err(format!(
                "manifest lists {} files (at most {MANIFEST_MAX_FILES})",
                manifest.files.len()
            ));
        }
        for (name, hash) in &manifest.files {
            check_file_name(name).map_err(|e| format!("manifest lists {e}"))?;
            if hash.len() != 64 || !hash.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f')) {
                return Err(format!(
                    "manifest gives `{}` a malformed hash (64 lowercase hex digits expected)",
                    name.escape_debug()
                ));
            }
        }
        Ok(manifest)
    }
}

/// Is `name` a plain file name an entry may hold (and an output folder receive)? Not empty,
/// at most 255 bytes, no separator, not `.`/`..`, no control character, not the manifest.
pub fn check_file_name(name: &str) -> Result<(), String> {
    let shown = name.escape_debug();
    let problem = if name.is_empty() {
        "is empty"
    } else if name.len() > NAME_MAX_BYTES {
        "is longer than 255 bytes"
    } else if name == "." || name == ".." {
        "is a folder reference"
    } else if name.contains(['/', '\\']) {
        "contains a path separator"
    } else if name.chars().any(char::is_control) {
        "contains a control character"
    } else if name == MANIFEST {
        "is the manifest's own name"
    } else {
        return Ok(());
    };
    Err(format!(
        "the file name `{shown}`, which {problem} (a plain file name is expected)"
    ))
}

/// Outcome of a cache lookup.
pub enum Lookup {
    Hit(Artifacts),
    Miss,
    /// The entry exists but failed verification; the message says why.
    Corrupt(String),
}

/// One published entry, as `percolate cache ls` shows it.
#[derive(Clone, Debug)]
pub struct EntryInfo {
    pub key: String,
    /// The stage that wrote it (from its manifest; `?` if the manifest is unreadable).
    pub stage: String,
    /// Bytes of every file in the entry.
    pub bytes: u64,
    /// Last time a run used it (the manifest's modification time, touched on every hit).
    pub last_used: SystemTime,
    pub path: PathBuf,
}

/// A temporary folder in the cache: an entry being written, or one set aside for deletion.
#[derive(Clone, Debug)]
pub struct TempInfo {
    pub path: PathBuf,
    /// Its writer (`PID 123 on node7`); a folder being deleted has none.
    pub writer: String,
    pub alive: bool,
}

/// The cache root (`cache/`, `--cache DIR` or `PERCOLATE_CACHE`).
#[derive(Clone, Debug)]
pub struct Store {
    root: PathBuf,
}

impl Store {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Store { root: root.into() }
    }

    /// The cache a command uses: `--cache DIR`, else `PERCOLATE_CACHE`, else `./cache`. An
    /// empty `PERCOLATE_CACHE` counts as unset (`PERCOLATE_CACHE= percolate …` is how a
    /// shell clears it); the `--cache` parser refuses an empty value.
    pub fn located(flag: Option<&Path>) -> Store {
        let root = flag
            .map(Path::to_path_buf)
            .or_else(|| {
                std::env::var_os("PERCOLATE_CACHE")
                    .filter(|v| !v.is_empty())
                    .map(PathBuf::from)
            })
            .unwrap_or_else(|| PathBuf::from("cache"));
        Store::new(root)
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    fn entry_dir(&self, key: &StageKey) -> PathBuf {
        self.entry_dir_of(&key.hex())
    }

    fn entry_dir_of(&self, hex: &str) -> PathBuf {
        self.root.join(&hex[..2]).join(hex)
    }

    /// Can this path be a cache? Checked before any work: it is not empty, and neither the
    /// root nor its nearest existing ancestor may be a regular file.
    pub fn check_root(&self) -> Result<(), String> {
        if self.root.as_os_str().is_empty() {
            return Err(
                "the cache path is empty; pass --cache DIR (or set PERCOLATE_CACHE) \
                        to a folder, or leave both unset for ./cache"
                    .into(),
            );
        }
        let mut path = self.root.as_path();
        loop {
            match fs::metadata(path) {
                Ok(m) if m.is_dir() => return Ok(()),
                Ok(_) => {
                    return Err(if path == self.root {
                        format!(
                            "the cache path {} is a file, not a folder; pass --cache DIR (or \
                             set PERCOLATE_CACHE) to a folder, or remove the file",
                            self.root.display()
                        )
                    } else {
                        format!(
                            "the cache path {} lies under {}, which is a file, not a folder",
                            self.root.display(),
                            path.display()
                        )
                    });
                }
                Err(_) => match path.parent() {
                    Some(p) if !p.as_os_str().is_empty() => path = p,
                    _ => return Ok(()),
                },
            }
        }
    }

    /// Can entries be written here? Creates the root if needed and a probe folder in it
    /// (then removed), for commands whose only product is the cache (`run --point`).
    pub fn check_writable(&self) -> Result<(), String> {
        self.check_root()?;
        let fail = |e: io::Error| {
            format!(
                "the cache {} cannot be written ({e}); `run --point` stores its results only \
                 there: pass --cache DIR to a writable folder",
                self.root.display()
            )
        };
        fs::create_dir_all(&self.root).map_err(fail)?;
        let probe = unique_dir_name(&self.root, ".probe");
        fs::create_dir(&probe).map_err(fail)?;
        fs::remove_dir(&probe).map_err(fail)
    }

    /// Does the cache hold a verified entry of the key `hex` (as a [`StageRecord`] names
    /// it)? Does not count as a use.
    ///
    /// [`StageRecord`]: super::runner::StageRecord
    pub fn holds(&self, hex: &str) -> bool {
        hex.len() == 64
            && hex.bytes().all(|b| b.is_ascii_hexdigit())
            && matches!(self.read(hex), Lookup::Hit(_))
    }

    /// Read and verify an entry, and record the use (a hit touches the manifest).
    pub fn get(&self, key: &StageKey) -> Lookup {
        let lookup = self.read(&key.hex());
        if matches!(lookup, Lookup::Hit(_)) {
            touch(&self.entry_dir(key).join(MANIFEST));
        }
        lookup
    }

    /// Read and verify an entry. A reader racing a writer sees a miss or a hit, never a
    /// false corruption: entries appear by one rename and are only ever removed by renaming
    /// them away, so a file missing under a manifest that is itself gone (or changed) means
    /// the entry moved, and the read is retried once or counted a miss.
    fn read(&self, key: &str) -> Lookup {
        let mut lookup = self.read_once(key);
        for _ in 0..2 {
            match lookup {
                ReadOnce::Moved => lookup = self.read_once(key),
                _ => break,
            }
        }
        match lookup {
            ReadOnce::Done(l) => l,
            ReadOnce::Moved => Lookup::Miss,
        }
    }

    fn read_once(&self, key: &str) -> ReadOnce {
        let dir = self.entry_dir_of(key);
        let shard = dir.parent().expect("entry has a parent");
        let manifest_path = dir.join(MANIFEST);
        let corrupt = |message: String| ReadOnce::Done(Lookup::Corrupt(message));
        // Only real folders lead to an entry: nothing is a miss, anything else is damage.
        for (path, what) in [(shard, "cache shard"), (dir.as_path(), "cache entry")] {
            match fs::symlink_metadata(path) {
                Ok(m) if m.is_dir() => {}
                Ok(m) => {
                    return corrupt(format!(
                        "{} is {} where a {what} folder belongs",
                        path.display(),
                        kind(&m)
                    ));
                }
                Err(e) if e.kind() == io::ErrorKind::NotFound => {
                    return ReadOnce::Done(Lookup::Miss);
                }
                Err(e) => return corrupt(format!("{}: {e}", path.display())),
            }
        }
        let text = match read_regular(&manifest_path, MANIFEST_MAX_BYTES) {
            Ok(t) => t,
            // Entries appear whole by one rename: a folder without a manifest is damage,
            // unless it has just been moved away or replaced.
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                return match fs::symlink_metadata(&manifest_path) {
                    Ok(_) => ReadOnce::Moved,
                    Err(_) if fs::symlink_metadata(&dir).is_err() => ReadOnce::Moved,
                    Err(_) => corrupt(format!("{} has no {MANIFEST}", dir.display())),
                };
            }
            Err(e) => return corrupt(format!("{}: {e}", manifest_path.display())),
        };
        let manifest = match Manifest::parse(&text, key) {
            Ok(m) => m,
            Err(why) => return corrupt(format!("{}: {why}", manifest_path.display())),
        };
        let mut artifacts = Artifacts {
            compute_seconds: manifest.compute_seconds,
            ..Default::default()
        };
        for (name, hash) in &manifest.files {
            let path = dir.join(name);
            let bytes = match read_regular(&path, u64::MAX) {
                Ok(b) => b,
                Err(e) if e.kind() == io::ErrorKind::NotFound => {
                    // Moved away or replaced while we read it, or really damaged?
                    return match fs::read(&manifest_path) {
                        Ok(now) if now == text => corrupt(format!("{}: {e}", path.display())),
                        _ => ReadOnce::Moved,
                    };
                }
                Err(e) => return corrupt(format!("{}: {e}", path.display())),
            };
            if blake3::hash(&bytes).to_hex().as_str() != hash {
                return corrupt(format!(
                    "{}: content does not match its manifest hash",
                    path.display()
                ));
            }
            artifacts.files.insert(name.clone(), bytes);
        }
        ReadOnce::Done(Lookup::Hit(artifacts))
    }

    /// Write an entry atomically: into a temporary folder `.tmp-KEY-PID-N` beside it, then
    /// one rename. If another process published the same key meanwhile, its entry is
    /// verified and kept (equal keys mean equal content) and ours is removed; a corrupt
    /// entry is renamed aside and replaced. A published entry is never deleted in place.
    pub fn put(&self, stage: &str, key: &StageKey, artifacts: &Artifacts) -> io::Result<()> {
        let dir = self.entry_dir(key);
        let shard = dir.parent().expect("entry has a parent");
        self.make_shard(shard)?;
        let (tmp, claim) = claim_dir(shard, &format!(".tmp-{}", key.hex()))?;
        let result = self.fill_and_publish(stage, key, artifacts, &tmp, &dir);
        if fs::symlink_metadata(&tmp).is_ok() {
            let _ = fs::remove_dir_all(&tmp);
        }
        drop(claim);
        result
    }

    /// Create the shard folder; anything else in its place (a file, a symbolic link) is
    /// damage, removed first.
    fn make_shard(&self, shard: &Path) -> io::Result<()> {
        fs::create_dir_all(&self.root)?;
        match fs::symlink_metadata(shard) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(_) => remove_aside(shard)?,
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(e),
        }
        match fs::create_dir(shard) {
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Ok(()),
            other => other,
        }
    }

    fn fill_and_publish(
        &self,
        stage: &str,
        key: &StageKey,
        artifacts: &Artifacts,
        tmp: &Path,
        dir: &Path,
    ) -> io::Result<()> {
        let mut files = BTreeMap::new();
        for (name, bytes) in &artifacts.files {
            check_file_name(name).map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
            let path = tmp.join(name);
            fault::before_write(&path)?;
            fs::write(path, bytes)?;
            files.insert(name.clone(), blake3::hash(bytes).to_hex().to_string());
        }
        let manifest = Manifest {
            stage: stage.to_string(),
            key: key.hex(),
            compute_seconds: artifacts.compute_seconds,
            files,
        };
        let json = serde_json::to_vec_pretty(&manifest).map_err(io::Error::other)?;
        let manifest_path = tmp.join(MANIFEST);
        fault::before_write(&manifest_path)?;
        fs::write(manifest_path, json)?;
        let mut last = None;
        for _ in 0..4 {
            match fs::rename(tmp, dir) {
                Ok(()) => return Ok(()),
                // The entry exists (rename onto a non-empty folder fails): someone else
                // published it, or it is damage (also a file or a symbolic link).
                Err(e) if fs::symlink_metadata(dir).is_ok() => {
                    match self.read(&key.hex()) {
                        Lookup::Hit(_) => return Ok(()),
                        Lookup::Miss => {}
                        Lookup::Corrupt(_) => self.remove_dir(dir)?,
                    }
                    last = Some(e);
                }
                Err(e) => return Err(e),
            }
        }
        Err(last.unwrap_or_else(|| io::Error::other("cache entry kept changing")))
    }

    /// Does a verified entry exist (for `percolate plan`)? Does not count as a use.
    pub fn contains(&self, key: &StageKey) -> bool {
        matches!(self.read(&key.hex()), Lookup::Hit(_))
    }

    /// Remove an entry (or whatever damage is in its place): see [`remove_aside`].
    fn remove_dir(&self, dir: &Path) -> io::Result<()> {
        remove_aside(dir)
    }

    /// Every published entry (manifests are read, content is not verified).
    pub fn entries(&self) -> Vec<EntryInfo> {
        let mut entries = Vec::new();
        for dir in self.entry_folders() {
            let manifest_path = dir.join(MANIFEST);
            let key = dir.file_name().unwrap().to_string_lossy().into_owned();
            let stage = read_regular(&manifest_path, MANIFEST_MAX_BYTES)
                .ok()
                .and_then(|t| Manifest::parse(&t, &key).ok())
                .map(|m| m.stage)
                .unwrap_or_else(|| "?".to_string());
            let last_used = fs::metadata(&manifest_path)
                .or_else(|_| fs::metadata(&dir))
                .and_then(|m| m.modified())
                .unwrap_or(SystemTime::UNIX_EPOCH);
            entries.push(EntryInfo {
                key,
                stage,
                bytes: folder_bytes(&dir),
                last_used,
                path: dir,
            });
        }
        entries
    }

    /// Delete a published entry (for `cache gc`); a concurrent reader sees a miss.
    pub fn remove(&self, entry: &EntryInfo) -> io::Result<()> {
        self.remove_dir(&entry.path)
    }

    /// Temporary folders (`.tmp-…` being written, `.trash-…` being deleted) in the root and
    /// the shards, with their writer and whether it may still be writing (see
    /// [`fault::writer_of`]; a folder set aside for deletion is garbage whoever deletes it).
    pub fn temporaries(&self) -> Vec<TempInfo> {
        let mut found = Vec::new();
        for folder in std::iter::once(self.root.clone()).chain(self.shards()) {
            let Ok(items) = fs::read_dir(&folder) else {
                continue;
            };
            for item in items.flatten() {
                let name = item.file_name().to_string_lossy().into_owned();
                // `.tmp-KEY-PID-N`: the pid is the second field from the end.
                let pid = name.rsplit('-').nth(1).and_then(|p| p.parse::<u32>().ok());
                if name.starts_with(".trash-") {
                    found.push(TempInfo {
                        path: item.path(),
                        writer: String::new(),
                        alive: false,
                    });
                } else if name.starts_with(".tmp-") && !name.ends_with(".lock") {
                    let writer = fault::writer_of(&item.path(), pid);
                    found.push(TempInfo {
                        path: item.path(),
                        writer: writer.who,
                        alive: writer.alive,
                    });
                }
            }
        }
        found
    }

    /// Delete the temporary folders of dead writers (a killed run leaves its half-written
    /// entry) and lock files left without a folder; never follows symbolic links. Returns
    /// how many folders were removed.
    pub fn remove_dead_temporaries(&self) -> usize {
        let removed = self
            .temporaries()
            .into_iter()
            .filter(|t| !t.alive && remove_tree(&t.path).is_ok())
            .inspect(|t| {
                let _ = fs::remove_file(fault::lock_path(&t.path));
            })
            .count();
        for shard in self.shards() {
            let Ok(items) = fs::read_dir(&shard) else {
                continue;
            };
            for item in items.flatten() {
                let name = item.file_name().to_string_lossy().into_owned();
                if let Some(folder) = name.strip_suffix(".lock")
                    && name.starts_with(".tmp-")
                    && fs::symlink_metadata(shard.join(folder)).is_err()
                    && !fault::writer_of(&shard.join(folder), None).alive
                {
                    let _ = fs::remove_file(item.path());
                }
            }
        }
        removed
    }

    fn shards(&self) -> Vec<PathBuf> {
        let Ok(items) = fs::read_dir(&self.root) else {
            return Vec::new();
        };
        let mut shards: Vec<PathBuf> = items
            .flatten()
            .filter(|i| {
                let name = i.file_name();
                let name = name.to_string_lossy();
                name.len() == 2
                    && name.chars().all(|c| c.is_ascii_hexdigit())
                    && i.file_type().is_ok_and(|t| t.is_dir())
            })
            .map(|i| i.path())
            .collect();
        shards.sort();
        shards
    }

    fn entry_folders(&self) -> Vec<PathBuf> {
        let mut folders = Vec::new();
        for shard in self.shards() {
            let Ok(items) = fs::read_dir(&shard) else {
                continue;
            };
            let mut here: Vec<PathBuf> = items
                .flatten()
                .filter(|i| {
                    let name = i.file_name();
                    let name = name.to_string_lossy();
                    name.len() == 64
                        && name.chars().all(|c| c.is_ascii_hexdigit())
                        && i.file_type().is_ok_and(|t| t.is_dir())
                })
                .map(|i| i.path())
                .collect();
            here.sort();
            folders.extend(here);
        }
        folders
    }
}

enum ReadOnce {
    Done(Lookup),
    /// The entry was moved or replaced while being read.
    Moved,
}

/// Record a use: set the file's modification time to now (errors ignored: a read-only cache
/// still serves hits).
fn touch(path: &Path) {
    if let Ok(file) = fs::OpenOptions::new().append(true).open(path) {
        let _ = file.set_modified(SystemTime::now());
    }
}

fn folder_bytes(dir: &Path) -> u64 {
    let Ok(items) = fs::read_dir(dir) else {
        return 0;
    };
    items
        .flatten()
        .filter_map(|i| i.metadata().ok())
        .map(|m| if m.is_dir() { 0 } else { m.len() })
        .sum()
}

/// `PREFIX-PID-N` for the first N that does not exist yet (not created).
fn unique_dir_name(parent: &Path, prefix: &str) -> PathBuf {
    let pid = std::process::id();
    (0u32..)
        .map(|n| parent.join(format!("{prefix}-{pid}-{n}")))
        .find(|p| fs::symlink_metadata(p).is_err())
        .expect("some name is free")
}

/// Claim and create `PREFIX-PID-N` for the first N free: its lock file first (created
/// exclusively, which settles races between threads), then the folder.
fn claim_dir(parent: &Path, prefix: &str) -> io::Result<(PathBuf, fault::WriterLock)> {
    let pid = std::process::id();
    for n in 0u32..10_000 {
        let path = parent.join(format!("{prefix}-{pid}-{n}"));
        let claim = match fault::WriterLock::claim(&path) {
            Ok(c) => c,
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        };
        match fs::create_dir(&path) {
            Ok(()) => return Ok((path, claim)),
            // Left by a dead process that had this PID: another name.
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::other("no free temporary folder name"))
}

/// Read a regular file of at most `cap` bytes; a symbolic link, a folder or a device is
/// refused (an entry's files are never links: a link could lead out of the cache).
fn read_regular(path: &Path, cap: u64) -> io::Result<Vec<u8>> {
    let meta = fs::symlink_metadata(path)?;
    if !meta.is_file() {
        return Err(io::Error::other(format!(
            "{} where a file belongs",
            kind(&meta)
        )));
    }
    if meta.len() > cap {
        return Err(io::Error::other(format!(
            "{} bytes, more than the {cap} allowed",
            meta.len()
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    fs::File::open(path)?.take(cap).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// What a file system object is, for messages.
fn kind(meta: &fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_symlink() {
        "a symbolic link"
    } else if t.is_dir() {
        "a folder"
    } else if t.is_file() {
        "a file"
    } else {
        "a special file"
    }
}

/// Remove `path` (an entry, or damage in a place the cache owns): rename it aside to
/// `.trash-NAME-PID-N` (readers then see a miss), then delete it without following symbolic
/// links. A failure to delete only leaves the trash for the next run.
fn remove_aside(path: &Path) -> io::Result<()> {
    let parent = path.parent().expect("a cache path has a parent");
    let name = path
        .file_name()
        .expect("a cache path has a name")
        .to_string_lossy();
    let trash = unique_dir_name(parent, &format!(".trash-{name}"));
    match fs::rename(path, &trash) {
        Ok(()) => {
            let _ = remove_tree(&trash);
            Ok(())
        }
        // Someone else removed or replaced it first.
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

/// Delete a file, a symbolic link (the link, not its target) or a folder tree.
fn remove_tree(path: &Path) -> io::Result<()> {
    if fs::symlink_metadata(path)?.is_dir() {
        fs::remove_dir_all(path)
    } else {
        fs::remove_file(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_root(tag: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("percolate-store-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn roundtrip_and_corruption_is_detected() {
        let store = Store::new(temp_root("rt"));
        let key = StageKey::of("test", 1, "hello", &[]);
        assert!(matches!(store.get(&key), Lookup::Miss));
        let mut a = Artifacts {
            compute_seconds: 1.5,
            ..Default::default()
        };
        a.insert("x.bin", vec![1, 2, 3]);
        store.put("test", &key, &a).unwrap();
        match store.get(&key) {
            Lookup::Hit(b) => assert_eq!(a, b),
            _ => panic!("expected a hit"),
        }
        // Flip one byte of the stored file: the manifest check must reject it.
        let file = store.entry_dir(&key).join("x.bin");
        fs::write(&file, [1, 2, 4]).unwrap();
        assert!(matches!(store.get(&key), Lookup::Corrupt(_)));
        // Rewriting repairs it.
        store.put("test", &key, &a).unwrap();
        assert!(store.contains(&key));
        let _ = fs::remove_dir_all(store.root());
    }

    #[test]
    fn threads_racing_on_one_key_see_hits_only_and_leave_no_temporaries() {
        let store = Store::new(temp_root("threads"));
        let key = StageKey::of("test", 1, "race", &[]);
        let mut a = Artifacts::default();
        a.insert("x.bin", vec![7; 50_000]);
        std::thread::scope(|scope| {
            for _ in 0..4 {
                scope.spawn(|| {
                    for _ in 0..50 {
                        store.put("test", &key, &a).unwrap();
                        match store.get(&key) {
                            Lookup::Hit(b) => assert_eq!(a, b),
                            Lookup::Miss => panic!("miss after put"),
                            Lookup::Corrupt(why) => panic!("false corruption: {why}"),
                        }
                    }
                });
            }
        });
        assert!(store.temporaries().is_empty());
        assert_eq!(store.entries().len(), 1);
        let _ = fs::remove_dir_all(store.root());
    }

    #[test]
    fn a_file_as_cache_root_is_refused_and_dead_temporaries_are_removed() {
        let root = temp_root("root");
        fs::create_dir_all(&root).unwrap();
        let file = root.join("file");
        fs::write(&file, "x").unwrap();
        assert!(Store::new(&file).check_root().is_err());
        assert!(Store::new(file.join("below")).check_root().is_err());
        assert!(Store::new(root.join("new")).check_root().is_ok());
        // A folder whose lock nobody holds and that names this host is dead; one we hold
        // is alive; one without a lock file (writer unknown) is kept until it is old.
        let store = Store::new(root.join("cache"));
        let shard = store.root().join("ab");
        fs::create_dir_all(&shard).unwrap();
        let dead = shard.join(".tmp-ab12-4294967294-0");
        drop(fault::WriterLock::claim(&dead).unwrap());
        fs::write(
            fault::lock_path(&dead),
            format!("{} 4294967294\n", fault::host_name()),
        )
        .unwrap();
        fs::create_dir(&dead).unwrap();
        let ours = shard.join(format!(".tmp-ab12-{}-0", std::process::id()));
        let _claim = fault::WriterLock::claim(&ours).unwrap();
        fs::create_dir(&ours).unwrap();
        let unknown = shard.join(".tmp-ab12-4294967293-0");
        fs::create_dir(&unknown).unwrap();
        assert_eq!(store.remove_dead_temporaries(), 1);
        assert!(!dead.exists() && !fault::lock_path(&dead).exists());
        assert!(ours.exists() && unknown.exists());
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn a_manifest_is_validated_before_any_name_becomes_a_path() {
        let store = Store::new(temp_root("names"));
        let key = StageKey::of("test", 1, "names", &[]);
        let mut a = Artifacts::default();
        a.insert("x.bin", vec![1, 2, 3]);
        store.put("test", &key, &a).unwrap();
        let manifest = store.entry_dir(&key).join(MANIFEST);
        let good = fs::read_to_string(&manifest).unwrap();
        let hash = blake3::hash(&[1, 2, 3]).to_hex().to_string();
        let crafted = [
            good.replace("\"x.bin\"", "\"../x.bin\""),
            good.replace("\"x.bin\"", "\"/etc/x.bin\""),
            good.replace("\"x.bin\"", "\"..\""),
            good.replace("\"x.bin\"", "\"a\\\\b\""),
            good.replace("\"x.bin\"", "\"x\\u0000.bin\""),
            good.replace("\"x.bin\"", "\"x\\n.bin\""),
            good.replace("\"x.bin\"", "\"\""),
            good.replace("\"x.bin\"", &format!("\"{}\"", "x".repeat(300))),
            good.replace(&hash, "zz"),
            good.replace("\"compute_seconds\"", "\"extra\": 1, \"compute_seconds\""),
            format!(
                "{{\"stage\":\"test\",\"key\":\"{}\",\"compute_seconds\":0,\"files\":{{{}}}}}",
                key.hex(),
                (0..=MANIFEST_MAX_FILES)
                    .map(|i| format!("\"f{i}\":\"{hash}\""))
                    .collect::<Vec<_>>()
                    .join(",")
            ),
            " ".repeat(MANIFEST_MAX_BYTES as usize + 1),
        ];
        for text in crafted {
            assert_ne!(text, good);
            fs::write(&manifest, &text).unwrap();
            assert!(
                matches!(store.get(&key), Lookup::Corrupt(_)),
                "accepted {}",
                &text[..text.len().min(200)]
            );
            // The next write repairs it.
            store.put("test", &key, &a).unwrap();
            assert!(matches!(store.get(&key), Lookup::Hit(_)));
        }
        // A stage cannot write such a name either.
        let mut bad = Artifacts::default();
        bad.insert("../x.bin", vec![1]);
        let other = StageKey::of("test", 1, "bad", &[]);
        assert!(store.put("test", &other, &bad).is_err());
        assert!(store.temporaries().is_empty());
        let _ = fs::remove_dir_all(store.root());
    }
}
