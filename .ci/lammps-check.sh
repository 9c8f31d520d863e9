#!/usr/bin/env bash
# Cross-check against stock LAMMPS (docs/lammps.md): export the LAMMPS variants of the
# two-particle scenario (tests/lammps/two-particle.scn is scenarios/two-particle.scn with
# constant rolling coefficients, LAMMPS's twisting spring and `integrator = standard`;
# two-particle-jkr.scn and two-particle-hertz.scn are the same with the JKR and Hertz laws),
# run each point's deck in LAMMPS, run the same scenario with percolate, and compare outcome,
# contact time, angles, final position and separation velocity (.ci/lammps-check.py; its
# tolerances are justified there). Then the same for a tiny percolation scene
# (tests/lammps/percolation-tiny.scn: a 4 × 4 × 8 d_l bed, 16 fines, 20 t_g): its deck runs with a
# per-step trace of the first TRACE_STEPS steps, and each fine's first two collisions (step,
# sphere, height) are compared with percolate's `collisions` table. Installs LAMMPS from PyPI
# into a virtual environment; needs the release binary (`cargo build --release`). Fails when
# any point or fine disagrees.
#   usage: .ci/lammps-check.sh [WORK_DIR]   (default: a temporary folder, removed at the end)
#   LAMMPS_CHECK_SCENARIOS="a.scn b.scn" checks other pair scenarios instead;
#   LAMMPS_CHECK_PERCOLATION="c.scn" other percolation scenarios (empty: none).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
percolate="${CARGO_TARGET_DIR:-$root/target}/release/percolate"
scenarios="${LAMMPS_CHECK_SCENARIOS:-tests/lammps/two-particle.scn tests/lammps/two-particle-jkr.scn tests/lammps/two-particle-hertz.scn}"
percolation="${LAMMPS_CHECK_PERCOLATION-tests/lammps/percolation-tiny.scn}"
# The trace covers every fine's first two collisions in the tiny scene (the latest second one is
# at step 7221) and stays below the final window's first snapshot.
TRACE_STEPS=8000
if [ $# -ge 1 ]; then
    work="$1"; mkdir -p "$work"
else
    work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
fi
start=$SECONDS

python3 -m venv "$work/lammps-venv"
"$work/lammps-venv/bin/pip" install --quiet --disable-pip-version-check \
    "lammps[mpi]==2025.7.22.4.0" mpich pyarrow
python="$work/lammps-venv/bin/python"
# The lmp executable ships inside the lammps package; its MPI library is in the venv's lib/.
lmp="$("$python" -c 'import lammps, os; print(os.path.join(os.path.dirname(lammps.__file__), "lmp"))')"
export LD_LIBRARY_PATH="$work/lammps-venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
echo "LAMMPS installed in $((SECONDS - start)) s: $lmp"

# Exports scenario $1 into $work/<name>/decks, runs every deck in LAMMPS (with the further
# arguments), and runs percolate on the same file into $work/<name>/run.
export_and_run() {
    local scenario="$1"; shift
    local name decks deck p
    name="$(basename "$scenario" .scn)"
    echo "== $scenario"
    decks="$work/$name/decks"
    "$percolate" export lammps "$scenario" --out "$decks" --quiet
    for deck in "$decks"/p*.lammps; do
        p="$(basename "$deck" .lammps)"
        (cd "$decks" && "$lmp" -in "$p.lammps" -log "$p.log" -screen none "$@") || {
            echo "LAMMPS failed on $deck; its log:" >&2
            tail -20 "$decks/$p.log" >&2
            exit 1
        }
    done
    "$percolate" run "$scenario" --out "$work/$name/run" --cache "$work/cache" --quiet
}

for scenario in $scenarios; do
    export_and_run "$scenario"
    name="$(basename "$scenario" .scn)"
    "$python" .ci/lammps-check.py "$work/$name/decks" "$work/$name/run"
done
for scenario in $percolation; do
    export_and_run "$scenario" -var trace "$TRACE_STEPS"
    name="$(basename "$scenario" .scn)"
    "$python" .ci/lammps-check.py --percolation "$work/$name/decks" "$work/$name/run"
done
# A bed from a dump LAMMPS writes (docs/language.md): LAMMPS reads the tiny scene's bed data
# file and writes it back with write_dump; percolate runs the same scene on that dump, and
# its bed, fines and collisions tables must equal the generated bed's run, value for value.
tiny="tests/lammps/percolation-tiny.scn"
if [ -f "$work/percolation-tiny/decks/p0-bed.data" ]; then
    echo "== a bed from a LAMMPS dump"
    mkdir -p "$work/dump"
    cat > "$work/dump/dump.in" <<EOF
units           si
atom_style      sphere
boundary        p p f
read_data       $work/percolation-tiny/decks/p0-bed.data
write_dump      all custom $work/dump/bed.lammpstrj id type x y z radius vx vy vz modify format float %.17g
EOF
    "$lmp" -in "$work/dump/dump.in" -log none -screen none
    sed 's/solid_fraction = 0.6/from = "bed.lammpstrj"/' "$tiny" > "$work/dump/dump.scn"
    grep -q 'from = "bed.lammpstrj"' "$work/dump/dump.scn"
    "$percolate" run "$work/dump/dump.scn" --out "$work/dump/run" --cache "$work/cache" --quiet
    "$python" - "$work/percolation-tiny/run" "$work/dump/run" <<'EOF'
import sys
import pyarrow.parquet as pq
generated, dumped = sys.argv[1], sys.argv[2]
for table in ["bed.parquet", "fines.parquet", "collisions.parquet"]:
    a = pq.read_table(f"{generated}/{table}")
    b = pq.read_table(f"{dumped}/{table}")
    if not a.equals(b):
        sys.exit(f"{table}: the run on LAMMPS's dump of the bed differs from the generated bed's")
    print(f"{table}: {a.num_rows} rows, equal")
EOF
    # A moving bed from a dump LAMMPS writes (docs/language.md, "A moving bed from a dump"):
    # LAMMPS translates the same bed rigidly at 1 cm/s along x (`fix move`, so the spheres
    # cross the periodic sides) and dumps it every 10 steps with times, velocities and spins.
    # Released at rest relative to the bed, the fines then see the static bed from a moving
    # frame: with 400 fines each, the fractions trapped, exited and free and the mean
    # collisions per fine of the moving run must agree with the static run's within 4
    # combined SEs (a false alarm once in 16 000 checks per quantity).
    echo "== a moving bed from a LAMMPS dump"
    cat > "$work/dump/moving.in" <<EOF
units           si
atom_style      sphere
boundary        p p f
read_data       $work/percolation-tiny/decks/p0-bed.data
timestep        1e-4
velocity        all set 0.01 0.0 0.0
fix             slide all move linear 0.01 0.0 0.0
dump            frames all custom 10 $work/dump/moving.lammpstrj id type x y z vx vy vz omegax omegay omegaz radius
dump_modify     frames units yes time yes format float %.17g
run             5000
EOF
    "$lmp" -in "$work/dump/moving.in" -log none -screen none
    for bed in bed moving; do
        sed -e "s/solid_fraction = 0.6/from = \"$bed.lammpstrj\"/" -e 's/count      = 16/count      = 400/' \
            "$tiny" > "$work/dump/$bed-400.scn"
        grep -q 'count      = 400' "$work/dump/$bed-400.scn"
        "$percolate" run "$work/dump/$bed-400.scn" --out "$work/dump/$bed-400" --cache "$work/cache" --quiet
    done
    "$python" - "$work/dump/bed-400" "$work/dump/moving-400" <<'EOF'
import math, sys
import pyarrow.parquet as pq
still, moving = (pq.read_table(f"{d}/fines.parquet").to_pydict() for d in sys.argv[1:3])
def fraction(t, state):
    n = len(t["state"])
    p = sum(s == state for s in t["state"]) / n
    return p, max(math.sqrt(p * (1 - p) / n), 1 / n)
def mean(t, column):
    v = t[column]
    m = sum(v) / len(v)
    return m, math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1) / len(v))
bad = []
for what, a, b in [(s, fraction(still, s), fraction(moving, s)) for s in ("trapped", "exited", "free")] + [
    ("collisions per fine", mean(still, "collisions"), mean(moving, "collisions"))
]:
    combined = math.hypot(a[1], b[1])
    print(f"{what}: static {a[0]:.4f} ± {a[1]:.4f}, moving {b[0]:.4f} ± {b[1]:.4f}")
    if abs(a[0] - b[0]) > 4 * combined:
        bad.append(what)
if bad:
    sys.exit(f"the bed LAMMPS translates differs from the static bed in: {', '.join(bad)}")
EOF
fi
echo "LAMMPS cross-check took $((SECONDS - start)) s"
