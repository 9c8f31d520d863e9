//! The bench's outputs: `bench.parquet` (one row per setting), `scaling.parquet`, the
//! speed-against-error figures and `report.md` (template `bench.md.j2`).

use super::kernel::HEAD_ON_PHASES;
use super::pareto::{self, PARETO_FIGURE};
use super::schemes::{CaseRow, SchemeBench, THRESHOLD_PHASES, THRESHOLD_RESOLUTION};
use super::{
    BenchResult, E_EFF_TOLERANCE, SIGMA_FACTOR, kernel::ELASTIC_BOUNCES, kernel::IMPACT_SPEEDS_VG,
    kernel::START_PHASES,
};
use crate::report::{Figure, Marker, Series, Style, render, write_atomic, write_figure};
use crate::scene::{Experiment, Integrator};
use crate::tables::{Table, write_parquet};
use serde_json::json;
use std::path::{Path, PathBuf};

/// File name of the d_l/λ speed-against-error figure.
pub const LAMBDA_FIGURE: &str = "speed_vs_error.svg";
/// File name of the e_eff speed-against-error figure.
pub const E_EFF_FIGURE: &str = "speed_vs_e_eff_error.svg";

fn integrator_name(i: Integrator) -> &'static str {
    match i {
        Integrator::Synchronized => "synchronized",
        Integrator::Standard => "standard",
        Integrator::Adaptive { .. } => "adaptive",
    }
}

/// One row per setting; NaN where a run failed.
pub fn settings_table(r: &BenchResult) -> Table {
    let ok = |f: &dyn Fn(&super::RunNumbers) -> f64| -> Vec<f64> {
        r.results
            .iter()
            .map(|s| s.run.as_ref().map_or(f64::NAN, f))
            .collect()
    };
    let count = |f: &dyn Fn(&super::RunNumbers) -> u64| -> Vec<u64> {
        r.results
            .iter()
            .map(|s| s.run.as_ref().map_or(0, f))
            .collect()
    };
    let errors: Vec<_> = (0..r.results.len()).map(|i| r.errors(i)).collect();
    let fines = |n: &super::RunNumbers| n.trap.fines.max(1) as f64;
    Table::new()
        .string(
            "setting",
            r.results.iter().map(|s| s.setting.label.clone()).collect(),
        )
        .f64("dt_tc", r.results.iter().map(|s| s.setting.dt_tc).collect())
        .opt_f64(
            "tolerance",
            r.results
                .iter()
                .map(|s| match s.setting.integrator {
                    Integrator::Adaptive { tolerance } => Some(tolerance),
                    _ => None,
                })
                .collect(),
        )
        .f64(
            "dt_s",
            r.results
                .iter()
                .map(|s| s.setting.dt_tc * r.scene.scales.t_c)
                .collect(),
        )
        .bool(
            "exact_free_flight",
            r.results
                .iter()
                .map(|s| s.setting.exact_free_flight)
                .collect(),
        )
        .string(
            "integrator",
            r.results
                .iter()
                .map(|s| integrator_name(s.setting.integrator).to_string())
                .collect(),
        )
        .string(
            "status",
            r.results
                .iter()
                .map(|s| match &s.run {
                    Ok(_) => "ok".to_string(),
                    Err(e) => e.clone(),
                })
                .collect(),
        )
        .f64("wall_s", ok(&|n| n.stats.wall_seconds))
        .f64("cpu_s", ok(&|n| n.cpu_seconds))
        .f64(
            "cpu_vs_baseline",
            (0..r.results.len()).map(|i| cpu_ratio(r, i)).collect(),
        )
        .u64("contact_steps", count(&|n| n.stats.contact_steps))
        .u64("free_flight_jumps", count(&|n| n.stats.free_flight_jumps))
        .u64("steps_skipped", count(&|n| n.stats.steps_skipped))
        .u64(
            "steps_taken",
            count(&|n| n.stats.contact_steps + n.stats.steps_skipped),
        )
        .f64(
            "fine_steps_per_s",
            ok(&|n| (n.stats.contact_steps + n.stats.steps_skipped) as f64 / n.stats.wall_seconds),
        )
        .f64(
            "contact_steps_per_s",
            ok(&|n| n.stats.contact_steps as f64 / n.stats.wall_seconds),
        )
        .f64(
            "wall_per_fine_ms",
            ok(&|n| 1e3 * n.stats.wall_seconds / fines(n)),
        )
        .u64("fines", count(&|n| n.trap.fines as u64))
        .u64("trapped", count(&|n| n.trap.trapped as u64))
        .u64("exited", count(&|n| n.trap.exited as u64))
        .u64("free", count(&|n| n.trap.free as u64))
        .f64("trapped_share", ok(&|n| n.trap.trapped_share))
        .f64("trapped_share_se", ok(&|n| n.trap.trapped_share_se))
        .f64(
            "trapped_share_error",
            errors.iter().map(|e| e.trapped_share).collect(),
        )
        .f64(
            "trapped_share_error_paired_se",
            r.results
                .iter()
                .map(|s| s.paired.trapped_share_se)
                .collect(),
        )
        .f64("dl_over_lambda", ok(&|n| n.trap.dl_over_lambda))
        .f64("dl_over_lambda_se", ok(&|n| n.trap.dl_over_lambda_se))
        .f64(
            "dl_over_lambda_error",
            errors.iter().map(|e| e.dl_over_lambda).collect(),
        )
        .f64(
            "dl_over_lambda_error_paired_se",
            r.results
                .iter()
                .map(|s| s.paired.dl_over_lambda_se)
                .collect(),
        )
        .f64(
            "e_eff_error",
            r.results
                .iter()
                .map(|s| s.impact.mean_phase_error)
                .collect(),
        )
        .f64(
            "e_eff_error_worst_phase",
            r.results
                .iter()
                .map(|s| s.impact.worst_phase_error)
                .collect(),
        )
        .f64(
            "elastic_energy_drift_rel",
            r.results.iter().map(|s| s.energy_drift).collect(),
        )
        .bool(
            "recommended",
            (0..r.results.len())
                .map(|i| r.recommended == Some(i) || r.recommended_tolerance == Some(i))
                .collect(),
        )
}

/// One row per scaling measurement.
pub fn scaling_table(r: &BenchResult) -> Table {
    let s = &r.scaling;
    Table::new()
        .string("varied", s.iter().map(|x| x.varied.clone()).collect())
        .u64("fines", s.iter().map(|x| x.fines as u64).collect())
        .u64(
            "bed_spheres",
            s.iter().map(|x| x.bed_spheres as u64).collect(),
        )
        .f64("bed_height_dl", s.iter().map(|x| x.bed_height_dl).collect())
        .f64("wall_s", s.iter().map(|x| x.wall_s).collect())
        .f64("wall_ratio", s.iter().map(|x| x.wall_ratio).collect())
        .f64("size_ratio", s.iter().map(|x| x.size_ratio).collect())
}

fn cpu(r: &BenchResult, i: usize) -> f64 {
    r.results[i]
        .run
        .as_ref()
        .map_or(f64::NAN, |n| n.cpu_seconds)
}

/// CPU time of setting `i` over the baseline's (the study's scheme at [`super::DEFAULT_DT_TC`]),
/// both measured in this run.
fn cpu_ratio(r: &BenchResult, i: usize) -> f64 {
    cpu(r, i) / cpu(r, r.baseline)
}

/// Speed against error: one labelled point per setting, log–log. The reference setting's own
/// d_l/λ error is 0 and is not drawn on the log axis.
pub fn figures(r: &BenchResult) -> Vec<(String, Figure)> {
    let finest = &r.results[r.finest].setting.label;
    let per_setting = |y: &dyn Fn(usize) -> f64| -> Vec<Series> {
        // A failed run has no CPU time, the finest no error: neither has a point to draw.
        (0..r.results.len())
            .filter(|&i| cpu(r, i) > 0.0 && y(i) > 0.0)
            .map(|i| {
                Series::new(
                    r.results[i].setting.label.clone(),
                    vec![(cpu(r, i), y(i))],
                    Style::Points,
                )
            })
            .collect()
    };
    let mut lambda = Figure {
        title: "Speed against error: d_l/λ".into(),
        x_label: "CPU time of the percolation run, user + sys (s)".into(),
        y_label: format!("|d_l/λ − d_l/λ({finest})|"),
        log_x: true,
        log_y: true,
        series: per_setting(&|i| r.errors(i).dl_over_lambda.abs()),
        ..Figure::default()
    };
    if let Ok(f) = &r.results[r.finest].run {
        lambda.markers.push(Marker::horizontal(
            SIGMA_FACTOR * f.trap.dl_over_lambda_se,
            format!("{SIGMA_FACTOR} SE of {finest}"),
        ));
    }
    let e_eff = Figure {
        title: "Speed against error: e_eff of head-on impacts".into(),
        x_label: "CPU time of the percolation run, user + sys (s)".into(),
        y_label: "max over v0 |⟨e_eff⟩ − e_eff(1-D reference)|".into(),
        log_x: true,
        log_y: true,
        series: per_setting(&|i| r.results[i].impact.mean_phase_error),
        markers: vec![Marker::horizontal(E_EFF_TOLERANCE, "tolerance")],
        ..Figure::default()
    };
    vec![
        (LAMBDA_FIGURE.to_string(), lambda),
        (E_EFF_FIGURE.to_string(), e_eff),
    ]
}

/// The MiniJinja context of `bench.md.j2` (NaN becomes `none`, printed as —).
pub fn context(r: &BenchResult, bench_seconds: f64) -> serde_json::Value {
    let scene = &r.scene;
    let (count, until, dt) = match scene.experiment {
        Experiment::Percolation {
            count, until, dt, ..
        } => (count, until, dt),
        _ => (0, f64::NAN, f64::NAN),
    };
    let rows: Vec<serde_json::Value> = r
        .results
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let e = r.errors(i);
            let run = s.run.as_ref().ok();
            let num = |f: &dyn Fn(&super::RunNumbers) -> f64| run.map_or(f64::NAN, f);
            json!({
                "label": s.setting.label,
                "status": match &s.run { Ok(_) => "ok".to_string(), Err(e) => e.clone() },
                "wall_s": num(&|n| n.stats.wall_seconds),
                "cpu_s": num(&|n| n.cpu_seconds),
                "cpu_vs_baseline": cpu_ratio(r, i),
                "dl_over_lambda_paired_se": s.paired.dl_over_lambda_se,
                "trapped_share_paired_se": s.paired.trapped_share_se,
                "adaptive": matches!(s.setting.integrator, Integrator::Adaptive { .. }),
                "steps_taken": run.map(|n| n.stats.contact_steps + n.stats.steps_skipped),
                "contact_steps": run.map(|n| n.stats.contact_steps),
                "fine_steps_per_s": num(&|n| (n.stats.contact_steps + n.stats.steps_skipped) as f64 / n.stats.wall_seconds),
                "wall_per_fine_ms": num(&|n| 1e3 * n.stats.wall_seconds / n.trap.fines.max(1) as f64),
                "dl_over_lambda": num(&|n| n.trap.dl_over_lambda),
                "dl_over_lambda_se": num(&|n| n.trap.dl_over_lambda_se),
                "dl_over_lambda_error": e.dl_over_lambda,
                "trapped_share": num(&|n| n.trap.trapped_share),
                "trapped_share_se": num(&|n| n.trap.trapped_share_se),
                "trapped_share_error": e.trapped_share,
                "e_eff_error": s.impact.mean_phase_error,
                "e_eff_error_worst_phase": s.impact.worst_phase_error,
                "energy_drift": s.energy_drift,
                "acceptable": super::acceptable(r, i),
                "recommended": r.recommended == Some(i) || r.recommended_tolerance == Some(i),
                "e_kernel": s.impact.rows.iter().map(|row| row.e_kernel_mean).collect::<Vec<_>>(),
            })
        })
        .collect();
    let reference: Vec<f64> = r.results[0]
        .impact
        .rows
        .iter()
        .map(|row| row.e_reference)
        .collect();
    let recommended = r.recommended.map(|i| {
        let mut row = rows[i].clone();
        let speedup = cpu(r, r.finest) / cpu(r, i);
        row["speedup_vs_finest"] = json!(speedup);
        row
    });
    let recommended_tolerance = r.recommended_tolerance.map(|i| {
        let mut row = rows[i].clone();
        let default = r.results.iter().position(|s| {
            s.setting.integrator
                == Integrator::Adaptive {
                    tolerance: Integrator::DEFAULT_TOLERANCE,
                }
        });
        row["cpu_vs_default"] = json!(default.map_or(f64::NAN, |d| cpu(r, i) / cpu(r, d)));
        row
    });
    let finest = r.results[r.finest].run.as_ref().ok();
    json!({
        "name": r.name,
        "source": r.source,
        "threads": r.threads,
        "seed": scene.seed,
        "count": count,
        "until_tg": until / scene.scales.t_g,
        "scene_dt_tc": dt / scene.scales.t_c,
        "t_c_s": scene.scales.t_c,
        "bed_spheres": r.bed_spheres,
        "bed_height_dl": r.bed_height_dl,
        "bed_box_dl": scene.bed.as_ref().map(|b| match b {
            crate::scene::BedSpec::Generate { box_size, .. }
            | crate::scene::BedSpec::File { box_size, .. } => box_size.map(|l| l / scene.scales.d_l),
        }),
        "bed_seconds": r.bed_seconds,
        "bench_seconds": bench_seconds,
        "finest": r.results[r.finest].setting.label,
        "finest_dl_over_lambda_se": finest.map_or(f64::NAN, |f| f.trap.dl_over_lambda_se),
        "finest_trapped_share_se": finest.map_or(f64::NAN, |f| f.trap.trapped_share_se),
        "baseline": r.results[r.baseline].setting.label,
        "rows": rows,
        "recommended": recommended,
        "recommended_tolerance": recommended_tolerance,
        "sigma_factor": SIGMA_FACTOR,
        "e_eff_tolerance": E_EFF_TOLERANCE,
        "speeds_vg": IMPACT_SPEEDS_VG,
        "phases": START_PHASES,
        "e_reference": reference,
        "bounces": ELASTIC_BOUNCES,
        "scaling": r.scaling,
        "figures": [
            {"title": "Speed against error: d_l/λ", "file": LAMBDA_FIGURE},
            {"title": "Speed against error: e_eff", "file": E_EFF_FIGURE},
        ],
    })
}

/// Write every output into `out_dir` (created if missing), atomically; returns the paths.
pub fn write(r: &BenchResult, out_dir: &Path, bench_seconds: f64) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let mut paths = Vec::new();
    let bench = out_dir.join("bench.parquet");
    write_parquet(&settings_table(r), &bench).map_err(|e| e.to_string())?;
    paths.push(bench);
    let scaling = out_dir.join("scaling.parquet");
    write_parquet(&scaling_table(r), &scaling).map_err(|e| e.to_string())?;
    paths.push(scaling);
    for (file, figure) in figures(r) {
        let path = out_dir.join(file);
        write_figure(&figure, &path).map_err(|e| e.to_string())?;
        paths.push(path);
    }
    let text = render("bench.md.j2", context(r, bench_seconds)).map_err(|e| e.to_string())?;
    let report = out_dir.join("report.md");
    write_atomic(&report, text.as_bytes()).map_err(|e| format!("{}: {e}", report.display()))?;
    paths.push(report);
    Ok(paths)
}

/// File names of the scheme table (same rows, two formats).
pub const SCHEMES_PARQUET: &str = "schemes.parquet";
pub const SCHEMES_CSV: &str = "schemes.csv";

/// One row per (setting, case) of the scheme table ([`super::schemes`]).
pub fn schemes_table(b: &SchemeBench) -> Table {
    let rows = &b.rows;
    let setting = |r: &CaseRow| &b.settings[r.setting];
    Table::new()
        .string(
            "scheme",
            rows.iter()
                .map(|r| setting(r).scheme().to_string())
                .collect(),
        )
        .string("setting", rows.iter().map(|r| setting(r).label()).collect())
        .f64("dt_tc", rows.iter().map(|r| setting(r).dt_tc).collect())
        .opt_f64(
            "tolerance",
            rows.iter().map(|r| setting(r).tolerance()).collect(),
        )
        .string("case", rows.iter().map(|r| b.cases[r.case].key()).collect())
        .f64("value", rows.iter().map(|r| r.value).collect())
        .f64("reference", rows.iter().map(|r| r.reference).collect())
        .f64("error", rows.iter().map(|r| r.error).collect())
        .f64("worst_error", rows.iter().map(|r| r.worst_error).collect())
        .u64("contacts", rows.iter().map(|r| r.contacts).collect())
        .u64(
            "force_evaluations",
            rows.iter().map(|r| r.force_evaluations).collect(),
        )
        .f64(
            "evaluations_per_contact",
            rows.iter().map(|r| r.evaluations_per_contact()).collect(),
        )
        .f64(
            "wall_per_contact_us",
            rows.iter().map(|r| 1e6 * r.wall_per_contact_s()).collect(),
        )
        .f64(
            "speed_vs_synchronized_0_1",
            rows.iter()
                .map(|r| b.speed_ratio(r.setting, r.case))
                .collect(),
        )
        .u64(
            "repetitions",
            rows.iter().map(|r| u64::from(r.repetitions)).collect(),
        )
}

/// The same table as CSV (RFC 4180; floats in Rust's shortest round-trip form).
pub fn schemes_csv(b: &SchemeBench) -> String {
    let mut out = String::from(
        "scheme,setting,dt_tc,tolerance,case,value,reference,error,worst_error,contacts,\
         force_evaluations,evaluations_per_contact,wall_per_contact_us,speed_vs_synchronized_0_1\n",
    );
    for r in &b.rows {
        let s = &b.settings[r.setting];
        out.push_str(&format!(
            "{},\"{}\",{},{},\"{}\",{},{},{},{},{},{},{},{},{}\n",
            s.scheme(),
            s.label(),
            s.dt_tc,
            s.tolerance().map_or(String::new(), |t| t.to_string()),
            b.cases[r.case].key(),
            r.value,
            r.reference,
            r.error,
            r.worst_error,
            r.contacts,
            r.force_evaluations,
            r.evaluations_per_contact(),
            1e6 * r.wall_per_contact_s(),
            b.speed_ratio(r.setting, r.case),
        ));
    }
    out
}

/// A number for a Markdown cell: three significant digits, scientific when small or large.
fn sig(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-2..1e4).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.2e}")
    }
}

/// The Markdown section of the scheme table.
pub fn schemes_markdown(b: &SchemeBench) -> String {
    let mut m = String::new();
    let header = |m: &mut String, first: &str| {
        m.push_str(&format!("| {first} |"));
        for c in &b.cases {
            m.push_str(&format!(" {} |", c.title()));
        }
        m.push_str("\n| :--- |");
        for _ in &b.cases {
            m.push_str(" ---: |");
        }
        m.push('\n');
    };
    m.push_str("\n## The schemes side by side on the hard cases\n\n");
    m.push_str(&format!(
        "Error against the exact 1-D normal-collision solution with gravity during the contact \
         (for DMT the 1-D equation at Bo + 1), single fine on one fixed sphere, head-on drops \
         averaged over {} contact-onset phases (the sticking threshold over {} phases, by \
         bisection to {:e} v_cr). e_eff errors are ⟨e_eff⟩ − e_ref (signed); the threshold \
         error is ⟨v_stick⟩/v_cr − 1; the drift is the relative energy change after {} elastic \
         bounces (exact: 0); the scatter is max − min of e_eff over the phases (exact: 0). \
         Figure: [`{PARETO_FIGURE}`]({PARETO_FIGURE}); every number below is in \
         `{SCHEMES_PARQUET}` and `{SCHEMES_CSV}`. The table took {:.1} s.\n\n",
        HEAD_ON_PHASES, THRESHOLD_PHASES, THRESHOLD_RESOLUTION, ELASTIC_BOUNCES, b.wall_s
    ));
    m.push_str("### Error\n\n");
    header(&mut m, "setting");
    for (s, setting) in b.settings.iter().enumerate() {
        m.push_str(&format!("| {} |", setting.label()));
        for c in 0..b.cases.len() {
            m.push_str(&format!(" {} |", sig(b.row(s, c).error)));
        }
        m.push('\n');
    }
    m.push_str("| reference |");
    for c in 0..b.cases.len() {
        m.push_str(&format!(" {} |", sig(b.row(0, c).reference)));
    }
    m.push_str(
        "\n\n(The reference row: e_eff of the 1-D solution; v_cr in m/s for the threshold; \
         0 for drift and scatter.) Largest single-phase |error|:\n\n",
    );
    header(&mut m, "setting");
    for (s, setting) in b.settings.iter().enumerate() {
        m.push_str(&format!("| {} |", setting.label()));
        for c in 0..b.cases.len() {
            m.push_str(&format!(" {} |", sig(b.row(s, c).worst_error)));
        }
        m.push('\n');
    }
    m.push_str("\n### Order in Δt of the fixed-step schemes (0.1 → 0.05 t_c)\n\n");
    header(&mut m, "scheme");
    for integrator in [Integrator::Synchronized, Integrator::Standard] {
        m.push_str(&format!("| {} |", integrator_name(integrator)));
        for c in 0..b.cases.len() {
            m.push_str(&format!(
                " {} |",
                b.order_in_dt(integrator, c).map_or("—".into(), sig)
            ));
        }
        m.push('\n');
    }
    m.push_str(
        "\n### Cost per contact: force evaluations · wall time (µs) · speed against \
         synchronized Δt = 0.1 t_c\n\n",
    );
    m.push_str(
        "Force evaluations are one per step for the fixed-step schemes and one per sub-step \
         (or free-flight segment) for the adaptive one, counted over the steps that see the \
         contact; for the threshold a contact is one drop of the bisection (stuck drops rest \
         200 t_c). Wall times are of this run on this (shared) machine, each case timed in \
         5 blocks over at least 50 ms, the fastest block counting (load only slows a block); \
         the elastic case's wall time is mostly the 2 t_g free flights between bounces. The \
         speed ratio is the baseline's wall per contact over the \
         setting's, measured in the same run (> 1 is faster).\n\n",
    );
    m.push_str("| setting |");
    for c in &b.cases {
        m.push_str(&format!(" {} |", c.title()));
    }
    m.push_str(" all cases, speed |\n| :--- |");
    for _ in &b.cases {
        m.push_str(" ---: |");
    }
    m.push_str(" ---: |\n");
    for (s, setting) in b.settings.iter().enumerate() {
        m.push_str(&format!("| {} |", setting.label()));
        for c in 0..b.cases.len() {
            let r = b.row(s, c);
            m.push_str(&format!(
                " {} · {} · {}× |",
                sig(r.evaluations_per_contact()),
                sig(1e6 * r.wall_per_contact_s()),
                sig(b.speed_ratio(s, c))
            ));
        }
        m.push_str(&format!(" {}× |\n", sig(b.overall_speed_ratio(s))));
    }
    m
}

/// Write the scheme table (Parquet, CSV) and its figure into `out_dir`; returns the paths.
pub fn write_schemes(b: &SchemeBench, out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let parquet = out_dir.join(SCHEMES_PARQUET);
    write_parquet(&schemes_table(b), &parquet).map_err(|e| e.to_string())?;
    let csv = out_dir.join(SCHEMES_CSV);
    write_atomic(&csv, schemes_csv(b).as_bytes()).map_err(|e| format!("{}: {e}", csv.display()))?;
    let figure = out_dir.join(PARETO_FIGURE);
    write_atomic(&figure, pareto::render(b)?.as_bytes())
        .map_err(|e| format!("{}: {e}", figure.display()))?;
    Ok(vec![parquet, csv, figure])
}
