//! Speed-ups of the integrators that must not change a trajectory: the energy
//! account's accumulator (`FineState::nonconservative_work`) is compiled out of runs whose
//! observers do not read it and leaves every fine where it was. (The adaptive scheme's
//! reused trial buffer and event-search shortcut were checked byte for byte against the
//! previous binary on the reduced reference scenarios; `hard_cases` and `accuracy` pin
//! their physics.)

use crate::engine_support::{Knobs, bed_of, scene};
use percolate::engine::fine::FineState;
use percolate::engine::hooks::{FineHooks, Frame, Hooks};
use percolate::engine::percolation::{EngineSettings, FinalState, run_percolation};
use percolate::scene::{Experiment, Integrator, Scene};

/// Records each fine's `nonconservative_work` at its end; `WORK` is the observer's
/// [`FineHooks::nonconservative_work`].
struct EndWork<const WORK: bool>;

struct EndWorkFine<const WORK: bool>(f64);

impl<const WORK: bool> Hooks for EndWork<WORK> {
    type Fine = EndWorkFine<WORK>;
    fn fine(&self, _index: u32) -> EndWorkFine<WORK> {
        EndWorkFine(f64::NAN)
    }
}

impl<const WORK: bool> FineHooks for EndWorkFine<WORK> {
    fn nonconservative_work(&self) -> bool {
        WORK
    }
    fn on_end(
        &mut self,
        _frame: &Frame,
        _n: u64,
        _ending: FinalState,
        fine: &FineState,
        _contacts: usize,
    ) {
        self.0 = fine.nonconservative_work;
    }
}

fn with_integrator(mut s: Scene, integrator: Integrator) -> Scene {
    let Experiment::Percolation { integrator: i, .. } = &mut s.experiment else {
        panic!("a percolation scene");
    };
    *i = integrator;
    s
}

/// The quickstart's frictional cohesive contact (DMT Bo 8, e_n 0.8, Mindlin μ 0.1, SDS,
/// Marshall) on a small bed, for both the adaptive default and the paper's scheme: with the
/// accumulator compiled out every fine record and the integrated-step count are the same
/// bit for bit, the work stays exactly 0, and with it every fine that touched a sphere has
/// done negative work (e_n < 1 dissipates), so the test sees whether it was on.
#[test]
fn accumulator_off_leaves_every_fine_where_it_was() {
    let base = scene(&Knobs {
        count: 60,
        until_tg: 15.0,
        ..Default::default()
    });
    let bed = bed_of(&base);
    let settings = EngineSettings::default();
    for integrator in [Integrator::default(), Integrator::Synchronized] {
        let s = with_integrator(base.clone(), integrator);
        let off = run_percolation(&s, &bed, &EndWork::<false>, &settings, &|_| {}).unwrap();
        let on = run_percolation(&s, &bed, &EndWork::<true>, &settings, &|_| {}).unwrap();
        assert_eq!(off.fines, on.fines, "{integrator:?}: trajectories differ");
        assert_eq!(off.stats.contact_steps, on.stats.contact_steps);
        assert!(
            off.observers.iter().all(|w| w.0 == 0.0),
            "{integrator:?}: the accumulator ran without an observer asking for it"
        );
        let touched: Vec<_> = on
            .fines
            .iter()
            .zip(&on.observers)
            .filter(|(f, _)| f.collisions > 0)
            .collect();
        assert!(
            touched.len() > 10,
            "{integrator:?}: {} fines touched",
            touched.len()
        );
        for (f, w) in touched {
            assert!(
                w.0 < 0.0,
                "{integrator:?}: fine {} W_nc = {:e} J",
                f.fine,
                w.0
            );
        }
    }
}

/// Cost of the accumulator (`cargo test --release --test it adaptive_speed::accumulator_cost
/// -- --ignored --nocapture`): the quickstart-like scene with it compiled out and in.
#[test]
#[ignore]
fn accumulator_cost() {
    let s = scene(&Knobs {
        count: 300,
        bed: [8.0, 8.0, 12.0],
        ..Default::default()
    });
    let bed = bed_of(&s);
    let settings = EngineSettings::default();
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let off = run_percolation(&s, &bed, &EndWork::<false>, &settings, &|_| {}).unwrap();
        let t_off = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let on = run_percolation(&s, &bed, &EndWork::<true>, &settings, &|_| {}).unwrap();
        let t_on = t.elapsed().as_secs_f64();
        assert_eq!(off.fines, on.fines);
        println!(
            "accumulator off {t_off:.3} s, on {t_on:.3} s (×{:.3}), {} integrated steps",
            t_on / t_off,
            off.stats.contact_steps
        );
    }
}

/// The recorders a run really uses ask for the accumulator only when the scene declares
/// `measure energy`: every other run takes the steps without it (before, the recorder
/// tuple's type always held an energy slot, so every run paid for the account).
#[test]
fn only_measure_energy_turns_the_accumulator_on() {
    use percolate::measure::recording::{Recorders, Recording};
    let mut s = scene(&Knobs {
        count: 4,
        ..Default::default()
    });
    let settings = EngineSettings::default();
    let asks = |s: &Scene| {
        Recorders::new(&Recording::of(s, &settings))
            .fine(0)
            .nonconservative_work()
    };
    s.measures.retain(|m| !m.is("energy"));
    assert!(!asks(&s), "{:?}", s.measures);
    s.measures
        .push(percolate::dsl::defaults::measure("energy", &s.scales));
    assert!(asks(&s));
}
