//! `percolate plan FILE --slurm`: a submit script for a Slurm cluster.
//!
//! One array task per group of sweep points runs `percolate run FILE --point A-B` against a
//! cache on the cluster's shared file system; stage keys are content hashes, so tasks that
//! need the same bed compute it once or harmlessly twice, and a resubmitted job skips what
//! the cache holds. A final job, started when the array has ended (`afterany`, so that it
//! also runs when a task failed and can say which), assembles the tables and the report
//! from the cache alone (`--cached-only`): every stage a hit, missing points named with
//! their task's log.

use std::path::Path;

use crate::pipeline::shell_quote;

/// What the script asks Slurm for, per array task.
#[derive(Clone, Debug)]
pub struct Resources {
    pub partition: Option<String>,
    /// `--time`, Slurm syntax (`MM`, `HH:MM:SS`, `D-HH`).
    pub time: String,
    /// `--mem`, Slurm syntax (`500M`, `4G`).
    pub mem: String,
    /// `--mem` of the assembly job, which holds every point's outputs at once.
    pub assemble_mem: String,
    pub cpus: usize,
    pub points_per_task: usize,
}

/// `text` as one shell word for the script, or why it cannot be one. Every value that
/// reaches the script goes through here, comments included: a control character (a
/// newline ends a `#` comment and starts a command; CR, ESC and the rest confuse
/// terminals, editors and Slurm's `--wrap`) is refused rather than quoted, naming `what`.
pub fn word(what: &str, text: &str) -> Result<String, String> {
    match text.chars().find(|c| c.is_control()) {
        Some(c) => Err(format!(
            "{what} {} contains the control character {}; a Slurm script cannot carry it \
             safely (rename the file or change the value)",
            crate::diag::escape_controls(text),
            c.escape_unicode()
        )),
        None => Ok(shell_quote(text)),
    }
}

/// A path as a script word: [`word`] of its text, refused when it is not UTF-8 (the
/// script would name another file).
fn path_word(what: &str, path: &Path) -> Result<String, String> {
    match path.to_str() {
        Some(text) => word(what, text),
        None => Err(format!(
            "{what} {} is not valid UTF-8; a Slurm script cannot name it exactly",
            crate::diag::escape_controls(&path.to_string_lossy())
        )),
    }
}

/// What the jobs run. `binary`, `scenario` and `cache` should be absolute paths on the
/// cluster's shared file system; `sets` are the `--set` overrides, passed to every job.
pub struct Job<'a> {
    pub binary: &'a Path,
    pub scenario: &'a Path,
    /// The scenario's `name`.
    pub name: &'a str,
    /// Its number of sweep points.
    pub points: usize,
    pub cache: &'a Path,
    pub sets: &'a [String],
    /// Output folder of the assembly job.
    pub out: Option<&'a Path>,
    /// `--scale F` of the generating `plan`: the scaled counts are in the stage keys, so the
    /// tasks and the assembly must all run at the same F, or the assembly finds no point.
    pub scale: Option<f64>,
    /// `--scale-bed` (with `scale`), for the same reason.
    pub scale_bed: bool,
}

/// The submit script, or the value that cannot go into it.
pub fn script(job: &Job, r: &Resources) -> Result<String, String> {
    let Job {
        binary,
        scenario,
        name,
        points,
        cache,
        sets,
        out,
        scale,
        scale_bed,
    } = *job;
    let k = r.points_per_task.max(1);
    let tasks = points.div_ceil(k);
    let mut common = format!("--cache \"$CACHE\" --threads {}", r.cpus);
    for set in sets {
        common += &format!(" --set {}", word("--set value", set)?);
    }
    if let Some(f) = scale {
        // `{f}` prints the shortest text that reads back as the same f64: the same keys.
        common += &format!(" --scale {f}");
        if scale_bed {
            common += " --scale-bed";
        }
    }
    let partition = match &r.partition {
        Some(p) => format!(" --partition={}", word("--partition", p)?),
        None => String::new(),
    };
    let out_arg = match out {
        Some(o) => format!(" --out {}", path_word("--out folder", o)?),
        None => String::new(),
    };
    // The jobs' command lines, each passed to `--wrap` as one single-quoted word (the
    // overrides inside are quoted again, so any value survives both shells).
    let task = format!(
        "first=$(( SLURM_ARRAY_TASK_ID * {k} )); last=$(( first + {k} - 1 )); \
         if [ \"$last\" -ge {points} ]; then last={last_point}; fi; \
         exec \"$PERCOLATE\" run \"$SCENARIO\" {common} --point \"$first-$last\"",
        last_point = points.saturating_sub(1),
    );
    let assemble = format!(
        "exec \"$PERCOLATE\" run \"$SCENARIO\" {common}{out_arg} --cached-only \
         --points-per-task {k} --task-logs \"$LOGS/task-%a.out\""
    );
    let scenario = path_word("scenario path", scenario)?;
    let name_word = word("scenario name", name)?;
    Ok(format!(
        r#"#!/usr/bin/env bash
# Submit script for a Slurm cluster, written by `percolate plan --slurm`
# ({version}) for {scenario}: {points} sweep point(s) in {tasks} array task(s) of at most
# {k} point(s). Run it with `bash` on a login node; it prints the two job ids.
# Every job reads and writes the shared cache below; a resubmission skips what it holds.
set -euo pipefail
PERCOLATE=${{PERCOLATE:-{binary}}}
SCENARIO={scenario}
CACHE=${{PERCOLATE_CACHE:-{cache}}}
LOGS=${{PERCOLATE_LOGS:-"$PWD"/slurm-{name_word}}}
mkdir -p "$LOGS"
export PERCOLATE SCENARIO CACHE LOGS

array=$(sbatch --parsable --job-name={job} --array=0-{last_task}{partition} \
  --cpus-per-task={cpus} --time={time} --mem={mem} --output="$LOGS/task-%a.out" \
  --export=ALL --wrap {task})

# afterany, not afterok: the assembly must also run when a task failed, to say which.
final=$(sbatch --parsable --job-name={job_assemble}{partition} \
  --dependency=afterany:"$array" --kill-on-invalid-dep=yes \
  --cpus-per-task=1 --time={time} --mem={assemble_mem} --output="$LOGS/assemble.out" \
  --export=ALL --wrap {assemble})

echo "$array $final"
"#,
        version = concat!("percolate ", env!("CARGO_PKG_VERSION")),
        binary = path_word("percolate binary", binary)?,
        cache = path_word("cache folder", cache)?,
        job = word("job name", &format!("percolate-{name}"))?,
        job_assemble = word("job name", &format!("percolate-{name}-assemble"))?,
        last_task = tasks.saturating_sub(1),
        cpus = r.cpus,
        time = word("--time", &r.time)?,
        mem = word("--mem", &r.mem)?,
        assemble_mem = word("--mem", &r.assemble_mem)?,
        // The command lines hold only quoted words: quoting them again is safe.
        task = shell_quote(&task),
        assemble = shell_quote(&assemble),
    ))
}

/// Parse `--point` values: `I`, `A-B` (inclusive) or comma lists of these. Every index
/// must be below `points`.
pub fn parse_points(values: &[String], points: usize) -> Result<Vec<usize>, String> {
    let mut out = Vec::new();
    for value in values {
        for part in value.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let index = |text: &str| {
                text.trim().parse::<usize>().map_err(|_| {
                    format!("--point {part}: expected a point index, a range A-B or a list")
                })
            };
            let (a, b) = match part.split_once('-') {
                Some((a, b)) => (index(a)?, index(b)?),
                None => (index(part)?, index(part)?),
            };
            if a > b {
                return Err(format!("--point {part}: the range is empty ({a} > {b})"));
            }
            if b >= points {
                return Err(format!(
                    "--point {part}: the scenario has {points} sweep point(s), 0 to {}",
                    points.saturating_sub(1)
                ));
            }
            out.extend(a..=b);
        }
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// Seconds per unit of estimated work, by the estimate's unit (measured on this project's
/// 2-core reference machine, docs/performance.md, rounded up): a fine-step of the engine
/// about 6 ns, an integrated pair step 150 ns, a 1-D collision solve up to 50 µs, one
/// sphere relaxation of bed growth 4.3 µs (paper bed: 9387 spheres in 1.4 s). The work
/// estimates are upper bounds (every fine integrated every step), so the limits err long.
pub fn seconds_per_unit(unit: &str) -> f64 {
    match unit {
        "fine steps" => 6e-9,
        "steps" => 1.5e-7,
        "collision solves" => 5e-5,
        "sphere relaxations" => 4.3e-6,
        "spheres read" | "rows" | "force evaluations" => 1e-6,
        _ => 1e-6,
    }
}

/// Default `--time` of a task from the stage estimate of its work, in seconds: four times
/// the estimate plus ten minutes of slack, rounded up to whole minutes (a too-short limit
/// kills the task; a generous one only delays scheduling).
pub fn time_limit(seconds_per_task: f64) -> String {
    let minutes = ((4.0 * seconds_per_task.max(0.0) + 600.0) / 60.0).ceil() as u64;
    format!("{:02}:{:02}:00", minutes / 60, minutes % 60)
}

/// Default `--mem` of a task from its estimated peak bytes: twice the estimate plus 256 MB
/// for the binary and its buffers, in MB.
pub fn mem_limit(bytes_per_task: f64) -> String {
    let mb = ((2.0 * bytes_per_task.max(0.0)) / 1e6 + 256.0).ceil() as u64;
    format!("{mb}M")
}

/// `--time`: a Slurm time limit (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS), checked
/// here so that a typo fails at `plan`, not when `sbatch` reads the script.
pub fn parse_time(text: &str) -> Result<String, String> {
    let digits = |p: &str| !p.is_empty() && p.len() <= 4 && p.bytes().all(|b| b.is_ascii_digit());
    let (days, clock) = match text.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, text),
    };
    let parts: Vec<&str> = clock.split(':').collect();
    let ok = days.is_none_or(digits)
        && parts.iter().all(|p| digits(p))
        && (1..=3).contains(&parts.len());
    if ok {
        Ok(text.to_string())
    } else {
        Err(format!(
            "`{text}` is not a Slurm time limit: use MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or \
             D-HH:MM:SS (e.g. `--time 2:00:00`)"
        ))
    }
}

/// `--mem`: a Slurm memory size, a whole number with an optional unit K, M, G or T.
pub fn parse_memory(text: &str) -> Result<String, String> {
    let number = text.trim_end_matches(['K', 'M', 'G', 'T', 'k', 'm', 'g', 't']);
    let unit = text.len() - number.len();
    if !number.is_empty() && unit <= 1 && number.bytes().all(|b| b.is_ascii_digit()) {
        Ok(text.to_string())
    } else {
        Err(format!(
            "`{text}` is not a Slurm memory size: use a whole number with K, M, G or T (e.g. \
             `--mem 4G`)"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_lists() {
        let p = |v: &[&str]| parse_points(&v.iter().map(|s| s.to_string()).collect::<Vec<_>>(), 10);
        assert_eq!(p(&["3"]), Ok(vec![3]));
        assert_eq!(p(&["2-4", "9", "3"]), Ok(vec![2, 3, 4, 9]));
        assert_eq!(p(&["0,5-6"]), Ok(vec![0, 5, 6]));
        assert!(p(&["10"]).unwrap_err().contains("0 to 9"));
        assert!(p(&["4-2"]).is_err());
        assert!(p(&["x"]).is_err());
    }

    #[test]
    fn words_are_quoted_and_control_characters_refused() {
        assert_eq!(word("v", "a'b").as_deref(), Ok(r"'a'\''b'"));
        for bad in ["x\ntouch PWNED", "a\rb", "\u{1b}[31m", "\u{7f}", "\u{85}"] {
            let e = word("--set value", bad).unwrap_err();
            assert!(e.starts_with("--set value ") && !e.contains(bad), "{e}");
        }
    }

    #[test]
    fn limits() {
        assert_eq!(time_limit(0.0), "00:10:00");
        assert_eq!(time_limit(900.0), "01:10:00");
        assert_eq!(mem_limit(1e8), "456M");
    }

    #[test]
    fn slurm_time_and_memory_are_checked() {
        for ok in ["30", "30:00", "2:00:00", "1-12", "1-12:30", "1-12:30:00"] {
            assert_eq!(super::parse_time(ok).as_deref(), Ok(ok));
        }
        for bad in ["abc", "", "1:2:3:4", "-5", "1-", "2h"] {
            assert!(super::parse_time(bad).is_err(), "{bad}");
        }
        for ok in ["4000", "4G", "512M", "1T"] {
            assert_eq!(super::parse_memory(ok).as_deref(), Ok(ok));
        }
        for bad in ["4Q", "G", "4GB", "-1G", "1.5G"] {
            assert!(super::parse_memory(bad).is_err(), "{bad}");
        }
    }
}
