//! The report's text: the headline results, caveats, conventions, the results table and
//! one section per declared measurement.

use super::collisions::{impact_speeds, v_cr_fixed_vg};
use super::sweep::map_axes;
#[allow(unused_imports)]
use super::*;
use crate::measure::{horizontal_velocity, positions, trap_depth};
use crate::scene::Integrator;

/// The swept values of point `p` ("Bo = 8, mu = 0.1"), or the scenario name, as Markdown
/// text (a swept string or a name may hold `|`, backticks or HTML).
pub(super) fn case(labels: &[(String, usize)], p: usize) -> String {
    crate::tables::markdown::text(&labels[p].0)
}

/// The numeric `let` values of a scenario without sweeps ("Bo = 8, mu = 0.1"), or its name.
pub(super) fn single_point_values(scenario: &Scenario) -> String {
    let values: Vec<String> = scenario.points[0]
        .variables
        .iter()
        .filter_map(|v| match &v.value {
            crate::scene::VariableValue::Number(x) => {
                Some(format!("{} = {}", v.name, context::fmt_number(*x, 4)))
            }
            crate::scene::VariableValue::Text(_) => None,
        })
        .collect();
    if values.is_empty() {
        crate::tables::markdown::code(&scenario.name)
    } else {
        values.join(", ")
    }
}

/// "0.2958 ± 0.01176" (the error to 2 significant digits, the value to the same decimal).
pub(super) fn with_error(value: f64, error: f64) -> String {
    if !value.is_finite() {
        return "—".into();
    }
    if !(error.is_finite() && error > 0.0) {
        return context::fmt_number(value, 4);
    }
    let decimals = (1 - error.log10().floor() as i32).max(0) as usize;
    if decimals <= 8 && value.abs() >= 1e-3 {
        format!("{value:.decimals$} ± {error:.decimals$}")
    } else {
        format!(
            "{} ± {}",
            context::fmt_number(value, 3),
            context::fmt_number(error, 2)
        )
    }
}

/// λ/d_l ± its error from d_l/λ ± SE: σ_λ = SE/(d_l/λ)².
pub(super) fn lambda_with_error(inv: f64, inv_err: f64) -> String {
    if !(inv.is_finite() && inv > 0.0) {
        return "—".into();
    }
    with_error(1.0 / inv, inv_err / (inv * inv))
}

/// `x %` to 3 significant digits.
pub(super) fn percent(share: f64) -> String {
    if share.is_finite() {
        format!("{} %", context::fmt_number(100.0 * share, 3))
    } else {
        "—".into()
    }
}

/// Bed depth available below z0 at point `p`, d_l (NaN without the bed height).
pub(super) fn depth_below_z0(outputs: &RunOutputs, p: usize) -> f64 {
    let height = summary_value(outputs, sum::BED_HEIGHT_DL, p);
    height + z0_dl(outputs.scenario, p)
}

/// The headline results in prose: d_l/λ ± SE with λ and the trapped share per point (or
/// the range over a long sweep), then the other declared measurements.
pub(super) fn summary_text(outputs: &RunOutputs) -> String {
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    let n = scenario.points.len();
    let count = fines_count(scenario) as f64;
    let z0 = z0_dl(scenario, 0);
    let has = |name: &str| summary_column(outputs, name).is_some();
    let v = |name: &str, p: usize| summary_value(outputs, name, p);
    let mut out = Vec::new();
    let headline = |p: usize, at: &str| {
        let inv = v(sum::INV_LAMBDA, p);
        let mut text = format!("**d_l/λ = {}**", with_error(inv, v(sum::INV_LAMBDA_ERR, p)));
        if inv.is_finite() && inv > 0.0 {
            text += &format!(
                " (λ = {} d_l)",
                lambda_with_error(inv, v(sum::INV_LAMBDA_ERR, p))
            );
        } else {
            text += " (λ not estimated: no fine trapped below z0)";
        }
        text += at;
        let trapped = v(sum::TRAPPED, p);
        if trapped.is_finite() && count > 0.0 {
            text += &format!(
                "; {} of the {} fines trapped ({} below z0)",
                percent(trapped / count),
                count,
                v(sum::TRAPPED_BELOW, p)
            );
        }
        text
    };
    if has(sum::INV_LAMBDA) {
        if n == 1 {
            out.push(format!(
                "{}. The estimate uses the trap depths below z0 = {} d_l.",
                headline(0, &format!(" at {}", single_point_values(scenario))),
                f(z0)
            ));
        } else if n <= 12 {
            let mut text = format!(
                "Trapping length over the {n} sweep points (d_l/λ ± standard error, censored estimate below z0 = {} d_l):\n",
                f(z0)
            );
            for p in 0..n {
                text += &format!("\n- {}: {}", case(&labels, p), headline(p, ""));
            }
            out.push(text);
        } else {
            let inv = summary_column(outputs, sum::INV_LAMBDA).unwrap_or_default();
            let finite: Vec<usize> = (0..n).filter(|&p| inv[p].is_finite()).collect();
            let lo = finite
                .iter()
                .copied()
                .min_by(|&a, &b| inv[a].total_cmp(&inv[b]));
            let hi = finite
                .iter()
                .copied()
                .max_by(|&a, &b| inv[a].total_cmp(&inv[b]));
            if let (Some(lo), Some(hi)) = (lo, hi) {
                out.push(format!(
                    "Over the {n} sweep points d_l/λ runs from {} at {} to {} at {} (every point in the table below).",
                    with_error(inv[lo], v(sum::INV_LAMBDA_ERR, lo)),
                    case(&labels, lo),
                    with_error(inv[hi], v(sum::INV_LAMBDA_ERR, hi)),
                    case(&labels, hi)
                ));
            }
        }
    }
    let mut others = Vec::new();
    let range = |name: &str| -> Option<String> {
        let values = summary_column(outputs, name)?;
        let finite: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(if n == 1 || lo == hi {
            context::fmt_number(finite.first().copied().unwrap_or(f64::NAN), 3)
        } else {
            format!(
                "{} to {}",
                context::fmt_number(lo, 3),
                context::fmt_number(hi, 3)
            )
        })
    };
    if let Some(k) = range(sum::K_DL) {
        others.push(format!(
            "a fine collides k d_l = {k} times per d_l of descent below z0"
        ));
    }
    if let Some(share) = summary_column(outputs, sum::SINGLE_CONTACT_FRACTION) {
        if n == 1 {
            others.push(format!(
                "{} of the trapped fines rest on a single bed sphere",
                percent(share[0])
            ));
        } else if let Some(r) = range(sum::SINGLE_CONTACT_FRACTION) {
            others.push(format!(
                "the share of trapped fines resting on a single sphere runs {r}"
            ));
        }
    }
    if let Some(p_t) = range(sum::P_T) {
        others.push(format!(
            "the trapping probability per collision P_t = {p_t}"
        ));
    }
    if let Some(peak) = range(sum::V_HOR_PEAK_VG) {
        others.push(format!(
            "the horizontal speed of free fines below z0 peaks at {peak} v_g"
        ));
    }
    if !others.is_empty() {
        out.push(format!("Also: {}.", others.join("; ")));
    }
    out.join("\n\n")
}

/// The study's bound on fine–sphere overlap, in d_f (docs/physics.md §8).
const OVERLAP_BOUND_DF: f64 = 0.01;
/// Energy error a fine may carry before the report flags it, in m_f g d_l: 1 % of the energy
/// a fine loses falling one bed diameter, far above the adaptive default's error (≲ 1e-4).
const ENERGY_BOUND_MGDL: f64 = 0.01;

/// Where the results need care: λ longer than the bed below z0, too few fines trapped below
/// z0, fines still free at the end, a bed with overlaps.
pub(super) fn caveats(outputs: &RunOutputs) -> Vec<String> {
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    let n = scenario.points.len();
    let mut out = Vec::new();
    let mut long = Vec::new();
    let mut few = Vec::new();
    let mut free = Vec::new();
    for p in 0..n {
        let lambda = lambda_of(outputs, p);
        let depth = depth_below_z0(outputs, p);
        if lambda.is_finite() && depth.is_finite() && lambda > depth {
            long.push(format!(
                "{} (λ = {} d_l)",
                case(&labels, p),
                context::fmt_number(lambda, 3)
            ));
        }
        let below = summary_value(outputs, sum::TRAPPED_BELOW, p);
        if below.is_finite() && below < RELIABLE_TRAPPED {
            few.push(format!("{} ({below})", case(&labels, p)));
        }
        let still = summary_value(outputs, sum::FREE, p);
        if still.is_finite() && still > 0.0 {
            free.push(format!("{} ({still})", case(&labels, p)));
        }
    }
    if !long.is_empty() {
        out.push(format!(
            "λ exceeds the {} d_l of bed below z0 at {}: most fines that pass z0 leave through the bottom, and λ is an \
             extrapolation of the exponential beyond the bed (its relative error is still 1/√n with n the fines trapped below z0).",
            f(depth_below_z0(outputs, 0)),
            long.join("; ")
        ));
    }
    if !few.is_empty() {
        out.push(format!(
            "Fewer than {RELIABLE_TRAPPED} fines trapped below z0 (d_l/λ rests on few events; hatched on a map): {}.",
            few.join("; ")
        ));
    }
    if !free.is_empty() {
        out.push(format!(
            "Fines still moving when `until` ended the run (counted as censored at their depth): {}. A longer `until` would settle them.",
            free.join("; ")
        ));
    }
    // Fine–sphere overlaps past 1 % of d_f, the study's own bound (docs/physics.md §8): a
    // soft material or a coarse step; the run accepted them (below the 10 % stop).
    // With the adaptive scheme every impact is resolved (onset located, its sub-step
    // measured for the law and the impact speed), so the overlap is the contact law's own at
    // that impact speed: only a stiffer material lowers it. With a fixed step it may also be the step's.
    let (mut deep_fixed, mut deep_adaptive) = (Vec::new(), Vec::new());
    for p in 0..n {
        let o = summary_value(outputs, sum::MAX_OVERLAP_DF, p);
        if o.is_finite() && o > OVERLAP_BOUND_DF {
            let text = format!("{} ({} d_f)", case(&labels, p), context::fmt_number(o, 3));
            let adaptive = outputs.scenario.points.get(p).is_some_and(|s| {
                matches!(s.experiment.integrator(), Some(Integrator::Adaptive { .. }))
            });
            if adaptive {
                deep_adaptive.push(text);
            } else {
                deep_fixed.push(text);
            }
        }
    }
    if !deep_fixed.is_empty() {
        out.push(format!(
            "The largest fine–sphere overlap exceeds 1 % of d_f (the study's bound for the small-overlap contact laws) at {}: \
             the material is soft for Hertz's small-contact theory or dt is coarse; compare with a stiffer `young` or `integrator = adaptive`.",
            deep_fixed.join("; ")
        ));
    }
    if !deep_adaptive.is_empty() {
        out.push(format!(
            "The largest fine–sphere overlap exceeds 1 % of d_f (the study's bound for the small-overlap contact laws) at {}: \
             the adaptive integrator resolves each impact, so this is the contact law's overlap at the fastest impacts, not a step error \
             (a smaller dt does not change it); the material is soft for Hertz's small-contact theory: compare with a stiffer `young`.",
            deep_adaptive.join("; ")
        ));
    }
    // The per-fine energy account (`measure energy`): energy the integrator created.
    for (column, what) in [
        (
            sum::ENERGY_IMBALANCE_MAX,
            "imbalance |E + W_dissipated − E_release|",
        ),
        (sum::ENERGY_EXCESS_MAX, "excess E − E_release"),
    ] {
        let bad: Vec<String> = (0..n)
            .filter_map(|p| {
                let x = summary_value(outputs, column, p);
                (x.is_finite() && x.abs() > ENERGY_BOUND_MGDL).then(|| {
                    format!(
                        "{} ({} m_f g d_l)",
                        case(&labels, p),
                        context::fmt_number(x, 3)
                    )
                })
            })
            .collect();
        if !bad.is_empty() {
            out.push(format!(
                "The worst energy {what} of a fine is above {ENERGY_BOUND_MGDL} m_f g d_l at {}: the integrator's error is \
                 not negligible there; tighten the tolerance or reduce dt.",
                bad.join("; ")
            ));
        }
    }
    if let Some(overlap) = summary_column(outputs, sum::BED_MAX_OVERLAP_D)
        && overlap.iter().any(|&o| o > 0.01)
    {
        out.push(format!(
            "The bed's largest sphere overlap is {} d_l (more than 1 % of d_l).",
            f(overlap.iter().copied().fold(0.0, f64::max))
        ));
    }
    out
}

/// How to read the report: origin of z, z0, the λ estimator and its censoring, the
/// collision count, hatching.
pub(super) fn conventions(outputs: &RunOutputs) -> Vec<String> {
    let scenario = outputs.scenario;
    let z0 = z0_dl(scenario, 0);
    let mut out = vec![
        "Lengths are in units of the bed-sphere diameter d_l, speeds in v_g = √(g d_l), times in t_g = √(d_l/g). \
         Heights z are measured from the top of the bed (the highest bed-sphere centre + d_l/2), negative downward. \
         Swept values are printed in SI units as resolved (E = 1e7 is a Young's modulus of 10 MPa)."
            .to_string(),
    ];
    let measures = &scenario.points[0].measures;
    let declared = |k: &str| measures.iter().any(|m| m.keyword() == k);
    if declared("trap_depth") {
        out.push(format!(
            "z0 = {} d_l is where trapping statistics start (`measure trap_depth {{ below }}`); s = z0 − z is the depth below it.",
            f(z0)
        ));
        out.push(
            "λ is the censored maximum-likelihood trapping length of the survival law P(s) = e^(−s/λ): \
             d_l/λ = n/S with n the fines trapped below z0 and S the summed depth below z0 of every fine that passed it — \
             a trapped fine counts to its trap depth, an exited fine is censored at the bed bottom, a fine still free at the end at its depth. \
             Its standard error is √n/S (n is Poisson). `lambda_truncated_dl` in `summary.parquet` is the estimate from the trapped fines alone."
                .into(),
        );
    }
    if declared("collisions") {
        out.push(
            "k d_l counts collisions (free → contact transitions of an untrapped fine) below z0 per d_l of descent below z0; \
             the debounced count ignores contacts after a free interval shorter than 10 Δt (micro-rebounds)."
                .into(),
        );
    }
    if map_axes(scenario).is_some() {
        out.push(format!(
            "On the maps, hatched grey cells are points with fewer than {RELIABLE_TRAPPED} fines trapped below z0 (their d_l/λ is not drawn)."
        ));
    }
    out.push(
        "A \"—\" in a table means no value: λ cannot be estimated when no fine is trapped below z0 (d_l/λ = 0 with no error, λ infinite); \
         `summary.parquet` holds a null there."
            .into(),
    );
    out
}

/// The results per point with readable headers, counts as integers, d_l/λ with its error;
/// only the columns a reader needs (every column is in `summary.parquet`).
pub(super) fn results_table(outputs: &RunOutputs) -> (String, Vec<String>) {
    let scenario = outputs.scenario;
    let labels = context::point_labels(scenario);
    let n = scenario.points.len();
    let v = |name: &str, p: usize| summary_value(outputs, name, p);
    let has = |name: &str| summary_column(outputs, name).is_some();
    let count_column = |name: &str| -> Vec<String> {
        (0..n)
            .map(|p| {
                let x = v(name, p);
                if x.is_finite() {
                    format!("{}", x.round() as i64)
                } else {
                    "—".into()
                }
            })
            .collect()
    };
    let number_column = |name: &str, digits: usize| -> Vec<String> {
        (0..n)
            .map(|p| {
                let x = v(name, p);
                if x.is_finite() {
                    context::fmt_number(x, digits)
                } else {
                    "—".into()
                }
            })
            .collect()
    };
    let mut columns: Vec<(String, Vec<String>, bool)> = vec![(
        if scenario.swept.is_empty() {
            "point".into()
        } else {
            "case".into()
        },
        (0..n).map(|p| case(&labels, p)).collect(),
        false,
    )];
    if has(sum::INV_LAMBDA) {
        columns.push((
            "d_l/λ ± SE".into(),
            (0..n)
                .map(|p| with_error(v(sum::INV_LAMBDA, p), v(sum::INV_LAMBDA_ERR, p)))
                .collect(),
            true,
        ));
        columns.push((
            "λ (d_l)".into(),
            (0..n)
                .map(|p| lambda_with_error(v(sum::INV_LAMBDA, p), v(sum::INV_LAMBDA_ERR, p)))
                .collect(),
            true,
        ));
    }
    for (name, header) in [
        (sum::TRAPPED, "trapped"),
        (sum::TRAPPED_BELOW, "trapped below z0"),
        (sum::EXITED, "exited"),
        (sum::FREE, "free at end"),
    ] {
        if has(name) {
            columns.push((header.into(), count_column(name), true));
        }
    }
    for (name, header, digits) in [
        (sum::K_DL, "k d_l", 3),
        (sum::P_T, "P_t", 3),
        (sum::COLLISION_PREDICTION, "−k d_l ln(1 − P_t)", 3),
        (sum::SINGLE_CONTACT_FRACTION, "single-contact share", 3),
        (sum::V_HOR_PEAK_VG, "v_hor peak (v_g)", 3),
        (sum::V_CR_VG, "v_cr (v_g)", 3),
    ] {
        if has(name) {
            columns.push((header.into(), number_column(name, digits), true));
        }
    }
    if columns.len() == 1 {
        return ("*No trap counts were measured.*".into(), Vec::new());
    }
    let mut text = format!(
        "| {} |\n|{}\n",
        columns
            .iter()
            .map(|c| c.0.as_str())
            .collect::<Vec<_>>()
            .join(" | "),
        columns
            .iter()
            .map(|c| if c.2 { " ---: |" } else { " :--- |" })
            .collect::<String>()
    );
    let shown = n.min(200);
    for p in 0..shown {
        text += &format!(
            "| {} |\n",
            columns
                .iter()
                .map(|c| c.1[p].replace('|', "\\|"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    if shown < n {
        text += &format!("\n*({shown} of {n} points shown; all are in `summary.parquet`.)*\n");
    }
    let mut notes = vec![
        "Every column (bed statistics, step counts, compute time, the swept values in SI units) is in `summary.parquet`; \
         \"—\": no value (see the conventions)."
            .to_string(),
    ];
    if has(sum::TRAPPED) {
        notes.push(format!(
            "Counts are out of {} fines released per point.",
            fines_count(scenario)
        ));
    }
    (text, notes)
}

/// One section per declared measurement: what it measures and its values.
pub(super) fn measurement_sections(outputs: &RunOutputs) -> Result<Vec<context::Section>, String> {
    let scenario = outputs.scenario;
    let impacts = impact_speeds(outputs)?;
    let labels = context::point_labels(scenario);
    let n = scenario.points.len();
    let v = |name: &str, p: usize| summary_value(outputs, name, p);
    let per_point = |value: &dyn Fn(usize) -> String| -> String {
        if n == 1 {
            value(0)
        } else {
            (0..n)
                .map(|p| format!("- {}: {}", case(&labels, p), value(p)))
                .collect::<Vec<_>>()
                .join("\n")
        }
    };
    let mut out = Vec::new();
    for m in &scenario.points[0].measures {
        let (title, body) = match m.keyword() {
            "trap_depth" => (
                "Measurement `trap_depth`",
                format!(
                    "The PDF of the heights at which fines were trapped below z0 = {} d_l ({bins} bins down to the bed bottom; \
                     `trap_depth.parquet`, normalised by the fines that passed z0), and λ (conventions above). \
                     The figures show the PDF on a log axis with the fitted e^(−s/λ)/λ.",
                    f(trap_depth::below(m) / scenario.points[0].scales.d_l),
                    bins = trap_depth::bins(m)
                ),
            ),
            "collisions" => (
                "Measurement `collisions`",
                format!(
                    "Collisions per d_l of descent below z0 (every event is a row of `collisions.parquet`, with the impact's \
                     normal and tangential speeds). v_cr is the critical velocity of a head-on impact on a fixed bed sphere \
                     (1-D normal-collision equation, docs/physics.md §3); a slower impact can stick.\n\n{}",
                    per_point(&|p| {
                        let mut text = format!(
                            "k d_l = {}; debounced (free intervals shorter than 10 Δt ignored) {}",
                            context::fmt_number(v(sum::K_DL, p), 4),
                            context::fmt_number(v(sum::K_DL_DEBOUNCED, p), 4)
                        );
                        if let Some((_, speeds, rebounded)) = impacts.iter().find(|e| e.0 == p) {
                            let v_cr = v_cr_fixed_vg(&scenario.points[p]);
                            let slow = speeds.iter().filter(|&&x| x < v_cr).count();
                            text += &format!(
                                "; {} collisions below z0, {} of them slower than v_cr = {} v_g, {} rebounded",
                                speeds.len(),
                                percent(slow as f64 / speeds.len().max(1) as f64),
                                context::fmt_number(v_cr, 3),
                                percent(*rebounded as f64 / speeds.len().max(1) as f64)
                            );
                        }
                        text + "."
                    })
                ),
            ),
            "contact_fraction" => (
                "Measurement `contact_fraction`",
                format!(
                    "The share of trapped fines whose final contact count is exactly one bed sphere (a fine held by \
                     cohesion and friction on one sphere, rather than in a pore between several; docs/physics.md §11.5).\n\n{}",
                    per_point(&|p| format!(
                        "{} of {} trapped fines on a single sphere.",
                        percent(v(sum::SINGLE_CONTACT_FRACTION, p)),
                        v(sum::TRAPPED, p)
                    ))
                ),
            ),
            "horizontal_velocity" => (
                "Measurement `horizontal_velocity`",
                format!(
                    "The PDF of the horizontal speed of free fines below z0 ({bins} bins, `horizontal_velocity.parquet`); \
                     the collisional model expects a peak near v_g/3.\n\n{}",
                    per_point(&|p| format!(
                        "peak at {} v_g.",
                        context::fmt_number(v(sum::V_HOR_PEAK_VG, p), 3)
                    )),
                    bins = horizontal_velocity::bins(m),
                ),
            ),
            "trapping_probability" => (
                "Measurement `trapping_probability`",
                format!(
                    "P_t = ∫₀^v_cr PDF(v_hor): the probability that a collision is slower than the critical velocity, and the \
                     collisional prediction d_l/λ ≈ −k d_l ln(1 − P_t).\n\n{}",
                    per_point(&|p| format!(
                        "P_t = {}, prediction {} against measured d_l/λ = {} (v_cr = {} v_g).",
                        context::fmt_number(v(sum::P_T, p), 3),
                        prediction_text(v(sum::COLLISION_PREDICTION, p), v(sum::P_T, p)),
                        with_error(v(sum::INV_LAMBDA, p), v(sum::INV_LAMBDA_ERR, p)),
                        context::fmt_number(v(sum::V_CR_VG, p), 3)
                    ))
                ),
            ),
            "positions" => (
                "Measurement `positions`",
                format!(
                    "Snapshots of every fine at {} requested time{} (`positions.parquet`), drawn above as x–z projections.",
                    positions::times(m).len(),
                    if positions::times(m).len() == 1 {
                        ""
                    } else {
                        "s"
                    }
                ),
            ),
            _ => continue,
        };
        out.push(context::Section {
            title: title.into(),
            body,
        });
    }
    Ok(out)
}

/// The collisional prediction −k d_l ln(1 − P_t) in words where it is not a number: at
/// P_t = 1 every collision is slower than v_cr and the logarithm diverges (λ → 0); with no
/// collision counted below z0 (k = 0, every fine stuck above it) it is undefined.
fn prediction_text(prediction: f64, p_t: f64) -> String {
    if prediction.is_finite() {
        context::fmt_number(prediction, 3)
    } else if p_t >= 1.0 {
        "unbounded (P_t = 1: every collision is slower than v_cr)".into()
    } else {
        "undefined (no collision counted below z0)".into()
    }
}
