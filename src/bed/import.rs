//! Loading a packing made elsewhere (CSV or Parquet with columns x, y, z, diameter in metres,
//! or the names of the project's own `bed.parquet`: x_m, y_m, z_m, diameter_m).
//!
//! A bed file is untrusted data: it is read no further than [`MAX_BED_FILE_BYTES`], holds at
//! most [`MAX_BED_SPHERES`] rows, is UTF-8 (a leading byte-order mark is skipped), names each
//! column once, and every value is a finite number (diameters positive).
//!
//! The only file access of the bed module. x and y are wrapped into `[0, Lx) × [0, Ly)`, z
//! keeps the file's origin. A sphere larger than the box, a bed taller than Lz, or two
//! spheres overlapping by more than [`OVERLAP_TOLERANCE`] of their diameter are errors that
//! name the 1-based data row.

use super::cells::wrap_coordinate;
use super::checks::{OVERLAP_TOLERANCE, first_overlapping_pair};
use super::dump;
use super::{Bed, BedError, OverlapError};
use arrow_array::{Array, Float32Array, Float64Array};
use glam::DVec3;
use std::fmt::Write as _;
use std::path::Path;

const COLUMNS: [&str; 4] = ["x", "y", "z", "diameter"];
/// Accepted names of each of [`COLUMNS`] (ASCII case ignored): the plain ones, and the ones
/// the project writes into `bed.parquet`, so that a published bed reads back unchanged.
const COLUMN_NAMES: [[&str; 2]; 4] = [
    ["x", "x_m"],
    ["y", "y_m"],
    ["z", "z_m"],
    ["diameter", "diameter_m"],
];

/// Most spheres a bed file may hold: 2²² ≈ 4.2 million, far above the paper's beds (10³–10⁵)
/// and within what a run's per-sphere tables and neighbour grid hold in a few GB.
pub const MAX_BED_SPHERES: usize = 1 << 22;
/// Largest bed file read: 256 MiB, about 3 million CSV rows of four shortest round-trip
/// floats (≈ 80 bytes each); a device or a growing file (`/dev/zero`) stops there.
pub const MAX_BED_FILE_BYTES: u64 = 256 << 20;

/// The size limit's error.
fn too_large(path: &Path, what: String) -> BedError {
    BedError::TooLarge {
        path: path.to_path_buf(),
        what,
        limit: format!("{} MiB", MAX_BED_FILE_BYTES >> 20),
        max_spheres: MAX_BED_SPHERES,
    }
}

/// The bytes of a bed file, read no further than [`MAX_BED_FILE_BYTES`]: every reader of a
/// bed file (this loader, and the scenario checker hashing it for the cache key) goes
/// through it, so that a device or a growing file (`/dev/zero`) is refused, not read forever.
pub fn read_capped(path: &Path) -> Result<Vec<u8>, BedError> {
    use std::io::Read;
    if let Ok(meta) = std::fs::metadata(path)
        && meta.len() > MAX_BED_FILE_BYTES
    {
        return Err(too_large(path, format!("{} bytes", meta.len())));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_BED_FILE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|source| BedError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    if bytes.len() as u64 > MAX_BED_FILE_BYTES {
        return Err(too_large(path, "longer than that (it kept growing)".into()));
    }
    Ok(bytes)
}

/// The file's text from its bytes, UTF-8 checked (the first bad byte located by line and
/// column), a leading byte-order mark dropped.
fn text_of(path: &Path, bytes: Vec<u8>) -> Result<String, BedError> {
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |k| k + 1);
        let column = String::from_utf8_lossy(&before[line_start..])
            .chars()
            .count()
            + 1;
        BedError::NotUtf8 {
            path: path.to_path_buf(),
            byte: e.as_bytes()[at],
            line: before.iter().filter(|&&b| b == b'\n').count() + 1,
            column,
        }
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// Loads a bed from `path` (`.parquet` → Parquet, anything else → CSV) into the periodic box
/// `box_size` (m). `diameter_hint` is the diameter of every sphere when the file has no
/// `diameter` column; a file's own diameters always win.
pub fn load(path: &Path, box_size: [f64; 3], diameter_hint: Option<f64>) -> Result<Bed, BedError> {
    load_bytes(path, read_capped(path)?, box_size, diameter_hint)
}

/// [`load`], refused unless the file's blake3 (hex) is still `content_hash`, the hash the
/// scenario checker took for the cache key: the bytes parsed are the bytes hashed, so a
/// file edited between `check` and the bed stage cannot be cached under the old key.
pub fn load_expecting(
    path: &Path,
    box_size: [f64; 3],
    diameter_hint: Option<f64>,
    content_hash: &str,
) -> Result<Bed, BedError> {
    let bytes = read_capped(path)?;
    let found = blake3::hash(&bytes).to_hex().to_string();
    if found != content_hash {
        return Err(BedError::Changed {
            path: path.to_path_buf(),
        });
    }
    load_bytes(path, bytes, box_size, diameter_hint)
}

/// [`load`] of the file's bytes.
fn load_bytes(
    path: &Path,
    bytes: Vec<u8>,
    box_size: [f64; 3],
    diameter_hint: Option<f64>,
) -> Result<Bed, BedError> {
    if box_size.iter().any(|l| !l.is_finite() || *l <= 0.0) {
        return Err(BedError::InvalidBox(box_size));
    }
    if let Some(d) = diameter_hint
        && (!d.is_finite() || d <= 0.0)
    {
        return Err(BedError::InvalidDiameter(d));
    }
    // The format from the bytes (Parquet's `PAR1` magic), so that a bed keyed by its content
    // hash reads the same whatever the file is named; a `.parquet` name without the magic
    // still goes to the Parquet reader, whose error says what is wrong.
    let named_parquet = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    let (rows, tolerance) = if bytes.starts_with(b"PAR1") || named_parquet {
        (read_parquet(path, bytes, diameter_hint)?, OVERLAP_TOLERANCE)
    } else {
        let text = text_of(path, bytes)?;
        if dump::looks_like_dump(&text) {
            let frames = parse_dump(path, &text)?;
            let tolerance = if frames.len() > 1 {
                MOVING_OVERLAP_TOLERANCE
            } else {
                OVERLAP_TOLERANCE
            };
            (
                dump_rows(path, &frames, 0, box_size, diameter_hint)?,
                tolerance,
            )
        } else {
            (parse_csv(path, &text, diameter_hint)?, OVERLAP_TOLERANCE)
        }
    };
    from_rows(path, rows, box_size, tolerance)
}

/// Relative overlap allowed between the spheres of a moving bed's first frame: the frames
/// of a soft-sphere DEM hold its contacts' overlaps (about 1e-3 d in a sheared Hertz bed of
/// E = 10 MPa), which are physics, not a faulty packing; beyond 5 % the small-contact theory
/// that wrote them no longer holds (Johnson, Contact Mechanics, §4.2).
pub const MOVING_OVERLAP_TOLERANCE: f64 = 0.05;

/// Relative disagreement allowed between a frame's `ITEM: TIME` and `t₀ + k Δt_frame`: LAMMPS
/// writes the time with 16 significant digits, so anything larger is a frame missing or
/// an uneven output interval.
const FRAME_TIME_TOLERANCE: f64 = 1e-6;

/// The frames of a LAMMPS dump, with the error naming the file.
fn parse_dump(path: &Path, text: &str) -> Result<Vec<dump::Frame>, BedError> {
    dump::parse(text, MAX_BED_SPHERES).map_err(|error| BedError::Dump {
        path: path.to_path_buf(),
        error,
    })
}

/// [`load_trajectory_expecting`] without the hash check (the scenario checker's reading).
pub fn load_trajectory(
    path: &Path,
    box_size: [f64; 3],
    diameter_hint: Option<f64>,
) -> Result<Option<super::trajectory::Trajectory>, BedError> {
    let bytes = read_capped(path)?;
    let hash = blake3::hash(&bytes).to_hex().to_string();
    load_trajectory_expecting(path, box_size, diameter_hint, &hash)
}

/// The moving bed of a multi-frame LAMMPS dump (docs/language.md, "A moving bed from a
/// dump"), refused unless the file's blake3 is still `content_hash`; `None` for a file that
/// is not a dump of several frames (a static bed). Each frame must hold `ITEM: TIME`
/// (`dump_modify time yes`), velocities `vx vy vz` and spins `omegax omegay omegaz`, the
/// first frame's box, and the first frame's spheres; frame times must be evenly spaced.
/// Frame 0 is at the fines' release. Centres are unwrapped across the periodic sides by
/// their nearest image from one frame to the next.
pub fn load_trajectory_expecting(
    path: &Path,
    box_size: [f64; 3],
    diameter_hint: Option<f64>,
    content_hash: &str,
) -> Result<Option<super::trajectory::Trajectory>, BedError> {
    let bytes = read_capped(path)?;
    let found = blake3::hash(&bytes).to_hex().to_string();
    if found != content_hash {
        return Err(BedError::Changed {
            path: path.to_path_buf(),
        });
    }
    if bytes.starts_with(b"PAR1") {
        return Ok(None);
    }
    let text = text_of(path, bytes)?;
    if !dump::looks_like_dump(&text) {
        return Ok(None);
    }
    let frames = parse_dump(path, &text)?;
    if frames.len() < 2 {
        return Ok(None);
    }
    trajectory_of(path, &frames, box_size, diameter_hint).map(Some)
}

fn trajectory_of(
    path: &Path,
    frames: &[dump::Frame],
    box_size: [f64; 3],
    diameter_hint: Option<f64>,
) -> Result<super::trajectory::Trajectory, BedError> {
    use super::trajectory::{Trajectory, TrajectoryFrame};
    let refuse = |k: usize, line: usize, message: String| BedError::Dump {
        path: path.to_path_buf(),
        error: dump::DumpError {
            line,
            column: None,
            frame: Some((k, frames[k].step)),
            message,
        },
    };
    let first = &frames[0];
    let times: Vec<f64> = frames
        .iter()
        .enumerate()
        .map(|(k, f)| {
            f.time.ok_or_else(|| {
                refuse(
                    k,
                    f.line,
                    "a dump of several frames is a moving bed, and each frame needs its time: write it with `dump_modify … time yes`".into(),
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let last = frames.len() - 1;
    let interval = (times[last] - times[0]) / last as f64;
    if !(interval.is_finite() && interval > 0.0) {
        return Err(refuse(
            last,
            frames[last].line,
            format!(
                "the frames' times run from {} s to {} s: they must increase",
                times[0], times[last]
            ),
        ));
    }
    let mut out: Vec<TrajectoryFrame> = Vec::with_capacity(frames.len());
    let mut diameters = Vec::new();
    for (k, frame) in frames.iter().enumerate() {
        let expected = times[0] + k as f64 * interval;
        if ((times[k] - expected) / interval).abs() > FRAME_TIME_TOLERANCE {
            return Err(refuse(
                k,
                frame.line,
                format!(
                    "frame time {} s, where even spacing from {} s by {} s puts {expected} s: the frames must be evenly spaced in time (one `dump` every N steps at a fixed timestep)",
                    times[k], times[0], interval
                ),
            ));
        }
        if frame.lo != first.lo || frame.hi != first.hi || frame.tilt != first.tilt {
            return Err(refuse(
                k,
                frame.box_line,
                "the frame's box is not the first frame's: a moving bed keeps its box".into(),
            ));
        }
        let rows = dump_rows(path, frames, k, box_size, diameter_hint)?;
        let mut atoms: Vec<&dump::Atom> = frame.atoms.iter().collect();
        atoms.sort_by_key(|a| a.id);
        let mut positions = Vec::with_capacity(rows.len());
        let mut velocities = Vec::with_capacity(rows.len());
        let mut spins = Vec::with_capacity(rows.len());
        for (i, (row, atom)) in rows.iter().zip(&atoms).enumerate() {
            let (Some(v), Some(w)) = (atom.velocity, atom.spin) else {
                return Err(refuse(
                    k,
                    atom.line,
                    "a moving bed needs every sphere's velocity and spin: write the dump with `id type x y z vx vy vz omegax omegay omegaz radius`".into(),
                ));
            };
            let mut c = DVec3::new(row.values[0], row.values[1], row.values[2]);
            // Continuous in time: the image of this frame's centre nearest the last one.
            if let Some(before) = out.last() {
                let b = before.positions[i];
                c.x -= ((c.x - b.x) / box_size[0]).round() * box_size[0];
                c.y -= ((c.y - b.y) / box_size[1]).round() * box_size[1];
            }
            positions.push(c);
            velocities.push(v);
            spins.push(w);
            if k == 0 {
                diameters.push(row.values[3]);
            } else if row.values[3] != diameters[i] {
                return Err(refuse(
                    k,
                    atom.line,
                    format!(
                        "atom {} has diameter {} m here and {} m in the first frame: a moving bed keeps its spheres",
                        atom.id, row.values[3], diameters[i]
                    ),
                ));
            }
        }
        out.push(TrajectoryFrame {
            positions,
            velocities,
            spins,
        });
    }
    let trajectory = Trajectory {
        box_size,
        diameters,
        interval,
        frames: out,
    };
    trajectory.check().map_err(|m| refuse(0, first.line, m))?;
    Ok(trajectory)
}

/// One data row: centre, diameter, the file line it came from and each value's column (CSV).
struct Row {
    values: [f64; 4],
    line: Option<usize>,
    columns: [Option<usize>; 4],
}

fn missing(path: &Path, column: &str, found: Vec<String>) -> BedError {
    BedError::MissingColumn {
        path: path.to_path_buf(),
        column: column.to_string(),
        // Escaped, so that an invisible character in a name shows.
        found: found
            .iter()
            .map(|n| format!("`{}`", n.escape_debug()))
            .collect(),
        hint: if column == "diameter" {
            "; without a diameter column the bed particle's diameter is needed".to_string()
        } else {
            String::new()
        },
    }
}

/// Column positions of x, y, z, diameter in `names`; diameter may be absent with a hint.
/// A quantity named twice (`x` twice, or `x` and `x_m`) is an error at the second name;
/// `header` gives the header's line and each name's column (CSV).
fn column_positions(
    path: &Path,
    names: &[String],
    diameter_hint: Option<f64>,
    header: Option<(usize, &[Option<usize>])>,
) -> Result<[Option<usize>; 4], BedError> {
    let mut positions = [None; 4];
    for (k, want) in COLUMNS.iter().enumerate() {
        let mut found = names
            .iter()
            .enumerate()
            .filter(|(_, n)| COLUMN_NAMES[k].iter().any(|a| n.eq_ignore_ascii_case(a)))
            .map(|(p, _)| p);
        positions[k] = found.next();
        if let (Some(first), Some(second)) = (positions[k], found.next()) {
            return Err(BedError::DuplicateColumn {
                path: path.to_path_buf(),
                name: want,
                first: names[first].clone(),
                second: names[second].clone(),
                line: header.map(|h| h.0),
                column: header.and_then(|h| h.1[second]),
            });
        }
        if positions[k].is_none() && !(k == 3 && diameter_hint.is_some()) {
            return Err(missing(path, want, names.to_vec()));
        }
    }
    Ok(positions)
}

/// One CSV record: its 1-based line, its fields trimmed, and each field's 1-based character
/// column on that line (`None` on a line with quoting, where the file's characters and the
/// fields' differ).
struct CsvRecord {
    line: usize,
    fields: Vec<String>,
    columns: Vec<Option<usize>>,
}

/// The records of `text`, read by the `csv` crate (RFC 4180: quoted fields may hold commas),
/// skipping blank lines and `#` comment lines.
fn csv_records(path: &Path, text: &str) -> Result<Vec<CsvRecord>, BedError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut out = Vec::new();
    let mut record = csv::StringRecord::new();
    // 1-based line of byte `counted` of `text`.
    let (mut line, mut counted) = (1, 0);
    loop {
        match reader.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                return Err(BedError::BadRow {
                    path: path.to_path_buf(),
                    row: out.len(),
                    line: None,
                    column: None,
                    message: format!("not readable as CSV: {e}"),
                });
            }
        }
        let fields: Vec<String> = record.iter().map(|f| f.trim().to_string()).collect();
        if fields.iter().all(String::is_empty) || fields[0].starts_with('#') {
            continue; // a blank line, or a comment after leading blanks
        }
        let position = record.position().expect("a read record has a position");
        // The record's own line, counted here: the reader's position may be at the `\n` of
        // a CRLF or at comment lines before the record, and its line count leaves comment
        // lines out.
        let mut rest = &text[position.byte() as usize..];
        loop {
            rest = rest.trim_start_matches(['\r', '\n']);
            match rest.strip_prefix('#') {
                Some(comment) => rest = comment.split_once('\n').map_or("", |(_, r)| r),
                None => break,
            }
        }
        let start = text.len() - rest.len();
        line += bytecount_newlines(&text.as_bytes()[counted..start]);
        counted = start;
        let raw = rest.lines().next().unwrap_or("");
        let columns = match raw_columns(raw) {
            c if !raw.contains('"') && c.len() == fields.len() => c,
            _ => vec![None; fields.len()],
        };
        out.push(CsvRecord {
            line,
            fields,
            columns,
        });
        if out.len() > MAX_BED_SPHERES + 1 {
            return Err(too_large(path, format!("more than {MAX_BED_SPHERES} rows")));
        }
    }
    Ok(out)
}

fn bytecount_newlines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count()
}

/// The 1-based character column of each comma-separated field of an unquoted line, after
/// its leading blanks.
fn raw_columns(line: &str) -> Vec<Option<usize>> {
    let mut out = Vec::new();
    let mut chars = 0;
    for field in line.split(',') {
        let lead = field.len() - field.trim_start().len();
        out.push(Some(chars + field[..lead].chars().count() + 1));
        chars += field.chars().count() + 1;
    }
    out
}

fn parse_csv(path: &Path, text: &str, diameter_hint: Option<f64>) -> Result<Vec<Row>, BedError> {
    let mut records = csv_records(path, text)?.into_iter();
    let Some(header) = records.next() else {
        return Err(BedError::Empty {
            path: path.to_path_buf(),
        });
    };
    let names = header.fields.clone();
    let positions = column_positions(
        path,
        &names,
        diameter_hint,
        Some((header.line, &header.columns)),
    )?;
    let mut rows = Vec::new();
    for (row, record) in records.enumerate() {
        let row = row + 1;
        if row > MAX_BED_SPHERES {
            return Err(too_large(path, format!("more than {MAX_BED_SPHERES} rows")));
        }
        let line = record.line;
        if record.fields.len() != names.len() {
            return Err(BedError::BadRow {
                path: path.to_path_buf(),
                row,
                line: Some(line),
                column: None,
                message: format!(
                    "{} fields, the header has {} ({})",
                    record.fields.len(),
                    names.len(),
                    names.join(",")
                ),
            });
        }
        let mut values = [diameter_hint.unwrap_or(f64::NAN); 4];
        let mut columns = [None; 4];
        for (k, position) in positions.iter().enumerate() {
            let Some(p) = position else { continue };
            let (field, column) = (&record.fields[*p], record.columns[*p]);
            columns[k] = column;
            values[k] = field.parse::<f64>().map_err(|_| BedError::BadRow {
                path: path.to_path_buf(),
                row,
                line: Some(line),
                column,
                message: format!(
                    "{} = `{}` is not a number (metres, e.g. 0.0125 or 1.25e-2)",
                    COLUMNS[k],
                    field.escape_debug()
                ),
            })?;
        }
        rows.push(Row {
            values,
            line: Some(line),
            columns,
        });
    }
    if rows.is_empty() {
        return Err(BedError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(rows)
}

fn read_parquet(
    path: &Path,
    bytes: Vec<u8>,
    diameter_hint: Option<f64>,
) -> Result<Vec<Row>, BedError> {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let parquet_error = |message: String| BedError::Parquet {
        path: path.to_path_buf(),
        message,
    };
    let builder = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::from(bytes))
        .map_err(|e| parquet_error(e.to_string()))?;
    // The row count is in the footer: refused before any column is decoded.
    let declared = builder.metadata().file_metadata().num_rows();
    if usize::try_from(declared).map_or(true, |n| n > MAX_BED_SPHERES) {
        return Err(too_large(path, format!("{declared} rows")));
    }
    let names: Vec<String> = builder
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let positions = column_positions(path, &names, diameter_hint, None)?;
    let reader = builder.build().map_err(|e| parquet_error(e.to_string()))?;
    let mut rows = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| parquet_error(e.to_string()))?;
        let first = rows.len();
        if first + batch.num_rows() > MAX_BED_SPHERES {
            return Err(too_large(path, format!("more than {MAX_BED_SPHERES} rows")));
        }
        rows.extend((0..batch.num_rows()).map(|_| Row {
            values: [diameter_hint.unwrap_or(f64::NAN); 4],
            line: None,
            columns: [None; 4],
        }));
        for (k, position) in positions.iter().enumerate() {
            let Some(p) = position else { continue };
            let column = batch.column(*p);
            let value = |r: usize| -> Option<f64> {
                if column.is_null(r) {
                    None
                } else if let Some(a) = column.as_any().downcast_ref::<Float64Array>() {
                    Some(a.value(r))
                } else {
                    column
                        .as_any()
                        .downcast_ref::<Float32Array>()
                        .map(|a| a.value(r) as f64)
                }
            };
            if column.as_any().downcast_ref::<Float64Array>().is_none()
                && column.as_any().downcast_ref::<Float32Array>().is_none()
            {
                return Err(parquet_error(format!(
                    "column `{}` has type {}, expected Float64 (metres)",
                    COLUMNS[k],
                    column.data_type()
                )));
            }
            for r in 0..batch.num_rows() {
                rows[first + r].values[k] = value(r).ok_or_else(|| BedError::BadRow {
                    path: path.to_path_buf(),
                    row: first + r + 1,
                    line: None,
                    column: None,
                    message: format!("{} is null (a number in metres is needed)", COLUMNS[k]),
                })?;
            }
        }
    }
    if rows.is_empty() {
        return Err(BedError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(rows)
}

/// Relative difference allowed between a dump's sphere diameter and the bed particle's: a
/// dump written with LAMMPS's default `%g` keeps 6 significant digits (4 mm / 7 is then
/// off by 1.4e-6); anything larger is another particle or another unit.
const DUMP_DIAMETER_TOLERANCE: f64 = 1e-5;
/// Relative difference allowed between the dump's periodic box sides and the scene's.
const DUMP_BOX_TOLERANCE: f64 = 1e-9;

/// The rows of a one-frame LAMMPS dump (docs/language.md, "A bed from a file"): in SI units
/// (`ITEM: UNITS`, when written, must say `si`), periodic and orthogonal in x and y with the
/// scene's box sides, every diameter the bed particle's; x and y measured from the box's
/// low corner, z as in the file; rows in atom-id order, whatever the dump's row order.
fn dump_rows(
    path: &Path,
    frames: &[dump::Frame],
    index: usize,
    box_size: [f64; 3],
    diameter_hint: Option<f64>,
) -> Result<Vec<Row>, BedError> {
    let frame = &frames[index];
    let refuse = |line: usize, message: String| BedError::Dump {
        path: path.to_path_buf(),
        error: dump::DumpError {
            line,
            column: None,
            frame: Some((index, frame.step)),
            message,
        },
    };
    if let [first, .., last] = frames
        && (first.time.is_none() || first.atoms.first().is_some_and(|a| a.velocity.is_none()))
    {
        return Err(refuse(
            last.line,
            format!(
                "the dump holds {} frames (steps {} to {}): a dump of several frames is a moving bed and needs each frame's time and every sphere's velocity and spin (`dump_modify … time yes`, columns `id type x y z vx vy vz omegax omegay omegaz radius`); for a static bed write one frame with `write_dump all custom bed.lammpstrj id type x y z radius modify format float %.17g`",
                frames.len(),
                first.step,
                last.step
            ),
        ));
    }
    if let Some((units, line)) = &frame.units
        && units != "si"
    {
        return Err(refuse(
            *line,
            format!(
                "the dump is in LAMMPS units `{units}`; a bed is read in metres: run LAMMPS with `units si`, or convert the positions and radii"
            ),
        ));
    }
    for (axis, name) in [(0, "x"), (1, "y")] {
        if frame.boundary[axis] != "pp" {
            return Err(refuse(
                frame.box_line,
                format!(
                    "the dump's {name} boundary is `{}`; the bed is periodic sideways, so x and y must be `pp` (`boundary p p f`)",
                    frame.boundary[axis]
                ),
            ));
        }
    }
    if frame.tilt != [0.0; 3] {
        return Err(refuse(
            frame.box_line,
            format!(
                "the dump's box is triclinic (tilts xy, xz, yz = {}, {}, {}); a static bed's box is orthogonal",
                frame.tilt[0], frame.tilt[1], frame.tilt[2]
            ),
        ));
    }
    for axis in 0..2 {
        let side = frame.hi[axis] - frame.lo[axis];
        if ((side - box_size[axis]) / box_size[axis]).abs() > DUMP_BOX_TOLERANCE {
            return Err(refuse(
                frame.box_line + 1 + axis,
                format!(
                    "the dump's box is {} × {} m sideways, the scene's bed box {} × {} m: give the bed the dump's box (`box = [{:.6}, {:.6}, …] * d_l` with d_l = {} m) or write the dump from a box of the scene's size",
                    frame.hi[0] - frame.lo[0],
                    frame.hi[1] - frame.lo[1],
                    box_size[0],
                    box_size[1],
                    (frame.hi[0] - frame.lo[0]) / diameter_hint.unwrap_or(1.0),
                    (frame.hi[1] - frame.lo[1]) / diameter_hint.unwrap_or(1.0),
                    diameter_hint
                        .map_or("the bed particle's diameter".to_string(), |d| d.to_string()),
                ),
            ));
        }
    }
    let mut atoms: Vec<&dump::Atom> = frame.atoms.iter().collect();
    atoms.sort_by_key(|a| a.id);
    let mut rows = Vec::with_capacity(atoms.len());
    for atom in atoms {
        let d = match (atom.diameter, diameter_hint) {
            (Some(d), Some(hint)) if ((d - hint) / hint).abs() > DUMP_DIAMETER_TOLERANCE => {
                return Err(refuse(
                    atom.line,
                    format!(
                        "atom {} has diameter {d} m, the bed particle {hint} m (ratio {:.6}): the dump is of another particle, or in other units than metres",
                        atom.id,
                        d / hint
                    ),
                ));
            }
            (Some(d), _) => d,
            (None, Some(hint)) => hint,
            (None, None) => {
                return Err(refuse(
                    atom.line,
                    "the dump has no `radius` or `diameter` column, and the bed has no `particle` to take it from"
                        .into(),
                ));
            }
        };
        rows.push(Row {
            values: [
                atom.centre.x - frame.lo[0],
                atom.centre.y - frame.lo[1],
                atom.centre.z,
                d,
            ],
            line: Some(atom.line),
            columns: [None; 4],
        });
    }
    if rows.is_empty() {
        return Err(BedError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(rows)
}

/// Checks the rows and builds the bed: finite values, spheres within the box, no overlaps.
fn from_rows(
    path: &Path,
    rows: Vec<Row>,
    box_size: [f64; 3],
    overlap_tolerance: f64,
) -> Result<Bed, BedError> {
    let mut centres = Vec::with_capacity(rows.len());
    let mut diameters = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let [x, y, z, d] = row.values;
        let bad = |column: Option<usize>, message: String| BedError::BadRow {
            path: path.to_path_buf(),
            row: k + 1,
            line: row.line,
            column,
            message,
        };
        for (q, (name, v)) in COLUMNS.iter().zip(row.values).enumerate() {
            if !v.is_finite() {
                return Err(bad(
                    row.columns[q],
                    format!("{name} = {v} is not finite (a number in metres is needed)"),
                ));
            }
        }
        if d <= 0.0 {
            return Err(bad(
                row.columns[3],
                format!("diameter = {d} m must be positive"),
            ));
        }
        if box_size.iter().any(|l| d > *l) {
            return Err(BedError::SphereLargerThanBox {
                path: path.to_path_buf(),
                row: k + 1,
                diameter: d,
                box_size,
            });
        }
        centres.push(DVec3::new(
            wrap_coordinate(x, box_size[0]),
            wrap_coordinate(y, box_size[1]),
            z,
        ));
        diameters.push(d);
    }
    let bed = Bed {
        centres,
        diameters,
        box_size,
    };
    let (row_top, row_bottom) = extreme_rows(&bed);
    let height = bed.height();
    if height > box_size[2] * (1.0 + 1e-9) {
        return Err(BedError::TallerThanBox {
            path: path.to_path_buf(),
            height,
            lz: box_size[2],
            row_bottom,
            row_top,
        });
    }
    if let Some(((i, j, overlap), count)) = first_overlapping_pair(&bed, overlap_tolerance) {
        return Err(BedError::Overlap(Box::new(OverlapError {
            path: path.to_path_buf(),
            row_a: i + 1,
            row_b: j + 1,
            centre_a: bed.centres[i],
            centre_b: bed.centres[j],
            d_a: bed.diameters[i],
            d_b: bed.diameters[j],
            overlap,
            tolerance: overlap_tolerance,
            more: count,
        })));
    }
    Ok(bed)
}

/// 1-based rows of the highest and the lowest sphere surface.
fn extreme_rows(bed: &Bed) -> (usize, usize) {
    let mut top = (f64::NEG_INFINITY, 0);
    let mut bottom = (f64::INFINITY, 0);
    for (k, (c, d)) in bed.centres.iter().zip(&bed.diameters).enumerate() {
        if c.z + 0.5 * d > top.0 {
            top = (c.z + 0.5 * d, k + 1);
        }
        if c.z - 0.5 * d < bottom.0 {
            bottom = (c.z - 0.5 * d, k + 1);
        }
    }
    (top.1, bottom.1)
}

/// The bed as CSV text (header `x,y,z,diameter`, metres, shortest round-trip floats), the
/// format [`load`] reads.
pub fn to_csv(bed: &Bed) -> String {
    let mut out = String::from("x,y,z,diameter\n");
    for (c, d) in bed.centres.iter().zip(&bed.diameters) {
        let _ = writeln!(out, "{},{},{},{}", c.x, c.y, c.z, d);
    }
    out
}
