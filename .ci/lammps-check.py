"""Compare `percolate run` with stock LAMMPS on the decks `percolate export lammps` wrote.

    python lammps-check.py DECKS RUN                  (a pair scenario)
    python lammps-check.py --percolation DECKS RUN    (a percolation scenario, below)

DECKS holds pN.json and the pN-trajectory.txt LAMMPS wrote (one row per step); RUN is the
output folder of `percolate run` on the same scenario (pair_outcomes.parquet,
trajectory.parquet). Each point's LAMMPS trajectory is classified with the rules of
docs/physics.md §14.6 (the numbers come from pN.json) and compared with percolate's outcome
and numbers. Exit status 1 when any point disagrees beyond the tolerances below.
"""

import json
import math
import sys
from pathlib import Path

import pyarrow.parquet as pq

# Tolerances. The deck integrates the same forces with the same scheme (velocity Verlet in the
# order of fix nve/sphere, docs/physics.md §7.1) at the same dt from the same start, so the two
# trajectories differ only by floating-point rounding: LAMMPS sums the forces in another order
# (the dashpot is a second pair style, gravity a fix) with other formulas, about 1e-16 relative
# per step. Over the longest contact here (18,000 steps) that grows to ~1e-12 if it adds up
# linearly (measured: at most 1.3e-12 degree and 9e-14 d_f). The tolerances leave a factor of
# ~1000 above that for rounding and stay far below any difference in the physics (a 1 % change
# of e_n changes the rebound speed by ~1e-2 of itself; a different dashpot exponent, stiffness
# or cap moves the sliding fine by far more than 1e-9 d_f):
#   * contact times and the end of the run are counted in whole steps: they may differ by one
#     step (the same event falling on either side of a step boundary by a rounding error);
STEP_SLACK = 1
#   * velocities at the separation, relative to the impact speed, and final positions, in d_f;
REL_VELOCITY = 1e-9
REL_POSITION = 1e-9
#   * angles (swept, at rest), degrees: 1e-9 d_f of arc on R_f + R_l is 1.4e-8 degree.
ANGLE_DEG = 1e-7


def read_lammps(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            v = line.split()
            rows.append((int(v[0]), [float(x) for x in v[2:5]], [float(x) for x in v[5:8]]))
    return rows


def norm(a):
    return math.sqrt(sum(x * x for x in a))


def angle_deg(a, b):
    c = sum(x * y for x, y in zip(a, b)) / (norm(a) * norm(b))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def classify(rows, meta):
    """The §14.6 outcome of a per-step trajectory, with percolate's stopping rules (at rest
    after a window t_g within 0.01 d_f of an anchor; or separated, below the target's centre
    and falling). The spring-below-cap part of the rest test is not visible in the trajectory
    and is left out."""
    dt, reach, sep = meta["dt_s"], meta["reach_m"], meta["separation_m"]
    rest_radius = meta["rest_radius_df"] * meta["d_f_m"]
    window = meta["t_g_s"]
    touching = False
    first_normal = None
    contact_start = 0
    last_contact = None
    separation = None  # (step, velocity) of the last separation
    anchor, anchor_step = rows[0][1], rows[0][0]
    end = rows[-1]
    at_rest = False
    for step, x, v in rows[1:]:
        r = norm(x)
        was = touching
        touching = r < reach if not was else r < sep
        if touching and not was:
            contact_start = step
            if first_normal is None:
                first_normal = [c / r for c in x]
        if was and not touching:
            last_contact = step - contact_start
            separation = (step, v, [c / r for c in x])
        if not touching or norm([a - b for a, b in zip(x, anchor)]) > rest_radius:
            anchor, anchor_step = x, step
        if touching and (step - anchor_step) * dt >= window:
            end, at_rest = (step, x, v), True
            break
        if not touching and first_normal is not None and x[2] < 0 and v[2] < 0:
            end = (step, x, v)
            break
    step, x, v = end
    in_contact = touching
    end_normal = [c / norm(x) for c in x] if in_contact else separation[2]
    slide = angle_deg(first_normal, end_normal)
    contact_steps = step - contact_start if in_contact else last_contact
    if in_contact:
        outcome = "stick" if slide < meta["stick_angle_deg"] else "slide_trap"
    elif contact_steps * dt >= meta["slide_contact_tc"] * meta["t_c_s"]:
        outcome = "slide_detach"
    else:
        outcome = "rebound"
    rest = angle_deg(x, [0, 0, 1]) if at_rest else None
    return {
        "outcome": outcome,
        "contact_steps": contact_steps,
        "slide_angle_deg": slide,
        "rest_angle_deg": rest,
        "end_step": step,
        "separation": separation,
    }


def verdict(check, failures, success):
    """Prints the failures (exit status 1) or the success (0)."""
    if failures:
        print(f"\n{check} FAILED:")
        for f in failures:
            print("  " + f)
        return 1
    print(f"\n{check}: {success}.")
    return 0


def main(decks, run):
    decks, run = Path(decks), Path(run)
    outcomes = {
        r["point"]: r
        for r in pq.read_table(run / "pair_outcomes.parquet").to_pylist()
        if r["geometry"] == "scenario"
    }
    trajectory = {}
    for r in pq.read_table(run / "trajectory.parquet").to_pylist():
        trajectory.setdefault(r["point"], []).append(r)
    failures = []
    print(f"{'point':>5} {'quantity':<24} {'percolate':>24} {'LAMMPS':>24} {'difference':>12}")
    for meta_path in sorted(decks.glob("p*.json"), key=lambda p: int(p.stem[1:])):
        meta = json.loads(meta_path.read_text())
        p, dt = meta["point"], meta["dt_s"]
        rows = read_lammps(decks / f"p{p}-trajectory.txt")
        lmp = classify(rows, meta)
        ours = outcomes[p]
        traj = trajectory[p]
        by_step = {round(r["t_s"] / dt): r for r in traj}
        lmp_rows = {s: (x, v) for s, x, v in rows}

        def report(name, a, b, diff, ok):
            flag = "" if ok else "   <-- beyond tolerance"
            print(f"{p:>5} {name:<24} {a!s:>24} {b!s:>24} {diff:>12.3e}{flag}")
            if not ok:
                failures.append(f"point {p}: {name}: percolate {a}, LAMMPS {b}")

        same = ours["outcome"] == lmp["outcome"]
        print(f"{p:>5} {'outcome':<24} {ours['outcome']:>24} {lmp['outcome']:>24} {'':>12}"
              + ("" if same else "   <-- differs"))
        if not same:
            failures.append(f"point {p}: outcome: percolate {ours['outcome']}, LAMMPS {lmp['outcome']}")
        ours_steps = round(ours["contact_time_s"] / dt)
        report("contact time (steps)", ours_steps, lmp["contact_steps"],
               abs(ours_steps - lmp["contact_steps"]), abs(ours_steps - lmp["contact_steps"]) <= STEP_SLACK)
        d = abs(ours["slide_angle_deg"] - lmp["slide_angle_deg"])
        report("swept angle (deg)", f"{ours['slide_angle_deg']:.9f}", f"{lmp['slide_angle_deg']:.9f}", d, d <= ANGLE_DEG)
        if ours["rest_angle_deg"] is not None or lmp["rest_angle_deg"] is not None:
            ok = ours["rest_angle_deg"] is not None and lmp["rest_angle_deg"] is not None
            d = abs(ours["rest_angle_deg"] - lmp["rest_angle_deg"]) if ok else float("inf")
            report("rest angle (deg)", ours["rest_angle_deg"], lmp["rest_angle_deg"], d, ok and d <= ANGLE_DEG)
        end_step = round(traj[-1]["t_s"] / dt)
        report("end of run (step)", end_step, lmp["end_step"], abs(end_step - lmp["end_step"]),
               abs(end_step - lmp["end_step"]) <= STEP_SLACK)
        # Final position: both codes at percolate's last step.
        if end_step in lmp_rows:
            x = lmp_rows[end_step][0]
            last = traj[-1]
            d = norm([last["x_m"] - x[0], last["y_m"] - x[1], last["z_m"] - x[2]]) / meta["d_f_m"]
            report("final position (d_f)", f"{last['x_m']:.9e},{last['z_m']:.9e}", f"{x[0]:.9e},{x[2]:.9e}", d, d <= REL_POSITION)
        else:
            report("final position (d_f)", "step %d" % end_step, "missing", float("inf"), False)
        # Velocity at the last separation (the rebound or detachment velocity).
        if lmp["separation"] is not None and not (lmp["outcome"] in ("stick", "slide_trap")):
            s, v, _ = lmp["separation"]
            r = by_step.get(s)
            if r is None:
                report("separation velocity", "no row at step %d" % s, "", float("inf"), False)
            else:
                d = norm([r["vx"] - v[0], r["vy"] - v[1], r["vz"] - v[2]]) / ours["impact_speed_ms"]
                report("separation velocity (m/s)", f"{r['vx']:.9f},{r['vz']:.9f}", f"{v[0]:.9f},{v[2]:.9f}", d, d <= REL_VELOCITY)
    return verdict("LAMMPS cross-check", failures, "every point agrees within the tolerances")


# Percolation (`--percolation`). The deck was run with `-var trace N`: pN-trace.txt holds every
# fine at every step up to N (id, unwrapped centre, velocity, bed contacts). A collision is a
# step at which a fine goes from no bed contact to at least one (docs/physics.md §11.3); its
# sphere is the bed sphere the fine overlaps there (from pN-bed.data, periodic in x and y), its
# height the centre's z. percolate's collisions.parquet holds the same events. The two codes
# start from the same positions and integrate the same forces with the same scheme, so each
# fine's first collisions agree to rounding; the contact's stiff forces amplify the rounding,
# and chaos takes over after a few collisions. Measured on tests/lammps/percolation-tiny.scn:
# the first collision's height differs by at most 4.4e-14 d_l (free fall only), the second by
# at most 6.5e-10 d_l (after one contact), the third by up to 4e-7 d_l and later ones by up to
# 0.4 d_l (another sphere, other steps). The check compares each fine's first
# PERCOLATION_EVENTS collisions inside the trace:
#   * the step, within STEP_SLACK (an event on either side of a step boundary by rounding);
#   * the sphere: the one percolate names must be among those the fine overlaps in LAMMPS;
#   * the height, within EVENT_Z_DL: 150 times the largest difference measured at the second
#     collision, and far below what any change of the contact moves it (a 1 % larger dashpot
#     moves the second collision of every one of the 16 fines, by 8.9e-6 to 1.0e-3 d_l and by
#     up to 12 steps; docs/lammps.md).
PERCOLATION_EVENTS = 2
EVENT_Z_DL = 1e-7


def read_dump(path):
    """{step: {id: [values…]}} of a LAMMPS `dump custom` file."""
    snaps, lines = {}, iter(open(path))
    count = 0
    for line in lines:
        if line.startswith("ITEM: TIMESTEP"):
            step = int(next(lines))
            snaps[step] = {}
        elif line.startswith("ITEM: NUMBER OF ATOMS"):
            count = int(next(lines))
        elif line.startswith("ITEM: ATOMS"):
            for _ in range(count):
                v = next(lines).split()
                snaps[step][int(v[0])] = [float(x) for x in v[1:]]
    return snaps


def read_bed(path):
    """{index: (x, y, z, d)} of the deck's bed data file (index = LAMMPS id − 1)."""
    bed = {}
    body = open(path).read().split("Atoms # sphere", 1)[1]
    for line in body.splitlines():
        v = line.split()
        if len(v) == 7:
            bed[int(v[0]) - 1] = (float(v[4]), float(v[5]), float(v[6]), float(v[2]))
    return bed


def overlapped(bed, box, r_f, p):
    """Indices of the bed spheres the fine at p overlaps (minimum image in x and y)."""
    out = []
    for i, (x, y, z, d) in bed.items():
        dx = (p[0] - x + box[0] / 2) % box[0] - box[0] / 2
        dy = (p[1] - y + box[1] / 2) % box[1] - box[1] / 2
        if math.sqrt(dx * dx + dy * dy + (p[2] - z) ** 2) < d / 2 + r_f:
            out.append(i)
    return out


def percolation(decks, run):
    decks, run = Path(decks), Path(run)
    failures = []
    events = {}
    for r in pq.read_table(run / "collisions.parquet").to_pylist():
        events.setdefault((r["point"], r["fine"]), []).append(r)
    for meta_path in sorted(decks.glob("p*.json"), key=lambda p: int(p.stem[1:])):
        meta = json.loads(meta_path.read_text())
        p, dt, d_l, top = meta["point"], meta["dt_s"], meta["d_l_m"], meta["bed_top_m"]
        bed = read_bed(decks / f"p{p}-bed.data")
        trace = read_dump(decks / f"p{p}-trace.txt")
        steps = sorted(trace)
        print(f"point {p}: {meta['fines']} fines, trace of {steps[-1]} steps")
        print(f"{'fine':>5} {'event':>5} {'step (percolate, LAMMPS)':>26} {'sphere':>14} {'z difference (d_l)':>20}")
        worst = 0.0
        for fine in range(meta["fines"]):
            atom = meta["fine_id_offset"] + fine
            lammps, before = [], 0
            for s in steps:
                row = trace[s].get(atom)
                if row is None:
                    break
                if s > 0 and row[6] >= 1 and before == 0:
                    lammps.append((s, row))
                before = row[6]
            ours = [e for e in events.get((p, fine), []) if round(e["t_s"] / dt) <= steps[-1]]
            if not ours or not lammps:
                failures.append(f"point {p} fine {fine}: no collision inside the trace "
                                f"(percolate {len(ours)}, LAMMPS {len(lammps)})")
                continue
            for k, (e, (s, row)) in enumerate(zip(ours[:PERCOLATION_EVENTS], lammps)):
                step = round(e["t_s"] / dt)
                spheres = overlapped(bed, meta["box_m"], meta["d_f_m"] / 2, row[:3])
                dz = abs(e["z_dl"] - (row[2] - top) / d_l)
                worst = max(worst, dz) if k > 0 else worst
                ok = abs(step - s) <= STEP_SLACK and e["bed_sphere"] in spheres and dz <= EVENT_Z_DL
                flag = "" if ok else "   <-- beyond tolerance"
                where = f"{e['bed_sphere']}, {spheres}"
                when = f"{step}, {s}"
                print(f"{fine:>5} {k + 1:>5} {when:>26} {where:>14} {dz:>20.3e}{flag}")
                if not ok:
                    failures.append(f"point {p} fine {fine} collision {k + 1}: percolate step {step} "
                                    f"sphere {e['bed_sphere']} z {e['z_dl']:.12f}; LAMMPS step {s} "
                                    f"spheres {spheres} z {(row[2] - top) / d_l:.12f}")
        # The outcomes after chaos: reported, compared statistically at the anchor points.
        final = read_dump(decks / f"p{p}-final.txt")
        start, end = final[meta["window_start_step"]], final[meta["steps"]]
        states = {"trapped": 0, "exited": 0, "free": 0}
        for fine in range(meta["fines"]):
            atom = meta["fine_id_offset"] + fine
            row, before = end.get(atom), start.get(atom)
            if row is None or row[2] < meta["bed_bottom_m"]:
                states["exited"] += 1
            elif (before is not None and before[6] >= 1 and row[6] >= 1
                  and math.dist(row[:3], before[:3]) <= meta["rest_radius_m"]):
                states["trapped"] += 1
            else:
                states["free"] += 1
        ours = {"trapped": 0, "exited": 0, "free": 0}
        for r in pq.read_table(run / "fines.parquet").to_pylist():
            if r["point"] == p:
                ours[r["state"]] += 1
        print(f"largest height difference after the first collision: {worst:.3e} d_l")
        print(f"outcomes at until (after chaos; not compared fine by fine): percolate {ours}, LAMMPS {states}")
    return verdict("LAMMPS percolation cross-check", failures,
                   "every fine's first collisions agree within the tolerances")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--percolation"]:
        sys.exit(percolation(*sys.argv[2:]))
    sys.exit(main(*sys.argv[1:]))
