//! Loading a packing from CSV or Parquet: round trips, periodic wrapping, and the errors
//! that name the offending row.

use arrow_array::{Float64Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use glam::DVec3;
use percolate::bed::{self, Bed, BedError};
use std::path::PathBuf;
use std::sync::Arc;

const D: f64 = 4e-3;

fn temp_file(name: &str, contents: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("percolate-bed-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

fn small_bed() -> Bed {
    bed::generate([6.0 * D, 6.0 * D, 8.0 * D], 0.6, D, 5).unwrap()
}

#[test]
fn csv_round_trip_is_exact() {
    let original = small_bed();
    let path = temp_file("roundtrip.csv", bed::to_csv(&original).as_bytes());
    let loaded = bed::load(&path, original.box_size, None).unwrap();
    assert_eq!(loaded, original);
}

#[test]
fn parquet_round_trip_is_exact() {
    let original = small_bed();
    let column = |f: fn(&DVec3) -> f64| {
        Arc::new(Float64Array::from_iter_values(
            original.centres.iter().map(f),
        ))
    };
    let schema = Arc::new(Schema::new(
        ["x", "y", "z", "diameter"]
            .map(|n| Field::new(n, DataType::Float64, false))
            .to_vec(),
    ));
    let batch = RecordBatch::try_new(
        schema.clone(),
        vec![
            column(|c| c.x),
            column(|c| c.y),
            column(|c| c.z),
            Arc::new(Float64Array::from(original.diameters.clone())),
        ],
    )
    .unwrap();
    let mut bytes = Vec::new();
    let mut writer = parquet::arrow::ArrowWriter::try_new(&mut bytes, schema, None).unwrap();
    writer.write(&batch).unwrap();
    writer.close().unwrap();
    let path = temp_file("roundtrip.parquet", &bytes);
    let loaded = bed::load(&path, original.box_size, None).unwrap();
    assert_eq!(loaded, original);
}

#[test]
fn x_and_y_are_wrapped_into_the_box_and_z_keeps_its_origin() {
    let l = 10.0 * D;
    let csv = format!(
        "diameter, z, y, x\n{D},-0.5,{},{}\n{D},-0.5,{},{}\n{D},-0.49,{},{}\n",
        -0.25 * l,
        -0.5 * D,
        2.5 * l,
        l + 2.0 * D,
        0.5 * l,
        0.5 * l
    );
    let path = temp_file("wrap.csv", csv.as_bytes());
    let bed = bed::load(&path, [l, l, 4.0 * D], None).unwrap();
    let expected = [
        DVec3::new(l - 0.5 * D, 0.75 * l, -0.5),
        DVec3::new(2.0 * D, 0.5 * l, -0.5),
        DVec3::new(0.5 * l, 0.5 * l, -0.49),
    ];
    for (got, want) in bed.centres.iter().zip(expected) {
        // Wrapping adds or removes whole box lengths: round-off of 1e-15 m at most.
        assert!((*got - want).length() < 1e-15, "{got} vs {want}");
    }
    assert_eq!(bed.top(), -0.49 + 0.5 * D);
    assert_eq!(bed.bottom(), -0.5 - 0.5 * D);
}

fn load_error(name: &str, csv: &str, box_size: [f64; 3]) -> (BedError, String) {
    let path = temp_file(name, csv.as_bytes());
    let error = bed::load(&path, box_size, None).unwrap_err();
    let message = error.to_string();
    (error, message)
}

#[test]
fn overlapping_rows_are_named_also_across_the_periodic_boundary() {
    let l = 10.0 * D;
    // Rows 2 and 4 overlap by 1e-3 d; rows 1 and 3 overlap through the x boundary.
    let csv = format!(
        "x,y,z,diameter\n{},0.01,0.01,{D}\n0.02,0.02,0.01,{D}\n{},0.01,0.01,{D}\n{},0.02,0.01,{D}\n",
        0.2 * D,
        l - 0.7 * D,
        0.02 + 0.999 * D
    );
    let (error, message) = load_error("overlap.csv", &csv, [l, l, 4.0 * D]);
    let BedError::Overlap(o) = &error else {
        panic!("{message}")
    };
    assert_eq!(
        (o.row_a, o.row_b, o.more),
        (1, 3, bed::checks::MoreOverlaps::Counted(1)),
        "{message}"
    );
    assert!((o.overlap - 0.1).abs() < 1e-9, "{message}");
    assert!(message.contains("data rows 1 and 3"), "{message}");
    eprintln!("{message}");
}

#[test]
fn overlaps_within_the_tolerance_are_accepted() {
    // Distance d (1 − 1e-7): overlap 1e-7 d, below the 1e-6 d tolerance.
    let csv = format!(
        "x,y,z,diameter\n0.01,0.01,0.01,{D}\n{},0.01,0.01,{D}\n",
        0.01 + D * (1.0 - 1e-7)
    );
    let path = temp_file("touching.csv", csv.as_bytes());
    assert_eq!(bed::load(&path, [0.1, 0.1, 0.1], None).unwrap().len(), 2);
}

#[test]
fn a_sphere_larger_than_the_box_is_named() {
    let csv =
        format!("x,y,z,diameter\n0.01,0.01,0.01,{D}\n0.02,0.02,0.02,{D}\n0.03,0.03,0.03,0.05\n");
    let (error, message) = load_error("large.csv", &csv, [0.1, 0.1, 0.04]);
    assert!(
        matches!(
            error,
            BedError::SphereLargerThanBox {
                row: 3,
                diameter: 0.05,
                ..
            }
        ),
        "{message}"
    );
    assert!(
        message.contains("data row 3") && message.contains("0.05"),
        "{message}"
    );
}

#[test]
fn a_bed_taller_than_the_box_is_an_error() {
    let csv = format!("x,y,z,diameter\n0.01,0.01,0.0,{D}\n0.02,0.02,0.05,{D}\n");
    let (error, message) = load_error("tall.csv", &csv, [0.1, 0.1, 0.05]);
    assert!(
        matches!(
            error,
            BedError::TallerThanBox {
                row_bottom: 1,
                row_top: 2,
                ..
            }
        ),
        "{message}"
    );
}

#[test]
fn bad_values_name_row_and_line() {
    let csv = format!("x,y,z,diameter\n\n0.01,0.01,0.01,{D}\n0.02,abc,0.02,{D}\n");
    let (error, message) = load_error("bad.csv", &csv, [0.1, 0.1, 0.1]);
    assert!(
        matches!(
            error,
            BedError::BadRow {
                row: 2,
                line: Some(4),
                ..
            }
        ),
        "{message}"
    );
    assert!(message.contains("y = `abc`"), "{message}");
    let csv = "x,y,z,diameter\n0.01,0.01,0.01,-1\n";
    let (error, message) = load_error("negative.csv", csv, [0.1, 0.1, 0.1]);
    assert!(
        matches!(error, BedError::BadRow { row: 1, .. }),
        "{message}"
    );
}

#[test]
fn a_missing_diameter_column_needs_the_hint() {
    let csv = "x,y,z\n0.01,0.01,0.01\n0.03,0.03,0.01\n";
    let (error, message) = load_error("nodiameter.csv", csv, [0.1, 0.1, 0.1]);
    assert!(
        matches!(error, BedError::MissingColumn { ref column, .. } if column == "diameter"),
        "{message}"
    );
    let path = temp_file("nodiameter2.csv", csv.as_bytes());
    let bed = bed::load(&path, [0.1, 0.1, 0.1], Some(D)).unwrap();
    assert_eq!(bed.diameters, vec![D, D]);
}

#[test]
fn many_identical_rows_are_refused_without_a_pair_search_over_all_of_them() {
    // Before: 2·10⁵ identical rows put every pair in one cell, 2·10¹⁰ distance tests (the
    // fuzz harness killed `check` after minutes). A cell past its packing bound is found
    // first, and its overlapping pair named.
    let rows = 200_000;
    let mut csv = String::from("x,y,z,diameter\n");
    for _ in 0..rows {
        csv.push_str(&format!("0.01,0.01,0.01,{D}\n"));
    }
    let (error, message) = load_error("stacked.csv", &csv, [10.0 * D, 10.0 * D, 4.0 * D]);
    let BedError::Overlap(o) = &error else {
        panic!("{message}")
    };
    assert_eq!((o.row_a, o.row_b), (1, 2), "{message}");
    let bed::checks::MoreOverlaps::Crowded { spheres, fit } = o.more else {
        panic!("counted all pairs: {message}")
    };
    assert_eq!(spheres, rows, "{message}");
    assert!(fit < 200, "{message}");
    assert!(message.contains("repeated rows?"), "{message}");
}

#[test]
fn the_densest_valid_packing_is_not_taken_for_a_crowded_cell() {
    // A face-centred cubic lattice of touching spheres (φ = 0.74, denser than any random
    // bed) passes: the packing bound is a bound, not an estimate.
    let a = D * 2f64.sqrt(); // cube edge of the fcc cell whose nearest neighbours touch
    let cells = 6;
    let l = cells as f64 * a;
    let mut csv = String::from("x,y,z,diameter\n");
    for i in 0..cells {
        for j in 0..cells {
            for k in 0..cells {
                for (u, v, w) in [
                    (0.0, 0.0, 0.0),
                    (0.5, 0.5, 0.0),
                    (0.5, 0.0, 0.5),
                    (0.0, 0.5, 0.5),
                ] {
                    let x = (i as f64 + u) * a;
                    let y = (j as f64 + v) * a;
                    let z = (k as f64 + w) * a + 0.5 * D;
                    csv.push_str(&format!("{x},{y},{z},{}\n", D * (1.0 - 1e-9)));
                }
            }
        }
    }
    let path = temp_file("fcc.csv", csv.as_bytes());
    let bed = bed::load(&path, [l, l, l + D], None).unwrap();
    assert_eq!(bed.len(), 4 * cells * cells * cells);
}
