//! The study's anchor points in stock LAMMPS beside percolate: the committed results of
//! `tests/lammps/anchors/run.sh` (`tests/lammps/anchors/results.json`, docs/lammps.md), read
//! here; nothing is run when the report is written.

use std::fmt::Write as _;

use super::fmt;

/// The committed results (written by `examples/lammps_lambda.rs`).
const RESULTS: &str = include_str!("../../tests/lammps/anchors/results.json");

/// The agreement asked of each point, in combined standard errors, fixed before the runs: the
/// two codes start from the same bed and release points but round differently, and the
/// rounding grows until each fine's path is another realisation (docs/lammps.md), so the two
/// d_l/λ are statistically comparable, not bitwise; for two independent estimates of the same
/// value |Δ| exceeds 2 combined SE with probability ≈ 5 %.
pub(super) const TOLERANCE_SE: f64 = 2.0;

/// One code's numbers at one point.
struct Fit {
    inv: f64,
    err: f64,
    counts: [u64; 4],
}

fn fit(v: &serde_json::Value) -> Fit {
    let n = |k: &str| v[k].as_u64().unwrap_or(0);
    Fit {
        inv: v["inv_lambda"].as_f64().unwrap_or(f64::NAN),
        err: v["inv_lambda_err"].as_f64().unwrap_or(f64::NAN),
        counts: [n("trapped"), n("exited"), n("free"), n("trapped_below")],
    }
}

/// Writes the section from the committed results.
pub(super) fn section(md: &mut String) {
    write_section(md, RESULTS);
}

/// The section from a results text (the committed one, or a test's).
fn write_section(md: &mut String, results: &str) {
    md.push_str(
        "## The anchor points in stock LAMMPS\n\n\
         The study's five anchor points were exported with `percolate export lammps` \
         (docs/lammps.md) and run in stock LAMMPS 22Jul2025 (one MPI rank), and in percolate \
         with the same scheme (`integrator = standard`, LAMMPS's velocity Verlet), the same bed \
         (16 × 16 × 32 d_l, seed 2026), the same release points and 1500 fines per point for \
         200 t_g (`tests/lammps/anchors/lammps-anchors.scn`: constant rolling coefficients and \
         LAMMPS's twisting spring, which stock LAMMPS needs, and fewer fines and a shorter run \
         than the study's for LAMMPS's cost). LAMMPS integrates every fine to the end; its \
         final dump is classified as trapped (touching the bed and within 0.01 d_f over the \
         last t_g), exited or free, and both codes' fines go through the same censored maximum \
         likelihood (§11.2). Rounding makes the two runs diverge after a few collisions, so they \
         are two realisations of one scene: the requirement, fixed before the runs, is \
         |Δ| ≤ 2 combined SE, Δ = d_l/λ(LAMMPS) − d_l/λ(percolate), combined SE = \
         √(SE_L² + SE_p²). The runs share bed and release points, so their difference is, if \
         anything, smaller than that of independent ones. Deck and bed data file hashes \
         (blake3, first 12 hex digits) identify what LAMMPS ran \
         (`tests/lammps/anchors/run.sh` reproduces them).\n\n",
    );
    let json: serde_json::Value = match serde_json::from_str(results) {
        Ok(v) => v,
        Err(e) => {
            let _ = writeln!(md, "The committed LAMMPS results cannot be read: {e}.\n");
            return;
        }
    };
    let points = json["points"].as_array().cloned().unwrap_or_default();
    if points.is_empty() {
        md.push_str("No LAMMPS results are committed yet.\n\n");
        return;
    }
    md.push_str(
        "| point | trapped / exited / free, n (LAMMPS) | d_l/λ LAMMPS ± SE | trapped / exited / free, n (percolate) | d_l/λ percolate ± SE | Δ/SE | within 2 SE | LAMMPS run, s (wall / CPU) | deck | bed data |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut within = 0;
    for p in &points {
        let (l, o) = (fit(&p["lammps"]), fit(&p["percolate"]));
        let ratio = (l.inv - o.inv) / (l.err.powi(2) + o.err.powi(2)).sqrt();
        let ok = ratio.abs() <= TOLERANCE_SE;
        within += usize::from(ok);
        let label = ["Bo", "mu"]
            .iter()
            .map(|k| {
                let name = if *k == "mu" { "μ" } else { k };
                format!("{name} {}", p["swept"][k].as_str().unwrap_or("?"))
            })
            .collect::<Vec<_>>()
            .join(", ");
        let counts = |f: &Fit| {
            format!(
                "{} / {} / {}, {}",
                f.counts[0], f.counts[1], f.counts[2], f.counts[3]
            )
        };
        let short = |k: &str| {
            p[k].as_str()
                .map_or("—".to_string(), |h| h[..12.min(h.len())].to_string())
        };
        let time = format!(
            "{} / {}",
            fmt(p["lammps"]["loop_wall_s"].as_f64().unwrap_or(f64::NAN)),
            fmt(p["lammps"]["cpu_s"].as_f64().unwrap_or(f64::NAN))
        );
        let _ = writeln!(
            md,
            "| {label} | {} | {} ± {} | {} | {} ± {} | {} | {} | {} | `{}` | `{}` |",
            counts(&l),
            fmt(l.inv),
            fmt(l.err),
            counts(&o),
            fmt(o.inv),
            fmt(o.err),
            fmt(ratio),
            if ok { "yes" } else { "**no**" },
            time,
            short("deck_blake3"),
            short("bed_data_blake3"),
        );
    }
    let _ = writeln!(
        md,
        "\n{within} of the {} points agree within {TOLERANCE_SE} combined SE{}.\n",
        points.len(),
        if points.len() < 5 {
            format!(
                "; {} of the five anchor points have no LAMMPS result committed",
                5 - points.len()
            )
        } else {
            String::new()
        }
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO: &str = r#"{"points": [
      {"point": 0, "swept": {"Bo": "24.0", "mu": "0.01"}, "deck_blake3": "0123456789abcdef", "bed_data_blake3": "fedcba9876543210",
       "lammps": {"trapped": 1400, "exited": 90, "free": 10, "trapped_below": 1000, "inv_lambda": 0.20, "inv_lambda_err": 0.006, "loop_wall_s": 900.0, "cpu_s": 400.0},
       "percolate": {"trapped": 1401, "exited": 89, "free": 10, "trapped_below": 1010, "inv_lambda": 0.21, "inv_lambda_err": 0.008}},
      {"point": 1, "swept": {"Bo": "8.0", "mu": "0.1"}, "deck_blake3": "aa", "bed_data_blake3": "bb",
       "lammps": {"trapped": 1, "exited": 1, "free": 0, "trapped_below": 1, "inv_lambda": 0.10, "inv_lambda_err": 0.003, "loop_wall_s": 2.0, "cpu_s": null},
       "percolate": {"trapped": 1, "exited": 1, "free": 0, "trapped_below": 1, "inv_lambda": 0.20, "inv_lambda_err": 0.004}}
    ]}"#;

    #[test]
    fn each_point_is_judged_in_combined_standard_errors() {
        let mut md = String::new();
        write_section(&mut md, TWO);
        // Δ = −0.01 over √(0.006² + 0.008²) = 0.01: −1 SE; Δ = −0.1 over 0.005: −20 SE.
        assert!(
            md.contains("| Bo 24.0, μ 0.01 | 1400 / 90 / 10, 1000 | 0.2 ± 0.006 | 1401 / 89 / 10, 1010 | 0.21 ± 0.008 | −1 | yes | 900 / 400 | `0123456789ab` | `fedcba987654` |"),
            "{md}"
        );
        assert!(md.contains("| −20 | **no** | 2 / — |"), "{md}");
        assert!(
            md.contains("1 of the 2 points agree within 2 combined SE; 3 of the five anchor points have no LAMMPS result committed."),
            "{md}"
        );
    }

    #[test]
    fn the_committed_results_render() {
        let mut md = String::new();
        section(&mut md);
        // Shown with `--nocapture`: the section as the report prints it.
        println!("{md}");
        assert!(
            md.starts_with("## The anchor points in stock LAMMPS"),
            "{md}"
        );
        assert!(!md.contains("cannot be read"), "{md}");
        assert!(!md.contains("No LAMMPS results"), "{md}");
        assert!(
            md.contains("of the 5 points agree within 2 combined SE."),
            "{md}"
        );
    }
}
