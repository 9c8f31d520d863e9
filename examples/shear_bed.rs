//! Shears a bed with Lees–Edwards boundaries (docs/physics.md §17) and prints its statistics
//! as JSON; optionally writes the starting state as a LAMMPS data file, so that
//! `tests/lammps/shear.in` runs the same bed (docs/performance.md, "Sheared bed").
//!
//! `cargo run --release --example shear_bed -- box=8 rate=5 friction=0.3 restitution=0.8 \
//!  warmup=1 duration=1 threads=1 lammps_data=/tmp/shear.data`

use percolate::bed::shear;
use std::fmt::Write as _;

fn main() {
    let mut spec = shear::ShearSpec::default();
    let (mut box_d, mut phi, mut threads, mut data) = (4.0, 0.6, 1usize, None::<String>);
    let d_l = 4e-3;
    for arg in std::env::args().skip(1) {
        let (key, value) = arg.split_once('=').expect("arguments are key=value");
        let number = || value.parse::<f64>().expect("a number");
        match key {
            "box" => box_d = number(),
            "phi" => phi = number(),
            "threads" => threads = number() as usize,
            "lammps_data" => data = Some(value.to_string()),
            "rate" => spec.rate = number(),
            "friction" => spec.friction = number(),
            "restitution" => spec.restitution = number(),
            "dt_tc" => spec.dt_tc = number(),
            "warmup" => spec.warmup = number(),
            "duration" => spec.duration = number(),
            "frame_interval" => spec.frame_interval = number(),
            "seed" => spec.seed = number() as u64,
            _ => panic!("unknown key {key}"),
        }
    }
    let size = [box_d * d_l; 3];
    let bed = shear::periodic_bed(size, phi, d_l, spec.seed).expect("bed");
    if let Some(path) = data {
        let x = shear::initial_packing(&bed, &spec).expect("packing");
        let dt = shear::time_step(&bed, &spec).unwrap();
        let mut text = format!(
            "percolate sheared bed, dt = {dt:.17e} s\n\n{} atoms\n1 atom types\n\n\
             0 {:.17e} xlo xhi\n0 {:.17e} ylo yhi\n0 {:.17e} zlo zhi\n0 0 0 xy xz yz\n\nAtoms # sphere\n\n",
            x.len(),
            size[0],
            size[1],
            size[2]
        );
        for (i, c) in x.iter().enumerate() {
            writeln!(
                text,
                "{} 1 {d_l:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
                i + 1,
                spec.density,
                c.x,
                c.y,
                c.z
            )
            .unwrap();
        }
        text.push_str("\nVelocities\n\n");
        for (i, c) in x.iter().enumerate() {
            let u = spec.rate * (c.z - 0.5 * size[2]);
            writeln!(text, "{} {u:.17e} 0 0 0 {:.17e} 0", i + 1, 0.5 * spec.rate).unwrap();
        }
        std::fs::write(&path, text).expect("write data");
        eprintln!(
            "wrote {path}: dt = {dt:.17e} s, steps = {} + {}",
            (spec.warmup / dt).ceil(),
            (spec.duration / dt).ceil()
        );
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let run = pool
        .install(|| shear::run(&bed, &spec))
        .unwrap_or_else(|e| panic!("{e}"));
    println!("{}", serde_json::to_string_pretty(&run.stats).unwrap());
}
