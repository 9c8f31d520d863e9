//! The cache and the output folders as untrusted input, with the real binary: crafted
//! manifests, damaged entries and shards, a `--point` task that cannot store its point,
//! writer liveness by lock files, mount points and links inside an output folder, an empty
//! cache path and an unwritable `--out`.
//!
//! Tests that need a real read-only or full file system, or a mount inside an output
//! folder, run the binary in a private mount namespace (`unshare -m`); where that is not
//! permitted they say so and skip.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, SystemTime};

const TINY: &str = r#"
name = "tiny"
seed = 1
let Bo = 8
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
bed { particle = large  box = [4, 4, 8] * d_l  solid_fraction = 0.6 }
percolation { fines = fine  count = 30  release = d_f + d_l  until = 300 t_g  dt = 0.1 t_c }
sweep Bo = [4, 8]
measure trap_depth { below = -2 d_l  bins = 20 }
measure collisions
"#;

fn temp_dir(tag: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("percolate-untrusted-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let dir = dir.canonicalize().unwrap();
    std::fs::write(dir.join("tiny.scn"), TINY).unwrap();
    dir
}

fn command(dir: &Path, args: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_percolate"));
    command
        .args(args)
        .current_dir(dir)
        .env_remove("PERCOLATE_CACHE")
        .env_remove("PERCOLATE_TEST_FAIL_WRITE_AFTER")
        .env_remove("PERCOLATE_TEST_PAUSE_WRITE_AFTER");
    command
}

fn percolate(dir: &Path, args: &[&str]) -> Output {
    command(dir, args).output().expect("binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn warnings(output: &Output) -> Vec<String> {
    text(&output.stderr)
        .lines()
        .filter(|l| l.contains("warning"))
        .map(str::to_string)
        .collect()
}

/// Every path under `dir`, relative, without following links (links as "<link>").
fn tree(dir: &Path) -> BTreeMap<String, String> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
        let Ok(items) = std::fs::read_dir(dir) else {
            return;
        };
        for item in items.flatten() {
            let path = item.path();
            let name = path
                .strip_prefix(base)
                .unwrap()
                .to_string_lossy()
                .into_owned();
            let meta = std::fs::symlink_metadata(&path).unwrap();
            if meta.file_type().is_symlink() {
                out.insert(name, "<link>".into());
            } else if meta.is_dir() {
                out.insert(name, "<dir>".into());
                walk(base, &path, out);
            } else {
                let bytes = std::fs::read(&path).unwrap_or_default();
                out.insert(name, blake3::hash(&bytes).to_hex().to_string());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The published entries of a cache: `(shard, key)` folders.
fn entries(cache: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for shard in std::fs::read_dir(cache).unwrap().flatten() {
        let name = shard.file_name().to_string_lossy().into_owned();
        if name.len() != 2 || !shard.path().is_dir() {
            continue;
        }
        for entry in std::fs::read_dir(shard.path()).unwrap().flatten() {
            if entry.file_name().len() == 64 && entry.path().is_dir() {
                found.push(entry.path());
            }
        }
    }
    found.sort();
    found
}

fn manifest(entry: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(entry.join("manifest.json")).unwrap()).unwrap()
}

const RUN: [&str; 4] = ["run", "tiny.scn", "-q", "--out"];

/// `run tiny.scn -q --out OUT --cache CACHE`, which must succeed.
fn run_ok(dir: &Path, out: &str, cache: &str) -> Output {
    let mut args = RUN.to_vec();
    args.extend([out, "--cache", cache]);
    let run = percolate(dir, &args);
    assert!(run.status.success(), "{}", text(&run.stderr));
    run
}

fn same_tables(dir: &Path, a: &str, b: &str) {
    let diff = percolate(dir, &["diff", a, b]);
    assert!(
        diff.status.success(),
        "{a} and {b} differ: {}{}",
        text(&diff.stdout),
        text(&diff.stderr)
    );
}

/// Can this process make private mount namespaces with tmpfs and bind mounts?
fn mounts_permitted() -> Result<(), String> {
    let probe = Command::new("unshare")
        .args(["-m", "sh", "-c", "mount -t tmpfs tmpfs /mnt"])
        .output();
    match probe {
        Ok(o) if o.status.success() => Ok(()),
        Ok(o) => Err(text(&o.stderr).trim().to_string()),
        Err(e) => Err(format!("unshare: {e}")),
    }
}

/// Run `script` with `sh` in a private mount namespace (its mounts vanish with it), in
/// `dir`, with `$P` the binary.
fn in_namespace(dir: &Path, script: &str) -> Output {
    Command::new("unshare")
        .args(["-m", "sh", "-c", script])
        .current_dir(dir)
        .env("P", env!("CARGO_BIN_EXE_percolate"))
        .env_remove("PERCOLATE_CACHE")
        .env_remove("PERCOLATE_TEST_FAIL_WRITE_AFTER")
        .env_remove("PERCOLATE_TEST_PAUSE_WRITE_AFTER")
        .output()
        .expect("unshare runs")
}

#[test]
fn a_crafted_manifest_never_becomes_a_path_and_its_entry_is_recomputed() {
    let dir = temp_dir("manifest");
    run_ok(&dir, "ref", "cache-ref");
    run_ok(&dir, "out", "cache");
    // Every table of every entry renamed `../NAME` in its manifest, with the bytes placed
    // where that name leads, so that the hashes match: a reader that trusts names would
    // read them and publish `../NAME` beside the output folder.
    let mut crafted = 0;
    for entry in entries(&dir.join("cache")) {
        let mut m = manifest(&entry);
        let files = m["files"].as_object().unwrap().clone();
        let mut renamed = serde_json::Map::new();
        for (name, hash) in files {
            let outside = entry.parent().unwrap().join(&name);
            if name.ends_with(".parquet") && !outside.exists() {
                std::fs::copy(entry.join(&name), &outside).unwrap();
                renamed.insert(format!("../{name}"), hash);
                crafted += 1;
            } else {
                renamed.insert(name, hash);
            }
        }
        m["files"] = serde_json::Value::Object(renamed);
        std::fs::write(entry.join("manifest.json"), m.to_string()).unwrap();
    }
    assert!(crafted > 0);
    let outside_before: BTreeMap<String, String> = tree(&dir)
        .into_iter()
        .filter(|(p, _)| !["out", ".out", "cache"].iter().any(|o| p.starts_with(o)))
        .collect();
    let first = run_ok(&dir, "out", "cache");
    let outside_after: BTreeMap<String, String> = tree(&dir)
        .into_iter()
        .filter(|(p, _)| !["out", ".out", "cache"].iter().any(|o| p.starts_with(o)))
        .collect();
    assert_eq!(
        outside_before, outside_after,
        "files appeared outside --out and the cache"
    );
    let warned = warnings(&first);
    assert!(
        !warned.is_empty() && warned.iter().all(|w| w.contains("path separator")),
        "{warned:?}"
    );
    // Recomputed and repaired: plain names only, and no warning on the next run.
    for entry in entries(&dir.join("cache")) {
        let m = manifest(&entry);
        assert!(
            m["files"]
                .as_object()
                .unwrap()
                .keys()
                .all(|n| !n.contains('/')),
            "{m}"
        );
    }
    let second = run_ok(&dir, "out", "cache");
    assert!(warnings(&second).is_empty(), "{}", text(&second.stderr));
    same_tables(&dir, "ref", "out");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Copy a cache folder (`cp -a`: links stay links).
fn copy_cache(dir: &Path, from: &str, to: &str) {
    let status = Command::new("cp")
        .args(["-a", from, to])
        .current_dir(dir)
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn cache_damage_is_repaired_once_and_never_followed_out() {
    let dir = temp_dir("damage");
    run_ok(&dir, "ref", "cache-ref");
    let outside = dir.join("precious");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("keep.txt"), "not the cache's").unwrap();
    type Damage = fn(&Path, &Path);
    let kinds: [(&str, Damage); 5] = [
        ("no-manifest", |entry, _| {
            std::fs::remove_file(entry.join("manifest.json")).unwrap();
        }),
        ("loop", |entry, _| {
            std::fs::remove_dir_all(entry).unwrap();
            std::os::unix::fs::symlink(entry.file_name().unwrap(), entry).unwrap();
        }),
        ("entry-is-file", |entry, _| {
            std::fs::remove_dir_all(entry).unwrap();
            std::fs::write(entry, "not a folder").unwrap();
        }),
        ("link-out", |entry, outside| {
            std::fs::remove_dir_all(entry).unwrap();
            std::os::unix::fs::symlink(outside, entry).unwrap();
        }),
        ("shard-is-file", |entry, _| {
            let shard = entry.parent().unwrap();
            std::fs::remove_dir_all(shard).unwrap();
            std::fs::write(shard, "not a folder").unwrap();
        }),
    ];
    for (kind, damage) in kinds {
        let cache = format!("cache-{kind}");
        copy_cache(&dir, "cache-ref", &cache);
        // The entry alone in its shard, so that one damage is one entry.
        let all = entries(&dir.join(&cache));
        let entry = all
            .iter()
            .find(|e| all.iter().filter(|o| o.parent() == e.parent()).count() == 1)
            .expect("some shard holds one entry")
            .clone();
        damage(&entry, &outside);
        let out = format!("out-{kind}");
        let first = run_ok(&dir, &out, &cache);
        let warned = warnings(&first);
        assert_eq!(warned.len(), 1, "{kind}: {}", text(&first.stderr));
        let second = run_ok(&dir, &out, &cache);
        assert!(
            warnings(&second).is_empty(),
            "{kind}: warned again: {}",
            text(&second.stderr)
        );
        assert!(
            entry.is_dir() && !entry.is_symlink(),
            "{kind}: not repaired"
        );
        same_tables(&dir, "ref", &out);
        assert_eq!(
            std::fs::read_to_string(outside.join("keep.txt")).unwrap(),
            "not the cache's",
            "{kind}: deleted through a link"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_point_task_that_cannot_store_its_point_fails_naming_the_cause() {
    let dir = temp_dir("point");
    let point = ["run", "tiny.scn", "-q", "--point", "0", "--cache", "cache"];
    // A write that fails as a full disk would (test hook): the stages run, nothing is
    // stored, and the task says so.
    let failed = command(&dir, &point)
        .env("PERCOLATE_TEST_FAIL_WRITE_AFTER", "0")
        .output()
        .unwrap();
    let stderr = text(&failed.stderr);
    assert_eq!(failed.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("not stored in the cache") && stderr.contains("injected write failure"),
        "{stderr}"
    );
    // The same task on a working cache stores the point.
    let ok = percolate(&dir, &point);
    assert!(ok.status.success(), "{}", text(&ok.stderr));
    if let Err(why) = mounts_permitted() {
        println!("skipped the read-only and full cache cases: mounts refused ({why})");
        return;
    }
    // A read-only cache: refused before any work.
    std::fs::create_dir_all(dir.join("ro")).unwrap();
    let ro = in_namespace(
        &dir,
        "mount --bind -o ro ro ro && exec \"$P\" run tiny.scn -q --point 1 --cache ro/cache",
    );
    let stderr = text(&ro.stderr);
    assert_eq!(ro.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("Read-only file system"), "{stderr}");
    // A full cache (a 4 KiB tmpfs): the stages run, nothing can be stored.
    std::fs::create_dir_all(dir.join("full")).unwrap();
    let full = in_namespace(
        &dir,
        "mount -t tmpfs -o size=4k tmpfs full && exec \"$P\" run tiny.scn -q --point 1 --cache full",
    );
    let stderr = text(&full.stderr);
    assert_eq!(full.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("not stored in the cache") && stderr.contains("No space left"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Start `run --point 0` paused before its first cache file (test hook), holding its
/// temporary folder; returns once it says so.
fn paused_writer(dir: &Path, cache: &str) -> Child {
    let mut child = command(dir, &["run", "tiny.scn", "--point", "0", "--cache", cache])
        .env("PERCOLATE_TEST_PAUSE_WRITE_AFTER", "0")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    for line in BufReader::new(stderr).lines() {
        if line.unwrap().contains("paused before writing") {
            return child;
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    panic!("the writer ended without pausing");
}

/// Temporary folders in a cache's shards.
fn temporaries(cache: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for shard in std::fs::read_dir(cache).into_iter().flatten().flatten() {
        for item in std::fs::read_dir(shard.path())
            .into_iter()
            .flatten()
            .flatten()
        {
            let name = item.file_name().to_string_lossy().into_owned();
            if name.starts_with(".tmp-") && !name.ends_with(".lock") {
                found.push(item.path());
            }
        }
    }
    found
}

fn set_age(path: &Path, age: Duration) {
    let file = std::fs::File::open(path).unwrap();
    file.set_modified(SystemTime::now() - age).unwrap();
}

#[test]
fn a_live_writer_is_never_collected_and_a_dead_one_is() {
    let dir = temp_dir("liveness");
    let cache = dir.join("cache");
    // A writer on this host, paused inside its write: kept while it lives, collected once
    // killed.
    let mut writer = paused_writer(&dir, "cache");
    let held = temporaries(&cache);
    assert_eq!(held.len(), 1, "{held:?}");
    let gc = percolate(&dir, &["cache", "gc", "--cache", "cache"]);
    assert!(gc.status.success(), "{}", text(&gc.stderr));
    assert!(held[0].exists(), "a live writer's folder was collected");
    writer.kill().unwrap();
    writer.wait().unwrap();
    let gc = percolate(&dir, &["cache", "gc", "--cache", "cache"]);
    assert!(gc.status.success(), "{}", text(&gc.stderr));
    assert!(!held[0].exists(), "a killed writer's folder was kept");

    // A writer on another host of a shared cache: its PID means nothing here (none runs
    // with it), but it holds its lock (here a child process: `flock` on the lock file, then
    // `sleep` holding it, in one process, so that killing it releases the lock).
    let shard = cache.join("ab");
    std::fs::create_dir_all(&shard).unwrap();
    let folder = shard.join(format!(".tmp-ab{}-4294967294-0", "0".repeat(62)));
    let lock = PathBuf::from(format!("{}.lock", folder.display()));
    std::fs::write(&lock, "node-elsewhere 4294967294\n").unwrap();
    std::fs::create_dir(&folder).unwrap();
    std::fs::write(folder.join("part.parquet"), "being written").unwrap();
    let mut holder = Command::new("sh")
        .args([
            "-c",
            "exec 9<>\"$0\" && flock 9 && exec sleep 60",
            lock.to_str().unwrap(),
        ])
        .spawn()
        .expect("sh runs");
    std::thread::sleep(Duration::from_millis(300));
    set_age(&folder, Duration::from_secs(7200));
    for command in [
        vec!["cache", "gc", "--cache", "cache"],
        vec!["run", "tiny.scn", "-q", "--point", "1", "--cache", "cache"],
    ] {
        let run = percolate(&dir, &command);
        assert!(run.status.success(), "{}", text(&run.stderr));
        assert!(
            folder.exists(),
            "`{}` collected a live writer's folder",
            command.join(" ")
        );
    }
    // Killed: its lock is free, but it named another host, so it goes only once old.
    holder.kill().unwrap();
    holder.wait().unwrap();
    set_age(&folder, Duration::from_secs(60));
    percolate(&dir, &["cache", "gc", "--cache", "cache"]);
    assert!(
        folder.exists(),
        "a recent folder of another host was collected"
    );
    set_age(&folder, Duration::from_secs(7200));
    percolate(&dir, &["cache", "gc", "--cache", "cache"]);
    assert!(
        !folder.exists() && !lock.exists(),
        "an old dead folder was kept"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn republishing_refuses_a_link_out_of_the_folder_and_a_mount_point() {
    let dir = temp_dir("republish");
    run_ok(&dir, "out", "cache");
    let before = tree(&dir.join("out"));
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::fs::write(elsewhere.join("data.txt"), "mine").unwrap();
    std::os::unix::fs::symlink(&elsewhere, dir.join("out/data")).unwrap();
    let mut args = RUN.to_vec();
    args.extend(["out", "--cache", "cache", "--set", "Bo=5"]);
    let refused = percolate(&dir, &args);
    let stderr = text(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("symbolic link") && stderr.contains("out/data"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(elsewhere.join("data.txt")).unwrap(),
        "mine"
    );
    std::fs::remove_file(dir.join("out/data")).unwrap();
    assert_eq!(
        tree(&dir.join("out")),
        before,
        "the refused run changed the folder"
    );

    if let Err(why) = mounts_permitted() {
        println!("skipped the mount point case: mounts refused ({why})");
        return;
    }
    std::fs::create_dir_all(dir.join("out/scratch")).unwrap();
    let mounted = in_namespace(
        &dir,
        "mount -t tmpfs tmpfs out/scratch && echo kept > out/scratch/note.txt && \
         \"$P\" run tiny.scn -q --out out --cache cache --set Bo=5; rc=$?; \
         cat out/scratch/note.txt; exit $rc",
    );
    let stderr = text(&mounted.stderr);
    assert_eq!(mounted.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("mount point"), "{stderr}");
    assert_eq!(text(&mounted.stdout).trim(), "kept", "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_empty_cache_path_is_the_default_or_refused() {
    let dir = temp_dir("empty");
    let mut args = RUN.to_vec();
    args.push("out");
    let run = command(&dir, &args)
        .env("PERCOLATE_CACHE", "")
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", text(&run.stderr));
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| n.len() != 2),
        "shards in the working directory: {names:?}"
    );
    assert!(!entries(&dir.join("cache")).is_empty(), "./cache not used");
    for command in [
        vec!["run", "tiny.scn", "--out", "out2", "--cache", ""],
        vec!["cache", "ls", "--cache", ""],
    ] {
        let refused = percolate(&dir, &command);
        let stderr = text(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("cache folder is empty"), "{stderr}");
    }
    assert!(!dir.join("out2").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_out_is_refused_before_any_work() {
    if let Err(why) = mounts_permitted() {
        println!("skipped: mounts refused ({why})");
        return;
    }
    let dir = temp_dir("unwritable");
    std::fs::create_dir_all(dir.join("ro")).unwrap();
    let run = in_namespace(
        &dir,
        "mount --bind -o ro ro ro && exec \"$P\" run tiny.scn --out ro/out --cache cache",
    );
    let stderr = text(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("cannot be written") && stderr.contains("Read-only file system"),
        "{stderr}"
    );
    assert!(
        !dir.join("cache").exists() || entries(&dir.join("cache")).is_empty(),
        "stages ran before the refusal"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
