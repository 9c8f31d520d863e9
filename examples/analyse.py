#!/usr/bin/env python3
"""Read percolate's Parquet tables elsewhere: polars, pandas and DuckDB.

    percolate run examples/small-sweep.scn --out /tmp/small-sweep
    python3 examples/analyse.py /tmp/small-sweep

Needs `pip install polars pandas pyarrow duckdb matplotlib`. For the output folder of a
percolation run (declaring `trap_depth`, as examples/small-sweep.scn does) it

1. checks with polars that `summary.parquet` and `fines.parquet` hold the columns the
   docs/outputs.md documents, with the documented kinds;
2. recomputes, from `fines.parquet` alone, the trapped/exited/free counts and the censored
   maximum-likelihood estimate d_l/λ = n/S of every point, and compares them with
   `summary.parquet` (docs/outputs.md "Tables", `trap_depth`);
3. redraws the trap-height PDF of the first point with pandas and matplotlib, from
   `trap_depth.parquet`, next to a histogram of the trapped fines' heights from
   `fines.parquet` (written to `analyse_trap_depth.png` in the folder);
4. runs one DuckDB SQL query over the tables of the sweep: per point, the trapped share
   and the mean number of collisions of a fine, joined with the swept values.

Exits with status 1 (and says what differs) when a check fails, so CI proves the
documented column names.
"""

import math
import sys
from pathlib import Path

import duckdb
import matplotlib

matplotlib.use("Agg")  # no display in CI
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import polars as pl  # noqa: E402

# Columns docs/outputs.md documents (a percolation run with trap_depth, collisions and
# contact_fraction); the kinds are "int" (any integer: the counts are UInt64), "float", "str".
SUMMARY_COLUMNS = {
    "point": "int",
    "bed_spheres": "int",
    "bed_solid_fraction_interior": "float",
    "bed_max_overlap_d": "float",
    "bed_mean_contacts": "float",
    "bed_height_dl": "float",
    "contact_steps": "int",
    "free_flight_jumps": "int",
    "steps_skipped": "int",
    "lambda_dl": "float",
    "inv_lambda": "float",
    "inv_lambda_err": "float",
    "lambda_truncated_dl": "float",
    "trapped": "int",
    "exited": "int",
    "free": "int",
    "trapped_below": "int",
    "wall_s": "float",
}
OPTIONAL_SUMMARY_COLUMNS = {
    "k_dl": "float",
    "k_dl_debounced": "float",
    "single_contact_fraction": "float",
}
FINES_COLUMNS = {
    "point": "int",
    "fine": "int",
    "x_dl": "float",
    "y_dl": "float",
    "z_dl": "float",
    "state": "str",
    "t_end_s": "float",
    "collisions": "int",
    "contacts_at_end": "int",
    "z_release_dl": "float",
}
TRAP_DEPTH_COLUMNS = {"point": "int", "z_dl": "float", "pdf": "float", "fit": "float"}

# z0 of examples/small-sweep.scn and of the reference scenarios (`below = -2 d_l`).
Z0_DL = -2.0

failures: list[str] = []


def check(condition: bool, message: str) -> None:
    if not condition:
        failures.append(message)
        print(f"FAIL: {message}")


def kind_ok(dtype: pl.DataType, kind: str) -> bool:
    if kind == "int":
        return dtype.is_integer()
    if kind == "float":
        return dtype.is_float()
    if kind == "number":
        return dtype.is_numeric()
    if kind == "str":
        return dtype == pl.String
    raise ValueError(kind)


def check_columns(name: str, frame: pl.DataFrame, columns: dict, required: bool = True):
    for column, kind in columns.items():
        if column not in frame.schema:
            if required:
                check(False, f"{name}: documented column `{column}` is missing")
            continue
        dtype = frame.schema[column]
        check(kind_ok(dtype, kind), f"{name}: `{column}` is {dtype}, documented as {kind}")


def value(x) -> float:
    """A summary value as float; a null (no estimate) as NaN."""
    return math.nan if x is None else float(x)


def close(a: float, b: float, rel: float = 1e-9) -> bool:
    """Equal to rounding, or both without a value (NaN, null or ±inf)."""
    if not math.isfinite(a) or not math.isfinite(b):
        return not math.isfinite(a) and not math.isfinite(b)
    return abs(a - b) <= rel * max(abs(a), abs(b), 1e-300)


def main(out: Path) -> int:
    # 1. polars: the documented columns.
    summary = pl.read_parquet(out / "summary.parquet")
    fines = pl.read_parquet(out / "fines.parquet")
    trap_depth = pl.read_parquet(out / "trap_depth.parquet")
    check_columns("summary.parquet", summary, SUMMARY_COLUMNS)
    check_columns("summary.parquet", summary, OPTIONAL_SUMMARY_COLUMNS, required=False)
    check_columns("fines.parquet", fines, FINES_COLUMNS)
    check_columns("trap_depth.parquet", trap_depth, TRAP_DEPTH_COLUMNS)
    states = set(fines["state"].unique().to_list())
    check(states <= {"trapped", "exited", "free"}, f"fines.parquet: states {states}")
    print(f"polars: {summary.height} points, {fines.height} fines")

    # 2. polars: the counts and d_l/λ of every point, recomputed from the fines alone.
    for row in summary.iter_rows(named=True):
        point = row["point"]
        mine = fines.filter(pl.col("point") == point)
        counts = {s: mine.filter(pl.col("state") == s).height for s in ("trapped", "exited", "free")}
        for state, n in counts.items():
            check(value(row[state]) == n, f"point {point}: {state} {row[state]} in summary, {n} in fines")
        # Censored MLE (docs/outputs.md, physics.md §11.2): depth s = z0 − z; trapped fines below z0
        # count to their depth, exited fines are censored at the bed bottom, free fines
        # below z0 at their depth (at most the bed depth).
        length = Z0_DL + value(row["bed_height_dl"])
        depth = Z0_DL - mine["z_dl"]
        trapped_below = mine.filter((pl.col("state") == "trapped") & (depth > 0))
        n = trapped_below.height
        exposure = (
            (Z0_DL - trapped_below["z_dl"]).sum()
            + length * counts["exited"]
            + mine.filter((pl.col("state") == "free") & (depth > 0))
            .select(pl.min_horizontal(Z0_DL - pl.col("z_dl"), pl.lit(length)))
            .to_series()
            .sum()
        )
        inv_lambda = n / exposure if exposure > 0 else math.nan
        check(value(row["trapped_below"]) == n, f"point {point}: trapped_below {row['trapped_below']}, recomputed {n}")
        check(
            close(value(row["inv_lambda"]), inv_lambda),
            f"point {point}: inv_lambda {row['inv_lambda']} in summary, {inv_lambda} from fines.parquet",
        )
        err = math.sqrt(n) / exposure if exposure > 0 else math.nan
        check(close(value(row["inv_lambda_err"]), err), f"point {point}: inv_lambda_err {row['inv_lambda_err']}, recomputed {err}")
        print(f"point {point}: d_l/λ = {inv_lambda:.4f} ± {err:.4f} from {n} trapped below z0 (summary agrees)")

    # 3. pandas: redraw the trap-height PDF of the first point.
    pdf = pd.read_parquet(out / "trap_depth.parquet")
    fines_pd = pd.read_parquet(out / "fines.parquet")
    # The first point with fines trapped below z0 (at Bo = 0 none may trap).
    trapped_all = fines_pd[(fines_pd["state"] == "trapped") & (fines_pd["z_dl"] < Z0_DL)]
    first = int(trapped_all["point"].min()) if len(trapped_all) else int(pdf["point"].min())
    pdf = pdf[pdf["point"] == first]
    trapped = fines_pd[(fines_pd["point"] == first) & (fines_pd["state"] == "trapped")]
    below = trapped[trapped["z_dl"] < Z0_DL]
    check(len(below) > 0, f"point {first}: no trapped fine below z0 to draw")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(pdf["z_dl"], pdf["pdf"], "o", label="trap_depth.parquet: pdf")
    ax.semilogy(pdf["z_dl"], pdf["fit"], "-", label="fit e^(−s/λ)/λ")
    # The same PDF from the fines: the table is normalised by the fines that passed z0.
    passed = ((fines_pd["point"] == first) & (fines_pd["z_dl"] < Z0_DL)).sum()
    width = abs(pdf["z_dl"].iloc[1] - pdf["z_dl"].iloc[0]) if len(pdf) > 1 else 1.0
    centres_table = sorted(pdf["z_dl"])
    edges = [z - width / 2 for z in centres_table] + [centres_table[-1] + width / 2]
    counts, _ = pd.cut(below["z_dl"], edges, retbins=True, include_lowest=True)
    hist = counts.value_counts(sort=False) / (passed * width)
    centres = [iv.mid for iv in hist.index]
    ax.semilogy(centres, hist.values, "x", label="fines.parquet: histogram")
    table_pdf = pdf.sort_values("z_dl")["pdf"].to_list()
    mine_pdf = [hist.values[i] for i in sorted(range(len(centres)), key=lambda i: centres[i])]
    check(
        len(table_pdf) == len(mine_pdf) and all(close(a, b, 1e-6) for a, b in zip(table_pdf, mine_pdf)),
        f"point {first}: trap_depth.parquet pdf differs from the histogram of fines.parquet",
    )
    ax.set_xlabel("trap height z / d_l (0 at the bed top)")
    ax.set_ylabel("PDF (per d_l)")
    ax.set_title(f"Trap-height PDF below z0, point {first}")
    ax.legend()
    fig.tight_layout()
    png = out / "analyse_trap_depth.png"
    fig.savefig(png, dpi=100)
    print(f"pandas: redrew the trap-height PDF of point {first} into {png}")

    # 4. DuckDB: one SQL query over the tables of the sweep.
    con = duckdb.connect()
    swept = [c for c in ("Bo", "mu", "law", "e_n") if c in summary.columns]
    select = ", ".join(f's."{c}"' for c in swept)
    rows = con.execute(
        f"""
        SELECT s.point, {select + ',' if select else ''}
               count(*) FILTER (WHERE f.state = 'trapped') / count(*) AS trapped_share,
               avg(f.collisions) AS mean_collisions,
               any_value(s.trapped) AS summary_trapped,
               count(*) FILTER (WHERE f.state = 'trapped') AS fines_trapped
        FROM read_parquet('{out / "summary.parquet"}') AS s
        JOIN read_parquet('{out / "fines.parquet"}') AS f USING (point)
        GROUP BY ALL
        ORDER BY s.point
        """
    ).fetchall()
    check(len(rows) == summary.height, f"DuckDB: {len(rows)} points, summary has {summary.height}")
    for r in rows:
        check(r[-2] == r[-1], f"DuckDB: point {r[0]}: summary trapped {r[-2]}, fines {r[-1]}")
        print("duckdb:", r[: 1 + len(swept)], f"trapped share {r[1 + len(swept)]:.3f}, mean collisions {r[2 + len(swept)]:.1f}")

    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        return 1
    print("analyse.py: every check passed")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(Path(sys.argv[1])))
