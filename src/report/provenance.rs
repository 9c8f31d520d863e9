//! What identifies a run in its report beyond its [`Provenance`] (which the pipeline
//! carries): the tool's version and git commit, and the run's date as text.

use std::time::{Duration, SystemTime, UNIX_EPOCH};

pub use crate::pipeline::Provenance;

/// The crate version, e.g. `0.1.0`.
pub fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// The git commit the binary was built from (`-dirty` when tracked files differed from
/// it), as recorded by `build.rs`; None outside a git checkout.
pub fn git_commit() -> Option<&'static str> {
    option_env!("PERCOLATE_GIT_COMMIT").filter(|c| !c.is_empty())
}

/// `t` as `YYYY-MM-DD HH:MM:SS UTC` (proleptic Gregorian calendar, no time-zone database).
pub fn utc_text(t: SystemTime) -> String {
    let secs = t
        .duration_since(UNIX_EPOCH)
        .unwrap_or(Duration::ZERO)
        .as_secs();
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Days since 1970-01-01 → (year, month, day): H. Hinnant's `civil_from_days`.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(utc_text(UNIX_EPOCH), "1970-01-01 00:00:00 UTC");
        // 2000-02-29 12:34:56 UTC = 951827696 s (a leap day in a century leap year).
        let t = UNIX_EPOCH + Duration::from_secs(951_827_696);
        assert_eq!(utc_text(t), "2000-02-29 12:34:56 UTC");
        let t = UNIX_EPOCH + Duration::from_secs(1_797_120_000);
        assert_eq!(utc_text(t), "2026-12-13 00:00:00 UTC");
    }
}
