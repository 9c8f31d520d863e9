//! The three integrators side by side on their hard cases: error against the exact
//! 1-D solution and cost per contact, for each scheme and setting.
//!
//! Settings: the paper's `synchronized` (§7.2) and the `standard` velocity Verlet (§7.1) at
//! Δt ∈ [`FIXED_DT_TC`] t_c, and `adaptive` at the tolerances [`ADAPTIVE_TOLERANCES`] (its Δt
//! is the grid of samples only; [`ADAPTIVE_DT_TC`]). Cases ([`cases`]): head-on e_eff (Bo 0,
//! e_n 0.8 / 0.2 / 0.05 at v_g; Bo 8, e_n 0.2 at 0.3 v_g), the sticking threshold against v_cr
//! (Bo 8, e_n 0.2), the energy drift of an elastic bounce over [`kernel::ELASTIC_BOUNCES`]
//! bounces, and the single-impact scatter over the contact-onset phase (Bo 8, e_n 0.8, v_g).
//! The reference is the gravity-consistent 1-D normal-collision equation
//! ([`kernel::head_on_reference`]: the fine's weight presses it into the contact, so DMT is
//! solved at Bo + 1; docs/physics.md §3, §12), exact in the elastic and scatter cases (no
//! drift, no scatter).
//!
//! Cost: force evaluations per contact (deterministic; a fixed step is one evaluation, an
//! adaptive sub-step one, a free-flight segment one) and wall time per contact, with each
//! speed a ratio against synchronized Δt = 0.1 t_c measured in the same run.

use super::kernel::{self, ContactRun, HEAD_ON_PHASES, HeadOnProbe};
use crate::engine::integrator::ImpactSteps;
use crate::physics::params::PairConstants;
use crate::scene::{ContactSpec, DampingSpec, Integrator, NormalSpec, Scene};
use std::time::Instant;

/// Δt of the fixed-step schemes, in t_c.
pub const FIXED_DT_TC: [f64; 3] = [0.1, 0.05, 0.025];
/// Tolerances of the adaptive scheme (its default is [`Integrator::DEFAULT_TOLERANCE`]).
pub const ADAPTIVE_TOLERANCES: [f64; 4] = [1e-2, 1e-3, 1e-4, 1e-5];
/// Δt of the adaptive settings, in t_c: the scene default; it only times the samples (the
/// sub-steps inside an impact come from the tolerance and the contact time).
pub const ADAPTIVE_DT_TC: f64 = 0.1;
/// Onset phases of each sticking-threshold bisection (the threshold of a fixed-step scheme
/// depends on where the step grid cuts the contact).
pub const THRESHOLD_PHASES: usize = 8;
/// Relative width at which the threshold bisection stops (far below the errors measured).
pub const THRESHOLD_RESOLUTION: f64 = 1e-5;
/// Each case is timed for at least this long, s, in [`TIMING_BLOCKS`] blocks: a single
/// head-on drop at Δt = 0.1 t_c takes microseconds, below the clock's useful resolution on a
/// shared machine.
pub const MIN_TIMED_S: f64 = 0.05;
/// Timed blocks per case; the fastest block gives the wall time.
pub const TIMING_BLOCKS: usize = 5;

/// One scheme at one setting.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SchemeSetting {
    pub integrator: Integrator,
    /// Δt / t_c.
    pub dt_tc: f64,
}

impl SchemeSetting {
    /// `synchronized`, `standard` or `adaptive`.
    pub fn scheme(&self) -> &'static str {
        match self.integrator {
            Integrator::Synchronized => "synchronized",
            Integrator::Standard => "standard",
            Integrator::Adaptive { .. } => "adaptive",
        }
    }
    /// The adaptive tolerance (None for the fixed-step schemes).
    pub fn tolerance(&self) -> Option<f64> {
        match self.integrator {
            Integrator::Adaptive { tolerance } => Some(tolerance),
            _ => None,
        }
    }
    /// The point label of the figure: `0.1` (Δt in t_c) or `1e-4` (tolerance).
    pub fn short(&self) -> String {
        match self.tolerance() {
            Some(t) => format!("{t:e}"),
            None => format!("{}", self.dt_tc),
        }
    }
    /// `synchronized dt=0.1 t_c`, `adaptive tol=1e-4`.
    pub fn label(&self) -> String {
        match self.tolerance() {
            Some(t) => format!("adaptive tol={t:e}"),
            None => format!("{} dt={} t_c", self.scheme(), self.dt_tc),
        }
    }
}

/// Every setting of the table, in order: synchronized, standard, adaptive. The first one
/// (synchronized, Δt = 0.1 t_c) is the baseline of the speed ratios.
pub fn scheme_settings() -> Vec<SchemeSetting> {
    let mut all = Vec::new();
    for integrator in [Integrator::Synchronized, Integrator::Standard] {
        for dt_tc in FIXED_DT_TC {
            all.push(SchemeSetting { integrator, dt_tc });
        }
    }
    for tolerance in ADAPTIVE_TOLERANCES {
        all.push(SchemeSetting {
            integrator: Integrator::Adaptive { tolerance },
            dt_tc: ADAPTIVE_DT_TC,
        });
    }
    all
}

/// A hard case of the integrators.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum Case {
    /// Phase-averaged head-on e_eff at impact speed `v_vg` v_g, error signed.
    HeadOn { bond: f64, e_n: f64, v_vg: f64 },
    /// Sticking threshold of head-on drops over v_cr, minus 1 (phase-averaged, signed).
    Threshold { bond: f64, e_n: f64 },
    /// Relative energy change of an elastic Hertz bounce over the bounces.
    ElasticDrift,
    /// Spread (max − min) of the head-on e_eff over the onset phases.
    Scatter { bond: f64, e_n: f64, v_vg: f64 },
    /// Phase-averaged head-on e_eff of the scenario's own normal law and dashpot at `speed`
    /// × its v_cr (`of_v_cr`), or × v_g for a law without a sticking threshold; error signed.
    OwnHeadOn { speed: f64, of_v_cr: bool },
    /// Sticking threshold of the scenario's own law over its v_cr, minus 1.
    OwnThreshold,
}

impl Case {
    /// A short key, e.g. `head_on Bo0 e_n0.8 v1` (a column value of the table).
    pub fn key(&self) -> String {
        match *self {
            Case::HeadOn { bond, e_n, v_vg } => format!("e_eff Bo{bond} e_n{e_n} v{v_vg}"),
            Case::Threshold { bond, e_n } => format!("threshold Bo{bond} e_n{e_n}"),
            Case::ElasticDrift => format!("elastic drift {}", kernel::ELASTIC_BOUNCES),
            Case::Scatter { bond, e_n, v_vg } => format!("scatter Bo{bond} e_n{e_n} v{v_vg}"),
            Case::OwnHeadOn { speed, of_v_cr } => {
                format!(
                    "e_eff own law {speed} {}",
                    if of_v_cr { "v_cr" } else { "v_g" }
                )
            }
            Case::OwnThreshold => "threshold own law".to_string(),
        }
    }
    /// The heading of the case in the report and the figure.
    pub fn title(&self) -> String {
        match *self {
            Case::HeadOn { bond, e_n, v_vg } => {
                format!("e_eff, Bo {bond}, e_n {e_n}, {v_vg} v_g")
            }
            Case::Threshold { bond, e_n } => format!("v_stick / v_cr − 1, Bo {bond}, e_n {e_n}"),
            Case::ElasticDrift => {
                format!("elastic energy drift, {} bounces", kernel::ELASTIC_BOUNCES)
            }
            Case::Scatter { bond, e_n, v_vg } => {
                format!("onset-phase scatter of e_eff, Bo {bond}, e_n {e_n}, {v_vg} v_g")
            }
            Case::OwnHeadOn { speed, of_v_cr } => format!(
                "e_eff, the scene's law, {speed} {}",
                if of_v_cr { "v_cr" } else { "v_g" }
            ),
            Case::OwnThreshold => "v_stick / v_cr − 1, the scene's law".to_string(),
        }
    }
}

/// The scene's own normal law and dashpot, head-on (no tangential, rolling or twisting
/// model: a head-on drop does not load them).
pub fn own_scene(base: &Scene) -> Scene {
    let mut s = base.clone();
    s.contact.tangential = None;
    s.contact.rolling = None;
    s.contact.twisting = None;
    s
}

/// Speeds of the own-law head-on cases, in v_cr: just above the threshold, where e_eff ∝
/// √(v − v_cr) magnifies every error and trapping is decided, and well above it.
pub const OWN_SPEEDS: [f64; 3] = [1.01, 1.1, 3.0];

/// The hard cases made from the scenario's own contact law: head-on at [`OWN_SPEEDS`] ×
/// v_cr and its sticking threshold; without a threshold (no cohesion, or none that a falling
/// fine can meet) at 0.3, 1 and 3 v_g and no threshold case.
pub fn own_cases(base: &Scene) -> Vec<Case> {
    let v_cr = kernel::head_on_reference(&own_scene(base))
        .critical_velocity()
        .v_cr;
    if v_cr > 0.0 {
        let mut c: Vec<Case> = OWN_SPEEDS
            .iter()
            .map(|&speed| Case::OwnHeadOn {
                speed,
                of_v_cr: true,
            })
            .collect();
        c.push(Case::OwnThreshold);
        c
    } else {
        [0.3, 1.0, 3.0]
            .iter()
            .map(|&speed| Case::OwnHeadOn {
                speed,
                of_v_cr: false,
            })
            .collect()
    }
}

/// The fixed hard cases ([`cases`]) and the scenario's own ([`own_cases`]).
pub fn cases_for(base: &Scene) -> Vec<Case> {
    let mut c = cases();
    c.extend(own_cases(base));
    c
}

/// The hard cases, in the order of the table.
pub fn cases() -> Vec<Case> {
    vec![
        Case::HeadOn {
            bond: 0.0,
            e_n: 0.8,
            v_vg: 1.0,
        },
        Case::HeadOn {
            bond: 0.0,
            e_n: 0.2,
            v_vg: 1.0,
        },
        Case::HeadOn {
            bond: 0.0,
            e_n: 0.05,
            v_vg: 1.0,
        },
        Case::HeadOn {
            bond: 8.0,
            e_n: 0.2,
            v_vg: 0.3,
        },
        Case::Threshold {
            bond: 8.0,
            e_n: 0.2,
        },
        Case::ElasticDrift,
        Case::Scatter {
            bond: 8.0,
            e_n: 0.8,
            v_vg: 1.0,
        },
    ]
}

/// `base`'s particles with the contact of the case: DMT at the DMT Bond number `bond`
/// (σ = Bo m_f g / (4π r_eff), docs/physics.md §2.3; Hertz at Bo 0), the restitution dashpot at
/// `e_n` (none for e_n ≥ 1), no tangential, rolling or twisting model (head-on impacts).
pub fn case_scene(base: &Scene, bond: f64, e_n: f64) -> Scene {
    let c = PairConstants::new(&base.large, &base.fine);
    let normal = if bond > 0.0 {
        NormalSpec::Dmt {
            surface_energy: bond * c.fine_mass * base.scales.g
                / (4.0 * std::f64::consts::PI * c.effective_radius),
        }
    } else {
        NormalSpec::Hertz
    };
    let mut s = base.clone();
    s.contact = ContactSpec {
        normal,
        damping: (e_n < 1.0).then_some(DampingSpec::Restitution { restitution: e_n }),
        tangential: None,
        rolling: None,
        twisting: None,
    };
    s
}

/// One (setting, case) of the table.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CaseRow {
    pub setting: usize,
    pub case: usize,
    /// The measured quantity: ⟨e_eff⟩, ⟨v_stick⟩ (m/s), the relative drift, the spread.
    pub value: f64,
    /// Its exact value: e_eff or v_cr of the 1-D reference, 0 for drift and scatter.
    pub reference: f64,
    /// Signed error: value − reference, relative for the threshold.
    pub error: f64,
    /// Largest single-phase |error| (the same as |error| for drift and scatter).
    pub worst_error: f64,
    /// Contacts simulated for one evaluation of the case.
    pub contacts: u64,
    /// Force evaluations of those contacts.
    pub force_evaluations: u64,
    /// Wall time of one evaluation of the case, s (the fastest timed block's average).
    pub wall_s: f64,
    /// Repetitions timed.
    pub repetitions: u32,
}

impl CaseRow {
    pub fn evaluations_per_contact(&self) -> f64 {
        self.force_evaluations as f64 / self.contacts.max(1) as f64
    }
    pub fn wall_per_contact_s(&self) -> f64 {
        self.wall_s / self.contacts.max(1) as f64
    }
}

/// The whole table.
#[derive(Clone, Debug, PartialEq)]
pub struct SchemeBench {
    pub settings: Vec<SchemeSetting>,
    pub cases: Vec<Case>,
    /// Row-major: setting × case.
    pub rows: Vec<CaseRow>,
    /// Wall time of the whole table, s.
    pub wall_s: f64,
}

/// Index of the baseline setting (synchronized, Δt = 0.1 t_c).
pub const BASELINE: usize = 0;

impl SchemeBench {
    pub fn row(&self, setting: usize, case: usize) -> &CaseRow {
        &self.rows[setting * self.cases.len() + case]
    }
    /// Speed of `setting` on `case` against the baseline, per contact: wall per contact of
    /// the baseline over this setting's (> 1 is faster).
    pub fn speed_ratio(&self, setting: usize, case: usize) -> f64 {
        self.row(BASELINE, case).wall_per_contact_s() / self.row(setting, case).wall_per_contact_s()
    }
    /// Overall speed against the baseline: the wall time of all the cases of the baseline
    /// over this setting's (each case's wall per contact, summed over the cases).
    pub fn overall_speed_ratio(&self, setting: usize) -> f64 {
        let total = |s: usize| -> f64 {
            (0..self.cases.len())
                .map(|c| self.row(s, c).wall_per_contact_s())
                .sum()
        };
        total(BASELINE) / total(setting)
    }
    /// Observed order in Δt of a fixed-step scheme on a case from its two coarsest steps,
    /// `log₂(|err(Δt)| / |err(Δt/2)|)` (None for adaptive or a missing setting).
    pub fn order_in_dt(&self, integrator: Integrator, case: usize) -> Option<f64> {
        let find = |dt: f64| {
            self.settings
                .iter()
                .position(|s| s.integrator == integrator && s.dt_tc == dt)
        };
        let a = find(FIXED_DT_TC[0])?;
        let b = find(FIXED_DT_TC[1])?;
        let (ea, eb) = (self.row(a, case).error.abs(), self.row(b, case).error.abs());
        Some((ea / eb).log2() * (FIXED_DT_TC[0] / FIXED_DT_TC[1]).log2().recip())
    }
}

/// Head-on drops at the [`HEAD_ON_PHASES`] onset phases: e_eff per phase and total cost.
fn head_on_phases(probe: &HeadOnProbe, v0: f64) -> (Vec<f64>, u64) {
    let mut evaluations = 0;
    let e = (0..HEAD_ON_PHASES)
        .map(|k| {
            let phase = k as f64 / HEAD_ON_PHASES as f64;
            let run = probe.run(v0, phase);
            evaluations += run.force_evaluations;
            run.e_eff
        })
        .collect();
    (e, evaluations)
}

/// Sticking threshold of head-on drops at one onset phase, by bisection between 0.5 and
/// 2 v_cr (a fine sticks below it, rebounds above); the threshold and the drops' cost.
fn threshold_at_phase(probe: &HeadOnProbe, v_cr: f64, phase: f64) -> (f64, u64, u64) {
    let mut evaluations = 0;
    let mut drops = 0;
    let mut rebounds = |v: f64| {
        let run: ContactRun = probe.run(v, phase);
        evaluations += run.force_evaluations;
        drops += 1;
        run.e_eff > 0.0
    };
    let (mut lo, mut hi) = (0.5 * v_cr, 2.0 * v_cr);
    // A threshold outside the bracket is reported at the bracket's end.
    if rebounds(lo) {
        return (lo, evaluations, drops);
    }
    if !rebounds(hi) {
        return (hi, evaluations, drops);
    }
    while hi - lo > THRESHOLD_RESOLUTION * v_cr {
        let mid = 0.5 * (lo + hi);
        if rebounds(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (0.5 * (lo + hi), evaluations, drops)
}

/// The adaptive impact steps of `case`'s law at `setting` ([`kernel::impact_steps`]):
/// measured once before the case is timed, as a run measures them once before its fines.
fn case_table(base: &Scene, setting: &SchemeSetting, case: &Case) -> ImpactSteps {
    let (bond, e_n) = match *case {
        Case::HeadOn { bond, e_n, .. }
        | Case::Scatter { bond, e_n, .. }
        | Case::Threshold { bond, e_n } => (bond, e_n),
        Case::ElasticDrift => return ImpactSteps::uniform(0.0),
        Case::OwnHeadOn { .. } | Case::OwnThreshold => {
            let s = own_scene(base);
            return kernel::impact_steps(&s, setting.dt_tc * base.scales.t_c, setting.integrator);
        }
    };
    let s = case_scene(base, bond, e_n);
    kernel::impact_steps(&s, setting.dt_tc * base.scales.t_c, setting.integrator)
}

/// One evaluation of `case` at `setting` with its impact steps `table` (without timing).
fn evaluate(base: &Scene, setting: &SchemeSetting, case: &Case, table: ImpactSteps) -> CaseRow {
    let dt = setting.dt_tc * base.scales.t_c;
    let integrator = setting.integrator;
    let v_g = base.scales.v_g;
    let row = |value, reference, error, worst_error, contacts, force_evaluations| CaseRow {
        setting: 0,
        case: 0,
        value,
        reference,
        error,
        worst_error,
        contacts,
        force_evaluations,
        wall_s: 0.0,
        repetitions: 0,
    };
    // The scene and impact speed of a head-on case; the scene of a threshold case.
    let head_on = match *case {
        Case::HeadOn { bond, e_n, v_vg } | Case::Scatter { bond, e_n, v_vg } => {
            Some((case_scene(base, bond, e_n), v_vg * v_g))
        }
        Case::OwnHeadOn { speed, of_v_cr } => {
            let s = own_scene(base);
            let unit = if of_v_cr {
                kernel::head_on_reference(&s).critical_velocity().v_cr
            } else {
                v_g
            };
            Some((s, speed * unit))
        }
        _ => None,
    };
    match *case {
        Case::HeadOn { .. } | Case::Scatter { .. } | Case::OwnHeadOn { .. } => {
            let (s, v0) = head_on.expect("a head-on case");
            let reference = kernel::head_on_reference(&s).solve(v0).e_eff;
            let probe = HeadOnProbe::with_table(&s, dt, integrator, table);
            let (e, evaluations) = head_on_phases(&probe, v0);
            let mean = e.iter().sum::<f64>() / e.len() as f64;
            let worst = e.iter().map(|x| (x - reference).abs()).fold(0.0, f64::max);
            let n = e.len() as u64;
            if matches!(case, Case::Scatter { .. }) {
                let max = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let min = e.iter().copied().fold(f64::INFINITY, f64::min);
                row(max - min, 0.0, max - min, max - min, n, evaluations)
            } else {
                row(mean, reference, mean - reference, worst, n, evaluations)
            }
        }
        Case::Threshold { .. } | Case::OwnThreshold => {
            let s = match *case {
                Case::Threshold { bond, e_n } => case_scene(base, bond, e_n),
                _ => own_scene(base),
            };
            let v_cr = kernel::head_on_reference(&s).critical_velocity().v_cr;
            let probe = HeadOnProbe::with_table(&s, dt, integrator, table);
            let (mut sum, mut worst, mut evaluations, mut drops) = (0.0, 0.0f64, 0, 0);
            for k in 0..THRESHOLD_PHASES {
                let phase = (k as f64 + 0.5) / THRESHOLD_PHASES as f64;
                let (v, ev, d) = threshold_at_phase(&probe, v_cr, phase);
                sum += v;
                worst = worst.max((v / v_cr - 1.0).abs());
                evaluations += ev;
                drops += d;
            }
            let mean = sum / THRESHOLD_PHASES as f64;
            row(mean, v_cr, mean / v_cr - 1.0, worst, drops, evaluations)
        }
        Case::ElasticDrift => {
            let s = case_scene(base, 0.0, 1.0);
            let run = kernel::elastic_bounces(&s, dt, integrator);
            row(
                run.e_eff,
                0.0,
                run.e_eff,
                run.e_eff.abs(),
                u64::from(kernel::ELASTIC_BOUNCES),
                run.force_evaluations,
            )
        }
    }
}

/// Measure every setting on every case, timing each by repetition (at least
/// [`MIN_TIMED_S`]). The numbers do not depend on the timing. `progress` gets a line per
/// setting.
pub fn measure(base: &Scene, progress: &dyn Fn(&str)) -> SchemeBench {
    measure_subset(
        base,
        &scheme_settings(),
        &cases_for(base),
        MIN_TIMED_S,
        progress,
    )
}

/// [`measure`] over chosen settings and cases (the first setting is the speed baseline),
/// with `min_timed_s` of timing per (setting, case).
pub fn measure_subset(
    base: &Scene,
    settings: &[SchemeSetting],
    cases: &[Case],
    min_timed_s: f64,
    progress: &dyn Fn(&str),
) -> SchemeBench {
    let start = Instant::now();
    let mut rows = Vec::new();
    for (i, setting) in settings.iter().enumerate() {
        for (j, case) in cases.iter().enumerate() {
            let table = case_table(base, setting, case);
            let t0 = Instant::now();
            let mut row = evaluate(base, setting, case, table);
            // The fastest of TIMING_BLOCKS blocks, each repeated to min_timed_s / blocks:
            // other work on a shared machine only ever slows a block down.
            let mut best = t0.elapsed().as_secs_f64();
            let mut repetitions = 1u32;
            let blocks = if min_timed_s > 0.0 { TIMING_BLOCKS } else { 0 };
            for _ in 0..blocks {
                let t0 = Instant::now();
                let mut n = 0u32;
                while n == 0 || t0.elapsed().as_secs_f64() < min_timed_s / TIMING_BLOCKS as f64 {
                    // Same numbers each time (deterministic); only the clock is wanted.
                    std::hint::black_box(evaluate(base, setting, case, table));
                    n += 1;
                }
                best = best.min(t0.elapsed().as_secs_f64() / f64::from(n));
                repetitions += n;
            }
            row.wall_s = best;
            row.repetitions = repetitions;
            row.setting = i;
            row.case = j;
            rows.push(row);
        }
        let mine = &rows[rows.len() - cases.len()..];
        progress(&format!(
            "schemes [{}/{}] {}: {}",
            i + 1,
            settings.len(),
            setting.label(),
            mine.iter()
                .map(|r| format!(
                    "{:.1e} ({:.0}/contact)",
                    r.error,
                    r.evaluations_per_contact()
                ))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    SchemeBench {
        settings: settings.to_vec(),
        cases: cases.to_vec(),
        rows,
        wall_s: start.elapsed().as_secs_f64(),
    }
}
