//! Prints the measured impact-step table and its cost for a few laws of the test grid.
use percolate::bench::schemes::case_scene;
use percolate::engine::calibrate::impact_steps;
use percolate::engine::step::StepParams;
use percolate::physics::contact::{ContactLaw, ContactVisitor, visit_contact_law};
use percolate::scene::{Integrator, NormalSpec, Scene};
struct V<'a>(&'a Scene);
impl ContactVisitor for V<'_> {
    type Output = ();
    fn visit<L: ContactLaw + 'static>(self, law: L) {
        let p = StepParams::for_scene(
            self.0,
            0.1 * self.0.scales.t_c,
            Integrator::Adaptive { tolerance: 1e-4 },
        );
        let t = std::time::Instant::now();
        let table = impact_steps(&law, self.0, &p);
        let steps: Vec<f64> = table.nodes[..table.len].iter().map(|n| n.1).collect();
        println!("  {:?}: {steps:?}", t.elapsed());
    }
}
fn main() {
    let base = percolate::bench::default_scene();
    for young in [1e5, 1e7, 1e9] {
        let mut b = base.clone();
        b.large.young = young;
        b.fine.young = young;
        for (bo, e_n, jkr) in [
            (100.0, 0.05, true),
            (100.0, 0.8, false),
            (8.0, 0.2, true),
            (0.0, 0.4, false),
        ] {
            let mut s = case_scene(&b, bo, e_n);
            if let (true, NormalSpec::Dmt { surface_energy }) = (jkr, &s.contact.normal) {
                s.contact.normal = NormalSpec::Jkr {
                    surface_energy: *surface_energy,
                };
            }
            let c = percolate::physics::params::PairConstants::new(&s.large, &s.fine);
            s.scales.t_c = c.hertz_contact_time(c.fine_mass, s.scales.v_g);
            println!("E {young:.0e} Bo {bo} e_n {e_n} jkr {jkr}");
            visit_contact_law(&s, V(&s));
        }
    }
}
