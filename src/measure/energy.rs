//! The energy account of each fine, as an engine hook: kinetic (translation and
//! rotation) + gravitational + the normal law's stored energy U(δ) of every overlap
//! (elastic and cohesive, docs/physics.md §2), against the energy at release.
//!
//! Every contact force other than the normal law's is a dashpot, a Coulomb slider or a
//! spring whose stored energy is ≥ 0 (docs/physics.md §3–§6), so with D(t) ≥ 0 the energy
//! dissipated so far and S(t) ≥ 0 the energy held in tangential, rolling and twisting
//! springs, exact dynamics give `E(t) = E_release − D(t) − S(t) ≤ E_release`. The observer
//! reports the worst excess `max_t (E(t) − E_release)` per fine, in m_f g d_l: energy the
//! integrator created. It is a one-sided account: dissipation and spring energy are not
//! tallied term by term, so an error that is absorbed by a spring or hidden in dissipation
//! is not seen (a lower bound on the imbalance).
//!
//! The account is closed by the work W_nc of every non-conservative force (dashpots,
//! tangential, rolling, twisting), which the engine accumulates per step in
//! [`FineState::nonconservative_work`]: `W_nc = −(D + S)`, so the imbalance
//! `E(t) − W_nc(t) − E_release` is zero for exact dynamics and, per fine, is the error of
//! the conservative integration (gravity and the normal law, whatever the frame the
//! scheme applies it in). Reported as its worst absolute value, in m_f g d_l. It does not
//! split D from S, so energy made inside a slot spring itself is not seen by it.
//!
//! Cost: one neighbour query and one U(δ) per integrated step (free flight is exact and
//! skipped), so it is opt-in: only `measure energy` turns the recorder and the engine's
//! accumulator on.

use crate::spec::{MeasureRow};
use super::{MeasureOutput, Observed, Scalar, StageReads, declares};
use crate::engine::fine::FineState;
use crate::engine::hooks::{FineHooks, Flight, Frame, Step};
use crate::engine::percolation::{EngineSettings, FineRecord};
use crate::physics::contact::normal::{AnyNormal, NormalModel};
use crate::physics::params::PairConstants;
use crate::scene::{Measure, Scene};
use crate::tables::{Table, schema};

/// The measurement (its [`Observed`] implementation).
pub struct Energy;

/// The account's constants (derived from the scene, which the key holds already).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Request {
    #[serde(skip)]
    pub scales: EnergyScales,
}

/// The stage-internal per-fine table and its columns (m_f g d_l; null for a fine with no
/// integrated step).
pub const RAW_TABLE: &str = "raw_energy";
const FINE: &str = "fine";
const EXCESS: &str = "excess_mgdl";
const IMBALANCE: &str = "imbalance_mgdl";

impl Observed for Energy {
    const ROW: MeasureRow = MeasureRow {
        name: "energy",
        experiment: "percolation",
        params: &[],
        doc: "worst energy imbalance and excess per fine",
    };
    type Request = Request;
    type Fine = EnergyRecorder;

    fn request(scene: &Scene, _settings: &EngineSettings) -> Option<Request> {
        declares(scene, Self::ROW.name).then(|| Request {
            scales: EnergyScales::of(scene),
        })
    }

    fn recorder(request: &Request, _index: u32) -> EnergyRecorder {
        EnergyRecorder::new(request.scales)
    }

    fn raw_tables(
        _request: &Request,
        _scene: &Scene,
        _top: f64,
        fines: &[FineRecord],
        recorders: Vec<EnergyRecorder>,
    ) -> Vec<(String, Table)> {
        let table = Table::new()
            .u64(FINE, fines.iter().map(|f| f.fine as u64).collect())
            .opt_f64(
                EXCESS,
                recorders.iter().map(EnergyRecorder::worst_excess_mgdl).collect(),
            )
            .opt_f64(
                IMBALANCE,
                recorders
                    .iter()
                    .map(EnergyRecorder::worst_imbalance_mgdl)
                    .collect(),
            );
        vec![(RAW_TABLE.into(), table)]
    }

    const SUMMARY: &'static [&'static str] = &[
        schema::summary::ENERGY_EXCESS_MAX,
        schema::summary::ENERGY_IMBALANCE_MAX,
    ];

    /// The worst over all fines (null when no fine integrated a step).
    fn measure(_measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        let raw = reads.run_table(RAW_TABLE)?;
        let worst = |column: &str| -> Result<Scalar, String> {
            let values = raw
                .column_opt_f64(column)
                .ok_or_else(|| format!("column `{column}` missing"))?;
            let max = values
                .iter()
                .flatten()
                .copied()
                .reduce(f64::max)
                .unwrap_or(f64::NAN);
            Ok(Scalar::Number(max))
        };
        Ok(MeasureOutput {
            tables: vec![],
            scalars: vec![
                (schema::summary::ENERGY_EXCESS_MAX.into(), worst(EXCESS)?),
                (schema::summary::ENERGY_IMBALANCE_MAX.into(), worst(IMBALANCE)?),
            ],
        })
    }
}

/// The constants of the account, shared by every fine of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyScales {
    pub law: AnyNormal,
    /// R_l + R_f, m.
    pub reach: f64,
    pub mass: f64,
    pub inertia: f64,
    /// g, m/s².
    pub g: f64,
    /// m_f g d_l, J (the unit of the reported excess).
    pub unit: f64,
}

impl EnergyScales {
    pub fn of(scene: &Scene) -> Self {
        let c = PairConstants::new(&scene.large, &scene.fine);
        EnergyScales {
            law: AnyNormal::new(&scene.contact.normal, &c),
            reach: c.fine_radius + c.large_radius,
            mass: c.fine_mass,
            inertia: c.fine_inertia,
            g: scene.scales.g,
            unit: c.fine_mass * scene.scales.g * scene.scales.d_l,
        }
    }

    /// E = ½ m v² + ½ I ω² + m g z + Σ U(δ_i) over the spheres the fine overlaps, J.
    pub fn energy(&self, frame: &Frame, fine: &FineState) -> f64 {
        let mut stored = 0.0;
        frame.grid.candidates(fine.position, |_, centre| {
            let overlap = self.reach - (fine.position - centre).length();
            // δ > 0: a JKR neck stretched to δ < 0 (U > 0) is left out, which can only
            // lower E (the account stays one-sided).
            if overlap > 0.0 {
                stored += self.law.potential(overlap);
            }
        });
        0.5 * self.mass * fine.velocity.length_squared()
            + 0.5 * self.inertia * fine.angular_velocity.length_squared()
            + self.mass * self.g * fine.position.z
            + stored
    }
}

/// One fine's account.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyRecorder {
    scales: EnergyScales,
    release: f64,
    /// Worst `E(t) − E_release` seen at an integrated step, J (−∞ before any).
    pub worst_excess: f64,
    /// Worst `|E(t) − W_nc(t) − E_release|`, J (0 before any step).
    pub worst_imbalance: f64,
    /// Integrated steps checked.
    pub checked: u64,
}

impl EnergyRecorder {
    pub fn new(scales: EnergyScales) -> Self {
        EnergyRecorder {
            scales,
            release: f64::NAN,
            worst_excess: f64::NEG_INFINITY,
            worst_imbalance: 0.0,
            checked: 0,
        }
    }

    /// The worst excess in m_f g d_l (`None` when no step was integrated).
    pub fn worst_excess_mgdl(&self) -> Option<f64> {
        (self.checked > 0).then(|| self.worst_excess / self.scales.unit)
    }

    /// The worst imbalance in m_f g d_l (`None` when no step was integrated).
    pub fn worst_imbalance_mgdl(&self) -> Option<f64> {
        (self.checked > 0).then(|| self.worst_imbalance / self.scales.unit)
    }

    fn check(&mut self, frame: &Frame, fine: &FineState) {
        let e = self.scales.energy(frame, fine);
        // A non-finite energy is itself the worst imbalance (the engine stops on it).
        let excess = if e.is_finite() {
            e - self.release
        } else {
            f64::INFINITY
        };
        self.worst_excess = self.worst_excess.max(excess);
        let imbalance = (e - fine.nonconservative_work - self.release).abs();
        // NaN-safe: a non-finite account is the worst imbalance.
        self.worst_imbalance = if imbalance.is_finite() {
            self.worst_imbalance.max(imbalance)
        } else {
            f64::INFINITY
        };
        self.checked += 1;
    }
}

impl FineHooks for EnergyRecorder {
    fn nonconservative_work(&self) -> bool {
        true
    }
    fn on_release(&mut self, frame: &Frame, fine: &FineState) {
        // W_nc counts from here (a fine is released at rest, with nothing accumulated).
        self.release = self.scales.energy(frame, fine) - fine.nonconservative_work;
    }
    /// Free flight is the exact parabola: energy is conserved there up to round-off, and
    /// the next integrated step checks the state it leads to.
    fn on_flight(&mut self, _frame: &Frame, _flight: &Flight, _fine: &FineState) {}
    fn on_step(&mut self, frame: &Frame, _step: &Step, fine: &FineState) {
        self.check(frame, fine);
    }
    /// The final state too (the step that retires or exits a fine has no `on_step`).
    fn on_end(
        &mut self,
        frame: &Frame,
        _n: u64,
        _ending: crate::engine::percolation::FinalState,
        fine: &FineState,
        _contacts: usize,
    ) {
        self.check(frame, fine);
    }
}
