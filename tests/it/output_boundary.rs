//! Every sink that user text reaches escapes it at one boundary: the Slurm script (shell
//! words, comments included; control characters refused), report.md (Markdown text, code
//! spans, fences, table cells), the terminal (control characters shown escaped) and figure
//! file names (distinct values, distinct files). Each test drives the real binary with
//! names, paths and values built to break the sink.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A collision sweep: two points per tag, fast (four impact speeds).
fn scenario(tags: &str) -> String {
    format!(
        r#"
name = "boundary"
let Bo = 8
let tag = "x"
material glass {{ density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }}
particle large {{ material = glass  diameter = 4 mm }}
particle fine  {{ material = glass  diameter = d_l / 7 }}
contact fine large {{
  normal  = dmt(bond = Bo)
  damping = restitution(0.6)
}}
collision {{ target = large  projectile = fine  speeds = logspace(0.05, 2, 4) * v_g }}
sweep Bo = [1, 2]
sweep tag = [{tags}]
measure restitution
measure critical_velocity
"#
    )
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("percolate-boundary-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn percolate(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .current_dir(dir)
        .env_remove("PERCOLATE_CACHE")
        .args(args)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Every file under `dir` named `word`.
fn files_named(dir: &Path, word: &str) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = entry.path();
            if entry.file_name().to_string_lossy() == word {
                found.push(path.clone());
            }
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                stack.push(path);
            }
        }
    }
    found
}

fn executable(path: &Path, body: &str) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::write(path, body).unwrap();
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// Runs `script` with `bash` as a user on a login node would, with a fake `sbatch` on
/// PATH that records its arguments and runs the job's `--wrap` command with `sh` (as Slurm
/// does), and a fake `percolate` that records the arguments each job passes it. Returns
/// the recorded invocations of the fake `percolate`, one argument list each.
fn submit(dir: &Path, script: &str) -> Vec<Vec<String>> {
    let bin = dir.join("fake-bin");
    std::fs::create_dir_all(&bin).unwrap();
    executable(
        &bin.join("sbatch"),
        r#"#!/bin/sh
wrap=
for a in "$@"; do printf '%s\n' "$a" >> "$FAKE_LOG.sbatch"; done
while [ $# -gt 0 ]; do
  if [ "$1" = --wrap ]; then wrap=$2; shift; fi
  shift
done
SLURM_ARRAY_TASK_ID=0 sh -c "$wrap" > /dev/null 2>&1
echo 42
"#,
    );
    executable(
        &bin.join("percolate"),
        r#"#!/bin/sh
for a in "$@"; do printf '%s\n' "$a" >> "$FAKE_LOG"; done
printf '%s\n' '--end--' >> "$FAKE_LOG"
"#,
    );
    let job = dir.join("job.sh");
    std::fs::write(&job, script).unwrap();
    let syntax = Command::new("bash").arg("-n").arg(&job).output().unwrap();
    assert!(syntax.status.success(), "bash -n: {}", text(&syntax.stderr));
    let log = dir.join("fake-log");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let run = Command::new("bash")
        .arg(&job)
        .current_dir(dir)
        .env("PATH", path)
        .env("PERCOLATE", bin.join("percolate"))
        .env("PERCOLATE_LOGS", dir.join("logs"))
        .env("FAKE_LOG", &log)
        .env_remove("PERCOLATE_CACHE")
        .output()
        .unwrap();
    assert!(run.status.success(), "bash job.sh: {}", text(&run.stderr));
    let recorded = std::fs::read_to_string(&log).unwrap_or_default();
    recorded
        .split("--end--\n")
        .filter(|s| !s.is_empty())
        .map(|s| s.lines().map(String::from).collect())
        .collect()
}

#[test]
fn a_file_name_with_a_newline_cannot_put_a_command_into_the_slurm_script() {
    let d = temp("slurm-newline");
    let name = "x\ntouch PWNED\n#.scn";
    std::fs::write(d.join(name), scenario(r#""a", "b""#)).unwrap();
    let o = percolate(&d, &["plan", name, "--slurm"]);
    // Whatever was printed is run as a user would: nothing in it may execute.
    let script = text(&o.stdout);
    if !script.is_empty() {
        submit(&d, &script);
    }
    assert!(
        files_named(&d, "PWNED").is_empty(),
        "the script ran a command from the file name:\n{script}"
    );
    assert_eq!(o.status.code(), Some(2), "{script}");
    let err = text(&o.stderr);
    assert!(
        err.contains(r"x\ntouch PWNED\n#.scn") && err.contains("control character"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "the value is shown escaped: {err}");

    // A `--set` value with a control character is refused the same way.
    std::fs::write(d.join("plain.scn"), scenario(r#""a", "b""#)).unwrap();
    let o = percolate(
        &d,
        &[
            "plan",
            "plain.scn",
            "--slurm",
            "--set",
            "Bo = 2 # \u{1b}[2J",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    let err = text(&o.stderr);
    assert!(
        err.contains(r"\u{1b}[2J") && !err.contains('\u{1b}'),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn quotes_spaces_and_substitutions_reach_the_jobs_as_written() {
    let d = temp("slurm-words");
    let hostile = "it's \"$(touch PWNED)\" `touch PWNED2` $HOME";
    let folder = d.join(hostile);
    std::fs::create_dir_all(&folder).unwrap();
    let file = folder.join(format!("{hostile}.scn"));
    std::fs::write(&file, scenario(r#""a", "b""#)).unwrap();
    let set = "Bo = 2 # $(touch PWNED) `touch PWNED` 'q' \"x\" \\";
    let out = d.join(format!("out {hostile}"));
    let cache = d.join(format!("cache {hostile}"));
    let o = percolate(
        &d,
        &[
            "plan",
            file.to_str().unwrap(),
            "--slurm",
            "--set",
            set,
            "--out",
            out.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
            "--partition",
            "p $(touch PWNED)",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let jobs = submit(&d, &text(&o.stdout));
    for pwned in ["PWNED", "PWNED2"] {
        assert!(files_named(&d, pwned).is_empty(), "a value was executed");
    }
    assert_eq!(jobs.len(), 2, "one array task and the assembly: {jobs:?}");
    let value_after = |job: &[String], flag: &str| {
        job.iter()
            .position(|a| a == flag)
            .and_then(|i| job.get(i + 1))
            .cloned()
    };
    for job in &jobs {
        assert_eq!(job[0], "run");
        assert_eq!(job[1], file.to_str().unwrap(), "{job:?}");
        assert_eq!(value_after(job, "--set").as_deref(), Some(set), "{job:?}");
        assert_eq!(
            value_after(job, "--cache").as_deref(),
            cache.to_str(),
            "{job:?}"
        );
    }
    assert_eq!(value_after(&jobs[1], "--out").as_deref(), out.to_str());
    let sbatch = std::fs::read_to_string(d.join("fake-log.sbatch")).unwrap();
    assert!(
        sbatch.contains("--partition=p $(touch PWNED)\n"),
        "{sbatch}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// `markdown` with code spans and fenced blocks removed (their text is literal).
fn outside_code(markdown: &str) -> String {
    let mut out = String::new();
    let mut in_fence: Option<String> = None;
    for line in markdown.lines() {
        let ticks: String = line.chars().take_while(|&c| c == '`').collect();
        match &in_fence {
            Some(fence) => {
                if line.trim_end() == fence.as_str() {
                    in_fence = None;
                }
                continue;
            }
            None if ticks.len() >= 3 => {
                in_fence = Some(ticks);
                continue;
            }
            None => {}
        }
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            if chars[i] == '\\' {
                out.extend(&chars[i..(i + 2).min(chars.len())]);
                i += 2;
                continue;
            }
            if chars[i] == '`' {
                let n = chars[i..].iter().take_while(|&&c| c == '`').count();
                // The closing run of exactly n backticks.
                let mut j = i + n;
                let mut close = None;
                while j < chars.len() {
                    let m = chars[j..].iter().take_while(|&&c| c == '`').count();
                    if m == n {
                        close = Some(j + m);
                        break;
                    }
                    j += m.max(1);
                }
                if let Some(end) = close {
                    out.push_str("CODE");
                    i = end;
                    continue;
                }
            }
            out.push(chars[i]);
            i += 1;
        }
        out.push('\n');
    }
    out
}

/// The cells of a table row: split at `|` not escaped by a backslash.
fn cells(row: &str) -> usize {
    let mut count = 0;
    let mut escaped = false;
    for c in row.chars() {
        if c == '|' && !escaped {
            count += 1;
        }
        escaped = c == '\\' && !escaped;
    }
    count
}

#[test]
fn report_shows_names_values_and_paths_as_text() {
    let d = temp("markdown");
    let file = "a\n<b>`x`<i> | y\r.scn";
    let tags = "\"p|q\", \"p q\", \"`code` <b>bold</b>\", \"bel\u{7}<i>x</i>\", \"esc\u{1b}[31m\"";
    std::fs::write(d.join(file), scenario(tags)).unwrap();
    let set = "Bo = 1 + 1 # `x` ``y`` <img src=x onerror=alert(1)>";
    let o = percolate(
        &d,
        &[
            "run", file, "--out", "out", "--cache", "cache", "-q", "--set", set,
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let md = std::fs::read_to_string(d.join("out/report.md")).unwrap();
    assert!(!md.contains('\r') && !md.contains('\u{1b}'), "{md}");
    let prose = outside_code(&md);
    // The only HTML is the layout's own.
    for (at, _) in prose.match_indices('<') {
        let before = prose[..at].chars().last();
        let tag = &prose[at..];
        // Only `<` that opens a tag (a letter, `/`, `!` or `?` after it) is HTML; `δ < 0` is prose.
        let opens = tag[1..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || "/!?".contains(c));
        assert!(
            !opens
                || before == Some('\\')
                || ["<details>", "</details>", "<summary>", "</summary>"]
                    .iter()
                    .any(|t| tag.starts_with(t)),
            "raw HTML in report.md: {}",
            &tag[..tag.len().min(40)]
        );
    }
    // Every table keeps its column count, row by row.
    let mut header: Option<usize> = None;
    for line in prose.lines() {
        if line.starts_with('|') {
            let n = cells(line);
            match header {
                None => header = Some(n),
                Some(h) => assert_eq!(n, h, "a row lost its columns: {line}"),
            }
        } else {
            header = None;
        }
    }
    // The values are all there, as text.
    for shown in [
        r"p\|q",
        r"\`code\` \<b>bold\</b>",
        r"bel\\u{7}\<i>x\</i>",
        r"esc\\u{1b}[31m",
    ] {
        let shown = shown.replace("[31m", r"\[31m");
        assert!(md.contains(&shown), "{shown} missing from:\n{md}");
    }
    // The path and the override in code spans whose fences outgrow their backticks.
    assert!(md.contains(r"``a\n<b>`x`<i> | y\r.scn``"), "{md}");
    assert!(
        md.contains(&format!(", with ```--set {set}``` (the text")),
        "{md}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn distinct_sweep_values_get_distinct_figures() {
    let d = temp("figure-names");
    std::fs::write(d.join("tags.scn"), scenario(r#""p|q", "p q", "p_q""#)).unwrap();
    let o = percolate(
        &d,
        &["run", "tags.scn", "--out", "out", "--cache", "cache", "-q"],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let md = std::fs::read_to_string(d.join("out/report.md")).unwrap();
    let figures: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("![Effective restitution"))
        .filter_map(|l| l.rsplit_once("](").map(|(_, f)| f.trim_end_matches(')')))
        .collect();
    assert_eq!(figures.len(), 3, "one figure per tag:\n{md}");
    let mut files: Vec<String> = figures.iter().map(|f| f.replace('\\', "")).collect();
    for f in &files {
        assert!(d.join("out").join(f).is_file(), "{f} is not written");
    }
    files.sort();
    files.dedup();
    assert_eq!(files.len(), 3, "two values share a figure: {figures:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn control_characters_reach_the_terminal_escaped() {
    let d = temp("terminal");
    let name = "esc\u{1b}[31m.scn";
    let source = scenario(r#""a", "b""#).replace(
        "young = 10 MPa  poisson = 0.17 }",
        "yung = 10 MPa  poisson = 0.17 }  # \u{1b}]0;title\u{7}\u{1b}[2J",
    );
    std::fs::write(d.join(name), source).unwrap();
    let o = percolate(&d, &["check", name]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err:?}");
    assert!(
        err.contains(r"esc\u{1b}[31m.scn:"),
        "the file is named: {err}"
    );
    assert!(err.contains(r"\u{1b}]0;title\u{7}\u{1b}[2J"), "{err}");
    // The caret still stands under `yung`.
    let lines: Vec<&str> = err.lines().collect();
    let at = lines.iter().position(|l| l.contains("yung = 10")).unwrap();
    let column = lines[at].find("yung").unwrap();
    assert_eq!(lines[at + 1].find('^'), Some(column), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bidirectional_overrides_reach_the_terminal_escaped() {
    // Before: a right-to-left override inside a name was echoed raw in the parse error and
    // its snippet, reordering the rest of the line on screen.
    let d = temp("bidi");
    let source = scenario(r#""a", "b""#).replace("name = ", "\u{202e}name = ");
    std::fs::write(d.join("s.scn"), source).unwrap();
    let o = percolate(&d, &["check", "s.scn"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    for c in ['\u{202e}', '\u{2066}', '\u{200f}'] {
        assert!(!err.contains(c), "{err:?}");
    }
    assert!(err.contains(r"\u{202e}"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_damaged_cache_entry_is_reported_with_its_bytes_escaped() {
    // Before: the warning quoted the manifest's parse error, and with it a raw DEL (or any
    // byte a damaged file holds), straight to the terminal.
    let d = temp("damaged");
    std::fs::write(d.join("s.scn"), scenario(r#""a", "b""#)).unwrap();
    let o = percolate(&d, &["run", "s.scn", "--out", "a", "--cache", "c", "-q"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let manifest = files_named(&d.join("c"), "manifest.json").remove(0);
    let damaged = std::fs::read_to_string(&manifest).unwrap().replacen(
        "compute_seconds",
        "compute_sec\u{7f}nds",
        1,
    );
    std::fs::write(&manifest, damaged).unwrap();
    let o = percolate(&d, &["run", "s.scn", "--out", "a", "--cache", "c"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("is corrupt"), "{err}");
    assert!(
        !err.contains('\u{7f}') && !err.contains('\u{1b}'),
        "{err:?}"
    );
    assert!(err.contains(r"\u{7f}"), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn diff_errors_name_the_file() {
    let d = temp("diff");
    std::fs::write(d.join("s.scn"), scenario(r#""a", "b""#)).unwrap();
    let o = percolate(&d, &["run", "s.scn", "--out", "a", "--cache", "c", "-q"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    std::fs::create_dir_all(d.join("b")).unwrap();
    for entry in std::fs::read_dir(d.join("a")).unwrap().flatten() {
        std::fs::copy(entry.path(), d.join("b").join(entry.file_name())).unwrap();
    }
    // A damaged table, and a folder where a table should be.
    std::fs::write(d.join("b/summary.parquet"), b"PAR1 not a table").unwrap();
    let o = percolate(&d, &["diff", "a", "b"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(err.contains("b/summary.parquet: "), "{err}");
    std::fs::remove_file(d.join("b/summary.parquet")).unwrap();
    std::fs::create_dir_all(d.join("b/summary.parquet")).unwrap();
    let o = percolate(&d, &["diff", "a", "b"]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(err.contains("b/summary.parquet: "), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}
