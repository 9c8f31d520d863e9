//! Bed files as untrusted data, and the bed checks' spatial index bounded by the number of
//! spheres: files generated in a temp folder, loaded the way `check` and `run` load them.

use glam::DVec3;
use percolate::bed::{self, Bed, BedError, checks::overlapping_pairs};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh folder for one test, removed when the test ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let dir =
        std::env::temp_dir().join(format!("percolate-bed-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

fn csv(spheres: &[(f64, f64, f64, f64)]) -> String {
    let mut out = String::from("x,y,z,diameter\n");
    for (x, y, z, d) in spheres {
        out.push_str(&format!("{x},{y},{z},{d}\n"));
    }
    out
}

fn load_text(dir: &Path, name: &str, text: &[u8], box_size: [f64; 3]) -> Result<Bed, BedError> {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    bed::load(&path, box_size, None)
}

/// Two rows of small spheres in a box of centimetres: the cell list was sized by box /
/// diameter (14 TB at 1 µm, "capacity overflow" at 1e-12 m). Now it is sized by the count,
/// and an overlap among them is still found.
#[test]
fn small_spheres_in_a_large_box_are_checked_in_memory_of_their_count() {
    let dir = scratch("small");
    for d in [1e-6, 1e-12] {
        let mut spheres: Vec<(f64, f64, f64, f64)> = (0..400)
            .flat_map(|k| {
                let x = 1e-3 + 2.5 * d * k as f64;
                [(x, 1e-3, 1e-3, d), (x, 1e-3 + 2.5 * d, 1e-3, d)]
            })
            .collect();
        let box_size = [0.05, 0.05, 0.01];
        let bed = load_text(&dir.0, "rows.csv", csv(&spheres).as_bytes(), box_size)
            .unwrap_or_else(|e| panic!("d = {d}: {e}"));
        assert_eq!(bed.len(), 800);
        let stats = bed::stats(&bed);
        assert_eq!(stats.count, 800);
        // One more sphere half a diameter from the first: the check names both rows.
        spheres.push((1e-3 + 0.5 * d, 1e-3, 1e-3, d));
        let error = load_text(&dir.0, "rows.csv", csv(&spheres).as_bytes(), box_size).unwrap_err();
        assert!(
            matches!(&error, BedError::Overlap(o) if o.row_a == 1 && o.row_b == 801),
            "d = {d}: {error}"
        );
    }
}

/// A deterministic stream of numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Every overlapping pair, with every periodic image, by comparing all pairs.
fn brute_force(bed: &Bed) -> Vec<(usize, usize, f64)> {
    let [lx, ly, _] = bed.box_size;
    let mut pairs = Vec::new();
    for i in 0..bed.len() {
        for j in i + 1..bed.len() {
            for sx in [-1.0, 0.0, 1.0] {
                for sy in [-1.0, 0.0, 1.0] {
                    let shift = DVec3::new(sx * lx, sy * ly, 0.0);
                    let r = (bed.centres[i] - bed.centres[j] - shift).length();
                    let d_pair = 0.5 * (bed.diameters[i] + bed.diameters[j]);
                    let overlap = (d_pair - r) / d_pair;
                    if r < d_pair && overlap > 0.0 {
                        pairs.push((i, j, overlap));
                    }
                }
            }
        }
    }
    pairs.sort_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
    pairs
}

/// The size-binned search finds exactly the pairs that comparing all pairs finds, for mixes
/// of diameters over a factor 10⁴, boxes only a few large spheres wide (periodic images of
/// the same cell) and wide ones.
#[test]
fn the_size_binned_search_finds_every_overlapping_pair() {
    let mut rng = Lcg(7);
    for case in 0..24 {
        let large = 1e-3;
        let width = large * [1.0, 1.5, 2.5, 8.0][case % 4];
        let box_size = [width, width * 1.3, 4.0 * large];
        let n = 60 + 20 * (case % 5);
        let mut centres = Vec::new();
        let mut diameters = Vec::new();
        for k in 0..n {
            let d = match k % 4 {
                0 => large,
                1 => large * 10f64.powf(-4.0 * rng.next()),
                2 => large * 1e-4,
                _ => large * (0.3 + 0.7 * rng.next()),
            };
            centres.push(DVec3::new(
                rng.next() * box_size[0],
                rng.next() * box_size[1],
                rng.next() * box_size[2],
            ));
            diameters.push(d);
        }
        let bed = Bed {
            centres,
            diameters,
            box_size,
        };
        let found = overlapping_pairs(&bed, 0.0);
        assert_eq!(found, brute_force(&bed), "case {case}");
        assert!(!found.is_empty(), "case {case}: no overlaps to compare");
    }
}

/// 10⁵ small spheres and one large one: all small ones fell into the large one's few cells
/// (110 s of pair tests). The overlap of one small sphere with the large one is found.
#[test]
fn many_small_spheres_and_one_large_one_load_fast_and_correctly() {
    let dir = scratch("mix");
    let (d, big) = (10e-6, 4e-3);
    let mut spheres = vec![(5e-3, 5e-3, 5e-3, big)];
    for k in 0..100_000 {
        let (i, j) = (k % 400, k / 400);
        spheres.push((
            12.5e-6 + 25e-6 * i as f64,
            12.5e-6 + 25e-6 * j as f64,
            0.5e-3,
            d,
        ));
    }
    let box_size = [0.01, 0.01, 0.01];
    let start = std::time::Instant::now();
    let bed = load_text(&dir.0, "mix.csv", csv(&spheres).as_bytes(), box_size).unwrap();
    assert_eq!(bed.len(), 100_001);
    assert_eq!(bed::checks::max_overlap(&bed).1, None);
    // Far below the 110 s of the all-in-a-few-cells search, with room for a loaded machine.
    assert!(start.elapsed().as_secs() < 30, "took {:?}", start.elapsed());
    spheres.push((5e-3, 5e-3, 7e-3, d));
    let error = load_text(&dir.0, "mix.csv", csv(&spheres).as_bytes(), box_size).unwrap_err();
    assert!(
        matches!(&error, BedError::Overlap(o) if o.row_a == 1 && o.row_b == 100_002),
        "{error}"
    );
}

/// A bed file is read no further than its limit: a large file is refused from its size, a
/// device that never ends (`/dev/zero`) after the limit.
#[test]
fn a_bed_file_is_read_no_further_than_its_limit() {
    let dir = scratch("limit");
    let path = dir.0.join("huge.csv");
    let file = std::fs::File::create(&path).unwrap();
    file.set_len(bed::import::MAX_BED_FILE_BYTES + 1).unwrap();
    let error = bed::load(&path, [1.0; 3], None).unwrap_err();
    assert!(matches!(error, BedError::TooLarge { .. }), "{error}");
    assert!(error.to_string().contains("256 MiB"), "{error}");
    let zero = Path::new("/dev/zero");
    if zero.exists() {
        let error = bed::load(zero, [1.0; 3], None).unwrap_err();
        assert!(matches!(error, BedError::TooLarge { .. }), "{error}");
    }
}

/// A byte-order mark (as spreadsheet programs write) is not part of the first column name:
/// the file reads as without it.
#[test]
fn a_leading_byte_order_mark_is_skipped() {
    let dir = scratch("bom");
    let text = csv(&[(1e-3, 1e-3, 1e-3, 1e-3), (3e-3, 1e-3, 1e-3, 1e-3)]);
    let plain = load_text(&dir.0, "plain.csv", text.as_bytes(), [5e-3; 3]).unwrap();
    let with_bom = format!("\u{feff}{text}");
    let bom = load_text(&dir.0, "bom.csv", with_bom.as_bytes(), [5e-3; 3]).unwrap();
    assert_eq!(bom, plain);
}

/// A column named twice (or under both of its names) is refused at the second name's line
/// and column, instead of reading one of them silently.
#[test]
fn a_duplicate_column_is_refused_where_it_is() {
    let dir = scratch("duplicate");
    for (header, second, at) in [
        ("x,y,z,diameter,X", "X", "line 2, column 16"),
        ("x,y,z,x_m,diameter", "x_m", "line 2, column 7"),
    ] {
        let text = format!("# a comment\n{header}\n0.001,0.001,0.001,0.001,0.001\n");
        let error = load_text(&dir.0, "dup.csv", text.as_bytes(), [5e-3; 3]).unwrap_err();
        let message = error.to_string();
        assert!(
            matches!(&error, BedError::DuplicateColumn { name, second: s, .. } if *name == "x" && s == second),
            "{message}"
        );
        assert!(message.contains(at), "{message}");
        assert!(message.contains("dup.csv"), "{message}");
    }
}

/// CSV as other tools write it (RFC 4180): quoted names, a quoted label column whose text
/// holds commas and a doubled quote, CRLF line ends. It reads as the plain file does; a bad
/// value on a quoted line still names its line.
#[test]
fn quoted_csv_fields_read_as_csv() {
    let dir = scratch("quoted");
    let plain = csv(&[(1e-3, 1e-3, 1e-3, 1e-3), (3e-3, 1e-3, 1e-3, 1e-3)]);
    let plain = load_text(&dir.0, "plain.csv", plain.as_bytes(), [5e-3; 3]).unwrap();
    let quoted = "\"label\",\"x\",\"y\",\"z\",\"diameter\"\r\n\
                  \"grain 1, top\",0.001,0.001,0.001,0.001\r\n\
                  \"the \"\"second\"\"\",0.003,0.001,0.001,0.001\r\n";
    let bed = load_text(&dir.0, "quoted.csv", quoted.as_bytes(), [5e-3; 3]).unwrap();
    assert_eq!(bed, plain);
    let bad = "\"label\",x,y,z,diameter\n\"a, b\",0.001,0.001,oops,0.001\n";
    let message = load_text(&dir.0, "bad.csv", bad.as_bytes(), [5e-3; 3])
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("line 2") && message.contains("`oops`"),
        "{message}"
    );
    // CRLF line ends keep lines and columns exact.
    let crlf = "x,y,z,diameter\r\n0.003,0.003,0.003,0.001\r\n0.001, 1mm,0.001,0.001\r\n";
    let message = load_text(&dir.0, "crlf.csv", crlf.as_bytes(), [5e-3; 3])
        .unwrap_err()
        .to_string();
    assert!(message.contains("line 3, column 8"), "{message}");
}

/// Each bad value names the file, its line and column, and what is valid.
#[test]
fn bad_values_name_line_and_column() {
    let dir = scratch("values");
    for (row, at, what) in [
        ("0.001,0.001,inf,0.001", "line 3, column 13", "not finite"),
        ("0.001,0.001,0.001,NaN", "line 3, column 19", "not finite"),
        (
            "0.001,0.001,0.001,-0.001",
            "line 3, column 19",
            "must be positive",
        ),
        (
            "0.001, 1mm,0.001,0.001",
            "line 3, column 8",
            "not a number (metres",
        ),
    ] {
        let text = format!("x,y,z,diameter\n0.003,0.003,0.003,0.001\n{row}\n");
        let error = load_text(&dir.0, "bad.csv", text.as_bytes(), [5e-3; 3]).unwrap_err();
        let message = error.to_string();
        assert!(
            matches!(error, BedError::BadRow { row: 2, .. }),
            "{message}"
        );
        assert!(message.contains(at), "{row}: want `{at}` in {message}");
        assert!(message.contains(what), "{row}: want `{what}` in {message}");
    }
    // Not UTF-8 (a Latin-1 µ in a comment): located, not a generic read error.
    let error = load_text(
        &dir.0,
        "latin1.csv",
        b"x,y,z,diameter\n# 10 \xb5m\n",
        [5e-3; 3],
    )
    .unwrap_err();
    let message = error.to_string();
    assert!(
        matches!(
            error,
            BedError::NotUtf8 {
                line: 2,
                column: 6,
                ..
            }
        ),
        "{message}"
    );
    // A missing column lists what the file has, invisible characters shown.
    let error = load_text(
        &dir.0,
        "nox.csv",
        "x\u{200b},y,z,diameter\n1,1,1,1\n".as_bytes(),
        [5e-3; 3],
    )
    .unwrap_err();
    let message = error.to_string();
    assert!(message.contains("no column `x`"), "{message}");
    assert!(message.contains("\\u{200b}"), "{message}");
}

/// The project's own `bed.parquet` (columns x_m, y_m, z_m, diameter_m) reads back as the bed
/// it describes, and `check` accepts it as `bed { from = … }`.
#[test]
fn the_published_bed_reads_back_unchanged() {
    let dir = scratch("published");
    let quickstart = include_str!("../../scenarios/quickstart.scn");
    let small = quickstart.replace("count   = 1000", "count   = 1").replace(
        "box            = [8, 8, 16] * d_l",
        "box            = [4, 4, 6] * d_l",
    );
    assert_ne!(small, quickstart);
    std::fs::write(dir.0.join("gen.scn"), &small).unwrap();
    let percolate = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_percolate"))
            .args(args)
            .current_dir(&dir.0)
            .env("PERCOLATE_CACHE", dir.0.join("cache"))
            .output()
            .unwrap()
    };
    let o = percolate(&["run", "-q", "gen.scn", "--out", "gen"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let written = percolate::tables::read_parquet(&dir.0.join("gen/bed.parquet")).unwrap();
    let column = |name: &str| written.floats(name).unwrap();
    let d_l = 4e-3;
    let box_size = [4.0 * d_l, 4.0 * d_l, 6.0 * d_l];
    let loaded = bed::load(&dir.0.join("gen/bed.parquet"), box_size, None).unwrap();
    let (x, y, z) = (column("x_m"), column("y_m"), column("z_m"));
    let centres: Vec<DVec3> = (0..x.len()).map(|k| DVec3::new(x[k], y[k], z[k])).collect();
    assert_eq!(loaded.centres, centres);
    assert_eq!(loaded.diameters, column("diameter_m"));
    let reread = small.replace("solid_fraction = 0.6", "from = \"gen/bed.parquet\"");
    assert_ne!(reread, small);
    std::fs::write(dir.0.join("reread.scn"), reread).unwrap();
    let o = percolate(&["check", "reread.scn"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A bed file is keyed by its content, not by where it was found: the same bytes named from
/// another folder (or a copy of them) give the same stage keys, so a cache serves them; an
/// edit of the bytes gives other keys.
#[test]
fn a_bed_file_is_keyed_by_its_content_not_its_path() {
    let dir = scratch("keyed");
    let d_l = 4e-3;
    let bed = Bed {
        centres: vec![
            DVec3::new(0.5 * d_l, 0.5 * d_l, 0.5 * d_l),
            DVec3::new(2.0 * d_l, 2.0 * d_l, 0.5 * d_l),
        ],
        diameters: vec![d_l, d_l],
        box_size: [4.0 * d_l, 4.0 * d_l, 2.0 * d_l],
    };
    let csv = bed::to_csv(&bed);
    for sub in ["a", "b/sub", "c"] {
        std::fs::create_dir_all(dir.0.join(sub)).unwrap();
    }
    std::fs::write(dir.0.join("a/bed.csv"), &csv).unwrap();
    std::fs::write(dir.0.join("c/bed.csv"), &csv).unwrap();
    let quickstart = include_str!("../../scenarios/quickstart.scn");
    let with_from = |from: &str| {
        quickstart.replace(
            "box            = [8, 8, 16] * d_l     # x and y are periodic, z is open\n  solid_fraction = 0.6",
            &format!("box = [4, 4, 2] * d_l\n  from = \"{from}\""),
        )
    };
    assert_ne!(with_from("x"), quickstart);
    std::fs::write(dir.0.join("a/s.scn"), with_from("bed.csv")).unwrap();
    std::fs::write(dir.0.join("b/sub/s.scn"), with_from("../../a/bed.csv")).unwrap();
    std::fs::write(dir.0.join("c/s.scn"), with_from("bed.csv")).unwrap();
    let keys = |scn: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_percolate"))
            .args(["plan", scn, "--cache", "cache"])
            .current_dir(&dir.0)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        // (stage, key) of every row.
        out.lines()
            .filter_map(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                (w.len() > 3 && w[0] == "0").then(|| (w[1].to_string(), w[2].to_string()))
            })
            .collect::<Vec<_>>()
    };
    let a = keys("a/s.scn");
    assert!(a.iter().any(|(s, _)| s == "percolation"), "{a:?}");
    assert_eq!(keys("b/sub/s.scn"), a, "the same file from another folder");
    assert_eq!(keys("c/s.scn"), a, "a copy of the file");
    // Another sphere position: another bed, other keys downstream.
    std::fs::write(
        dir.0.join("c/bed.csv"),
        csv.replacen("0.002,", "0.0021,", 1),
    )
    .unwrap();
    let edited = keys("c/s.scn");
    assert_ne!(edited[0], a[0], "{edited:?}");
}

#[test]
fn a_bed_file_changed_after_its_hash_was_taken_is_refused() {
    let dir = scratch("changed");
    let path = dir.0.join("bed.csv");
    std::fs::write(&path, "x,y,z,diameter\n0.002,0.002,0.002,0.004\n").unwrap();
    let hash = blake3::hash(&std::fs::read(&path).unwrap())
        .to_hex()
        .to_string();
    let box_size = [0.016, 0.016, 0.008];
    assert!(bed::load_expecting(&path, box_size, None, &hash).is_ok());
    std::fs::write(&path, "x,y,z,diameter\n0.003,0.002,0.002,0.004\n").unwrap();
    let error = bed::load_expecting(&path, box_size, None, &hash).unwrap_err();
    assert!(matches!(error, BedError::Changed { .. }), "{error}");
    assert!(
        error
            .to_string()
            .contains("changed after the scenario was checked")
    );
}

/// Spheres so small that their volume underflows (1e-300 m) beside ordinary ones: the
/// packing bound of their cell is computed in units of their diameter, not as 0/0.
#[test]
fn a_tiny_sphere_does_not_make_its_cell_look_crowded() {
    let dir = scratch("tiny");
    let text = "x,y,z,diameter\n0.001,0.001,0.001,0.00001\n0.002,0.001,0.001,1e-300\n";
    let bed = load_text(&dir.0, "tiny.csv", text.as_bytes(), [0.0168, 0.012, 0.012]).unwrap();
    assert_eq!(bed.len(), 2);
}

/// The stage key holds the file's content hash, not its name: the format must come from the
/// content too, so a Parquet bed saved as `bed.csv` reads as the same bed.
#[test]
fn a_parquet_bed_under_another_name_reads_as_parquet() {
    let dir = scratch("parquet-named-csv");
    let d = 4e-3;
    let bed = Bed {
        centres: vec![DVec3::new(0.5 * d, 0.5 * d, 0.5 * d)],
        diameters: vec![d],
        box_size: [4.0 * d, 4.0 * d, 2.0 * d],
    };
    let table = percolate::tables::Table::new()
        .f64("x_m", vec![bed.centres[0].x])
        .f64("y_m", vec![bed.centres[0].y])
        .f64("z_m", vec![bed.centres[0].z])
        .f64("diameter_m", vec![d]);
    let bytes = percolate::tables::parquet_bytes(&table).unwrap();
    let named_csv = dir.0.join("bed.csv");
    std::fs::write(&named_csv, &bytes).unwrap();
    assert_eq!(bed::load(&named_csv, bed.box_size, None).unwrap(), bed);
}

// A bed from a LAMMPS dump (`bed { from = "….lammpstrj" }`), the way a user brings one in:
// a dump the project writes runs as the very bed it was written from, and a dump the scene
// cannot use is refused at `check`, before any work, with the scenario's line, the dump's
// line and frame, and the cause.

fn percolate(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_percolate"))
        .args(args)
        .current_dir(dir)
        .env("PERCOLATE_CACHE", dir.join("cache"))
        .output()
        .unwrap()
}

/// The quickstart scene on a 4 × 4 × 6 d_l bed with 24 fines: seconds to run.
fn small_scene() -> String {
    let quickstart = include_str!("../../scenarios/quickstart.scn");
    let small = quickstart
        .replace("count   = 1000", "count   = 24")
        .replace(
            "box            = [8, 8, 16] * d_l",
            "box            = [4, 4, 6] * d_l",
        );
    assert_ne!(small, quickstart);
    small
}

fn from_dump(scene: &str, file: &str) -> String {
    let out = scene.replace("solid_fraction = 0.6", &format!("from = \"{file}\""));
    assert_ne!(out, scene);
    out
}

/// The generated bed, written by the project as a one-frame dump and read back through
/// `from`, is the same bed bit for bit, and the same fines fall through it: the run's
/// `bed.parquet` and `fines.parquet` equal the generated run's, column by column.
#[test]
fn a_bed_written_as_a_dump_runs_as_the_same_bed() {
    let dir = scratch("dump-same");
    let scene = small_scene();
    std::fs::write(dir.0.join("gen.scn"), &scene).unwrap();
    let o = percolate(&dir.0, &["run", "-q", "gen.scn", "--out", "gen"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d_l = 4e-3;
    let generated = bed::load(
        &dir.0.join("gen/bed.parquet"),
        [4.0 * d_l, 4.0 * d_l, 6.0 * d_l],
        None,
    )
    .unwrap();
    std::fs::write(
        dir.0.join("bed.lammpstrj"),
        bed::dump::to_dump(&generated, 0),
    )
    .unwrap();
    std::fs::write(dir.0.join("dump.scn"), from_dump(&scene, "bed.lammpstrj")).unwrap();
    let o = percolate(&dir.0, &["run", "-q", "dump.scn", "--out", "dump"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for table in ["bed.parquet", "fines.parquet"] {
        let a = percolate::tables::read_parquet(&dir.0.join("gen").join(table)).unwrap();
        let b = percolate::tables::read_parquet(&dir.0.join("dump").join(table)).unwrap();
        assert_eq!(a, b, "{table}");
        let names = a.column_names();
        assert!(!names.is_empty());
        assert_eq!(names, b.column_names(), "{table}");
        for name in names {
            if let (Some(x), Some(y)) = (a.floats(name), b.floats(name)) {
                let (xb, yb): (Vec<u64>, Vec<u64>) = (
                    x.iter().map(|v| v.to_bits()).collect(),
                    y.iter().map(|v| v.to_bits()).collect(),
                );
                assert_eq!(xb, yb, "{table} column {name}");
            }
        }
    }
    // The dump's rows in another order (as several MPI ranks write them) read as the same bed:
    // rows are taken in atom-id order.
    let text = bed::dump::to_dump(&generated, 0);
    let (head, rows) = text.split_at(text.find("ITEM: ATOMS").unwrap());
    let mut lines: Vec<&str> = rows.lines().collect();
    lines[1..].reverse();
    let shuffled = format!("{head}{}\n", lines.join("\n"));
    let path = dir.0.join("shuffled.lammpstrj");
    std::fs::write(&path, shuffled).unwrap();
    let reread = bed::load(&path, generated.box_size, Some(d_l)).unwrap();
    assert_eq!(reread.centres, generated.centres);
}

/// Each kind of dump the scene cannot use, refused at `check` with the scenario's `from`
/// (file:line:col), the dump's line (and frame, for a frame's fault) and what is valid.
#[test]
fn a_dump_the_scene_cannot_use_is_refused_at_check_with_its_cause() {
    let dir = scratch("dump-refused");
    let scene = small_scene();
    let d_l = 4e-3;
    // A hand-made bed of two spheres in the scene's 4 × 4 d_l box.
    let good = format!(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n\
         0 {l}\n0 {l}\n0 {h}\nITEM: ATOMS id type x y z radius vx vy vz\n\
         1 1 0.002 0.002 0.002 0.002 0 0 0\n2 1 0.01 0.01 0.002 0.002 0 0 0\n",
        l = 4.0 * d_l,
        h = 6.0 * d_l
    );
    let frames = |n: usize, nan_in: Option<usize>, skip: Option<usize>| -> String {
        (0..n)
            .filter(|k| Some(*k) != skip)
            .map(|k| {
                let f = good.replace("TIMESTEP\n0\n", &format!("TIMESTEP\n{}\n", 100 * k));
                if Some(k) == nan_in {
                    f.replace("2 1 0.01 0.01 0.002", "2 1 0.01 0.01 nan")
                } else {
                    f
                }
            })
            .collect()
    };
    std::fs::write(dir.0.join("s.scn"), from_dump(&scene, "bed.lammpstrj")).unwrap();
    let from_at = {
        let text = from_dump(&scene, "bed.lammpstrj");
        let line = text.lines().position(|l| l.contains("from =")).unwrap() + 1;
        format!("s.scn:{line}:")
    };
    // The good dump checks.
    std::fs::write(dir.0.join("bed.lammpstrj"), &good).unwrap();
    let o = percolate(&dir.0, &["check", "s.scn"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "three frames",
            frames(3, None, None),
            vec!["line 23", "holds 3 frames (steps 0 to 200)", "write_dump"],
        ),
        (
            "NaN in the second frame",
            frames(3, Some(1), None),
            vec![
                "line 22, column 15, frame 2 (step 100)",
                "z = NaN is not finite",
            ],
        ),
        (
            "a missing frame",
            frames(4, None, Some(2)),
            vec!["frame 3 (step 300)", "1 frame(s) are missing"],
        ),
        (
            "another box",
            good.replacen(&format!("0 {}\n", 4.0 * d_l), "0 0.02\n", 1),
            vec![
                "line 6",
                "0.02 × 0.016 m sideways",
                "0.016 × 0.016 m",
                "box = [5.000000, 4.000000",
            ],
        ),
        (
            "radii in millimetres",
            good.replace(" 0.002 0 0 0", " 2 0 0 0"),
            vec![
                "line 10",
                "atom 1 has diameter 4 m",
                "other units than metres",
            ],
        ),
        (
            "lj units",
            format!("ITEM: UNITS\nlj\n{good}"),
            vec!["line 2", "LAMMPS units `lj`", "units si"],
        ),
        (
            "walls in x",
            good.replace("BOX BOUNDS pp pp ff", "BOX BOUNDS ff pp ff"),
            vec!["line 5", "x boundary is `ff`", "boundary p p f"],
        ),
        (
            "a tilted box",
            good.replace("BOX BOUNDS pp pp ff", "BOX BOUNDS xy xz yz pp pp ff")
                .replace(
                    &format!("0 {}\n0 {}\n0 {}\n", 4.0 * d_l, 4.0 * d_l, 6.0 * d_l),
                    &format!(
                        "0 {} 0\n0 {} 0.001\n0 {} 0\n",
                        4.0 * d_l,
                        4.0 * d_l,
                        6.0 * d_l
                    ),
                ),
            vec!["line 5", "triclinic", "xz, yz = 0, 0.001, 0"],
        ),
        (
            "a truncated frame",
            good.replace("NUMBER OF ATOMS\n2\n", "NUMBER OF ATOMS\n3\n"),
            vec!["frame 1 (step 0)", "truncated frame"],
        ),
        (
            "an atom twice",
            good.replace("2 1 0.01", "1 1 0.01"),
            vec![
                "line 11, column 1",
                "atom id 1 appears twice in the frame (first on line 10)",
            ],
        ),
    ];
    for (what, text, wanted) in cases {
        std::fs::write(dir.0.join("bed.lammpstrj"), &text).unwrap();
        let o = percolate(&dir.0, &["check", "s.scn"]);
        let stderr = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!o.status.success(), "{what}: accepted");
        assert!(
            stderr.contains(&from_at),
            "{what}: want `{from_at}` in {stderr}"
        );
        assert!(
            stderr.contains("bed.lammpstrj (a LAMMPS dump)"),
            "{what}: {stderr}"
        );
        for w in wanted {
            assert!(stderr.contains(w), "{what}: want `{w}` in {stderr}");
        }
    }
}
