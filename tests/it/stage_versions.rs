//! Cache versions that cannot be forgotten: a stage's key must change whenever its output
//! does, or a warm cache serves the old output for the new code (a stale `contact_time_s`
//! once did exactly that). Small scenes exercising every stage kind are run with the real
//! binary; each stage's cached output is digested (tables and scalars, floats rounded to 9
//! significant digits so that the digest does not depend on the last bits of a libm) and
//! compared with `tests/golden/stage_outputs.txt`, which holds (scene, stage, point, key,
//! digest):
//!
//! * same key, other digest: the code changed a stage's output without changing its key.
//!   The test fails and says to bump the stage's version (`src/pipeline/stage.rs`) or the
//!   adaptive scheme's `REVISION`. This is the hazard the file exists for.
//! * other key: a version bump or an input change (intended, or the differential cache
//!   tests would say otherwise). The test fails until the file is regenerated with
//!   `BLESS=1 cargo test --release --test it stage_versions`, so that it keeps checking
//!   the current keys.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const GOLDEN: &str = "tests/golden/stage_outputs.txt";
/// Columns that hold timings (`percolate diff` leaves them out too).
const NOT_REPRODUCIBLE: &[&str] = &["seconds_per_solve", "wall_s"];

/// A tiny percolation scene with every percolation measurement.
fn percolation(integrator: &str) -> String {
    let quickstart = include_str!("../../scenarios/quickstart.scn");
    let text = quickstart
        .replace("count   = 1000", "count   = 24")
        .replace(
            "box            = [8, 8, 16] * d_l",
            "box            = [4, 4, 6] * d_l",
        )
        .replace("until   = 500 t_g", "until   = 40 t_g")
        .replace(
            "dt      = 0.1 t_c",
            &format!("dt      = 0.1 t_c  integrator = {integrator}"),
        );
    assert_ne!(text, quickstart);
    let mut text = format!(
        "{text}\nmeasure horizontal_velocity {{ bins = 8 }}\n\
         measure positions {{ at = [5 t_g, 20 t_g] }}\n"
    );
    // Every other percolation measurement of the language at its defaults, so that a new one
    // is covered here without being named.
    for row in percolate::dsl::registry::MEASURES {
        if row.experiment == "percolation" && !text.contains(&format!("measure {}", row.name)) {
            text += &format!("measure {}\n", row.name);
        }
    }
    text
}

/// The adaptive percolation scene on a vibrating bed (docs/physics.md §16), without
/// `measure energy` (refused there: the moving frame's inertial force does work).
fn vibrating() -> String {
    let text = percolation("adaptive");
    let moving = text
        .replace(
            "solid_fraction = 0.6",
            "solid_fraction = 0.6\n  motion = vibration(acceleration = 4 g, frequency = 0.5 / t_g)",
        )
        .replace("measure energy\n", "");
    assert!(moving.contains("vibration") && !moving.contains("measure energy"));
    moving
}

const COLLISION: &str = r#"
name = "golden-collision"
material glass { density = 2500 kg/m^3  young = 1e7 Pa  poisson = 0.17 }
particle large { material = glass  diameter = 4 mm }
particle fine  { material = glass  diameter = 4 mm / 7 }
contact fine large { normal = dmt(bond = 8)  damping = restitution(0.8) }
collision { target = large  projectile = fine  speeds = logspace(0.01, 3, 6) * v_g }
measure restitution
measure critical_velocity
measure force_curve { overlap = linspace(-0.001, 0.01, 12) * d_f }
"#;

fn pair() -> String {
    let two = include_str!("../../scenarios/two-particle.scn");
    let text = two
        .replace("until      = 40 t_g", "until      = 4 t_g")
        .replace(
            "sweep (Bo, e_n, mu) = [(8, 0.8, 0.3), (8, 0.2, 0.3), (8, 0.2, 0.02), (3, 0.2, 0.02)]",
            "sweep (Bo, e_n, mu) = [(8, 0.8, 0.3)]",
        );
    assert_ne!(text, two);
    text
}

/// Floats as 9 significant digits (NaN and ±∞ spelled out).
fn rounded(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.8e}")
    } else {
        format!("{x}")
    }
}

/// The digest of one cache entry: its tables (every column, rounded floats) and scalars.
fn digest(entry: &Path) -> String {
    use percolate::tables::ColumnData;
    let mut text = String::new();
    let mut names: Vec<PathBuf> = std::fs::read_dir(entry)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    names.sort();
    for path in names {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if name.ends_with(".parquet") {
            let table = percolate::tables::read_parquet(&path).unwrap();
            text.push_str(&format!("table {name}\n"));
            // Wall-clock timings are outputs by design, never reproducible.
            for column in table
                .columns()
                .iter()
                .filter(|c| !NOT_REPRODUCIBLE.contains(&c.name.as_str()))
            {
                text.push_str(&format!("column {}\n", column.name));
                let cells: Vec<String> = match &column.data {
                    ColumnData::F64(v) => v.iter().map(|x| rounded(*x)).collect(),
                    ColumnData::OptF64(v) => {
                        v.iter().map(|x| x.map_or("null".into(), rounded)).collect()
                    }
                    ColumnData::I64(v) => v.iter().map(|x| x.to_string()).collect(),
                    ColumnData::U64(v) => v.iter().map(|x| x.to_string()).collect(),
                    ColumnData::OptU64(v) => v
                        .iter()
                        .map(|x| x.map_or("null".into(), |x| x.to_string()))
                        .collect(),
                    ColumnData::Bool(v) => v.iter().map(|x| x.to_string()).collect(),
                    ColumnData::Str(v) => v.clone(),
                };
                text.push_str(&cells.join(","));
                text.push('\n');
            }
        } else if name == "scalars.json" {
            let value: serde_json::Value =
                serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
            for pair in value.as_array().unwrap() {
                let (n, v) = (&pair[0], &pair[1]);
                let shown = if let Some(bits) = v.get("Bits").and_then(|b| b.as_u64()) {
                    rounded(f64::from_bits(bits))
                } else {
                    v.to_string()
                };
                text.push_str(&format!("scalar {n} = {shown}\n"));
            }
        }
    }
    blake3::hash(text.as_bytes()).to_hex()[..16].to_string()
}

/// (scene, stage, point) → (key, digest) of every stage of the scenes, from real runs.
fn measured() -> BTreeMap<(String, String, String), (String, String)> {
    let dir = std::env::temp_dir().join(format!("percolate-stage-versions-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scenes = [
        ("percolation-adaptive", percolation("adaptive")),
        ("percolation-synchronized", percolation("synchronized")),
        ("percolation-vibrating", vibrating()),
        ("collision", COLLISION.to_string()),
        ("pair", pair()),
    ];
    let mut out = BTreeMap::new();
    for (scene, text) in &scenes {
        let file = dir.join(format!("{scene}.scn"));
        std::fs::write(&file, text).unwrap();
        let run = Command::new(env!("CARGO_BIN_EXE_percolate"))
            .args(["run", "-q", "--threads", "2"])
            .arg(&file)
            .arg("--out")
            .arg(dir.join(scene))
            .arg("--cache")
            .arg(dir.join("cache"))
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{scene}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join(scene).join("run.json")).unwrap())
                .unwrap();
        for stage in json["stages"].as_array().unwrap() {
            let key = stage["key"].as_str().unwrap().to_string();
            let entry = dir.join("cache").join(&key[..2]).join(&key);
            let point = stage["point"].to_string();
            let name = stage["stage"].as_str().unwrap().to_string();
            out.insert(
                (scene.to_string(), name, point),
                (key[..16].to_string(), digest(&entry)),
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    out
}

#[test]
fn every_stage_output_change_changes_its_key() {
    let now = measured();
    let golden_path = Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    let text: String = now
        .iter()
        .map(|((scene, stage, point), (key, digest))| {
            format!("{scene} {stage} {point} {key} {digest}\n")
        })
        .collect();
    if std::env::var_os("BLESS").is_some() {
        std::fs::create_dir_all(golden_path.parent().unwrap()).unwrap();
        std::fs::write(&golden_path, format!(
            "# scene stage point key digest: tests/it/stage_versions.rs (BLESS=1 regenerates)\n{text}"
        ))
        .unwrap();
        return;
    }
    let golden = std::fs::read_to_string(&golden_path).unwrap_or_default();
    let mut was = BTreeMap::new();
    for line in golden.lines().filter(|l| !l.starts_with('#')) {
        let w: Vec<&str> = line.split_whitespace().collect();
        was.insert(
            (w[0].to_string(), w[1].to_string(), w[2].to_string()),
            (w[3].to_string(), w[4].to_string()),
        );
    }
    let mut hazards = Vec::new();
    let mut outdated = Vec::new();
    for (id, (key, digest)) in &now {
        match was.get(id) {
            Some((k, d)) if k == key && d != digest => hazards.push(format!(
                "{} `{}` (point {}): output changed, key {key} did not",
                id.0, id.1, id.2
            )),
            Some((k, _)) if k == key => {}
            _ => outdated.push(format!("{} `{}` (point {})", id.0, id.1, id.2)),
        }
    }
    assert!(
        hazards.is_empty(),
        "a warm cache would serve these stages' old outputs for the new code: bump the \
         stage's version in src/pipeline/stage.rs (the adaptive scheme's REVISION for its \
         trajectories), then BLESS=1:\n  {}",
        hazards.join("\n  ")
    );
    assert!(
        outdated.is_empty() && was.len() == now.len(),
        "stage keys changed (a version bump or an input change) or stages were added or \
         removed; check that this is intended and regenerate {GOLDEN} with \
         `BLESS=1 cargo test --release --test it stage_versions`:\n  {}",
        outdated.join("\n  ")
    );
}
