//! Hand-built baseline scenes (docs/physics.md §1) for the physics and pair tests.
#![allow(dead_code)]

use percolate::physics::params::PairConstants;
use percolate::scene::*;
use std::f64::consts::PI;

pub const D_L: f64 = 4e-3;
pub const G: f64 = 9.8;

/// Baseline scene (d_l = 4 mm, R = 7, ρ = 2500, ν = 0.17, g = 9.8) with the given contact.
pub fn scene(young: f64, contact: ContactSpec, experiment: Experiment) -> Scene {
    let d_f = D_L / 7.0;
    let particle = |name: &str, d: f64| Particle {
        name: name.into(),
        material: "glass".into(),
        diameter: d,
        density: 2500.0,
        young,
        poisson: 0.17,
    };
    let large = particle("large", D_L);
    let fine = particle("fine", d_f);
    let c = PairConstants::new(&large, &fine);
    let v_g = (G * D_L).sqrt();
    Scene {
        point: 0,
        seed: 0,
        variables: vec![],
        scales: Scales {
            d_l: D_L,
            d_f,
            g: G,
            t_g: (D_L / G).sqrt(),
            v_g,
            t_c: c.hertz_contact_time(c.fine_mass, v_g),
        },
        large,
        fine,
        contact,
        bed: None,
        motion: Default::default(),
        experiment,
        measures: vec![],
    }
}

/// σ from the DMT Bond number, `σ = Bo m_f g/(4π r_eff)` (§2.3), baseline geometry.
pub fn surface_energy(bond: f64) -> f64 {
    let d_f = D_L / 7.0;
    let m_f = 2500.0 * PI * d_f.powi(3) / 6.0;
    let r_eff = D_L * d_f / (2.0 * (D_L + d_f));
    bond * m_f * G / (4.0 * PI * r_eff)
}

pub fn dmt(bond: f64) -> NormalSpec {
    NormalSpec::Dmt {
        surface_energy: surface_energy(bond),
    }
}

pub fn jkr(bond: f64) -> NormalSpec {
    NormalSpec::Jkr {
        surface_energy: surface_energy(bond),
    }
}

/// Normal law and damping only.
pub fn normal_only(normal: NormalSpec, e_n: Option<f64>) -> ContactSpec {
    ContactSpec {
        normal,
        damping: e_n.map(|restitution| DampingSpec::Restitution { restitution }),
        tangential: None,
        rolling: None,
        twisting: None,
    }
}

/// The full two-particle contact: dmt(Bo), restitution(e_n), mindlin(μ), sds(0.5), marshall.
pub fn full_contact(bond: f64, e_n: f64, mu: f64) -> ContactSpec {
    ContactSpec {
        normal: dmt(bond),
        damping: Some(DampingSpec::Restitution { restitution: e_n }),
        tangential: Some(TangentialSpec::Mindlin {
            friction: mu,
            damping: 0.0,
        }),
        rolling: Some(RollingSpec::Sds {
            friction: 0.5,
            stiffness: None,
            damping: None,
        }),
        twisting: Some(TwistingSpec::Marshall {
            lammps_stiffness: false,
        }),
    }
}

/// `pair { drop = drop_df d_f, offset = 0.5 d_l, until = 40 t_g, dt = 0.1 t_c }`.
pub fn pair_scene(bond: f64, e_n: f64, mu: f64, drop_df: f64) -> Scene {
    let mut s = scene(
        1e7,
        full_contact(bond, e_n, mu),
        Experiment::Collision { speeds: vec![] },
    );
    s.experiment = Experiment::Pair {
        drop: drop_df * s.scales.d_f,
        offset: 0.5 * D_L,
        until: 40.0 * s.scales.t_g,
        dt: 0.1 * s.scales.t_c,
        integrator: Integrator::Synchronized,
    };
    s
}
