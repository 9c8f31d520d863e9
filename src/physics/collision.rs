//! The one-dimensional normal-collision equation (docs/physics.md §3, §12):
//! `m δ̈ = −F_ne(δ) − C δ^{1/4} δ̇` (dissipative sign, §3.3), δ(0) = 0, δ̇(0) = v0; with
//! `restitution_net` the dashpot is `C √(max(0, F_ne)/(K δ)) δ̇` instead (§3.2).
//!
//! Solved in the scaled form of §12, `x'' = −F_ne(δ_s x) δ_s/(m v0²) − γ x^{1/4} x'`
//! (for DMT `x'' = −x^{3/2} + β − γ x^{1/4} x'`), x = δ/δ_s, δ_s = (m v0²/K)^{2/5}, time unit
//! δ_s/v0, γ = C/√(mK), with adaptive Dormand–Prince 5(4) and event location on its dense
//! output. Adhesion is decided on the first unloading: the fine sticks iff its velocity
//! reverses (δ̇ = 0 from the unloading side) before the contact breaks (δ = 0, or −δ_c for
//! JKR). Energy argument (DMT): the reversal happens where the net force pulls inward,
//! x < β^{2/3}, so the energy there is below its value at δ = 0 and can only decrease.

use crate::physics::contact::normal::{AnyNormal, NormalModel};
use crate::physics::params::PairConstants;
use crate::scene::{DampingSpec, NormalSpec, Scene};
use std::time::Instant;

/// Default relative tolerance of the adaptive solver (far below the 1e-4 the tests need).
pub const DEFAULT_RTOL: f64 = 1e-10;
/// Relative width of the v_cr bracket at which bisection stops.
pub const CRITICAL_VELOCITY_RTOL: f64 = 1e-4;
/// Safety cap on accepted steps per solve.
const MAX_STEPS: usize = 2_000_000;

/// The 1-D head-on collision of the scene's fine with its large particle.
#[derive(Clone, Copy, Debug)]
pub struct NormalCollision {
    normal: AnyNormal,
    /// Hertz prefactor K, N m^-3/2 (sets the length scale δ_s).
    stiffness: f64,
    /// Mass in the equation of motion and in C, kg.
    mass: f64,
    /// C of η_n = C δ^{1/4}, N s m^-5/4 (0 without damping).
    damping: f64,
    /// The dashpot is built from the net elastic force (`restitution_net`, §3.2):
    /// η_n = C √(max(0, F_ne)/(K δ)), which is C δ^{1/4} for Hertz.
    net_force: bool,
    /// Constant force pressing the fine into the contact, N (m_f g for a head-on drop onto
    /// the top of a sphere; 0 for the paper's ODE).
    external: f64,
    rtol: f64,
}

/// Result of one solve at impact speed v0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionSolution {
    /// Impact speed, m/s.
    pub v0: f64,
    /// Effective restitution `−δ̇(separation)/v0`; 0 when stuck.
    pub e_eff: f64,
    /// True if the velocity reversed on the first unloading (adhesion).
    pub stuck: bool,
    /// Time from touch to separation, s; NaN when stuck.
    pub contact_time: f64,
    /// Largest overlap, m.
    pub max_overlap: f64,
    /// Accepted solver steps.
    pub steps: usize,
}

/// The critical velocity: smallest v0 that rebounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CriticalVelocity {
    /// m/s (0 without cohesion).
    pub v_cr: f64,
    /// Number of collision solves used by bracketing and bisection.
    pub solves: usize,
}

/// One sample of the static normal force law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceSample {
    /// δ, m.
    pub overlap: f64,
    /// F_ne, N (repulsive positive).
    pub force: f64,
    /// `"loading"` or `"unloading"`.
    pub branch: &'static str,
}

/// Cost against error of the solver at one tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccuracyRow {
    pub rtol: f64,
    pub steps_per_solve: f64,
    pub seconds_per_solve: f64,
    /// max |e_eff − e_n| over a few speeds at Bo = 0 (exact e_n, §3.4).
    pub error_e_eff_bo0: f64,
}

impl NormalCollision {
    /// Two-body reduced mass m_eff = m_l m_f/(m_l + m_f) in the equation and in C (§14.2).
    pub fn from_scene(scene: &Scene) -> Self {
        let c = PairConstants::new(&scene.large, &scene.fine);
        Self::with_mass(scene, c.reduced_mass())
    }

    /// The fine's own mass m_f: a fine hitting a fixed bed sphere, which alone carries the
    /// momentum (the percolation and pair experiments, §14.2).
    pub fn fixed_sphere(scene: &Scene) -> Self {
        Self::with_mass(
            scene,
            PairConstants::new(&scene.large, &scene.fine).fine_mass,
        )
    }

    /// Any mass, e.g. m_f to compare with a 3-D run against a frozen sphere (§14.2).
    pub fn with_mass(scene: &Scene, mass: f64) -> Self {
        let c = PairConstants::new(&scene.large, &scene.fine);
        Self::from_parts(
            &c,
            &scene.contact.normal,
            scene.contact.damping.as_ref(),
            mass,
        )
    }

    fn from_parts(
        c: &PairConstants,
        normal: &NormalSpec,
        damping: Option<&DampingSpec>,
        mass: f64,
    ) -> Self {
        // The declared law's own C with this mass (its file's `DescribeDamping`).
        let net_force = damping.is_some_and(DampingSpec::from_net_force);
        let damping = damping.map_or(0.0, |d| d.collision_coefficient(c, mass));
        NormalCollision {
            normal: AnyNormal::new(normal, c),
            stiffness: c.hertz_stiffness,
            mass,
            damping,
            net_force,
            external: 0.0,
            rtol: DEFAULT_RTOL,
        }
    }

    /// Same collision with a constant force `force` (N) pressing the fine into the contact
    /// during it: `m δ̈ = −F_ne − C δ^{1/4} δ̇ + W`. With W = m_f g this is the head-on drop
    /// of a 3-D run with gravity; for DMT it equals the W-free equation at Bo + 1.
    pub fn with_external_force(mut self, force: f64) -> Self {
        self.external = force;
        self
    }

    /// Same collision, solver tolerance `rtol` (absolute tolerance 1e-2 rtol on O(1) scaled values).
    pub fn with_tolerance(mut self, rtol: f64) -> Self {
        self.rtol = rtol;
        self
    }

    /// Mass of the equation, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Solve one impact at speed `v0` (> 0).
    pub fn solve(&self, v0: f64) -> CollisionSolution {
        let length = (self.mass * v0 * v0 / self.stiffness).powf(0.4); // δ_s
        let time = length / v0;
        let force_scale = length / (self.mass * v0 * v0);
        let gamma = self.damping / (self.mass * self.stiffness).sqrt();
        let net_force = self.net_force;
        let normal = self.normal;
        // Scaled separation overlap: 0, or −δ_c/δ_s (JKR).
        let x_sep = normal.separation_overlap() / length;
        let push = self.external * force_scale;
        let rhs = |y: [f64; 2]| -> [f64; 2] {
            let (x, u) = (y[0], y[1]);
            let f = if x > 0.0 || x_sep < 0.0 {
                normal.elastic_force(x * length) * force_scale
            } else {
                // Continuous extension below δ = 0 for Hertz/DMT, used only inside the step
                // that crosses separation (the event is located on the dense output).
                -((-x).powf(1.5)) + normal.elastic_force(f64::MIN_POSITIVE) * force_scale
            };
            // Scaled η_n: γ x^{1/4}, or from the net force γ √(max(0, f)/x) (f = x^{3/2} − β
            // for DMT, so x^{1/4} for Hertz).
            let damp = if x <= 0.0 {
                0.0
            } else if net_force {
                gamma * (f.max(0.0) / x).sqrt()
            } else {
                gamma * x.sqrt().sqrt()
            };
            [u, -f - damp * u + push]
        };
        let mut solver = DormandPrince::new(rhs, [0.0, 1.0], self.rtol, 1e-2 * self.rtol);
        let mut unloading = false;
        let mut x_max = 0.0f64;
        loop {
            assert!(solver.steps < MAX_STEPS, "collision solve did not end");
            let (y0, y1) = solver.step();
            if !unloading {
                if y1[1] <= 0.0 {
                    // Maximum overlap: x' = 0 from the loading side.
                    let th = solver.locate(|y| y[1]);
                    x_max = solver.dense(th)[0];
                    unloading = true;
                    // The same step may also hold the separation (tiny steps make this rare).
                    if y1[0] <= x_sep {
                        let ts = solver.locate(|y| y[0] - x_sep);
                        if ts > th {
                            return self.rebound(&solver, ts, v0, length, time, x_max);
                        }
                    }
                } else {
                    x_max = x_max.max(y1[0]);
                }
                continue;
            }
            let _ = y0;
            let sep = y1[0] <= x_sep;
            let rev = y1[1] >= 0.0;
            if !sep && !rev {
                continue;
            }
            let ts = if sep {
                solver.locate(|y| y[0] - x_sep)
            } else {
                f64::INFINITY
            };
            let tr = if rev {
                solver.locate(|y| y[1])
            } else {
                f64::INFINITY
            };
            if tr < ts {
                return CollisionSolution {
                    v0,
                    e_eff: 0.0,
                    stuck: true,
                    contact_time: f64::NAN,
                    max_overlap: x_max * length,
                    steps: solver.steps,
                };
            }
            return self.rebound(&solver, ts, v0, length, time, x_max);
        }
    }

    fn rebound<F: Fn([f64; 2]) -> [f64; 2]>(
        &self,
        solver: &DormandPrince<F>,
        theta: f64,
        v0: f64,
        length: f64,
        time: f64,
        x_max: f64,
    ) -> CollisionSolution {
        let y = solver.dense(theta);
        CollisionSolution {
            v0,
            e_eff: -y[1],
            stuck: false,
            contact_time: (solver.t_prev + theta * solver.h_prev) * time,
            max_overlap: x_max * length,
            steps: solver.steps,
        }
    }

    /// Smallest v0 that rebounds, by bracketing (factors of 2) and bisection to a relative
    /// bracket of 1e-4; 0 for a law without cohesion (every speed rebounds).
    pub fn critical_velocity(&self) -> CriticalVelocity {
        let pull_off = self.normal.pull_off_force();
        if pull_off <= 0.0 {
            return CriticalVelocity {
                v_cr: 0.0,
                solves: 0,
            };
        }
        // Guess from β = F_c δ_s/(m v0²) = F_c (m v0²)^{-3/5} K^{-2/5} ≈ 0.2 (β_cr ∈ 0.07…0.4, §12).
        let guess =
            ((pull_off / (0.2 * self.stiffness.powf(0.4))).powf(5.0 / 3.0) / self.mass).sqrt();
        let mut solves = 0;
        let mut rebounds = |v: f64| {
            solves += 1;
            !self.solve(v).stuck
        };
        let (mut lo, mut hi);
        if rebounds(guess) {
            hi = guess;
            lo = guess / 2.0;
            while rebounds(lo) {
                hi = lo;
                lo /= 2.0;
            }
        } else {
            lo = guess;
            hi = guess * 2.0;
            while !rebounds(hi) {
                lo = hi;
                hi *= 2.0;
            }
        }
        while hi - lo > CRITICAL_VELOCITY_RTOL * hi {
            let mid = 0.5 * (lo + hi);
            if rebounds(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        CriticalVelocity {
            v_cr: 0.5 * (lo + hi),
            solves,
        }
    }
}

/// The static normal law sampled at `overlaps` (no damping). A law whose contact breaks at
/// δ = 0 (Hertz, DMT): one `"loading"` branch over all overlaps (0 for δ ≤ 0). A law with
/// hysteresis, whose existing contact persists below δ = 0 (JKR, down to −δ_c): the
/// `"loading"` branch for δ > 0 only (the JKR force jumps to −(8/3)πσR at first touch) and
/// the `"unloading"` branch of an existing contact for every δ it persists at, down to
/// separation at the pull-off force (−3πσR for JKR, §2.4).
pub fn force_curve(scene: &Scene, overlaps: &[f64]) -> Vec<ForceSample> {
    let c = PairConstants::new(&scene.large, &scene.fine);
    let normal = AnyNormal::new(&scene.contact.normal, &c);
    let mut out = Vec::with_capacity(overlaps.len() * 2);
    let sample = |d: f64, branch| ForceSample {
        overlap: d,
        force: normal.elastic_force(d),
        branch,
    };
    if normal.separation_overlap() < 0.0 {
        out.extend(
            overlaps
                .iter()
                .filter(|&&d| d > 0.0)
                .map(|&d| sample(d, "loading")),
        );
        out.extend(
            overlaps
                .iter()
                .filter(|&&d| normal.touching(d, true))
                .map(|&d| sample(d, "unloading")),
        );
    } else {
        out.extend(overlaps.iter().map(|&d| sample(d, "loading")));
    }
    out
}

/// The points of the static law that a sampled curve misses, for drawing it: the force
/// just inside first touch (δ = 0⁺: DMT's jump to −F_c, JKR's to −(8/3)πσR) on the loading
/// branch and, for JKR, the separation at −δ_c on the unloading branch (−3πσR, §2.4); and
/// the law's pull-off force, N (0 without cohesion).
pub fn force_law_ends(scene: &Scene) -> (Vec<ForceSample>, f64) {
    let c = PairConstants::new(&scene.large, &scene.fine);
    let normal = AnyNormal::new(&scene.contact.normal, &c);
    let pull_off = normal.pull_off_force();
    let mut ends = Vec::new();
    if pull_off > 0.0 {
        ends.push(ForceSample {
            overlap: 0.0,
            force: normal.elastic_force(f64::MIN_POSITIVE),
            branch: "loading",
        });
        let separation = normal.separation_overlap();
        if separation < 0.0 {
            ends.push(ForceSample {
                overlap: separation,
                force: normal.elastic_force(separation),
                branch: "unloading",
            });
        }
    }
    (ends, pull_off)
}

/// Relative tolerance of the reference solve of [`accuracy_table`] for a damping law whose
/// Hertz restitution depends on the speed: 10× below the table's tightest row.
const ACCURACY_REFERENCE_RTOL: f64 = 1e-13;

/// Cost against error of the solver: Hertz (Bo = 0) with this scene's damping and E (m_eff),
/// where e_eff = e_n exactly for every v0 with constant-restitution damping (§3.4; a law
/// without a speed-independent e_n is compared with a solve at [`ACCURACY_REFERENCE_RTOL`]);
/// error = max over a few speeds, for several rtol.
pub fn accuracy_table(scene: &Scene) -> Vec<AccuracyRow> {
    let c = PairConstants::new(&scene.large, &scene.fine);
    // Undamped Hertz rebounds elastically (e_eff = 1, §3.4).
    let e_n = match &scene.contact.damping {
        Some(d) => d.hertz_restitution(),
        None => Some(1.0),
    };
    let base = NormalCollision::from_parts(
        &c,
        &NormalSpec::Hertz,
        scene.contact.damping.as_ref(),
        c.reduced_mass(),
    );
    let speeds: Vec<f64> = [0.1, 0.3, 1.0, 3.0]
        .iter()
        .map(|f| f * scene.scales.v_g)
        .collect();
    let reference: Vec<f64> = speeds
        .iter()
        .map(|&v| {
            e_n.unwrap_or_else(|| base.with_tolerance(ACCURACY_REFERENCE_RTOL).solve(v).e_eff)
        })
        .collect();
    [1e-4, 1e-6, 1e-8, 1e-10, 1e-12]
        .iter()
        .map(|&rtol| {
            let solver = base.with_tolerance(rtol);
            let start = Instant::now();
            let (mut steps, mut err) = (0usize, 0.0f64);
            for (&v, &e_ref) in speeds.iter().zip(&reference) {
                let s = solver.solve(v);
                steps += s.steps;
                err = err.max((s.e_eff - e_ref).abs());
            }
            let n = speeds.len() as f64;
            AccuracyRow {
                rtol,
                steps_per_solve: steps as f64 / n,
                seconds_per_solve: start.elapsed().as_secs_f64() / n,
                error_e_eff_bo0: err,
            }
        })
        .collect()
}

// Dormand–Prince 5(4) tableau (autonomous system, so the nodes c_i are not needed) with Shampine's 4th-order dense output (as in SciPy's RK45).
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights minus 4th-order weights (error estimate).
const E: [f64; 7] = [
    -71.0 / 57600.0,
    0.0,
    71.0 / 16695.0,
    -71.0 / 1920.0,
    17253.0 / 339200.0,
    -22.0 / 525.0,
    1.0 / 40.0,
];
/// Dense output: y(t + θh) = y + h Σ_i k_i Σ_j P[i][j] θ^{j+1}.
const P: [[f64; 4]; 7] = [
    [
        1.0,
        -8048581381.0 / 2820520608.0,
        8663915743.0 / 2820520608.0,
        -12715105075.0 / 11282082432.0,
    ],
    [0.0; 4],
    [
        0.0,
        131558114200.0 / 32700410799.0,
        -68118460800.0 / 10900136933.0,
        87487479700.0 / 32700410799.0,
    ],
    [
        0.0,
        -1754552775.0 / 470086768.0,
        14199869525.0 / 1410260304.0,
        -10690763975.0 / 1880347072.0,
    ],
    [
        0.0,
        127303824393.0 / 49829197408.0,
        -318862633887.0 / 49829197408.0,
        701980252875.0 / 199316789632.0,
    ],
    [
        0.0,
        -282668133.0 / 205662961.0,
        2019193451.0 / 616988883.0,
        -1453857185.0 / 822651844.0,
    ],
    [
        0.0,
        40617522.0 / 29380423.0,
        -110615467.0 / 29380423.0,
        69997945.0 / 29380423.0,
    ],
];

/// Adaptive Dormand–Prince 5(4) for the autonomous 2-D system y' = f(y), FSAL, with
/// the standard controller and the dense output of the last accepted step.
struct DormandPrince<F> {
    f: F,
    y: [f64; 2],
    k: [[f64; 2]; 7],
    /// Stages of the last accepted step (for the dense output).
    k_last: [[f64; 2]; 7],
    h: f64,
    rtol: f64,
    atol: f64,
    steps: usize,
    y_prev: [f64; 2],
    t_prev: f64,
    h_prev: f64,
    t: f64,
}

impl<F: Fn([f64; 2]) -> [f64; 2]> DormandPrince<F> {
    fn new(f: F, y: [f64; 2], rtol: f64, atol: f64) -> Self {
        let k0 = f(y);
        let mut k = [[0.0; 2]; 7];
        k[0] = k0;
        DormandPrince {
            f,
            y,
            k,
            k_last: k,
            h: 1e-3 * rtol.powf(0.2).min(1.0),
            rtol,
            atol,
            steps: 0,
            y_prev: y,
            t_prev: 0.0,
            h_prev: 0.0,
            t: 0.0,
        }
    }

    /// One accepted step; returns (y at its start, y at its end).
    fn step(&mut self) -> ([f64; 2], [f64; 2]) {
        loop {
            let h = self.h;
            let mut k = self.k;
            for s in 1..7 {
                let mut yi = self.y;
                for (j, kj) in k.iter().enumerate().take(s) {
                    let a = A[s][j];
                    yi[0] += h * a * kj[0];
                    yi[1] += h * a * kj[1];
                }
                k[s] = (self.f)(yi);
            }
            // Stage 7 is evaluated at the 5th-order solution (FSAL), so y_new is A[6]·k.
            let mut y_new = self.y;
            for (j, kj) in k.iter().enumerate().take(6) {
                y_new[0] += h * A[6][j] * kj[0];
                y_new[1] += h * A[6][j] * kj[1];
            }
            let mut err2 = 0.0;
            for i in 0..2 {
                let e: f64 = (0..7).map(|s| E[s] * k[s][i]).sum::<f64>() * h;
                let scale = self.atol + self.rtol * self.y[i].abs().max(y_new[i].abs());
                err2 += (e / scale).powi(2);
            }
            let err = (err2 / 2.0).sqrt();
            if err <= 1.0 {
                let factor = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                self.y_prev = self.y;
                self.t_prev = self.t;
                self.h_prev = h;
                self.t += h;
                self.y = y_new;
                self.k = k;
                self.k[0] = k[6];
                self.k_last = k;
                self.h = h * factor;
                self.steps += 1;
                return (self.y_prev, self.y);
            }
            self.h = h * (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
        }
    }

    /// Dense output of the last accepted step at θ ∈ [0, 1].
    fn dense(&self, theta: f64) -> [f64; 2] {
        let powers = [theta, theta * theta, theta.powi(3), theta.powi(4)];
        let mut y = self.y_prev;
        for (s, ks) in self.k_last.iter().enumerate() {
            let b: f64 = (0..4).map(|j| P[s][j] * powers[j]).sum();
            y[0] += self.h_prev * b * ks[0];
            y[1] += self.h_prev * b * ks[1];
        }
        y
    }

    /// First θ ∈ (0, 1] of the last step where `g(y(θ))` changes sign (g(θ=0) and g(θ=1)
    /// have opposite signs or g(1) = 0), by bisection on the dense output.
    fn locate(&self, g: impl Fn([f64; 2]) -> f64) -> f64 {
        let g0 = g(self.y_prev);
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..64 {
            let mid = 0.5 * (lo + hi);
            if (g(self.dense(mid)) > 0.0) == (g0 > 0.0) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dense output must reproduce the 5th-order step at θ = 1 (rows of P sum to b).
    #[test]
    fn dense_output_weights_sum_to_b() {
        for s in 0..7 {
            let sum: f64 = P[s].iter().sum();
            let b = if s < 6 { A[6][s] } else { 0.0 };
            assert!((sum - b).abs() < 1e-14, "row {s}: {sum} vs {b}");
        }
    }
}
