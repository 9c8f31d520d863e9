//! Supplementary figures S1–S7: the headline statements against the contact parameters the
//! study does not give (S1–S4), its time step (S5), its rolling friction (S6) and the reading
//! of its normal dashpot (S7) ("where a statement depends on a parameter the study does
//! not give, add a figure that shows how the statement changes with that parameter").
//!
//! Each `figSn-…` scenario sweeps one unstated parameter (docs/physics.md §4–§6, §14.4) at
//! the points the statements rest on: d_l/λ against Bo at μ = 0.1 (Bo 0, 8, 24; figure 6,
//! row 3) and λ at Bo 24, μ = 0.01 (figure 8, row 2). Its default variant is the set's own
//! scene, so those points are figure 6's and figure 8's cache entries. The sentences and the
//! notes of statements 2 and 3 say how far each statement moves across the parameter's range, in
//! units of its SE.

// Points are indexed across parallel summary columns; iterators over one of them would hide that.
#![allow(clippy::needless_range_loop)]

use std::fmt::Write as _;

use super::out::Out;
use super::{Data, Run, fmt};
use crate::report::plot::{ErrorBars, Figure, Series, Style};

/// One supplementary figure: the swept `let` and how its values read.
pub(crate) struct Supplement {
    pub n: u32,
    /// The swept `let` of its scenario (a summary column).
    pub column: &'static str,
    /// The parameter, as the text names it, and its symbol.
    pub parameter: &'static str,
    pub symbol: &'static str,
    /// The column's text at the set's default (the shared points).
    pub default: &'static str,
    /// What the default is, for the legend.
    pub default_is: &'static str,
    /// Whether the study leaves the parameter unstated (S1–S4, S7): only those are offered as
    /// causes of a disagreement (a stated one, varied to show the study's sensitivity, is
    /// not a candidate for what the study might have used).
    pub unstated: bool,
    pub caption: &'static str,
}

pub(crate) const ALL: [Supplement; 7] = [
    Supplement {
        n: 1,
        unstated: true,
        column: "rolling",
        parameter: "rolling stiffness k_r",
        symbol: "k_r",
        default: "sds(friction = 0.5)",
        default_is: "k_r = k_t a (default)",
        caption: "d_l/λ against Bo at μ = 0.1 (lines) and at Bo = 24, μ = 0.01 (single \
                  points) for three rolling springs: percolate's default k_r = k_t a (the \
                  contact's Mindlin spring, 41–121 N/m for a fine resting at Bo 0–24) and the \
                  constants 25 and 400 N/m (¼ and 4 × the 100 N/m of docs/physics.md §5), each \
                  with a half-critical rolling dashpot (±1 SE). The study does not give k_r.",
    },
    Supplement {
        n: 2,
        unstated: true,
        column: "rolling",
        parameter: "rolling damping γ_r",
        symbol: "γ_r",
        default: "sds(friction = 0.5)",
        default_is: "γ_r half critical (default)",
        caption: "d_l/λ against Bo at μ = 0.1 (lines) and at Bo = 24, μ = 0.01 (single \
                  points) for three rolling dashpots: none (γ_r = 0), percolate's default \
                  (half of critical for the contact's k_r, 3.3·10⁻³ N s/m for a fine resting \
                  at Bo 8) and a constant 6.6·10⁻³ N s/m (twice that) (±1 SE). The study does \
                  not give γ_r.",
    },
    Supplement {
        n: 3,
        unstated: true,
        column: "tangential_damping",
        parameter: "tangential damping x_γt",
        symbol: "x_γt",
        default: "0",
        default_is: "x_γt = 0 (default)",
        caption: "d_l/λ against Bo at μ = 0.1 (lines) and at Bo = 24, μ = 0.01 (single \
                  points) without (x_γt = 0, percolate's default and the study group's LAMMPS \
                  deck) and with (x_γt = 1, the LAMMPS examples) tangential damping \
                  η_t = x_γt η_n (docs/physics.md §4; ±1 SE). The study does not give x_γt.",
    },
    Supplement {
        n: 4,
        unstated: true,
        column: "twisting",
        parameter: "twisting stiffness k_tw",
        symbol: "k_tw",
        default: "marshall",
        default_is: "k_tw = 4 G_eff a³ (default)",
        caption: "d_l/λ against Bo at μ = 0.1 (lines) and at Bo = 24, μ = 0.01 (single \
                  points) for the two twisting springs of docs/physics.md §6: Marshall's \
                  k_tw = 4 G_eff a³ (percolate's default) and LAMMPS's 0.5·8 G_eff a², which is \
                  unstable at dt = 0.1 t_c and so sits at its cap (±1 SE). The study does not \
                  give k_tw.",
    },
    Supplement {
        n: 5,
        unstated: false,
        column: "dt_tc",
        parameter: "time step dt of the study's scheme",
        symbol: "dt",
        default: "0.1",
        default_is: "dt = 0.1 t_c (the study's)",
        caption: "d_l/λ against Bo at μ = 0.1 (lines) and at Bo = 24, μ = 0.01 (single \
                  points) with the study's synchronized scheme at dt = 0.05, 0.1 (the study's \
                  step) and 0.2 t_c (±1 SE). How far the study's numbers carry its \
                  time-discretisation error.",
    },
    Supplement {
        n: 6,
        unstated: false,
        column: "mu_r",
        parameter: "rolling friction μ_r",
        symbol: "μ_r",
        default: "0.5",
        default_is: "μ_r = 0.5 (the study's)",
        caption: "d_l/λ against Bo at μ = 0.1 (lines) and at Bo = 24, μ = 0.01 (single \
                  points) for the SDS rolling friction μ_r = 0.25, 0.5 (the study's value) and \
                  1 (±1 SE): whether trapping is limited by the rolling cap.",
    },
    Supplement {
        n: 7,
        unstated: true,
        column: "dashpot",
        parameter: "damping variant",
        symbol: "η_n",
        default: "restitution(0.8)",
        default_is: "η_n = C δ^{1/4} (default)",
        caption: "d_l/λ against Bo at μ = 0.1 (lines) and at Bo = 24, μ = 0.01 (single \
                  points) for the two readings of LAMMPS's `damping coeff_restitution` at \
                  e_n = 0.8 (docs/physics.md §3.2): the dashpot η_n = C δ^{1/4} from the Hertz \
                  stiffness alone (percolate's default) and the one from the net DMT force, \
                  η_n = damp √(m max(0, K δ^{3/2} − F_c)/δ), which is zero until the Hertz \
                  force exceeds the pull-off force and is the same law at Bo = 0 (±1 SE). The \
                  study does not say which it used.",
    },
];

/// The run of supplementary figure `n`.
fn run_of<'a>(data: &'a Data, n: u32) -> Option<&'a Run<'a>> {
    data.runs.iter().find(|r| r.supplement == Some(n))
}

/// The swept parameter's value at point `p`, as text (a model's canonical text or a number).
fn value_text(run: &Run, column: &str, p: usize) -> String {
    let text = run.strs(column);
    if !text[p].is_empty() {
        return text[p].clone();
    }
    fmt(run.col(column)[p])
}

/// The part of a point's identity the supplementary sweeps add: empty at the set's default,
/// so that a default point and the study figure's copy of it are one point.
pub(crate) fn identity(run: &Run, p: usize) -> String {
    let mut columns: Vec<&str> = ALL.iter().map(|s| s.column).collect();
    columns.dedup();
    columns
        .into_iter()
        .filter(|c| run.scenario.swept.iter().any(|s| s == c))
        .map(|c| value_text(run, c, p))
        .filter(|v| ALL.iter().all(|s| s.default != v.as_str()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The swept supplementary parameter of point `p` for its label (`k_r = 25 N/m`), if any.
pub(crate) fn label_part(run: &Run, p: usize) -> Option<String> {
    let s = ALL
        .iter()
        .find(|s| Some(s.n) == run.supplement)
        .or_else(|| {
            ALL.iter()
                .find(|s| run.scenario.swept.iter().any(|c| c == s.column))
        })?;
    run.scenario
        .swept
        .iter()
        .any(|c| c == s.column)
        .then(|| variant_name(s, &value_text(run, s.column, p)))
}

/// Readable names of the canonical texts' parameters: (key, symbol, SI unit).
const NAMES: [(&str, &str, &str); 3] = [
    ("stiffness", "k_r", " N/m"),
    ("damping", "γ_r", " N s/m"),
    (
        "lammps_stiffness = true",
        "LAMMPS's k_tw = 0.5·8 G_eff a²",
        "",
    ),
];

/// Readable names of the models a supplementary sweep sets beside the default's.
const MODEL_NAMES: [(&str, &str); 1] = [("restitution_net", "η_n from the net DMT force")];

/// A readable name of a variant: `sds(friction = 0.5, stiffness = 25)` (the canonical text,
/// SI values) → `k_r = 25 N/m`; the default → the supplement's `default_is`.
fn variant_name(s: &Supplement, text: &str) -> String {
    if text == s.default {
        return s.default_is.to_string();
    }
    let Some(open) = text.find('(') else {
        return format!("{} = {text}", s.symbol);
    };
    // Another model than the default's (`restitution_net(0.8)` beside `restitution(0.8)`):
    // its readable name, or its text.
    if s.default
        .find('(')
        .is_some_and(|d| s.default[..d] != text[..open])
    {
        return MODEL_NAMES
            .iter()
            .find(|(model, _)| *model == &text[..open])
            .map_or_else(|| text.to_string(), |(_, name)| name.to_string());
    }
    let inner = text[open + 1..].trim_end_matches(')');
    let parts: Vec<String> = inner
        .split(", ")
        .filter(|a| !a.starts_with("friction"))
        .map(|a| {
            for (key, symbol, unit) in NAMES {
                if a == key {
                    return symbol.to_string();
                }
                if let Some(value) = a.strip_prefix(key).and_then(|r| r.strip_prefix(" = ")) {
                    return format!("{symbol} = {value}{unit}");
                }
            }
            a.to_string()
        })
        .collect();
    if parts.is_empty() {
        text.to_string()
    } else {
        parts.join(", ")
    }
}

/// A value with its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Value {
    pub v: f64,
    pub se: f64,
}

/// How far a statement's number moves across the variants: the range, and the largest
/// change from the default variant in units of the combined SE √(SE² + SE_default²). The
/// variants share the bed and the release draw, so their errors are correlated and this SE
/// overstates that of the difference: the ratio is a conservative (small) one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Shift {
    pub lo: f64,
    pub hi: f64,
    /// Largest |variant − default| and the same in combined SE.
    pub change: f64,
    pub change_se: f64,
    /// The default's value and its SE.
    pub default: f64,
    pub se: f64,
}

/// [`Shift`] over `values` (index `default` is the default); None without a finite default
/// and at least one other finite value.
pub(crate) fn shift(values: &[Value], default: usize) -> Option<Shift> {
    let d = *values.get(default)?;
    if !(d.v.is_finite() && d.se.is_finite()) {
        return None;
    }
    let finite: Vec<Value> = values
        .iter()
        .copied()
        .filter(|x| x.v.is_finite() && x.se.is_finite())
        .collect();
    if finite.len() < 2 {
        return None;
    }
    let lo = finite.iter().map(|x| x.v).fold(f64::INFINITY, f64::min);
    let hi = finite.iter().map(|x| x.v).fold(f64::NEG_INFINITY, f64::max);
    let (mut change, mut change_se) = (0.0f64, 0.0f64);
    for x in &finite {
        let delta = (x.v - d.v).abs();
        let se = (x.se * x.se + d.se * d.se).sqrt();
        if delta >= change {
            change = delta;
            change_se = if se > 0.0 { delta / se } else { f64::INFINITY };
        }
    }
    Some(Shift {
        lo,
        hi,
        change,
        change_se,
        default: d.v,
        se: d.se,
    })
}

/// The statements' numbers of one supplementary run, per variant (in the sweep's order).
pub(crate) struct Sensitivity {
    pub s: &'static Supplement,
    pub variants: Vec<String>,
    pub default: Option<usize>,
    /// d_l/λ at Bo 0, 8, 24 (μ = 0.1).
    pub inv: [Vec<Value>; 3],
    /// Slope of d_l/λ between Bo 8 and 24 at μ = 0.1 (the linear part of figure 6).
    pub slope: Vec<Value>,
    /// λ (d_l) at Bo 24, μ = 0.01, SE λ/√n (row 2).
    pub lambda: Vec<Value>,
}

const BO: [f64; 3] = [0.0, 8.0, 24.0];

fn sensitivity(data: &Data, s: &'static Supplement) -> Option<Sensitivity> {
    let run = run_of(data, s.n)?;
    let n = run.summary.len();
    let (bo, mu) = (run.col("Bo"), run.col("mu"));
    let (inv, err, lam, below) = (
        run.col("inv_lambda"),
        run.col("inv_lambda_err"),
        run.col("lambda_dl"),
        run.col("trapped_below"),
    );
    let mut variants: Vec<String> = Vec::new();
    for p in 0..n {
        let v = value_text(run, s.column, p);
        if !variants.contains(&v) {
            variants.push(v);
        }
    }
    let at = |variant: &str, b: f64, m: f64| {
        (0..n).find(|&p| value_text(run, s.column, p) == variant && bo[p] == b && mu[p] == m)
    };
    let nan = Value {
        v: f64::NAN,
        se: f64::NAN,
    };
    let inv_at = |variant: &str, b: f64, m: f64| {
        at(variant, b, m).map_or(nan, |p| Value {
            v: inv[p],
            se: err[p],
        })
    };
    let per = |b: f64| {
        variants
            .iter()
            .map(|v| inv_at(v, b, 0.1))
            .collect::<Vec<_>>()
    };
    let inv3 = [per(BO[0]), per(BO[1]), per(BO[2])];
    let slope = (0..variants.len())
        .map(|i| {
            let (a, b) = (inv3[1][i], inv3[2][i]);
            Value {
                v: (b.v - a.v) / (BO[2] - BO[1]),
                se: (a.se * a.se + b.se * b.se).sqrt() / (BO[2] - BO[1]),
            }
        })
        .collect();
    let lambda = variants
        .iter()
        .map(|v| {
            at(v, 24.0, 0.01).map_or(nan, |p| Value {
                v: lam[p],
                se: lam[p] / below[p].sqrt(),
            })
        })
        .collect();
    let default = variants.iter().position(|v| v == s.default);
    Some(Sensitivity {
        s,
        variants,
        default,
        inv: inv3,
        slope,
        lambda,
    })
}

/// Every supplementary run of the set, S1 first.
pub(crate) fn sensitivities(data: &Data) -> Vec<Sensitivity> {
    ALL.iter().filter_map(|s| sensitivity(data, s)).collect()
}

/// "spans 0.55–0.60 (default 0.57 ± 0.03; largest change from the default 0.03 = 1.0 SE)".
fn shift_text(sh: &Shift, unit: &str) -> String {
    format!(
        "spans {}–{}{unit} (default {} ± {}{unit}; largest change from the default {}{unit} = {} SE)",
        fmt(sh.lo),
        fmt(sh.hi),
        fmt(sh.default),
        fmt(sh.se),
        fmt(sh.change),
        fmt(sh.change_se)
    )
}

/// Which number of the statements a note is about.
#[derive(Clone, Copy)]
pub(crate) enum Statement {
    /// λ at Bo 24, μ = 0.01 (row 2).
    Lambda24,
    /// Slope of d_l/λ between Bo 8 and 24 at μ = 0.1 (row 3).
    Slope,
}

/// The note of an agreement row: how far its number moves over every supplementary
/// parameter; `target` (the study's value) is said to lie inside or outside the union of
/// the ranges widened by 2 SE. Empty when no supplementary run is in the set.
pub(crate) fn note(data: &Data, what: Statement, target: Option<f64>) -> String {
    let mut parts = Vec::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for sens in sensitivities(data).into_iter().filter(|s| s.s.unstated) {
        let Some(d) = sens.default else { continue };
        let values = match what {
            Statement::Lambda24 => &sens.lambda,
            Statement::Slope => &sens.slope,
        };
        let Some(sh) = shift(values, d) else { continue };
        lo = lo.min(sh.lo - 2.0 * sh.se);
        hi = hi.max(sh.hi + 2.0 * sh.se);
        parts.push(format!(
            "{} (figure S{}): {}",
            sens.s.parameter,
            sens.s.n,
            shift_text(
                &sh,
                if matches!(what, Statement::Lambda24) {
                    " d_l"
                } else {
                    ""
                }
            )
        ));
    }
    if parts.is_empty() {
        return String::new();
    }
    let what_text = match what {
        Statement::Lambda24 => "λ at Bo 24, μ 0.01",
        Statement::Slope => "the slope of d_l/λ between Bo 8 and 24 at μ 0.1",
    };
    let mut text = format!(
        "measured sensitivity of {what_text} to the unstated parameters — {}",
        parts.join("; ")
    );
    if let Some(t) = target {
        let _ = write!(
            text,
            "; the study's {} is {} these ranges (± 2 SE)",
            fmt(t),
            if (lo..=hi).contains(&t) {
                "inside"
            } else {
                "outside"
            }
        );
    }
    text
}

/// The supplementary figures, after the study's 20; returns whether any was drawn.
pub(crate) fn write_all(data: &Data, out: &mut Out) -> Result<bool, String> {
    let all = sensitivities(data);
    if all.is_empty() {
        return Ok(false);
    }
    out.text(
        "## Appendix B. Supplementary figures\n\n\
         The study does not give the rolling stiffness and damping, the tangential damping, \
         the twisting stiffness (docs/physics.md §14.4 lists what percolate uses instead) or \
         which reading of its normal dashpot it used (§3.2); it gives its time step and the \
         rolling friction. \
         Each supplementary figure sweeps one of them at the points the headline statements \
         rest on, everything else as in the study's figures (same bed, seed and release; \
         the default variant is the figures' own point), and says how far each statement's \
         number moves, in units of its SE. The variants share the bed and the release \
         points, so their errors are correlated and the SE of a difference is smaller than \
         the combined SE used here: a change of less than 2 combined SE is not resolved.",
    );
    for sens in &all {
        let s = sens.s;
        let run = run_of(data, s.n).expect("sensitivity has its run");
        let mut fig = Figure {
            title: format!("d_l/λ against Bo: {}", s.parameter),
            x_label: "Bo".into(),
            y_label: "d_l / λ".into(),
            ..Figure::default()
        };
        for (i, v) in sens.variants.iter().enumerate() {
            let name = variant_name(s, v);
            // Variants side by side at each Bo (0.3 apart), so that the error bars show.
            let dodge = 0.3 * (i as f64 - (sens.variants.len() as f64 - 1.0) / 2.0);
            let curve: Vec<(f64, Value)> = BO
                .iter()
                .zip(&sens.inv)
                .map(|(b, vals)| (*b + dodge, vals[i]))
                .filter(|(_, x)| x.v.is_finite())
                .collect();
            let mut line = Series::new(
                format!("{name}, μ 0.1"),
                curve.iter().map(|(b, x)| (*b, x.v)).collect(),
                Style::LinePoints,
            );
            line.colour = Some(i);
            fig.series.push(line);
            fig.error_bars.push(ErrorBars {
                series: fig.series.len() - 1,
                errors: curve.iter().map(|(_, x)| x.se).collect(),
            });
            // The μ = 0.01 point: d_l/λ = 1/λ, SE (1/λ)/√n.
            let l = sens.lambda[i];
            if l.v.is_finite() {
                let mut point = Series::new(
                    format!("{name}, μ 0.01"),
                    vec![(24.0 + dodge, 1.0 / l.v)],
                    Style::Points,
                );
                point.colour = Some(i);
                fig.series.push(point);
                fig.error_bars.push(ErrorBars {
                    series: fig.series.len() - 1,
                    errors: vec![l.se / (l.v * l.v)],
                });
            }
        }
        let _ = writeln!(
            out.md,
            "### Supplementary figure S{}. {} Points of one Bo are drawn 0.3 apart.\n",
            s.n, s.caption
        );
        out.figure(&format!("{}.svg", run.scenario.name), &fig)?;
        let Some(d) = sens.default else {
            out.text(&format!(
                "The scenario has no default variant (`{}`), so no change can be stated.",
                s.default
            ));
            continue;
        };
        let mut said = Vec::new();
        let named: Vec<String> = sens.variants.iter().map(|v| variant_name(s, v)).collect();
        if let Some(sh) = shift(&sens.inv[2], d) {
            said.push(format!("d_l/λ at Bo 24, μ 0.1 {}", shift_text(&sh, "")));
        }
        if let Some(sh) = shift(&sens.slope, d) {
            said.push(format!(
                "the slope between Bo 8 and 24 (μ 0.1, figure 6's linear part) {}",
                shift_text(&sh, "")
            ));
        }
        if let Some(sh) = shift(&sens.lambda, d) {
            said.push(format!(
                "λ at Bo 24, μ 0.01 (the study: 5.3 d_l) {}",
                shift_text(&sh, " d_l")
            ));
        }
        if let Some(sh) = shift(&sens.inv[0], d) {
            said.push(format!("d_l/λ at Bo 0, μ 0.1 {}", shift_text(&sh, "")));
        }
        out.text(&format!(
            "Across {} ({}): {}. Statements 2 and 3 of the agreement table quote these numbers.{}",
            s.parameter,
            named.join("; "),
            if said.is_empty() {
                "no statement's number is defined on this run".to_string()
            } else {
                said.join("; ")
            },
            still_moving(run, s)
        ));
    }
    Ok(true)
}

/// Share of a point's fines still moving at the end above which its λ is not comparable: λ
/// is fitted to the trapped fines, and a fine that never comes to rest is neither trapped
/// nor exited (1 %, a hundred fines of 10⁴, is several times the share any converged point
/// of the set leaves free).
const FREE_SHARE_LIMIT: f64 = 0.01;

/// A sentence naming the points of `run` where more than [`FREE_SHARE_LIMIT`] of the fines
/// were still moving at the end of the run (empty if none).
fn still_moving(run: &Run, s: &Supplement) -> String {
    let (bo, mu) = (run.col("Bo"), run.col("mu"));
    let (trapped, exited, free) = (run.col("trapped"), run.col("exited"), run.col("free"));
    let points: Vec<String> = (0..bo.len())
        .filter_map(|p| {
            let share = free[p] / (trapped[p] + exited[p] + free[p]);
            (share > FREE_SHARE_LIMIT).then(|| {
                format!(
                    "{} at Bo {}, μ {}: {:.0} %",
                    variant_name(s, &value_text(run, s.column, p)),
                    fmt(bo[p]),
                    fmt(mu[p]),
                    100.0 * share
                )
            })
        })
        .collect();
    if points.is_empty() {
        return String::new();
    }
    format!(
        " Where many fines are still moving at the end of the run, the scheme did not bring \
         them to rest and λ, fitted to the trapped ones, is not comparable: {}.",
        points.join("; ")
    )
}

/// The sensitivity chart: how far each headline number moves, in the SE of the change, for
/// each choice the study leaves open and that the set varies (figures S1–S7), and for the
/// bed and release (the realisation spread of the replicated anchors, in within-run SE).
/// `bed_lambda`: the realisation SD of λ at Bo 24, μ 0.01 with its within-run SE, if the
/// set has a replicated run there. Empty without supplementary runs.
/// The slope of d_l/λ between Bo 8 and 24 at μ = 0.1 in `run` (figure 6's sweep), if it has
/// both points.
fn slope_of(run: &super::Run) -> Option<Value> {
    let (bo, mu, inv, err) = (
        run.col("Bo"),
        run.col("mu"),
        run.col("inv_lambda"),
        run.col("inv_lambda_err"),
    );
    let at = |b: f64| (0..bo.len()).find(|&p| bo[p] == b && mu[p] == 0.1);
    let (a, b) = (at(BO[1])?, at(BO[2])?);
    Some(Value {
        v: (inv[b] - inv[a]) / (BO[2] - BO[1]),
        se: (err[a] * err[a] + err[b] * err[b]).sqrt() / (BO[2] - BO[1]),
    })
}

/// The integrator's row: figure 6 with the study's scheme against the adaptive default
/// (`fig06-…-adaptive`), same bed and release. Figure 6 has no μ = 0.01, so no λ cell.
fn scheme_row(data: &Data) -> Option<String> {
    let study = slope_of(data.fig(6, false)?)?;
    let adaptive = slope_of(data.fig(6, true)?)?;
    let sh = shift(&[study, adaptive], 0)?;
    Some(format!(
        "| integrator: adaptive default against the study's synchronized scheme | 5 | — | {} ({} SE) |\n",
        fmt(sh.change),
        fmt(sh.change_se)
    ))
}

pub(crate) fn chart(data: &Data, bed_lambda: Option<(f64, f64)>) -> String {
    let rows: Vec<String> = sensitivities(data)
        .iter()
        .filter_map(|sens| {
            let d = sens.default?;
            let cell = |values: &[Value]| {
                shift(values, d).map_or("—".to_string(), |sh| {
                    format!("{} ({} SE)", fmt(sh.change), fmt(sh.change_se))
                })
            };
            let unconverged =
                run_of(data, sens.s.n).is_some_and(|run| !still_moving(run, sens.s).is_empty());
            Some(format!(
                "| {}{} | S{} | {} | {} |",
                sens.s.parameter,
                if unconverged {
                    " (not converged at some points)"
                } else {
                    ""
                },
                sens.s.n,
                cell(&sens.lambda),
                cell(&sens.slope)
            ))
        })
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "## Sensitivity to the choices the study leaves open\n\n\
         The largest change from percolate's default of the two headline numbers the \
         supplementary figures follow, over each varied choice, and in the SE of that change; \
         the integrator row is the change of the adaptive default from the study's scheme, \
         which the figures use; the bed and release row is the realisation spread of λ over \
         independent beds and releases, in the within-run SE. A shift of several SE means the choice matters at the \
         study's resolution.\n\n\
         | choice | figure | λ at Bo 24, μ 0.01 (d_l) | slope of d_l/λ, Bo 8–24, μ 0.1 |\n\
         |---|---|---|---|\n",
    );
    for r in rows {
        md.push_str(&r);
        md.push('\n');
    }
    if let Some(row) = scheme_row(data) {
        md.push_str(&row);
    }
    if let Some((sd, within)) = bed_lambda {
        let _ = writeln!(
            md,
            "| bed and release | replicates | {} ({} within-run SE) | — |",
            fmt(sd),
            fmt(sd / within)
        );
    }
    md.push('\n');
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(v: f64, se: f64) -> Value {
        Value { v, se }
    }

    #[test]
    fn shift_is_range_and_largest_change_from_the_default_in_combined_se() {
        // Default 0.50 ± 0.03; the others 0.46 ± 0.04 (−0.04, 0.8 SE) and 0.62 ± 0.04
        // (+0.12, 0.12/0.05 = 2.4 SE).
        let sh = shift(&[v(0.46, 0.04), v(0.50, 0.03), v(0.62, 0.04)], 1).unwrap();
        assert_eq!((sh.lo, sh.hi, sh.default, sh.se), (0.46, 0.62, 0.50, 0.03));
        assert!((sh.change - 0.12).abs() < 1e-12);
        assert!((sh.change_se - 2.4).abs() < 1e-12);
    }

    #[test]
    fn shift_needs_a_default_and_another_value() {
        assert_eq!(shift(&[v(f64::NAN, 0.1), v(0.5, 0.1)], 0), None);
        assert_eq!(shift(&[v(0.5, 0.1), v(f64::NAN, f64::NAN)], 0), None);
        assert_eq!(shift(&[v(0.5, 0.1)], 3), None);
    }

    #[test]
    fn variant_names_drop_the_shared_friction() {
        let s = &ALL[0];
        assert_eq!(
            variant_name(s, "sds(friction = 0.5, stiffness = 25)"),
            "k_r = 25 N/m"
        );
        assert_eq!(
            variant_name(&ALL[1], "sds(friction = 0.5, damping = 0.0066)"),
            "γ_r = 0.0066 N s/m"
        );
        assert_eq!(variant_name(s, "sds(friction = 0.5)"), s.default_is);
        assert_eq!(variant_name(&ALL[2], "1"), "x_γt = 1");
        assert_eq!(
            variant_name(&ALL[3], "marshall(lammps_stiffness = true)"),
            "LAMMPS's k_tw = 0.5·8 G_eff a²"
        );
        assert_eq!(variant_name(&ALL[6], "restitution(0.8)"), ALL[6].default_is);
        assert_eq!(
            variant_name(&ALL[6], "restitution_net(0.8)"),
            "η_n from the net DMT force"
        );
    }
}
