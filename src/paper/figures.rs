//! The study's 20 figures (docs/physics.md §15), each drawn from its scenario's published tables
//! with the report's plotting API ([`crate::report::plot`]), with its caption and a
//! sentence on what it shows (numbers computed here, from the same tables).

// Points are indexed across parallel summary columns; iterators over one of them would hide that.
#![allow(clippy::needless_range_loop)]

use std::fmt::Write as _;

use super::out::Out;
use super::{Data, Run, fmt, label, ls_lambda, numeric};
use crate::report::plot::{self, ErrorBars, Figure, MapCurve, Marker, Series, Style};
use crate::tables::Table;

/// (x, y, SE of y) along one curve.
type Curve = Vec<(f64, f64, f64)>;
/// Curves keyed by the value of the grouping variable.
type Groups = Vec<(f64, Curve)>;

/// Points of `run` grouped by column `group` (in order of first appearance), each group
/// holding (x, y, SE of y) from columns `x`, `y`, `err` (err may be absent: NaN).
pub(super) fn grouped(run: &Run, group: &str, x: &str, y: &str, err: &str) -> Groups {
    let (g, xs, ys, es) = (run.col(group), run.col(x), run.col(y), run.col(err));
    let mut out: Groups = Vec::new();
    for p in 0..g.len() {
        let entry = match out.iter_mut().position(|(v, _)| *v == g[p]) {
            Some(i) => &mut out[i].1,
            None => {
                out.push((g[p], Vec::new()));
                &mut out.last_mut().unwrap().1
            }
        };
        entry.push((xs[p], ys[p], es[p]));
    }
    for (_, pts) in &mut out {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// Adds the groups as series (with error bars where the SE is finite).
pub(super) fn add_groups(
    fig: &mut Figure,
    groups: &[(f64, Curve)],
    name: &str,
    style: Style,
    suffix: &str,
    colour_offset: usize,
) {
    for (i, (v, pts)) in groups.iter().enumerate() {
        let keep: Vec<&(f64, f64, f64)> = pts.iter().filter(|p| p.1.is_finite()).collect();
        let mut s = Series::new(
            format!("{name} = {}{suffix}", fmt(*v)),
            keep.iter().map(|p| (p.0, p.1)).collect(),
            style,
        );
        s.colour = Some(i + colour_offset);
        fig.series.push(s);
        if keep.iter().any(|p| p.2.is_finite()) {
            fig.error_bars.push(ErrorBars {
                series: fig.series.len() - 1,
                errors: keep.iter().map(|p| p.2).collect(),
            });
        }
    }
}

pub(super) fn base(title: &str, x: &str, y: &str) -> Figure {
    Figure {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        ..Figure::default()
    }
}

/// The study's figures 1–20, in its order and with its numbers.
pub(super) fn write_all(data: &Data, out: &mut Out) -> Result<(), String> {
    out.md.push_str("## Figures\n\n");
    type Draw = fn(&Data, &mut Out) -> Result<bool, String>;
    let all: [(u32, Draw); 20] = [
        (1, fig01),
        (2, fig02),
        (3, fig03),
        (4, fig04),
        (5, fig05),
        (6, fig06),
        (7, fig07),
        (8, fig08),
        (9, fig09),
        (10, fig10),
        (11, fig11),
        (12, fig12),
        (13, fig13),
        (14, fig14),
        (15, fig15),
        (16, fig16),
        (17, fig17),
        (18, fig18),
        (19, fig19),
        (20, fig20),
    ];
    for (n, draw) in all {
        if !draw(data, out)? {
            out.missing(n);
        }
    }
    Ok(())
}

/// The study's Fig. 1, the geometry: the bed every percolation figure shares, drawn by the
/// bed stage of figure 8's scenario (its side and top views), with its measured numbers.
fn fig01(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(8, false) else {
        return Ok(false);
    };
    let rel = run.dir.strip_prefix(out.root).unwrap_or(&run.dir);
    let views: Vec<String> = ["bed_side.svg", "bed_top.svg"]
        .iter()
        .filter(|f| run.dir.join(f).exists())
        .map(|f| format!("![{f}]({}/{f})", rel.display()))
        .collect();
    if views.is_empty() {
        return Ok(false);
    }
    let (n, phi) = (
        run.col("bed_spheres"),
        run.col("bed_solid_fraction_interior"),
    );
    out.heading(
        1,
        "The geometry: the bed of every percolation figure, side and top views (fines are \
         released just above it).",
    );
    out.text(&format!(
        "{} spheres of d_l = 4 mm in a 16 × 16 × 32 d_l box, periodic in x and y, solid \
         fraction {} in the interior.\n\n{}",
        n.first().map_or("—".into(), |&x| format!("{x}")),
        phi.first().map_or("—".into(), |&x| fmt(x)),
        views.join("\n\n")
    ));
    Ok(true)
}

fn fig02(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(2, false) else {
        return Ok(false);
    };
    let Some(t) = run.table("force_curve.parquet") else {
        return Ok(false);
    };
    let (point, x, f) = (
        numeric(&t, "point").unwrap_or_default(),
        numeric(&t, "overlap_df").unwrap_or_default(),
        numeric(&t, "force_over_weight").unwrap_or_default(),
    );
    let branch = match t.column("branch").map(|c| &c.data) {
        Some(crate::tables::ColumnData::Str(v)) => v.clone(),
        _ => vec![String::new(); point.len()],
    };
    let laws = run.strs("law");
    // Each law's exact ends (DMT's jump at δ = 0⁺, JKR's separation at −δ_c), which fall
    // between the samples, and its pull-off force in m_f g.
    type Ends = (Vec<crate::physics::collision::ForceSample>, f64, f64, f64);
    let ends: Vec<Ends> = (0..laws.len())
        .map(|p| {
            let scene = &run.scenario.points[p];
            let (ends, pull_off) = crate::physics::collision::force_law_ends(scene);
            let weight = scene.fine.mass() * scene.scales.g;
            (ends, pull_off / weight, scene.scales.d_f, weight)
        })
        .collect();
    let curve = |p: usize, b: &str| {
        let mut pts: Vec<(f64, f64)> = (0..point.len())
            .filter(|&k| point[k] as usize == p && branch[k] == b)
            .map(|k| (x[k], f[k]))
            .collect();
        for e in ends[p].0.iter().filter(|e| e.branch == b) {
            let at = e.overlap / ends[p].2;
            let k = pts.partition_point(|q| q.0 <= at);
            pts.insert(k, (at, e.force / ends[p].3));
        }
        pts
    };
    let tension = ends.iter().map(|e| e.1).fold(0.0f64, f64::max);
    // The zoom: where the laws differ, up to the overlap at which the force reaches 4× the
    // largest pull-off, from a little before JKR's separation.
    let zoom_end = (0..point.len())
        .filter(|&k| f[k] <= 4.0 * tension.max(1.0))
        .map(|k| x[k])
        .fold(f64::NEG_INFINITY, f64::max);
    let zoom_start = ends
        .iter()
        .flat_map(|e| e.0.iter().map(move |s| s.overlap / e.2))
        .fold(0.0f64, f64::min)
        * 3.0;
    let zoom_start = zoom_start.min(-0.1 * zoom_end.max(0.0));
    let mut figs = Vec::new();
    for (title, lo, hi) in [
        (
            "Normal force against overlap, σ = 0.003 J/m²",
            f64::NEG_INFINITY,
            f64::INFINITY,
        ),
        (
            "The same near contact (cohesive range)",
            zoom_start,
            zoom_end,
        ),
    ] {
        let mut fig = base(title, "overlap δ / d_f", "F_n / m_f g");
        for (p, law) in laws.iter().enumerate() {
            for (b, style) in [("loading", Style::Line), ("unloading", Style::Dashed)] {
                let pts: Vec<(f64, f64)> = curve(p, b)
                    .into_iter()
                    .filter(|q| q.0 >= lo && q.0 <= hi)
                    .collect();
                if !pts.is_empty() {
                    let mut s = Series::new(format!("{law} ({b})"), pts, style);
                    s.colour = Some(p);
                    fig.series.push(s);
                }
            }
        }
        fig.markers.push(Marker::horizontal(0.0, "F = 0"));
        if lo.is_finite() {
            let mut pulls: Vec<f64> = ends.iter().map(|e| e.1).filter(|f| *f > 0.0).collect();
            pulls.sort_by(f64::total_cmp);
            pulls.dedup_by(|a, b| (*a - *b).abs() < 1e-9 * b.abs());
            for pull in pulls {
                fig.markers
                    .push(Marker::horizontal(-pull, format!("−{} m_f g", fmt(pull))));
            }
        }
        figs.push(fig);
    }
    out.heading(2, "Normal force against overlap for Hertz, DMT and JKR at σ = 0.003 J/m² (docs/physics.md §2), whole range and near contact.");
    out.figure("fig02-force-overlap.svg", &figs[0])?;
    out.figure("fig02-force-overlap-contact.svg", &figs[1])?;
    out.text(&format!(
        "DMT is Hertz shifted down by the constant pull-off 4πσ r_eff; JKR is attractive \
         already at negative overlap and has a separate unloading branch. Pull-off forces: {}; \
         the second panel shows them (on the first, the Hertz range hides them).",
        laws.iter()
            .zip(&ends)
            .map(|(l, e)| format!("{l}: {} m_f g", fmt(-e.1)))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(true)
}

fn fig03(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(3, false) else {
        return Ok(false);
    };
    let Some(t) = run.table("positions.parquet") else {
        return Ok(false);
    };
    let g = |c| numeric(&t, c).unwrap_or_default();
    let (point, time, fine, x, z) = (g("point"), g("time_tg"), g("fine"), g("x_dl"), g("z_dl"));
    let state = t
        .column_string("state")
        .map(<[String]>::to_vec)
        .unwrap_or_else(|| vec![String::new(); point.len()]);
    out.heading(
        3,
        "Snapshots of the fines (side view, x against z) at successive times, μ = 0.01: \
         moving fines and trapped fines in different colours; one panel per time, left to right.",
    );
    let mut sentence = Vec::new();
    for p in 0..run.summary.len() {
        let mut times: Vec<f64> = (0..point.len())
            .filter(|&k| point[k] as usize == p)
            .map(|k| time[k])
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut fig = base(
            &format!("Snapshots, {}", label(run, p)),
            "x / d_l (panels shifted by 18 d_l per time)",
            "z / d_l",
        );
        fig.size = Some((1100, 500));
        // At most 2000 moving fines per panel keep the file small: every k-th, the same
        // ones in every panel. Every trapped fine is drawn (they are few, and the point).
        let stride = (run.count(p) / 2000.0).ceil().max(1.0) as u64;
        let mut trapped_last = 0usize;
        for (st, colour) in [("moving", 0usize), ("trapped", 1)] {
            let every = if st == "moving" { stride } else { 1 };
            let name = if every > 1 {
                format!("{st} (every {every}th fine)")
            } else {
                format!("{st} (all)")
            };
            let pts: Vec<(f64, f64)> = (0..point.len())
                .filter(|&k| point[k] as usize == p && state[k] == st)
                .filter(|&k| (fine[k] as u64).is_multiple_of(every))
                .map(|k| {
                    let i = times.iter().position(|&tt| tt == time[k]).unwrap_or(0);
                    (x[k] + 18.0 * i as f64, z[k])
                })
                .collect();
            let mut s = Series::new(name, pts, Style::Points);
            s.colour = Some(colour);
            fig.series.push(s);
        }
        if let Some(&last) = times.last() {
            trapped_last = (0..point.len())
                .filter(|&k| point[k] as usize == p && time[k] == last && state[k] == "trapped")
                .count();
        }
        fig.markers.push(Marker::horizontal(-2.0, "z0"));
        // Each panel's time, on a line in the gap to its left.
        for (i, t) in times.iter().enumerate() {
            fig.markers.push(Marker::vertical(
                18.0 * i as f64 - 1.0,
                format!("t = {} t_g", fmt(*t)),
            ));
        }
        out.figure(&format!("fig03-snapshots-{p}.svg"), &fig)?;
        sentence.push(format!(
            "{}: panels at t = {} t_g; {} of {} fines trapped at the last",
            label(run, p),
            times.iter().map(|t| fmt(*t)).collect::<Vec<_>>().join(", "),
            trapped_last,
            run.count(p)
        ));
    }
    out.text(&format!(
        "Fines trapped at the last snapshot tell how far cohesion holds them: {}.",
        sentence.join("; ")
    ));
    Ok(true)
}

fn fig04(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(4, false) else {
        return Ok(false);
    };
    let Some(t) = run.table("fines.parquet") else {
        return Ok(false);
    };
    let g = |c| numeric(&t, c).unwrap_or_default();
    let (point, x, z) = (g("point"), g("x_dl"), g("z_dl"));
    let state = t
        .column_string("state")
        .map(<[String]>::to_vec)
        .unwrap_or_else(|| vec![String::new(); point.len()]);
    let lambda = run.col("lambda_dl");
    let mut fig = base(
        "Final positions of trapped fines, μ = 0.01 (one panel per Bo)",
        "x / d_l (panels shifted by 18 d_l per Bo)",
        "z / d_l",
    );
    fig.size = Some((1100, 500));
    let n = run.summary.len();
    let mut trapped = Series::new("trapped fines", Vec::new(), Style::Points);
    trapped.colour = Some(1);
    let mut lines = Series::new("z0, z0 − λ, z0 − 3λ", Vec::new(), Style::Line);
    lines.colour = Some(3);
    let mut drawn = Vec::new();
    for p in 0..n {
        let off = 18.0 * p as f64;
        // At most 2000 of the released fines' worth per panel: every k-th trapped fine.
        let stride = (run.count(p) / 2000.0).ceil().max(1.0) as usize;
        let panel: Vec<(f64, f64)> = (0..point.len())
            .filter(|&k| point[k] as usize == p && state[k] == "trapped")
            .step_by(stride)
            .map(|k| (x[k] + off, z[k]))
            .collect();
        let all = (0..point.len())
            .filter(|&k| point[k] as usize == p && state[k] == "trapped")
            .count();
        drawn.push(format!("{}: {} of {all}", label(run, p), panel.len()));
        trapped.points.extend(panel);
        fig.markers.push(Marker::vertical(off - 1.0, label(run, p)));
        for depth in [0.0, lambda[p], 3.0 * lambda[p]] {
            let zz = -2.0 - depth;
            if zz.is_finite() && zz > -40.0 {
                lines
                    .points
                    .extend([(off, zz), (off + 16.0, zz), (f64::NAN, f64::NAN)]);
            }
        }
    }
    fig.series.push(trapped);
    fig.series.push(lines);
    out.heading(
        4,
        "Where the fines end up trapped, μ = 0.01, one panel per Bo, with z0, z0 − λ and \
         z0 − 3λ marked in each panel (every k-th trapped fine drawn, k = ⌈fines/2000⌉).",
    );
    out.figure("fig04-trapped-positions.svg", &fig)?;
    out.text(&format!(
        "Trapped fines drawn, of all trapped: {}.",
        drawn.join("; ")
    ));
    out.text(&format!(
        "The horizontal lines in each panel mark z0 and the depths λ and 3λ below it (censored MLE): λ = {} d_l for {}, in that order; where fewer than 100 fines are trapped below z0, λ rests on few fines (n in the λ table).",
        (0..n)
            .map(|p| fmt(lambda[p]))
            .collect::<Vec<_>>()
            .join(", "),
        (0..n).map(|p| label(run, p)).collect::<Vec<_>>().join("; ")
    ));
    Ok(true)
}

fn fig05(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(5, false) else {
        return Ok(false);
    };
    let Some(t) = run.table("trap_depth.parquet") else {
        return Ok(false);
    };
    let g = |c| numeric(&t, c).unwrap_or_default();
    let (point, z, pdf, fit) = (g("point"), g("z_dl"), g("pdf"), g("fit"));
    let ls = ls_lambda(run);
    let lambda = run.col("lambda_dl");
    let mut fig = base(
        "PDF of the trapping depth below z0, μ = 0.01",
        "depth below z0, s / d_l",
        "PDF (per d_l)",
    );
    fig.log_y = true;
    for p in 0..run.summary.len() {
        let rows: Vec<usize> = (0..point.len())
            .filter(|&k| point[k] as usize == p)
            .collect();
        let s_of = |k: usize| -2.0 - z[k];
        let mut hist = Series::new(
            label(run, p),
            rows.iter()
                .filter(|&&k| pdf[k] > 0.0)
                .map(|&k| (s_of(k), pdf[k]))
                .collect(),
            Style::Points,
        );
        hist.colour = Some(p);
        fig.series.push(hist);
        let mut mle = Series::new(
            format!("MLE λ = {}", fmt(lambda[p])),
            rows.iter()
                .filter(|&&k| fit[k] > 0.0)
                .map(|&k| (s_of(k), fit[k]))
                .collect(),
            Style::Line,
        );
        mle.colour = Some(p);
        fig.series.push(mle);
        if let Some(l) = ls[p] {
            // The LS curve with its own amplitude: A = Σ p e / Σ e² at the fitted λ.
            let (mut pe, mut ee) = (0.0, 0.0);
            for &k in &rows {
                let e = (-s_of(k) / l).exp();
                pe += pdf[k] * e;
                ee += e * e;
            }
            let a = if ee > 0.0 { pe / ee } else { 0.0 };
            let mut lsq = Series::new(
                format!("LS fit λ = {}", fmt(l)),
                rows.iter()
                    .map(|&k| (s_of(k), a * (-s_of(k) / l).exp()))
                    .filter(|q| q.1 > 0.0)
                    .collect(),
                Style::Dashed,
            );
            lsq.colour = Some(p);
            fig.series.push(lsq);
        }
    }
    out.heading(
        5,
        "Distributions of the trapping depth below z0 (points: histogram; solid: the censored \
         MLE exponential e^{−s/λ}/λ; dashed: the study's least-squares exponential fit of the \
         PDF), μ = 0.01; the study reports λ = 5.3 d_l at Bo = 24.",
    );
    out.figure("fig05-trap-depth-pdf.svg", &fig)?;
    let last = run.summary.len().saturating_sub(1);
    out.text(&format!(
        "An exponential is a straight line on this log scale; at {} our MLE gives λ = {} d_l \
         and the LS fit {} d_l (statement 2 of the agreement table).",
        label(run, last),
        fmt(lambda[last]),
        fmt(ls[last].unwrap_or(f64::NAN))
    ));
    let fines = run.table("fines.parquet");
    if let Some(table) = fines.as_ref().and_then(|t| goodness_of_fit(run, t)) {
        out.text(&table);
    }
    if let Some(fig) = fines.as_ref().and_then(|t| survival(run, t)) {
        out.figure("fig05-survival.svg", &fig)?;
        out.text(
            "Survival of the fines that passed z0: the share not yet trapped by depth s (solid; \
             the exits never are), against the censored MLE's exponential e^{−s/λ} (dashed). An \
             exponential is a straight line here; a curve that bends shows where it does not hold.",
        );
    }
    Ok(true)
}

/// Empirical survival of the fines past z0 against depth below it, per point of `run`, and
/// the exponential of the censored MLE, from the run's `fines.parquet` `t`.
fn survival(run: &Run, t: &Table) -> Option<Figure> {
    let (point, z) = (numeric(t, "point")?, numeric(t, "z_dl")?);
    let state = t.column_string("state")?;
    let (height, lambda) = (run.col("bed_height_dl"), run.col("lambda_dl"));
    let mut fig = base(
        "Survival below z0: share of the fines past z0 not trapped by depth s",
        "depth below z0, s / d_l",
        "survival",
    );
    fig.log_y = true;
    for p in 0..run.summary.len() {
        let rows: Vec<usize> = (0..point.len())
            .filter(|&k| point[k] as usize == p && z[k] < -2.0)
            .collect();
        let passed = rows.len() as f64;
        let mut depths: Vec<f64> = rows
            .iter()
            .filter(|&&k| state[k] == "trapped")
            .map(|&k| -2.0 - z[k])
            .collect();
        if passed < 20.0 {
            continue;
        }
        depths.sort_by(f64::total_cmp);
        let bottom = height[p] - 2.0;
        let grid: Vec<f64> = (0..=60).map(|i| bottom * i as f64 / 60.0).collect();
        let empirical: Vec<(f64, f64)> = grid
            .iter()
            .map(|&s| (s, 1.0 - depths.partition_point(|d| *d <= s) as f64 / passed))
            .filter(|q| q.1 > 0.0)
            .collect();
        let mut e = Series::new(label(run, p), empirical, Style::Line);
        e.colour = Some(p);
        fig.series.push(e);
        let mut m = Series::new(
            format!("e^(−s/λ), λ = {}", fmt(lambda[p])),
            grid.iter()
                .map(|&s| (s, (-s / lambda[p]).exp()))
                .filter(|q| q.1 > 1e-4)
                .collect(),
            Style::Dashed,
        );
        m.colour = Some(p);
        fig.series.push(m);
    }
    (!fig.series.is_empty()).then_some(fig)
}

/// Whether the trap depths are exponential, per point of `run`, from its `fines.parquet`:
/// the Kolmogorov–Smirnov distance of the depths below z0 from the exponential truncated at
/// the bed bottom (λ its own maximum-likelihood fit, §11.2), against the 5 % critical value
/// of the Kolmogorov–Smirnov test, 1.36/√n: with λ fitted to the same depths the true
/// critical value is smaller (Lilliefors 1969; Stephens 1974: ≈ 1.094/√n for an
/// exponential), so a rejection here is conservative; the censored λ from deeper fit windows (an exponential forgets where it starts, so
/// λ must not move with z0); and the depths by which 63 % and 95 % of the fines past z0 are
/// trapped, model-free, beside λ and 3λ. `t`: the run's `fines.parquet`.
fn goodness_of_fit(run: &Run, t: &Table) -> Option<String> {
    let (point, z) = (numeric(t, "point")?, numeric(t, "z_dl")?);
    let state = t.column_string("state")?;
    let height = run.col("bed_height_dl");
    let mut md = String::from(
        "Goodness of fit, from the final positions of every fine (`fines.parquet`):\n\n\
         | point | n below z0 | KS distance (5 % critical) | censored λ from z0 = −2 / −4 / −8 d_l | 63 % depth (λ) | 95 % depth (3λ) |\n\
         |---|---|---|---|---|---|\n",
    );
    for p in 0..run.summary.len() {
        let bottom = -height[p];
        let rows: Vec<usize> = (0..point.len())
            .filter(|&k| point[k] as usize == p)
            .collect();
        let exited = rows.iter().filter(|&&k| state[k] == "exited").count() as f64;
        let depths_below = |z0: f64| -> Vec<f64> {
            let mut v: Vec<f64> = rows
                .iter()
                .filter(|&&k| state[k] == "trapped" && z[k] < z0)
                .map(|&k| z0 - z[k])
                .collect();
            v.sort_by(f64::total_cmp);
            v
        };
        // Censored MLE (Σ s + N_ex L)/n below a window start z0 (§11.2).
        let censored = |z0: f64| {
            let s = depths_below(z0);
            let l = z0 - bottom;
            (s.iter().sum::<f64>() + exited * l) / s.len() as f64
        };
        let s = depths_below(-2.0);
        let n = s.len();
        if n < 20 {
            let _ = writeln!(md, "| {} | {n} | — (too few) | — | — | — |", label(run, p));
            continue;
        }
        let l = -2.0 - bottom;
        let lambda = crate::measure::trap_depth::truncated_lambda(&s, l);
        let cdf = |x: f64| (1.0 - (-x / lambda).exp()) / (1.0 - (-l / lambda).exp());
        let ks = s
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let f = cdf(x);
                (f - i as f64 / n as f64)
                    .abs()
                    .max(((i + 1) as f64 / n as f64 - f).abs())
            })
            .fold(0.0, f64::max);
        let critical = 1.36 / (n as f64).sqrt();
        // Model-free: the depth by which a share f of the fines past z0 is trapped.
        let passed = n as f64 + exited;
        let q = |f: f64| {
            let i = (f * passed).ceil() as usize;
            if i >= 1 && i <= n { s[i - 1] } else { f64::NAN }
        };
        let lam = run.col("lambda_dl")[p];
        let _ = writeln!(
            md,
            "| {} | {n} | {} ({}){} | {} / {} / {} | {} ({}) | {} ({}) |",
            label(run, p),
            fmt(ks),
            fmt(critical),
            if ks > critical {
                " not exponential"
            } else {
                ""
            },
            fmt(censored(-2.0)),
            fmt(censored(-4.0)),
            fmt(censored(-8.0)),
            fmt(q(0.63)),
            fmt(lam),
            fmt(q(0.95)),
            fmt(3.0 * lam)
        );
    }
    Some(md)
}

/// d_l/λ against `x` per `group`, the study's scheme solid, the adaptive one dashed.
fn scheme_pair(
    data: &Data,
    n: u32,
    x: &str,
    group: &str,
    group_name: &str,
    x_of: Option<fn(f64, f64) -> f64>,
    fig: &mut Figure,
) -> Vec<(bool, Groups)> {
    let mut all = Vec::new();
    for adaptive in [false, true] {
        let Some(run) = data.fig(n, adaptive) else {
            continue;
        };
        let mut groups = grouped(run, group, x, "inv_lambda", "inv_lambda_err");
        if let Some(f) = x_of {
            for (g, pts) in &mut groups {
                for p in pts.iter_mut() {
                    p.0 = f(p.0, *g);
                }
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
        }
        let (style, suffix) = if adaptive {
            (Style::Dashed, " (adaptive)")
        } else {
            (Style::LinePoints, " (synchronized)")
        };
        let first = fig.series.len();
        add_groups(fig, &groups, group_name, style, suffix, 0);
        // A group takes the colour its value has in the study's scheme, so that a dashed
        // curve is read against the solid one of the same value (not the next colour).
        if let Some((_, solid)) = all.first() {
            let solid: &Groups = solid;
            for (k, (v, _)) in groups.iter().enumerate() {
                let colour = solid.iter().position(|(w, _)| w == v);
                fig.series[first + k].colour = Some(colour.unwrap_or(solid.len() + k));
            }
        }
        all.push((adaptive, groups));
    }
    all
}

/// Sentence comparing the schemes at their common points: mean difference in SE.
fn scheme_sentence(all: &[(bool, Groups)]) -> String {
    let (Some(sync), Some(adapt)) = (
        all.iter().find(|a| !a.0).map(|a| &a.1),
        all.iter().find(|a| a.0).map(|a| &a.1),
    ) else {
        return String::new();
    };
    let mut diffs = Vec::new();
    for (g, pts) in adapt {
        let Some((_, spts)) = sync.iter().find(|(sg, _)| sg == g) else {
            continue;
        };
        for q in pts {
            if let Some(s) = spts.iter().find(|s| s.0 == q.0) {
                let se = (q.2 * q.2 + s.2 * s.2).sqrt();
                if se > 0.0 && (q.1 - s.1).is_finite() {
                    diffs.push((q.1 - s.1) / se);
                }
            }
        }
    }
    if diffs.is_empty() {
        return String::new();
    }
    let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    let beyond = diffs.iter().filter(|d| d.abs() > 2.0).count();
    format!(
        " Adaptive minus synchronized over their {} common points: mean {} combined SE, {} \
         beyond 2 SE.",
        diffs.len(),
        fmt(mean),
        beyond
    )
}

fn fig06(data: &Data, out: &mut Out) -> Result<bool, String> {
    if data.fig(6, false).is_none() {
        return Ok(false);
    }
    let mut fig = base("d_l/λ against Bo", "Bo", "d_l / λ");
    let all = scheme_pair(data, 6, "Bo", "mu", "μ", None, &mut fig);
    out.heading(
        6,
        "Inverse trapping distance d_l/λ against the Bond number for μ = 0.05, 0.1, 0.2, 0.3 \
         (±1 SE); solid: the study's scheme (synchronized Verlet, dt = 0.1 t_c), dashed: the \
         adaptive integrator.",
    );
    out.figure("fig06-inverse-lambda-vs-bond.svg", &fig)?;
    out.text(&format!(
        "Statement 3 of the agreement table tests the monotonicity, the linearity above Bo = 6 and \
         the slopes.{}",
        scheme_sentence(&all)
    ));
    Ok(true)
}

fn fig07(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(7, false) else {
        return Ok(false);
    };
    // A linear μ axis, as the study draws it: the kink at low μ and the plateau the study
    // reports above μ ≈ 0.3 are read on it (a log axis stretches the first and hides the second).
    let mut fig = base("d_l/λ against μ", "μ", "d_l / λ");
    let groups = grouped(run, "Bo", "mu", "inv_lambda", "inv_lambda_err");
    add_groups(&mut fig, &groups, "Bo", Style::LinePoints, "", 0);
    out.heading(
        7,
        "Inverse trapping distance d_l/λ against the sliding friction μ for 4 ≤ Bo ≤ 24 (±1 SE).",
    );
    out.figure("fig07-inverse-lambda-vs-friction.svg", &fig)?;
    out.text("Statement 4 of the agreement table locates the kink of each curve and tests the saturation above μ = 0.3.");
    Ok(true)
}

/// A (Bo, μ) map of summary column `col` (NaN where fewer than 100 fines count).
fn map(run: &Run, col: &str, count_col: &str) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let (bo, mu, v, n) = (
        run.col("Bo"),
        run.col("mu"),
        run.col(col),
        run.col(count_col),
    );
    let mut xs: Vec<f64> = bo.clone();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let mut ys: Vec<f64> = mu.clone();
    ys.sort_by(f64::total_cmp);
    ys.dedup();
    let mut values = vec![vec![f64::NAN; xs.len()]; ys.len()];
    for p in 0..bo.len() {
        let ix = xs.iter().position(|&x| x == bo[p]).unwrap_or(0);
        let iy = ys.iter().position(|&y| y == mu[p]).unwrap_or(0);
        values[iy][ix] = if n[p] >= 100.0 { v[p] } else { f64::NAN };
    }
    (xs, ys, values)
}

fn fig08(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(8, false) else {
        return Ok(false);
    };
    let (xs, ys, values) = map(run, "inv_lambda", "trapped_below");
    let svg = plot::heatmap_svg(
        "d_l/λ over (Bo, μ)",
        "Bo",
        "μ",
        &xs,
        &ys,
        &values,
        "d_l / λ",
    )
    .map_err(|e| e.to_string())?;
    let hatched = values.iter().flatten().filter(|v| v.is_nan()).count();
    out.heading(8, "d_l/λ over the (Bo, μ) plane; hatched: fewer than 100 fines trapped below z0 (λ unreliable).");
    out.svg("fig08-bond-friction-map.svg", "d_l/λ over (Bo, μ)", svg)?;
    let max = values
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::max);
    let cells = xs.len() * ys.len();
    out.text(&if max.is_finite() {
        format!(
            "The largest d_l/λ on the map is {}; {hatched} of {cells} cells are hatched.",
            fmt(max)
        )
    } else {
        format!(
            "Every one of the {cells} cells is hatched: no point has 100 fines trapped below \
             z0 at this fine count, so the map shows no value (the λ table lists them all)."
        )
    });
    Ok(true)
}

fn fig09(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(9, false) else {
        return Ok(false);
    };
    let mut fig = base("d_l/λ against Young's modulus", "E (MPa)", "d_l / λ");
    fig.log_x = true;
    let mut groups = grouped(run, "Bo", "E", "inv_lambda", "inv_lambda_err");
    for (_, pts) in &mut groups {
        for p in pts.iter_mut() {
            p.0 /= 1e6;
        }
    }
    add_groups(&mut fig, &groups, "Bo", Style::LinePoints, "", 0);
    out.heading(9, "d_l/λ against Young's modulus E for Bo = 0, 4, 8, 12, 16, μ = 0.1 (±1 SE; dt = 0.1 t_c follows E).");
    out.figure("fig09-stiffness.svg", &fig)?;
    out.text("Statement 5 of the agreement table tests the influence of E at Bo = 0, the ordering in E and the spread between Bo values; the study's softest modulus, 1 MPa, overlaps up to ≈ 5 % of d_f at its fastest impacts, a physical overlap past the study's own 1 % bound (see the stiffness scenario's caveats).");
    Ok(true)
}

fn fig10(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(10, false) else {
        return Ok(false);
    };
    let (law, bo, inv, err) = (
        run.strs("law"),
        run.col("Bo"),
        run.col("inv_lambda"),
        run.col("inv_lambda_err"),
    );
    let kinds = ["dmt(bond", "jkr(bond_dmt", "jkr(bond ="];
    let names = ["DMT", "JKR, same σ (Bo_DMT)", "JKR, same pull-off (Bo)"];
    let mut main = base(
        "DMT against JKR, μ = 0.1 (against Bo_DMT)",
        "Bo_DMT = 4πσ r_eff / m_f g",
        "d_l / λ",
    );
    let mut inset = base(
        "DMT against JKR, μ = 0.1 (against the pull-off Bond number)",
        "pull-off Bo = F_c / m_f g",
        "d_l / λ",
    );
    for (i, kind) in kinds.iter().enumerate() {
        let rows: Vec<usize> = (0..law.len())
            .filter(|&p| law[p].starts_with(kind))
            .collect();
        // Bo_DMT of each law: jkr(bond = Bo) has σ = Bo W/(3π r_eff), i.e. Bo_DMT = 4/3 Bo;
        // its pull-off is Bo. jkr(bond_dmt = Bo) pulls off at 3/4 Bo (docs/physics.md §2.4).
        let (to_dmt, to_pull) = match i {
            0 => (1.0, 1.0),
            1 => (1.0, 0.75),
            _ => (4.0 / 3.0, 1.0),
        };
        for (fig, scale) in [(&mut main, to_dmt), (&mut inset, to_pull)] {
            let mut s = Series::new(
                names[i],
                rows.iter().map(|&p| (bo[p] * scale, inv[p])).collect(),
                Style::LinePoints,
            );
            s.colour = Some(i);
            fig.series.push(s);
            fig.error_bars.push(ErrorBars {
                series: fig.series.len() - 1,
                errors: rows.iter().map(|&p| err[p]).collect(),
            });
        }
    }
    out.heading(10, "DMT against JKR at μ = 0.1: d_l/λ against the DMT-equivalent Bond number (same surface energy), and, second, against the pull-off Bond number (±1 SE).");
    out.figure("fig10-dmt-vs-jkr.svg", &main)?;
    out.figure("fig10-dmt-vs-jkr-pull-off.svg", &inset)?;
    out.text("At equal pull-off force JKR has 4/3 the surface energy of DMT; statement 6 of the agreement table gives the differences in SE.");
    Ok(true)
}

fn fig11(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(11, false) else {
        return Ok(false);
    };
    let Some(t) = run.table("trajectory.parquet") else {
        return Ok(false);
    };
    let g = |c| numeric(&t, c).unwrap_or_default();
    let (point, x, z) = (g("point"), g("x_m"), g("z_m"));
    let d_l = run.scenario.points[0].scales.d_l;
    let r = (d_l + run.scenario.points[0].scales.d_f) / 2.0 / d_l;
    let mut fig = base(
        "One fine on one fixed sphere: the four outcomes",
        "x / d_l",
        "z / d_l",
    );
    fig.equal_aspect = true;
    let mut target = Series::new(
        "contact surface (R_l + R_f)",
        plot::circle_outline(0.0, 0.0, r, 120),
        Style::Dashed,
    );
    target.colour = Some(7);
    fig.series.push(target);
    let outcomes = run.strs("outcome");
    let paper = run.strs("outcome_paper_drop");
    let mut ends = Vec::new();
    for p in 0..run.summary.len() {
        let mut s = Series::new(
            format!("{}: {}", label(run, p), outcomes[p]),
            (0..point.len())
                .filter(|&k| point[k] as usize == p)
                .map(|k| (x[k] / d_l, z[k] / d_l))
                .collect(),
            Style::Line,
        );
        s.colour = Some(p);
        // Where the path ends, as a dot drawn over every path: a fine that sticks where it
        // lands has a path too short to see.
        let end: Vec<(f64, f64)> = s.points.last().copied().into_iter().collect();
        fig.series.push(s);
        let mut e = Series::new(format!("{}: end", label(run, p)), end, Style::Points);
        e.colour = Some(p);
        ends.push(e);
    }
    fig.series.extend(ends);
    out.heading(11, "The four post-impact behaviours of one fine dropped 0.25 d_f onto one fixed sphere with a 0.5 d_l offset (paths of the fine's centre; docs/physics.md §10).");
    out.figure("fig11-two-particle.svg", &fig)?;
    let mut table = String::from(
        "| case | outcome (0.25 d_f fall) | outcome (the study's 2 d_f fall) |\n|---|---|---|\n",
    );
    for p in 0..run.summary.len() {
        let _ = writeln!(
            table,
            "| {} | {} | {} |",
            label(run, p),
            outcomes[p],
            paper[p]
        );
    }
    out.text(&format!(
        "{table}\nAt the fall the study states (2 d_f), the normal impact speed exceeds v_cr and \
         the fine rebounds; the four behaviours appear at a 0.25 d_f fall (docs/physics.md §10)."
    ));
    Ok(true)
}

fn fig12(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(12, false) else {
        return Ok(false);
    };
    let Some(t) = run.table("restitution.parquet") else {
        return Ok(false);
    };
    let g = |c| numeric(&t, c).unwrap_or_default();
    let (point, v, e) = (g("point"), g("v0_vg"), g("e_eff"));
    let (bo, vcr) = (run.col("Bo"), run.col("v_cr_vg"));
    let mut fig = base(
        "Effective restitution against impact speed, e_n = 0.8",
        "v0 / v_g",
        "e_eff",
    );
    fig.log_x = true;
    for p in 0..run.summary.len() {
        let mut s = Series::new(
            format!("Bo = {}", fmt(bo[p])),
            (0..point.len())
                .filter(|&k| point[k] as usize == p)
                .map(|k| (v[k], e[k]))
                .collect(),
            Style::Line,
        );
        s.colour = Some(p);
        fig.series.push(s);
        if vcr[p].is_finite() {
            fig.markers
                .push(Marker::vertical(vcr[p], format!("v_cr(Bo {})", fmt(bo[p]))));
        }
    }
    fig.markers.push(Marker::horizontal(0.8, "e_n"));
    out.heading(12, "Effective restitution e_eff against the impact speed v0/v_g for several Bo at e_n = 0.8, with v_cr (the smallest speed that rebounds) marked; the 1-D normal-collision equation.");
    out.figure("fig12-effective-restitution.svg", &fig)?;
    out.text("Below v_cr the fine sticks (e_eff = 0); statement 7 of the agreement table gives e_eff at Bo = 0 and at the highest speed. These curves solve the study's collision equation with the two-body mass m_eff = m_l m_f/(m_l + m_f); the pair and percolation runs move the fine alone against fixed spheres, with m_f (docs/physics.md §14.2), so their v_cr (the two-particle figure's) is 0.14 % lower: 0.005756 against 0.005764 m/s at Bo 8, e_n 0.8.");
    Ok(true)
}

fn fig13(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(13, false) else {
        return Ok(false);
    };
    let (e, en, bo, vcr) = (
        run.col("E"),
        run.col("e_n"),
        run.col("Bo"),
        run.col("v_cr_vg"),
    );
    let mut main = base(
        "Critical velocity against Bo, E = 10 MPa",
        "Bo",
        "v_cr / v_g",
    );
    main.log_x = true;
    main.log_y = true;
    let mut inset = base(
        "Critical velocity against E, Bo = 8",
        "E (MPa)",
        "v_cr / v_g",
    );
    inset.log_x = true;
    inset.log_y = true;
    let mut ens: Vec<f64> = en.clone();
    ens.sort_by(f64::total_cmp);
    ens.dedup();
    for (i, &ei) in ens.iter().enumerate() {
        let mut a = Series::new(
            format!("e_n = {}", fmt(ei)),
            (0..e.len())
                .filter(|&p| en[p] == ei && e[p] == 1e7)
                .map(|p| (bo[p], vcr[p]))
                .collect(),
            Style::LinePoints,
        );
        a.colour = Some(i);
        main.series.push(a);
        let mut b = Series::new(
            format!("e_n = {}", fmt(ei)),
            (0..e.len())
                .filter(|&p| en[p] == ei && bo[p] == 8.0)
                .map(|p| (e[p] / 1e6, vcr[p]))
                .collect(),
            Style::LinePoints,
        );
        b.colour = Some(i);
        inset.series.push(b);
    }
    out.heading(13, "Critical velocity v_cr against Bo for e_n = 0.2, 0.4, 0.6, 0.8 (E = 10 MPa), and, second, against E at Bo = 8.");
    out.figure("fig13-critical-velocity.svg", &main)?;
    out.figure("fig13-critical-velocity-vs-e.svg", &inset)?;
    out.text("Statement 7 of the agreement table checks the ordering of v_cr in Bo, e_n and E at every grid step.");
    Ok(true)
}

/// The collision-model scenario (figures 14–17 share its points).
fn collision_run<'a>(data: &'a Data, n: u32) -> Option<&'a Run<'a>> {
    data.fig(n, false)
}

fn fig14(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = collision_run(data, 14) else {
        return Ok(false);
    };
    let Some(t) = run.table("horizontal_velocity.parquet") else {
        return Ok(false);
    };
    let g = |c| numeric(&t, c).unwrap_or_default();
    let (point, v, pdf) = (g("point"), g("v_hor_vg"), g("pdf"));
    let (bo, peak) = (run.col("Bo"), run.col("v_hor_peak_vg"));
    let mut fig = base(
        "PDF of the horizontal speed of free fines below z0, μ = 0.05",
        "v_hor / v_g",
        "PDF",
    );
    // Three Bo per e_n keep the legend readable; every point's PDF is in the table.
    let shown = [2.0, 8.0, 24.0];
    let mut i = 0;
    for p in 0..run.summary.len() {
        if !shown.contains(&bo[p]) {
            continue;
        }
        let mut s = Series::new(
            label(run, p),
            (0..point.len())
                .filter(|&k| point[k] as usize == p)
                .map(|k| (v[k], pdf[k]))
                .collect(),
            Style::Line,
        );
        s.colour = Some(i);
        i += 1;
        fig.series.push(s);
    }
    fig.markers.push(Marker::vertical(1.0 / 3.0, "v_g/3"));
    let finite: Vec<f64> = peak.iter().copied().filter(|x| x.is_finite()).collect();
    out.heading(14, "PDF of the horizontal speed v_hor of free fines below z0 (untrapped, touching nothing), μ = 0.05, for Bo = 2, 8, 24 at e_n = 0.4, 0.6, 0.8.");
    out.figure("fig14-horizontal-velocity.svg", &fig)?;
    out.text(&format!(
        "The distributions peak at v_hor = {} … {} v_g over the {} points (statement 9 of the agreement table).",
        fmt(finite.iter().copied().fold(f64::INFINITY, f64::min)),
        fmt(finite.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
        finite.len()
    ));
    Ok(true)
}

fn by_en(run: &Run, y: &str, err: Option<&str>, fig: &mut Figure) {
    let groups = grouped(run, "e_n", "Bo", y, err.unwrap_or("-"));
    add_groups(fig, &groups, "e_n", Style::LinePoints, "", 0);
}

fn fig15(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = collision_run(data, 15) else {
        return Ok(false);
    };
    let mut fig = base("Trapping probability per collision", "Bo", "P_t");
    by_en(run, "p_t", None, &mut fig);
    out.heading(15, "Trapping probability per collision P_t = ∫₀^{v_cr} PDF(v_hor) against Bo, one curve per e_n (μ = 0.05).");
    out.figure("fig15-trapping-probability.svg", &fig)?;
    out.text(
        "P_t is the share of free fines' horizontal speeds below the head-on v_cr of figure 13 (Bo = 0 has no v_cr: P_t = 0).",
    );
    Ok(true)
}

fn fig16(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = collision_run(data, 16) else {
        return Ok(false);
    };
    let mut fig = base(
        "Collision frequency",
        "Bo",
        "k d_l (collisions per d_l of descent)",
    );
    by_en(run, "k_dl", None, &mut fig);
    out.heading(16, "Collision frequency k d_l (free → contact transitions per d_l of descent below z0) against Bo for e_n = 0.4, 0.6, 0.8 (μ = 0.05).");
    out.figure("fig16-collision-frequency.svg", &fig)?;
    let k = run.col("k_dl");
    let finite: Vec<f64> = k.iter().copied().filter(|x| x.is_finite()).collect();
    out.text(&format!(
        "k d_l lies between {} and {} over the points.",
        fmt(finite.iter().copied().fold(f64::INFINITY, f64::min)),
        fmt(finite.iter().copied().fold(f64::NEG_INFINITY, f64::max))
    ));
    Ok(true)
}

fn fig17(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = collision_run(data, 17) else {
        return Ok(false);
    };
    let mut fig = base(
        "d_l/λ against the collision model",
        "−k d_l ln(1 − P_t)",
        "d_l / λ",
    );
    let groups = grouped(
        run,
        "e_n",
        "collision_prediction",
        "inv_lambda",
        "inv_lambda_err",
    );
    add_groups(&mut fig, &groups, "e_n", Style::LinePoints, "", 0);
    let max = groups
        .iter()
        .flat_map(|g| g.1.iter().map(|p| p.0.max(p.1)))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let mut diag = Series::new("slope 1", vec![(0.0, 0.0), (max, max)], Style::Dashed);
    diag.colour = Some(7);
    fig.series.push(diag);
    out.heading(17, "Measured d_l/λ against the collision-model prediction −k d_l ln(1 − P_t) (docs/physics.md §11.4), μ = 0.05, one curve per e_n, with the line of slope 1.");
    out.figure("fig17-collision-model.svg", &fig)?;
    out.text("Each curve runs from Bo = 0 (bottom left) to Bo = 24; the agreement table gives the fitted slopes.");
    Ok(true)
}

fn fig18(data: &Data, out: &mut Out) -> Result<bool, String> {
    if data.fig(18, false).is_none() {
        return Ok(false);
    }
    let mut fig = base(
        "d_l/λ against μ̃ = μ √(4Bo² − 1)",
        "μ̃ = μ √(4 Bo² − 1)",
        "d_l / λ",
    );
    fig.log_x = true;
    let all = scheme_pair(
        data,
        18,
        "mu",
        "Bo",
        "Bo",
        Some(|mu, bo| mu * (4.0 * bo * bo - 1.0).sqrt()),
        &mut fig,
    );
    fig.markers.push(Marker::vertical(1.0, "μ̃ = 1"));
    out.heading(18, "d_l/λ against the reduced friction μ̃ = μ√(4Bo² − 1) (docs/physics.md §11.5) for Bo = 4 … 24 (±1 SE); solid: the study's scheme, dashed: the adaptive integrator.");
    out.figure("fig18-inverse-lambda-vs-mu-tilde.svg", &fig)?;
    out.text(&format!(
        "μ̃ ≥ 1 is the condition for a fine to rest on a single sphere; the curves for different Bo bend near it.{}",
        scheme_sentence(&all)
    ));
    Ok(true)
}

/// A trapped fine held by exactly two bed spheres: the fine's centre and the two sphere
/// centres, periodic images resolved, m.
struct DoubleContact {
    fine: glam::DVec3,
    spheres: [glam::DVec3; 2],
}

impl DoubleContact {
    /// Angle between the two contact normals, degrees: from 2 asin(R_l/(R_l + R_f)) (the
    /// two spheres touch each other) up to 180° (the fine on the line between their centres).
    fn opening_deg(&self) -> f64 {
        let (a, b) = (self.spheres[0] - self.fine, self.spheres[1] - self.fine);
        a.angle_between(b).to_degrees()
    }

    /// Unit normal of the plane of the three centres.
    fn plane_normal(&self) -> glam::DVec3 {
        (self.spheres[0] - self.fine)
            .cross(self.spheres[1] - self.fine)
            .normalize_or_zero()
    }

    /// Angle between the weight (−z) and the plane of the two normals, degrees: 0 when
    /// the weight lies in that plane, where the two normal forces alone can balance it.
    fn tilt_deg(&self) -> f64 {
        self.plane_normal().z.abs().min(1.0).asin().to_degrees()
    }
}

/// The trapped fines of point `p` of `run` that touch exactly two bed spheres, from the
/// published `fines.parquet` (centres in d_l, z from the bed top) and `bed.parquet` (m).
/// A sphere counts as touched when the centres are closer than R_l + R_f + 10⁻³ d_f: the
/// fine's resting overlap (about 10⁻⁶ d_f here) and the tables' round-off are far inside
/// that, the next sphere is at least a gap away.
fn double_contacts(run: &Run, p: usize, fines: &Table, bed: &Table) -> Vec<DoubleContact> {
    use crate::scene::BedSpec;
    use glam::DVec3;
    let scene = &run.scenario.points[p];
    let (d_l, d_f) = (scene.scales.d_l, scene.scales.d_f);
    let box_size = match &scene.bed {
        Some(BedSpec::Generate { box_size, .. } | BedSpec::File { box_size, .. }) => *box_size,
        None => return Vec::new(),
    };
    let col = |t: &Table, c| numeric(t, c).unwrap_or_default();
    let (bx, by, bz, bd) = (
        col(bed, "x_m"),
        col(bed, "y_m"),
        col(bed, "z_m"),
        col(bed, "diameter_m"),
    );
    let top = (0..bz.len())
        .map(|i| bz[i] + 0.5 * bd[i])
        .fold(f64::NEG_INFINITY, f64::max);
    let (point, x, y, z, contacts) = (
        col(fines, "point"),
        col(fines, "x_dl"),
        col(fines, "y_dl"),
        col(fines, "z_dl"),
        col(fines, "contacts_at_end"),
    );
    let state = match fines.column("state").map(|c| &c.data) {
        Some(crate::tables::ColumnData::Str(v)) => v.clone(),
        _ => return Vec::new(),
    };
    let image = |d: f64, l: f64| d - l * (d / l).round();
    let mut out = Vec::new();
    for k in 0..point.len() {
        if point[k] as usize != p || state[k] != "trapped" || contacts[k] != 2.0 {
            continue;
        }
        let fine = DVec3::new(x[k] * d_l, y[k] * d_l, z[k] * d_l + top);
        let mut touched = Vec::new();
        for i in 0..bx.len() {
            let reach = 0.5 * (bd[i] + d_f) + 1e-3 * d_f;
            let dz = bz[i] - fine.z;
            if dz.abs() > reach {
                continue;
            }
            let d = DVec3::new(
                image(bx[i] - fine.x, box_size[0]),
                image(by[i] - fine.y, box_size[1]),
                dz,
            );
            if d.length() < reach {
                touched.push(fine + d);
            }
        }
        if let [a, b] = touched[..] {
            out.push(DoubleContact {
                fine,
                spheres: [a, b],
            });
        }
    }
    out
}

/// The study's Fig. 19, a fine held between two spheres, drawn from the runs of figure 4
/// (μ = 0.01): one measured double-contact trap in the plane of its three centres, and the
/// angle between the two contact normals over every double-contact trap, per Bo.
fn fig19(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(4, false) else {
        return Ok(false);
    };
    let (Some(fines), Some(bed)) = (run.table("fines.parquet"), run.table("bed.parquet")) else {
        return Ok(false);
    };
    let bo = run.col("Bo");
    let per_point: Vec<Vec<DoubleContact>> = (0..run.summary.len())
        .map(|p| double_contacts(run, p, &fines, &bed))
        .collect();
    // The drawn fine: at the largest Bo, a typical trap seen face-on, the double contact
    // whose opening is nearest the median plus whose weight is nearest its plane (degrees).
    let Some(p) = (0..per_point.len())
        .filter(|&p| !per_point[p].is_empty())
        .max_by(|&a, &b| bo[a].total_cmp(&bo[b]))
    else {
        return Ok(false);
    };
    let scales = run.scenario.points[p].scales;
    let (d_l, r_l, r_f) = (scales.d_l, 0.5 * scales.d_l, 0.5 * scales.d_f);
    let mut openings: Vec<f64> = per_point[p].iter().map(|c| c.opening_deg()).collect();
    openings.sort_by(f64::total_cmp);
    let median = openings[openings.len() / 2];
    let Some(shown) = per_point[p].iter().min_by(|a, b| {
        let key = |c: &DoubleContact| (c.opening_deg() - median).abs() + c.tilt_deg();
        key(a).total_cmp(&key(b))
    }) else {
        return Ok(false);
    };
    // In-plane axes: `up` is +z projected into the plane, `across` completes it.
    let m = shown.plane_normal();
    let up = (glam::DVec3::Z - m * m.z).normalize_or_zero();
    let across = up.cross(m);
    let at = |q: glam::DVec3| {
        let d = q - shown.fine;
        (d.dot(across) / d_l, d.dot(up) / d_l)
    };
    let mut drawing = base(
        "A fine held between two bed spheres (plane of the three centres)",
        "in-plane horizontal / d_l",
        "in-plane vertical / d_l",
    );
    drawing.equal_aspect = true;
    for (i, c) in shown.spheres.iter().enumerate() {
        let (cx, cy) = at(*c);
        let mut s = Series::new(
            format!("bed sphere {} (d_l)", i + 1),
            plot::circle_outline(cx, cy, r_l / d_l, 160),
            Style::Line,
        );
        s.colour = Some(7);
        drawing.series.push(s);
        let mut normal = Series::new(
            format!("contact normal {}", i + 1),
            vec![(0.0, 0.0), (cx, cy)],
            Style::Dashed,
        );
        normal.colour = Some(1 + i);
        drawing.series.push(normal);
    }
    let mut fine = Series::new(
        "fine (d_f = d_l/7)",
        plot::circle_outline(0.0, 0.0, r_f / d_l, 60),
        Style::Line,
    );
    fine.colour = Some(0);
    drawing.series.push(fine);
    let weight = 0.6 * shown.tilt_deg().to_radians().cos();
    let mut w = Series::new(
        "weight m_f g (its part in the plane, not to scale)",
        vec![(0.0, 0.0), (0.0, -weight)],
        Style::Line,
    );
    w.colour = Some(3);
    drawing.series.push(w);

    // The gap between the two holding spheres' surfaces, per Bo: 0 when they touch (the
    // fine sits in the crevice of a bed contact), d_f at most (a wider gap lets it through).
    let gap_df = |c: &DoubleContact| ((c.spheres[0] - c.spheres[1]).length() - d_l) / scales.d_f;
    let (width, bins) = (0.04, 25);
    let mut dist = base(
        "Gap between the two spheres that hold a fine (μ = 0.01)",
        "gap between the two sphere surfaces / d_f",
        "PDF (per d_f)",
    );
    dist.log_y = true;
    for (q, cs) in per_point.iter().enumerate() {
        if cs.len() < 50 {
            continue;
        }
        let mut counts = vec![0usize; bins];
        for c in cs {
            let b = (gap_df(c) / width).floor().max(0.0) as usize;
            counts[b.min(bins - 1)] += 1;
        }
        let n = cs.len() as f64;
        let mut s = Series::new(
            format!("Bo {} ({} traps)", fmt(bo[q]), cs.len()),
            (0..bins)
                .filter(|&b| counts[b] > 0)
                .map(|b| ((b as f64 + 0.5) * width, counts[b] as f64 / (n * width)))
                .collect(),
            Style::LinePoints,
        );
        s.colour = Some(q);
        dist.series.push(s);
    }

    let trapped = run.col("trapped")[p];
    let n2 = per_point[p].len();
    let share = |f: &dyn Fn(&DoubleContact) -> bool| {
        100.0 * per_point[p].iter().filter(|c| f(c)).count() as f64 / n2 as f64
    };
    let mut gaps: Vec<f64> = per_point[p].iter().map(gap_df).collect();
    gaps.sort_by(f64::total_cmp);
    let min_opening = 2.0 * (r_l / (r_l + r_f)).asin().to_degrees();
    out.heading(
        19,
        "A fine held between two bed spheres: one measured double-contact trap at the largest \
         Bo of figure 4 (μ = 0.01), drawn in the plane of its three centres; second, the gap \
         between the two holding spheres over every double-contact trap, per Bo.",
    );
    out.figure("fig19-double-contact.svg", &drawing)?;
    out.figure("fig19-sphere-gap.svg", &dist)?;
    out.text(&format!(
        "At Bo {}, μ 0.01, {n2} of the {} trapped fines rest on exactly two spheres. The gap \
         between those two spheres has median {} d_f (quartiles {}–{} d_f, of a \
         possible 0–1 d_f); {:.0} % of the fines sit where the two spheres nearly touch (gap \
         below 0.01 d_f), so the angle between their normals is close to its least, \
         {min_opening:.1}°. For {:.0} % the weight lies within 10° of the plane of the two \
         normals. The drawn fine has an angle of {:.1}° between its normals, with the weight \
         {:.1}° out of their plane.",
        fmt(bo[p]),
        trapped as u64,
        fmt(gaps[gaps.len() / 2]),
        fmt(gaps[gaps.len() / 4]),
        fmt(gaps[3 * gaps.len() / 4]),
        share(&|c| gap_df(c) < 0.01),
        share(&|c| c.tilt_deg() < 10.0),
        shown.opening_deg(),
        shown.tilt_deg(),
    ));
    Ok(true)
}

fn fig20(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.fig(20, false) else {
        return Ok(false);
    };
    let (xs, ys, values) = map(run, "single_contact_fraction", "trapped");
    let curve = MapCurve {
        label: "μ √(4Bo² − 1) = 1".into(),
        points: (0..200)
            .map(|i| 0.55 + (24.0 - 0.55) * i as f64 / 199.0)
            .map(|bo| (bo, 1.0 / (4.0 * bo * bo - 1.0).sqrt()))
            .collect(),
    };
    let svg = plot::heatmap_with_curve_svg(
        "Single-contact share of trapped fines over (Bo, μ)",
        "Bo",
        "μ",
        &xs,
        &ys,
        &values,
        "single-contact share",
        Some(&curve),
    )
    .map_err(|e| e.to_string())?;
    out.heading(20, "Share of trapped fines resting on exactly one bed sphere over the (Bo, μ) plane, with the static-equilibrium curve μ√(4Bo² − 1) = 1; hatched: fewer than 100 fines trapped.");
    out.svg("fig20-single-contact-map.svg", "single-contact share", svg)?;
    out.text("Above the curve a fine can rest on one sphere; below it a resting fine needs a second contact (docs/physics.md §11.5). Statement 13 of the agreement table counts the cells on the predicted side.");
    Ok(true)
}
