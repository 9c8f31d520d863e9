//! The contact laws the impact-step examples probe: the scheme benchmark's head-on case
//! (`bench::schemes::case_scene`) at Young's modulus `young`, JKR instead of DMT when `jkr`,
//! with t_c recomputed for the modulus (the examples' Δt is 0.1 t_c).
use percolate::bench::schemes::case_scene;
use percolate::physics::params::PairConstants;
use percolate::scene::{NormalSpec, Scene};

pub fn law(base: &Scene, young: f64, bond: f64, e_n: f64, jkr: bool) -> Scene {
    let mut b = base.clone();
    b.large.young = young;
    b.fine.young = young;
    let mut s = case_scene(&b, bond, e_n);
    if let (true, NormalSpec::Dmt { surface_energy }) = (jkr, &s.contact.normal) {
        s.contact.normal = NormalSpec::Jkr {
            surface_energy: *surface_energy,
        };
    }
    let c = PairConstants::new(&s.large, &s.fine);
    s.scales.t_c = c.hertz_contact_time(c.fine_mass, s.scales.v_g);
    s
}
