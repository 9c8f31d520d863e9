//! One axis: linear or log, its range, and the ticks with their labels, as a plotters
//! [`Ranged`] coordinate so that both scales share one code path.

use std::ops::Range;

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};

use crate::tables::format_significant;

/// One axis: its range, scale and precomputed ticks with their labels.
#[derive(Debug, Clone)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) log: bool,
    pub(super) ticks: Vec<f64>,
    pub(super) labels: Vec<String>,
    pub(super) minor: Vec<f64>,
}

impl Axis {
    /// Whether `v` can be drawn on an axis of this scale.
    pub(super) fn shows(log: bool, v: f64) -> bool {
        v.is_finite() && (!log || v > 0.0)
    }

    /// An axis covering `values` (already filtered by [`Axis::shows`]) with a margin.
    pub(super) fn fit(values: &[f64], log: bool) -> Axis {
        let t = |v: f64| if log { v.log10() } else { v };
        let (mut lo, mut hi) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(t(v)), b.max(t(v)))
            });
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0); // no data: 0..1, or 1..10 on a log axis
        } else if hi - lo <= 1e-12 * lo.abs().max(hi.abs()) {
            // A single point or a constant series: centre it.
            let pad = if log {
                0.5
            } else if lo == 0.0 {
                1.0
            } else {
                0.1 * lo.abs()
            };
            (lo, hi) = (lo - pad, hi + pad);
        } else {
            let pad = 0.05 * (hi - lo);
            // Keep a non-negative quantity's axis starting at zero rather than below it.
            let new_lo = if !log && lo >= 0.0 && lo - pad < 0.0 {
                0.0
            } else {
                lo - pad
            };
            let new_hi = if !log && hi <= 0.0 && hi + pad > 0.0 {
                0.0
            } else {
                hi + pad
            };
            (lo, hi) = (new_lo, new_hi);
        }
        if log {
            Axis::log_ticks(10f64.powf(lo), 10f64.powf(hi))
        } else {
            Axis::linear_ticks(lo, hi)
        }
    }

    pub(super) fn linear_ticks(lo: f64, hi: f64) -> Axis {
        let ticks_of = |step: f64| {
            let mut ticks = Vec::new();
            let mut k = (lo / step).ceil();
            while k * step <= hi + 1e-9 * step {
                let v = k * step;
                ticks.push(if v.abs() < 1e-9 * step { 0.0 } else { v });
                k += 1.0;
            }
            ticks
        };
        // About five ticks; at least four (a range of 0–9.9 has ticks 0, 2, 4, 6, 8, not 0, 5).
        let mut step = nice_step((hi - lo) / 5.0);
        let mut ticks = ticks_of(step);
        if ticks.len() < 4 {
            step = nice_step((hi - lo) / 10.0);
            ticks = ticks_of(step);
        }
        // Enough digits that neighbouring ticks differ: the magnitude over the step.
        let magnitude = lo.abs().max(hi.abs());
        let digits = ((magnitude.log10().floor() - step.log10().floor()) as i64 + 1).max(1);
        let labels = ticks
            .iter()
            .map(|&v| format_significant(v, digits as usize))
            .collect();
        Axis {
            lo,
            hi,
            log: false,
            ticks,
            labels,
            minor: Vec::new(),
        }
    }

    pub(super) fn log_ticks(lo: f64, hi: f64) -> Axis {
        let in_range = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
        let (k_lo, k_hi) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        let decades: Vec<f64> = (k_lo..=k_hi)
            .map(|k| 10f64.powi(k))
            .filter(|&v| in_range(v))
            .collect();
        let with_mantissas = |ms: &[f64]| -> Vec<f64> {
            (k_lo..=k_hi)
                .flat_map(|k| ms.iter().map(move |m| m * 10f64.powi(k)))
                .filter(|&v| in_range(v))
                .collect()
        };
        let (ticks, minor) = if decades.len() >= 3 {
            // At most ~8 labelled decades; minor ticks at 2…9 only when every decade is labelled.
            let stride = decades.len().div_ceil(8);
            let ticks: Vec<f64> = decades.iter().copied().step_by(stride).collect();
            let minor = if stride == 1 {
                with_mantissas(&[2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
            } else {
                decades.clone()
            };
            (ticks, minor)
        } else {
            let ticks = with_mantissas(&[1.0, 2.0, 5.0]);
            if ticks.len() >= 3 {
                (
                    ticks,
                    with_mantissas(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]),
                )
            } else {
                let ticks = with_mantissas(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
                if ticks.len() >= 3 {
                    (ticks, Vec::new())
                } else {
                    // Less than a factor of ~3: linear ticks, still on the log scale.
                    let lin = Axis::linear_ticks(lo, hi);
                    return Axis { log: true, ..lin };
                }
            }
        };
        let labels = ticks.iter().map(|&v| format_significant(v, 3)).collect();
        Axis {
            lo,
            hi,
            log: true,
            ticks,
            labels,
            minor,
        }
    }

    /// Category axis for a map: cell i spans [i − ½, i + ½] and is labelled `values[i]`.
    pub(super) fn categories(values: &[f64]) -> Axis {
        let n = values.len().max(1);
        let stride = n.div_ceil(12);
        let ticks: Vec<f64> = (0..values.len())
            .step_by(stride)
            .map(|i| i as f64)
            .collect();
        let labels = ticks
            .iter()
            .map(|&i| format_significant(values[i as usize], 4))
            .collect();
        Axis {
            lo: -0.5,
            hi: n as f64 - 0.5,
            log: false,
            ticks,
            labels,
            minor: Vec::new(),
        }
    }

    pub(super) fn fraction(&self, v: f64) -> f64 {
        if self.log {
            (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }
}

/// The 1–2–5 step nearest above `raw`.
pub(super) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let decade = 10f64.powf(raw.log10().floor());
    let m = raw / decade;
    let nice = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * decade
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = self.fraction(*value);
        let f = if f.is_finite() {
            f.clamp(-1.0, 2.0)
        } else {
            0.0
        };
        (limit.0 as f64 + f * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        let mut points = self.ticks.clone();
        if hint.weight().allow_light_points() {
            points.extend(&self.minor);
        }
        points
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, value: &f64) -> String {
        self.ticks
            .iter()
            .position(|t| (t - value).abs() <= 1e-9 * t.abs().max(1e-300))
            .map(|i| self.labels[i].clone())
            .unwrap_or_default()
    }
}
