//! Does the paper's scheme bias the study's numbers? (`percolate bench --percolation`): at the paper point
//! (16×16×32 d_l bed, Bo 8, μ 0.1, e_n 0.8, 10⁴ fines, 500 t_g) does the paper's scheme
//! (synchronized, Δt = 0.1 t_c) give another d_l/λ, trapped share or collision rate than
//! the adaptive default? Both on the same bed and the same release positions; a
//! difference is "resolved" when it exceeds 2 standard errors of the difference,
//! `√(SE_a² + SE_b²)` (conservative for paired runs, see [`super::acceptable`]).

use super::{TrapNumbers, trap_depth_z0};
use crate::bed::Bed;
use crate::engine::percolation::{EngineSettings, EngineStats};
use crate::measure::collisions::collisions_per_dl;
use crate::measure::recording::{Recording, run_percolation};
use crate::scene::{Experiment, Integrator, Scene};

/// Standard errors of the difference within which two settings agree.
pub const AGREEMENT_SE: f64 = 2.0;

/// One scheme at the paper point.
#[derive(Clone, Debug, PartialEq)]
pub struct PointRun {
    pub label: String,
    pub integrator: Integrator,
    pub stats: EngineStats,
    pub trap: TrapNumbers,
    /// Collisions per d_l of descent below z0 (`measure collisions`, §11.3).
    pub k_dl: f64,
    /// Its standard error, Poisson `k/√N` over the N collisions counted.
    pub k_dl_se: f64,
    /// Collisions counted below z0.
    pub collisions: usize,
}

/// A difference between the two runs and whether it is within [`AGREEMENT_SE`] SE.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Difference {
    /// synchronized − adaptive.
    pub value: f64,
    /// `√(SE_a² + SE_b²)`.
    pub se: f64,
}

impl Difference {
    fn of(a: f64, sa: f64, b: f64, sb: f64) -> Self {
        Difference {
            value: a - b,
            se: (sa * sa + sb * sb).sqrt(),
        }
    }
    /// |difference| ≤ 2 SE (false for NaN).
    pub fn within(&self) -> bool {
        self.value.abs() <= AGREEMENT_SE * self.se
    }
}

/// The comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperPoint {
    pub runs: Vec<PointRun>,
    pub dl_over_lambda: Difference,
    pub trapped_share: Difference,
    pub k_dl: Difference,
    /// Wall time of adaptive over synchronized.
    pub wall_ratio: f64,
}

/// Run `integrator` on `scene` and `bed` with the collision records.
pub fn run_one(scene: &Scene, bed: &Bed, integrator: Integrator) -> Result<PointRun, String> {
    let mut s = scene.clone();
    let Experiment::Percolation {
        integrator: i, dt, ..
    } = &mut s.experiment
    else {
        return Err("the paper point needs a percolation scene".into());
    };
    *i = integrator;
    *dt = super::DEFAULT_DT_TC * s.scales.t_c;
    let dt = *dt;
    // Only the collision events are recorded.
    s.measures = vec![crate::dsl::defaults::measure("collisions", &s.scales)];
    let settings = EngineSettings::default();
    let recording = Recording::of(&s, &settings);
    let run =
        run_percolation(&s, bed, &recording, &settings, &|_| {}).map_err(|e| e.to_string())?;
    let events: Vec<_> = run
        .observed
        .iter()
        .flat_map(|o| o.collisions.iter().flat_map(|c| c.events.iter()))
        .collect();
    let trap = super::trap_numbers(&s, bed, &run.fines);
    let d_l = s.scales.d_l;
    let top = bed.top();
    let z_dl = |z: f64| (z - top) / d_l;
    let z0 = trap_depth_z0(&s) / d_l;
    let event_z: Vec<f64> = events.iter().map(|c| z_dl(c.z)).collect();
    let free: Vec<f64> = events.iter().map(|c| c.free_before).collect();
    let end: Vec<f64> = run.fines.iter().map(|f| z_dl(f.position.z)).collect();
    let bottom = z_dl(bed.bottom());
    // The stage's own debounce (10 Δt, src/pipeline/experiments/percolation.rs); k uses every collision.
    let (k_dl, _) = collisions_per_dl(&event_z, &free, &end, z0, bottom, 10.0 * dt);
    let collisions = event_z.iter().filter(|&&z| z < z0).count();
    Ok(PointRun {
        label: match integrator {
            Integrator::Adaptive { tolerance } => format!("adaptive tol={tolerance:e}"),
            _ => "synchronized dt=0.1 t_c".into(),
        },
        integrator,
        stats: run.stats,
        trap,
        k_dl,
        k_dl_se: k_dl / (collisions.max(1) as f64).sqrt(),
        collisions,
    })
}

/// Synchronized Δt = 0.1 t_c against the adaptive default on the same bed.
pub fn compare(scene: &Scene, bed: &Bed, progress: &dyn Fn(&str)) -> Result<PaperPoint, String> {
    let mut runs = Vec::new();
    for integrator in [Integrator::Synchronized, Integrator::default()] {
        let r = run_one(scene, bed, integrator)?;
        progress(&format!(
            "paper point, {}: {:.2} s, d_l/λ = {:.4} ± {:.4}, trapped {:.4}, k d_l = {:.3}",
            r.label,
            r.stats.wall_seconds,
            r.trap.dl_over_lambda,
            r.trap.dl_over_lambda_se,
            r.trap.trapped_share,
            r.k_dl
        ));
        runs.push(r);
    }
    let (a, b) = (&runs[0], &runs[1]);
    Ok(PaperPoint {
        dl_over_lambda: Difference::of(
            a.trap.dl_over_lambda,
            a.trap.dl_over_lambda_se,
            b.trap.dl_over_lambda,
            b.trap.dl_over_lambda_se,
        ),
        trapped_share: Difference::of(
            a.trap.trapped_share,
            a.trap.trapped_share_se,
            b.trap.trapped_share,
            b.trap.trapped_share_se,
        ),
        k_dl: Difference::of(a.k_dl, a.k_dl_se, b.k_dl, b.k_dl_se),
        wall_ratio: b.stats.wall_seconds / a.stats.wall_seconds,
        runs,
    })
}

/// The Markdown section of the comparison.
pub fn markdown(p: &PaperPoint, fines: usize) -> String {
    let mut m = String::from("\n## Does the paper's scheme bias d_l/λ?\n\n");
    m.push_str(&format!(
        "The paper point ({fines} fines, same bed and release positions for both), \
         synchronized Δt = 0.1 t_c against the adaptive default. SE: d_l/λ censored MLE √n/S; \
         trapped share binomial; k d_l Poisson k/√N. A difference is resolved when it \
         exceeds {AGREEMENT_SE} SE of the difference √(SE₁² + SE₂²).\n\n"
    ));
    m.push_str(
        "| scheme | wall (s) | integrated steps | d_l/λ ± SE | trapped share ± SE | \
         collisions per d_l ± SE | collisions |\n| :--- | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for r in &p.runs {
        m.push_str(&format!(
            "| {} | {:.2} | {:.3e} | {:.4} ± {:.4} | {:.4} ± {:.4} | {:.3} ± {:.3} | {} |\n",
            r.label,
            r.stats.wall_seconds,
            r.stats.contact_steps as f64,
            r.trap.dl_over_lambda,
            r.trap.dl_over_lambda_se,
            r.trap.trapped_share,
            r.trap.trapped_share_se,
            r.k_dl,
            r.k_dl_se,
            r.collisions
        ));
    }
    let line = |name: &str, d: &Difference| {
        format!(
            "- {name}: synchronized − adaptive = {:+.4} ± {:.4} ({:.2} SE): {}\n",
            d.value,
            d.se,
            d.value.abs() / d.se,
            if d.within() {
                "within 2 SE, no bias resolved"
            } else {
                "beyond 2 SE, a bias"
            }
        )
    };
    m.push('\n');
    m.push_str(&line("d_l/λ", &p.dl_over_lambda));
    m.push_str(&line("trapped share", &p.trapped_share));
    m.push_str(&line("collisions per d_l", &p.k_dl));
    m.push_str(&format!(
        "- wall time, adaptive / synchronized: {:.2}× (same run, shared machine)\n",
        p.wall_ratio
    ));
    m
}
