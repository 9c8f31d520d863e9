//! `measure residence`: how long each fine stays in the bed below z0 (docs/physics.md §11.7):
//! from its first passage of z0 until it is trapped, exits the bed bottom, or the run ends
//! (then it is censored, state `free`). The worked example of "adding a measurement"
//! (docs/extending.md): this file holds the recorder, its tables' schema and its summary scalars; one
//! line in `measure/mod.rs` (`measurements!`) wires it in.

use crate::spec::{MeasureRow};
use super::{MeasureOutput, Observed, Scalar, StageReads, declares};
use crate::engine::fine::FineState;
use crate::engine::hooks::{FineHooks, Flight, Frame, Step};
use crate::engine::percolation::{EngineSettings, FinalState, FineRecord};
use crate::scene::{Measure, Scene};
use crate::tables::{Table, schema as shared};

/// Table and column names, shared by the stages that write them and the report that reads
/// them.
pub mod schema {
    /// One row per fine that passed z0: `residence.parquet`.
    pub const TABLE: &str = "residence";
    /// The engine stage's copy (stage-internal), which the measurement publishes.
    pub const RAW_TABLE: &str = "raw_residence";
    pub const FINE: &str = "fine";
    /// `trapped`, `exited` or `free` (still moving at `until`: a censored residence).
    pub const STATE: &str = "state";
    /// First passage of z0, s.
    pub const T_Z0_S: &str = "t_z0_s";
    /// Trapping, exit or `until`, s (as `fines.parquet`'s `t_end_s`).
    pub const T_END_S: &str = "t_end_s";
    pub const RESIDENCE_S: &str = "residence_s";
    /// Residence in t_g = √(d_l/g).
    pub const RESIDENCE_TG: &str = "residence_tg";
    /// Summary: fines that passed z0.
    pub const PASSED: &str = "residence_passed";
    /// Summary: median residence of the fines that exited, t_g (null without any).
    pub const EXITED_MEDIAN_TG: &str = "residence_exited_median_tg";
    /// Summary: median residence of the fines trapped after passing z0, t_g (null without any).
    pub const TRAPPED_MEDIAN_TG: &str = "residence_trapped_median_tg";
}

/// The measurement (its [`Observed`] implementation).
pub struct Residence;

/// What the engine records: z0 relative to the bed top, m (negative below it).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Request {
    pub z0: f64,
}

/// Time at which the parabola from height `h ≥ 0` above a level, vertical speed `v_z`,
/// acceleration `−g`, reaches that level: the positive root of `½ g τ² − v_z τ − h = 0`, in
/// the form without cancellation for either sign of v_z (as `flight::first_step_below`).
#[inline]
pub fn parabola_passage(h: f64, v_z: f64, g: f64) -> f64 {
    let root = (v_z * v_z + 2.0 * g * h).sqrt();
    if v_z < 0.0 {
        2.0 * h / (root - v_z)
    } else if g > 0.0 {
        (v_z + root) / g
    } else {
        f64::INFINITY
    }
}

/// One fine's first passage of z0 (docs/physics.md §11.7).
#[derive(Clone, Debug, PartialEq)]
pub struct ResidenceRecorder {
    /// z0 relative to the bed top, m.
    z0: f64,
    /// Last state seen: step and centre height, m.
    last: (u64, f64),
    /// Time of the first passage, s.
    pub passed: Option<f64>,
}

impl ResidenceRecorder {
    pub fn new(z0: f64) -> Self {
        ResidenceRecorder {
            z0,
            last: (0, f64::INFINITY),
            passed: None,
        }
    }

    /// An integrated step from the last state to step `n` (height `z`): the passage is
    /// interpolated linearly in z inside the step (error below one Δt).
    fn stepped(&mut self, frame: &Frame, n: u64, z: f64) {
        let level = frame.top + self.z0;
        if self.passed.is_none() && n > self.last.0 && z < level {
            let (t0, t1) = (self.last.0 as f64 * frame.dt, n as f64 * frame.dt);
            let share = ((self.last.1 - level) / (self.last.1 - z)).clamp(0.0, 1.0);
            self.passed = Some(t0 + (t1 - t0) * share);
        }
        self.last = (n, z);
    }
}

impl FineHooks for ResidenceRecorder {
    fn on_release(&mut self, frame: &Frame, fine: &FineState) {
        self.last = (0, fine.position.z);
        if fine.position.z < frame.top + self.z0 {
            self.passed = Some(0.0); // released below z0
        }
    }
    /// The jump is the exact parabola, so the passage is exact: a downward-opening parabola
    /// above z0 at both ends of a jump is above it in between.
    fn on_flight(&mut self, frame: &Frame, flight: &Flight, fine: &FineState) {
        let level = frame.top + self.z0;
        let end = flight.from + flight.k;
        if self.passed.is_none() && fine.position.z < level {
            let h = (flight.x.z - level).max(0.0);
            let tau = parabola_passage(h, flight.v.z, -frame.gravity.z);
            let span = flight.k as f64 * frame.dt;
            self.passed = Some(flight.from as f64 * frame.dt + tau.clamp(0.0, span));
        }
        self.last = (end, fine.position.z);
    }
    fn on_step(&mut self, frame: &Frame, step: &Step, fine: &FineState) {
        self.stepped(frame, step.n, fine.position.z);
    }
    /// The step that retires or exits a fine has no `on_step`.
    fn on_end(
        &mut self,
        frame: &Frame,
        n: u64,
        _ending: FinalState,
        fine: &FineState,
        _contacts: usize,
    ) {
        self.stepped(frame, n, fine.position.z);
    }
}

/// Median of `values` (mean of the middle two for an even count; NaN when empty).
pub fn median(mut values: Vec<f64>) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    let m = values.len() / 2;
    if values.len() % 2 == 1 {
        values[m]
    } else {
        0.5 * (values[m - 1] + values[m])
    }
}

impl Observed for Residence {
    const ROW: MeasureRow = MeasureRow {
        name: "residence",
        experiment: "percolation",
        params: &[],
        doc: "time below z0 until trapped, exited or the end, per fine (§11.7)",
    };
    type Request = Request;
    type Fine = ResidenceRecorder;

    fn request(scene: &Scene, _settings: &EngineSettings) -> Option<Request> {
        declares(scene, Self::ROW.name).then(|| Request { z0: scene.z0() })
    }

    fn recorder(request: &Request, _index: u32) -> ResidenceRecorder {
        ResidenceRecorder::new(request.z0)
    }

    fn raw_tables(
        _request: &Request,
        scene: &Scene,
        _top: f64,
        fines: &[FineRecord],
        recorders: Vec<ResidenceRecorder>,
    ) -> Vec<(String, Table)> {
        use schema as c;
        let rows: Vec<(&FineRecord, f64)> = fines
            .iter()
            .zip(&recorders)
            .filter_map(|(f, r)| Some((f, r.passed?)))
            .collect();
        let residence: Vec<f64> = rows.iter().map(|(f, t)| f.t_end - t).collect();
        let t_g = scene.scales.t_g;
        let table = Table::new()
            .u64(c::FINE, rows.iter().map(|(f, _)| f.fine as u64).collect())
            .string(
                c::STATE,
                rows.iter().map(|(f, _)| f.state.as_str().into()).collect(),
            )
            .f64(c::T_Z0_S, rows.iter().map(|(_, t)| *t).collect())
            .f64(c::T_END_S, rows.iter().map(|(f, _)| f.t_end).collect())
            .f64(c::RESIDENCE_TG, residence.iter().map(|r| r / t_g).collect())
            .f64(c::RESIDENCE_S, residence);
        vec![(c::RAW_TABLE.into(), table)]
    }

    const SUMMARY: &'static [&'static str] =
        &[schema::PASSED, schema::EXITED_MEDIAN_TG, schema::TRAPPED_MEDIAN_TG];
    fn measure(_measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        use schema as c;
        let raw = reads.run_table(c::RAW_TABLE)?;
        let state = raw
            .column_string(c::STATE)
            .ok_or_else(|| format!("column `{}` missing", c::STATE))?;
        let residence = raw
            .column_f64(c::RESIDENCE_TG)
            .ok_or_else(|| format!("column `{}` missing", c::RESIDENCE_TG))?;
        let of = |which: &str| -> Vec<f64> {
            state
                .iter()
                .zip(residence)
                .filter(|(s, _)| s.as_str() == which)
                .map(|(_, r)| *r)
                .collect()
        };
        Ok(MeasureOutput {
            tables: vec![(c::TABLE.into(), raw.clone())],
            scalars: vec![
                (c::PASSED.into(), Scalar::Count(raw.len() as u64)),
                (
                    c::EXITED_MEDIAN_TG.into(),
                    Scalar::Number(median(of(shared::fines::EXITED))),
                ),
                (
                    c::TRAPPED_MEDIAN_TG.into(),
                    Scalar::Number(median(of(shared::fines::TRAPPED))),
                ),
            ],
        })
    }
}
