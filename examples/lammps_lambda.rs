//! λ from LAMMPS runs of exported percolation decks, beside percolate's run of the same file,
//! both through percolate's censored maximum likelihood (`measure::trap_depth::estimate`,
//! docs/physics.md §11.2, §14.8):
//!
//! ```sh
//! cargo run --release --example lammps_lambda -- RUNS PERCOLATE_OUT > results.json
//! ```
//!
//! RUNS holds one folder per point (`pP/` with `pP.lammps`, `pP.json`, `pP-bed.data`, and the
//! `pP-final.txt` and `pP.log` LAMMPS wrote, and `cpu_seconds` where the run was timed);
//! PERCOLATE_OUT is `percolate run`'s output folder
//! of the same scenario (`fines.parquet`). The LAMMPS dump is classified by
//! `export::lammps::percolation::classify` (docs/lammps.md). Prints JSON: per point the swept
//! values, blake3 of the deck and of the bed data file, and for each code the counts and
//! d_l/λ ± SE.

use std::path::{Path, PathBuf};

use percolate::export::lammps::percolation::{Meta, classify};
use percolate::measure::trap_depth::{TrapDepth, estimate};
use percolate::report::context::numbers;
use percolate::tables::{ColumnData, read_parquet};
use serde_json::{Value, json};

fn fail(message: String) -> ! {
    eprintln!("lammps_lambda: {message}");
    std::process::exit(1)
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| fail(format!("{}: {e}", path.display())))
}

fn hash(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| fail(format!("{}: {e}", path.display())));
    blake3::hash(&bytes).to_hex().to_string()
}

/// The fit of one code's fines (z in d_l, states), as JSON.
fn fit(meta: &Meta, z: &[f64], state: &[String], extra: Value) -> Value {
    let bottom_dl = (meta.bed_bottom_m - meta.bed_top_m) / meta.d_l_m;
    let t: TrapDepth = estimate(z, state, meta.z0_dl, bottom_dl, 40);
    let mut v = json!({
        "fines": z.len(),
        "trapped": t.trapped,
        "exited": t.exited,
        "free": t.free,
        "trapped_below": t.trapped_below,
        "lambda_dl": t.lambda_dl,
        "inv_lambda": t.inv_lambda,
        "inv_lambda_err": t.inv_lambda_err,
    });
    if let (Some(map), Value::Object(more)) = (v.as_object_mut(), extra) {
        map.extend(more);
    }
    v
}

/// LAMMPS's run time: the sum of its `Loop time of T on …` lines (wall clock), s.
fn loop_seconds(log: &str) -> f64 {
    log.lines()
        .filter_map(|l| l.strip_prefix("Loop time of "))
        .filter_map(|l| l.split_whitespace().next()?.parse::<f64>().ok())
        .sum()
}

fn main() {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let [runs, ours] = args.as_slice() else {
        fail("usage: lammps_lambda RUNS PERCOLATE_OUT".into())
    };
    let fines = read_parquet(&ours.join("fines.parquet"))
        .unwrap_or_else(|e| fail(format!("{}: {e}", ours.display())));
    let point = numbers(&fines, "point").unwrap_or_else(|| fail("fines: no `point`".into()));
    let z = numbers(&fines, "z_dl").unwrap_or_else(|| fail("fines: no `z_dl`".into()));
    let Some(ColumnData::Str(state)) = fines.column("state").map(|c| &c.data) else {
        fail("fines: no `state`".into())
    };
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(runs)
        .unwrap_or_else(|e| fail(format!("{}: {e}", runs.display())))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("done").exists())
        .collect();
    dirs.sort_by_key(|d| {
        d.file_name()
            .and_then(|n| n.to_str()?.strip_prefix('p')?.parse::<usize>().ok())
    });
    let mut points = Vec::new();
    for dir in dirs {
        let p = dir.file_name().unwrap().to_string_lossy().to_string();
        let json_text = read(&dir.join(format!("{p}.json")));
        let point_json: Value =
            serde_json::from_str(&json_text).unwrap_or_else(|e| fail(format!("{p}.json: {e}")));
        let meta: Meta = serde_json::from_value(point_json.clone())
            .unwrap_or_else(|e| fail(format!("{p}.json: {e}")));
        let index = point_json["point"].as_u64().unwrap_or_default() as f64;
        let outcomes = classify(&meta, &read(&dir.join(format!("{p}-final.txt"))))
            .unwrap_or_else(|e| fail(format!("{p}: {e}")));
        let lz: Vec<f64> = outcomes.iter().map(|o| o.z_dl).collect();
        let ls: Vec<String> = outcomes.iter().map(|o| o.state.to_string()).collect();
        let rows: Vec<usize> = (0..point.len()).filter(|&i| point[i] == index).collect();
        let oz: Vec<f64> = rows.iter().map(|&i| z[i]).collect();
        let os: Vec<String> = rows.iter().map(|&i| state[i].clone()).collect();
        let wall = loop_seconds(&read(&dir.join(format!("{p}.log"))));
        // CPU seconds of the LAMMPS process, where run.sh measured them.
        let cpu = std::fs::read_to_string(dir.join("cpu_seconds"))
            .ok()
            .and_then(|t| t.trim().parse::<f64>().ok());
        points.push(json!({
            "point": index as u64,
            "swept": point_json["swept"],
            "deck": format!("{p}.lammps"),
            "deck_blake3": hash(&dir.join(format!("{p}.lammps"))),
            "bed_data_blake3": hash(&dir.join(format!("{p}-bed.data"))),
            "steps": meta.steps,
            "lammps": fit(&meta, &lz, &ls, json!({ "cpu_s": cpu, "loop_wall_s": wall })),
            "percolate": fit(&meta, &oz, &os, json!({})),
        }));
    }
    let out = json!({
        "written_by": format!("percolate {} (examples/lammps_lambda.rs)", env!("CARGO_PKG_VERSION")),
        "points": points,
    });
    println!(
        "{}",
        serde_json::to_string_pretty(&out).expect("plain JSON")
    );
}
