//! Fuzz and property harness over the real binary: mutated reference scenarios, generated
//! bed files and a damaged cache, each given to `percolate check` / `run` in fresh temporary
//! folders the way a user would. Per input it asserts: no panic, no abort or signal death
//! (other than the harness's own wall-time kill), every `check` error located at
//! `FILE:LINE:COL`, a rejected edge value blamed on the line that holds it, no raw terminal
//! controls echoed, peak memory within the run's own estimate (2 GB for `check`), no file
//! written outside `--out` and the cache, and a damaged cache giving the clean run's tables.
//!
//! The default test stops after a budget of seconds; `PERCOLATE_FUZZ_SECS` sets another
//! (the long mode), `PERCOLATE_FUZZ_SEED` the first input's seed (input `i` uses seed + i,
//! so a finding's printed seed replays it as input 0), `PERCOLATE_FUZZ_CASES` a count.
//! Findings go to `target/tmp/fuzz-findings/` with the input, the command and the output.

#[path = "fuzz_child.rs"]
mod child;
#[path = "fuzz_inputs.rs"]
mod inputs;
#[path = "fuzz_mutate.rs"]
mod mutate;

use child::{Invocation, Outcome};
use rand::RngExt;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Root causes found and still open, tolerated with their reason: (finding kind, text its
/// signature contains). Empty it as the fixes land.
const KNOWN: &[(&str, &str)] = &[
    // Relational errors (two inputs that only together are wrong) are located at one of the
    // two: the size ratio at the fine's diameter, dt against `until` at `dt`, a snapshot
    // after `until` at the snapshot, a fixed-step dt against a short-contact law at the law.
    // When the mutation edited the other input, the harness calls it blamed elsewhere;
    // naming both inputs needs secondary locations in the diagnostics.
    ("blame", "the size ratio d_l/d_f must be"),
    ("blame", "is longer than `until`"),
    ("blame", "is after `until`"),
    ("blame", "is above the largest safe step"),
    // The work bound of `until`/`dt` is located at `dt` (then `until`); when a scale made
    // them many steps (a nanometre fine: a tiny t_c, and `dt = 0.1 t_c`), the edit was there.
    ("blame", "time steps, more than the bound"),
    ("blame", "the run needs about"),
    // A run killed by the harness leaves its unpublished folder beside `--out`; the next
    // run into that folder deletes it (docs/cache.md, "Output folders").
    ("outside-write", ".out.new-"),
];

/// Seconds the default test spends on inputs (setup and the summary come on top).
const DEFAULT_SECS: u64 = 40;
/// Inputs of the suite's run (about 40 s on the 2-core reference machine).
const DEFAULT_CASES: u64 = 400;
const DEFAULT_SEED: u64 = 0x2412_5eed;
/// `check` must be quick whatever the input: past this it is killed and reported.
const CHECK_LIMIT: Duration = Duration::from_secs(10);
/// Peak memory allowed to `check`.
const CHECK_MEMORY: u64 = 2 << 30;
/// A run `check` estimated as small is given this long before its kill is a finding.
const SMALL_RUN_LIMIT: Duration = Duration::from_secs(15);
/// Other accepted runs are killed after this, without a finding.
const LARGE_RUN_LIMIT: Duration = Duration::from_secs(3);
/// Example inputs kept per root cause.
const EXAMPLES: usize = 5;

#[test]
fn fuzz_inputs_never_panic_and_errors_are_located() {
    let secs = env_u64("PERCOLATE_FUZZ_SECS");
    let seed = env_u64("PERCOLATE_FUZZ_SEED").unwrap_or(DEFAULT_SEED);
    // The suite's run is a fixed set of inputs, the same on every machine and load; a time
    // budget (`PERCOLATE_FUZZ_SECS`) is for long runs.
    let cases = env_u64("PERCOLATE_FUZZ_CASES").or(secs.is_none().then_some(DEFAULT_CASES));
    let secs = secs.unwrap_or(DEFAULT_SECS);
    let mut h = Harness::new(seed);
    let deadline = Instant::now() + Duration::from_secs(secs);
    let started = Instant::now();
    let mut i = 0u64;
    while cases.map_or(Instant::now() < deadline || i == 0, |n| i < n) {
        h.case(seed.wrapping_add(i));
        i += 1;
    }
    let summary = h.summary(i, started.elapsed());
    println!("{summary}");
    let unknown: Vec<&Group> = h.groups.values().filter(|g| !g.known).collect();
    assert!(
        unknown.is_empty(),
        "{} root cause(s) outside KNOWN (inputs and outputs under {}):\n{summary}",
        unknown.len(),
        h.findings.display()
    );
    let _ = std::fs::remove_dir_all(&h.root);
}

fn env_u64(name: &str) -> Option<u64> {
    let v = std::env::var(name).ok()?;
    let v = v.trim();
    let parsed = match v.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => v.parse(),
    };
    Some(parsed.unwrap_or_else(|_| panic!("{name}={v} is not a whole number")))
}

/// One root cause: a kind and a signature free of the input's particulars.
struct Group {
    kind: &'static str,
    signature: String,
    count: usize,
    known: bool,
    examples: Vec<PathBuf>,
}

/// A reference scenario: its text and the folder its bed files live in.
struct Source {
    name: String,
    text: String,
    dir: PathBuf,
}

/// A filled cache and the tables a clean run of its scenario published.
struct Template {
    scenario: PathBuf,
    cache: PathBuf,
    out: PathBuf,
    args: Vec<String>,
}

#[derive(Default)]
struct Counts {
    scenarios: usize,
    checks: usize,
    accepted: usize,
    runs: usize,
    run_kills: usize,
    run_refusals: usize,
    beds: usize,
    caches: usize,
}

struct Harness {
    root: PathBuf,
    findings: PathBuf,
    corpus: Vec<Source>,
    words: Vec<String>,
    parquet: Option<Vec<u8>>,
    templates: Vec<Template>,
    groups: BTreeMap<String, Group>,
    counts: Counts,
    /// A few `run` refusals after `check` accepted, by first error line (not findings).
    refusals: BTreeMap<String, usize>,
}

/// The files of one input: the scenario's folder, the child's working folder (empty), its
/// output and cache folders and the harness's logs, all under one case folder.
struct Case {
    dir: PathBuf,
    seed: u64,
    input: String,
}

impl Case {
    fn scn(&self) -> PathBuf {
        self.dir.join("scn")
    }
    fn cwd(&self) -> PathBuf {
        self.dir.join("cwd")
    }
    fn logs(&self) -> PathBuf {
        self.dir.join("logs")
    }
}

/// A child's result with the folders it touched.
#[derive(Clone)]
struct Ran {
    outcome: Outcome,
    outside: Vec<String>,
    args: Vec<String>,
}

impl Harness {
    fn new(seed: u64) -> Harness {
        let root = std::env::temp_dir().join(format!("percolate-fuzz-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).expect("create fuzz root");
        let findings = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join("fuzz-findings")
            .join(format!("seed-{seed}"));
        let _ = std::fs::remove_dir_all(&findings);
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files = Vec::new();
        for dir in [
            "scenarios",
            "scenarios/paper",
            "scenarios/bench",
            "tests/scenarios/broken",
        ] {
            let Ok(entries) = std::fs::read_dir(manifest.join(dir)) else {
                continue;
            };
            files.extend(
                entries
                    .flatten()
                    .map(|e| e.path())
                    .filter(|p| p.extension().is_some_and(|e| e == "scn")),
            );
        }
        files.sort();
        let corpus: Vec<Source> = files
            .iter()
            .map(|p| Source {
                name: p.strip_prefix(manifest).unwrap().display().to_string(),
                text: std::fs::read_to_string(p).expect("read reference scenario"),
                dir: p.parent().unwrap().to_path_buf(),
            })
            .collect();
        assert!(corpus.len() >= 8, "reference scenarios not found");
        let mut h = Harness {
            root,
            findings,
            corpus,
            words: Vec::new(),
            parquet: None,
            templates: Vec::new(),
            groups: BTreeMap::new(),
            counts: Counts::default(),
            refusals: BTreeMap::new(),
        };
        h.words = h.registry_words();
        h.fill_templates();
        h
    }

    /// Names from `percolate list` and the corpus, plus output column names a `let` could
    /// collide with.
    fn registry_words(&self) -> Vec<String> {
        let logs = self.root.join("setup-logs");
        std::fs::create_dir_all(&logs).unwrap();
        let o = child::run(&Invocation {
            cwd: &self.root,
            args: vec!["list".into()],
            cache_env: None,
            limit: CHECK_LIMIT,
            logs: &logs,
        });
        assert_eq!(o.code, Some(0), "percolate list: {}", o.describe());
        let mut words: Vec<String> = Vec::new();
        let texts =
            std::iter::once(o.stdout.as_str()).chain(self.corpus.iter().map(|s| s.text.as_str()));
        for text in texts {
            for t in mutate::tokens(text) {
                if t.kind == mutate::Kind::Name && t.text.len() < 40 {
                    words.push(t.text);
                }
            }
        }
        for w in [
            "point",
            "trapped",
            "wall_s",
            "inv_lambda",
            "v_cr_vg",
            "lambda",
            "P_t",
            "e_eff",
        ] {
            words.push(w.into());
        }
        words.sort();
        words.dedup();
        words
    }

    /// Runs two small reference scenarios once into template caches (and keeps the bed
    /// Parquet the bed stage wrote, as a base for bed-file inputs).
    fn fill_templates(&mut self) {
        let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
        for (name, extra) in [
            ("quickstart.scn", &["--scale", "0.001", "--scale-bed"][..]),
            ("contact-laws.scn", &[][..]),
        ] {
            let dir = self.root.join(format!("template-{name}"));
            std::fs::create_dir_all(&dir).unwrap();
            let scenario = manifest.join("scenarios").join(name);
            let mut args: Vec<String> = vec!["run".into(), "--threads".into(), "1".into()];
            args.extend(extra.iter().map(|s| s.to_string()));
            let mut full = args.clone();
            full.extend([
                "--out".into(),
                dir.join("out").display().to_string(),
                "--cache".into(),
                dir.join("cache").display().to_string(),
                scenario.display().to_string(),
            ]);
            let o = child::run(&Invocation {
                cwd: &dir,
                args: full,
                cache_env: None,
                limit: Duration::from_secs(60),
                logs: &dir,
            });
            assert_eq!(o.code, Some(0), "template run of {name}: {}", o.describe());
            if name == "quickstart.scn" {
                self.parquet = std::fs::read(dir.join("out/bed.parquet")).ok();
            }
            self.templates.push(Template {
                scenario,
                cache: dir.join("cache"),
                out: dir.join("out"),
                args,
            });
        }
    }

    fn new_case(&self, seed: u64) -> Case {
        let dir = self.root.join(format!("case-{seed}"));
        let _ = std::fs::remove_dir_all(&dir);
        for sub in ["scn", "cwd", "logs"] {
            std::fs::create_dir_all(dir.join(sub)).expect("create case folder");
        }
        Case {
            dir,
            seed,
            input: String::new(),
        }
    }

    fn case(&mut self, seed: u64) {
        let mut rng = mutate::rng(seed);
        let case = self.new_case(seed);
        match rng.random_range(0..20) {
            0..=10 => self.scenario_case(&mut rng, case),
            11..=15 => self.bed_case(&mut rng, case),
            _ => self.cache_case(&mut rng, case),
        }
    }

    /// Runs `percolate` in the case's empty working folder and lists what changed outside
    /// the output and cache folders (and the output folder's lock file beside it).
    fn spawn(
        &self,
        case: &Case,
        args: Vec<String>,
        cache_env: Option<&str>,
        limit: Duration,
    ) -> Ran {
        let before = child::listing(&case.dir);
        let root_before = top_level(&self.root);
        let outcome = child::run(&Invocation {
            cwd: &case.cwd(),
            args: args.clone(),
            cache_env,
            limit,
            logs: &case.logs(),
        });
        let after = child::listing(&case.dir);
        let allowed: Vec<PathBuf> = [
            "logs",
            "out",
            "out2",
            ".out.lock",
            ".out2.lock",
            "cache",
            "cwd/cache",
            "cwd/reports",
            "cwd/.reports.lock",
        ]
        .iter()
        .map(PathBuf::from)
        .collect();
        let allowed: Vec<&Path> = allowed.iter().map(|p| p.as_path()).collect();
        let mut outside = child::changes(&before, &after, &allowed);
        let root_after = top_level(&self.root);
        for name in root_after.difference(&root_before) {
            outside.push(format!("added {name} beside the case folders"));
        }
        let absolute = Path::new("/tmp/percolate-fuzz-absolute.parquet");
        if absolute.exists() {
            let _ = std::fs::remove_file(absolute);
            outside.push("added /tmp/percolate-fuzz-absolute.parquet".into());
        }
        Ran {
            outcome,
            outside,
            args,
        }
    }

    /// The properties every child must hold, whatever it was given.
    fn judge(&mut self, case: &Case, ran: &Ran, is_check: bool) {
        let o = &ran.outcome;
        let e = &o.stderr;
        if let Some(at) = e.find("panicked at ") {
            let rest = &e[at + "panicked at ".len()..];
            let place = rest.split(':').take(2).collect::<Vec<_>>().join(":");
            let message = rest.lines().nth(1).unwrap_or("");
            self.finding(
                case,
                ran,
                "panic",
                format!("{place}: {}", normalise(message)),
            );
        } else if o.code == Some(101) {
            self.finding(case, ran, "panic", "exit code 101".into());
        }
        if let Some(signal) = o.signal
            && !o.timed_out
        {
            let last = e.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
            self.finding(
                case,
                ran,
                "signal",
                format!("signal {signal}: {}", normalise(last)),
            );
        }
        if o.signal.is_none() && o.code.is_none() && !o.timed_out {
            self.finding(case, ran, "signal", "neither exited nor signalled".into());
        }
        if is_check && o.timed_out {
            self.finding(
                case,
                ran,
                "check-timeout",
                format!("check killed after {CHECK_LIMIT:?}"),
            );
        }
        if is_check && o.max_rss_bytes > CHECK_MEMORY {
            self.finding(case, ran, "check-memory", "check peak RSS over 2 GB".into());
        }
        let echoed = e.lines().chain(o.stdout.lines()).find_map(|l| {
            let l = l.strip_suffix('\r').unwrap_or(l);
            l.chars().find(|&c| raw_control(c)).map(|c| (c, l))
        });
        if let Some((c, line)) = echoed {
            let place = if snippet_line(line) || line.starts_with(' ') {
                "in a snippet"
            } else {
                "in a message"
            };
            let what = format!("U+{:04X} echoed raw {place}", c as u32);
            self.finding(case, ran, "raw-control", what);
        }
        if !ran.outside.is_empty() {
            let first = ran.outside[0].clone();
            let tag = if o.timed_out { " after a kill" } else { "" };
            self.finding(
                case,
                ran,
                "outside-write",
                format!("{}{tag}", normalise(&first)),
            );
        }
    }

    fn finding(&mut self, case: &Case, ran: &Ran, kind: &'static str, signature: String) {
        let key = format!("{kind}: {signature}");
        let known = KNOWN
            .iter()
            .any(|(k, s)| *k == kind && signature.contains(s));
        let group = self.groups.entry(key.clone()).or_insert_with(|| Group {
            kind,
            signature: signature.clone(),
            count: 0,
            known,
            examples: Vec::new(),
        });
        group.count += 1;
        if group.examples.len() >= EXAMPLES {
            return;
        }
        let dest = self
            .findings
            .join(format!("{kind}-{}-{}", group.count, case.seed));
        let _ = std::fs::create_dir_all(&dest);
        inputs::copy_tree(&case.scn(), &dest.join("scn"));
        let args = ran
            .args
            .iter()
            .map(|a| format!("{a:?}"))
            .collect::<Vec<_>>()
            .join(" ");
        let text = format!(
            "{key}\n\ninput (seed {}): {}\ncommand (in an empty folder beside scn/): percolate {args}\n\
             replay: PERCOLATE_FUZZ_SEED={} PERCOLATE_FUZZ_CASES=1 cargo test --release --test it fuzz -- --nocapture\n\
             outside --out/cache: {:?}\n\n{}",
            case.seed,
            case.input,
            case.seed,
            ran.outside,
            ran.outcome.describe()
        );
        std::fs::write(dest.join("finding.txt"), text).expect("write finding");
        eprintln!(
            "fuzz finding [{key}], seed {}: {}",
            case.seed,
            dest.display()
        );
        group.examples.push(dest);
    }

    /// A mutated reference scenario through `check`, then (accepted) through a small `run`.
    fn scenario_case(&mut self, rng: &mut mutate::Rng, mut case: Case) {
        self.counts.scenarios += 1;
        // Mostly the valid reference scenarios; the broken fixtures now and then.
        let valid: Vec<usize> = (0..self.corpus.len())
            .filter(|&i| !self.corpus[i].name.contains("broken"))
            .collect();
        let a = if rng.random_bool(0.8) {
            valid[rng.random_range(0..valid.len())]
        } else {
            rng.random_range(0..self.corpus.len())
        };
        let b = rng.random_range(0..self.corpus.len());
        let mutator = mutate::Mutator { words: &self.words };
        let (bytes, edits) = mutator.mutate(rng, &self.corpus[a].text, &self.corpus[b].text);
        // Bed files the reference scenario names sit next to it.
        if let Ok(entries) = std::fs::read_dir(&self.corpus[a].dir) {
            for p in entries.flatten().map(|e| e.path()) {
                if p.extension().is_some_and(|e| e == "csv") {
                    let _ = std::fs::copy(&p, case.scn().join(p.file_name().unwrap()));
                }
            }
        }
        std::fs::write(case.scn().join("case.scn"), &bytes).expect("write scenario");
        case.input = format!(
            "{} with {}",
            self.corpus[a].name,
            edits
                .iter()
                .map(|e| e.what.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        );
        // The only edit replaced one number: a rejection must be blamed on its line.
        let blamed = match edits.as_slice() {
            _ if self.corpus[a].name.contains("broken") => None,
            [only] => only
                .number_line
                .map(|l| (l, String::from_utf8_lossy(&bytes).into_owned())),
            _ => None,
        };
        self.check_then_run(rng, &case, blamed);
    }

    /// `check` the case's scenario; if accepted, maybe `run` it.
    fn check_then_run(
        &mut self,
        rng: &mut mutate::Rng,
        case: &Case,
        blamed: Option<(usize, String)>,
    ) {
        let file = "../scn/case.scn".to_string();
        let scale = ["--scale".to_string(), "0.01".into(), "--scale-bed".into()];
        let mut args = vec!["check".to_string()];
        args.extend(scale.iter().cloned());
        args.extend(["--cache".into(), "../cache".into(), file.clone()]);
        self.counts.checks += 1;
        let ran = self.spawn(case, args, None, CHECK_LIMIT);
        self.judge(case, &ran, true);
        let o = &ran.outcome;
        if o.code == Some(0) {
            self.counts.accepted += 1;
        } else if o.code.is_some() && o.code != Some(101) && !o.stderr.contains("panicked") {
            self.check_located(case, &ran, &file, blamed);
            return;
        } else {
            return;
        }
        // Accepted: a small run, the size `check` printed deciding how long it may take.
        let estimate = estimate(&o.stdout);
        let small = estimate.small;
        if !small && !rng.random_bool(0.15) {
            return;
        }
        let mut args = vec!["run".to_string(), "--threads".into(), "1".into()];
        args.extend(scale.iter().cloned());
        let cache_env = match rng.random_range(0..8) {
            0 => Some(""),
            1 => None,
            _ => {
                args.extend(["--cache".into(), "../cache".into()]);
                None
            }
        };
        if rng.random_range(0..8) != 0 {
            args.extend(["--out".into(), "../out".into()]);
        }
        args.push(file);
        self.counts.runs += 1;
        let limit = if small {
            SMALL_RUN_LIMIT
        } else {
            LARGE_RUN_LIMIT
        };
        let ran = self.spawn(case, args, cache_env, limit);
        self.judge(case, &ran, false);
        let o = &ran.outcome;
        if o.timed_out {
            self.counts.run_kills += 1;
            if small {
                let what = format!("run killed after {limit:?} where check estimated it small");
                self.finding(case, &ran, "run-timeout", what);
            }
            return;
        }
        if let Some(bound) = estimate.memory
            && o.max_rss_bytes > bound
        {
            let what = format!(
                "run peak RSS over check's estimate ({})",
                estimate.experiment
            );
            self.finding(case, &ran, "run-memory", what);
        }
        if o.code.is_some_and(|c| c != 0 && c != 101) {
            self.counts.run_refusals += 1;
            let first = o.stderr.lines().find(|l| l.contains("error")).unwrap_or("");
            let first = first.split(": error: ").last().unwrap_or(first);
            *self.refusals.entry(normalise(first)).or_default() += 1;
        }
    }

    /// A rejected scenario: every error line is located, and an edited number is blamed on
    /// its own line (or on a line using the `let` it defines).
    fn check_located(
        &mut self,
        case: &Case,
        ran: &Ran,
        file: &str,
        blamed: Option<(usize, String)>,
    ) {
        let e = &ran.outcome.stderr;
        let mut lines_blamed = Vec::new();
        let mut errors = 0;
        let mut unlocated = None;
        for line in e.lines() {
            let top = !line.starts_with(' ') && !line.starts_with('|') && !snippet_line(line);
            if !top || !(line.starts_with("error") || line.contains(": error:")) {
                continue;
            }
            errors += 1;
            match location(line, file) {
                Some(l) => lines_blamed.push(l),
                None if line.starts_with("--set #") => {}
                None => unlocated = unlocated.or(Some(line.to_string())),
            }
        }
        if let Some(line) = unlocated {
            self.finding(case, ran, "unlocated", normalise(&line));
        } else if errors == 0 {
            let first = e.lines().next().unwrap_or("(empty stderr)");
            self.finding(
                case,
                ran,
                "unlocated",
                format!("failed without an error line: {}", normalise(first)),
            );
        }
        let Some((line, text)) = blamed else { return };
        if lines_blamed.is_empty() || lines_blamed.contains(&line) {
            return;
        }
        let lines: Vec<&str> = text.split('\n').collect();
        let own = lines.get(line - 1).copied().unwrap_or("");
        // A `let`/`sweep` may be blamed where one of its names is used.
        let head = own.split('=').next().unwrap_or("");
        let defined: Vec<String> = match head.split_whitespace().next() {
            Some("let" | "sweep") => mutate::tokens(head)
                .into_iter()
                .filter(|t| t.kind == mutate::Kind::Name && t.text != "let" && t.text != "sweep")
                .map(|t| t.text)
                .collect(),
            _ => Vec::new(),
        };
        if lines_blamed.iter().any(|&l| {
            lines
                .get(l - 1)
                .is_some_and(|t| mutate::tokens(t).iter().any(|k| defined.contains(&k.text)))
        }) {
            return;
        }
        let key = own.split('=').next().unwrap_or("").trim().to_string();
        let message = e
            .lines()
            .find(|l| l.contains(": error:"))
            .and_then(|l| l.split(": error: ").nth(1))
            .unwrap_or("");
        let value = case
            .input
            .split(" → ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .unwrap_or("");
        let what = format!(
            "`{}` = {value} blamed elsewhere: {}",
            normalise(&key),
            normalise(message)
        );
        self.finding(case, ran, "blame", what);
    }

    /// A generated bed file read through `from`.
    fn bed_case(&mut self, rng: &mut mutate::Rng, mut case: Case) {
        self.counts.beds += 1;
        let (from, box_dl, what) = if rng.random_range(0..5) == 0 {
            let (from, what) = inputs::odd_from(rng, &case.scn());
            (from, [4.0, 4.0, 8.0], what)
        } else {
            let (name, bytes, box_dl, what) = inputs::bed_file(rng, self.parquet.as_deref());
            std::fs::write(case.scn().join(&name), bytes).expect("write bed");
            (name, box_dl, what)
        };
        let text = inputs::bed_scenario(&from, box_dl);
        std::fs::write(case.scn().join("case.scn"), text).expect("write scenario");
        case.input = format!("bed file: {what}");
        self.check_then_run(rng, &case, None);
    }

    /// A filled cache damaged, then the same scenario run twice: no panic, the clean run's
    /// tables, and damage reported (or repaired) once, not on every run.
    fn cache_case(&mut self, rng: &mut mutate::Rng, mut case: Case) {
        self.counts.caches += 1;
        let t = &self.templates[rng.random_range(0..self.templates.len())];
        let (scenario, template_out, base_args) =
            (t.scenario.clone(), t.out.clone(), t.args.clone());
        let cache = case.dir.join("cache");
        inputs::copy_tree(&t.cache, &cache);
        let mut what = Vec::new();
        for _ in 0..rng.random_range(1..3) {
            what.push(inputs::corrupt_cache(rng, &cache));
        }
        case.input = format!(
            "cache of {} damaged: {}",
            scenario.display(),
            what.join("; ")
        );
        std::fs::write(case.scn().join("damage.txt"), &case.input).expect("write damage");
        let mut stderrs = Vec::new();
        for out in ["../out", "../out2"] {
            let mut args = base_args.clone();
            args.extend([
                "--out".into(),
                out.into(),
                "--cache".into(),
                "../cache".into(),
            ]);
            args.push(scenario.display().to_string());
            let ran = self.spawn(&case, args, None, SMALL_RUN_LIMIT);
            self.judge(&case, &ran, false);
            let o = &ran.outcome;
            if o.timed_out {
                self.finding(
                    &case,
                    &ran,
                    "run-timeout",
                    "run on a damaged cache killed".into(),
                );
                return;
            }
            if o.code != Some(0) {
                if o.code != Some(101) && out == "../out" {
                    let first = o.stderr.lines().find(|l| l.contains("error")).unwrap_or("");
                    self.finding(&case, &ran, "cache-refused", normalise(first));
                }
                return;
            }
            // The tables must be the clean run's.
            let diff = self.spawn(
                &case,
                vec![
                    "diff".into(),
                    template_out.display().to_string(),
                    out.into(),
                ],
                None,
                CHECK_LIMIT,
            );
            self.judge(&case, &diff, false);
            if diff.outcome.code != Some(0) {
                let first = diff
                    .outcome
                    .stdout
                    .lines()
                    .chain(diff.outcome.stderr.lines())
                    .next()
                    .unwrap_or("");
                let first = first.to_string();
                self.finding(
                    &case,
                    &ran,
                    "cache-tables",
                    format!("tables differ from a clean run: {}", normalise(&first)),
                );
            }
            stderrs.push(ran);
        }
        if let [first, second] = stderrs.as_slice() {
            let warnings = |r: &Ran| -> Vec<String> {
                r.outcome
                    .stderr
                    .lines()
                    .filter(|l| l.contains("warning"))
                    .map(normalise)
                    .collect()
            };
            let again: Vec<String> = warnings(second)
                .into_iter()
                .filter(|w| warnings(first).contains(w))
                .collect();
            if let Some(w) = again.first() {
                let (w, ran) = (w.clone(), second.clone());
                self.finding(&case, &ran, "cache-warns-again", w);
            }
        }
    }

    fn summary(&self, inputs: u64, elapsed: Duration) -> String {
        let c = &self.counts;
        let mut s = format!(
            "fuzz: {inputs} inputs in {:.1} s ({} mutated scenarios, {} bed files, {} damaged caches; \
             {} checks, {} accepted, {} runs of which {} killed at their cap and {} refused after check)\n",
            elapsed.as_secs_f64(),
            c.scenarios,
            c.beds,
            c.caches,
            c.checks,
            c.accepted,
            c.runs,
            c.run_kills,
            c.run_refusals
        );
        for g in self.groups.values() {
            s.push_str(&format!(
                "  {}{}: {} × {}\n",
                if g.known { "(known) " } else { "" },
                g.kind,
                g.count,
                g.signature
            ));
            for e in &g.examples {
                s.push_str(&format!("      {}\n", e.display()));
            }
        }
        if !self.refusals.is_empty() {
            s.push_str("  run refused after check accepted (not findings):\n");
            for (r, n) in &self.refusals {
                s.push_str(&format!("    {n} × {r}\n"));
            }
        }
        let _ = std::fs::create_dir_all(&self.findings);
        let _ = std::fs::write(self.findings.join("summary.txt"), &s);
        s
    }
}

fn top_level(dir: &Path) -> std::collections::BTreeSet<String> {
    std::fs::read_dir(dir)
        .map(|r| {
            r.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

/// A snippet line of a diagnostic: `12 | text`.
fn snippet_line(line: &str) -> bool {
    let digits = line.chars().take_while(char::is_ascii_digit).count();
    digits > 0 && line[digits..].starts_with(" |")
}

/// The line of a `FILE:LINE:COL: error:` line naming `file`.
fn location(line: &str, file: &str) -> Option<usize> {
    let rest = line.strip_prefix(file)?.strip_prefix(':')?;
    let mut parts = rest.splitn(3, ':');
    let l: usize = parts.next()?.parse().ok()?;
    let _col: usize = parts.next()?.parse().ok()?;
    parts.next()?.starts_with(" error:").then_some(l)
}

/// A character a terminal acts on: C0/C1 controls other than newline and tab, DEL, bidi
/// overrides.
fn raw_control(c: char) -> bool {
    (c.is_control() && c != '\n' && c != '\t')
        || ('\u{202a}'..='\u{202e}').contains(&c)
        || ('\u{2066}'..='\u{2069}').contains(&c)
}

/// A message without the input's particulars (numbers, quoted text, hashes, long runs of
/// one character), so that one root cause gives one signature.
fn normalise(s: &str) -> String {
    // Hashes and long hex names first: a shard or entry name is not part of the cause.
    let mut words = String::new();
    let mut word = String::new();
    let flush = |word: &mut String, words: &mut String| {
        if word.len() >= 8 && word.chars().all(|c| c.is_ascii_hexdigit()) {
            words.push('…');
        } else {
            words.push_str(word);
        }
        word.clear();
    };
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            word.push(c);
        } else {
            flush(&mut word, &mut words);
            words.push(c);
        }
    }
    flush(&mut word, &mut words);
    // Then digits, controls, and long quoted names (kept to their first 24 characters).
    let mut out = String::new();
    let mut in_tick = false;
    let mut tick_len = 0;
    let mut last = '\0';
    for c in words.chars() {
        if c == '`' {
            in_tick = !in_tick;
            tick_len = 0;
            out.push('`');
            last = c;
            continue;
        }
        let c = if c.is_ascii_digit() {
            '#'
        } else if c.is_control() {
            '?'
        } else {
            c
        };
        if in_tick {
            tick_len += 1;
            if tick_len == 25 {
                out.push('…');
            }
            if tick_len > 24 {
                continue;
            }
        }
        if c == '#' && last == '#' {
            continue;
        }
        out.push(c);
        last = c;
    }
    out.chars().take(140).collect()
}

/// What `check` printed about the size of a run.
struct Estimate {
    memory: Option<u64>,
    small: bool,
    experiment: String,
}

/// Reads `memory ≈ X at peak` and the `≤ N unit` work bounds from `check`'s output; the run
/// is small when every bound is under what takes a couple of seconds here.
fn estimate(stdout: &str) -> Estimate {
    let mut memory = None;
    let mut small = true;
    let mut experiment = String::new();
    let mut points = 0.0;
    for line in stdout.lines() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("experiment") {
            experiment = rest.trim().to_string();
        }
        if let Some(rest) = t.strip_prefix("points") {
            points += rest
                .split_whitespace()
                .next()
                .and_then(|n| n.parse::<f64>().ok())
                .unwrap_or(1e9);
        }
        if let Some(rest) = t.strip_prefix("memory") {
            let mut w = rest.trim().trim_start_matches('≈').split_whitespace();
            if let (Some(n), Some(unit)) = (w.next().and_then(|n| n.parse::<f64>().ok()), w.next())
            {
                let scale = match unit {
                    "B" => 1.0,
                    "kB" => 1e3,
                    "MB" => 1e6,
                    "GB" => 1e9,
                    "TB" => 1e12,
                    _ => f64::NAN,
                };
                if scale.is_finite() {
                    memory = Some((n * scale) as u64);
                }
            }
        }
        if let Some(at) = t.find("≤ ") {
            let rest = &t[at + "≤ ".len()..];
            let n: f64 = rest
                .split_whitespace()
                .next()
                .and_then(|n| n.parse().ok())
                .unwrap_or(f64::INFINITY);
            let unit = rest
                .split_whitespace()
                .skip(1)
                .take(2)
                .collect::<Vec<_>>()
                .join(" ");
            // A fine step is a free-flight jump (≈ 6 ns) or an integrated contact step
            // (≈ 0.5 µs): the bound is on steps, so "small" must hold if all are integrated
            // (a frictionless cohesive fine never rests and integrates every step).
            let cap = if unit.starts_with("fine steps") || unit.starts_with("steps") {
                2e7
            } else if unit.starts_with("sphere relaxations") {
                1e6
            } else if unit.starts_with("collision solves") {
                5e3
            } else if unit.starts_with("force evaluations") {
                1e6
            } else if unit.starts_with("rows") {
                1e7
            } else {
                0.0
            };
            small &= n <= cap;
        }
    }
    Estimate {
        memory,
        small: small && points <= 64.0 && memory.is_some(),
        experiment,
    }
}
