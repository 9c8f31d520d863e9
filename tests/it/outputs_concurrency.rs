//! Output folders and concurrent runs, with real processes: two runs into one
//! folder, two scenarios with one name, a write that fails part way, runs killed part way,
//! four runs on one cache, a cache path that is a file, the folder lock, `cache ls`/`gc`.
//!
//! Scenes are tiny (a 4×4×8 d_l bed, 50 fines: a run takes a fraction of a second).

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, SystemTime};

const TINY: &str = r#"
name = "tiny"
seed = 1
let Bo = 8
let mu = 0.1
material glass { density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large {
  normal     = dmt(bond = Bo)
  damping    = restitution(0.8)
  tangential = mindlin(friction = mu)
  rolling    = sds(friction = 0.5)
  twisting   = marshall
}
bed { particle = large  box = [4, 4, 8] * d_l  solid_fraction = 0.6 }
percolation {
  fines   = fine
  count   = 50
  release = d_f + d_l
  until   = 500 t_g
  dt      = 0.1 t_c
}
measure trap_depth { below = -2 d_l  bins = 20 }
measure collisions
measure contact_fraction
"#;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percolate-outputs-{tag}-{}", std::process::id()));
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

fn spawn(dir: &Path, args: &[&str]) -> Child {
    command(dir, args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary starts")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Every file under `dir` (relative path → blake3 of its bytes; folders as "<dir>").
fn files(dir: &Path) -> BTreeMap<String, String> {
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
            if path.is_dir() {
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

/// Names under `dir` (recursively) that look like temporary files or folders.
fn temporaries(dir: &Path) -> Vec<String> {
    files(dir)
        .into_keys()
        .filter(|name| {
            let last = name.rsplit('/').next().unwrap();
            last.starts_with(".tmp-")
                || last.starts_with(".trash-")
                || last.ends_with(".tmp")
                || last.contains(".new-")
                || last.contains(".old-")
        })
        .collect()
}

/// The outputs of one `--set mu=…` variant, computed alone: which files it writes, and the
/// bytes of the deterministic ones.
struct Reference {
    mu: f64,
    files: BTreeMap<String, String>,
}

fn reference(dir: &Path, mu: f64) -> Reference {
    let out = format!("ref-{mu}");
    let set = format!("mu={mu}");
    let cache = format!("cache-ref-{mu}");
    let run = percolate(
        dir,
        &[
            "run", "tiny.scn", "-q", "--set", &set, "--out", &out, "--cache", &cache,
        ],
    );
    assert!(run.status.success(), "{}", text(&run.stderr));
    Reference {
        mu,
        files: files(&dir.join(out)),
    }
}

/// Which variant each file of `out` comes from: files that differ between the references
/// must equal one of them; `summary.parquet` (it holds wall times) is told by its `mu`.
fn origins(out: &Path, refs: &[Reference; 2]) -> BTreeMap<String, f64> {
    let found = files(out);
    let mut origin = BTreeMap::new();
    for (name, hash) in &found {
        if name == "summary.parquet" {
            let table = percolate::tables::read_parquet(&out.join(name)).unwrap();
            origin.insert(name.clone(), table.floats("mu").unwrap()[0]);
            continue;
        }
        let (a, b) = (refs[0].files.get(name), refs[1].files.get(name));
        if a == b {
            continue; // the same in both (or timing-dependent: run.json, report.md)
        }
        for r in refs {
            if r.files.get(name) == Some(hash) {
                origin.insert(name.clone(), r.mu);
            }
        }
    }
    origin
}

/// `out` is wholly the output of one variant: the same file names, and every file that
/// tells them apart comes from that one.
fn wholly_one(out: &Path, refs: &[Reference; 2]) -> Result<f64, String> {
    let origin = origins(out, refs);
    let names: Vec<String> = files(out).into_keys().collect();
    let mus: Vec<f64> = origin.values().copied().collect();
    let Some(&first) = mus.first() else {
        return Err(format!("no file identifies a run: {names:?}"));
    };
    if mus.iter().any(|&m| m != first) {
        return Err(format!("files of both runs in one folder: {origin:?}"));
    }
    let expected: Vec<&String> = refs
        .iter()
        .find(|r| r.mu == first)
        .unwrap()
        .files
        .keys()
        .collect();
    if names.iter().collect::<Vec<_>>() != expected {
        return Err(format!("files {names:?}, expected {expected:?}"));
    }
    // Every distinguishing file must be accounted for (none that matches neither).
    let distinguishing = refs[0]
        .files
        .iter()
        .filter(|(n, h)| refs[1].files.get(*n) != Some(*h))
        .filter(|(n, _)| *n != "run.json" && *n != "report.md")
        .count();
    if origin.len() < distinguishing {
        return Err(format!(
            "{} of {distinguishing} distinguishing files identified: {origin:?}",
            origin.len()
        ));
    }
    Ok(first)
}

#[test]
fn two_runs_into_one_folder_never_mix() {
    let dir = temp_dir("mix");
    let refs = [reference(&dir, 0.1), reference(&dir, 0.3)];
    assert_ne!(
        refs[0].files.get("fines.parquet"),
        refs[1].files.get("fines.parquet"),
        "the two variants must differ, or the test cannot see a mix"
    );
    for round in 0..6 {
        let runs: Vec<Child> = [0.1, 0.3]
            .iter()
            .map(|mu| {
                let set = format!("mu={mu}");
                let cache = format!("cache-{round}-{mu}");
                spawn(
                    &dir,
                    &[
                        "run", "tiny.scn", "-q", "--set", &set, "--out", "out", "--cache", &cache,
                    ],
                )
            })
            .collect();
        for run in runs {
            let output = run.wait_with_output().unwrap();
            assert!(output.status.success(), "{}", text(&output.stderr));
        }
        if let Err(e) = wholly_one(&dir.join("out"), &refs) {
            panic!("round {round}: {e}");
        }
        assert_eq!(temporaries(&dir), Vec::<String>::new(), "round {round}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_scenarios_with_one_output_folder_are_refused_before_work() {
    let dir = temp_dir("samename");
    std::fs::write(dir.join("a.scn"), TINY).unwrap();
    std::fs::write(
        dir.join("b.scn"),
        TINY.replace("let mu = 0.1", "let mu = 0.3"),
    )
    .unwrap();
    for extra in [&[][..], &["--out", "many"][..]] {
        let mut args = vec!["run", "a.scn", "b.scn", "--cache", "cache"];
        args.extend_from_slice(extra);
        let run = percolate(&dir, &args);
        let stderr = text(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("a.scn") && stderr.contains("b.scn") && stderr.contains("tiny"),
            "{stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "one error: {stderr}");
        // Before any work: nothing computed, nothing written.
        for path in ["cache", "reports", "many"] {
            assert!(!dir.join(path).exists(), "{path} was created: {stderr}");
        }
    }
    // `check` finds it too.
    let check = percolate(&dir, &["check", "a.scn", "b.scn"]);
    let stderr = text(&check.stderr);
    assert_eq!(check.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("a.scn") && stderr.contains("b.scn"),
        "{stderr}"
    );

    // A folder percolate did not write is not replaced either.
    std::fs::create_dir(dir.join("mine")).unwrap();
    std::fs::write(dir.join("mine/thesis.tex"), "precious").unwrap();
    let run = percolate(&dir, &["run", "a.scn", "--cache", "cache", "--out", "mine"]);
    assert_eq!(run.status.code(), Some(2), "{}", text(&run.stderr));
    assert!(text(&run.stderr).contains("did not write"));
    assert!(!dir.join("cache").exists());
    assert_eq!(
        std::fs::read_to_string(dir.join("mine/thesis.tex")).unwrap(),
        "precious"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_write_that_fails_part_way_leaves_the_old_folder_whole() {
    let dir = temp_dir("partial");
    let refs = [reference(&dir, 0.1), reference(&dir, 0.3)];
    let out = dir.join("out");
    let args = |mu: &'static str| {
        vec![
            "run", "tiny.scn", "-q", "--set", mu, "--out", "out", "--cache", "cache",
        ]
    };
    let first = percolate(&dir, &args("mu=0.1"));
    assert!(first.status.success(), "{}", text(&first.stderr));
    // A note of the user's beside the report survives every rerun.
    std::fs::write(out.join("notes.txt"), "keep me").unwrap();

    // A write that fails at the last file (report.md of the old run became a folder, so a
    // run writing into this folder cannot replace it). A run that publishes a new folder
    // does not write into the old one: it succeeds, and the folder is wholly the new run.
    std::fs::remove_file(out.join("report.md")).unwrap();
    std::fs::create_dir(out.join("report.md")).unwrap();
    let obstructed = files(&out);
    let second = percolate(&dir, &args("mu=0.3"));
    std::fs::remove_file(out.join("notes.txt")).unwrap();
    let whole = wholly_one(&out, &refs);
    if second.status.success() {
        assert_eq!(whole, Ok(0.3));
    } else {
        std::fs::write(out.join("notes.txt"), "keep me").unwrap();
        assert_eq!(
            files(&out),
            obstructed,
            "a run that failed ({}) must leave the folder as it was; now: {whole:?}",
            text(&second.stderr)
        );
    }
    std::fs::write(out.join("notes.txt"), "keep me").unwrap();
    let before = files(&out);

    // An injected I/O error (what a full disk gives) at the first, second and fourth file
    // of the new outputs.
    for after in ["0", "1", "3"] {
        let failed = command(&dir, &args("mu=0.1"))
            .env("PERCOLATE_TEST_FAIL_WRITE_AFTER", after)
            .output()
            .unwrap();
        let stderr = text(&failed.stderr);
        assert_eq!(failed.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains("injected write failure"), "{stderr}");
        assert_eq!(
            files(&out),
            before,
            "after {after} writes: the old run must stay whole"
        );
        assert_eq!(temporaries(&dir), Vec::<String>::new());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A child process of this test binary that hammers one cache (see
/// `concurrent_writers_of_one_entry_are_benign`); a no-op in a normal test run.
#[test]
fn hammer_child() {
    use percolate::pipeline::StageKey;
    use percolate::pipeline::store::{Artifacts, Lookup, Store};
    let Some(root) = std::env::var_os("PERCOLATE_HAMMER_ROOT") else {
        return;
    };
    let store = Store::new(PathBuf::from(root));
    let mut problems = Vec::new();
    for i in 0..150 {
        let which = i % 3;
        let key = StageKey::of("hammer", 1, &which.to_string(), &[]);
        let mut artifacts = Artifacts::default();
        for f in 0..4 {
            artifacts.insert(
                &format!("part{f}.bin"),
                vec![which as u8; 20_000 + f * 1000],
            );
        }
        if let Err(e) = store.put("hammer", &key, &artifacts) {
            problems.push(format!("put: {e}"));
        }
        match store.get(&key) {
            Lookup::Hit(found) if found.files == artifacts.files => {}
            Lookup::Hit(_) => problems.push("hit with other content".into()),
            Lookup::Miss => problems.push("miss after put".into()),
            Lookup::Corrupt(why) => problems.push(format!("corrupt: {why}")),
        }
    }
    for p in &problems {
        println!("PROBLEM {p}");
    }
    std::process::exit(if problems.is_empty() { 0 } else { 3 });
}

#[test]
fn concurrent_writers_of_one_entry_are_benign() {
    // Four processes write and read the same three entries as fast as they can.
    let dir = temp_dir("hammer");
    let root = dir.join("cache");
    let children: Vec<Child> = (0..4)
        .map(|_| {
            Command::new(std::env::current_exe().unwrap())
                .args([
                    "outputs_concurrency::hammer_child",
                    "--exact",
                    "--nocapture",
                    "--test-threads=1",
                ])
                .env("PERCOLATE_HAMMER_ROOT", &root)
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut problems = Vec::new();
    for child in children {
        let output = child.wait_with_output().unwrap();
        let stdout = text(&output.stdout);
        problems.extend(
            stdout
                .lines()
                .filter(|l| l.starts_with("PROBLEM"))
                .map(String::from)
                .take(5),
        );
        if !output.status.success() && problems.is_empty() {
            problems.push(format!("child failed: {}", text(&output.stderr)));
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
    assert_eq!(temporaries(&root), Vec::<String>::new());

    // Four real runs of one scenario on one empty cache, a few rounds.
    for round in 0..3 {
        let cache = format!("cache-{round}");
        let runs: Vec<Child> = (0..4)
            .map(|i| {
                let out = format!("out-{round}-{i}");
                spawn(
                    &dir,
                    &["run", "tiny.scn", "-q", "--out", &out, "--cache", &cache],
                )
            })
            .collect();
        for run in runs {
            let output = run.wait_with_output().unwrap();
            let stderr = text(&output.stderr);
            assert!(output.status.success() && stderr.is_empty(), "{stderr}");
        }
        assert_eq!(temporaries(&dir.join(&cache)), Vec::<String>::new());
        let again = percolate(
            &dir,
            &["run", "tiny.scn", "--out", "again", "--cache", &cache],
        );
        let stderr = text(&again.stderr);
        assert!(
            again.status.success() && !stderr.contains(" ran ") && !stderr.contains("warning"),
            "{stderr}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Start a run that pauses at write number `after` (test hook), wait until it says so, and
/// kill it with SIGKILL.
fn kill_while_writing(dir: &Path, args: &[&str], after: &str) {
    let mut child = command(dir, args)
        .env("PERCOLATE_TEST_PAUSE_WRITE_AFTER", after)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut paused = false;
    let mut seen = Vec::new();
    for line in BufReader::new(stderr).lines() {
        let line = line.unwrap();
        if line.contains("paused before writing") {
            paused = true;
            break;
        }
        seen.push(line);
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(paused, "the run ended without pausing: {seen:?}");
}

#[test]
fn a_killed_run_leaves_nothing_the_next_run_does_not_remove() {
    let dir = temp_dir("killed");
    let args = ["run", "tiny.scn", "-q", "--out", "out", "--cache", "cache"];
    // Runs killed at arbitrary moments (no hook): whatever they leave, the next run
    // removes, and the cache still serves verified hits.
    for i in 0..10u64 {
        let fresh = [
            "run", "tiny.scn", "-q", "--out", "out", "--cache", "cache-k", "--set",
        ];
        let bo = format!("Bo={}", 2 + i);
        let mut args = fresh.to_vec();
        args.push(&bo);
        let mut child = command(&dir, &args).stderr(Stdio::null()).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(20 + (i * 37) % 150));
        child.kill().unwrap();
        child.wait().unwrap();
    }
    let next = percolate(
        &dir,
        &[
            "run", "tiny.scn", "-q", "--out", "out", "--cache", "cache-k",
        ],
    );
    assert!(
        next.status.success() && next.stderr.is_empty(),
        "{}",
        text(&next.stderr)
    );
    assert_eq!(temporaries(&dir), Vec::<String>::new());

    // Killed while writing its first cache entry (the bed's second file).
    kill_while_writing(&dir, &args, "1");
    let left = temporaries(&dir.join("cache"));
    assert!(
        left.iter().any(|n| n.contains(".tmp-")),
        "the killed run left {left:?}"
    );
    let next = percolate(&dir, &args);
    assert!(
        next.status.success() && next.stderr.is_empty(),
        "{}",
        text(&next.stderr)
    );
    assert_eq!(temporaries(&dir), Vec::<String>::new());
    let published = files(&dir.join("out"));

    // Killed while staging its output folder (the cache is warm: no cache writes, so it
    // stops before the second file of the new outputs).
    kill_while_writing(&dir, &args, "1");
    assert_eq!(
        files(&dir.join("out")),
        published,
        "the old outputs must stay whole"
    );
    assert!(
        !temporaries(&dir).is_empty(),
        "a killed run leaves a staging folder"
    );
    let next = percolate(&dir, &args);
    assert!(
        next.status.success() && next.stderr.is_empty(),
        "{}",
        text(&next.stderr)
    );
    assert_eq!(temporaries(&dir), Vec::<String>::new());

    // A temporary file an older version left inside the folder goes with the old folder.
    let old_tmp = dir.join("out/.summary.parquet.4000000-1-0.tmp");
    std::fs::write(&old_tmp, "half a table").unwrap();
    let next = percolate(&dir, &args);
    assert!(next.status.success(), "{}", text(&next.stderr));
    assert!(!old_tmp.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_cache_path_that_is_a_file_is_one_error_before_work() {
    let dir = temp_dir("cachefile");
    std::fs::write(dir.join("cachefile"), "not a folder").unwrap();
    for cache in ["cachefile", "cachefile/below"] {
        let run = percolate(&dir, &["run", "tiny.scn", "--out", "out", "--cache", cache]);
        let stderr = text(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert_eq!(
            stderr.lines().count(),
            1,
            "one error, no warnings: {stderr}"
        );
        assert!(
            stderr.contains("cachefile") && stderr.contains("is a file"),
            "{stderr}"
        );
        assert!(!dir.join("out").exists(), "no work, no outputs");
    }
    let plan = percolate(&dir, &["plan", "tiny.scn", "--cache", "cachefile"]);
    assert_eq!(plan.status.code(), Some(2));
    let ls = percolate(&dir, &["cache", "ls", "--cache", "cachefile"]);
    assert_eq!(ls.status.code(), Some(2));
    assert_eq!(
        std::fs::read_to_string(dir.join("cachefile")).unwrap(),
        "not a folder"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_run_into_a_locked_folder_waits_and_names_the_holder() {
    let dir = temp_dir("lock");
    // This test holds the folder's lock, as a run writing `out` would.
    let lock = std::fs::File::options()
        .read(true)
        .write(true)
        .create(true)
        .truncate(true)
        .open(dir.join(".out.lock"))
        .unwrap();
    lock.lock().unwrap();
    std::fs::write(dir.join(".out.lock"), std::process::id().to_string()).unwrap();
    let mut child = spawn(
        &dir,
        &["run", "tiny.scn", "-q", "--out", "out", "--cache", "cache"],
    );
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    assert!(
        line.contains(&format!("waiting for PID {}", std::process::id())) && line.contains("out"),
        "{line}"
    );
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().unwrap().is_none(),
        "it must wait for the lock"
    );
    assert!(!dir.join("out").exists());
    drop(lock);
    let status = child.wait().unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stderr, &mut rest).unwrap();
    assert!(status.success(), "{rest}");
    assert!(rest.is_empty(), "the wait is said once: {rest}");
    assert!(dir.join("out/report.md").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

fn set_age(path: &Path, days: u64) {
    let file = std::fs::File::options().append(true).open(path).unwrap();
    file.set_modified(SystemTime::now() - Duration::from_secs(days * 86_400 - 3600))
        .unwrap();
}

/// Entry folders of a cache: key → (stage, bytes).
fn entries(cache: &Path) -> BTreeMap<String, (String, u64)> {
    let mut found = BTreeMap::new();
    for shard in std::fs::read_dir(cache).unwrap().flatten() {
        for entry in std::fs::read_dir(shard.path()).unwrap().flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                continue;
            }
            let manifest: serde_json::Value =
                serde_json::from_slice(&std::fs::read(entry.path().join("manifest.json")).unwrap())
                    .unwrap();
            let bytes = std::fs::read_dir(entry.path())
                .unwrap()
                .flatten()
                .map(|f| f.metadata().unwrap().len())
                .sum();
            found.insert(
                name,
                (manifest["stage"].as_str().unwrap().to_string(), bytes),
            );
        }
    }
    found
}

fn manifest(cache: &Path, key: &str) -> PathBuf {
    cache.join(&key[..2]).join(key).join("manifest.json")
}

#[test]
fn cache_ls_and_gc() {
    let dir = temp_dir("gc");
    let cache = dir.join("cache");
    let run = percolate(
        &dir,
        &["run", "tiny.scn", "-q", "--out", "out", "--cache", "cache"],
    );
    assert!(run.status.success(), "{}", text(&run.stderr));
    let all = entries(&cache);
    assert_eq!(all.len(), 5, "{all:?}");

    let ls = percolate(&dir, &["cache", "ls", "--cache", "cache"]);
    let stdout = text(&ls.stdout);
    assert!(
        ls.status.success() && stdout.contains("5 entries"),
        "{stdout}"
    );
    for (key, (stage, _)) in &all {
        let line = stdout
            .lines()
            .find(|l| l.contains(&key[..12]))
            .unwrap_or_else(|| panic!("{key} not listed: {stdout}"));
        assert!(
            line.starts_with(stage.as_str()) && line.contains("ago"),
            "{line}"
        );
    }

    // Ages 1…5 days in key order; a hit makes an entry recent again.
    let keys: Vec<String> = all.keys().cloned().collect();
    for (i, key) in keys.iter().enumerate() {
        set_age(&manifest(&cache, key), i as u64 + 1);
    }
    let before_hit = SystemTime::now() - Duration::from_secs(5);
    let rerun = percolate(
        &dir,
        &["run", "tiny.scn", "-q", "--out", "out", "--cache", "cache"],
    );
    assert!(rerun.status.success());
    for key in &keys {
        let used = std::fs::metadata(manifest(&cache, key))
            .unwrap()
            .modified()
            .unwrap();
        assert!(used >= before_hit, "a hit must record its use");
    }
    for (i, key) in keys.iter().enumerate() {
        set_age(&manifest(&cache, key), i as u64 + 1);
    }

    // Temporary folders: one of a live process (this test) and one of a dead one.
    let mut dead = Command::new("true").spawn().unwrap();
    let dead_pid = dead.id();
    dead.wait().unwrap();
    let shard = cache.join(&keys[0][..2]);
    let live_tmp = shard.join(format!(".tmp-{}-{}-0", keys[0], std::process::id()));
    let dead_tmp = shard.join(format!(".tmp-{}-{dead_pid}-0", keys[0]));
    std::fs::create_dir(&live_tmp).unwrap();
    std::fs::create_dir(&dead_tmp).unwrap();
    // A killed writer leaves its lock file, unlocked, naming this host.
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
    std::fs::write(
        format!("{}.lock", dead_tmp.display()),
        format!("{} {dead_pid}\n", host.trim()),
    )
    .unwrap();

    // --older-than 3d: the entries aged 4 and 5 days go.
    let gc = percolate(
        &dir,
        &["cache", "gc", "--cache", "cache", "--older-than", "3d"],
    );
    let stdout = text(&gc.stdout);
    assert!(gc.status.success(), "{}", text(&gc.stderr));
    let left = entries(&cache);
    assert_eq!(
        left.keys().collect::<Vec<_>>(),
        keys[..3].iter().collect::<Vec<_>>()
    );
    for key in &keys[3..] {
        assert!(stdout.contains(&key[..12]), "{stdout}");
    }
    let freed: u64 = keys[3..].iter().map(|k| all[k].1).sum();
    assert!(stdout.contains("removed 2 entries"), "{stdout}");
    assert!(
        // The CLI prints bytes below 1 kB and kB above (src/cli/cache.rs `size`); which
        // entries are the oldest depends on the stage keys' order, so either can occur.
        stdout.contains(&if freed < 1000 {
            format!("{freed} B freed")
        } else {
            format!("{:.1} kB", freed as f64 / 1e3)
        }),
        "{freed} B: {stdout}"
    );
    assert!(live_tmp.exists(), "an entry being written is never deleted");
    assert!(
        !dead_tmp.exists(),
        "a dead run's temporary folder is deleted"
    );

    // --max-size: least recently used first, until the rest fits.
    let budget = all[&keys[0]].1 + all[&keys[1]].1;
    let gc = percolate(
        &dir,
        &[
            "cache",
            "gc",
            "--cache",
            "cache",
            "--max-size",
            &budget.to_string(),
        ],
    );
    assert!(gc.status.success(), "{}", text(&gc.stderr));
    assert_eq!(
        entries(&cache).keys().collect::<Vec<_>>(),
        keys[..2].iter().collect::<Vec<_>>()
    );
    assert!(live_tmp.exists());
    let ls = percolate(&dir, &["cache", "ls", "--cache", "cache"]);
    assert!(
        text(&ls.stdout).contains("being written: 1"),
        "{}",
        text(&ls.stdout)
    );

    // What remains is still served.
    std::fs::remove_dir(&live_tmp).unwrap();
    let plan = percolate(&dir, &["plan", "tiny.scn", "--cache", "cache"]);
    assert_eq!(
        text(&plan.stdout).matches(" hit").count(),
        2,
        "{}",
        text(&plan.stdout)
    );

    for bad in [["--older-than", "7y"], ["--max-size", "5 parsecs"]] {
        let gc = percolate(&dir, &["cache", "gc", "--cache", "cache", bad[0], bad[1]]);
        assert_eq!(gc.status.code(), Some(2), "{}", text(&gc.stderr));
    }
    let empty = percolate(&dir, &["cache", "ls", "--cache", "nowhere"]);
    assert!(empty.status.success() && text(&empty.stdout).contains("0 entries"));
    let _ = std::fs::remove_dir_all(&dir);
}
