//! LAMMPS `dump custom` text (the `.lammpstrj` files of `dump … custom` and `write_dump`):
//! reading it as untrusted data, and writing a bed in it.
//!
//! A frame is `ITEM: TIMESTEP`, `ITEM: NUMBER OF ATOMS`, `ITEM: BOX BOUNDS` (orthogonal, or
//! triclinic with its three tilts) and `ITEM: ATOMS` with its column names; the optional
//! `ITEM: UNITS` and `ITEM: TIME` of `dump_modify units/time yes` are read too. Every frame is
//! checked whole, so that a bad frame is named (its index and step) with the file line:
//! truncated rows, a value that is not a finite number, an atom id twice, a frame whose atoms
//! are not the first frame's, steps that do not increase or skip a frame of the dump's own
//! interval (missing frames). Plain text in, plain data out; the file access is
//! [`super::import`]'s.

use glam::DVec3;
use std::fmt::Write as _;

/// One atom of one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Atom {
    pub id: u64,
    /// Centre, in the dump's length unit (scaled coordinates already unscaled).
    pub centre: DVec3,
    /// From the `radius` (doubled) or `diameter` column, if the dump has one.
    pub diameter: Option<f64>,
    /// From `vx vy vz`, if the dump has them.
    pub velocity: Option<DVec3>,
    /// From `omegax omegay omegaz`, if the dump has them.
    pub spin: Option<DVec3>,
    /// 1-based line of its row.
    pub line: usize,
}

/// One frame (snapshot) of a dump.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub step: u64,
    /// 1-based line of its `ITEM: TIMESTEP`.
    pub line: usize,
    /// `ITEM: UNITS` of the frame, if written (`dump_modify units yes`), with the 1-based
    /// line of its value.
    pub units: Option<(String, usize)>,
    /// `ITEM: TIME` of the frame, if written (`dump_modify time yes`), s in `units si`.
    pub time: Option<f64>,
    /// 1-based line of its `ITEM: BOX BOUNDS` (the bounds of x, y, z follow on the next three).
    pub box_line: usize,
    /// Box bounds (for a triclinic box, the bounds LAMMPS writes with the tilts).
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    /// xy, xz, yz (zero for an orthogonal box).
    pub tilt: [f64; 3],
    /// The boundary flags of x, y, z (`pp`, `ff`, `fs`, `sm`, …).
    pub boundary: [String; 3],
    /// Atoms in the dump's row order.
    pub atoms: Vec<Atom>,
}

/// What is wrong, and where: 1-based line and column, and the frame (0-based index, step).
#[derive(Clone, Debug, PartialEq)]
pub struct DumpError {
    pub line: usize,
    pub column: Option<usize>,
    pub frame: Option<(usize, u64)>,
    pub message: String,
}

impl std::fmt::Display for DumpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}", self.line)?;
        if let Some(c) = self.column {
            write!(f, ", column {c}")?;
        }
        if let Some((k, step)) = self.frame {
            write!(f, ", frame {} (step {step})", k + 1)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// The position columns a dump may hold, per family: wrapped, unwrapped, scaled.
const POSITION_FAMILIES: [[&str; 3]; 3] = [["x", "y", "z"], ["xu", "yu", "zu"], ["xs", "ys", "zs"]];

/// Where each quantity sits in a frame's `ITEM: ATOMS` columns.
struct Columns {
    count: usize,
    id: usize,
    position: [usize; 3],
    scaled: bool,
    radius: Option<(usize, f64)>,
    velocity: Option<[usize; 3]>,
    spin: Option<[usize; 3]>,
}

fn columns_of(names: &[&str]) -> Result<Columns, String> {
    let find = |n: &str| names.iter().position(|c| *c == n);
    let id = find("id").ok_or_else(|| {
        format!(
            "the atoms have no `id` column (found: {}); write the dump with \
             `id type x y z radius`",
            names.join(" ")
        )
    })?;
    let mut position = None;
    for (family, wanted) in POSITION_FAMILIES.iter().enumerate() {
        let found: Vec<Option<usize>> = wanted.iter().map(|n| find(n)).collect();
        if found.iter().all(Option::is_some) {
            position = Some((found.iter().map(|p| p.unwrap()).collect::<Vec<_>>(), family));
            break;
        }
    }
    let Some((p, family)) = position else {
        return Err(format!(
            "the atoms have no positions (found: {}): `x y z`, `xu yu zu` or `xs ys zs` is needed",
            names.join(" ")
        ));
    };
    let radius = match (find("radius"), find("diameter")) {
        (Some(_), Some(_)) => {
            return Err("the atoms have both `radius` and `diameter`: give one".into());
        }
        (Some(r), None) => Some((r, 2.0)),
        (None, Some(d)) => Some((d, 1.0)),
        (None, None) => None,
    };
    let triple = |names: [&str; 3]| -> Result<Option<[usize; 3]>, String> {
        let v: Vec<Option<usize>> = names.iter().map(|n| find(n)).collect();
        match v.iter().filter(|c| c.is_some()).count() {
            0 => Ok(None),
            3 => Ok(Some([v[0].unwrap(), v[1].unwrap(), v[2].unwrap()])),
            _ => Err(format!(
                "the atoms have some of `{}`, not all three",
                names.join(" ")
            )),
        }
    };
    let velocity = triple(["vx", "vy", "vz"])?;
    let spin = triple(["omegax", "omegay", "omegaz"])?;
    Ok(Columns {
        count: names.len(),
        id,
        position: [p[0], p[1], p[2]],
        scaled: family == 2,
        radius,
        velocity,
        spin,
    })
}

/// 1-based character column of the `k`-th whitespace-separated word of `line`.
fn word_column(line: &str, k: usize) -> Option<usize> {
    let mut count = 0;
    let mut in_word = false;
    for (chars, c) in line.chars().enumerate() {
        if c.is_whitespace() {
            in_word = false;
        } else if !in_word {
            in_word = true;
            if count == k {
                return Some(chars + 1);
            }
            count += 1;
        }
    }
    None
}

/// The dump's lines, read forwards, blank lines skipped.
struct Lines<'a> {
    lines: Vec<&'a str>,
    /// Index of the next line.
    at: usize,
}

impl<'a> Lines<'a> {
    /// The next line that is not blank, with its 0-based index.
    fn next(&mut self) -> Option<(usize, &'a str)> {
        while self.at < self.lines.len() {
            let k = self.at;
            self.at += 1;
            if !self.lines[k].trim().is_empty() {
                return Some((k, self.lines[k]));
            }
        }
        None
    }
    /// [`next`](Self::next), or the error of a frame that ends before its `what`.
    fn take(
        &mut self,
        what: &str,
        frame: Option<(usize, u64)>,
    ) -> Result<(usize, &'a str), DumpError> {
        self.next().ok_or_else(|| DumpError {
            line: self.lines.len().max(1),
            column: None,
            frame,
            message: format!("the file ends before the frame's {what} (a truncated frame)"),
        })
    }
    /// The next line, which must be the item header `item`: its index and what follows it.
    fn expect(
        &mut self,
        item: &str,
        frame: Option<(usize, u64)>,
    ) -> Result<(usize, &'a str), DumpError> {
        let (j, line) = self.take(&format!("`{item}`"), frame)?;
        line.trim()
            .strip_prefix(item)
            .map(|rest| (j, rest))
            .ok_or_else(|| DumpError {
                line: j + 1,
                column: Some(1),
                frame,
                message: format!("expected `{item}`, found `{}`", line.trim().escape_debug()),
            })
    }
}

fn err(
    line: usize,
    column: Option<usize>,
    frame: Option<(usize, u64)>,
    message: String,
) -> DumpError {
    DumpError {
        line,
        column,
        frame,
        message,
    }
}

/// Reads every frame of `text`, with at most `max_atoms` atoms per frame.
pub fn parse(text: &str, max_atoms: usize) -> Result<Vec<Frame>, DumpError> {
    let mut lines = Lines {
        lines: text.lines().collect(),
        at: 0,
    };
    let mut frames: Vec<Frame> = Vec::new();
    let mut pending_units: Option<(String, usize)> = None;
    let mut pending_time: Option<f64> = None;
    while let Some((k, line)) = lines.next() {
        let item = line.trim();
        let here = frames.len();
        match item {
            "ITEM: UNITS" => {
                let (j, u) = lines.next().ok_or_else(|| {
                    err(k + 1, None, None, "`ITEM: UNITS` without its value".into())
                })?;
                pending_units = Some((u.trim().to_string(), j + 1));
            }
            "ITEM: TIME" => {
                let (j, t) = lines.next().ok_or_else(|| {
                    err(k + 1, None, None, "`ITEM: TIME` without its value".into())
                })?;
                match t.trim().parse::<f64>() {
                    Ok(t) if t.is_finite() => pending_time = Some(t),
                    _ => {
                        return Err(err(
                            j + 1,
                            Some(1),
                            None,
                            "the time is not a finite number".into(),
                        ));
                    }
                }
            }
            "ITEM: TIMESTEP" => {
                let mut frame = parse_frame(&mut lines, k, here, max_atoms)?;
                frame.units = pending_units.take();
                frame.time = pending_time.take();
                frames.push(frame);
            }
            _ => {
                let what = if frames.is_empty() {
                    "a LAMMPS dump starts with `ITEM: TIMESTEP`"
                } else {
                    "expected the next frame's `ITEM: TIMESTEP`"
                };
                return Err(err(
                    k + 1,
                    Some(1),
                    None,
                    format!("`{}`: {what}", item.escape_debug()),
                ));
            }
        }
    }
    if frames.is_empty() {
        return Err(err(
            lines.lines.len().max(1),
            None,
            None,
            "the dump holds no frame (`ITEM: TIMESTEP` … `ITEM: ATOMS`)".into(),
        ));
    }
    check_sequence(&frames)?;
    Ok(frames)
}

/// One frame from its `ITEM: TIMESTEP` line `k`; `lines` is left after its last atom row.
fn parse_frame(
    lines: &mut Lines<'_>,
    k: usize,
    index: usize,
    max_atoms: usize,
) -> Result<Frame, DumpError> {
    let (j, step) = lines.take("step", None)?;
    let step: u64 = step.trim().parse().map_err(|_| {
        err(
            j + 1,
            Some(1),
            Some((index, 0)),
            format!(
                "the step `{}` is not a whole number",
                step.trim().escape_debug()
            ),
        )
    })?;
    let frame_id = Some((index, step));
    lines.expect("ITEM: NUMBER OF ATOMS", frame_id)?;
    let (j, count) = lines.take("atom count", frame_id)?;
    let count: usize = count.trim().parse().map_err(|_| {
        err(
            j + 1,
            Some(1),
            frame_id,
            "the atom count is not a whole number".into(),
        )
    })?;
    if count > max_atoms {
        return Err(err(
            j + 1,
            Some(1),
            frame_id,
            format!("{count} atoms, more than the {max_atoms} a bed may hold"),
        ));
    }
    let (j, flags) = lines.expect("ITEM: BOX BOUNDS", frame_id)?;
    let box_line = j + 1;
    let mut flags: Vec<&str> = flags.split_whitespace().collect();
    let triclinic = flags.first() == Some(&"xy");
    if triclinic {
        if flags.len() < 3 || flags[..3] != ["xy", "xz", "yz"] {
            return Err(err(
                j + 1,
                None,
                frame_id,
                "a triclinic box's bounds are headed `xy xz yz` and the boundary flags".into(),
            ));
        }
        flags.drain(..3);
    }
    let boundary: [String; 3] = match flags.as_slice() {
        [a, b, c] => [a.to_string(), b.to_string(), c.to_string()],
        [] => ["pp".into(), "pp".into(), "pp".into()],
        _ => {
            return Err(err(
                j + 1,
                None,
                frame_id,
                "the box bounds need three boundary flags (e.g. `pp pp ff`)".into(),
            ));
        }
    };
    let mut lo = [0.0; 3];
    let mut hi = [0.0; 3];
    let mut tilt = [0.0; 3];
    for axis in 0..3 {
        let (j, row) = lines.take("box bounds", frame_id)?;
        let words: Vec<&str> = row.split_whitespace().collect();
        let want = if triclinic { 3 } else { 2 };
        if words.len() != want {
            return Err(err(
                j + 1,
                None,
                frame_id,
                format!(
                    "a box-bounds line holds {want} numbers, this one {}",
                    words.len()
                ),
            ));
        }
        let value = |w: usize| -> Result<f64, DumpError> {
            words[w]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    err(
                        j + 1,
                        word_column(row, w),
                        frame_id,
                        format!(
                            "box bound `{}` is not a finite number",
                            words[w].escape_debug()
                        ),
                    )
                })
        };
        lo[axis] = value(0)?;
        hi[axis] = value(1)?;
        if triclinic {
            tilt[axis] = value(2)?;
        }
        if hi[axis] <= lo[axis] {
            return Err(err(
                j + 1,
                None,
                frame_id,
                format!(
                    "the box is empty along {}: hi {} ≤ lo {}",
                    ["x", "y", "z"][axis],
                    hi[axis],
                    lo[axis]
                ),
            ));
        }
    }
    let (j, names) = lines.expect("ITEM: ATOMS", frame_id)?;
    let names: Vec<&str> = names.split_whitespace().collect();
    let columns = columns_of(&names).map_err(|m| err(j + 1, None, frame_id, m))?;
    let mut atoms = Vec::with_capacity(count);
    let mut seen = std::collections::HashMap::with_capacity(count);
    for _ in 0..count {
        let (j, row) = lines.take(
            &format!("atom rows ({} of {count} read)", atoms.len()),
            frame_id,
        )?;
        if row.trim_start().starts_with("ITEM:") {
            return Err(err(
                j + 1,
                Some(1),
                frame_id,
                format!(
                    "the frame declares {count} atoms but holds {} rows (a truncated frame)",
                    atoms.len()
                ),
            ));
        }
        let words: Vec<&str> = row.split_whitespace().collect();
        if words.len() != columns.count {
            return Err(err(
                j + 1,
                None,
                frame_id,
                format!(
                    "{} values, the `ITEM: ATOMS` line names {}",
                    words.len(),
                    columns.count
                ),
            ));
        }
        let number = |c: usize| -> Result<f64, DumpError> {
            let v = words[c].parse::<f64>().map_err(|_| {
                err(
                    j + 1,
                    word_column(row, c),
                    frame_id,
                    format!(
                        "{} = `{}` is not a number",
                        names[c],
                        words[c].escape_debug()
                    ),
                )
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(
                    j + 1,
                    word_column(row, c),
                    frame_id,
                    format!("{} = {v} is not finite", names[c]),
                ))
            }
        };
        let id: u64 = words[columns.id].parse().map_err(|_| {
            err(
                j + 1,
                word_column(row, columns.id),
                frame_id,
                format!(
                    "atom id `{}` is not a whole number",
                    words[columns.id].escape_debug()
                ),
            )
        })?;
        if let Some(first) = seen.insert(id, j + 1) {
            return Err(err(
                j + 1,
                word_column(row, columns.id),
                frame_id,
                format!("atom id {id} appears twice in the frame (first on line {first})"),
            ));
        }
        let mut centre = [0.0; 3];
        for axis in 0..3 {
            let v = number(columns.position[axis])?;
            centre[axis] = if columns.scaled {
                lo[axis] + v * (hi[axis] - lo[axis])
            } else {
                v
            };
        }
        let diameter = match columns.radius {
            Some((c, factor)) => {
                let d = factor * number(c)?;
                if d <= 0.0 {
                    return Err(err(
                        j + 1,
                        word_column(row, c),
                        frame_id,
                        format!("atom {id}: {} must be positive", names[c]),
                    ));
                }
                Some(d)
            }
            None => None,
        };
        let velocity = match columns.velocity {
            Some([a, b, c]) => Some(DVec3::new(number(a)?, number(b)?, number(c)?)),
            None => None,
        };
        let spin = match columns.spin {
            Some([a, b, c]) => Some(DVec3::new(number(a)?, number(b)?, number(c)?)),
            None => None,
        };
        atoms.push(Atom {
            id,
            centre: DVec3::from_array(centre),
            diameter,
            velocity,
            spin,
            line: j + 1,
        });
    }
    Ok(Frame {
        step,
        line: k + 1,
        units: None,
        time: None,
        box_line,
        lo,
        hi,
        tilt,
        boundary,
        atoms,
    })
}

/// The frames together: the same atoms in each (ids), steps increasing at one interval.
fn check_sequence(frames: &[Frame]) -> Result<(), DumpError> {
    let first = &frames[0];
    let mut ids: Vec<u64> = first.atoms.iter().map(|a| a.id).collect();
    ids.sort_unstable();
    let interval = frames.get(1).map(|f| f.step.wrapping_sub(first.step));
    for (k, frame) in frames.iter().enumerate().skip(1) {
        let here = Some((k, frame.step));
        let before = &frames[k - 1];
        if frame.step <= before.step {
            return Err(DumpError {
                line: frame.line,
                column: None,
                frame: here,
                message: format!(
                    "step {} does not follow step {} of the frame before",
                    frame.step, before.step
                ),
            });
        }
        let gap = frame.step - before.step;
        if Some(gap) != interval {
            let interval = interval.unwrap_or(gap);
            return Err(DumpError {
                line: frame.line,
                column: None,
                frame: here,
                message: format!(
                    "step {} comes {gap} steps after step {}, the dump's interval is {interval} \
                     (frames 1–2): {} frame(s) are missing or the interval changed",
                    frame.step,
                    before.step,
                    if interval > 0 && gap.is_multiple_of(interval) {
                        (gap / interval - 1).to_string()
                    } else {
                        "some".to_string()
                    }
                ),
            });
        }
        let mut these: Vec<u64> = frame.atoms.iter().map(|a| a.id).collect();
        these.sort_unstable();
        if these != ids {
            let missing = ids.iter().find(|i| these.binary_search(i).is_err());
            let extra = these.iter().find(|i| ids.binary_search(i).is_err());
            let what = match (missing, extra) {
                (Some(m), _) => format!("atom {m} of the first frame is missing"),
                (None, Some(e)) => format!("atom {e} is not in the first frame"),
                _ => "its atoms differ from the first frame's".to_string(),
            };
            return Err(DumpError {
                line: frame.line,
                column: None,
                frame: here,
                message: format!(
                    "{} atoms where the first frame has {}: {what}",
                    these.len(),
                    ids.len()
                ),
            });
        }
    }
    Ok(())
}

/// Whether `text` is a LAMMPS dump: its first non-blank line is an `ITEM:` header.
pub fn looks_like_dump(text: &str) -> bool {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .is_some_and(|l| l.starts_with("ITEM:"))
}

/// A moving bed as a multi-frame dump, the form [`super::import`] reads back (and LAMMPS
/// writes with `dump … custom N file id type x y z vx vy vz omegax omegay omegaz radius`
/// and `dump_modify … units yes time yes format float %.17g`): frame k at step
/// `k × steps_per_frame` and time `k × interval`, centres wrapped into the periodic x, y
/// box, one fixed box whose z bounds hold every frame.
pub fn to_dump_trajectory(t: &super::trajectory::Trajectory, steps_per_frame: u64) -> String {
    let (mut bottom, mut top) = (f64::INFINITY, f64::NEG_INFINITY);
    for f in &t.frames {
        for (c, d) in f.positions.iter().zip(&t.diameters) {
            bottom = bottom.min(c.z - 0.5 * d);
            top = top.max(c.z + 0.5 * d);
        }
    }
    let [lx, ly, _] = t.box_size;
    let mut out = String::new();
    for (k, f) in t.frames.iter().enumerate() {
        let _ = writeln!(out, "ITEM: UNITS\nsi");
        let _ = writeln!(out, "ITEM: TIME\n{}", k as f64 * t.interval);
        let _ = writeln!(out, "ITEM: TIMESTEP\n{}", k as u64 * steps_per_frame);
        let _ = writeln!(out, "ITEM: NUMBER OF ATOMS\n{}", t.diameters.len());
        let _ = writeln!(out, "ITEM: BOX BOUNDS pp pp ff");
        let _ = writeln!(out, "0 {lx}\n0 {ly}\n{bottom} {top}");
        let _ = writeln!(
            out,
            "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius"
        );
        for (i, ((c, v), w)) in f
            .positions
            .iter()
            .zip(&f.velocities)
            .zip(&f.spins)
            .enumerate()
        {
            let x = super::cells::wrap_coordinate(c.x, lx);
            let y = super::cells::wrap_coordinate(c.y, ly);
            let _ = writeln!(
                out,
                "{} 1 {x} {y} {} {} {} {} {} {} {} {}",
                i + 1,
                c.z,
                v.x,
                v.y,
                v.z,
                w.x,
                w.y,
                w.z,
                0.5 * t.diameters[i]
            );
        }
    }
    out
}

/// `bed` as a one-frame dump at `step` (columns `id type x y z radius`, SI units, shortest
/// round-trip numbers, atoms in bed order from id 1; the box periodic in x and y, its z
/// bounds the bed's lowest and highest sphere surfaces): what `bed { from = … }` reads back
/// as the same bed, bit for bit.
pub fn to_dump(bed: &super::Bed, step: u64) -> String {
    let (mut bottom, mut top) = (f64::INFINITY, f64::NEG_INFINITY);
    for (c, d) in bed.centres.iter().zip(&bed.diameters) {
        bottom = bottom.min(c.z - 0.5 * d);
        top = top.max(c.z + 0.5 * d);
    }
    if bed.centres.is_empty() {
        (bottom, top) = (0.0, bed.box_size[2]);
    }
    let mut out = String::new();
    let _ = writeln!(out, "ITEM: UNITS\nsi");
    let _ = writeln!(out, "ITEM: TIMESTEP\n{step}");
    let _ = writeln!(out, "ITEM: NUMBER OF ATOMS\n{}", bed.centres.len());
    let _ = writeln!(out, "ITEM: BOX BOUNDS pp pp ff");
    let _ = writeln!(out, "0 {}", bed.box_size[0]);
    let _ = writeln!(out, "0 {}", bed.box_size[1]);
    let _ = writeln!(out, "{bottom} {top}");
    let _ = writeln!(out, "ITEM: ATOMS id type x y z radius");
    for (k, (c, d)) in bed.centres.iter().zip(&bed.diameters).enumerate() {
        let _ = writeln!(out, "{} 1 {} {} {} {}", k + 1, c.x, c.y, c.z, 0.5 * d);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const FRAME: &str = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n\
                         0 1\n0 1\n-1 1\nITEM: ATOMS id type x y z radius vx vy vz\n\
                         2 1 0.5 0.5 0.5 0.1 0 0 0\n1 1 0.25 0.25 0.25 0.1 1 2 3\n";

    fn frames(n: usize, interval: u64) -> String {
        (0..n)
            .map(|k| FRAME.replace("TIMESTEP\n0", &format!("TIMESTEP\n{}", k as u64 * interval)))
            .collect()
    }

    #[test]
    fn one_frame_reads_whole() {
        let f = parse(FRAME, 10).unwrap();
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].boundary, ["pp", "pp", "ff"].map(String::from));
        assert_eq!(f[0].atoms[1].id, 1);
        assert_eq!(f[0].atoms[1].diameter, Some(0.2));
        assert_eq!(f[0].atoms[1].velocity, Some(DVec3::new(1.0, 2.0, 3.0)));
        assert_eq!(f[0].atoms[1].line, 11);
    }

    #[test]
    fn a_missing_frame_is_named() {
        let mut text = frames(4, 100);
        text = text.replace("TIMESTEP\n300", "TIMESTEP\n400");
        let e = parse(&text, 10).unwrap_err();
        assert_eq!(e.frame, Some((3, 400)), "{e}");
        assert!(e.message.contains("1 frame(s) are missing"), "{e}");
    }

    #[test]
    fn nan_names_its_frame_line_and_column() {
        let text = frames(3, 10);
        // The second frame's atom 1: z.
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        lines[10 + 11] = "1 1 0.25 0.25 nan 0.1 1 2 3".into();
        let e = parse(&lines.join("\n"), 10).unwrap_err();
        assert_eq!(
            (e.line, e.column, e.frame),
            (22, Some(15), Some((1, 10))),
            "{e}"
        );
        assert!(e.message.contains("z = NaN is not finite"), "{e}");
    }

    #[test]
    fn a_truncated_frame_is_named() {
        let text = frames(2, 10);
        let cut = &text[..text.len() - 20];
        let e = parse(cut, 10).unwrap_err();
        assert_eq!(e.frame, Some((1, 10)), "{e}");
        let e = parse(&text.replacen("ATOMS\n2\n", "ATOMS\n3\n", 1), 10).unwrap_err();
        assert!(
            e.message.contains("declares 3 atoms but holds 2 rows"),
            "{e}"
        );
    }

    #[test]
    fn a_frame_without_an_atom_is_named() {
        let text = frames(2, 10);
        let second = text.rfind("1 1 0.25").unwrap();
        let text = format!("{}3{}", &text[..second], &text[second + 1..]);
        let e = parse(&text, 10).unwrap_err();
        assert!(
            e.message.contains("atom 1 of the first frame is missing"),
            "{e}"
        );
    }

    #[test]
    fn scaled_coordinates_are_unscaled() {
        let text = FRAME
            .replace("id type x y z", "id type xs ys zs")
            .replace("1 1 0.25 0.25 0.25", "1 1 0.25 0.25 0.75");
        let f = parse(&text, 10).unwrap();
        assert_eq!(f[0].atoms[1].centre, DVec3::new(0.25, 0.25, 0.5));
    }
}
