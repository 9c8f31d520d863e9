#!/usr/bin/env bash
# Reproduces tests/lammps/anchors/results.json (docs/lammps.md, "λ at the study's anchor
# points"): exports tests/lammps/anchors/lammps-anchors.scn, runs each point's deck in stock
# LAMMPS (one MPI rank, niced), runs percolate on the same file, and reads both into λ with
# percolate's censored maximum likelihood (examples/lammps_lambda.rs).
#   usage: tests/lammps/anchors/run.sh WORK_DIR [lammps|percolate|results|all]   (default all)
# Needs the release binary and the example (`cargo build --release --example lammps_lambda`).
# LAMMPS is installed from PyPI into WORK_DIR/lammps-venv (or $LAMMPS_VENV) if absent. A point
# whose deck is unchanged and whose run finished is not run again.
set -euo pipefail
cd "$(dirname "$0")/../../.."
root="$PWD"
bin="${CARGO_TARGET_DIR:-$root/target}/release"
scenario=tests/lammps/anchors/lammps-anchors.scn
work="${1:?usage: run.sh WORK_DIR [lammps|percolate|results|all]}"
stage="${2:-all}"
mkdir -p "$work"
work="$(cd "$work" && pwd)"

if [ "$stage" = lammps ] || [ "$stage" = all ]; then
    venv="${LAMMPS_VENV:-$work/lammps-venv}"
    if [ ! -x "$venv/bin/python" ]; then
        python3 -m venv "$venv"
        "$venv/bin/pip" install --quiet --disable-pip-version-check "lammps[mpi]==2025.7.22.4.0" mpich
    fi
    lmp="$("$venv/bin/python" -c 'import lammps, os; print(os.path.join(os.path.dirname(lammps.__file__), "lmp"))')"
    export LD_LIBRARY_PATH="$venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    rm -rf "$work/export"
    "$bin/percolate" export lammps "$scenario" --out "$work/export" --quiet
    for deck in "$work"/export/p*.lammps; do
        p="$(basename "$deck" .lammps)"
        run="$work/runs/$p"
        if [ -f "$run/done" ] && cmp -s "$deck" "$run/$p.lammps" \
            && cmp -s "$work/export/$p-bed.data" "$run/$p-bed.data"; then
            echo "$p: unchanged and finished"
            continue
        fi
        rm -rf "$run"; mkdir -p "$run"
        cp "$work/export/$p.lammps" "$work/export/$p.json" "$work/export/$p-bed.data" "$run/"
        echo "$p: LAMMPS from $(date -u +%H:%M:%S)"
        # CPU seconds (user + system) of the LAMMPS process into cpu_seconds.
        TIMEFORMAT='%U %S'
        { time (cd "$run" && nice -n 10 "$lmp" -in "$p.lammps" -log "$p.log" -screen none) ; } 2> "$run/time.txt"
        tail -1 "$run/time.txt" | awk '{print $1 + $2}' > "$run/cpu_seconds"
        touch "$run/done"
        echo "$p: $(grep 'Loop time' "$run/$p.log" | tail -1)"
    done
fi
if [ "$stage" = percolate ] || [ "$stage" = all ]; then
    "$bin/percolate" run "$scenario" --out "$work/percolate" --cache "$work/cache" --quiet
fi
if [ "$stage" = results ] || [ "$stage" = all ]; then
    "$bin/examples/lammps_lambda" "$work/runs" "$work/percolate" > tests/lammps/anchors/results.json
    echo "wrote tests/lammps/anchors/results.json"
fi
