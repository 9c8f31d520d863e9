//! `export = [vtk, xyz]` of `measure positions` and `measure trajectory`: particle files for
//! ParaView and OVITO, written from the run's assembled tables beside them (so they always
//! agree with `positions.parquet` / `trajectory.parquet`, and changing the export list
//! recomputes nothing).
//!
//! Percolation: per point `positions-p<P>-<K>.vtp` (one per snapshot), `positions-p<P>.pvd`
//! (the collection, time in t_g), `bed-b<B>.vtp` (each distinct bed) and
//! `positions-p<P>.xyz` (every snapshot, extended XYZ). Pair: `trajectory-p<P>.pvd` with its
//! frames (the fine and the fixed target) and `trajectory-p<P>.xyz`. Lengths in d_l; the
//! percolation frame has z = 0 at the bed top (docs/physics.md §0), the pair frame is
//! centred on the target.

use std::path::{Path, PathBuf};

use crate::scene::{Export, Scenario};
use crate::tables::Table;
use crate::tables::particles::{self, Frame, Particle};

use super::publish;

fn exports_of(scenario: &Scenario, keyword: &str) -> Vec<Export> {
    scenario.points.first().map_or(Vec::new(), |scene| {
        scene
            .measures
            .iter()
            .find(|m| m.is(keyword))
            .map_or(Vec::new(), |m| m.exports("export").to_vec())
    })
}

/// The periodic box of the scene's bed, m (zero without a bed).
fn box_size(scene: &crate::scene::Scene) -> [f64; 3] {
    match &scene.bed {
        Some(
            crate::scene::BedSpec::Generate { box_size, .. }
            | crate::scene::BedSpec::File { box_size, .. },
        ) => *box_size,
        None => [0.0; 3],
    }
}

fn column<'a>(table: &'a Table, name: &str) -> Result<&'a [f64], String> {
    table
        .column_f64(name)
        .ok_or_else(|| format!("export: column `{name}` missing"))
}

fn write(dir: &Path, name: String, text: &str, written: &mut Vec<PathBuf>) -> Result<(), String> {
    let path = dir.join(name);
    publish::write_staged(&path, text.as_bytes())?;
    written.push(path);
    Ok(())
}

/// Write the particle files the scenario asks for into `dir`; returns their paths.
pub fn write_exports(
    scenario: &Scenario,
    tables: &[(String, Table)],
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    let table = |name: &str| tables.iter().find(|(n, _)| n == name).map(|(_, t)| t);
    let mut written = Vec::new();
    let positions = exports_of(scenario, "positions");
    if !positions.is_empty()
        && let Some(t) = table("positions")
    {
        let scene = &scenario.points[0];
        let d_l = scene.scales.d_l;
        let radius = scene.fine.radius() / d_l;
        let points = t
            .column_u64("point")
            .ok_or("export: column `point` missing")?;
        let (times, fines) = (column(t, "time_tg")?, t.column_u64("fine").unwrap_or(&[]));
        let (x, y, z) = (column(t, "x_dl")?, column(t, "y_dl")?, column(t, "z_dl")?);
        let (vx, vy, vz) = (
            column(t, "vx_vg")?,
            column(t, "vy_vg")?,
            column(t, "vz_vg")?,
        );
        let contacts = t.column_u64("contacts").unwrap_or(&[]);
        let states = t
            .column_string("state")
            .ok_or("export: column `state` missing")?;
        // Rows come point by point, snapshot by snapshot: split them into frames.
        let mut frames: Vec<(u64, Frame)> = Vec::new();
        for i in 0..t.len() {
            let new_frame = frames
                .last()
                .is_none_or(|(p, f)| *p != points[i] || f.time != times[i]);
            if new_frame {
                frames.push((
                    points[i],
                    Frame {
                        time: times[i],
                        particles: Vec::new(),
                    },
                ));
            }
            frames.last_mut().unwrap().1.particles.push(Particle {
                id: fines.get(i).copied().unwrap_or(i as u64),
                position: [x[i], y[i], z[i]],
                radius,
                state: states[i].clone(),
                velocity: [vx[i], vy[i], vz[i]],
                contacts: contacts.get(i).copied().unwrap_or(0),
            });
        }
        let box_dl = box_size(scene).map(|l| l / d_l);
        let mut point_ids: Vec<u64> = frames.iter().map(|(p, _)| *p).collect();
        point_ids.dedup();
        for p in point_ids {
            let own: Vec<&Frame> = frames
                .iter()
                .filter(|(q, _)| *q == p)
                .map(|(_, f)| f)
                .collect();
            if positions.contains(&Export::Vtk) {
                let mut entries = Vec::new();
                for (k, frame) in own.iter().enumerate() {
                    let file = format!("positions-p{p}-{k:04}.vtp");
                    write(dir, file.clone(), &particles::vtp(frame), &mut written)?;
                    entries.push((frame.time, file));
                }
                write(
                    dir,
                    format!("positions-p{p}.pvd"),
                    &particles::pvd(&entries),
                    &mut written,
                )?;
            }
            if positions.contains(&Export::Xyz) {
                let owned: Vec<Frame> = own.iter().map(|f| (*f).clone()).collect();
                write(
                    dir,
                    format!("positions-p{p}.xyz"),
                    &particles::extended_xyz(&owned, box_dl),
                    &mut written,
                )?;
            }
        }
        if positions.contains(&Export::Vtk)
            && let Some(bed) = table("bed")
        {
            write_beds(bed, scene, dir, &mut written)?;
        }
    }
    let trajectory = exports_of(scenario, "trajectory");
    if !trajectory.is_empty()
        && let Some(t) = table("trajectory")
    {
        write_trajectories(scenario, t, &trajectory, dir, &mut written)?;
    }
    Ok(written)
}

/// Each distinct bed as one `.vtp` in the tables' frame (z = 0 at the bed top).
fn write_beds(
    bed: &Table,
    scene: &crate::scene::Scene,
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), String> {
    let d_l = scene.scales.d_l;
    let ids = bed
        .column_u64("bed")
        .ok_or("export: column `bed` missing")?;
    let (x, y, z) = (
        column(bed, "x_m")?,
        column(bed, "y_m")?,
        column(bed, "z_m")?,
    );
    let d = column(bed, "diameter_m")?;
    let mut beds: Vec<u64> = ids.to_vec();
    beds.dedup();
    for b in beds {
        let rows: Vec<usize> = (0..bed.len()).filter(|&i| ids[i] == b).collect();
        // The bed top of the tables' frame (docs/physics.md §0), as the engine stage has it.
        let top = crate::bed::Bed {
            centres: rows
                .iter()
                .map(|&i| glam::DVec3::new(x[i], y[i], z[i]))
                .collect(),
            diameters: rows.iter().map(|&i| d[i]).collect(),
            box_size: box_size(scene),
        }
        .top();
        let frame = Frame {
            time: 0.0,
            particles: rows
                .iter()
                .map(|&i| Particle {
                    id: i as u64,
                    position: [x[i] / d_l, y[i] / d_l, (z[i] - top) / d_l],
                    radius: 0.5 * d[i] / d_l,
                    state: "bed".into(),
                    velocity: [0.0; 3],
                    contacts: 0,
                })
                .collect(),
        };
        write(
            dir,
            format!("bed-b{b}.vtp"),
            &particles::vtp(&frame),
            written,
        )?;
    }
    Ok(())
}

/// The pair experiment: per point, frames of the fine and the fixed target.
fn write_trajectories(
    scenario: &Scenario,
    t: &Table,
    exports: &[Export],
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), String> {
    let points = t
        .column_u64("point")
        .ok_or("export: column `point` missing")?;
    let time = column(t, "t_s")?;
    let (x, y, z) = (column(t, "x_m")?, column(t, "y_m")?, column(t, "z_m")?);
    let (vx, vy, vz) = (column(t, "vx")?, column(t, "vy")?, column(t, "vz")?);
    let contact = t.column_bool("in_contact").unwrap_or(&[]);
    let mut ids: Vec<u64> = points.to_vec();
    ids.dedup();
    for p in ids {
        let scene = &scenario.points[p as usize];
        let (d_l, t_g, v_g) = (scene.scales.d_l, scene.scales.t_g, scene.scales.v_g);
        let frames: Vec<Frame> = (0..t.len())
            .filter(|&i| points[i] == p)
            .map(|i| {
                let touching = contact.get(i).copied().unwrap_or(false);
                Frame {
                    time: time[i] / t_g,
                    particles: vec![
                        Particle {
                            id: 0,
                            position: [0.0; 3],
                            radius: scene.large.radius() / d_l,
                            state: "bed".into(),
                            velocity: [0.0; 3],
                            contacts: u64::from(touching),
                        },
                        Particle {
                            id: 1,
                            position: [x[i] / d_l, y[i] / d_l, z[i] / d_l],
                            radius: scene.fine.radius() / d_l,
                            state: "moving".into(),
                            velocity: [vx[i] / v_g, vy[i] / v_g, vz[i] / v_g],
                            contacts: u64::from(touching),
                        },
                    ],
                }
            })
            .collect();
        if exports.contains(&Export::Vtk) {
            let mut entries = Vec::new();
            for (k, frame) in frames.iter().enumerate() {
                let file = format!("trajectory-p{p}-{k:05}.vtp");
                write(dir, file.clone(), &particles::vtp(frame), written)?;
                entries.push((frame.time, file));
            }
            write(
                dir,
                format!("trajectory-p{p}.pvd"),
                &particles::pvd(&entries),
                written,
            )?;
        }
        if exports.contains(&Export::Xyz) {
            // A cell large enough to hold the fall; the pair has no periodic box.
            let cell = [4.0, 4.0, 4.0];
            write(
                dir,
                format!("trajectory-p{p}.xyz"),
                &particles::extended_xyz(&frames, cell),
                written,
            )?;
        }
    }
    Ok(())
}
