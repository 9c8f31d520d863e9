//! The study's mechanism measured directly: the share of impacts below z0 slower than the
//! fixed-sphere v_cr (`measure impact_speed`, docs/physics.md §11.8), beside the study's proxy
//! P_t (the horizontal speed of free fines, §11.4), at the points of figures 14–17.

use std::fmt::Write as _;

use super::figures::{add_groups, base, grouped};
use super::out::Out;
use super::{Data, Run, fmt};
use crate::report::plot::{Series, Style};

/// The scenario of this section.
pub(super) const SCENARIO: &str = "mechanism-impact-speeds";

/// One e_n's cohesive points: (e_n, (prediction with S, d_l/λ), (prediction with P_t, d_l/λ)).
type Curves = (f64, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// −k d_l ln(1 − p): the collisional prediction of d_l/λ when a share p of collisions traps
/// (§11.4).
fn prediction(k_dl: f64, p: f64) -> f64 {
    -k_dl * (1.0 - p).ln()
}

/// The least-squares slope through the origin of y on x over the finite pairs, and how many.
fn slope(pairs: &[(f64, f64)]) -> (f64, usize) {
    let finite: Vec<&(f64, f64)> = pairs
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let sxy: f64 = finite.iter().map(|(x, y)| x * y).sum();
    let sxx: f64 = finite.iter().map(|(x, _)| x * x).sum();
    (sxy / sxx, finite.len())
}

/// The row of `run` at (e_n, Bo), if any.
fn row_at(run: &Run, e_n: f64, bo: f64) -> Option<usize> {
    let (en, b) = (run.col("e_n"), run.col("Bo"));
    (0..en.len()).find(|&p| en[p] == e_n && b[p] == bo)
}

/// Writes the section; `false` when the run is missing.
pub(super) fn write(data: &Data, out: &mut Out) -> Result<bool, String> {
    let Some(run) = data.runs.iter().find(|r| r.scenario.name == SCENARIO) else {
        return Ok(false);
    };
    let fig15 = data.fig(15, false);
    out.text(
        "## The mechanism measured: impacts slower than v_cr\n\n\
         Figures 15–17 follow the study's collision model: a collision traps with probability P_t, \
         which the study estimates as the share of free fines' *horizontal* speeds below the head-on \
         critical velocity v_cr. The impacts themselves can be measured instead. S is the share of the \
         impacts below z0 whose *normal* approach speed is below v_cr of a fixed bed sphere (the \
         fine's own mass; docs/physics.md §11.8). It is measured at the same 21 points, on the same \
         bed, release and law as figure 15 (scenario `mechanism-impact-speeds`).",
    );
    figure(run, fig15, out)?;

    let (by_en, same_runs, compared) = table(run, fig15, out);
    discussion(run, &by_en, (same_runs, compared), out);
    Ok(true)
}

/// S and the study's P_t against Bo, one colour per e_n.
fn figure(run: &Run, fig15: Option<&Run>, out: &mut Out) -> Result<(), String> {
    let mut fig = base(
        "Share of impacts slower than v_cr, μ = 0.05",
        "Bo",
        "share of collisions",
    );
    let s_groups = grouped(run, "e_n", "Bo", "impact_slower_than_v_cr", "-");
    add_groups(&mut fig, &s_groups, "S, e_n", Style::LinePoints, "", 0);
    if let Some(f14) = fig15 {
        let p_groups = grouped(f14, "e_n", "Bo", "p_t", "-");
        for (i, (v, pts)) in p_groups.iter().enumerate() {
            let mut s = Series::new(
                format!("P_t, e_n = {}", fmt(*v)),
                pts.iter().map(|p| (p.0, p.1)).collect(),
                Style::Dashed,
            );
            s.colour = Some(i);
            fig.series.push(s);
        }
    }
    let _ = writeln!(
        out.md,
        "### Impacts slower than v_cr. Solid: S, the share of impacts below z0 with a normal \
         speed below v_cr. Dashed: the study's P_t of figure 15. Against Bo, one colour per e_n \
         (μ = 0.05).\n"
    );
    out.figure("mechanism-impact-speeds.svg", &fig)?;
    Ok(())
}

/// The per-point table; returns each e_n's cohesive points (for the slopes) and how many
/// points have the same trapped count as figure 15's run, of how many compared.
fn table(run: &Run, fig15: Option<&Run>, out: &mut Out) -> (Vec<Curves>, usize, usize) {
    let (en, bo) = (run.col("e_n"), run.col("Bo"));
    let (s, median_vcr, impacts) = (
        run.col("impact_slower_than_v_cr"),
        run.col("impact_speed_median_vcr"),
        run.col("impacts_below_z0"),
    );
    let (inv, trapped) = (run.col("inv_lambda"), run.col("trapped_below"));
    let mut md = String::from(
        "| e_n | Bo | impacts below z0 | median v_n / v_cr | S | P_t | k d_l | d_l/λ | −k d_l ln(1 − S) | −k d_l ln(1 − P_t) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut same_runs = 0;
    let mut compared = 0;
    let mut by_en: Vec<Curves> = Vec::new();
    for p in 0..run.summary.len() {
        let other = fig15.and_then(|f| row_at(f, en[p], bo[p]).map(|q| (f, q)));
        let (p_t, k) = other.map_or((f64::NAN, f64::NAN), |(f, q)| {
            (f.col("p_t")[q], f.col("k_dl")[q])
        });
        if let Some((f, q)) = other {
            compared += 1;
            if f.col("trapped_below")[q] == trapped[p] {
                same_runs += 1;
            }
        }
        let (by_s, by_p) = (prediction(k, s[p]), prediction(k, p_t));
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            fmt(en[p]),
            fmt(bo[p]),
            impacts[p],
            if median_vcr[p].is_finite() {
                fmt(median_vcr[p])
            } else {
                "—".into()
            },
            fmt(s[p]),
            fmt(p_t),
            fmt(k),
            fmt(inv[p]),
            fmt(by_s),
            fmt(by_p)
        );
        if bo[p] > 0.0 {
            let i = match by_en.iter().position(|g| g.0 == en[p]) {
                Some(i) => i,
                None => {
                    by_en.push((en[p], Vec::new(), Vec::new()));
                    by_en.len() - 1
                }
            };
            by_en[i].1.push((by_s, inv[p]));
            by_en[i].2.push((by_p, inv[p]));
        }
    }
    out.text(&md);
    (by_en, same_runs, compared)
}

/// How well each share predicts d_l/λ (slopes, point-by-point ratios, the smallest Bo), and
/// the consistency with figure 15's runs.
fn discussion(run: &Run, by_en: &[Curves], (same_runs, compared): (usize, usize), out: &mut Out) {
    let (s, bo) = (run.col("impact_slower_than_v_cr"), run.col("Bo"));
    let slopes: Vec<String> = by_en
        .iter()
        .map(|(e, with_s, with_p)| {
            let ((a, n), (b, _)) = (slope(with_s), slope(with_p));
            format!(
                "e_n = {}: {} with S, {} with P_t ({n} points)",
                fmt(*e),
                fmt(a),
                fmt(b)
            )
        })
        .collect();
    // measured / predicted over the cohesive points, per prediction: the slope hides how it
    // moves with Bo.
    let ratio_range = |which: fn(&Curves) -> &Vec<(f64, f64)>| {
        let r: Vec<f64> = by_en
            .iter()
            .flat_map(|g| which(g).iter().map(|(x, y)| y / x))
            .filter(|r| r.is_finite())
            .collect();
        (
            r.iter().copied().fold(f64::INFINITY, f64::min),
            r.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (s_lo, s_hi) = ratio_range(|g| &g.1);
    let (p_lo, p_hi) = ratio_range(|g| &g.2);
    // At the smallest cohesive Bo of each e_n (the curves' first points).
    let first = |which: usize| -> Vec<f64> {
        by_en
            .iter()
            .filter_map(|g| {
                let pts = if which == 0 { &g.1 } else { &g.2 };
                pts.first().map(|(x, y)| y / x)
            })
            .collect()
    };
    let (s_first, p_first) = (first(0), first(1));
    let low = if !s_first.is_empty()
        && s_first.iter().all(|&r| r < 1.0)
        && p_first.iter().all(|&r| r > 1.0)
    {
        format!(
            " At the smallest cohesive Bo the measured d_l/λ is below the prediction with S \
             (×{}) and above the one with P_t (×{}): there, many impacts are slower than v_cr \
             but do not trap, and the horizontal-speed proxy misses trapping.",
            s_first
                .iter()
                .map(|&r| fmt(r))
                .collect::<Vec<_>>()
                .join(", "),
            p_first
                .iter()
                .map(|&r| fmt(r))
                .collect::<Vec<_>>()
                .join(", ")
        )
    } else {
        String::new()
    };
    let s_cohesive: Vec<f64> = (0..s.len())
        .filter(|&p| bo[p] > 0.0)
        .map(|p| s[p])
        .collect();
    out.text(&format!(
        "Over the cohesive points S lies between {} and {}. The slopes of the measured d_l/λ on the \
         two predictions (least squares through the origin, Bo > 0) are: {}. A slope of 1 means \
         that the model's trapping share explains the measured trapping length. Above 1, fines \
         are trapped more often than the head-on picture allows: by pores, friction and \
         rolling resistance. Below 1, fewer impacts stick than are slow enough to: an oblique \
         impact slower than v_cr in its normal component can still slide or roll off. The \
         slopes are set by the large values at high Bo. Point by point, the measured d_l/λ is \
         {} … {} times the prediction with S and {} … {} times the one with P_t.{low} \
         Consistency: the engine runs are figure 15's with a different recorder, and their \
         counts of fines trapped below z0 agree at {same_runs} of {compared} points.",
        fmt(s_cohesive.iter().copied().fold(f64::INFINITY, f64::min)),
        fmt(s_cohesive.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
        slopes.join("; "),
        fmt(s_lo),
        fmt(s_hi),
        fmt(p_lo),
        fmt(p_hi),
    ));
}

#[cfg(test)]
mod tests {
    #[test]
    fn slope_through_the_origin() {
        let (a, n) = super::slope(&[(1.0, 2.0), (2.0, 4.0), (f64::NAN, 1.0)]);
        assert_eq!(n, 2);
        assert!((a - 2.0).abs() < 1e-15);
        assert!((super::prediction(2.0, 0.5) - 2.0 * std::f64::consts::LN_2).abs() < 1e-15);
    }
}
