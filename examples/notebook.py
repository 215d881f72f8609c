#!/usr/bin/env python3
"""What to do with pardyn's Parquet results next: a notebook-style script.

Run the two shipped workloads first, then this script:

    cargo build --release
    ./target/release/pardyn run workloads/workspace-map.toml --out results/workspace-map
    ./target/release/pardyn run workloads/seed-paper.toml    --out results/seed-paper
    ./target/release/pardyn design workloads/design-seed.toml --out results/design-seed  # optional, cell (d)
    python3 examples/notebook.py [RESULTS_ROOT]      # RESULTS_ROOT defaults to results

It needs pyarrow, polars, duckdb and matplotlib
(`pip install pyarrow polars duckdb matplotlib`). The cells (`# %%`) open as
notebook cells in VS Code, Spyder or Jupytext; as a script it runs top to
bottom, prints three tables (four with the design study) and writes
RESULTS_ROOT/seed-paper/worst-actuator.png.
"""

# %% Setup: the results folder, the files we need, the libraries
import sys
from pathlib import Path
from typing import NoReturn


def fail(message: str) -> NoReturn:
    print(f"notebook.py: error: {message}", file=sys.stderr)
    sys.exit(1)


if len(sys.argv) > 2:
    fail("usage: python3 examples/notebook.py [RESULTS_ROOT]")
ROOT = Path(sys.argv[1] if len(sys.argv) > 1 else "results")

MAP_DIR = ROOT / "workspace-map"
SEED_DIR = ROOT / "seed-paper"
MAP_WORKSPACE = MAP_DIR / "workspace.parquet"
SEED_ENVELOPES = SEED_DIR / "envelopes.parquet"
SEED_SAMPLES = SEED_DIR / "samples.parquet"
PLOT = SEED_DIR / "worst-actuator.png"

missing = [p for p in (MAP_WORKSPACE, SEED_ENVELOPES, SEED_SAMPLES) if not p.is_file()]
if missing:
    fail(
        "missing "
        + ", ".join(str(p) for p in missing)
        + f"\n  make them with:\n"
        f"    ./target/release/pardyn run workloads/workspace-map.toml --out {MAP_DIR}\n"
        f"    ./target/release/pardyn run workloads/seed-paper.toml --out {SEED_DIR}"
    )

try:
    import duckdb
    import matplotlib

    matplotlib.use("Agg")  # no display needed: we only write a PNG
    import matplotlib.pyplot as plt
    import polars as pl
    import pyarrow.parquet as pq
except ImportError as error:
    fail(f"{error}; install with: pip install pyarrow polars duckdb matplotlib")

pl.Config.set_tbl_cols(-1)
pl.Config.set_tbl_width_chars(200)
pl.Config.set_tbl_hide_dataframe_shape(True)


# %% Helpers: units and provenance live in the Parquet metadata
#
# Every column carries its unit in its Arrow field metadata under the key
# "unit" ("" for dimensionless or non-numeric columns). pardyn's provenance
# (robot, workload, version, content hashes, the full TOML texts) is in the
# Parquet footer key-value metadata: read it with `pq.read_metadata`, not
# from `pq.read_table(...).schema.metadata`, which pyarrow leaves empty for
# these files.
def units(path: Path) -> dict[str, str]:
    """Column name -> unit, from the Arrow field metadata."""
    schema = pq.read_schema(path)
    return {
        f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in schema
    }


def provenance(path: Path) -> dict[str, str]:
    """The `pardyn.*` key-value metadata of a Parquet file."""
    kv = pq.read_metadata(path).metadata or {}
    return {
        k.decode(): v.decode()
        for k, v in kv.items()
        if k.startswith(b"pardyn.")
    }


def label(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


# %% (a) The five worst poses of the workspace map
#
# The map has one `<load>_max_abs_tau` / `<load>_actuator` / `<load>_status`
# column triple per load case of the workload. Rather than hard-coding a load
# name, find every `*_max_abs_tau` column and take the one with the largest
# value anywhere in the map: that is the load the drives must be sized for.
map_units = units(MAP_WORKSPACE)
workspace = pl.scan_parquet(MAP_WORKSPACE)
tau_columns = [c for c in workspace.collect_schema().names() if c.endswith("_max_abs_tau")]
if not tau_columns:
    fail(f"{MAP_WORKSPACE} has no *_max_abs_tau column")
maxima = workspace.select(pl.col(tau_columns).max()).collect().row(0, named=True)
worst_col = max(tau_columns, key=lambda c: float("-inf") if maxima[c] is None else maxima[c])
if maxima[worst_col] is None:
    fail(f"{MAP_WORKSPACE}: no pose was computed for any load (all *_max_abs_tau null)")
load = worst_col.removesuffix("_max_abs_tau")
print(f"(a) workspace map: {len(tau_columns)} load case(s) {sorted(c.removesuffix('_max_abs_tau') for c in tau_columns)};")
print(f"    the worst is `{load}` (max {maxima[worst_col]:.4f} {map_units[worst_col]})")

# The same question in SQL with DuckDB, straight on the file. Column names come
# from the file, so quote them; the path is bound as a parameter.
worst_poses = duckdb.sql(
    f"""
    SELECT pose_index, workspace, payload, x, y, z, roll, pitch, yaw,
           "{load}_actuator"     AS actuator,
           "{load}_max_abs_tau"  AS max_abs_tau
    FROM read_parquet(?)
    WHERE "{load}_max_abs_tau" IS NOT NULL
    ORDER BY max_abs_tau DESC, pose_index
    LIMIT 5
    """,
    params=[str(MAP_WORKSPACE)],
).pl()
print(
    worst_poses.rename(
        {c: label(c, map_units.get(c, "")) for c in worst_poses.columns if c != "max_abs_tau"}
        | {"max_abs_tau": label(worst_col, map_units[worst_col])}
    )
)


# %% (b) The worst actuator along the seed-paper trajectory, force vs time
#
# envelopes.parquet has one row per case and actuator. Keep the trajectory
# cases, take the row with the largest peak |tau|, then pull that actuator's
# force out of samples.parquet (one row per sample, `tau_1..tau_6`).
envelopes = pl.read_parquet(SEED_ENVELOPES)
trajectory = envelopes.filter(pl.col("source_kind") == "trajectory")
if trajectory.is_empty():
    fail(f"{SEED_ENVELOPES} has no trajectory case")
worst = trajectory.sort("peak_abs_tau", descending=True, nulls_last=True).row(0, named=True)
if worst["peak_abs_tau"] is None:
    fail(f"{SEED_ENVELOPES}: no trajectory sample was computed (peak_abs_tau null)")
case_id, actuator = worst["case_id"], worst["actuator"]
env_units = units(SEED_ENVELOPES)
print(
    f"\n(b) seed-paper: worst actuator on a trajectory is {actuator} in case {case_id} "
    f"(`{worst['payload']} / {worst['source']}`): peak |tau| = {worst['peak_abs_tau']:.4f} "
    f"{worst['unit']} at t = {worst['peak_t']} {env_units['peak_t']}"
)

sample_units = units(SEED_SAMPLES)
tau_col = f"tau_{actuator}"
series = (
    pl.scan_parquet(SEED_SAMPLES)
    .filter(pl.col("case_id") == case_id)
    .select("t", tau_col, "status")
    .sort("t")
    .collect()
)
# A tau column's unit is the effort unit ("N" for a linear drive, "N m" for a
# rotary one); if the robot mixes both, the field says so and the envelope's
# per-row `unit` column has it.
tau_unit = sample_units[tau_col]
if tau_unit.startswith("per actuator"):
    tau_unit = worst["unit"]
not_ok = series.filter(pl.col("status") != "ok").height
print(f"    {series.height} samples of case {case_id}, {not_ok} not ok (gaps in the plot)")

fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
ax.plot(series["t"].to_numpy(), series[tau_col].to_numpy(), label=f"actuator {actuator}")
if worst["peak_t"] is not None:
    # the signed force at the peak: whichever extreme is larger in magnitude
    signed_peak = worst["max_tau"] if abs(worst["max_tau"]) >= abs(worst["min_tau"]) else worst["min_tau"]
    ax.plot([worst["peak_t"]], [signed_peak], "o",
            label=f"peak |tau| = {worst['peak_abs_tau']:.3f} {tau_unit} at t = {worst['peak_t']:g} {sample_units['t']}")
if worst["force_limit"] is not None:
    limit = worst["force_limit"]
    ax.axhline(limit, color="grey", linestyle="--", linewidth=0.8,
               label=f"force limit ±{limit:g} {env_units['force_limit']}")
    ax.axhline(-limit, color="grey", linestyle="--", linewidth=0.8)
ax.set_xlabel(label("time t", sample_units["t"]))
ax.set_ylabel(label(f"actuator {actuator} effort {tau_col}", tau_unit))
seed_prov = provenance(SEED_SAMPLES)
ax.set_title(
    f"{seed_prov.get('pardyn.robot', '?')} / {seed_prov.get('pardyn.workload', '?')}: "
    f"worst actuator on `{worst['source']}`"
)
ax.grid(True, alpha=0.3)
ax.legend()
fig.savefig(PLOT, dpi=120)
plt.close(fig)
print(f"    wrote {PLOT}")


# %% (c) Units and provenance, read with pyarrow
print("\n(c) units and provenance")
for path in (MAP_WORKSPACE, SEED_ENVELOPES, SEED_SAMPLES):
    prov = provenance(path)
    print(f"  {path}:")
    print(
        f"    robot {prov.get('pardyn.robot', '?')!r} (sha256 {prov.get('pardyn.robot_sha256', '?')[:12]}), "
        f"workload {prov.get('pardyn.workload', '?')!r} (sha256 {prov.get('pardyn.workload_sha256', '?')[:12]}), "
        f"pardyn {prov.get('pardyn.version', '?')}"
    )
    by_unit: dict[str, list[str]] = {}
    for column, unit in units(path).items():
        by_unit.setdefault(unit or "-", []).append(column)
    for unit, columns in by_unit.items():
        print(f"    {unit:>8}: {', '.join(columns)}")


# %% (d) A design study: which layout needs the smallest forces?
#
# `pardyn design workloads/design-seed.toml` writes one row per variant of
# the seed family: its parameters, figures, `feasible`/`reason`, `pareto`
# and `rank`. Optional here: skipped (with the command to run) if absent.
DESIGNS = ROOT / "design-seed" / "designs.parquet"
if not DESIGNS.is_file():
    print(
        f"\n(d) no {DESIGNS}; make it with:\n"
        f"    ./target/release/pardyn design workloads/design-seed.toml --out {DESIGNS.parent}"
    )
else:
    design_units = units(DESIGNS)
    design_prov = provenance(DESIGNS)
    designs = pl.read_parquet(DESIGNS)
    feasible = designs.filter(pl.col("feasible"))
    print(
        f"\n(d) design study {design_prov.get('pardyn.workload', '?')!r} of family "
        f"{design_prov.get('pardyn.family', '?')!r}: {designs.height} variants, "
        f"{feasible.height} feasible, {feasible.filter(pl.col('pareto')).height} Pareto-optimal"
    )
    shown = ["rank", "variant", "base_radius", "platform_radius", "home_height",
             "peak_force", "stroke_used", "worst_condition"]
    print(
        feasible.sort("rank")
        .head(5)
        .select(shown)
        .rename({c: label(c, design_units.get(c, "")) for c in shown})
    )
    # Why the others are infeasible, counted by reason, in SQL.
    reasons = duckdb.sql(
        """
        SELECT split_part(reason, ':', 1) AS reason, count(*) AS variants
        FROM read_parquet(?) WHERE NOT feasible GROUP BY 1 ORDER BY 2 DESC
        """,
        params=[str(DESIGNS)],
    ).pl()
    if reasons.height:
        print(reasons)
