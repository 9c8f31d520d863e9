//! Loading a packing made elsewhere (CSV or Parquet with columns x, y, z, diameter in metres).
//!
//! The only file access of the bed module. x and y are wrapped into `[0, Lx) × [0, Ly)`, z
//! keeps the file's origin. A sphere larger than the box, a bed taller than Lz, or two
//! spheres overlapping by more than [`OVERLAP_TOLERANCE`] of their diameter are errors that
//! name the 1-based data row.

use super::cells::wrap_coordinate;
use super::checks::{OVERLAP_TOLERANCE, overlapping_pairs};
use super::{Bed, BedError, OverlapError};
use arrow_array::{Array, Float32Array, Float64Array};
use glam::DVec3;
use std::fmt::Write as _;
use std::path::Path;

const COLUMNS: [&str; 4] = ["x", "y", "z", "diameter"];

/// Loads a bed from `path` (`.parquet` → Parquet, anything else → CSV) into the periodic box
/// `box_size` (m). `diameter_hint` is the diameter of every sphere when the file has no
/// `diameter` column; a file's own diameters always win.
pub fn load(path: &Path, box_size: [f64; 3], diameter_hint: Option<f64>) -> Result<Bed, BedError> {
    if box_size.iter().any(|l| !l.is_finite() || *l <= 0.0) {
        return Err(BedError::InvalidBox(box_size));
    }
    if let Some(d) = diameter_hint
        && (!d.is_finite() || d <= 0.0)
    {
        return Err(BedError::InvalidDiameter(d));
    }
    let is_parquet = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    let rows = if is_parquet {
        read_parquet(path, diameter_hint)?
    } else {
        let text = std::fs::read_to_string(path).map_err(|source| BedError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        parse_csv(path, &text, diameter_hint)?
    };
    from_rows(path, rows, box_size)
}

/// One data row: centre, diameter, and the file line it came from (CSV).
struct Row {
    values: [f64; 4],
    line: Option<usize>,
}

fn missing(path: &Path, column: &str, found: Vec<String>) -> BedError {
    BedError::MissingColumn {
        path: path.to_path_buf(),
        column: column.to_string(),
        found,
        hint: if column == "diameter" {
            "; without a diameter column the bed particle's diameter is needed".to_string()
        } else {
            String::new()
        },
    }
}

/// Column positions of x, y, z, diameter in `names`; diameter may be absent with a hint.
fn column_positions(
    path: &Path,
    names: &[String],
    diameter_hint: Option<f64>,
) -> Result<[Option<usize>; 4], BedError> {
    let mut positions = [None; 4];
    for (k, want) in COLUMNS.iter().enumerate() {
        positions[k] = names.iter().position(|n| n.eq_ignore_ascii_case(want));
        if positions[k].is_none() && !(k == 3 && diameter_hint.is_some()) {
            return Err(missing(path, want, names.to_vec()));
        }
    }
    Ok(positions)
}

fn parse_csv(path: &Path, text: &str, diameter_hint: Option<f64>) -> Result<Vec<Row>, BedError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(BedError::Empty {
            path: path.to_path_buf(),
        });
    };
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect();
    let positions = column_positions(path, &names, diameter_hint)?;
    let mut rows = Vec::new();
    for (row, (line, text)) in lines.enumerate() {
        let row = row + 1;
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err(BedError::BadRow {
                path: path.to_path_buf(),
                row,
                line: Some(line),
                message: format!(
                    "{} fields, the header has {} ({})",
                    fields.len(),
                    names.len(),
                    names.join(",")
                ),
            });
        }
        let mut values = [diameter_hint.unwrap_or(f64::NAN); 4];
        for (k, position) in positions.iter().enumerate() {
            let Some(p) = position else { continue };
            values[k] = fields[*p].parse::<f64>().map_err(|_| BedError::BadRow {
                path: path.to_path_buf(),
                row,
                line: Some(line),
                message: format!("{} = `{}` is not a number", COLUMNS[k], fields[*p]),
            })?;
        }
        rows.push(Row {
            values,
            line: Some(line),
        });
    }
    if rows.is_empty() {
        return Err(BedError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(rows)
}

fn read_parquet(path: &Path, diameter_hint: Option<f64>) -> Result<Vec<Row>, BedError> {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let parquet_error = |message: String| BedError::Parquet {
        path: path.to_path_buf(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|source| BedError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| parquet_error(e.to_string()))?;
    let names: Vec<String> = builder
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    let positions = column_positions(path, &names, diameter_hint)?;
    let reader = builder.build().map_err(|e| parquet_error(e.to_string()))?;
    let mut rows = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| parquet_error(e.to_string()))?;
        let first = rows.len();
        rows.extend((0..batch.num_rows()).map(|_| Row {
            values: [diameter_hint.unwrap_or(f64::NAN); 4],
            line: None,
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
                    message: format!("{} is null", COLUMNS[k]),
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

/// Checks the rows and builds the bed: finite values, spheres within the box, no overlaps.
fn from_rows(path: &Path, rows: Vec<Row>, box_size: [f64; 3]) -> Result<Bed, BedError> {
    let mut centres = Vec::with_capacity(rows.len());
    let mut diameters = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let [x, y, z, d] = row.values;
        let bad = |message: String| BedError::BadRow {
            path: path.to_path_buf(),
            row: k + 1,
            line: row.line,
            message,
        };
        for (name, v) in COLUMNS.iter().zip(row.values) {
            if !v.is_finite() {
                return Err(bad(format!("{name} = {v} is not finite")));
            }
        }
        if d <= 0.0 {
            return Err(bad(format!("diameter = {d} m must be positive")));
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
    let overlaps = overlapping_pairs(&bed, OVERLAP_TOLERANCE);
    if let Some(&(i, j, overlap)) = overlaps.first() {
        return Err(BedError::Overlap(Box::new(OverlapError {
            path: path.to_path_buf(),
            row_a: i + 1,
            row_b: j + 1,
            centre_a: bed.centres[i],
            centre_b: bed.centres[j],
            d_a: bed.diameters[i],
            d_b: bed.diameters[j],
            overlap,
            tolerance: OVERLAP_TOLERANCE,
            more: overlaps.len() - 1,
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
