//! Small percolation scenes for the engine tests, built from scenario text like
//! `scenarios/quickstart.scn` with a smaller bed, count and `until`.
#![allow(dead_code)]

use percolate::bed::{self, Bed};
use percolate::dsl::load_source;
use percolate::engine::percolation::EngineSettings;
use percolate::measure::recording::{PercolationRun, Recording, run_percolation};
use percolate::scene::{BedSpec, Scene};
use std::path::Path;

/// Scenario knobs of the test scenes.
#[derive(Clone, Debug)]
pub struct Knobs {
    pub bond: f64,
    pub friction: f64,
    pub count: usize,
    /// In t_g.
    pub until_tg: f64,
    /// In t_c.
    pub dt_tc: f64,
    /// Bed box in d_l.
    pub bed: [f64; 3],
    pub solid_fraction: f64,
    pub measures: &'static str,
    /// The twisting slot line (quickstart: marshall).
    pub twisting: &'static str,
    pub seed: u64,
}

impl Default for Knobs {
    fn default() -> Self {
        Knobs {
            bond: 8.0,
            friction: 0.1,
            count: 200,
            until_tg: 20.0,
            dt_tc: 0.1,
            bed: [4.0, 4.0, 8.0],
            solid_fraction: 0.6,
            twisting: "twisting = marshall",
            measures: "measure trap_depth { below = -2 d_l  bins = 40 }",
            seed: 1,
        }
    }
}

/// The scene of the knobs (quickstart's contact: dmt, restitution 0.8, mindlin, sds, marshall).
pub fn scene(k: &Knobs) -> Scene {
    let source = format!(
        r#"name = "engine-test"
seed = {seed}
material glass {{ density = 2500 kg/m^3  young = 10 MPa  poisson = 0.17 }}
particle large {{ material = glass  diameter = 4 mm }}
particle fine  {{ material = glass  diameter = 4 mm / 7 }}
contact fine large {{
  normal     = dmt(bond = {bond})
  damping    = restitution(0.8)
  tangential = mindlin(friction = {mu})
  rolling    = sds(friction = 0.5)
  {twisting}
}}
bed {{ particle = large  box = [{bx}, {by}, {bz}] * d_l  solid_fraction = {phi} }}
percolation {{
  fines = fine  count = {count}  release = d_f + d_l  until = {until} t_g  dt = {dt} t_c
}}
{measures}
"#,
        seed = k.seed,
        bond = k.bond,
        mu = k.friction,
        bx = k.bed[0],
        by = k.bed[1],
        bz = k.bed[2],
        phi = k.solid_fraction,
        count = k.count,
        until = k.until_tg,
        dt = k.dt_tc,
        measures = k.measures,
        twisting = k.twisting,
    );
    let scenario = load_source(Path::new("engine-test.scn"), &source, &[])
        .unwrap_or_else(|d| panic!("test scenario does not check: {d:?}"));
    scenario.points.into_iter().next().unwrap()
}

/// The generated bed of a scene.
pub fn bed_of(scene: &Scene) -> Bed {
    let Some(BedSpec::Generate {
        box_size,
        solid_fraction,
    }) = &scene.bed
    else {
        panic!("test scenes generate their bed");
    };
    bed::generate(*box_size, *solid_fraction, scene.large.diameter, scene.seed).unwrap()
}

pub fn run(
    scene: &Scene,
    bed: &Bed,
    recording: &Recording,
    settings: &EngineSettings,
) -> PercolationRun {
    run_percolation(scene, bed, recording, settings, &|_| {}).unwrap()
}
