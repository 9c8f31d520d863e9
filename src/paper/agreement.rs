//! The agreement table: one row per statement of the study, each judged by a
//! numerical criterion computed from the published tables, never by eye.

use std::fmt::Write as _;

use super::fit::{line, spearman};
use super::supplementary::{Statement, note, sensitivities, shift};
use super::{Data, Run, fmt, numeric};

/// A clause's verdict: tested against its criterion, or not testable on this run (outside
/// the grid, or its figure missing).
#[derive(Clone, Copy, PartialEq)]
enum Verdict {
    Yes,
    No,
    Untested,
}

/// One clause of a statement: what it says, what we measure, the criterion (fixed in this
/// file, before any number is seen) and the verdict.
struct Clause {
    says: String,
    measured: String,
    criterion: String,
    verdict: Verdict,
}

impl Clause {
    fn tested(says: &str, measured: String, criterion: impl Into<String>, ok: bool) -> Self {
        Clause {
            says: says.into(),
            measured,
            criterion: criterion.into(),
            verdict: if ok { Verdict::Yes } else { Verdict::No },
        }
    }

    fn untested(says: &str, why: impl Into<String>) -> Self {
        Clause {
            says: says.into(),
            measured: why.into(),
            criterion: "—".into(),
            verdict: Verdict::Untested,
        }
    }
}

/// One statement of the study, split into its clauses; `why_not` names the likely causes
/// where a clause disagrees.
pub(super) struct Row {
    states: &'static str,
    clauses: Vec<Clause>,
    why_not: String,
}

impl Row {
    /// Agrees when every tested clause agrees; None when no clause could be tested.
    fn agrees(&self) -> Option<bool> {
        let tested: Vec<&Clause> = self
            .clauses
            .iter()
            .filter(|c| c.verdict != Verdict::Untested)
            .collect();
        (!tested.is_empty()).then(|| tested.iter().all(|c| c.verdict == Verdict::Yes))
    }
}

/// The two-sided 5 % threshold, in SE, for the worst of `m` comparisons (Bonferroni:
/// Φ⁻¹(1 − 0.025/m)): a clause judged by its worst step among many must not fail on the
/// noise of one of them (2 SE alone would flag one curve in three of eight steps).
fn family_z(m: usize) -> f64 {
    normal_quantile(1.0 - 0.025 / m.max(1) as f64)
}

/// Φ⁻¹(p) for 0 < p < 1 (Acklam's rational approximation, relative error < 1.2e-9, refined
/// by one Newton step on erfc; ample for a threshold quoted to 3 digits).
fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The spread between independent beds and releases of `col` at the sweep point (Bo, μ) of a
/// replicated run of the set (`replicates = N`): the realisation SD √max(0, SD² − mean
/// within²), the SD between replicates less the part their own errors explain, with the
/// number of replicates. `err(run, p)` is a point's within-run SE. None without such a run.
pub(super) fn realisation(
    data: &Data,
    bo: f64,
    mu: f64,
    col: &str,
    err: impl Fn(&Run, usize) -> f64,
) -> Option<(f64, usize)> {
    let run = data.runs.iter().find(|r| {
        r.scenario
            .swept
            .iter()
            .any(|s| s == crate::scene::REPLICATE)
    })?;
    let (b, m, y) = (run.col("Bo"), run.col("mu"), run.col(col));
    let points: Vec<usize> = (0..y.len())
        .filter(|&p| b[p] == bo && m[p] == mu && y[p].is_finite())
        .collect();
    let n = points.len();
    if n < 2 {
        return None;
    }
    let mean = points.iter().map(|&p| y[p]).sum::<f64>() / n as f64;
    let var = points.iter().map(|&p| (y[p] - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let within = points.iter().map(|&p| err(run, p).powi(2)).sum::<f64>() / n as f64;
    Some(((var - within).max(0.0).sqrt(), n))
}

/// The points of a replicated run: (Bo, μ, replicates), for the report's text.
fn anchors(data: &Data) -> Vec<(f64, f64, usize)> {
    let Some(run) = data.runs.iter().find(|r| {
        r.scenario
            .swept
            .iter()
            .any(|s| s == crate::scene::REPLICATE)
    }) else {
        return Vec::new();
    };
    let mut out: Vec<(f64, f64, usize)> = Vec::new();
    for (b, m) in run.col("Bo").into_iter().zip(run.col("mu")) {
        match out.iter_mut().find(|a| a.0 == b && a.1 == m) {
            Some(a) => a.2 += 1,
            None => out.push((b, m, 1)),
        }
    }
    out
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

/// Every statement of the study, tested clause by clause, in the study's order.
pub(super) fn rows(data: &Data) -> Vec<Row> {
    vec![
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
    ]
}

/// The report's opening summary (under 200 words): what was run, how the statements fare
/// and which clauses disagree.
pub(super) fn summary(rows: &[Row], data: &Data) -> String {
    let count = |v: Verdict| {
        rows.iter()
            .flat_map(|r| &r.clauses)
            .filter(|c| c.verdict == v)
            .count()
    };
    let agree = rows.iter().filter(|r| r.agrees() == Some(true)).count();
    let disagree: Vec<String> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.agrees() == Some(false))
        .map(|(i, r)| {
            let failing: Vec<&str> = r
                .clauses
                .iter()
                .filter(|c| c.verdict == Verdict::No)
                .map(|c| c.says.as_str())
                .collect();
            format!("{} ({})", i + 1, failing.join("; "))
        })
        .collect();
    let anchors = anchors(data);
    let percolation = data
        .runs
        .iter()
        .filter(|r| r.summary.column("inv_lambda").is_some())
        .count();
    let mut text = format!(
        "## Summary\n\n\
         Every figure of the study is regenerated from {} scenarios ({percolation} of them \
         percolation runs) and each of its 13 statements is split into clauses judged by a \
         criterion fixed before the numbers. {agree} statements agree in every tested clause; \
         of {} clauses, {} agree, {} do not and {} lie outside the grid. ",
        data.runs.len(),
        count(Verdict::Yes) + count(Verdict::No) + count(Verdict::Untested),
        count(Verdict::Yes),
        count(Verdict::No),
        count(Verdict::Untested),
    );
    if !anchors.is_empty() {
        let _ = write!(
            text,
            "Independent beds and releases ({} at each of {} anchor points) enter every \
             comparison with the study's own numbers. ",
            anchors.iter().map(|a| a.2).min().unwrap_or(0),
            anchors.len()
        );
    }
    if !disagree.is_empty() {
        let _ = write!(
            text,
            "The disagreements, by statement: {}; their likely causes are discussed after \
             the agreement table.",
            disagree.join("; ")
        );
    }
    text.push_str("\n\n");
    text
}

/// Writes the agreement table and the discussion of its disagreements.
/// The agreement section: one row per statement in the main text (`md`), the clauses with
/// what was measured and the criterion in the appendix (`appendix`), then the discussion of
/// the disagreements in the main text.
pub(super) fn section(rows: &[Row], data: &Data, md: &mut String, appendix: &mut String) {
    let anchors = anchors(data);
    md.push_str(
        "## Agreement with the study\n\n\
         Each statement of the study is split into its clauses, and each clause is judged \
         yes, no or untested by a criterion computed from the tables of the figure it names \
         (the study's scheme, synchronized Verlet at dt = 0.1 t_c, unless said otherwise). \
         The criteria are fixed in the code that writes the tables, not chosen after the \
         numbers. A statement agrees when every tested clause agrees; a clause outside our \
         grid is untested, not failed. Appendix A gives every clause with what was measured \
         and its criterion.\n\n\
         How the uncertainty enters:\n\n\
         - A comparison with one of the study's own numbers uses the combined uncertainty: \
           the within-run SE, the spread between independent beds and releases \
           (realisation), and, for λ, the spread between fit methods.",
    );
    if anchors.is_empty() {
        md.push_str(
            " No replicated run is in this set, so the realisation spread is left out and \
             such comparisons are overconfident.\n",
        );
    } else {
        let _ = writeln!(
            md,
            " The realisation spread is measured by the replicated run at {} anchor points \
             ({}), {} beds and releases each.",
            anchors.len(),
            anchors
                .iter()
                .map(|a| format!("Bo {}, μ {}", fmt(a.0), fmt(a.1)))
                .collect::<Vec<_>>()
                .join("; "),
            anchors.iter().map(|a| a.2).min().unwrap_or(0)
        );
    }
    md.push_str(
        "- A trend along one sweep (monotone, slopes, kinks) uses the within-run SE: every \
           point of the set shares one bed and one release draw, so a realisation shifts a \
           whole curve rather than its shape.\n\
         - A clause judged by the worst of m comparisons (the largest drop along a curve, \
           say) uses the two-sided 5 % family-wise threshold z_m = Φ⁻¹(1 − 0.025/m) \
           (Bonferroni) instead of 2 SE.\n\n\
         | # | the study states | verdict | clauses that do not agree |\n\
         |---|---|---|---|\n",
    );
    appendix.push_str(
        "## Appendix A. The statements clause by clause\n\n\
         | # | the study states | we measure (± 1 SE, n) | criterion | verdict |\n\
         |---|---|---|---|---|\n",
    );
    // A `|` inside a cell (|λ − 5.3|) would split it: GitHub Markdown reads `\|`.
    let cell = |s: &str| s.replace('|', "\\|");
    let letter = |k: usize| (b'a' + k as u8) as char;
    let (mut agree, mut disagree, mut none) = (0, 0, 0);
    let (mut c_yes, mut c_no, mut c_untested) = (0, 0, 0);
    let mut failing: Vec<String> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let yes = r
            .clauses
            .iter()
            .filter(|c| c.verdict == Verdict::Yes)
            .count();
        let no = r
            .clauses
            .iter()
            .filter(|c| c.verdict == Verdict::No)
            .count();
        let untested = r.clauses.len() - yes - no;
        let verdict = match r.agrees() {
            Some(true) => {
                agree += 1;
                "**yes**"
            }
            Some(false) => {
                disagree += 1;
                "**no**"
            }
            None => {
                none += 1;
                "not tested"
            }
        };
        c_yes += yes;
        c_no += no;
        c_untested += untested;
        let mut tally = format!("{yes} of {} tested clauses agree", yes + no);
        if untested > 0 {
            let _ = write!(tally, "; {untested} untested");
        }
        let _ = writeln!(
            appendix,
            "| **{}** | **{}** | | | {verdict} ({tally}) |",
            i + 1,
            cell(r.states)
        );
        let mut not_agreeing = Vec::new();
        for (k, c) in r.clauses.iter().enumerate() {
            let v = match c.verdict {
                Verdict::Yes => "yes",
                Verdict::No => {
                    failing.push(format!("{}{}", i + 1, letter(k)));
                    not_agreeing.push(format!("{}{}: {}", i + 1, letter(k), c.says));
                    "no"
                }
                Verdict::Untested => "untested",
            };
            let _ = writeln!(
                appendix,
                "| {}{} | {} | {} | {} | {v} |",
                i + 1,
                letter(k),
                cell(&c.says),
                cell(&c.measured),
                cell(&c.criterion)
            );
        }
        let _ = writeln!(
            md,
            "| **{}** | {} | {verdict} ({tally}) | {} |",
            i + 1,
            cell(r.states),
            if not_agreeing.is_empty() {
                "—".to_string()
            } else {
                cell(&not_agreeing.join("; "))
            }
        );
    }
    appendix.push('\n');
    let _ = writeln!(
        md,
        "\n{agree} statements agree in every tested clause, {disagree} disagree in at least \
         one, {none} could not be tested on this run. Of {} clauses, {c_yes} agree, {c_no} do \
         not ({}), and {c_untested} are untested.\n",
        c_yes + c_no + c_untested,
        if failing.is_empty() {
            "none".to_string()
        } else {
            failing.join(", ")
        }
    );
    if disagree > 0 {
        md.push_str("## Discussion: where a clause disagrees, and the likely causes\n\n");
        for (i, r) in rows.iter().enumerate() {
            if r.agrees() == Some(false) {
                let _ = writeln!(md, "- **{}.** {}", i + 1, r.why_not);
            }
        }
        md.push('\n');
    }
}

fn untested(states: &'static str, fig: u32) -> Row {
    Row {
        states,
        clauses: vec![Clause::untested(
            states,
            format!("— (figure {fig} not in this run)"),
        )],
        why_not: String::new(),
    }
}

fn row1(data: &Data) -> Row {
    let states = "Bo = 0, μ = 0.01: only a few fines are trapped (free sifting at R = 7).";
    let Some(run) = data.fig(8, false) else {
        return untested(states, 8);
    };
    let Some(p) = find(run, &[("Bo", 0.0), ("mu", 0.01)]) else {
        return untested(states, 8);
    };
    let n = run.count(p);
    let share = run.col("trapped")[p] / n;
    let se = (share * (1.0 - share) / n).sqrt();
    Row {
        states,
        clauses: vec![Clause::tested(
            "only a few fines are trapped",
            format!(
                "{} % ± {} % of the fines trapped (n = {n})",
                fmt(100.0 * share),
                fmt(100.0 * se)
            ),
            "trapped share + 2 SE < 5 %",
            share + 2.0 * se < 0.05,
        )],
        why_not: "more fines are held than \"a few\": the rolling resistance (μ_r = 0.5, its stiffness and damping are not stated by the study; §14.4) can stop fines without cohesion".into(),
    }
}

fn row2(data: &Data) -> Row {
    let states = "Bo = 24, μ = 0.01: λ = 5.3 d_l (63 % of the fines passing z0 trapped by z = −7.3 d_l, 95 % by −17.9 d_l).";
    let Some(run) = data.fig(8, false) else {
        return untested(states, 8);
    };
    let Some(p) = find(run, &[("Bo", 24.0), ("mu", 0.01)]) else {
        return untested(states, 8);
    };
    let lambda = run.col("lambda_dl")[p];
    let n = run.col("trapped_below")[p];
    let se = lambda / n.sqrt();
    // The realisation spread of λ at this point (independent beds and releases), and the
    // spread between the fit methods on the same fines: censored and truncated maximum
    // likelihood and the study's least squares on the histogram (half their range).
    let real = realisation(data, 24.0, 0.01, "lambda_dl", |r, q| {
        r.col("lambda_dl")[q] / r.col("trapped_below")[q].sqrt()
    });
    let ls = super::ls_lambda(run)[p].unwrap_or(f64::NAN);
    let fits: Vec<f64> = [lambda, run.col("lambda_truncated_dl")[p], ls]
        .into_iter()
        .filter(|x| x.is_finite())
        .collect();
    let fit_spread = 0.5
        * (fits.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - fits.iter().copied().fold(f64::INFINITY, f64::min));
    let real_sd = real.map_or(0.0, |r| r.0);
    let combined = (se * se + real_sd * real_sd + fit_spread * fit_spread).sqrt();
    // Empirical depths by which 63 % and 95 % of the fines that passed z0 are trapped.
    let mut quantiles = (f64::NAN, f64::NAN);
    if let Some(t) = run.table("fines.parquet") {
        let (point, z) = (
            numeric(&t, "point").unwrap_or_default(),
            numeric(&t, "z_dl").unwrap_or_default(),
        );
        let state = t.column_string("state").unwrap_or_default();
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
    let uncertainty = format!(
        "combined SE {} = within {} ⊕ realisation {} ⊕ fit methods {}",
        fmt(combined),
        fmt(se),
        real.map_or("— (no replicated run)".to_string(), |r| format!(
            "{} ({} beds)",
            fmt(r.0),
            r.1
        )),
        fmt(fit_spread)
    );
    let mut clauses = vec![Clause::tested(
        "λ = 5.3 d_l",
        format!(
            "λ = {} d_l (censored MLE, n = {n}; truncated MLE {}; the study's LS fit on our histogram {}); {uncertainty}",
            fmt(lambda),
            fmt(run.col("lambda_truncated_dl")[p]),
            fmt(ls),
        ),
        "|λ − 5.3| ≤ 2 combined SE",
        (lambda - 5.3).abs() <= 2.0 * combined,
    )];
    // The depths are z0 − λ and z0 − 3λ of the stated λ: each tests the exponential's shape
    // model-free, within the depth's own uncertainty (1× and 3× that of λ).
    for (says, q, stated, k) in [
        ("63 % trapped by z = −7.3 d_l", quantiles.0, -7.3, 1.0),
        ("95 % trapped by z = −17.9 d_l", quantiles.1, -17.9, 3.0),
    ] {
        clauses.push(if q.is_finite() {
            Clause::tested(
                says,
                format!(
                    "z = {} d_l (empirical quantile of the fines past z0)",
                    fmt(q)
                ),
                format!("|z − ({})| ≤ 2 × {k} combined SE of λ", fmt(stated)),
                (q - stated).abs() <= 2.0 * k * combined,
            )
        } else {
            Clause::untested(says, "— (fines.parquet not in this run)")
        });
    }
    Row {
        states,
        clauses,
        why_not: format!(
            "λ is {} combined SE from 5.3 ({} within-run SE alone); unstated parameters (rolling stiffness and damping, §14.4) and the release are the other candidates{}",
            fmt((lambda - 5.3) / combined),
            fmt((lambda - 5.3) / se),
            sensitivity(data, Statement::Lambda24, Some(5.3))
        ),
    }
}

fn row3(data: &Data) -> Row {
    let states = "d_l/λ increases monotonically with Bo for each μ ∈ {0.05, 0.1, 0.2, 0.3}; about linear above Bo ≈ 6 with similar slopes for all μ; for every case the 95 % trapping distance exceeds 5 d_l.";
    let Some(run) = data.fig(6, false) else {
        return untested(states, 6);
    };
    let mut drops = Vec::new();
    let mut steps = 0;
    let mut slopes = Vec::new();
    let mut r2s = Vec::new();
    for mu in levels(run, "mu") {
        let c = curve(run, "Bo", "inv_lambda", "inv_lambda_err", &[("mu", mu)]);
        drops.push(worst_drop(&c));
        steps += c.len().saturating_sub(1);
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
    let (lam, inv_err, inv) = (
        run.col("lambda_dl"),
        run.col("inv_lambda_err"),
        run.col("inv_lambda"),
    );
    // 3λ against 5 d_l, allowing 2 SE of λ (σ_λ = λ σ_{1/λ} / (1/λ)).
    let shortest = (0..lam.len())
        .filter(|&p| lam[p].is_finite())
        .map(|p| (3.0 * lam[p], 3.0 * lam[p] * inv_err[p] / inv[p]))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap_or((f64::NAN, f64::NAN));
    let worst = drops.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let z = family_z(steps);
    let min_r2 = r2s.iter().copied().fold(f64::INFINITY, f64::min);
    let bs: Vec<f64> = slopes.iter().map(|s| s.1).collect();
    let ratio = bs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        / bs.iter().copied().fold(f64::INFINITY, f64::min);
    Row {
        states,
        clauses: vec![
            Clause::tested(
                "d_l/λ increases monotonically with Bo for each μ",
                format!(
                    "largest drop between neighbouring Bo {} SE (negative: every step rises by at least that), {steps} steps",
                    fmt(worst)
                ),
                format!("no drop > z_m = {} SE (m = {steps})", fmt(z)),
                worst <= z,
            ),
            Clause::tested(
                "about linear above Bo ≈ 6",
                format!("linear fits for Bo ≥ 6: smallest R² {}", fmt(min_r2)),
                "R² ≥ 0.97 at every μ",
                min_r2 >= 0.97,
            ),
            Clause::tested(
                "similar slopes for all μ",
                format!(
                    "slopes {}; max/min {}",
                    slopes
                        .iter()
                        .map(|s| format!("μ {}: {} ± {}", fmt(s.0), fmt(s.1), fmt(s.2)))
                        .collect::<Vec<_>>()
                        .join(", "),
                    fmt(ratio)
                ),
                "slope max/min ≤ 1.5",
                ratio <= 1.5,
            ),
            Clause::tested(
                "for every case the 95 % trapping distance exceeds 5 d_l",
                format!(
                    "smallest 3λ {} ± {} d_l ({} points)",
                    fmt(shortest.0),
                    fmt(shortest.1),
                    lam.len()
                ),
                "every 3λ + 2 SE > 5 d_l",
                shortest.0 + 2.0 * shortest.1 > 5.0,
            ),
        ],
        why_not: format!(
            "{}{}",
            [
                (worst > z, "a drop along Bo"),
                (min_r2 < 0.97, "curvature above Bo = 6"),
                (ratio > 1.5, "the slope grows with μ"),
                (
                    shortest.0 + 2.0 * shortest.1 <= 5.0,
                    "at strong friction and cohesion λ < 5/3 d_l: fines stop in the top layer of the bed"
                ),
            ]
            .iter()
            .filter(|c| c.0)
            .map(|c| c.1)
            .collect::<Vec<_>>()
            .join("; "),
            sensitivity(data, Statement::Slope, None)
        ),
    }
}

fn row4(data: &Data) -> Row {
    let states = "d_l/λ increases with μ, with a kink at low μ that moves to smaller μ as Bo grows; above μ ≈ 0.3 it stops growing; above μ = 0.5 constant for Bo ≳ 1; for μ > 0.1 and Bo > 24 nearly every fine is trapped on entering the bed.";
    let Some(run) = data.fig(7, false) else {
        return untested(states, 7);
    };
    let mut drops = Vec::new();
    let mut steps = 0;
    let mut halves = Vec::new(); // (Bo, kink μ)
    let mut sat = Vec::new(); // (Bo, relative growth, growth in SE)
    for bo in levels(run, "Bo") {
        let c = curve(run, "mu", "inv_lambda", "inv_lambda_err", &[("Bo", bo)]);
        drops.push(worst_drop(&c));
        steps += c.len().saturating_sub(1);
        halves.push((bo, elbow(&c)));
        let at = |mu: f64| c.iter().find(|q| q.0 == mu);
        if let (Some(a), Some(b)) = (at(0.3), at(0.5)) {
            let se = (a.2 * a.2 + b.2 * b.2).sqrt().max(1e-300);
            sat.push((bo, (b.1 - a.1) / a.1, (b.1 - a.1) / se));
        }
    }
    let worst = drops.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let z = family_z(steps);
    let rho = spearman(
        &halves.iter().map(|h| h.0).collect::<Vec<_>>(),
        &halves.iter().map(|h| h.1).collect::<Vec<_>>(),
    )
    .unwrap_or(f64::NAN);
    let z_sat = family_z(sat.len());
    let max_growth = sat.iter().map(|s| s.2).fold(f64::NEG_INFINITY, f64::max);
    let grid_mu = levels(run, "mu").last().copied().unwrap_or(f64::NAN);
    // Trapped above z0 (within 2 d_l of the top) at the largest Bo of figure 8, μ > 0.1:
    // context for the clause at Bo > 24, which no grid of the set reaches.
    let (top_bo, entering) = data
        .fig(8, false)
        .map(|r7| {
            let top = levels(r7, "Bo").last().copied().unwrap_or(f64::NAN);
            let shares: Vec<f64> = (0..r7.summary.len())
                .filter(|&p| r7.col("Bo")[p] == top && r7.col("mu")[p] > 0.1)
                .map(|p| (r7.col("trapped")[p] - r7.col("trapped_below")[p]) / r7.count(p))
                .collect();
            (top, shares)
        })
        .unwrap_or((f64::NAN, Vec::new()));
    let min_enter = entering.iter().copied().fold(f64::INFINITY, f64::min);
    Row {
        states,
        clauses: vec![
            Clause::tested(
                "d_l/λ increases with μ",
                format!(
                    "largest drop with μ {} SE (negative: every step rises by at least that), {steps} steps",
                    fmt(worst)
                ),
                format!("no drop > z_m = {} SE (m = {steps})", fmt(z)),
                worst <= z,
            ),
            Clause::tested(
                "a kink at low μ that moves to smaller μ as Bo grows",
                format!(
                    "kink μ (largest drop of the slope on the μ grid) by Bo: {}; Spearman ρ {}",
                    halves
                        .iter()
                        .map(|h| format!("{}: {}", fmt(h.0), fmt(h.1)))
                        .collect::<Vec<_>>()
                        .join(", "),
                    fmt(rho)
                ),
                "ρ(Bo, kink μ) ≤ −0.7",
                rho <= -0.7,
            ),
            Clause::tested(
                "above μ ≈ 0.3 it stops growing",
                format!(
                    "growth from μ = 0.3 to 0.5 by Bo: {}",
                    sat.iter()
                        .map(|s| format!("{}: {} % ({} SE)", fmt(s.0), fmt(100.0 * s.1), fmt(s.2)))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                format!(
                    "no growth > z_m = {} SE (m = {}): no resolved growth",
                    fmt(z_sat),
                    sat.len()
                ),
                !sat.is_empty() && max_growth <= z_sat,
            ),
            Clause::untested(
                "above μ = 0.5 constant for Bo ≳ 1",
                format!("— (the μ grid ends at {})", fmt(grid_mu)),
            ),
            Clause::untested(
                "for μ > 0.1 and Bo > 24 nearly every fine is trapped on entering the bed",
                format!(
                    "— (the Bo grid ends at {}; there, at μ > 0.1, the smallest share trapped above z0 is {} %)",
                    fmt(top_bo),
                    fmt(100.0 * min_enter)
                ),
            ),
        ],
        why_not: format!(
            "d_l/λ keeps growing beyond μ = 0.3 here. A candidate is the rolling resistance \
             (spring and dashpot not stated, §14.4){}",
            rolling_at_low_friction(data)
        ),
    }
}

fn row5(data: &Data) -> Row {
    let states = "Stiffness: at Bo = 0, E has negligible influence; softer particles trap more, most at large Bo; the spread between Bo values shrinks as E grows.";
    let Some(run) = data.fig(9, false) else {
        return untested(states, 9);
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
    // "Negligible": no E's d_l/λ at Bo = 0 resolved from the baseline 10 MPa, the worst of
    // the m comparisons at the family-wise threshold.
    let base0 = c0.iter().find(|q| q.0 == 1e7).copied();
    let m0 = c0.len().saturating_sub(1);
    let z0 = family_z(m0);
    let worst0 = base0.map_or(f64::NAN, |b| {
        c0.iter()
            .map(|q| (q.1 - b.1).abs() / (q.2 * q.2 + b.2 * b.2).sqrt().max(1e-300))
            .fold(0.0, f64::max)
    });
    Row {
        states,
        clauses: vec![
            Clause::tested(
                "at Bo = 0, E has negligible influence",
                format!(
                    "range over E {} of mean {} ({} %); largest difference from 10 MPa {} SE",
                    fmt(spread0),
                    fmt(mean0),
                    fmt(100.0 * spread0 / mean0),
                    fmt(worst0)
                ),
                format!("no E resolved from 10 MPa: every difference ≤ z_m = {} SE (m = {m0})", fmt(z0)),
                worst0 <= z0,
            ),
            Clause::tested(
                "softer particles trap more",
                format!(
                    "Spearman ρ(E, d_l/λ) for Bo > 0: {}",
                    rhos.iter().map(|r| fmt(*r)).collect::<Vec<_>>().join(", ")
                ),
                "ρ ≤ −0.9 at every Bo > 0",
                !rhos.is_empty() && rhos.iter().all(|r| *r <= -0.9),
            ),
            Clause::tested(
                "most at large Bo",
                format!(
                    "d_l/λ at the softest over the stiffest E by Bo: {}",
                    ratios
                        .iter()
                        .map(|r| format!("{}: {}", fmt(r.0), fmt(r.1)))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                "soft/stiff ratio non-decreasing in Bo (±0.05)",
                !ratios.is_empty() && ratios.windows(2).all(|w| w[1].1 >= w[0].1 - 0.05),
            ),
            Clause::tested(
                "the spread between Bo values shrinks as E grows",
                format!(
                    "spread over Bo {} at {} MPa, {} at {} MPa",
                    fmt(s_soft),
                    fmt(soft / 1e6),
                    fmt(s_stiff),
                    fmt(stiff / 1e6)
                ),
                "spread smaller at the stiffest E",
                s_stiff < s_soft,
            ),
        ],
        why_not: "the contact time, and so dt = 0.1 t_c, follows E, and the rolling stiffness k_r = k_t a (§14.4, not stated by the study) scales with E as well".into(),
    }
}

fn row6(data: &Data) -> Row {
    let states = "DMT and JKR at equal surface energy (Bo_DMT for both) nearly collapse, JKR slightly higher; with the pull-off Bond number, JKR is clearly higher.";
    let Some(run) = data.fig(10, false) else {
        return untested(states, 10);
    };
    let (law, bo, inv, err) = (
        run.strs("law"),
        run.col("Bo"),
        run.col("inv_lambda"),
        run.col("inv_lambda_err"),
    );
    let mut same_sigma = Vec::new();
    let mut same_pull = Vec::new();
    let mut same_pull_raw = Vec::new();
    for b in levels(run, "Bo") {
        let at = |prefix: &str| (0..law.len()).find(|&p| bo[p] == b && law[p].starts_with(prefix));
        if let (Some(d), Some(j1), Some(j2)) =
            (at("dmt(bond"), at("jkr(bond_dmt"), at("jkr(bond ="))
        {
            let se1 = (err[d].powi(2) + err[j1].powi(2)).sqrt();
            let se2 = (err[d].powi(2) + err[j2].powi(2)).sqrt();
            same_sigma.push(((inv[j1] - inv[d]) / inv[d], (inv[j1] - inv[d]) / se1));
            same_pull.push(((inv[j2] - inv[d]) / inv[d], (inv[j2] - inv[d]) / se2));
            same_pull_raw.push((inv[j2] - inv[d], se2));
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
    let m = same_sigma.len();
    let z = family_z(m);
    let min_z1 = same_sigma.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    let min_z2 = same_pull.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    // The mean excess over its own SE (the points' SEs combined): Σ Δ / √(Σ se²).
    let mean_z2 = {
        let (sum, var) = same_pull_raw
            .iter()
            .fold((0.0, 0.0), |(s, v), (d, se)| (s + d, v + se * se));
        sum / var.sqrt().max(1e-300)
    };
    let tested = m > 0;
    Row {
        states,
        clauses: vec![
            // "Nearly collapse" is read against the statement's own contrast: the gap at
            // equal σ is smaller than the "clear" one at equal pull-off.
            Clause::tested(
                "at equal surface energy DMT and JKR nearly collapse",
                format!(
                    "JKR − DMT = {} % of DMT on average at equal σ, {} % at equal pull-off ({m} Bo values)",
                    fmt(100.0 * r1),
                    fmt(100.0 * r2)
                ),
                "mean gap at equal σ smaller than at equal pull-off",
                tested && r1.abs() < r2.abs(),
            ),
            Clause::tested(
                "JKR slightly higher (equal surface energy)",
                format!(
                    "mean excess {} SE; smallest {} SE",
                    fmt(z1),
                    fmt(min_z1)
                ),
                format!("mean excess > 0 and none below −z_m = −{} SE (m = {m})", fmt(z)),
                tested && r1 > 0.0 && min_z1 >= -z,
            ),
            // "Clearly higher": higher at every Bo, and the mean excess resolved.
            Clause::tested(
                "with the pull-off Bond number, JKR is clearly higher",
                format!(
                    "JKR − DMT = {} % on average; smallest excess {} SE over {m} Bo values; mean excess {} SE of the mean",
                    fmt(100.0 * r2),
                    fmt(min_z2),
                    fmt(mean_z2)
                ),
                "every excess > 0 and the mean excess > 2 SE of the mean",
                tested && min_z2 > 0.0 && mean_z2 > 2.0,
            ),
        ],
        why_not: "our JKR damping uses the Hertz stiffness (§14.3), the study's JKR damping is not stated".into(),
    }
}

fn row7(data: &Data) -> Row {
    let states = "e_eff = e_n at Bo = 0 for every speed; e_eff → e_n at high speed for every Bo; v_cr grows with Bo and falls with e_n and with E.";
    let (Some(r11), Some(r12)) = (data.fig(12, false), data.fig(13, false)) else {
        return untested(states, 12);
    };
    let Some(t) = r11.table("restitution.parquet") else {
        return untested(states, 12);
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
    // Strict monotonicity of v_cr along each axis of fig13's grid.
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
    let monotone = "strict monotonicity at every grid step (v_cr is a deterministic solution)";
    let points = format!("over {} (Bo, e_n, E) points", vcr.len());
    Row {
        states,
        clauses: vec![
            Clause::tested(
                "e_eff = e_n at Bo = 0 for every speed",
                format!(
                    "max |e_eff − e_n| = {:.1e} over {} speeds",
                    dev0,
                    point.iter().filter(|&&q| bo[q as usize] == 0.0).count()
                ),
                "deviation ≤ 1e-3 (the solver's tolerance)",
                dev0 <= 1e-3,
            ),
            Clause::tested(
                "e_eff → e_n at high speed for every Bo",
                format!("at the highest speed (3 v_g) |e_eff − e_n|/e_n ≤ {}", fmt(dev_high)),
                "≤ 10 % of e_n at 3 v_g",
                dev_high <= 0.1,
            ),
            Clause::tested("v_cr grows with Bo", points.clone(), monotone, grow_bo),
            Clause::tested("v_cr falls with e_n", points.clone(), monotone, fall_en),
            Clause::tested("v_cr falls with E", points, monotone, fall_e),
        ],
        why_not: "at the largest Bo the cohesive loss is still felt at 3 v_g (e_eff reaches e_n only asymptotically)".into(),
    }
}

fn row8(data: &Data) -> Row {
    let states = "The four two-particle behaviours (rebound; stick; slide and trap; slide and detach) for (Bo, e_n, μ) = (8, 0.8, 0.3), (8, 0.2, 0.3), (8, 0.2, 0.02), (3, 0.2, 0.02) after a 2 d_f fall.";
    let Some(run) = data.fig(11, false) else {
        return untested(states, 11);
    };
    let (ours, paper) = (run.strs("outcome"), run.strs("outcome_paper_drop"));
    let expected = [
        ("(8, 0.8, 0.3) rebounds", "rebound"),
        ("(8, 0.2, 0.3) sticks", "stick"),
        ("(8, 0.2, 0.02) slides and is trapped", "slide_trap"),
        ("(3, 0.2, 0.02) slides and detaches", "slide_detach"),
    ];
    let clauses = expected
        .iter()
        .enumerate()
        .map(|(k, (says, outcome))| match paper.get(k) {
            Some(at_paper) => Clause::tested(
                says,
                format!(
                    "after a 2 d_f fall: {at_paper}; after 0.25 d_f: {}",
                    ours.get(k).map_or("—", String::as_str)
                ),
                "the stated outcome at the stated 2 d_f fall",
                at_paper == outcome,
            ),
            None => Clause::untested(says, "— (no such point in this run)"),
        })
        .collect();
    Row {
        states,
        clauses,
        why_not: "at 2 d_f the normal impact speed (0.367 v_g) exceeds v_cr for Bo = 8, e_n = 0.2, so the fine rebounds: the stated geometry is inconsistent with the stated outcomes (docs/physics.md §10); at a 0.25 d_f fall the four behaviours appear".into(),
    }
}

fn row9(data: &Data) -> Row {
    let states = "The horizontal-speed PDF of free fines peaks near v_g/3.";
    let Some(run) = data.fig(14, false) else {
        return untested(states, 14);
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
        clauses: vec![Clause::tested(
            "the PDF peaks near v_g/3",
            format!(
                "peak at {} ± {} v_g (mean over n = {} points; range {} … {})",
                fmt(mean),
                fmt(se),
                peaks.len(),
                fmt(peaks.iter().copied().fold(f64::INFINITY, f64::min)),
                fmt(peaks.iter().copied().fold(f64::NEG_INFINITY, f64::max))
            ),
            "|mean peak − 1/3| ≤ 0.08 v_g (a quarter of 1/3; the histogram bins are ~0.03 v_g)",
            (mean - 1.0 / 3.0).abs() <= 0.08,
        )],
        why_not: "the peak sits elsewhere; the study's \"free\" may include in-contact samples (pdf_with_contacts in horizontal_velocity.parquet, §14.7)".into(),
    }
}

fn row10(data: &Data) -> Row {
    let states = "k d_l depends strongly on e_n and weakly on Bo.";
    let Some(run) = data.fig(16, false) else {
        return untested(states, 16);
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
        clauses: vec![Clause::tested(
            "k d_l depends strongly on e_n and weakly on Bo",
            format!(
                "relative range of k d_l over e_n (mean over {} Bo): {} %; over Bo (mean over {} e_n): {} %",
                over_en.len(),
                fmt(100.0 * a),
                over_bo.len(),
                fmt(100.0 * b)
            ),
            "range over e_n ≥ 2 × range over Bo",
            a >= 2.0 * b,
        )],
        why_not: "k d_l changes with Bo about as much as with e_n: cohesion shortens the descent and the count includes micro-rebounds of sliding fines (the debounced k_dl_debounced is in summary.parquet)".into(),
    }
}

fn row11(data: &Data) -> Row {
    let states = "d_l/λ against −k d_l ln(1 − P_t) has slope ≈ 1 at large Bo for e_n ∈ {0.4, 0.6, 0.8} (μ = 0.05), steeper at small Bo.";
    let Some(run) = data.fig(17, false) else {
        return untested(states, 17);
    };
    let mut clauses = Vec::new();
    let mut steeper = Vec::new();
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
        let (bl, sel) = line(&large).map_or((f64::NAN, f64::NAN), |f| (f.1, f.2));
        let bs = line(&small).map_or(f64::NAN, |f| f.1);
        clauses.push(Clause::tested(
            &format!("slope ≈ 1 at large Bo, e_n = {}", fmt(e)),
            format!(
                "slope {} ± {} (Bo ≥ 8, {} points)",
                fmt(bl),
                fmt(sel),
                large.len()
            ),
            "|slope − 1| ≤ max(2 SE, 0.2)",
            (bl - 1.0).abs() <= (2.0 * sel).max(0.2),
        ));
        steeper.push((e, bs, bl));
    }
    clauses.push(Clause::tested(
        "steeper at small Bo",
        steeper
            .iter()
            .map(|s| {
                format!(
                    "e_n {}: {} (Bo ≤ 4) against {}",
                    fmt(s.0),
                    fmt(s.1),
                    fmt(s.2)
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
        "slope for Bo ≤ 4 larger at every e_n",
        !steeper.is_empty() && steeper.iter().all(|s| s.1 > s.2),
    ));
    Row {
        states,
        clauses,
        why_not: "P_t counts v_hor of free fines only and uses the head-on v_cr, while real impacts are oblique".into(),
    }
}

fn row12(data: &Data) -> Row {
    let states = "Against μ̃ = μ√(4Bo² − 1) the kinks line up near μ̃ = 1, and above it the slope does not depend on Bo.";
    let Some(run) = data.fig(18, false) else {
        return untested(states, 18);
    };
    let mut kinks = Vec::new();
    let mut slopes = Vec::new();
    // Further out (μ̃ ≥ 5): context for 12b, not part of the statement.
    let mut far = Vec::new();
    for bo in levels(run, "Bo") {
        let c = curve(run, "mu", "inv_lambda", "inv_lambda_err", &[("Bo", bo)]);
        let k = (4.0 * bo * bo - 1.0).sqrt();
        let mu = elbow(&c);
        if mu.is_finite() {
            kinks.push((bo, mu, mu * k));
        }
        let beyond = |from: f64| -> Vec<(f64, f64)> {
            c.iter()
                .filter(|q| q.0 * k >= from)
                .map(|q| (q.0 * k, q.1))
                .collect()
        };
        if let Some((_, b, se, _)) = line(&beyond(1.0)) {
            slopes.push((bo, b, se));
        }
        if let Some((_, b, se, _)) = line(&beyond(5.0)) {
            far.push((bo, b, se));
        }
    }
    let list = |v: &[(f64, f64, f64)]| {
        v.iter()
            .map(|s| format!("Bo {}: {} ± {}", fmt(s.0), fmt(s.1), fmt(s.2)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let sd_log = |v: Vec<f64>| {
        let l: Vec<f64> = v.iter().map(|x| x.ln()).collect();
        let m = l.iter().sum::<f64>() / l.len().max(1) as f64;
        (l.iter().map(|x| (x - m).powi(2)).sum::<f64>() / l.len().max(1) as f64).sqrt()
    };
    let sd_mu = sd_log(kinks.iter().map(|k| k.1).collect());
    let sd_tilde = sd_log(kinks.iter().map(|k| k.2).collect());
    let near = !kinks.is_empty() && kinks.iter().all(|k| (0.3..=3.0).contains(&k.2));
    let bs: Vec<f64> = slopes.iter().map(|s| s.1).collect();
    let ratio = bs.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        / bs.iter().copied().fold(f64::INFINITY, f64::min);
    Row {
        states,
        clauses: vec![
            Clause::tested(
                "the kinks line up near μ̃ = 1",
                format!(
                    "kink μ̃ by Bo: {} (spread of ln: {} in μ̃, {} in μ)",
                    kinks
                        .iter()
                        .map(|k| format!("{}: {}", fmt(k.0), fmt(k.2)))
                        .collect::<Vec<_>>()
                        .join(", "),
                    fmt(sd_tilde),
                    fmt(sd_mu)
                ),
                "every kink at 0.3 ≤ μ̃ ≤ 3 and tighter in μ̃ than in μ (the kink is located only to the μ grid, up to a factor 2.5 apart)",
                near && sd_tilde < sd_mu,
            ),
            Clause::tested(
                "above μ̃ = 1 the slope does not depend on Bo",
                format!(
                    "slopes of d_l/λ against μ̃ above 1: {}; above 5: {}",
                    list(&slopes),
                    if far.is_empty() { "—".to_string() } else { list(&far) }
                ),
                "slope max/min ≤ 1.5",
                ratio <= 1.5,
            ),
        ],
        why_not: "the slopes above μ̃ = 1 differ by Bo here (12b lists them beside those above μ̃ = 5, where the kink no longer enters the fit)".into(),
    }
}

fn row13(data: &Data) -> Row {
    let states = "The single-contact share is high where friction and cohesion are both strong, and the curve μ√(4Bo² − 1) = 1 separates single- from double-contact trapping.";
    let Some(run) = data.fig(20, false) else {
        return untested(states, 20);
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
        clauses: vec![
            Clause::tested(
                "the single-contact share is high where friction and cohesion are both strong",
                format!(
                    "mean share at Bo ≥ 16, μ ≥ 0.2: {} ({} points)",
                    fmt(strong_mean),
                    strong.len()
                ),
                "mean share ≥ 0.8",
                !strong.is_empty() && strong_mean >= 0.8,
            ),
            Clause::tested(
                "μ√(4Bo² − 1) = 1 separates single- from double-contact trapping",
                format!(
                    "classifies {right} of {total} points (share > ½ ⇔ μ̃ ≥ 1): {} %",
                    fmt(100.0 * acc)
                ),
                "≥ 80 % of points on the predicted side",
                total > 0 && acc >= 0.8,
            ),
        ],
        why_not: "single-contact resting also needs the rolling and twisting springs below their caps (§14.5), which the static criterion of §11.5 ignores; points near the curve fall on either side".into(),
    }
}

/// What the rolling supplementary figures (S1 k_r, S2 γ_r, S6 μ_r) say of the rolling
/// resistance at μ = 0.1: the largest shift of d_l/λ at Bo 24 and of the Bo 8–24 slope, in
/// SE of the change. They do not reach μ ≥ 0.3, which the clause is about, so the sentence
/// says so.
fn rolling_at_low_friction(data: &Data) -> String {
    let mut worst: Option<f64> = None;
    let mut figures = Vec::new();
    for sens in sensitivities(data) {
        if ![1, 2, 6].contains(&sens.s.n) {
            continue;
        }
        let Some(d) = sens.default else { continue };
        figures.push(format!("S{}", sens.s.n));
        for sh in [shift(&sens.inv[2], d), shift(&sens.slope, d)]
            .into_iter()
            .flatten()
        {
            worst = Some(worst.map_or(sh.change_se, |w: f64| w.max(sh.change_se)));
        }
    }
    match worst {
        Some(w) => format!(
            ", but it moves d_l/λ by at most {} SE at μ = 0.1 (figures {}); whether it acts at \
             μ ≥ 0.3 is untested",
            fmt(w),
            figures.join(", ")
        ),
        None => ": it holds fines that friction alone would let slide".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_matches_tabulated_values() {
        // Φ⁻¹ to 9 digits from the standard normal table (Abramowitz & Stegun 26.2); the
        // approximation is good to ~1e-9 relative, so 1e-8 absolute can fail only on a bug.
        for (p, z) in [
            (0.5, 0.0),
            (0.975, 1.959963985),
            (1.0 - 0.025 / 4.0, 2.497705474),
            (0.01, -2.326347874),
            (1e-5, -4.264890794),
        ] {
            assert!(
                (normal_quantile(p) - z).abs() < 1e-8,
                "Φ⁻¹({p}) = {}",
                normal_quantile(p)
            );
        }
        // One comparison: the usual 1.96; more comparisons need more SE.
        assert!((family_z(1) - 1.959963985).abs() < 1e-8);
        assert!(family_z(32) > family_z(4) && family_z(4) > family_z(1));
    }
}
