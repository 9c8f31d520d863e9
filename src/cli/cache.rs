//! `percolate cache ls` and `percolate cache gc`: look into the cache and trim it.

use clap::{Args, Subcommand};
use std::path::PathBuf;
use std::time::{Duration, SystemTime};

use crate::pipeline::Store;
use crate::pipeline::store::EntryInfo;

#[derive(Subcommand, Debug)]
pub enum CacheCommand {
    /// List the entries: stage, key, size and last use (most recent first).
    Ls {
        #[command(flatten)]
        place: Place,
    },
    /// Delete entries: those unused for longer than --older-than, then the least recently
    /// used until the cache fits --max-size. Temporary folders of dead runs always go;
    /// entries being written are never touched.
    Gc {
        #[command(flatten)]
        place: Place,
        /// Delete entries last used longer ago than this: e.g. 30m, 12h, 7d, 2w.
        #[arg(long, value_name = "D", value_parser = parse_duration)]
        older_than: Option<Duration>,
        /// Then delete least recently used entries until the cache is at most this size:
        /// e.g. 500MB, 2GB, 1GiB (kB/MB/GB are powers of 1000, KiB/MiB/GiB of 1024).
        #[arg(long, value_name = "S", value_parser = parse_size)]
        max_size: Option<u64>,
    },
}

#[derive(Args, Debug)]
pub struct Place {
    /// Cache folder (default: $PERCOLATE_CACHE, or ./cache when it is unset or empty).
    #[arg(long, value_parser = parse_cache_flag)]
    cache: Option<PathBuf>,
}

impl Place {
    fn store(&self) -> Store {
        Store::located(self.cache.as_deref())
    }
}

/// The value of `--cache`: a folder; an empty one is refused (it would put the cache's
/// shards in the working directory).
pub fn parse_cache_flag(text: &str) -> Result<PathBuf, String> {
    if text.is_empty() {
        return Err(
            "the cache folder is empty; give a folder, or leave out --cache for \
                    $PERCOLATE_CACHE or ./cache"
                .into(),
        );
    }
    Ok(PathBuf::from(text))
}

/// Run a `cache` subcommand; returns the exit code.
pub fn main(command: CacheCommand) -> i32 {
    let (CacheCommand::Ls { place } | CacheCommand::Gc { place, .. }) = &command;
    let store = place.store();
    if let Err(e) = store.check_root() {
        say!("error: {e}");
        return 2;
    }
    match command {
        CacheCommand::Ls { .. } => ls(&store),
        CacheCommand::Gc {
            older_than,
            max_size,
            ..
        } => gc(&store, older_than, max_size),
    }
}

fn ls(store: &Store) -> i32 {
    let now = SystemTime::now();
    let mut entries = store.entries();
    entries.sort_by(|a, b| b.last_used.cmp(&a.last_used).then(a.key.cmp(&b.key)));
    let total: u64 = entries.iter().map(|e| e.bytes).sum();
    println!(
        "cache {}: {} entr{}, {}",
        store.root().display(),
        entries.len(),
        if entries.len() == 1 { "y" } else { "ies" },
        size(total)
    );
    if !entries.is_empty() {
        println!("{:<22} {:<12} {:>10}  last used", "stage", "key", "size");
    }
    for entry in &entries {
        println!(
            "{:<22} {:<12} {:>10}  {} ({} ago)",
            entry.stage,
            &entry.key[..12],
            size(entry.bytes),
            utc(entry.last_used),
            age(now, entry.last_used)
        );
    }
    let temporaries = store.temporaries();
    let live: Vec<String> = temporaries
        .iter()
        .filter(|t| t.alive)
        .map(|t| t.writer.clone())
        .collect();
    if !live.is_empty() {
        println!(
            "being written: {} entr{} ({})",
            live.len(),
            if live.len() == 1 { "y" } else { "ies" },
            live.join(", ")
        );
    }
    let dead = temporaries.iter().filter(|t| !t.alive).count();
    if dead > 0 {
        println!(
            "left by killed runs: {dead} temporary folder{} (the next run or `percolate cache gc` \
             deletes them)",
            if dead == 1 { "" } else { "s" }
        );
    }
    0
}

fn gc(store: &Store, older_than: Option<Duration>, max_size: Option<u64>) -> i32 {
    let now = SystemTime::now();
    let swept = store.remove_dead_temporaries();
    let mut entries = store.entries();
    // Least recently used first.
    entries.sort_by(|a, b| a.last_used.cmp(&b.last_used).then(a.key.cmp(&b.key)));
    let mut doomed: Vec<EntryInfo> = Vec::new();
    let mut kept: Vec<EntryInfo> = Vec::new();
    for entry in entries {
        let unused = now.duration_since(entry.last_used).unwrap_or_default();
        match older_than {
            Some(limit) if unused > limit => doomed.push(entry),
            _ => kept.push(entry),
        }
    }
    if let Some(limit) = max_size {
        let mut total: u64 = kept.iter().map(|e| e.bytes).sum();
        let mut index = 0;
        while total > limit && index < kept.len() {
            total -= kept[index].bytes;
            index += 1;
        }
        doomed.extend(kept.drain(..index));
    }
    let mut freed = 0u64;
    let mut removed = 0usize;
    let mut code = 0;
    for entry in &doomed {
        match store.remove(entry) {
            Ok(()) => {
                println!(
                    "removed {:<22} {:<12} {:>10}  last used {} ago",
                    entry.stage,
                    &entry.key[..12],
                    size(entry.bytes),
                    age(now, entry.last_used)
                );
                freed += entry.bytes;
                removed += 1;
            }
            Err(e) => {
                say!("error: removing {}: {e}", entry.path.display());
                code = 1;
            }
        }
    }
    let left: u64 = kept.iter().map(|e| e.bytes).sum();
    println!(
        "removed {removed} entr{} ({} freed){}; {} entr{} ({}) remain",
        if removed == 1 { "y" } else { "ies" },
        size(freed),
        if swept > 0 {
            format!(" and {swept} temporary folder(s) of killed runs")
        } else {
            String::new()
        },
        kept.len(),
        if kept.len() == 1 { "y" } else { "ies" },
        size(left)
    );
    if older_than.is_none() && max_size.is_none() {
        println!("(give --older-than D or --max-size S to delete entries)");
    }
    code
}

/// `30s`, `30m`, `12h`, `7d`, `2w` (a decimal number and one unit).
fn parse_duration(text: &str) -> Result<Duration, String> {
    let text = text.trim();
    let split = text
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .ok_or_else(|| format!("`{text}` has no unit; write e.g. 30m, 12h, 7d or 2w"))?;
    let (number, unit) = text.split_at(split);
    let value: f64 = number
        .parse()
        .map_err(|_| format!("`{text}`: expected a number then a unit, e.g. 7d"))?;
    let seconds = match unit.trim() {
        "s" => 1.0,
        "m" | "min" => 60.0,
        "h" => 3600.0,
        "d" => 86_400.0,
        "w" => 7.0 * 86_400.0,
        other => {
            return Err(format!(
                "unknown unit `{other}` in `{text}`; use s, m, h, d or w"
            ));
        }
    };
    Duration::try_from_secs_f64(value * seconds).map_err(|e| format!("`{text}`: {e}"))
}

/// `500MB`, `2GB`, `1GiB`, `123` (bytes): the size parser `PERCOLATE_MEMORY_LIMIT` uses.
fn parse_size(text: &str) -> Result<u64, String> {
    let bytes = crate::pipeline::estimate::parse_size(text).ok_or_else(|| {
        format!(
            "`{}` is not a size; write bytes or a number with kB, MB, GB, TB (powers of 1000) \
             or KiB, MiB, GiB, TiB (powers of 1024), e.g. 500MB or 2GiB",
            text.trim()
        )
    })?;
    if bytes > u64::MAX as f64 {
        return Err(format!("`{}` is too large", text.trim()));
    }
    Ok(bytes.round() as u64)
}

/// Bytes for people, as every size the tool prints ([`human_bytes`](crate::pipeline::estimate::human_bytes)).
fn size(bytes: u64) -> String {
    crate::pipeline::estimate::human_bytes(bytes as f64)
}

fn age(now: SystemTime, then: SystemTime) -> String {
    let s = now.duration_since(then).unwrap_or_default().as_secs();
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min", s / 60),
        3600..86_400 => format!("{} h", s / 3600),
        _ => format!("{} d", s / 86_400),
    }
}

/// `YYYY-MM-DD HH:MM UTC`: the report's date (`report::provenance::utc_text`) to the minute.
fn utc(time: SystemTime) -> String {
    let full = crate::report::provenance::utc_text(time);
    // `YYYY-MM-DD HH:MM:SS UTC` → drop `:SS`.
    format!("{} UTC", &full[..full.len() - " UTC".len() - 3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_and_sizes_parse_with_their_units() {
        assert_eq!(
            parse_duration("7d").unwrap(),
            Duration::from_secs(7 * 86_400)
        );
        assert_eq!(
            parse_duration("12h").unwrap(),
            Duration::from_secs(12 * 3600)
        );
        assert_eq!(parse_duration("1.5m").unwrap(), Duration::from_secs(90));
        assert!(parse_duration("7").is_err() && parse_duration("7y").is_err());
        assert_eq!(parse_size("500MB").unwrap(), 500_000_000);
        assert_eq!(parse_size("2GB").unwrap(), 2_000_000_000);
        assert_eq!(parse_size("1GiB").unwrap(), 1 << 30);
        assert_eq!(parse_size("123").unwrap(), 123);
        assert!(parse_size("5 parsecs").is_err());
    }

    #[test]
    fn dates_are_civil_utc() {
        let t = SystemTime::UNIX_EPOCH + Duration::from_secs(1_781_508_060);
        // 1 781 508 060 s after the epoch is 2026-06-15 07:21 UTC.
        assert_eq!(utc(t), "2026-06-15 07:21 UTC");
        assert_eq!(utc(SystemTime::UNIX_EPOCH), "1970-01-01 00:00 UTC");
    }
}
