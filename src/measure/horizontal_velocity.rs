//! `measure horizontal_velocity { bins }`: the PDF of the horizontal speed
//! `v_hor = √(v_x² + v_y²)` of free fines below z0 (docs/physics.md §11.4, §14.7), sampled every
//! 100 Δt by the engine; the variant that keeps in-contact samples is reported beside it.

use crate::spec::{BINS, Kind, MeasureRow, with_default};
use super::{BIN_BYTES, MeasureOutput, Observed, Scalar, StageBytes, StageReads, declares};
use crate::engine::fine::FineState;
use crate::engine::hooks::{FineHooks, Flight, Frame, Step};
use crate::engine::percolation::flight::parabola;
use crate::engine::percolation::{EngineSettings, FineRecord};
use crate::scene::{Measure, Scene};
use crate::tables::Table;
use crate::tables::schema::{self, horizontal_velocity as hv, raw_horizontal_samples as raw};

/// The histogram's bins of `measure horizontal_velocity { bins }`.
pub fn bins(measure: &Measure) -> usize {
    measure.count("bins") as usize
}

/// The measurement (its [`Observed`] implementation).
pub struct HorizontalVelocity;

/// Bytes per v_hor sample, for the work estimate: the record (40 B), the gathered copy and
/// the measurement's columns.
const SAMPLE_BYTES: f64 = 120.0;
/// Typical v_hor samples per fine and per d_l of box height (one every 100 steps while it
/// moves below the bed top): calibrated on the quickstart bed with 10 000 fines (the
/// estimate's baseline, `pipeline::estimate`).
const SAMPLES_PER_FINE_DL: f64 = 25.0;

/// The sampling interval in steps ([`EngineSettings::sample_interval_steps`]). The sampler
/// is on when `horizontal_velocity` is declared (or implied: `trapping_probability`
/// integrates the same samples up to v_cr).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Request {
    pub interval: u64,
}

impl Observed for HorizontalVelocity {
    const ROW: MeasureRow = MeasureRow {
        name: "horizontal_velocity",
        experiment: "percolation",
        params: &[with_default("bins", Kind::Integer, "60", BINS, "histogram bins")],
        doc: "PDF of the horizontal speed of free fines",
    };
    type Request = Request;
    type Fine = SampleRecorder;

    fn request(scene: &Scene, settings: &EngineSettings) -> Option<Request> {
        declares(scene, Self::ROW.name).then_some(Request {
            interval: settings.sample_interval_steps,
        })
    }

    fn recorder(request: &Request, index: u32) -> SampleRecorder {
        SampleRecorder::new(index, request.interval)
    }

    fn raw_tables(
        _request: &Request,
        scene: &Scene,
        top: f64,
        _fines: &[FineRecord],
        recorders: Vec<SampleRecorder>,
    ) -> Vec<(String, Table)> {
        let samples: Vec<HorizontalSample> =
            recorders.into_iter().flat_map(|r| r.samples).collect();
        let (d_l, v_g) = (scene.scales.d_l, scene.scales.v_g);
        vec![(raw::TABLE.into(), samples_table(&samples, d_l, top, v_g))]
    }

    fn raw_bytes(_request: &Request, fines: f64, height_dl: f64) -> (f64, f64) {
        (0.0, fines * SAMPLES_PER_FINE_DL * height_dl.max(1.0) * SAMPLE_BYTES)
    }

    const SUMMARY: &'static [&'static str] = &[schema::summary::V_HOR_PEAK_VG];

    fn measure(measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        let bins = bins(measure);
        let samples = reads.run_table(raw::TABLE)?;
        let (centres, free, all) = pdf(
            super::f64s(samples, raw::V_HOR_VG)?,
            super::f64s(samples, raw::Z_DL)?,
            samples
                .column_bool(raw::IN_CONTACT)
                .ok_or("column `in_contact` missing")?,
            reads.z0_dl,
            bins,
        );
        Ok(output(centres, free, all))
    }

    fn stage_bytes(measure: &Measure, _fines: f64) -> Option<StageBytes> {
        let bins = bins(measure);
        Some(StageBytes {
            bytes: bins as f64 * BIN_BYTES,
            drivers: format!("bins = {bins}"),
            keys: &["bins", "horizontal_velocity"],
        })
    }
}

/// A sample of the horizontal speed of an untrapped fine below the bed top (§11.4, §14.7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HorizontalSample {
    pub fine: u32,
    pub t: f64,
    /// Centre height (bed frame), m.
    pub z: f64,
    /// `√(v_x² + v_y²)`, m/s.
    pub v_hor: f64,
    pub in_contact: bool,
}

/// Samples one fine's v_hor on the global grid `n % interval == 0` while it is untrapped and
/// below the bed top (the engine hook of `horizontal_velocity` and `trapping_probability`).
#[derive(Clone, Debug, PartialEq)]
pub struct SampleRecorder {
    pub fine: u32,
    /// Steps between samples (100, §14.7).
    pub interval: u64,
    pub samples: Vec<HorizontalSample>,
}

impl SampleRecorder {
    pub fn new(fine: u32, interval: u64) -> Self {
        SampleRecorder {
            fine,
            interval,
            samples: Vec::new(),
        }
    }
}

impl FineHooks for SampleRecorder {
    /// Samples inside a jump are evaluated on the parabola, as fixed stepping would give
    /// them; none at the exit step itself.
    fn on_flight(&mut self, frame: &Frame, f: &Flight, _fine: &FineState) {
        let (n, interval) = (f.from, self.interval);
        let last = n + f.k - u64::from(f.exits);
        let v_hor = (f.v.x * f.v.x + f.v.y * f.v.y).sqrt();
        let mut s = (n / interval + 1) * interval;
        while s <= last {
            let z = parabola(f.x, f.v, frame.gravity, (s - n) as f64 * frame.dt).z;
            if z < frame.top {
                self.samples.push(HorizontalSample {
                    fine: self.fine,
                    t: s as f64 * frame.dt,
                    z,
                    v_hor,
                    in_contact: false,
                });
            }
            s += interval;
        }
    }
    fn on_step(&mut self, frame: &Frame, step: &Step, fine: &FineState) {
        if !step.resting && step.n.is_multiple_of(self.interval) && fine.position.z < frame.top {
            self.samples.push(HorizontalSample {
                fine: self.fine,
                t: step.n as f64 * frame.dt,
                z: fine.position.z,
                v_hor: (fine.velocity.x.powi(2) + fine.velocity.y.powi(2)).sqrt(),
                in_contact: step.touching,
            });
        }
    }
}

/// The raw sample table in the paper's frame (z from the bed top in d_l, v_hor in v_g).
pub fn samples_table(h: &[HorizontalSample], d_l: f64, top: f64, v_g: f64) -> Table {
    Table::new()
        .u64(
            schema::raw_horizontal_samples::FINE,
            h.iter().map(|x| x.fine as u64).collect(),
        )
        .f64(
            schema::raw_horizontal_samples::T_S,
            h.iter().map(|x| x.t).collect(),
        )
        .f64(
            schema::raw_horizontal_samples::Z_DL,
            h.iter().map(|x| (x.z - top) / d_l).collect(),
        )
        .f64(
            schema::raw_horizontal_samples::V_HOR_VG,
            h.iter().map(|x| x.v_hor / v_g).collect(),
        )
        .bool(
            schema::raw_horizontal_samples::IN_CONTACT,
            h.iter().map(|x| x.in_contact).collect(),
        )
}

/// PDF over `bins` equal bins of v_hor/v_g on [0, max]; returns (centres, pdf_free, pdf_all).
pub fn pdf(
    v_hor_vg: &[f64],
    z_dl: &[f64],
    in_contact: &[bool],
    z0_dl: f64,
    bins: usize,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let below: Vec<(f64, bool)> = v_hor_vg
        .iter()
        .zip(z_dl)
        .zip(in_contact)
        .filter(|((_, z), _)| **z < z0_dl)
        .map(|((v, _), c)| (*v, *c))
        .collect();
    let max = below.iter().map(|(v, _)| *v).fold(0.0f64, f64::max);
    let top = if max > 0.0 { max * (1.0 + 1e-12) } else { 1.0 };
    let width = top / bins as f64;
    let histogram = |keep: &dyn Fn(bool) -> bool| {
        let mut counts = vec![0usize; bins];
        let mut total = 0usize;
        for &(v, contact) in &below {
            if keep(contact) {
                counts[((v / width) as usize).min(bins - 1)] += 1;
                total += 1;
            }
        }
        counts
            .iter()
            .map(|&c| {
                if total > 0 {
                    c as f64 / (total as f64 * width)
                } else {
                    0.0
                }
            })
            .collect::<Vec<_>>()
    };
    let centres = (0..bins).map(|i| (i as f64 + 0.5) * width).collect();
    (
        centres,
        histogram(&|contact| !contact),
        histogram(&|_| true),
    )
}

/// The centre of the fullest bin.
pub fn peak(centres: &[f64], pdf: &[f64]) -> f64 {
    let mut best = (f64::NAN, 0.0);
    for (&c, &p) in centres.iter().zip(pdf) {
        if p > best.1 {
            best = (c, p);
        }
    }
    best.0
}

/// Empirical CDF of the free samples below z0 at `v_cr_vg`: the trapping probability per
/// collision `P_t = ∫₀^{v_cr} PDF(v_hor)` (§11.4).
pub fn cdf_at(
    v_hor_vg: &[f64],
    z_dl: &[f64],
    in_contact: &[bool],
    z0_dl: f64,
    v_cr_vg: f64,
) -> f64 {
    let free: Vec<f64> = v_hor_vg
        .iter()
        .zip(z_dl)
        .zip(in_contact)
        .filter(|((_, z), c)| **z < z0_dl && !**c)
        .map(|((v, _), _)| *v)
        .collect();
    if free.is_empty() {
        return f64::NAN;
    }
    free.iter().filter(|&&v| v < v_cr_vg).count() as f64 / free.len() as f64
}

pub fn output(centres: Vec<f64>, pdf_free: Vec<f64>, pdf_all: Vec<f64>) -> MeasureOutput {
    let v_peak = peak(&centres, &pdf_free);
    let table = Table::new()
        .f64(hv::V_HOR_VG, centres)
        .f64(hv::PDF, pdf_free)
        .f64(hv::PDF_WITH_CONTACTS, pdf_all);
    MeasureOutput {
        tables: vec![(hv::TABLE.into(), table)],
        scalars: vec![(
            schema::summary::V_HOR_PEAK_VG.into(),
            Scalar::Number(v_peak),
        )],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pdf_integrates_to_one_and_cdf_counts() {
        let v: Vec<f64> = (0..1000).map(|i| i as f64 / 1000.0).collect();
        let z = vec![-5.0; 1000];
        let contact: Vec<bool> = (0..1000).map(|i| i % 10 == 0).collect();
        let (c, free, all) = pdf(&v, &z, &contact, -2.0, 20);
        let width = c[1] - c[0];
        assert!((free.iter().sum::<f64>() * width - 1.0).abs() < 1e-12);
        assert!((all.iter().sum::<f64>() * width - 1.0).abs() < 1e-12);
        // 900 free samples, those below 0.25: i in 0..250 not multiple of 10 → 225.
        assert!((cdf_at(&v, &z, &contact, -2.0, 0.25) - 225.0 / 900.0).abs() < 1e-15);
        // Samples above z0 are ignored.
        assert!(cdf_at(&v, &vec![0.0; 1000], &contact, -2.0, 0.25).is_nan());
    }
}
