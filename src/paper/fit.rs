//! The study's λ fit and the small statistics the agreement table needs.
//!
//! The study fits "an exponential to the PDF" of trap depths below z0 [Zhang26]; its method
//! is not stated further, so we take the plain reading: least squares of `A e^{−s/λ}` to the
//! histogram PDF (every bin with equal weight, as a `curve_fit` would). Our primary λ is the
//! censored maximum likelihood of docs/physics.md §11.2; the report puts both side by side.

/// Least-squares fit of `pdf(s) ≈ A e^{−s/λ}` over the bins `(s_k, pdf_k)` (s = depth below
/// z0 in d_l). For fixed λ the best A is linear, `A = Σ p e / Σ e²`, leaving the residual
/// `R(λ) = Σ p² − (Σ p e)² / Σ e²`, minimised over ln λ by a scan and golden section.
/// Returns λ in d_l, or None with fewer than two non-empty bins.
pub fn exponential_ls(bins: &[(f64, f64)]) -> Option<f64> {
    let bins: Vec<(f64, f64)> = bins
        .iter()
        .copied()
        .filter(|(s, p)| s.is_finite() && p.is_finite())
        .collect();
    if bins.iter().filter(|(_, p)| *p > 0.0).count() < 2 {
        return None;
    }
    let residual = |ln_lambda: f64| {
        let lambda = ln_lambda.exp();
        let (mut pe, mut ee, mut pp) = (0.0, 0.0, 0.0);
        for &(s, p) in &bins {
            let e = (-s / lambda).exp();
            pe += p * e;
            ee += e * e;
            pp += p * p;
        }
        if ee == 0.0 { pp } else { pp - pe * pe / ee }
    };
    // λ from 0.01 d_l to 10⁴ d_l: a coarse scan brackets the minimum, golden section refines.
    let (lo, hi, n) = ((0.01f64).ln(), (1e4f64).ln(), 400);
    let step = (hi - lo) / n as f64;
    let best = (0..=n)
        .map(|i| lo + step * i as f64)
        .min_by(|a, b| residual(*a).total_cmp(&residual(*b)))?;
    let (mut a, mut b) = (best - step, best + step);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..100 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if residual(c) < residual(d) {
            b = d;
        } else {
            a = c;
        }
    }
    Some(((a + b) / 2.0).exp())
}

/// Least-squares line `y = a + b x`: (a, b, SE of b, R²); None with fewer than 3 points or
/// no spread in x.
pub fn line(points: &[(f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    let p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let n = p.len() as f64;
    if p.len() < 3 {
        return None;
    }
    let mx = p.iter().map(|q| q.0).sum::<f64>() / n;
    let my = p.iter().map(|q| q.1).sum::<f64>() / n;
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let syy: f64 = p.iter().map(|q| (q.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let a = my - b * mx;
    let sse: f64 = p.iter().map(|q| (q.1 - a - b * q.0).powi(2)).sum();
    let se_b = (sse / (n - 2.0) / sxx).sqrt();
    let r2 = if syy > 0.0 { 1.0 - sse / syy } else { 1.0 };
    Some((a, b, se_b, r2))
}

/// Spearman rank correlation of paired values (ties get their mean rank); None with fewer
/// than 3 finite pairs.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    let pairs: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    if pairs.len() < 3 {
        return None;
    }
    let rank = |v: Vec<f64>| -> Vec<f64> {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
        let mut r = vec![0.0; v.len()];
        let mut i = 0;
        while i < idx.len() {
            let mut j = i;
            while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
                j += 1;
            }
            for &k in &idx[i..=j] {
                r[k] = (i + j) as f64 / 2.0;
            }
            i = j + 1;
        }
        r
    };
    let rx = rank(pairs.iter().map(|p| p.0).collect());
    let ry = rank(pairs.iter().map(|p| p.1).collect());
    let pts: Vec<(f64, f64)> = rx.into_iter().zip(ry).collect();
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exact exponential PDF is fitted to its own λ (the golden section stops at a
    /// relative width of ~1e-20 in ln λ; 1e-6 leaves room for rounding in the residual).
    #[test]
    fn exponential_ls_recovers_an_exact_exponential() {
        for lambda in [0.7, 5.3, 40.0] {
            let bins: Vec<(f64, f64)> = (0..40)
                .map(|k| {
                    let s = 0.375 + 0.75 * k as f64;
                    (s, 0.3 * (-s / lambda).exp())
                })
                .collect();
            let fit = exponential_ls(&bins).unwrap();
            assert!((fit / lambda - 1.0).abs() < 1e-6, "{fit} vs {lambda}");
        }
        assert!(exponential_ls(&[(1.0, 0.5), (2.0, 0.0)]).is_none());
    }

    #[test]
    fn line_and_spearman_on_known_data() {
        let (a, b, se, r2) = line(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0), (3.0, 7.0)]).unwrap();
        assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
        assert!(se < 1e-12 && (r2 - 1.0).abs() < 1e-12);
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[9.0, 4.0, 1.0]), Some(-1.0));
        assert_eq!(
            spearman(&[1.0, 2.0, 3.0, 4.0], &[1.0, 5.0, 6.0, 7.0]),
            Some(1.0)
        );
    }
}
