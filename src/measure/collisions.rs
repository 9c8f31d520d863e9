//! `measure collisions`: k, collisions per d_l of descent below z0 (docs/physics.md §11.3, §14.7).
//!
//! A collision is a free → contact transition of an untrapped fine. Only events below z0
//! count; the descent D is the sum of −Δz over the steps spent below z0, which telescopes
//! to `Σ_fines max(0, z0 − z_end)` (an excursion that leaves the region upward adds zero;
//! an exited fine ends at the bed bottom). The debounced count ignores contacts after a
//! free interval shorter than 10 Δt (≈ t_c), i.e. micro-rebounds.

use crate::spec::{MeasureRow};
use super::{MeasureOutput, Observed, Scalar, StageReads, declares};
use crate::engine::fine::FineState;
use crate::engine::hooks::{ContactStart, FineHooks, Frame};
use crate::engine::percolation::{EngineSettings, FineRecord};
use crate::scene::{Measure, Scene};
use crate::tables::{Table, schema};

/// The measurement (its [`Observed`] implementation).
pub struct Collisions;

/// Bytes per collision event, for the work estimate: the record (56 B), its table row (8
/// columns of 8 B) and its share of the Parquet encoder's buffers.
const EVENT_BYTES: f64 = 150.0;
/// Collision events per fine and per bed diameter of descent: the paper's beds give 1–3 per
/// d_l; with a typical descent of half the box height (trapped fines stop within a few d_l,
/// passing ones cross it all), 2 per d_l of half the height is typical, not a bound.
const EVENTS_PER_DL: f64 = 2.0;

/// The event recorder is on when `collisions` is declared (or implied: `trapping_probability`
/// reads k from this measurement's stage).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Request;

impl Observed for Collisions {
    const ROW: MeasureRow = MeasureRow {
        name: "collisions",
        experiment: "percolation",
        params: &[],
        doc: "collisions per d_l",
    };
    type Request = Request;
    type Fine = CollisionRecorder;

    fn request(scene: &Scene, _settings: &EngineSettings) -> Option<Request> {
        declares(scene, Self::ROW.name).then_some(Request)
    }

    fn recorder(_request: &Request, index: u32) -> CollisionRecorder {
        CollisionRecorder::new(index)
    }

    /// The events are published by the engine stage itself (not copied by the measurement:
    /// they are the largest table of a run).
    fn raw_tables(
        _request: &Request,
        scene: &Scene,
        top: f64,
        _fines: &[FineRecord],
        recorders: Vec<CollisionRecorder>,
    ) -> Vec<(String, Table)> {
        let events: Vec<CollisionEvent> = recorders.into_iter().flat_map(|r| r.events).collect();
        let (d_l, v_g) = (scene.scales.d_l, scene.scales.v_g);
        vec![(
            schema::collisions::TABLE.into(),
            events_table(&events, d_l, top, v_g),
        )]
    }

    fn raw_bytes(_request: &Request, fines: f64, height_dl: f64) -> (f64, f64) {
        let published = fines * EVENTS_PER_DL * (0.5 * height_dl).max(1.0) * EVENT_BYTES;
        (published, 0.0)
    }

    const SUMMARY: &'static [&'static str] =
        &[schema::summary::K_DL, schema::summary::K_DL_DEBOUNCED];

    /// k d_l over the descent below z0, debounced at 10 Δt (≈ t_c).
    fn measure(_measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        use schema::{collisions as c, fines as f};
        let (k, k_debounced) = collisions_per_dl(
            reads.run_f64s(c::TABLE, c::Z_DL)?,
            reads.run_f64s(c::TABLE, c::FREE_BEFORE_S)?,
            reads.run_f64s(f::TABLE, f::Z_DL)?,
            reads.z0_dl,
            reads.z_bottom_dl()?,
            10.0 * reads.dt,
        );
        Ok(output(k, k_debounced))
    }
}

/// One free → contact transition (§11.3), with the impact kinematics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionEvent {
    pub fine: u32,
    /// Time of the first contact step, s.
    pub t: f64,
    /// Centre height at that step (bed frame), m.
    pub z: f64,
    /// Index of the sphere touched first (in the bed's order).
    pub bed_sphere: u32,
    /// Normal approach speed `−v·n` before the contact step, > 0, m/s.
    pub v_normal: f64,
    /// Tangential speed `|v − (v·n) n|` before the contact step, m/s.
    pub v_tangential: f64,
    /// The fine became free again after this contact phase.
    pub rebounded: bool,
    /// Free flight before this contact (since release for the first), s.
    pub free_before: f64,
}

/// Records one fine's collision events (the engine hook of `collisions` and
/// `trapping_probability`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CollisionRecorder {
    pub fine: u32,
    pub events: Vec<CollisionEvent>,
    /// The event of the current contact phase.
    open: Option<usize>,
}

impl CollisionRecorder {
    pub fn new(fine: u32) -> Self {
        CollisionRecorder {
            fine,
            ..Default::default()
        }
    }
}

impl FineHooks for CollisionRecorder {
    /// Impact speeds from the velocity before the step (still free flight) on the normal of
    /// the first sphere touched.
    fn on_contact_start(&mut self, frame: &Frame, start: &ContactStart, fine: &FineState) {
        let normal = start.normal(frame, fine.position);
        let v_n = start.v_before.dot(normal);
        self.events.push(CollisionEvent {
            fine: self.fine,
            t: start.n as f64 * frame.dt,
            z: fine.position.z,
            bed_sphere: start.sphere,
            v_normal: -v_n,
            v_tangential: (start.v_before - v_n * normal).length(),
            rebounded: false,
            free_before: (start.n - start.free_since) as f64 * frame.dt,
        });
        self.open = Some(self.events.len() - 1);
    }
    fn on_contact_end(&mut self, _frame: &Frame, _n: u64) {
        if let Some(e) = self.open.take() {
            self.events[e].rebounded = true;
        }
    }
}

/// The `collisions` table in the paper's frame (z from the bed top, in d_l; speeds in v_g).
pub fn events_table(e: &[CollisionEvent], d_l: f64, top: f64, v_g: f64) -> Table {
    Table::new()
        .u64(
            schema::collisions::FINE,
            e.iter().map(|c| c.fine as u64).collect(),
        )
        .f64(schema::collisions::T_S, e.iter().map(|c| c.t).collect())
        .f64(
            schema::collisions::Z_DL,
            e.iter().map(|c| (c.z - top) / d_l).collect(),
        )
        .u64(
            schema::collisions::BED_SPHERE,
            e.iter().map(|c| c.bed_sphere as u64).collect(),
        )
        .f64(
            schema::collisions::V_NORMAL_VG,
            e.iter().map(|c| c.v_normal / v_g).collect(),
        )
        .f64(
            schema::collisions::V_TANGENTIAL_VG,
            e.iter().map(|c| c.v_tangential / v_g).collect(),
        )
        .bool(
            schema::collisions::REBOUNDED,
            e.iter().map(|c| c.rebounded).collect(),
        )
        .f64(
            schema::collisions::FREE_BEFORE_S,
            e.iter().map(|c| c.free_before).collect(),
        )
}

/// `k d_l` and its debounced variant from the event columns (`z_dl`, `free_before_s`) and
/// the fines' final heights (exited fines clamped to the bottom).
pub fn collisions_per_dl(
    event_z_dl: &[f64],
    event_free_before_s: &[f64],
    fine_z_end_dl: &[f64],
    z0_dl: f64,
    z_bottom_dl: f64,
    debounce_s: f64,
) -> (f64, f64) {
    let descent: f64 = fine_z_end_dl
        .iter()
        .map(|&z| (z0_dl - z.max(z_bottom_dl)).max(0.0))
        .sum();
    let below = event_z_dl
        .iter()
        .zip(event_free_before_s)
        .filter(|(z, _)| **z < z0_dl);
    let (mut all, mut debounced) = (0usize, 0usize);
    for (_, &free) in below {
        all += 1;
        if free >= debounce_s {
            debounced += 1;
        }
    }
    if descent > 0.0 {
        (all as f64 / descent, debounced as f64 / descent)
    } else {
        (f64::NAN, f64::NAN)
    }
}

pub fn output(k_dl: f64, k_dl_debounced: f64) -> MeasureOutput {
    MeasureOutput {
        tables: vec![],
        scalars: vec![
            (schema::summary::K_DL.into(), Scalar::Number(k_dl)),
            (
                schema::summary::K_DL_DEBOUNCED.into(),
                Scalar::Number(k_dl_debounced),
            ),
        ],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_only_below_z0_over_the_descent() {
        // Two fines: one trapped at −6 (4 d_l below z0), one exited (30 d_l below z0).
        let fines = [-6.0, -40.0];
        // Events: one above z0 (ignored), three below, one of them a micro-rebound.
        let z = [-1.0, -3.0, -5.0, -10.0];
        let free = [1.0, 1.0, 1e-6, 1.0];
        let (k, kd) = collisions_per_dl(&z, &free, &fines, -2.0, -32.0, 1e-4);
        assert!((k - 3.0 / 34.0).abs() < 1e-15);
        assert!((kd - 2.0 / 34.0).abs() < 1e-15);
    }
}
