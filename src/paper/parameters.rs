//! The model's parameters in one table: each value at the study's baseline, and whether the
//! study states it or percolate chose it (with the section of docs/physics.md that says why).

use std::fmt::Write as _;

use super::{Data, fmt};
use crate::physics::params::PairConstants;
use crate::scene::Experiment;

/// Writes the section from the first percolation scene of the set (the constants below do
/// not depend on the swept Bo or μ); nothing without one.
pub fn section(data: &Data, md: &mut String) {
    let Some(scene) = data
        .runs
        .iter()
        .filter(|r| !r.adaptive)
        .flat_map(|r| r.scenario.points.first())
        .find(|s| matches!(s.experiment, Experiment::Percolation { .. }))
    else {
        return;
    };
    let c = PairConstants::new(&scene.large, &scene.fine);
    let s = &scene.scales;
    let dt = match scene.experiment {
        Experiment::Percolation { dt, .. } => dt,
        _ => f64::NAN,
    };
    // The constant-restitution coefficient of §3.2 at e_n = 0.8, with the fine's mass (§3.4).
    let e_n: f64 = 0.8;
    let beta = -e_n.ln() / (std::f64::consts::PI.powi(2) + e_n.ln().powi(2)).sqrt();
    let damping =
        2.0 * (5.0f64 / 6.0).sqrt() * beta * (2.0 * c.hertz_stiffness * 0.75 * c.fine_mass).sqrt();
    let rows: [(&str, String, &str); 16] = [
        (
            "d_l, d_f",
            format!("{} mm, d_l/7 = {} mm", fmt(s.d_l * 1e3), fmt(s.d_f * 1e3)),
            "study",
        ),
        (
            "ρ, E, ν (glass)",
            format!(
                "{} kg/m³, {} MPa, {}",
                fmt(scene.fine.density),
                fmt(scene.fine.young / 1e6),
                fmt(scene.fine.poisson)
            ),
            "study (E swept in figure 9)",
        ),
        ("m_f", format!("{:.4e} kg", c.fine_mass), "from the above"),
        (
            "mass in the equations of motion and in C",
            "m_f (the bed spheres do not move)".into(),
            "chosen (§3.4, §14.2); the study's collision equation uses m_eff",
        ),
        (
            "Hertz K = (4/3) E_eff √r_eff",
            format!(
                "{:.4e} N m^-3/2 (E_eff {} MPa, r_eff {} mm)",
                c.hertz_stiffness,
                fmt(c.effective_modulus / 1e6),
                fmt(c.effective_radius * 1e3)
            ),
            "study (Hertz)",
        ),
        (
            "cohesion",
            "DMT, F_c = Bo m_f g".into(),
            "study (JKR in figure 10)",
        ),
        (
            "normal dashpot η_n = C δ^{1/4}",
            format!("C = {:.4e} N s m^-5/4 at e_n = 0.8", damping),
            "study's form; built on the Hertz stiffness alone with cohesion: chosen (§14.3)",
        ),
        (
            "Mindlin spring k_t a",
            format!(
                "k_t = 8 G_eff = {} MPa (a = contact radius)",
                fmt(8.0 * c.effective_shear_modulus / 1e6)
            ),
            "chosen (§14.4; LAMMPS `mindlin`)",
        ),
        (
            "tangential damping x_γt",
            "0".into(),
            "chosen (§14.4; figure S3 varies it)",
        ),
        ("sliding friction μ", "swept".into(), "study"),
        ("rolling friction μ_r (SDS)", "0.5".into(), "study"),
        (
            "rolling spring k_r and dashpot γ_r",
            "k_r = k_t a; γ_r = 0.5 · 2√(k_r I_f)/r_eff (half critical)".into(),
            "chosen (§14.4; figures S1, S2 vary them)",
        ),
        (
            "twisting spring (Marshall)",
            "k_tw = 4 G_eff a³".into(),
            "chosen (§6, §14.4; figure S4 against LAMMPS's 0.5 k_t a²)",
        ),
        (
            "time step",
            format!(
                "dt = 0.1 t_c = {:.3e} s (t_c = {:.3e} s), scaled with t_c when E changes",
                dt, s.t_c
            ),
            "study (1e-5 s ≈ t_c/10.3, synchronized Verlet [Vyas25]); the scaling with E: chosen (§8)",
        ),
        (
            "trapped",
            format!(
                "in contact, every sliding and rolling spring 1e-3 below its cap, centre within 0.01 d_f for t_g = {:.3e} s",
                s.t_g
            ),
            "chosen (§11.1, §14.5)",
        ),
        (
            "λ",
            "censored maximum likelihood below z0 = −2 d_l, with the exits".into(),
            "chosen (§11.2); the study fits the PDF (both are in the λ section)",
        ),
    ];
    md.push_str(
        "## Model parameters and where they come from\n\n\
         Values at the study's baseline. \"Chosen\" marks what the study does not state; the \
         section of docs/physics.md named beside it says why, and the supplementary figures \
         measure how far the headline numbers move with the choices they vary.\n\n\
         | parameter | value | source |\n|---|---|---|\n",
    );
    for (name, value, source) in rows {
        let _ = writeln!(md, "| {name} | {value} | {source} |");
    }
    md.push('\n');
}
