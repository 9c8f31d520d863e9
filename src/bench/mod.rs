//! `percolate bench`: speed against error on paired settings (issue #5).

use std::path::Path;

/// Run the benchmark of `file` (None: the built-in benchmark scene) and write
/// `out_dir/report.md` and `out_dir/bench.parquet`. Returns the process exit code.
pub fn run(_file: Option<&Path>, _out_dir: &Path, _quiet: bool) -> i32 {
    eprintln!("error: `percolate bench` is not available yet");
    1
}
