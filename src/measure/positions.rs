//! `measure positions { at }`: every fine's position, velocity and state at the requested
//! times (docs/physics.md §14.7), recorded by an engine hook at the nearest step.

use crate::spec::{EXPORT, Kind, MeasureRow, SNAPSHOT_TIME, key};
use crate::units::{TIME};
use super::{MeasureOutput, Observed, StageBytes, StageReads};
use crate::engine::fine::FineState;
use crate::engine::hooks::{FineHooks, Flight, Frame, Step};
use crate::engine::percolation::flight::parabola;
use crate::engine::percolation::{EngineSettings, FinalState, FineRecord};
use crate::scene::{Experiment, Measure, Scene};
use crate::tables::{Table, schema};
use glam::DVec3;
use std::sync::Arc;

/// The snapshot times of `measure positions { at }`, s.
pub fn times(measure: &Measure) -> &[f64] {
    measure.numbers("at")
}

/// The particle files of `measure positions { export }`.
pub fn exports(measure: &Measure) -> &[crate::scene::Export] {
    measure.exports("export")
}

/// The measurement (its [`Observed`] implementation).
pub struct Positions;

/// Bytes per snapshot row, for the work estimate: the record (56 B), the gathered copy and
/// the table row (the measurement stage's copy is counted there).
const SNAPSHOT_BYTES: f64 = 200.0;

/// How snapshots are taken, hashed with their times (so only runs that declare `positions`
/// change key when it changes). 1: a snapshot inside a free-flight jump samples the jump's
/// parabola; before, the engine cut the jump at the snapshot step, which moved the
/// trajectory at round-off and so the run's statistics.
const SNAPSHOT_SAMPLING: u32 = 1;

/// The snapshot plan: (step, requested time), from [`snapshot_steps`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Request {
    /// [`SNAPSHOT_SAMPLING`].
    pub sampling: u32,
    pub times: Vec<f64>,
    #[serde(skip)]
    pub plan: Arc<[(u64, f64)]>,
}

impl Observed for Positions {
    const ROW: MeasureRow = MeasureRow {
        name: "positions",
        experiment: "percolation",
        params: &[
            key("at", Kind::Quantities(TIME), SNAPSHOT_TIME, "snapshot times"),
            EXPORT,
        ],
        doc: "positions of all fines at given times",
    };
    type Request = Request;
    type Fine = SnapshotRecorder;

    fn request(scene: &Scene, _settings: &EngineSettings) -> Option<Request> {
        let times: Vec<f64> = scene
            .measures
            .iter()
            .filter(|m| m.is(Self::ROW.name))
            .flat_map(|m| times(m).iter().copied())
            .collect();
        let Experiment::Percolation { dt, until, .. } = scene.experiment else {
            return None;
        };
        (!times.is_empty()).then(|| Request {
            sampling: SNAPSHOT_SAMPLING,
            plan: snapshot_steps(&times, dt, until).into(),
            times,
        })
    }

    fn recorder(request: &Request, index: u32) -> SnapshotRecorder {
        SnapshotRecorder::new(index, request.plan.clone())
    }

    /// Rows by snapshot time, then fine.
    fn raw_tables(
        _request: &Request,
        scene: &Scene,
        top: f64,
        _fines: &[FineRecord],
        recorders: Vec<SnapshotRecorder>,
    ) -> Vec<(String, Table)> {
        let mut snapshots: Vec<Vec<SnapshotRow>> = Vec::new();
        for recorder in recorders {
            for (k, row) in recorder.rows {
                if snapshots.len() <= k {
                    snapshots.resize_with(k + 1, Vec::new);
                }
                snapshots[k].push(row);
            }
        }
        let rows: Vec<SnapshotRow> = snapshots.into_iter().flatten().collect();
        let s = &scene.scales;
        let table = positions_table(&rows, s.d_l, top, s.v_g, s.t_g);
        vec![(schema::positions::RAW_TABLE.into(), table)]
    }

    fn raw_bytes(request: &Request, fines: f64, _height_dl: f64) -> (f64, f64) {
        (0.0, fines * request.times.len() as f64 * SNAPSHOT_BYTES)
    }

    const SUMMARY: &'static [&'static str] = &[];

    /// Publishes the engine stage's snapshots.
    fn measure(_measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        let snapshots = reads.run_table(schema::positions::RAW_TABLE)?;
        Ok(MeasureOutput {
            tables: vec![(schema::positions::TABLE.into(), snapshots.clone())],
            scalars: vec![],
        })
    }

    /// A snapshot after `until` would only repeat the final state under a later time.
    fn check(measure: &Measure, scene: &Scene) -> Option<(&'static str, String)> {
        let Experiment::Percolation { dt, until, .. } = scene.experiment else {
            return None;
        };
        // A little above `until` is its last step (until/dt rounded up).
        let late = *times(measure).iter().find(|&&t| t > until + dt)?;
        let t_g = scene.scales.t_g;
        Some((
            "at",
            format!(
                "a snapshot at {:.4} t_g is after `until` = {:.4} t_g: it would only repeat \
                 the final state under a later time; snapshots must be within the run (the one \
                 at `until` is the final state)",
                late / t_g,
                until / t_g
            ),
        ))
    }

    fn stage_bytes(measure: &Measure, fines: f64) -> Option<StageBytes> {
        let at = times(measure);
        Some(StageBytes {
            bytes: fines * at.len() as f64 * SNAPSHOT_BYTES,
            drivers: format!("{} snapshots × {fines} fines", at.len()),
            keys: &["positions", "count"],
        })
    }
}

/// Position and state of one fine at one snapshot time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnapshotRow {
    /// Requested snapshot time, s (the state is the one at the nearest step, or at `until`).
    pub time: f64,
    pub fine: u32,
    /// Centre, x, y wrapped; bed frame, m.
    pub position: DVec3,
    /// `"moving"`, `"trapped"` or `"exited"`.
    pub state: &'static str,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Bed spheres touched.
    pub contacts: u32,
}

/// The snapshot steps of a run: (step, requested time), sorted by step then time. A time
/// maps to its nearest step; at or after `until`, to the last one (the final state).
pub fn snapshot_steps(times: &[f64], dt: f64, until: f64) -> Vec<(u64, f64)> {
    let steps = (until / dt).ceil() as u64;
    let mut plan: Vec<(u64, f64)> = times
        .iter()
        .map(|&t| {
            let n = if t >= until {
                steps
            } else {
                ((t / dt).round().max(0.0) as u64).min(steps)
            };
            (n, t)
        })
        .collect();
    plan.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    plan
}

/// Records one fine's snapshots. A snapshot inside a free-flight jump samples the jump's
/// parabola: cutting the jump there instead would move the trajectory at round-off, which
/// the bed's chaos amplifies into different statistics (an observer must not change the run).
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotRecorder {
    pub fine: u32,
    plan: Arc<[(u64, f64)]>,
    next: usize,
    /// (index into the plan, row).
    pub rows: Vec<(usize, SnapshotRow)>,
}

impl SnapshotRecorder {
    pub fn new(fine: u32, plan: Arc<[(u64, f64)]>) -> Self {
        SnapshotRecorder {
            fine,
            plan,
            next: 0,
            rows: Vec::new(),
        }
    }

    /// Rows of every planned snapshot at step `n`.
    fn take_at(
        &mut self,
        frame: &Frame,
        n: u64,
        fine: &FineState,
        label: &'static str,
        contacts: usize,
    ) {
        while let Some(&(s, time)) = self.plan.get(self.next) {
            if s != n {
                break;
            }
            self.push(frame, time, fine, label, contacts);
        }
    }

    fn push(
        &mut self,
        frame: &Frame,
        time: f64,
        fine: &FineState,
        label: &'static str,
        contacts: usize,
    ) {
        let row = SnapshotRow {
            time,
            fine: self.fine,
            position: frame.grid.wrap(fine.position),
            state: label,
            velocity: fine.velocity,
            contacts: contacts as u32,
        };
        self.rows.push((self.next, row));
        self.next += 1;
    }
}

impl FineHooks for SnapshotRecorder {
    fn on_release(&mut self, frame: &Frame, fine: &FineState) {
        self.take_at(frame, 0, fine, "moving", 0);
    }
    fn on_flight(&mut self, frame: &Frame, f: &Flight, fine: &FineState) {
        // The step that exits is the end's (`on_end`, "exited").
        let last = if f.exits {
            f.from + f.k - 1
        } else {
            f.from + f.k
        };
        while let Some(&(s, _)) = self.plan.get(self.next) {
            if s > last {
                break;
            }
            let tau = s.saturating_sub(f.from) as f64 * frame.dt;
            let at = FineState {
                position: parabola(f.x, f.v, frame.gravity, tau),
                velocity: f.v + frame.gravity * tau,
                ..*fine
            };
            self.take_at(frame, s, &at, "moving", 0);
        }
    }
    fn on_step(&mut self, frame: &Frame, step: &Step, fine: &FineState) {
        let label = if step.resting { "trapped" } else { "moving" };
        self.take_at(frame, step.n, fine, label, step.contacts);
    }
    /// Snapshots after the end hold the final state.
    fn on_end(
        &mut self,
        frame: &Frame,
        _n: u64,
        ending: FinalState,
        fine: &FineState,
        contacts: usize,
    ) {
        let label = match ending {
            FinalState::Trapped => "trapped",
            FinalState::Exited => "exited",
            FinalState::Free => "moving",
        };
        while let Some(&(_, time)) = self.plan.get(self.next) {
            self.push(frame, time, fine, label, contacts);
        }
    }
}

/// The `positions` table in the paper's frame (z from the bed top, lengths in d_l, speeds
/// in v_g, times also in t_g).
pub fn positions_table(p: &[SnapshotRow], d_l: f64, top: f64, v_g: f64, t_g: f64) -> Table {
    Table::new()
        .f64(
            schema::positions::TIME_S,
            p.iter().map(|r| r.time).collect(),
        )
        .f64(
            schema::positions::TIME_TG,
            p.iter().map(|r| r.time / t_g).collect(),
        )
        .u64(
            schema::positions::FINE,
            p.iter().map(|r| r.fine as u64).collect(),
        )
        .f64(
            schema::positions::X_DL,
            p.iter().map(|r| r.position.x / d_l).collect(),
        )
        .f64(
            schema::positions::Y_DL,
            p.iter().map(|r| r.position.y / d_l).collect(),
        )
        .f64(
            schema::positions::Z_DL,
            p.iter().map(|r| (r.position.z - top) / d_l).collect(),
        )
        .string(
            schema::positions::STATE,
            p.iter().map(|r| r.state.to_string()).collect(),
        )
        .f64(
            schema::positions::VX_VG,
            p.iter().map(|r| r.velocity.x / v_g).collect(),
        )
        .f64(
            schema::positions::VY_VG,
            p.iter().map(|r| r.velocity.y / v_g).collect(),
        )
        .f64(
            schema::positions::VZ_VG,
            p.iter().map(|r| r.velocity.z / v_g).collect(),
        )
        .u64(
            schema::positions::CONTACTS,
            p.iter().map(|r| r.contacts as u64).collect(),
        )
}
