//! The bed's stress and mean velocity profile: the Irving–Kirkwood pressure tensor
//! `P = (1/V) (Σ_i m_i c_i c_i + Σ_pairs r_ij F_ij)` (Evans & Morriss, *Statistical Mechanics
//! of Nonequilibrium Liquids*, 2008, §6.3; docs/physics.md §17.4), averaged over the recorded
//! window with a batch-means standard error.

/// Batches of the recorded window for the standard error of a mean: successive samples of
/// one step are correlated over many steps, batches of a fraction of the run are not
/// (for runs of several strain units).
pub const BATCHES: usize = 16;

/// A mean and its standard error.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Estimate {
    pub mean: f64,
    /// Standard error of the mean from [`BATCHES`] batch means.
    pub se: f64,
}

/// Per-step samples of a few quantities, reduced to batch means.
#[derive(Clone, Debug, Default)]
pub struct Series {
    samples: Vec<f64>,
}

impl Series {
    pub fn push(&mut self, value: f64) {
        self.samples.push(value);
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Mean and batch-means SE over all samples (SE 0 with fewer samples than batches).
    pub fn estimate(&self) -> Estimate {
        estimate(&self.samples)
    }

    /// The same for the first and second half of the samples: a steady window has the two
    /// means within their errors.
    pub fn halves(&self) -> (Estimate, Estimate) {
        let half = self.samples.len() / 2;
        (
            estimate(&self.samples[..half]),
            estimate(&self.samples[half..]),
        )
    }
}

fn estimate(samples: &[f64]) -> Estimate {
    let n = samples.len();
    if n == 0 {
        return Estimate::default();
    }
    let mean = samples.iter().sum::<f64>() / n as f64;
    if n < BATCHES {
        return Estimate { mean, se: 0.0 };
    }
    let size = n / BATCHES;
    let batch_means: Vec<f64> = (0..BATCHES)
        .map(|b| samples[b * size..(b + 1) * size].iter().sum::<f64>() / size as f64)
        .collect();
    let batch_mean = batch_means.iter().sum::<f64>() / BATCHES as f64;
    let variance = batch_means
        .iter()
        .map(|m| (m - batch_mean).powi(2))
        .sum::<f64>()
        / (BATCHES - 1) as f64;
    Estimate {
        mean,
        se: (variance / BATCHES as f64).sqrt(),
    }
}

/// The mean streamwise velocity in z bins and its straight-line fit.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct VelocityProfile {
    /// Bin centres, m.
    pub z: Vec<f64>,
    /// Mean v_x of the sphere centres in each bin over the recorded steps, m/s.
    pub u: Vec<f64>,
    /// Least-squares slope of u(z) (weighted by the samples per bin), 1/s.
    pub slope: f64,
    /// `max_bins |u − fit| / (γ̇ L_z)`: 0 for an exactly linear profile.
    pub max_deviation: f64,
}

/// Accumulates v_x per z bin.
#[derive(Clone, Debug)]
pub struct ProfileSampler {
    sum: Vec<f64>,
    count: Vec<u64>,
    length: f64,
}

impl ProfileSampler {
    pub fn new(bins: usize, length: f64) -> Self {
        ProfileSampler {
            sum: vec![0.0; bins],
            count: vec![0; bins],
            length,
        }
    }

    #[inline]
    pub fn add(&mut self, z: f64, vx: f64) {
        let bins = self.sum.len();
        let k = ((z / self.length * bins as f64).floor().max(0.0) as usize).min(bins - 1);
        self.sum[k] += vx;
        self.count[k] += 1;
    }

    /// The profile and its linear fit; `scale` is γ̇ L_z (deviations are reported relative
    /// to it; with `scale = 0` they are absolute, m/s).
    pub fn profile(&self, scale: f64) -> VelocityProfile {
        let bins = self.sum.len();
        let width = self.length / bins as f64;
        let z: Vec<f64> = (0..bins).map(|k| (k as f64 + 0.5) * width).collect();
        let u: Vec<f64> = self
            .sum
            .iter()
            .zip(&self.count)
            .map(|(s, &c)| if c > 0 { s / c as f64 } else { 0.0 })
            .collect();
        let w: Vec<f64> = self.count.iter().map(|&c| c as f64).collect();
        let total: f64 = w.iter().sum();
        if total == 0.0 {
            return VelocityProfile {
                z,
                u,
                ..Default::default()
            };
        }
        let zm = z.iter().zip(&w).map(|(z, w)| z * w).sum::<f64>() / total;
        let um = u.iter().zip(&w).map(|(u, w)| u * w).sum::<f64>() / total;
        let szz: f64 = z.iter().zip(&w).map(|(z, w)| w * (z - zm).powi(2)).sum();
        let szu: f64 = z
            .iter()
            .zip(&u)
            .zip(&w)
            .map(|((z, u), w)| w * (z - zm) * (u - um))
            .sum();
        let slope = if szz > 0.0 { szu / szz } else { 0.0 };
        let norm = if scale != 0.0 { scale.abs() } else { 1.0 };
        let max_deviation = z
            .iter()
            .zip(&u)
            .zip(&w)
            .filter(|(_, w)| **w > 0.0)
            .map(|((z, u), _)| (u - (um + slope * (z - zm))).abs() / norm)
            .fold(0.0, f64::max);
        VelocityProfile {
            z,
            u,
            slope,
            max_deviation,
        }
    }
}
