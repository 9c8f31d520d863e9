//! Generated inputs other than scenario text: bed files (CSV and Parquet) a scenario reads
//! with `bed { from = "…" }`, and damage done to a filled cache.

use super::mutate::Rng;
use rand::RngExt;
use std::path::{Path, PathBuf};

/// A scenario that reads its bed from `from`, in a box of `box_dl` large diameters.
pub fn bed_scenario(from: &str, box_dl: [f64; 3]) -> String {
    format!(
        r#"name = "fuzzbed"
seed = 1

material glass {{ density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }}
particle large {{ material = glass  diameter = 4 mm }}
particle fine  {{ material = glass  diameter = 4 mm / 7 }}

contact fine large {{
  normal     = dmt(bond = 8)
  damping    = restitution(0.8)
  tangential = mindlin(friction = 0.1)
}}

bed {{
  particle = large
  from     = "{from}"
  box      = [{}, {}, {}] * d_l
}}

percolation {{
  fines   = fine
  count   = 20
  release = d_f + d_l
  until   = 50 t_g
  dt      = 0.1 t_c
}}

measure trap_depth
"#,
        box_dl[0], box_dl[1], box_dl[2]
    )
}

/// Field values a bed file should never hold, or hold only at the edge of validity.
const BAD_FIELDS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "-0.004",
    "0",
    "-0",
    "1e-6",
    "1e-12",
    "1e-300",
    "1e300",
    "",
    "abc",
    "0x1",
    "\"0.004\"",
    " 0.004 ",
    "0.004e",
    "1,5",
    "4e-3",
    "0.004\u{0}",
    "٠.٤",
];

const HEADERS: &[&str] = &[
    "x,y,z,diameter",
    "x,y,z,diameter",
    "x,y,z,diameter",
    "\u{feff}x,y,z,diameter",
    "X,Y,Z,DIAMETER",
    "x,y,z,diameter,x",
    "x,x,y,z,diameter",
    "x,y,z",
    "x,y,z,d",
    "x,y,z,radius",
    "diameter,z,y,x",
    " x , y , z , diameter ",
    "\"x\",\"y\",\"z\",\"diameter\"",
    "x;y;z;diameter",
    "x\ty\tz\tdiameter",
    "x,y,z,diameter,",
    "",
];

/// A bed file (its name and bytes) and the box the scenario gives it, from a lattice of
/// non-overlapping 4 mm spheres with random damage.
pub fn bed_file(
    rng: &mut Rng,
    parquet_template: Option<&[u8]>,
) -> (String, Vec<u8>, [f64; 3], String) {
    let d = 0.004;
    let n = [
        rng.random_range(1..5),
        rng.random_range(1..5),
        rng.random_range(1..4),
    ];
    let spacing = 1.05;
    let mut box_dl = [
        (n[0] as f64 * spacing).max(3.0),
        (n[1] as f64 * spacing).max(3.0),
        (n[2] as f64 * spacing).max(3.0),
    ];
    if let Some(template) = parquet_template
        && rng.random_bool(0.3)
    {
        let mut bytes = template.to_vec();
        let what = match rng.random_range(0..7) {
            0 => "the stage's own bed.parquet".to_string(),
            1 => {
                let cut = rng.random_range(0..bytes.len());
                bytes.truncate(cut);
                format!("bed.parquet truncated at {cut}")
            }
            2 => {
                let flips = rng.random_range(1..10);
                for _ in 0..flips {
                    let i = rng.random_range(0..bytes.len());
                    bytes[i] ^= 1 << rng.random_range(0..8);
                }
                format!("{flips} bits flipped in bed.parquet")
            }
            3 => {
                bytes = b"PAR1".to_vec();
                "PAR1 only".into()
            }
            4 => {
                bytes.clear();
                "empty .parquet".into()
            }
            5 => {
                bytes = b"x,y,z,diameter\n0.002,0.002,0.002,0.004\n".to_vec();
                "CSV text named .parquet".into()
            }
            _ => {
                bytes.extend_from_slice(&bytes.clone());
                "bed.parquet written twice".into()
            }
        };
        // The template's box is the setup scenario's generated box.
        box_dl = [4.0, 4.0, 8.0];
        return ("bed.parquet".into(), bytes, box_dl, what);
    }
    let header = HEADERS[rng.random_range(0..HEADERS.len())];
    let mut rows: Vec<Vec<String>> = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let c = |m: usize| format!("{}", (m as f64 + 0.5) * spacing * d);
                rows.push(vec![c(i), c(j), c(k), format!("{d}")]);
            }
        }
    }
    let mut what = vec![format!("header {header:?}, {} lattice rows", rows.len())];
    for _ in 0..rng.random_range(0..4) {
        match rng.random_range(0..9) {
            0..=2 if !rows.is_empty() => {
                let r = rng.random_range(0..rows.len());
                // A row shortened by an earlier mutation has fewer fields.
                let f = rng.random_range(0..4).min(rows[r].len().saturating_sub(1));
                let v = BAD_FIELDS[rng.random_range(0..BAD_FIELDS.len())];
                if rows[r].is_empty() {
                    rows[r].push(v.into());
                } else {
                    rows[r][f] = v.into();
                }
                what.push(format!("row {} field {f} = {v:?}", r + 1));
            }
            3 if !rows.is_empty() => {
                let r = rng.random_range(0..rows.len());
                rows.push(rows[r].clone());
                what.push(format!("row {} duplicated", r + 1));
            }
            4 if !rows.is_empty() => {
                let r = rng.random_range(0..rows.len());
                if rng.random_bool(0.5) {
                    rows[r].pop();
                } else {
                    rows[r].push("0.004".into());
                }
                what.push(format!("row {} field count changed", r + 1));
            }
            5 => {
                // Small spheres, as a fine-particle packing would have.
                let dia = [1e-5, 1e-6, 1e-9, 1e-12][rng.random_range(0..4)];
                let count = [1, 2, 75, 2000][rng.random_range(0..4)];
                for m in 0..count {
                    let p = (m as f64 + 0.5) * 2.0 * dia;
                    rows.push(vec![
                        format!("{p}"),
                        "0.001".into(),
                        "0.001".into(),
                        format!("{dia}"),
                    ]);
                }
                what.push(format!("{count} spheres of {dia} m"));
            }
            6 if !rows.is_empty() => {
                let r = rng.random_range(0..rows.len());
                let f = rng.random_range(0..3).min(rows[r].len().saturating_sub(1));
                let v = ["-0.001", "1", "0.1", "-1e-9"][rng.random_range(0..4)];
                if rows[r].is_empty() {
                    rows[r].push(v.into());
                } else {
                    rows[r][f] = v.into();
                }
                what.push(format!(
                    "row {} coordinate {f} = {v} (outside the box)",
                    r + 1
                ));
            }
            7 => {
                box_dl = [
                    [0.5, 1.0, 1.2, 2.0][rng.random_range(0..4)],
                    box_dl[1],
                    [0.5, 1.0, 1e6][rng.random_range(0..3)],
                ];
                what.push(format!("box {box_dl:?} d_l"));
            }
            _ => {
                rows.clear();
                what.push("no rows".into());
            }
        }
    }
    if rng.random_range(0..4) == 0 {
        let (bytes, dump_what) = lammps_dump(rng, &rows, box_dl, d);
        what.push(dump_what);
        return ("bed.lammpstrj".into(), bytes, box_dl, what.join("; "));
    }
    let eol = ["\n", "\n", "\n", "\r\n", "\r"][rng.random_range(0..5)];
    let mut text = String::new();
    if !header.is_empty() {
        text.push_str(header);
        text.push_str(eol);
    }
    for r in &rows {
        text.push_str(&r.join(","));
        text.push_str(eol);
    }
    let mut bytes = text.into_bytes();
    if rng.random_range(0..8) == 0 {
        let cut = rng.random_range(0..=bytes.len());
        bytes.truncate(cut);
        what.push(format!("truncated at byte {cut}"));
    }
    if eol != "\n" {
        what.push(format!("line ends {eol:?}"));
    }
    ("bed.csv".into(), bytes, box_dl, what.join("; "))
}

/// Other values of `from`: files that are not beds, folders, links, odd names.
/// Returns the `from` text and sets up whatever it names in `dir`.
pub fn odd_from(rng: &mut Rng, dir: &Path) -> (String, String) {
    let write =
        |name: &str, bytes: &[u8]| std::fs::write(dir.join(name), bytes).expect("write bed");
    match rng.random_range(0..11) {
        0 => ("".into(), "empty from".into()),
        1 => (".".into(), "from the scenario's folder".into()),
        2 => ("missing.csv".into(), "missing file".into()),
        3 => ("/dev/null".into(), "/dev/null".into()),
        4 => ("/dev/zero".into(), "/dev/zero".into()),
        5 => {
            std::os::unix::fs::symlink("loop.csv", dir.join("loop.csv")).expect("symlink");
            ("loop.csv".into(), "a symlink to itself".into())
        }
        6 => {
            std::fs::create_dir_all(dir.join("sub")).expect("mkdir");
            ("sub/".into(), "a folder".into())
        }
        7 => {
            let name = "b\u{1b}[31md\u{7}.csv";
            write(name, b"x,y,z,diameter\n0.002,0.002,0.002,0.004\n");
            (name.into(), "a name with terminal controls".into())
        }
        8 => {
            let name = format!("{}.csv", "n".repeat(300));
            (name, "a name longer than NAME_MAX".into())
        }
        9 => {
            write("big.csv", &vec![b'1'; 5 << 20]);
            ("big.csv".into(), "5 MiB of digits without a newline".into())
        }
        _ => {
            let mut text = String::from("x,y,z,diameter\n");
            while text.len() < (5 << 20) {
                text.push_str("0.002,0.002,0.002,0.004\n");
            }
            write("huge.csv", text.as_bytes());
            ("huge.csv".into(), "5 MiB of identical rows".into())
        }
    }
}

/// Every regular file and folder under `cache`, shards first.
fn entries(cache: &Path) -> (Vec<PathBuf>, Vec<PathBuf>, Vec<PathBuf>) {
    let mut shards = Vec::new();
    let mut entries = Vec::new();
    let mut files = Vec::new();
    let sorted = |dir: &Path| {
        let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|r| r.flatten().map(|e| e.path()).collect())
            .unwrap_or_default();
        v.sort();
        v
    };
    let is_dir = |p: &Path| std::fs::symlink_metadata(p).is_ok_and(|m| m.is_dir());
    for shard in sorted(cache) {
        if !is_dir(&shard) {
            continue;
        }
        for entry in sorted(&shard) {
            if is_dir(&entry) {
                files.extend(
                    sorted(&entry)
                        .into_iter()
                        .filter(|p| std::fs::symlink_metadata(p).is_ok_and(|m| m.is_file())),
                );
                entries.push(entry);
            }
        }
        shards.push(shard);
    }
    (shards, entries, files)
}

fn pick<'a>(rng: &mut Rng, v: &'a [PathBuf]) -> Option<&'a PathBuf> {
    (!v.is_empty()).then(|| &v[rng.random_range(0..v.len())])
}

/// Damages a filled cache once; returns what was done. Best effort: an earlier damage
/// (a shard gone or a link) may leave nothing to damage.
pub fn corrupt_cache(rng: &mut Rng, cache: &Path) -> String {
    let (shards, entries, files) = entries(cache);
    let rel = |p: &Path| p.strip_prefix(cache).unwrap_or(p).display().to_string();
    let choice = rng.random_range(0..14);
    match choice {
        0 => {
            let Some(f) = pick(rng, &files) else {
                return "nothing".into();
            };
            let len = std::fs::metadata(f).map(|m| m.len()).unwrap_or(0);
            let cut = rng.random_range(0..=len);
            if let Ok(file) = std::fs::OpenOptions::new().write(true).open(f) {
                let _ = file.set_len(cut);
            }
            format!("{} truncated to {cut} bytes", rel(f))
        }
        1 => {
            let Some(f) = pick(rng, &files) else {
                return "nothing".into();
            };
            std::fs::remove_file(f).ok();
            format!("{} deleted", rel(f))
        }
        2 => {
            let Some(f) = pick(rng, &files) else {
                return "nothing".into();
            };
            let len = rng.random_range(0..4096);
            let junk: Vec<u8> = (0..len).map(|_| rng.random()).collect();
            std::fs::write(f, junk).ok();
            format!("{} replaced by {len} random bytes", rel(f))
        }
        3 => {
            let Some(f) = pick(rng, &files) else {
                return "nothing".into();
            };
            let mut bytes = std::fs::read(f).unwrap_or_default(); // a regular file (`entries`)
            if !bytes.is_empty() {
                let i = rng.random_range(0..bytes.len());
                bytes[i] ^= 1 << rng.random_range(0..8);
            }
            std::fs::write(f, bytes).ok();
            format!("one bit flipped in {}", rel(f))
        }
        4..=7 => {
            let Some(e) = pick(rng, &entries) else {
                return "nothing".into();
            };
            let manifest = e.join("manifest.json");
            // Read through `capped`: an earlier damage may have made the manifest a link to
            // /dev/zero, which `read_to_string` would read until memory runs out.
            let old = String::from_utf8(capped(&manifest)).unwrap_or_default();
            let mut json: serde_json::Value =
                serde_json::from_str(&old).unwrap_or(serde_json::Value::Null);
            let names: Vec<String> = json["files"]
                .as_object()
                .map(|m| m.keys().cloned().collect())
                .unwrap_or_default();
            let new_name = [
                "../x.parquet",
                "../../x.parquet",
                "../../../escaped.parquet",
                "/tmp/percolate-fuzz-absolute.parquet",
                "sub/dir.parquet",
                "",
                ".",
                "..",
                "manifest.json",
                "a\u{0}b.parquet",
                "C:\\x.parquet",
            ][rng.random_range(0..11)];
            let what = match choice {
                4 => {
                    let text = [
                        "",
                        "{",
                        "null",
                        "[]",
                        "{}",
                        "{\"files\": 7}",
                        "{\"stage\": 1, \"key\": [], \"files\": {\"a\": 1}}",
                        "\u{feff}{}",
                    ][rng.random_range(0..8)];
                    std::fs::write(&manifest, text).ok();
                    return format!("{} = {text:?}", rel(&manifest));
                }
                5 if !names.is_empty() => {
                    // A file renamed in the manifest to a path.
                    let from = &names[rng.random_range(0..names.len())];
                    let hash = json["files"][from].clone();
                    json["files"].as_object_mut().unwrap().remove(from);
                    json["files"][new_name] = hash;
                    format!(
                        "manifest of {} names {new_name:?} instead of {from}",
                        rel(e)
                    )
                }
                6 if !names.is_empty() => {
                    let from = &names[rng.random_range(0..names.len())];
                    json["files"][from] = serde_json::json!("0".repeat(64));
                    format!("manifest of {} has a wrong hash for {from}", rel(e))
                }
                _ => {
                    let field =
                        ["stage", "key", "compute_seconds", "files"][rng.random_range(0..4)];
                    let value = [
                        serde_json::json!(null),
                        serde_json::json!(-1),
                        serde_json::json!(1e308),
                        serde_json::json!("../x"),
                        serde_json::json!({ "../y.parquet": "z" }),
                    ][rng.random_range(0..5)]
                    .clone();
                    if json.is_object() {
                        json[field] = value.clone();
                    }
                    format!("manifest of {} has {field} = {value}", rel(e))
                }
            };
            std::fs::write(&manifest, serde_json::to_vec_pretty(&json).unwrap()).ok();
            what
        }
        8 => {
            let Some(e) = pick(rng, &entries) else {
                return "nothing".into();
            };
            let _ = std::fs::remove_file(e.join("manifest.json"));
            format!("manifest of {} deleted", rel(e))
        }
        9 => {
            let Some(s) = pick(rng, &shards) else {
                return "nothing".into();
            };
            std::fs::remove_dir_all(s).ok();
            std::fs::write(s, b"not a shard").ok();
            format!("shard {} replaced by a file", rel(s))
        }
        10 => {
            let Some(e) = pick(rng, &entries) else {
                return "nothing".into();
            };
            std::fs::remove_dir_all(e).ok();
            std::fs::write(e, b"not an entry").ok();
            format!("entry {} replaced by a file", rel(e))
        }
        11 => {
            let Some(e) = pick(rng, &entries) else {
                return "nothing".into();
            };
            std::fs::remove_dir_all(e).ok();
            let name = e.file_name().unwrap();
            std::os::unix::fs::symlink(name, e).ok();
            format!("entry {} is a symlink to itself", rel(e))
        }
        12 => {
            let Some(f) = pick(rng, &files) else {
                return "nothing".into();
            };
            std::fs::remove_file(f).ok();
            if rng.random_bool(0.5) {
                std::os::unix::fs::symlink("/dev/zero", f).ok();
                format!("{} is a symlink to /dev/zero", rel(f))
            } else {
                std::fs::create_dir_all(f.join("inner")).ok();
                format!("{} is a folder", rel(f))
            }
        }
        _ => {
            let Some(s) = pick(rng, &shards) else {
                return "nothing".into();
            };
            std::fs::remove_dir_all(s).ok();
            std::os::unix::fs::symlink(".", s).ok();
            format!("shard {} is a symlink to the cache itself", rel(s))
        }
    }
}

/// At most 1 MiB of a file (a manifest is far smaller): a damaged entry may be a link to a
/// device.
fn capped(path: &Path) -> Vec<u8> {
    use std::io::Read;
    let mut bytes = Vec::new();
    if let Ok(f) = std::fs::File::open(path) {
        let _ = f.take(1 << 20).read_to_end(&mut bytes);
    }
    bytes
}

/// Copies a folder tree: files and folders, links as links (they may loop).
pub fn copy_tree(from: &Path, to: &Path) {
    let _ = std::fs::create_dir_all(to);
    let Ok(entries) = std::fs::read_dir(from) else {
        return;
    };
    for entry in entries.flatten() {
        let src = entry.path();
        let dst = to.join(entry.file_name());
        let Ok(meta) = std::fs::symlink_metadata(&src) else {
            continue;
        };
        if meta.file_type().is_symlink() {
            if let Ok(target) = std::fs::read_link(&src) {
                let _ = std::os::unix::fs::symlink(target, &dst);
            }
        } else if meta.is_dir() {
            copy_tree(&src, &dst);
        } else {
            let _ = std::fs::copy(&src, &dst);
        }
    }
}

/// The rows (x, y, z, diameter as written, damaged or not) as a LAMMPS `dump custom` text of
/// one or more frames, with damage of its own: another box, units or boundaries, a wrong
/// atom count, a frame cut short, a missing frame.
fn lammps_dump(rng: &mut Rng, rows: &[Vec<String>], box_dl: [f64; 3], d: f64) -> (Vec<u8>, String) {
    let frames = [1, 1, 1, 2, 3][rng.random_range(0..5)];
    let mut what = vec![format!("a LAMMPS dump of {frames} frame(s)")];
    let mut side = [box_dl[0] * d, box_dl[1] * d, box_dl[2] * d];
    let mut units = None;
    let mut boundary = "pp pp ff";
    let mut count_delta: i64 = 0;
    let mut step_gap = 100;
    match rng.random_range(0..8) {
        0 => {
            side[0] *= 1.5;
            what.push("the dump's box 1.5× wider".into());
        }
        1 => {
            units = Some(["si", "lj", "cgs", ""][rng.random_range(0..4)]);
            what.push(format!("units {units:?}"));
        }
        2 => {
            boundary = ["ff pp ff", "pp", "xy xz yz pp pp ff", "pp pp"][rng.random_range(0..4)];
            what.push(format!("boundary {boundary:?}"));
        }
        3 => {
            count_delta = [-1, 1, 1000][rng.random_range(0..3)];
            what.push(format!("atom count off by {count_delta}"));
        }
        4 => {
            step_gap = [0, 200][rng.random_range(0..2)];
            what.push(format!("frames {step_gap} steps apart after the first"));
        }
        _ => {}
    }
    let mut text = String::new();
    for f in 0..frames {
        if let Some(u) = units {
            text.push_str(&format!("ITEM: UNITS\n{u}\n"));
        }
        let step = if f == 0 { 0 } else { 100 + (f - 1) * step_gap };
        let count = (rows.len() as i64 + count_delta).max(0);
        text.push_str(&format!(
            "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{count}\nITEM: BOX BOUNDS {boundary}\n"
        ));
        for s in side {
            if boundary.starts_with("xy") {
                text.push_str(&format!("0 {s} 0\n"));
            } else {
                text.push_str(&format!("0 {s}\n"));
            }
        }
        text.push_str("ITEM: ATOMS id type x y z radius\n");
        for (k, r) in rows.iter().enumerate() {
            let radius = r.get(3).and_then(|v| v.parse::<f64>().ok()).map_or_else(
                || r.get(3).cloned().unwrap_or_default(),
                |v| format!("{}", 0.5 * v),
            );
            let xyz: Vec<&str> = r.iter().take(3).map(String::as_str).collect();
            text.push_str(&format!("{} 1 {} {radius}\n", k + 1, xyz.join(" ")));
        }
    }
    let mut bytes = text.into_bytes();
    if rng.random_range(0..6) == 0 {
        let cut = rng.random_range(0..=bytes.len());
        bytes.truncate(cut);
        what.push(format!("cut at byte {cut}"));
    }
    (bytes, what.join(", "))
}
