//! The agreement table: one row per statement of the study, each judged by a
//! numerical criterion computed from the published tables, never by eye.

use std::fmt::Write as _;

use super::fit::{line, spearman};
use super::supplementary::{Statement, note};
use super::{Data, Run, fmt, numeric};

/// One row. `agrees` None = the statement cannot be tested on this run.
struct Row {
    states: &'static str,
    measured: String,
    criterion: String,
    agrees: Option<bool>,
    why_not: String,
}

/// The point of `run` whose columns equal `values` (exactly: the grids are literal lists).
fn find(run: &Run, values: &[(&str, f64)]) -> Option<usize> {
    let cols: Vec<Vec<f64>> = values.iter().map(|(c, _)| run.col(c)).collect();
    (0..run.summary.len()).find(|&p| {
        values
            .iter()
            .zip(&cols)
            .all(|((_, v), col)| (col[p] - v).abs() <= 1e-12 * v.abs().max(1.0))
    })
}

/// Distinct values of a column, ascending.
fn levels(run: &Run, col: &str) -> Vec<f64> {
    let mut v: Vec<f64> = run.col(col).into_iter().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// (x, y, SE) of `y` against `x` at fixed `fixed`, ascending in x.
fn curve(run: &Run, x: &str, y: &str, err: &str, fixed: &[(&str, f64)]) -> Vec<(f64, f64, f64)> {
    let (xs, ys, es) = (run.col(x), run.col(y), run.col(err));
    let cols: Vec<Vec<f64>> = fixed.iter().map(|(c, _)| run.col(c)).collect();
    let mut out: Vec<(f64, f64, f64)> = (0..xs.len())
        .filter(|&p| fixed.iter().zip(&cols).all(|((_, v), c)| c[p] == *v))
        .map(|p| (xs[p], ys[p], es[p]))
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Largest significant decrease along a curve, in combined SE (≤ 2 means "monotone within
/// the noise"); NaN if there are no steps.
fn worst_drop(c: &[(f64, f64, f64)]) -> f64 {
    c.windows(2)
        .map(|w| {
            let se = (w[0].2.powi(2) + w[1].2.powi(2)).sqrt().max(1e-300);
            (w[0].1 - w[1].1) / se
        })
        .fold(f64::NAN, f64::max)
}

/// The kink (elbow) of a rising curve: the interior grid point where the slope (on linear
/// x) drops the most from the segment before to the segment after; NaN with < 3 points.
fn elbow(c: &[(f64, f64, f64)]) -> f64 {
    c.windows(3)
        .map(|w| {
            let before = (w[1].1 - w[0].1) / (w[1].0 - w[0].0);
            let after = (w[2].1 - w[1].1) / (w[2].0 - w[1].0);
            (before - after, w[1].0)
        })
        .filter(|d| d.0.is_finite())
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map_or(f64::NAN, |d| d.1)
}

/// The supplementary figures' measured sensitivity of a statement, as a clause (empty
/// without them).
fn sensitivity(data: &Data, what: Statement, target: Option<f64>) -> String {
    let text = note(data, what, target);
    if text.is_empty() {
        text
    } else {
        format!("; {text}")
    }
}

fn yes_no(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

pub fn section(data: &Data, md: &mut String) {
    let rows = vec![
        row1(data),
        row2(data),
        row3(data),
        row4(data),
        row5(data),
        row6(data),
        row7(data),
        row8(data),
        row9(data),
        row10(data),
        row11(data),
        row12(data),
        row13(data),
    ];
    md.push_str(
        "## Agreement with the study\n\n\
         Each statement of the study is tested by the criterion in the third column, computed \
         from the tables of the figure named there (the study's scheme, synchronized Verlet at \
         dt = 0.1 t_c, unless said otherwise). SE is one standard error; n the number of \
         fines or points it rests on.\n\n\
         | # | the study states | we measure (± 1 SE, n) | agrees? (criterion) | why not, if not |\n\
         |---|---|---|---|---|\n",
    );
    let (mut yes, mut no, mut untested) = (0, 0, 0);
    for (i, r) in rows.iter().enumerate() {
        let verdict = match r.agrees {
            Some(true) => {
                yes += 1;
                "**yes**"
            }
            Some(false) => {
                no += 1;
                "**no**"
            }
            None => {
                untested += 1;
                "not tested"
            }
        };
        // A `|` inside a cell (|λ − 5.3|) would split it: GitHub Markdown reads `\|`.
        let cell = |s: &str| s.replace('|', "\\|");
        let _ = writeln!(
            md,
            "| {} | {} | {} | {verdict} ({}) | {} |",
            i + 1,
            cell(r.states),
            cell(&r.measured),
            cell(&r.criterion),
            if r.agrees == Some(true) {
                String::new()
            } else {
                cell(&r.why_not)
            }
        );
    }
    let _ = writeln!(
        md,
        "\n{yes} statements agree, {no} do not, {untested} could not be tested on this run.\n"
    );
}

fn untested(states: &'static str, fig: u32) -> Row {
    Row {
        states,
        measured: format!("— (figure {fig} not in this run)"),
        criterion: String::from("—"),
        agrees: None,
        why_not: String::new(),
    }
}

fn row1(data: &Data) -> Row {
    let states = "Bo = 0, μ = 0.01: only a few fines are trapped (free sifting at R = 7).";
    let Some(run) = data.fig(7, false) else {
        return untested(states, 7);
    };
    let Some(p) = find(run, &[("Bo", 0.0), ("mu", 0.01)]) else {
        return untested(states, 7);
    };
    let n = run.count(p);
    let share = run.col("trapped")[p] / n;
    let se = (share * (1.0 - share) / n).sqrt();
    Row {
        states,
        measured: format!("{} % ± {} % of the fines trapped (n = {n})", fmt(100.0 * share), fmt(100.0 * se)),
        criterion: "trapped share + 2 SE < 5 %".into(),
        agrees: Some(share + 2.0 * se < 0.05),
        why_not: "more fines are held than \"a few\": the rolling resistance (μ_r = 0.5, its stiffness and damping are not stated by the study; §14.4) can stop fines without cohesion".into(),
    }
}

fn row2(data: &Data) -> Row {
    let states = "Bo = 24, μ = 0.01: λ = 5.3 d_l (63 % of the fines passing z0 trapped by z = −7.3 d_l, 95 % by −17.9 d_l).";
    let Some(run) = data.fig(7, false) else {
        return untested(states, 7);
    };
    let Some(p) = find(run, &[("Bo", 24.0), ("mu", 0.01)]) else {
        return untested(states, 7);
    };
    let lambda = run.col("lambda_dl")[p];
    let n = run.col("trapped_below")[p];
    let se = lambda / n.sqrt();
    // Empirical depths by which 63 % and 95 % of the fines that passed z0 are trapped.
    let mut quantiles = (f64::NAN, f64::NAN);
    if let Some(t) = run.table("fines.parquet") {
        let (point, z) = (
            numeric(&t, "point").unwrap_or_default(),
            numeric(&t, "z_dl").unwrap_or_default(),
        );
        let state = match t.column("state").map(|c| &c.data) {
            Some(crate::tables::ColumnData::Str(v)) => v.clone(),
            _ => Vec::new(),
        };
        let mut depths: Vec<f64> = Vec::new();
        let mut passed = 0usize;
        for k in 0..point.len() {
            if point[k] as usize != p || z[k] >= -2.0 {
                continue;
            }
            passed += 1;
            if state.get(k).is_some_and(|s| s == "trapped") {
                depths.push(z[k]);
            }
        }
        depths.sort_by(|a, b| b.total_cmp(a));
        let q = |f: f64| {
            let i = (f * passed as f64).ceil() as usize;
            if i >= 1 && i <= depths.len() {
                depths[i - 1]
            } else {
                f64::NAN
            }
        };
        quantiles = (q(0.63), q(0.95));
    }
    let ls = super::ls_lambda(run)[p].unwrap_or(f64::NAN);
    Row {
        states,
        measured: format!(
            "λ = {} ± {} d_l (n = {n}; the study's LS fit on our histogram: {} d_l); 63 % by z = {} d_l, 95 % by {} d_l",
            fmt(lambda),
            fmt(se),
            fmt(ls),
            fmt(quantiles.0),
            fmt(quantiles.1)
        ),
        criterion: "|λ − 5.3| ≤ 2 SE".into(),
        agrees: Some((lambda - 5.3).abs() <= 2.0 * se),
        why_not: format!(
            "{} SE from 5.3; the study's LS fit on our histogram gives {} d_l, {}; unstated parameters (rolling stiffness and damping, §14.4) and the release are the other candidates{}",
            fmt((lambda - 5.3) / se),
            fmt(ls),
            if (ls - 5.3).abs() <= 2.0 * se {
                "within 2 SE of 5.3: the fitting method accounts for the difference"
            } else {
                "also outside 2 SE of 5.3: the fitting method does not account for it"
            },
            sensitivity(data, Statement::Lambda24, Some(5.3))
        ),
    }
}

fn row3(data: &Data) -> Row {
    let states = "d_l/λ increases monotonically with Bo for each μ ∈ {0.05, 0.1, 0.2, 0.3}; about linear above Bo ≈ 6 with similar slopes for all μ; for every case the 95 % trapping distance exceeds 5 d_l.";
    let Some(run) = data.fig(5, false) else {
        return untested(states, 5);
    };
    let mut drops = Vec::new();
    let mut slopes = Vec::new();
    let mut r2s = Vec::new();
    for mu in levels(run, "mu") {
        let c = curve(run, "Bo", "inv_lambda", "inv_lambda_err", &[("mu", mu)]);
        drops.push(worst_drop(&c));
        let above: Vec<(f64, f64)> = c
            .iter()
            .filter(|q| q.0 >= 6.0)
            .map(|q| (q.0, q.1))
            .collect();
        if let Some((_, b, se, r2)) = line(&above) {
            slopes.push((mu, b, se));
            r2s.push(r2);
        }
    }
    let lam = run.col("lambda_dl");
    let min95 = lam.iter().map(|l| 3.0 * l).fold(f64::INFINITY, f64::min);
    let worst = drops.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min_r2 = r2s.iter().copied().fold(f64::INFINITY, f64::min);
    let bs: Vec<f64> = slopes.iter().map(|s| s.1).collect();
    let ratio = bs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        / bs.iter().copied().fold(f64::INFINITY, f64::min);
    let mono = worst <= 2.0;
    let linear = min_r2 >= 0.97;
    let similar = ratio <= 1.5;
    let far = min95 > 5.0;
    Row {
        states,
        measured: format!(
            "largest drop between neighbouring Bo {} SE (negative: every step rises by at least that); linear fits for Bo ≥ 6: slopes {} (± SE), smallest R² {}; slope max/min {}; smallest 3λ {} d_l ({} points)",
            fmt(worst),
            slopes
                .iter()
                .map(|s| format!("μ {}: {} ± {}", fmt(s.0), fmt(s.1), fmt(s.2)))
                .collect::<Vec<_>>()
                .join(", "),
            fmt(min_r2),
            fmt(ratio),
            fmt(min95),
            lam.len()
        ),
        criterion: "no drop > 2 SE; R² ≥ 0.97; slope max/min ≤ 1.5; every 3λ > 5 d_l".into(),
        agrees: Some(mono && linear && similar && far),
        why_not: format!(
            "monotone {}, linear {}, similar slopes {}, 3λ > 5 d_l {}: the slope grows with μ here{}{}",
            yes_no(mono),
            yes_no(linear),
            yes_no(similar),
            yes_no(far),
            if far {
                ""
            } else {
                "; at strong friction and cohesion λ < 5/3 d_l (fines stop in the top layer)"
            },
            sensitivity(data, Statement::Slope, None)
        ),
    }
}

fn row4(data: &Data) -> Row {
    let states = "d_l/λ increases with μ, with a kink at low μ that moves to smaller μ as Bo grows; above μ ≈ 0.3 it stops growing; above μ = 0.5 constant for Bo ≳ 1; for μ > 0.1 and Bo > 24 nearly every fine is trapped on entering the bed.";
    let Some(run) = data.fig(6, false) else {
        return untested(states, 6);
    };
    let mut drops = Vec::new();
    let mut halves = Vec::new(); // (Bo, kink μ)
    let mut sat = Vec::new();
    for bo in levels(run, "Bo") {
        let c = curve(run, "mu", "inv_lambda", "inv_lambda_err", &[("Bo", bo)]);
        drops.push(worst_drop(&c));
        halves.push((bo, elbow(&c)));
        let at = |mu: f64| c.iter().find(|q| q.0 == mu).map(|q| q.1);
        if let (Some(a), Some(b)) = (at(0.3), at(0.5)) {
            // Relative to the value at μ = 0.3, where the growth starts.
            sat.push((bo, (b - a) / a));
        }
    }
    let worst = drops.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let rho = spearman(
        &halves.iter().map(|h| h.0).collect::<Vec<_>>(),
        &halves.iter().map(|h| h.1).collect::<Vec<_>>(),
    )
    .unwrap_or(f64::NAN);
    let max_sat = sat.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
    // "Trapped on entering": trapped above z0 (within 2 d_l of the top), Bo = 24, μ ≥ 0.2.
    let entering: Vec<f64> = data
        .fig(7, false)
        .map(|r7| {
            (0..r7.summary.len())
                .filter(|&p| r7.col("Bo")[p] == 24.0 && r7.col("mu")[p] > 0.1)
                .map(|p| (r7.col("trapped")[p] - r7.col("trapped_below")[p]) / r7.count(p))
                .collect()
        })
        .unwrap_or_default();
    let min_enter = entering.iter().copied().fold(f64::INFINITY, f64::min);
    let (a, b, c, d) = (worst <= 2.0, rho <= -0.7, max_sat <= 0.1, min_enter >= 0.9);
    Row {
        states,
        measured: format!(
            "largest drop with μ {} SE (negative: every step rises by at least that); kink μ (largest drop of the slope on the μ grid) by Bo: {} (Spearman ρ {}); growth from μ = 0.3 to 0.5: up to {} %; Bo = 24, μ > 0.1: smallest share trapped above z0 {} %; μ > 0.5 not in the grid",
            fmt(worst),
            halves.iter().map(|h| format!("{}: {}", fmt(h.0), fmt(h.1))).collect::<Vec<_>>().join(", "),
            fmt(rho),
            fmt(100.0 * max_sat),
            fmt(100.0 * min_enter)
        ),
        criterion: "no drop > 2 SE; ρ(Bo, kink μ) ≤ −0.7; growth 0.3 → 0.5 ≤ 10 % at every Bo; ≥ 90 % trapped above z0 at Bo = 24, μ > 0.1 (μ > 0.5 untested)".into(),
        agrees: Some(a && b && c && d),
        why_not: format!(
            "monotone {}, kink moves {}, saturation {}, trapped on entry {}; our grid ends at μ = 0.5 and Bo = 24, so \"constant above μ = 0.5\" and \"Bo > 24\" are read at the grid's edge",
            yes_no(a), yes_no(b), yes_no(c), yes_no(d)
        ),
    }
}

fn row5(data: &Data) -> Row {
    let states = "Stiffness: at Bo = 0, E has negligible influence; softer particles trap more, most at large Bo; the spread between Bo values shrinks as E grows.";
    let Some(run) = data.fig(8, false) else {
        return untested(states, 8);
    };
    let es = levels(run, "E");
    let c0 = curve(run, "E", "inv_lambda", "inv_lambda_err", &[("Bo", 0.0)]);
    let mean0 = c0.iter().map(|q| q.1).sum::<f64>() / c0.len().max(1) as f64;
    let spread0 = c0.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max)
        - c0.iter().map(|q| q.1).fold(f64::INFINITY, f64::min);
    let mut rhos = Vec::new();
    let mut ratios = Vec::new();
    for bo in levels(run, "Bo").into_iter().filter(|b| *b > 0.0) {
        let c = curve(run, "E", "inv_lambda", "inv_lambda_err", &[("Bo", bo)]);
        rhos.push(
            spearman(
                &c.iter().map(|q| q.0).collect::<Vec<_>>(),
                &c.iter().map(|q| q.1).collect::<Vec<_>>(),
            )
            .unwrap_or(f64::NAN),
        );
        if let (Some(f), Some(l)) = (c.first(), c.last()) {
            ratios.push((bo, f.1 / l.1));
        }
    }
    let spread_at = |e: f64| {
        let c = curve(run, "Bo", "inv_lambda", "inv_lambda_err", &[("E", e)]);
        c.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max)
            - c.iter().map(|q| q.1).fold(f64::INFINITY, f64::min)
    };
    let (soft, stiff) = (
        es.first().copied().unwrap_or(f64::NAN),
        es.last().copied().unwrap_or(f64::NAN),
    );
    let (s_soft, s_stiff) = (spread_at(soft), spread_at(stiff));
    // "Negligible": every E's d_l/λ at Bo = 0 within 2 combined SE of the baseline 10 MPa.
    let base0 = c0.iter().find(|q| q.0 == 1e7).copied();
    let worst0 = base0.map_or(f64::NAN, |b| {
        c0.iter()
            .map(|q| (q.1 - b.1).abs() / (q.2 * q.2 + b.2 * b.2).sqrt().max(1e-300))
            .fold(0.0, f64::max)
    });
    let a = worst0 <= 2.0;
    let b = rhos.iter().all(|r| *r <= -0.9);
    let c = ratios.windows(2).all(|w| w[1].1 >= w[0].1 - 0.05) && !ratios.is_empty();
    let d = s_stiff < s_soft;
    Row {
        states,
        measured: format!(
            "Bo = 0: range over E {} of mean {}, largest difference from 10 MPa {} SE; Spearman ρ(E, d_l/λ) for Bo > 0: {}; d_l/λ at the softest over the stiffest E by Bo: {}; spread over Bo {} at {} MPa, {} at {} MPa",
            fmt(spread0), fmt(mean0), fmt(worst0),
            rhos.iter().map(|r| fmt(*r)).collect::<Vec<_>>().join(", "),
            ratios.iter().map(|r| format!("{}: {}", fmt(r.0), fmt(r.1))).collect::<Vec<_>>().join(", "),
            fmt(s_soft), fmt(soft / 1e6), fmt(s_stiff), fmt(stiff / 1e6)
        ),
        criterion: "Bo = 0: every E within 2 SE of 10 MPa; ρ ≤ −0.9 at every Bo > 0; soft/stiff ratio non-decreasing in Bo (±0.05); spread smaller at the stiffest E".into(),
        agrees: Some(a && b && c && d),
        why_not: format!(
            "E negligible at Bo = 0 {}, softer traps more {}, most at large Bo {}, spread shrinks {}; the contact time, and so dt = 0.1 t_c, follows E, and the rolling stiffness k_r = k_t a (§14.4, not stated by the study) scales with E as well",
            yes_no(a), yes_no(b), yes_no(c), yes_no(d)
        ),
    }
}

fn row6(data: &Data) -> Row {
    let states = "DMT and JKR at equal surface energy (Bo_DMT for both) nearly collapse, JKR slightly higher; with the pull-off Bond number, JKR is clearly higher.";
    let Some(run) = data.fig(9, false) else {
        return untested(states, 9);
    };
    let (law, bo, inv, err) = (
        run.strs("law"),
        run.col("Bo"),
        run.col("inv_lambda"),
        run.col("inv_lambda_err"),
    );
    let mut same_sigma = Vec::new();
    let mut same_pull = Vec::new();
    for b in levels(run, "Bo") {
        let at = |prefix: &str| (0..law.len()).find(|&p| bo[p] == b && law[p].starts_with(prefix));
        if let (Some(d), Some(j1), Some(j2)) =
            (at("dmt(bond"), at("jkr(bond_dmt"), at("jkr(bond ="))
        {
            let se1 = (err[d].powi(2) + err[j1].powi(2)).sqrt();
            let se2 = (err[d].powi(2) + err[j2].powi(2)).sqrt();
            same_sigma.push(((inv[j1] - inv[d]) / inv[d], (inv[j1] - inv[d]) / se1));
            same_pull.push(((inv[j2] - inv[d]) / inv[d], (inv[j2] - inv[d]) / se2));
        }
    }
    let mean = |v: &[(f64, f64)], i: usize| {
        v.iter()
            .map(|x| if i == 0 { x.0 } else { x.1 })
            .sum::<f64>()
            / v.len().max(1) as f64
    };
    let (r1, z1, r2) = (
        mean(&same_sigma, 0),
        mean(&same_sigma, 1),
        mean(&same_pull, 0),
    );
    let min_z2 = same_pull.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    let a = (0.0..=0.15).contains(&r1) && same_sigma.iter().all(|x| x.1 >= -2.0);
    let b = r2 > 0.15 && min_z2 > 2.0;
    Row {
        states,
        measured: format!(
            "same σ: JKR − DMT = {} % of DMT on average ({} SE; {} Bo values); same pull-off: {} % (smallest excess {} SE)",
            fmt(100.0 * r1), fmt(z1), same_sigma.len(), fmt(100.0 * r2), fmt(min_z2)
        ),
        criterion: "same σ: mean relative difference in [0, 15 %] and none below −2 SE; same pull-off: mean > 15 % and every excess > 2 SE".into(),
        agrees: Some(a && b),
        why_not: format!("collapse at equal σ {}, JKR clearly higher at equal pull-off {}; our JKR damping uses the Hertz stiffness (§14.3), the study's JKR damping is not stated", yes_no(a), yes_no(b)),
    }
}

fn row7(data: &Data) -> Row {
    let states = "e_eff = e_n at Bo = 0 for every speed; e_eff → e_n at high speed for every Bo; v_cr grows with Bo and falls with e_n and with E.";
    let (Some(r11), Some(r12)) = (data.fig(11, false), data.fig(12, false)) else {
        return untested(states, 11);
    };
    let Some(t) = r11.table("restitution.parquet") else {
        return untested(states, 11);
    };
    let (point, v, e) = (
        numeric(&t, "point").unwrap_or_default(),
        numeric(&t, "v0_vg").unwrap_or_default(),
        numeric(&t, "e_eff").unwrap_or_default(),
    );
    let bo = r11.col("Bo");
    let en = r11.col("e_n");
    let mut dev0: f64 = 0.0;
    let mut dev_high: f64 = 0.0;
    for p in 0..bo.len() {
        let rows: Vec<usize> = (0..point.len())
            .filter(|&k| point[k] as usize == p)
            .collect();
        if bo[p] == 0.0 {
            dev0 = rows
                .iter()
                .map(|&k| (e[k] - en[p]).abs())
                .fold(dev0, f64::max);
        }
        if let Some(&k) = rows.iter().max_by(|&&a, &&b| v[a].total_cmp(&v[b])) {
            dev_high = dev_high.max((e[k] - en[p]).abs() / en[p]);
        }
    }
    // Strict monotonicity of v_cr along each axis of fig12's grid.
    let (e12, en12, bo12, vcr) = (
        r12.col("E"),
        r12.col("e_n"),
        r12.col("Bo"),
        r12.col("v_cr_ms"),
    );
    let mut grow_bo = true;
    let mut fall_en = true;
    let mut fall_e = true;
    for p in 0..vcr.len() {
        for q in 0..vcr.len() {
            let same = |a: &[f64]| a[p] == a[q];
            if same(&e12) && same(&en12) && bo12[q] > bo12[p] && vcr[q] <= vcr[p] {
                grow_bo = false;
            }
            if same(&e12) && same(&bo12) && en12[q] > en12[p] && vcr[q] >= vcr[p] {
                fall_en = false;
            }
            if same(&en12) && same(&bo12) && e12[q] > e12[p] && vcr[q] >= vcr[p] {
                fall_e = false;
            }
        }
    }
    let a = dev0 <= 1e-3;
    let b = dev_high <= 0.1;
    Row {
        states,
        measured: format!(
            "Bo = 0: max |e_eff − e_n| = {:.1e} over {} speeds; at the highest speed (3 v_g) |e_eff − e_n|/e_n ≤ {} for every Bo; v_cr over {} (Bo, e_n, E) points: grows with Bo {}, falls with e_n {}, falls with E {}",
            dev0, point.iter().filter(|&&q| bo[q as usize] == 0.0).count(), fmt(dev_high), vcr.len(),
            yes_no(grow_bo), yes_no(fall_en), yes_no(fall_e)
        ),
        criterion: "Bo = 0 deviation ≤ 1e-3 (the solver's tolerance); ≤ 10 % of e_n at 3 v_g; strict monotonicity at every grid step".into(),
        agrees: Some(a && b && grow_bo && fall_en && fall_e),
        why_not: format!("e_eff = e_n at Bo 0 {}, high-speed limit {}: at the largest Bo the cohesive loss is still felt at 3 v_g (e_eff reaches e_n only asymptotically)", yes_no(a), yes_no(b)),
    }
}

fn row8(data: &Data) -> Row {
    let states = "The four two-particle behaviours (rebound; stick; slide and trap; slide and detach) for (Bo, e_n, μ) = (8, 0.8, 0.3), (8, 0.2, 0.3), (8, 0.2, 0.02), (3, 0.2, 0.02) after a 2 d_f fall.";
    let Some(run) = data.fig(10, false) else {
        return untested(states, 10);
    };
    let (ours, paper) = (run.strs("outcome"), run.strs("outcome_paper_drop"));
    let expected = ["rebound", "stick", "slide_trap", "slide_detach"];
    let at_scenario = ours
        .iter()
        .zip(expected)
        .filter(|(a, b)| a.as_str() == *b)
        .count();
    let at_paper = paper
        .iter()
        .zip(expected)
        .filter(|(a, b)| a.as_str() == *b)
        .count();
    Row {
        states,
        measured: format!(
            "after a 2 d_f fall: {} ({at_paper} of 4 as stated); after 0.25 d_f: {} ({at_scenario} of 4)",
            paper.join(", "),
            ours.join(", ")
        ),
        criterion: "all four outcomes as stated, at the stated 2 d_f fall".into(),
        agrees: Some(at_paper == 4),
        why_not: "at 2 d_f the normal impact speed (0.367 v_g) exceeds v_cr for Bo = 8, e_n = 0.2, so the fine rebounds: the stated geometry is inconsistent with the stated outcomes (docs/physics.md §10); at a 0.25 d_f fall the four behaviours appear".into(),
    }
}

fn row9(data: &Data) -> Row {
    let states = "The horizontal-speed PDF of free fines peaks near v_g/3.";
    let Some(run) = data.fig(13, false) else {
        return untested(states, 13);
    };
    let peaks: Vec<f64> = run
        .col("v_hor_peak_vg")
        .into_iter()
        .filter(|x| x.is_finite())
        .collect();
    let n = peaks.len() as f64;
    let mean = peaks.iter().sum::<f64>() / n;
    let se =
        (peaks.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0) / n).sqrt();
    Row {
        states,
        measured: format!("peak at {} ± {} v_g (mean over n = {} points; range {} … {})", fmt(mean), fmt(se), peaks.len(),
            fmt(peaks.iter().copied().fold(f64::INFINITY, f64::min)), fmt(peaks.iter().copied().fold(f64::NEG_INFINITY, f64::max))),
        criterion: "|mean peak − 1/3| ≤ 0.08 v_g (a quarter of 1/3; the histogram bins are ~0.03 v_g)".into(),
        agrees: Some((mean - 1.0 / 3.0).abs() <= 0.08),
        why_not: "the peak sits elsewhere; the study's \"free\" may include in-contact samples (pdf_with_contacts in horizontal_velocity.parquet, §14.7)".into(),
    }
}

fn row10(data: &Data) -> Row {
    let states = "k d_l depends strongly on e_n and weakly on Bo.";
    let Some(run) = data.fig(15, false) else {
        return untested(states, 15);
    };
    let rel_range = |c: &[(f64, f64, f64)]| {
        let ys: Vec<f64> = c.iter().map(|q| q.1).filter(|y| y.is_finite()).collect();
        let mean = ys.iter().sum::<f64>() / ys.len().max(1) as f64;
        (ys.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - ys.iter().copied().fold(f64::INFINITY, f64::min))
            / mean
    };
    let over_en: Vec<f64> = levels(run, "Bo")
        .into_iter()
        .map(|b| rel_range(&curve(run, "e_n", "k_dl", "-", &[("Bo", b)])))
        .collect();
    let over_bo: Vec<f64> = levels(run, "e_n")
        .into_iter()
        .map(|e| rel_range(&curve(run, "Bo", "k_dl", "-", &[("e_n", e)])))
        .collect();
    let m = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (a, b) = (m(&over_en), m(&over_bo));
    Row {
        states,
        measured: format!("relative range of k d_l over e_n (mean over {} Bo): {} %; over Bo (mean over {} e_n): {} %", over_en.len(), fmt(100.0 * a), over_bo.len(), fmt(100.0 * b)),
        criterion: "range over e_n ≥ 2 × range over Bo".into(),
        agrees: Some(a >= 2.0 * b),
        why_not: "k d_l changes with Bo about as much as with e_n: cohesion shortens the descent and the count includes micro-rebounds of sliding fines (the debounced k_dl_debounced is in summary.parquet)".into(),
    }
}

fn row11(data: &Data) -> Row {
    let states = "d_l/λ against −k d_l ln(1 − P_t) has slope ≈ 1 at large Bo for e_n ∈ {0.4, 0.6, 0.8} (μ = 0.05), steeper at small Bo.";
    let Some(run) = data.fig(16, false) else {
        return untested(states, 16);
    };
    let mut parts = Vec::new();
    let mut ok_large = true;
    let mut ok_small = true;
    for e in levels(run, "e_n") {
        let c = curve(run, "Bo", "collision_prediction", "-", &[("e_n", e)]);
        let inv = curve(run, "Bo", "inv_lambda", "-", &[("e_n", e)]);
        let pts: Vec<(f64, f64, f64)> = c.iter().zip(&inv).map(|(a, b)| (a.0, a.1, b.1)).collect();
        let large: Vec<(f64, f64)> = pts
            .iter()
            .filter(|q| q.0 >= 8.0)
            .map(|q| (q.1, q.2))
            .collect();
        let small: Vec<(f64, f64)> = pts
            .iter()
            .filter(|q| q.0 <= 4.0)
            .map(|q| (q.1, q.2))
            .collect();
        let fl = line(&large);
        let fs = line(&small);
        let (bl, sel) = fl.map_or((f64::NAN, f64::NAN), |f| (f.1, f.2));
        let bs = fs.map_or(f64::NAN, |f| f.1);
        ok_large &= (bl - 1.0).abs() <= (2.0 * sel).max(0.2);
        ok_small &= bs > bl;
        parts.push(format!(
            "e_n {}: slope {} ± {} (Bo ≥ 8), {} (Bo ≤ 4)",
            fmt(e),
            fmt(bl),
            fmt(sel),
            fmt(bs)
        ));
    }
    Row {
        states,
        measured: parts.join("; "),
        criterion: "|slope − 1| ≤ max(2 SE, 0.2) for Bo ≥ 8 at every e_n; slope for Bo ≤ 4 larger"
            .into(),
        agrees: Some(ok_large && ok_small),
        why_not: format!(
            "slope ≈ 1 at large Bo {}, steeper at small Bo {}; P_t counts v_hor of free fines only and uses the head-on v_cr, while real impacts are oblique",
            yes_no(ok_large),
            yes_no(ok_small)
        ),
    }
}

fn row12(data: &Data) -> Row {
    let states = "Against μ̃ = μ√(4Bo² − 1) the kinks line up near μ̃ = 1, and above it the slope does not depend on Bo.";
    let Some(run) = data.fig(17, false) else {
        return untested(states, 17);
    };
    let mut kinks = Vec::new();
    let mut slopes = Vec::new();
    for bo in levels(run, "Bo") {
        let c = curve(run, "mu", "inv_lambda", "inv_lambda_err", &[("Bo", bo)]);
        let k = (4.0 * bo * bo - 1.0).sqrt();
        let mu = elbow(&c);
        if mu.is_finite() {
            kinks.push((bo, mu, mu * k));
        }
        let above: Vec<(f64, f64)> = c
            .iter()
            .filter(|q| q.0 * k >= 1.0)
            .map(|q| (q.0 * k, q.1))
            .collect();
        if let Some((_, b, se, _)) = line(&above) {
            slopes.push((bo, b, se));
        }
    }
    let sd_log = |v: Vec<f64>| {
        let l: Vec<f64> = v.iter().map(|x| x.ln()).collect();
        let m = l.iter().sum::<f64>() / l.len().max(1) as f64;
        (l.iter().map(|x| (x - m).powi(2)).sum::<f64>() / l.len().max(1) as f64).sqrt()
    };
    let sd_mu = sd_log(kinks.iter().map(|k| k.1).collect());
    let sd_tilde = sd_log(kinks.iter().map(|k| k.2).collect());
    let near = kinks.iter().all(|k| (0.3..=3.0).contains(&k.2));
    let bs: Vec<f64> = slopes.iter().map(|s| s.1).collect();
    let ratio = bs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        / bs.iter().copied().fold(f64::INFINITY, f64::min);
    let a = near && sd_tilde < sd_mu;
    let b = ratio <= 1.5;
    Row {
        states,
        measured: format!(
            "kink μ̃ by Bo: {} (spread of ln: {} in μ̃, {} in μ); slopes of d_l/λ against μ̃ above 1: {}",
            kinks
                .iter()
                .map(|k| format!("{}: {}", fmt(k.0), fmt(k.2)))
                .collect::<Vec<_>>()
                .join(", "),
            fmt(sd_tilde),
            fmt(sd_mu),
            slopes
                .iter()
                .map(|s| format!("Bo {}: {} ± {}", fmt(s.0), fmt(s.1), fmt(s.2)))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        criterion: "every kink at 0.3 ≤ μ̃ ≤ 3 and tighter in μ̃ than in μ; slope max/min ≤ 1.5"
            .into(),
        agrees: Some(a && b),
        why_not: format!(
            "kinks line up near μ̃ = 1 {}, same slope above {}; the kink is located only to the μ grid's resolution (7 values, up to a factor 2.5 apart)",
            yes_no(a),
            yes_no(b)
        ),
    }
}

fn row13(data: &Data) -> Row {
    let states = "The single-contact share is high where friction and cohesion are both strong, and the curve μ√(4Bo² − 1) = 1 separates single- from double-contact trapping.";
    let Some(run) = data.fig(18, false) else {
        return untested(states, 18);
    };
    let (bo, mu, share, trapped) = (
        run.col("Bo"),
        run.col("mu"),
        run.col("single_contact_fraction"),
        run.col("trapped"),
    );
    let mut right = 0usize;
    let mut total = 0usize;
    let mut strong = Vec::new();
    for p in 0..bo.len() {
        if trapped[p] < 100.0 || !share[p].is_finite() {
            continue;
        }
        let tilde = mu[p] * (4.0 * bo[p] * bo[p] - 1.0).max(0.0).sqrt();
        total += 1;
        if (tilde >= 1.0) == (share[p] > 0.5) {
            right += 1;
        }
        if bo[p] >= 16.0 && mu[p] >= 0.2 {
            strong.push(share[p]);
        }
    }
    let acc = right as f64 / total.max(1) as f64;
    let strong_mean = strong.iter().sum::<f64>() / strong.len().max(1) as f64;
    Row {
        states,
        measured: format!(
            "mean share at Bo ≥ 16, μ ≥ 0.2: {} ({} points); μ̃ = 1 classifies {right} of {total} points (share > ½ ⇔ μ̃ ≥ 1): {} %",
            fmt(strong_mean), strong.len(), fmt(100.0 * acc)
        ),
        criterion: "mean share ≥ 0.8 where both are strong; ≥ 80 % of points on the predicted side".into(),
        agrees: Some(strong_mean >= 0.8 && acc >= 0.8),
        why_not: "single-contact resting also needs the rolling and twisting springs below their caps (§14.5), which the static criterion of §11.5 ignores; points near the curve fall on either side".into(),
    }
}
