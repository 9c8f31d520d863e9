//! `measure trap_depth { below, bins }`: the PDF of trap heights below z0 and the trapping
//! length λ (docs/physics.md §11.2, §14.8).
//!
//! Depth below z0: `s = z0 − z` (> 0). Trapped fines below z0 give observed depths; fines
//! that exited are censored at `L = z0 − z_bottom`, fines still free at `until` at their
//! own depth. The survival model `P_f(s) = e^{−s/λ}` then gives the censored MLE
//! `λ̂ = (Σ s_trapped + Σ s_censored)/n` with `SE ≈ λ̂/√n`; equivalently
//! `1/λ̂ = n/S` with `SE(1/λ̂) = √n/S` (Poisson count n over the exposure S), which stays
//! finite when nothing traps.

use crate::spec::{BINS, HEIGHT, Kind, MeasureRow, with_default};
use crate::units::{LENGTH};
use crate::scene::default_z0_dl_literal;
use super::{BIN_BYTES, MeasureOutput, Observed, Scalar, StageBytes, StageReads};
use crate::scene::Measure;
use crate::tables::Table;
use crate::tables::schema::{fines, summary as sum, trap_depth as td};

/// z0 of `measure trap_depth { below }`, m (z = 0 at the bed top).
pub fn below(measure: &Measure) -> f64 {
    measure.number("below")
}

/// The histogram's bins of `measure trap_depth { bins }`.
pub fn bins(measure: &Measure) -> usize {
    measure.count("bins") as usize
}

/// The measurement (its [`Observed`] implementation): it reads the engine's `fines` table and
/// records nothing.
pub struct TrapDepthMeasure;

impl Observed for TrapDepthMeasure {
    const ROW: MeasureRow = MeasureRow {
        name: "trap_depth",
        experiment: "percolation",
        params: &[
            with_default(
                "below",
                Kind::Quantity(LENGTH),
                concat!(default_z0_dl_literal!(), " d_l"),
                HEIGHT,
                "z0",
            ),
            with_default("bins", Kind::Integer, "40", BINS, "histogram bins"),
        ],
        doc: "PDF of trap depths below z0 and λ",
    };
    records_nothing!();

    const SUMMARY: &'static [&'static str] = &[
        sum::LAMBDA_DL,
        sum::INV_LAMBDA,
        sum::INV_LAMBDA_ERR,
        sum::LAMBDA_TRUNCATED_DL,
        sum::TRAPPED,
        sum::EXITED,
        sum::FREE,
        sum::TRAPPED_BELOW,
    ];

    fn measure(measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        let (below, bins) = (below(measure), bins(measure));
        let table = reads.run_table(fines::TABLE)?;
        let z = super::f64s(table, fines::Z_DL)?;
        let state = table
            .column_string(fines::STATE)
            .ok_or("column `state` missing")?;
        let result = estimate(z, state, below / reads.d_l, reads.z_bottom_dl()?, bins);
        Ok(output(&result))
    }

    fn stage_bytes(measure: &Measure, _fines: f64) -> Option<StageBytes> {
        let bins = bins(measure);
        Some(StageBytes {
            bytes: bins as f64 * BIN_BYTES,
            drivers: format!("bins = {bins}"),
            keys: &["bins", "trap_depth"],
        })
    }
}

/// Trap statistics of one point, lengths in units of d_l.
#[derive(Clone, Debug, PartialEq)]
pub struct TrapDepth {
    pub lambda_dl: f64,
    pub inv_lambda: f64,
    pub inv_lambda_err: f64,
    pub lambda_truncated_dl: f64,
    pub trapped: usize,
    pub exited: usize,
    pub free: usize,
    pub trapped_below: usize,
    /// Bin centres (z in d_l, z = 0 at the bed top), PDF and fitted `e^{−s/λ}/λ`.
    pub histogram: Vec<(f64, f64, f64)>,
}

/// `z_dl`, `state` are the columns of `fines`; `z_bottom_dl` the bed bottom; `z0_dl` = below.
pub fn estimate(
    z_dl: &[f64],
    state: &[String],
    z0_dl: f64,
    z_bottom_dl: f64,
    bins: usize,
) -> TrapDepth {
    let length = z0_dl - z_bottom_dl;
    let count = |s: &str| state.iter().filter(|x| *x == s).count();
    let mut depths = Vec::new();
    let mut exposure = 0.0;
    for (z, s) in z_dl.iter().zip(state) {
        let depth = z0_dl - z;
        match s.as_str() {
            "trapped" if depth > 0.0 => {
                depths.push(depth);
                exposure += depth;
            }
            "exited" => exposure += length,
            "free" if depth > 0.0 => exposure += depth.min(length),
            _ => {}
        }
    }
    let n = depths.len();
    let inv_lambda = if exposure > 0.0 {
        n as f64 / exposure
    } else {
        f64::NAN
    };
    let inv_lambda_err = if exposure > 0.0 {
        (n as f64).sqrt() / exposure
    } else {
        f64::NAN
    };
    let lambda_dl = 1.0 / inv_lambda;
    let passed = n
        + count("exited")
        + z_dl
            .iter()
            .zip(state)
            .filter(|(z, s)| *s == "free" && **z < z0_dl)
            .count();
    let width = length / bins as f64;
    let mut counts = vec![0usize; bins];
    for &s in &depths {
        let bin = ((s / width) as usize).min(bins - 1);
        counts[bin] += 1;
    }
    let histogram = counts
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            let s = (i as f64 + 0.5) * width;
            let pdf = if passed > 0 {
                c as f64 / (passed as f64 * width)
            } else {
                0.0
            };
            // The fitted density of depths among the fines that passed z0: e^{−s/λ}/λ.
            let fit = if lambda_dl.is_finite() {
                (-s / lambda_dl).exp() / lambda_dl
            } else {
                0.0
            };
            (z0_dl - s, pdf, fit)
        })
        .collect();
    TrapDepth {
        lambda_dl,
        inv_lambda,
        inv_lambda_err,
        lambda_truncated_dl: truncated_lambda(&depths, length),
        trapped: count("trapped"),
        exited: count("exited"),
        free: count("free"),
        trapped_below: n,
        histogram,
    }
}

/// Truncated exponential MLE on [0, L] (trapped only): solve
/// `mean(s) = λ − L/(e^{L/λ} − 1)`, monotone in λ; λ = ∞ when mean(s) ≥ L/2 (§11.2).
pub fn truncated_lambda(depths: &[f64], length: f64) -> f64 {
    if depths.is_empty() {
        return f64::NAN;
    }
    let mean = depths.iter().sum::<f64>() / depths.len() as f64;
    if mean >= 0.5 * length {
        return f64::INFINITY;
    }
    let model = |lambda: f64| lambda - length / ((length / lambda).exp_m1());
    // model(λ) rises from 0 (λ → 0) to L/2 (λ → ∞): bisect in log λ.
    let (mut lo, mut hi) = (1e-9 * length, 1e9 * length);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if model(mid) < mean {
            lo = mid
        } else {
            hi = mid
        }
        if hi / lo < 1.0 + 1e-13 {
            break;
        }
    }
    (lo * hi).sqrt()
}

pub fn output(result: &TrapDepth) -> MeasureOutput {
    let h = &result.histogram;
    let table = Table::new()
        .f64(td::Z_DL, h.iter().map(|r| r.0).collect())
        .f64(td::PDF, h.iter().map(|r| r.1).collect())
        .f64(td::FIT, h.iter().map(|r| r.2).collect());
    let number = |x: f64| Scalar::Number(x);
    MeasureOutput {
        tables: vec![(td::TABLE.into(), table)],
        scalars: vec![
            (sum::LAMBDA_DL.into(), number(result.lambda_dl)),
            (sum::INV_LAMBDA.into(), number(result.inv_lambda)),
            (sum::INV_LAMBDA_ERR.into(), number(result.inv_lambda_err)),
            (
                sum::LAMBDA_TRUNCATED_DL.into(),
                number(result.lambda_truncated_dl),
            ),
            (sum::TRAPPED.into(), Scalar::Count(result.trapped as u64)),
            (sum::EXITED.into(), Scalar::Count(result.exited as u64)),
            (sum::FREE.into(), Scalar::Count(result.free as u64)),
            (
                sum::TRAPPED_BELOW.into(),
                Scalar::Count(result.trapped_below as u64),
            ),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Exponential depths with exits beyond L: the censored MLE recovers λ within its
    /// standard error (4 SE: a false failure has probability ~6e-5).
    #[test]
    fn censored_mle_recovers_lambda() {
        let (lambda, length, z0) = (5.3, 30.0, -2.0);
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(7);
        let (mut z, mut state) = (Vec::new(), Vec::new());
        for _ in 0..20000 {
            let u: f64 = rng.random();
            let s = -lambda * (1.0 - u).ln();
            if s < length {
                z.push(z0 - s);
                state.push("trapped".to_string());
            } else {
                z.push(z0 - length - 0.1);
                state.push("exited".to_string());
            }
        }
        let r = estimate(&z, &state, z0, z0 - length, 40);
        let se = r.lambda_dl / (r.trapped_below as f64).sqrt();
        assert!(
            (r.lambda_dl - lambda).abs() < 4.0 * se,
            "{} vs {lambda} ± {se}",
            r.lambda_dl
        );
        // The truncated MLE (exits ignored) also targets λ.
        assert!(
            (r.lambda_truncated_dl - lambda).abs() < 6.0 * se,
            "{}",
            r.lambda_truncated_dl
        );
        // The PDF matches its fit in the first bins (counts ~ 2000/bin: 10 % is > 4 σ).
        for &(_, pdf, fit) in &r.histogram[..4] {
            assert!((pdf / fit - 1.0).abs() < 0.1, "{pdf} vs {fit}");
        }
    }

    #[test]
    fn truncated_mle_inverts_its_mean() {
        let length: f64 = 30.0;
        for lambda in [1.0, 5.3, 20.0, 100.0] {
            let mean = lambda - length / (length / lambda).exp_m1();
            let depths = vec![mean; 3];
            assert!((truncated_lambda(&depths, length) / lambda - 1.0).abs() < 1e-9);
        }
        assert!(truncated_lambda(&[16.0], 30.0).is_infinite());
    }

    #[test]
    fn nothing_trapped_gives_zero_inverse_length() {
        let z = vec![-40.0; 10];
        let state = vec!["exited".to_string(); 10];
        let r = estimate(&z, &state, -2.0, -32.0, 10);
        assert_eq!(r.inv_lambda, 0.0);
        assert!(r.lambda_dl.is_infinite());
        assert_eq!(r.exited, 10);
    }
}
