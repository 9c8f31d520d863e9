//! What the percolation engine records for the declared measurements, as engine hooks: the
//! engine knows no measurement; the stage builds [`Recorders`] from [`Recording`] (the
//! measurements' own requests, [`super::Observed::request`]) and keeps each fine's recorders
//! in fine order (thread-count independent).

use super::{ObservedFine, ObservedRequests};
use crate::bed::Bed;
use crate::engine::hooks::Hooks;
use crate::engine::percolation::FineRecord;
use crate::engine::percolation::{self as engine, EngineError, EngineSettings, EngineStats};
use crate::scene::Scene;

/// What the engine must record for the declared measurements (part of its stage key: a
/// scene without `measure collisions` records no events and pays nothing for them).
pub type Recording = ObservedRequests;

/// The hooks of a [`Recording`]: one optional recorder per measurement (an absent one costs
/// a predictable branch per hook call).
#[derive(Clone, Debug)]
pub struct Recorders {
    observed: ObservedRequests,
}

impl Recorders {
    pub fn new(recording: &Recording) -> Self {
        Recorders {
            observed: recording.clone(),
        }
    }
}

impl Hooks for Recorders {
    type Fine = ObservedFine;
    fn fine(&self, index: u32) -> ObservedFine {
        self.observed.fine(index)
    }
}

/// Everything a recorded percolation run produces, in fine order.
#[derive(Clone, Debug, PartialEq)]
pub struct PercolationRun {
    pub fines: Vec<FineRecord>,
    /// Every fine's recorders (their tables: [`ObservedRequests::raw_tables`]).
    pub observed: Vec<ObservedFine>,
    pub stats: EngineStats,
}

/// The percolation engine with the records `recording` asks for.
pub fn run_percolation(
    scene: &Scene,
    bed: &Bed,
    recording: &Recording,
    settings: &EngineSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<PercolationRun, EngineError> {
    run_percolation_among(scene, bed, None, recording, settings, progress)
}

/// [`run_percolation`] in a bed whose spheres move along `trajectory` (frame 0 is `bed`).
pub fn run_percolation_among(
    scene: &Scene,
    bed: &Bed,
    trajectory: Option<&crate::bed::trajectory::Trajectory>,
    recording: &Recording,
    settings: &EngineSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<PercolationRun, EngineError> {
    let recorders = Recorders::new(recording);
    engine::run_percolation_among(scene, bed, trajectory, &recorders, settings, progress).map(
        |run| PercolationRun {
            fines: run.fines,
            observed: run.observers,
            stats: run.stats,
        },
    )
}

impl PercolationRun {
    /// Every fine's collision events, by fine then time (empty when not recorded).
    pub fn collisions(&self) -> Vec<super::collisions::CollisionEvent> {
        let recorders = self.observed.iter().filter_map(|o| o.collisions.as_ref());
        recorders.flat_map(|c| c.events.iter().copied()).collect()
    }

    /// Every fine's v_hor samples, by fine then time (empty when not recorded).
    pub fn samples(&self) -> Vec<super::horizontal_velocity::HorizontalSample> {
        let recorders = self
            .observed
            .iter()
            .filter_map(|o| o.horizontal_velocity.as_ref());
        recorders.flat_map(|s| s.samples.iter().copied()).collect()
    }

    /// The snapshot rows, by snapshot then fine (empty when not recorded).
    pub fn snapshots(&self) -> Vec<super::positions::SnapshotRow> {
        let mut by_snapshot: Vec<Vec<super::positions::SnapshotRow>> = Vec::new();
        for recorder in self.observed.iter().filter_map(|o| o.positions.as_ref()) {
            for &(k, row) in &recorder.rows {
                if by_snapshot.len() <= k {
                    by_snapshot.resize_with(k + 1, Vec::new);
                }
                by_snapshot[k].push(row);
            }
        }
        by_snapshot.into_iter().flatten().collect()
    }
}
