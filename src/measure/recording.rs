//! What the percolation engine records for the declared measurements, as engine hooks
//!: the engine knows no measurement; the stage builds [`Recorders`] from
//! [`Recording`] and merges each fine's records in fine order (thread-count independent).

use super::collisions::{CollisionEvent, CollisionRecorder};
use super::energy::{EnergyRecorder, EnergyScales};
use super::horizontal_velocity::{HorizontalSample, SampleRecorder};
use super::positions::{SnapshotRecorder, SnapshotRow, snapshot_steps};
use super::{ObservedFine, ObservedRequests};
use crate::bed::Bed;
use crate::engine::hooks::Hooks;
use crate::engine::percolation::FineRecord;
use crate::engine::percolation::{self as engine, EngineError, EngineSettings, EngineStats};
use crate::scene::{Experiment, Measure, Scene};
use std::sync::Arc;

/// What the engine must record for the declared measurements (part of its stage key: a
/// scene without `measure collisions` records no events and pays nothing for them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Collision events (free → contact transitions), for `collisions` and
    /// `trapping_probability`.
    pub collisions: bool,
    /// v_hor samples, for `horizontal_velocity` and `trapping_probability`.
    pub horizontal_samples: bool,
    /// Snapshot times, s (`measure positions`).
    pub snapshots: Vec<f64>,
    /// The per-fine energy account ([`super::energy`]; opt-in: one neighbour query per
    /// integrated step). Left out of the key when off, so keys of runs without it are
    /// unchanged.
    pub energy: bool,
    /// What the observed measurements ([`super::Observed`]) record; absent from the key
    /// when none is declared, so keys of runs without them are unchanged.
    pub observed: ObservedRequests,
}

/// How snapshots are taken, hashed with their times (so only runs that declare `positions`
/// change key when it changes). 1: a snapshot inside a free-flight jump samples the jump's
/// parabola; before, the engine cut the jump at the snapshot step, which moved the
/// trajectory at round-off and so the run's statistics.
const SNAPSHOT_SAMPLING: u32 = 1;

/// The stage key's form of a [`Recording`]: the derived form of its first four fields
/// (non-empty snapshot times paired with [`SNAPSHOT_SAMPLING`]; `energy` skipped when off,
/// as `#[serde(skip_serializing_if)]` does), then `observed`
/// only when some observed measurement is declared. No trace of it otherwise: the key
/// serializer marks a skipped field, which would change every existing key.
impl serde::Serialize for Recording {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let observed = !self.observed.is_empty();
        let len = 3 + usize::from(self.energy) + usize::from(observed);
        let mut s = serializer.serialize_struct("Recording", len)?;
        s.serialize_field("collisions", &self.collisions)?;
        s.serialize_field("horizontal_samples", &self.horizontal_samples)?;
        if self.snapshots.is_empty() {
            s.serialize_field("snapshots", &self.snapshots)?;
        } else {
            s.serialize_field("snapshots", &(SNAPSHOT_SAMPLING, &self.snapshots))?;
        }
        if self.energy {
            s.serialize_field("energy", &self.energy)?;
        } else {
            s.skip_field("energy")?;
        }
        if observed {
            s.serialize_field("observed", &self.observed)?;
        }
        s.end()
    }
}

impl Recording {
    /// The records the scene's measurements read.
    pub fn of(scene: &Scene) -> Self {
        let mut recording = Recording {
            observed: ObservedRequests::of(scene),
            ..Recording::default()
        };
        for measure in &scene.measures {
            match measure {
                Measure::Collisions => recording.collisions = true,
                Measure::HorizontalVelocity { .. } => recording.horizontal_samples = true,
                Measure::TrappingProbability => {
                    recording.collisions = true;
                    recording.horizontal_samples = true;
                }
                Measure::Positions { at, .. } => recording.snapshots.extend(at),
                Measure::Energy => recording.energy = true,
                _ => {}
            }
        }
        recording
    }
}

/// The hooks of a [`Recording`]: one optional recorder per record kind (an absent one
/// costs a predictable branch per hook call).
#[derive(Clone, Debug)]
pub struct Recorders {
    collisions: bool,
    /// v_hor sampling interval, steps (when sampling).
    samples: Option<u64>,
    /// Snapshot plan (when snapshots are asked for).
    snapshots: Option<Arc<[(u64, f64)]>>,
    /// Energy account constants (when asked for).
    energy: Option<EnergyScales>,
    /// The observed measurements' requests.
    observed: ObservedRequests,
}

/// The per-fine recorders.
pub type FineRecorders = (
    (
        (Option<CollisionRecorder>, Option<EnergyRecorder>),
        (Option<SampleRecorder>, Option<SnapshotRecorder>),
    ),
    ObservedFine,
);

impl Recorders {
    pub fn new(scene: &Scene, recording: &Recording, settings: &EngineSettings) -> Self {
        let plan = match scene.experiment {
            Experiment::Percolation { dt, until, .. } if !recording.snapshots.is_empty() => {
                Some(snapshot_steps(&recording.snapshots, dt, until).into())
            }
            _ => None,
        };
        Recorders {
            collisions: recording.collisions,
            samples: recording
                .horizontal_samples
                .then_some(settings.sample_interval_steps),
            snapshots: plan,
            energy: recording.energy.then(|| EnergyScales::of(scene)),
            observed: recording.observed.clone(),
        }
    }
}

impl Hooks for Recorders {
    type Fine = FineRecorders;
    fn fine(&self, index: u32) -> FineRecorders {
        (
            (
                (
                    self.collisions.then(|| CollisionRecorder::new(index)),
                    self.energy.map(EnergyRecorder::new),
                ),
                (
                    self.samples.map(|i| SampleRecorder::new(index, i)),
                    self.snapshots
                        .as_ref()
                        .map(|plan| SnapshotRecorder::new(index, plan.clone())),
                ),
            ),
            self.observed.fine(index),
        )
    }
}

/// Everything a recorded percolation run produces; records sorted by (fine, t), snapshots by
/// (snapshot time, fine).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PercolationRun {
    pub fines: Vec<FineRecord>,
    pub collisions: Vec<CollisionEvent>,
    pub samples: Vec<HorizontalSample>,
    pub snapshots: Vec<SnapshotRow>,
    /// Worst energy excess over all fines, m_f g d_l ([`super::energy`]; `None` when not
    /// recorded or no step was integrated).
    pub energy_excess_max: Option<f64>,
    /// Worst |energy imbalance| over all fines, m_f g d_l ([`super::energy`]; `None` as
    /// above).
    pub energy_imbalance_max: Option<f64>,
    /// The observed measurements' recorders, in fine order (their tables:
    /// [`ObservedRequests::raw_tables`]).
    pub observed: Vec<ObservedFine>,
    pub stats: EngineStats,
}

/// Merge the per-fine records (given in fine order).
pub fn merge(run: engine::EngineRun<FineRecorders>) -> PercolationRun {
    let mut out = PercolationRun {
        fines: run.fines,
        stats: run.stats,
        ..Default::default()
    };
    let mut snapshots: Vec<Vec<SnapshotRow>> = Vec::new();
    for (((collisions, energy), (samples, positions)), observed) in run.observers {
        out.observed.push(observed);
        if let Some(c) = collisions {
            out.collisions.extend(c.events);
        }
        if let Some(x) = energy.as_ref().and_then(EnergyRecorder::worst_excess_mgdl) {
            out.energy_excess_max = Some(out.energy_excess_max.map_or(x, |m: f64| m.max(x)));
        }
        if let Some(x) = energy
            .as_ref()
            .and_then(EnergyRecorder::worst_imbalance_mgdl)
        {
            out.energy_imbalance_max = Some(out.energy_imbalance_max.map_or(x, |m: f64| m.max(x)));
        }
        if let Some(s) = samples {
            out.samples.extend(s.samples);
        }
        if let Some(p) = positions {
            for (k, row) in p.rows {
                if snapshots.len() <= k {
                    snapshots.resize_with(k + 1, Vec::new);
                }
                snapshots[k].push(row);
            }
        }
    }
    out.snapshots = snapshots.into_iter().flatten().collect();
    out
}

/// The percolation engine with the records `recording` asks for.
pub fn run_percolation(
    scene: &Scene,
    bed: &Bed,
    recording: &Recording,
    settings: &EngineSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<PercolationRun, EngineError> {
    let recorders = Recorders::new(scene, recording, settings);
    engine::run_percolation(scene, bed, &recorders, settings, progress).map(merge)
}
