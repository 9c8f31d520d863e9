//! The deck of a `percolation` scene (docs/lammps.md, docs/physics.md §10, §14.5), and the
//! reading of what it writes back into percolate's fine states.
//!
//! The deck reads `pP-bed.data`: the very bed percolate builds for the point
//! ([`crate::engine::percolation::build_bed`], the bed stage's function), bed spheres of type 1, in a box periodic
//! in x and y and open in z. Every fine (type 2) is created at once, at rest, at percolate's
//! release position ([`release_position`]: same seed, same index, same point). Fines never
//! meet each other, bed spheres never meet each other and are not integrated
//! (`neigh_modify exclude`, `fix freeze`); gravity acts on the fines, which `fix nve/sphere`
//! integrates at the scene's Δt (percolate's `integrator = standard`, §7.1). A fine whose
//! centre is below the bed bottom is deleted by `fix evaporate`, checked every
//! [`EXIT_CHECK_STEPS`] steps. LAMMPS retires nothing: every fine left integrates to
//! `until`. `pP-final.txt` holds two snapshots of the fines, one window `T_w` before the end
//! and at the end, which [`classify`] reads as percolate's trapped / exited / free (§14.5).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::coeffs::{PairCoeffs, write_pair_style};
use super::{Deck, Places, header, integrator_name, num, point_json};
use crate::bed::Bed;
use crate::engine::percolation::{REST_WINDOW_TG, release_position};
use crate::engine::rest::REST_RADIUS_DF;
use crate::scene::{BedSpec, Experiment, Integrator, Scenario, Scene};
use crate::tables::schema::fines as state;

/// Steps between two checks for exited fines (`fix evaporate`): each check forces a
/// neighbour-list rebuild, which the falling fines need every ~30 steps anyway at this skin,
/// so a check every 100 steps (10 t_c at the study's Δt) costs little. A fine below the bottom
/// is free-falling away from the bed; the check only decides when it stops costing work.
pub const EXIT_CHECK_STEPS: u64 = 100;

/// Neighbour skin of a percolation deck, in d_f. A list rebuild bins every atom, the ~10⁴ bed
/// spheres included, and falling fines (≈ 5 µm per step) trigger one whenever one of them has
/// moved half the skin: at the pair deck's 0.1 d_f that is every ~8 steps and 65 % of the run
/// time (measured on the paper-size bed with 2000 fines); at 0.5 d_f every ~35 steps, and the
/// run is 2.3 times faster. A larger skin adds candidate pairs, not forces: the contacts are
/// the same.
const PERCOLATION_SKIN_DF: f64 = 0.5;

/// Room below the bed bottom and above the release plane in the data file's box, in d_l (z
/// is shrink-wrapped with these as its least extent, so fines bouncing up are kept).
const BOX_MARGIN_DL: f64 = 1.0;

/// What a reader of the deck's output needs (`pP.json`, SI units, the bed's frame).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub dt_s: f64,
    pub until_s: f64,
    /// Steps of the run, `⌈until/Δt⌉` (percolate's steps per fine).
    pub steps: u64,
    /// The at-rest window `T_w` in steps, `⌈T_w/Δt⌉` (§14.5).
    pub window_steps: u64,
    /// Step of the first snapshot of `pP-final.txt`: `steps − window_steps`.
    pub window_start_step: u64,
    pub rest_window_tg: f64,
    pub t_g_s: f64,
    pub t_c_s: f64,
    pub d_l_m: f64,
    pub d_f_m: f64,
    /// The at-rest ball's radius, m (`REST_RADIUS_DF` d_f).
    pub rest_radius_m: f64,
    /// z0 in d_l below the bed top (`measure trap_depth { below }`, default −2).
    pub z0_dl: f64,
    /// Highest and lowest sphere surfaces, m (the deck's frame is the bed's).
    pub bed_top_m: f64,
    pub bed_bottom_m: f64,
    pub bed_spheres: usize,
    pub box_m: [f64; 3],
    pub fines: usize,
    /// LAMMPS id of fine 0; fine i is `fine_id_offset + i`.
    pub fine_id_offset: u64,
    pub seed: u64,
    pub z_release_m: f64,
    pub exit_check_steps: u64,
    /// The deck's integrator (always `standard`: LAMMPS's velocity Verlet).
    pub integrator: String,
}

/// The beds of a scenario's points, each built once (points that differ only in the contact
/// share their bed).
#[derive(Default)]
pub(super) struct Beds {
    built: Vec<((BedSpec, u64, u64), Bed)>,
}

impl Beds {
    pub(super) fn get(&mut self, scene: &Scene) -> Result<&Bed, String> {
        let spec = scene.bed.clone().ok_or("the scene has no bed")?;
        let key = (spec, scene.large.diameter.to_bits(), scene.seed);
        let at = match self.built.iter().position(|(k, _)| *k == key) {
            Some(at) => at,
            None => {
                let bed =
                    crate::engine::percolation::build_bed(&key.0, scene.large.diameter, scene.seed)
                        .map_err(|e| e.to_string())?;
                self.built.push((key, bed));
                self.built.len() - 1
            }
        };
        Ok(&self.built[at].1)
    }
}

/// What a percolation deck cannot express beyond the contact law: another integrator than
/// LAMMPS's velocity Verlet, a moving bed. `false` when refused.
pub(super) fn check(
    scene: &Scene,
    places: &Places,
    refuse: &mut dyn FnMut(std::ops::Range<usize>, String, Vec<String>),
) -> bool {
    let Experiment::Percolation { integrator, .. } = scene.experiment else {
        return false;
    };
    let mut ok = true;
    if integrator != Integrator::Standard {
        ok = false;
        refuse(
            places.key("percolation", "integrator"),
            format!(
                "the LAMMPS deck integrates with LAMMPS's velocity Verlet (`fix nve/sphere`) at the scene's dt, which is percolate's `integrator = standard`; stock LAMMPS has no `{}` scheme for a percolation run",
                integrator_name(integrator)
            ),
            vec!["valid for LAMMPS: `integrator = standard` in the `percolation` block (docs/physics.md §7.1), and compare with percolate's run of the same file".to_string()],
        );
    }
    if !scene.motion.is_static() {
        ok = false;
        refuse(
            places.key("bed", "motion"),
            "the LAMMPS deck holds the bed still (`fix freeze`); a moving bed (§16) is not exported".to_string(),
            vec!["valid for LAMMPS: a static bed (no `motion` in the `bed` block)".to_string()],
        );
    }
    ok
}

/// The release positions of a point's fines (percolate's, §10), bed frame, m.
pub fn release_positions(scene: &Scene, bed: &Bed) -> Vec<[f64; 3]> {
    let Experiment::Percolation { count, release, .. } = scene.experiment else {
        return Vec::new();
    };
    let [lx, ly, _] = bed.box_size;
    let z_release = z_release(bed, release);
    (0..count as u32)
        .map(|i| release_position(scene.seed, i, [lx, ly], z_release).to_array())
        .collect()
}

/// The release plane: `release` above the highest bed centre (as the engine computes it).
fn z_release(bed: &Bed, release: f64) -> f64 {
    let highest = bed
        .centres
        .iter()
        .map(|c| c.z)
        .fold(f64::NEG_INFINITY, f64::max);
    highest + release
}

/// The data file of the bed: spheres `1..=N` of type 1, `id type diameter density x y z`.
fn bed_data(scenario: &Scenario, scene: &Scene, bed: &Bed, z_range: (f64, f64)) -> String {
    let mut d = String::new();
    let w = &mut d;
    let _ = writeln!(
        w,
        "LAMMPS data file: the bed of scenario `{}` point {} ({} spheres of `{}`, seed {}), written by percolate {}",
        scenario.name,
        scene.point,
        bed.len(),
        scene.large.name,
        scene.seed,
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(w);
    let _ = writeln!(w, "{} atoms", bed.len());
    let _ = writeln!(w, "2 atom types");
    let _ = writeln!(w);
    let [lx, ly, _] = bed.box_size;
    let _ = writeln!(w, "0 {} xlo xhi", num(lx));
    let _ = writeln!(w, "0 {} ylo yhi", num(ly));
    let _ = writeln!(w, "{} {} zlo zhi", num(z_range.0), num(z_range.1));
    let _ = writeln!(w);
    let _ = writeln!(w, "Atoms # sphere");
    let _ = writeln!(w);
    for (i, (c, dia)) in bed.centres.iter().zip(&bed.diameters).enumerate() {
        let _ = writeln!(
            w,
            "{} 1 {} {} {} {} {}",
            i + 1,
            num(*dia),
            num(scene.large.density),
            num(c.x),
            num(c.y),
            num(c.z)
        );
    }
    d
}

/// The deck of one percolation point (its contact and scheme already checked).
pub(super) fn deck(scenario: &Scenario, scene: &Scene, coeffs: &PairCoeffs, bed: &Bed) -> Deck {
    let Experiment::Percolation {
        count,
        release,
        until,
        dt,
        ..
    } = scene.experiment
    else {
        unreachable!("only percolation scenes reach the deck writer")
    };
    let p = scene.point;
    let scales = &scene.scales;
    let steps = (until / dt).ceil() as u64;
    let window_steps = (REST_WINDOW_TG * scales.t_g / dt).ceil() as u64;
    let window_start = steps.saturating_sub(window_steps);
    let (top, bottom) = (bed.top(), bed.bottom());
    let z_release = z_release(bed, release);
    let margin = BOX_MARGIN_DL * scales.d_l;
    let z_range = (bottom - margin, z_release + margin);
    let meta = Meta {
        dt_s: dt,
        until_s: until,
        steps,
        window_steps,
        window_start_step: window_start,
        rest_window_tg: REST_WINDOW_TG,
        t_g_s: scales.t_g,
        t_c_s: scales.t_c,
        d_l_m: scales.d_l,
        d_f_m: scales.d_f,
        rest_radius_m: REST_RADIUS_DF * scales.d_f,
        z0_dl: scene.z0_dl(),
        bed_top_m: top,
        bed_bottom_m: bottom,
        bed_spheres: bed.len(),
        box_m: bed.box_size,
        fines: count,
        fine_id_offset: bed.len() as u64 + 1,
        seed: scene.seed,
        z_release_m: z_release,
        exit_check_steps: EXIT_CHECK_STEPS,
        integrator: "standard".into(),
    };

    let mut d = String::new();
    let w = &mut d;
    header(
        w,
        scenario,
        scene,
        &[
            format!(
                "Reads p{p}-bed.data: the {} bed spheres percolate builds for this point (type 1, ids 1-{}).",
                bed.len(),
                bed.len()
            ),
            format!(
                "Writes p{p}-final.txt: id, unwrapped centre, velocity and bed contacts of every fine left, at steps {window_start} (one rest window before the end) and {steps} (SI)."
            ),
            format!(
                "With -var trace N (N < {window_start}), also p{p}-trace.txt: the same at every step up to step N."
            ),
        ],
    );
    let _ = writeln!(w, "boundary        p p m");
    let _ = writeln!(w, "newton          off");
    let _ = writeln!(w, "comm_modify     vel yes");
    let _ = writeln!(w, "read_data       p{p}-bed.data");
    let _ = writeln!(
        w,
        "# {count} fines `{}` (type 2, ids {}-{}): percolate's release positions (seed {}), at rest",
        scene.fine.name,
        meta.fine_id_offset,
        meta.fine_id_offset + count as u64 - 1,
        scene.seed
    );
    for [x, y, z] in release_positions(scene, bed) {
        let _ = writeln!(
            w,
            "create_atoms    2 single {} {} {} units box",
            num(x),
            num(y),
            num(z)
        );
    }
    let _ = writeln!(
        w,
        "set             type 2 diameter {}",
        num(scene.fine.diameter)
    );
    let _ = writeln!(
        w,
        "set             type 2 density {}",
        num(scene.fine.density)
    );
    let _ = writeln!(w, "group           bed type 1");
    let _ = writeln!(w, "group           fine type 2");
    let _ = writeln!(w);
    write_pair_style(w, coeffs);
    let _ = writeln!(
        w,
        "neighbor        {} bin",
        num(PERCOLATION_SKIN_DF * scales.d_f)
    );
    let _ = writeln!(w, "neigh_modify    delay 0 every 1 check yes");
    let _ = writeln!(
        w,
        "# fines never meet each other; bed spheres never meet each other"
    );
    let _ = writeln!(w, "neigh_modify    exclude type 1 1");
    let _ = writeln!(w, "neigh_modify    exclude type 2 2");
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "# the bed is not integrated; freeze also makes m_eff = m_f in coeff_restitution"
    );
    let _ = writeln!(w, "fix             freeze bed freeze");
    let _ = writeln!(
        w,
        "fix             gravity fine gravity {} vector 0 0 -1",
        num(scales.g)
    );
    let _ = writeln!(w, "fix             integrate fine nve/sphere");
    let _ = writeln!(w, "timestep        {}", num(dt));
    let _ = writeln!(
        w,
        "# exited: centre below the bed bottom; deleted at the next check"
    );
    let _ = writeln!(
        w,
        "region          below block INF INF INF INF INF {} units box",
        num(bottom)
    );
    let _ = writeln!(
        w,
        "fix             exits fine evaporate {EXIT_CHECK_STEPS} {count} below 12345"
    );
    let _ = writeln!(w, "compute         contacts fine contact/atom bed");
    let _ = writeln!(w, "variable        left equal count(fine)");
    let _ = writeln!(w, "thermo_style    custom step cpu v_left");
    let _ = writeln!(w, "thermo          10000");
    let _ = writeln!(w);
    let _ = writeln!(w, "variable        trace index 0");
    let _ = writeln!(
        w,
        "if \"${{trace}} > 0\" then \"dump trace fine custom 1 p{p}-trace.txt id xu yu zu vx vy vz c_contacts\" \"dump_modify trace sort id format float %.17g\" \"run ${{trace}} upto\" \"undump trace\""
    );
    let _ = writeln!(
        w,
        "variable        snapshot equal \"(step < {window_start}) * {window_start} + (step >= {window_start}) * {steps} + (step >= {steps})\""
    );
    let _ = writeln!(
        w,
        "dump            final fine custom 1 p{p}-final.txt id xu yu zu vx vy vz c_contacts"
    );
    let _ = writeln!(
        w,
        "dump_modify     final every v_snapshot sort id format float %.17g"
    );
    let _ = writeln!(w, "run             {steps} upto");

    let json = serde_json::to_value(&meta).expect("plain JSON");
    Deck {
        point: p,
        files: vec![
            (format!("p{p}.lammps"), d),
            (format!("p{p}.json"), point_json(scene, json)),
            (
                format!("p{p}-bed.data"),
                bed_data(scenario, scene, bed, z_range),
            ),
        ],
    }
}

/// One snapshot of a LAMMPS `dump custom` file: its step and, by atom id, the columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    pub step: u64,
    pub atoms: BTreeMap<u64, Vec<f64>>,
}

/// The snapshots of a `dump custom` text (`ITEM: TIMESTEP`, `ITEM: NUMBER OF ATOMS`,
/// `ITEM: ATOMS id …`; the box bounds are skipped).
pub fn read_dump(text: &str) -> Result<Vec<Snapshot>, String> {
    let mut snapshots: Vec<Snapshot> = Vec::new();
    let mut lines = text.lines().enumerate();
    let mut atoms = 0usize;
    let bad = |what: &str, at: usize| format!("dump line {}: {what}", at + 1);
    while let Some((at, line)) = lines.next() {
        let item = line.trim();
        if item == "ITEM: TIMESTEP" {
            let (at, step) = lines.next().ok_or_else(|| bad("no step", at))?;
            let step = step.trim().parse().map_err(|_| bad("step", at))?;
            snapshots.push(Snapshot {
                step,
                atoms: BTreeMap::new(),
            });
        } else if item == "ITEM: NUMBER OF ATOMS" {
            let (at, n) = lines.next().ok_or_else(|| bad("no atom count", at))?;
            atoms = n.trim().parse().map_err(|_| bad("atom count", at))?;
        } else if item.starts_with("ITEM: ATOMS") {
            let snapshot = snapshots
                .last_mut()
                .ok_or_else(|| bad("atoms before a timestep", at))?;
            for _ in 0..atoms {
                let (at, row) = lines.next().ok_or_else(|| bad("missing atom rows", at))?;
                let mut words = row.split_whitespace();
                let id: u64 = words
                    .next()
                    .and_then(|w| w.parse().ok())
                    .ok_or_else(|| bad("atom id", at))?;
                let values = words
                    .map(str::parse)
                    .collect::<Result<Vec<f64>, _>>()
                    .map_err(|_| bad("atom values", at))?;
                snapshot.atoms.insert(id, values);
            }
        }
    }
    Ok(snapshots)
}

/// One fine as LAMMPS leaves it, in percolate's terms.
#[derive(Clone, Debug, PartialEq)]
pub struct FineOutcome {
    pub fine: u32,
    /// `trapped`, `exited` or `free` (the `state` column of `fines`).
    pub state: &'static str,
    /// Final centre height, d_l, z = 0 at the bed top (exited: the bed bottom).
    pub z_dl: f64,
}

/// Each fine's state from `pP-final.txt` (columns `id xu yu zu vx vy vz contacts`), as
/// docs/lammps.md states it: exited when LAMMPS deleted it or its centre is below the bed
/// bottom at the end; trapped when it touches the bed at both snapshots and its centre moved
/// less than the rest radius between them (the at-rest ball of §14.5 over the last window,
/// seen at its two ends); free otherwise.
pub fn classify(meta: &Meta, dump: &str) -> Result<Vec<FineOutcome>, String> {
    let snapshots = read_dump(dump)?;
    let at = |step: u64| {
        snapshots
            .iter()
            .find(|s| s.step == step)
            .ok_or_else(|| format!("the dump has no snapshot at step {step}"))
    };
    let (start, end) = (at(meta.window_start_step)?, at(meta.steps)?);
    let z_dl = |z: f64| (z - meta.bed_top_m) / meta.d_l_m;
    let bottom_dl = z_dl(meta.bed_bottom_m);
    let mut out = Vec::with_capacity(meta.fines);
    for fine in 0..meta.fines as u32 {
        let id = meta.fine_id_offset + u64::from(fine);
        let outcome = match end.atoms.get(&id) {
            None => (state::EXITED, bottom_dl),
            Some(row) if row.len() < 7 => {
                return Err(format!(
                    "dump row of atom {id} has {} values, 7 expected",
                    row.len()
                ));
            }
            Some(row) if row[2] < meta.bed_bottom_m => (state::EXITED, bottom_dl),
            Some(row) => {
                let resting = start.atoms.get(&id).is_some_and(|before| {
                    let moved = ((row[0] - before[0]).powi(2)
                        + (row[1] - before[1]).powi(2)
                        + (row[2] - before[2]).powi(2))
                    .sqrt();
                    before[6] >= 1.0 && row[6] >= 1.0 && moved <= meta.rest_radius_m
                });
                (
                    if resting { state::TRAPPED } else { state::FREE },
                    z_dl(row[2]),
                )
            }
        };
        out.push(FineOutcome {
            fine,
            state: outcome.0,
            z_dl: outcome.1,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta() -> Meta {
        Meta {
            dt_s: 1e-5,
            until_s: 1e-3,
            steps: 100,
            window_steps: 40,
            window_start_step: 60,
            rest_window_tg: 1.0,
            t_g_s: 4e-4,
            t_c_s: 1e-4,
            d_l_m: 4e-3,
            d_f_m: 4e-3 / 7.0,
            rest_radius_m: 0.01 * 4e-3 / 7.0,
            z0_dl: -2.0,
            bed_top_m: 0.032,
            bed_bottom_m: 0.0,
            bed_spheres: 10,
            box_m: [0.016, 0.016, 0.032],
            fines: 5,
            fine_id_offset: 11,
            seed: 1,
            z_release_m: 0.034,
            exit_check_steps: 100,
            integrator: "standard".into(),
        }
    }

    fn snapshot(step: u64, rows: &[&str]) -> String {
        format!(
            "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS pp pp mm\n0 0.016\n0 0.016\n-0.004 0.038\nITEM: ATOMS id xu yu zu vx vy vz c_contacts\n{}\n",
            rows.len(),
            rows.join("\n")
        )
    }

    #[test]
    fn the_final_dump_is_read_as_percolate_states() {
        // Fine 0 rests (moved 1e-7 m < 5.7e-6 m, in contact at both ends); fine 1 moved
        // 1e-5 m; fine 2 lost its contact; fine 3 was deleted; fine 4 is below the bottom.
        let dump = snapshot(
            60,
            &[
                "11 0.001 0.002 0.020 0 0 0 1",
                "12 0.003 0.002 0.010 0 0 0 1",
                "13 0.005 0.002 0.012 0 0 0 0",
                "14 0.007 0.002 0.001 0 0 -0.1 0",
                "15 0.009 0.002 0.0005 0 0 -0.1 0",
            ],
        ) + &snapshot(
            100,
            &[
                "11 0.001 0.002 0.0200001 0 0 0 2",
                "12 0.003 0.002 0.00999 0 0 0 1",
                "13 0.005 0.002 0.012 0 0 0 1",
                "15 0.009 0.002 -0.0001 0 0 -0.1 0",
            ],
        );
        let states = classify(&meta(), &dump).unwrap();
        let got: Vec<(&str, f64)> = states.iter().map(|o| (o.state, o.z_dl)).collect();
        assert_eq!(
            got,
            [
                ("trapped", (0.0200001 - 0.032) / 4e-3),
                ("free", (0.00999 - 0.032) / 4e-3),
                ("free", (0.012 - 0.032) / 4e-3),
                ("exited", -0.032 / 4e-3),
                ("exited", -0.032 / 4e-3),
            ]
        );
        // A dump without the end snapshot cannot be classified.
        let err = classify(&meta(), &snapshot(60, &["11 0 0 0 0 0 0 1"])).unwrap_err();
        assert!(err.contains("no snapshot at step 100"), "{err}");
    }
}
