#!/usr/bin/env python3
"""Checks pardyn's Parquet outputs from Python's side: pyarrow, polars, DuckDB.

    python3 tests/python/test_outputs.py DIR_SEED DIR_MAP

DIR_SEED is the output folder of `pardyn run workloads/seed-paper.toml` (it
must hold samples.parquet), DIR_MAP the one of `pardyn run
workloads/workspace-map.toml`. Plain Python, no pytest: every check prints a
line, the last line is `N passed, M failed`, and the exit status is non-zero
if anything failed (or could not be checked).
"""

import hashlib
import math
import sys
import tomllib
import traceback
from pathlib import Path

try:
    import duckdb
    import polars as pl
    import pyarrow
    import pyarrow.parquet as pq
except ImportError as error:
    print(f"test_outputs.py: error: {error}; pip install pyarrow polars duckdb", file=sys.stderr)
    sys.exit(2)

# The provenance every output file must carry (Parquet footer key-value metadata).
PROVENANCE_KEYS = [
    "pardyn.version",
    "pardyn.robot",
    "pardyn.robot_sha256",
    "pardyn.robot_toml",
    "pardyn.workload",
    "pardyn.workload_toml",
    "pardyn.workload_sha256",
]
# Files each run must have written.
EXPECTED_FILES = {
    "seed-paper": ["envelopes.parquet", "workspace.parquet", "samples.parquet", "simulation.parquet"],
    "workspace-map": ["envelopes.parquet", "workspace.parquet", "capacity.parquet"],
}
# Units of the columns whose meaning is fixed by the file format.
FIXED_UNITS = {
    "t": "s",
    "x": "m", "y": "m", "z": "m",
    "roll": "rad", "pitch": "rad", "yaw": "rad",
    "vx": "m/s", "vy": "m/s", "vz": "m/s",
    "wx": "rad/s", "wy": "rad/s", "wz": "rad/s",
    "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2",
    "dwx": "rad/s^2", "dwy": "rad/s^2", "dwz": "rad/s^2",
    "peak_t": "s",
    "peak_x": "m", "peak_y": "m", "peak_z": "m",
    "peak_roll": "rad", "peak_pitch": "rad", "peak_yaw": "rad",
    "payload_mass": "kg",
    "payload_capacity": "kg",
    "worst_dir_linear_accel": "m/s^2",
    "worst_dir_angular_accel": "rad/s^2",
}
RMS_RTOL = 1e-12
LEGS = 6


# --------------------------------------------------------------------------
# A tiny harness: each check runs on its own, an exception is a failure.

PASSED = 0
FAILED: list[str] = []


class CheckFailed(Exception):
    pass


def expect(condition: bool, message: str) -> None:
    if not condition:
        raise CheckFailed(message)


def check(name: str, body) -> None:
    global PASSED
    try:
        body()
    except CheckFailed as error:
        FAILED.append(name)
        print(f"FAIL {name}: {error}")
    except Exception:  # a crash in a check is a failure of that check
        FAILED.append(name)
        print(f"FAIL {name}: exception\n{traceback.format_exc()}")
    else:
        PASSED += 1
        print(f"ok   {name}")


# --------------------------------------------------------------------------
# Readers


def duck(query: str, *params):
    return duckdb.sql(query, params=list(params) if params else None)


def field_units(path: Path) -> dict[str, str | None]:
    """Column -> unit from the Arrow field metadata (None: no `unit` key)."""
    out = {}
    for f in pq.read_schema(path):
        md = f.metadata or {}
        out[f.name] = md[b"unit"].decode() if b"unit" in md else None
    return out


def kv_pyarrow(path: Path) -> dict[str, str]:
    md = pq.read_metadata(path).metadata or {}
    return {k.decode(): v.decode() for k, v in md.items() if k.startswith(b"pardyn.")}


def kv_polars(path: Path) -> dict[str, str]:
    return {k: v for k, v in pl.read_parquet_metadata(path).items() if k.startswith("pardyn.")}


def kv_duckdb(path: Path) -> dict[str, str]:
    rows = duck(
        "SELECT decode(key), decode(value) FROM parquet_kv_metadata(?)", str(path)
    ).fetchall()
    return {k: v for k, v in rows if k.startswith("pardyn.")}


def close(a: float, b: float, rtol: float) -> bool:
    return a == b or abs(a - b) <= rtol * max(abs(a), abs(b))


# --------------------------------------------------------------------------
# Checks for every Parquet file


def file_checks(run: str, path: Path) -> None:
    tag = f"{run}/{path.name}"

    def three_tools_agree():
        meta_rows = pq.read_metadata(path).num_rows
        table = pq.read_table(path)
        df = pl.read_parquet(path)
        lazy_rows = pl.scan_parquet(path).select(pl.len()).collect().item()
        duck_rows = duck("SELECT count(*) FROM read_parquet(?)", str(path)).fetchall()[0][0]
        counts = {
            "pyarrow metadata": meta_rows,
            "pyarrow table": table.num_rows,
            "polars read": df.height,
            "polars scan": lazy_rows,
            "duckdb count(*)": duck_rows,
        }
        expect(len(set(counts.values())) == 1, f"row counts differ: {counts}")
        expect(meta_rows > 0, "no rows")

    check(f"{tag}: row counts agree in pyarrow, polars, duckdb", three_tools_agree)

    def same_columns_and_values():
        from_arrow = pl.from_arrow(pq.read_table(path))
        native = pl.read_parquet(path)
        from_duck = duck("SELECT * FROM read_parquet(?)", str(path)).pl()
        expect(from_arrow.columns == native.columns == from_duck.columns,
               f"column names differ: {from_arrow.columns} / {native.columns} / {from_duck.columns}")
        expect(from_arrow.schema == native.schema, f"types differ: {from_arrow.schema} / {native.schema}")
        expect(native.schema == from_duck.schema, f"types differ: {native.schema} / {from_duck.schema}")
        expect(from_arrow.equals(native), "pyarrow and polars read different values")
        expect(native.equals(from_duck), "polars and duckdb read different values")

    check(f"{tag}: same columns, types and values in the three tools", same_columns_and_values)

    def every_field_has_a_unit():
        units = field_units(path)
        missing = [c for c, u in units.items() if u is None]
        expect(not missing, f"no `unit` key in the field metadata of {missing}")

    check(f"{tag}: every field has a `unit` metadata key", every_field_has_a_unit)

    def fixed_units():
        units = field_units(path)
        wrong = {c: (units[c], want) for c, want in FIXED_UNITS.items() if c in units and units[c] != want}
        expect(not wrong, f"column: (unit, expected) {wrong}")

    check(f"{tag}: pose, rate, time and mass columns have their SI units", fixed_units)

    def provenance_present():
        kv = kv_pyarrow(path)
        missing = [k for k in PROVENANCE_KEYS if not kv.get(k)]
        expect(not missing, f"missing or empty provenance keys {missing} (have {sorted(kv)})")
        expect(kv["pardyn.workload"] == run, f"pardyn.workload = {kv['pardyn.workload']!r}, want {run!r}")
        for what in ("robot", "workload"):
            digest = hashlib.sha256(kv[f"pardyn.{what}_toml"].encode()).hexdigest()
            expect(digest == kv[f"pardyn.{what}_sha256"],
                   f"pardyn.{what}_sha256 is not the SHA-256 of pardyn.{what}_toml")
        tomllib.loads(kv["pardyn.workload_toml"])
        tomllib.loads(kv["pardyn.robot_toml"])

    check(f"{tag}: provenance keys present, hashes match the embedded TOML", provenance_present)

    def provenance_same_in_three_tools():
        a, b, c = kv_pyarrow(path), kv_polars(path), kv_duckdb(path)
        expect(a == b, f"pyarrow vs polars key-value metadata differ in {sorted(set(a.items()) ^ set(b.items()))[:3]}")
        expect(a == c, f"pyarrow vs duckdb key-value metadata differ in {sorted(set(a.items()) ^ set(c.items()))[:3]}")

    check(f"{tag}: polars and duckdb see the same provenance as pyarrow", provenance_same_in_three_tools)


def run_checks(run: str, folder: Path) -> None:
    def expected_files_exist():
        missing = [n for n in EXPECTED_FILES[run] if not (folder / n).is_file()]
        expect(not missing, f"missing {missing} in {folder}")

    check(f"{run}: wrote {', '.join(EXPECTED_FILES[run])}", expected_files_exist)
    files = sorted(folder.glob("*.parquet"))
    for path in files:
        file_checks(run, path)

    def one_provenance_per_run():
        # simulation.parquet adds its simulations' summary; the rest is shared.
        kvs = {p.name: {k: v for k, v in kv_pyarrow(p).items() if k != "pardyn.simulations"} for p in files}
        first = next(iter(kvs.values()), {})
        differ = [n for n, kv in kvs.items() if kv != first]
        expect(not differ, f"provenance differs between files: {differ}")

    check(f"{run}: all files carry the same provenance", one_provenance_per_run)

    def effort_units_match_unit_column():
        env = folder / "envelopes.parquet"
        row_units = set(pl.read_parquet(env, columns=["unit"])["unit"].to_list())
        expect(len(row_units) >= 1, "empty unit column")
        want = row_units.pop() if len(row_units) == 1 else None
        for path in files:
            for column, unit in field_units(path).items():
                is_effort = (
                    column in ("min_tau", "max_tau", "peak_abs_tau", "rms_tau")
                    or column.endswith("_max_abs_tau")
                    or (column.startswith("tau_") and column[4:].isdigit())
                )
                if not is_effort:
                    continue
                if want is None:
                    expect(unit.startswith("per actuator"), f"{path.name}:{column} unit {unit!r} with mixed actuators")
                else:
                    expect(unit == want, f"{path.name}:{column} unit {unit!r}, envelopes' unit column says {want!r}")

    check(f"{run}: effort columns carry the unit of the envelopes' `unit` column", effort_units_match_unit_column)


# --------------------------------------------------------------------------
# Envelopes recomputed from samples (seed-paper)


def recompute_envelopes(samples: Path) -> pl.DataFrame:
    """Per case and actuator, the envelope statistics from the samples, in DuckDB."""
    per_leg = " UNION ALL ".join(
        f"SELECT case_id, {i}::UTINYINT AS actuator, t, status, "
        f"q_{i} AS q, qd_{i} AS qd, tau_{i} AS tau FROM s"
        for i in range(1, LEGS + 1)
    )
    return duck(
        f"""
        WITH s AS (SELECT * FROM read_parquet(?)),
             legs AS ({per_leg})
        SELECT case_id, actuator,
               count(*)                                    AS samples,
               count(*) FILTER (status = 'ok')             AS n_ok,
               min(tau) FILTER (status = 'ok')             AS min_tau,
               max(tau) FILTER (status = 'ok')             AS max_tau,
               max(abs(tau)) FILTER (status = 'ok')        AS peak_abs_tau,
               sqrt(avg(tau * tau) FILTER (status = 'ok')) AS rms_tau,
               max(abs(qd)) FILTER (status = 'ok')         AS peak_abs_qd,
               max(abs(tau * qd)) FILTER (status = 'ok')   AS peak_power,
               min(q) FILTER (status = 'ok')               AS q_min,
               max(q) FILTER (status = 'ok')               AS q_max
        FROM legs
        GROUP BY case_id, actuator
        ORDER BY case_id, actuator
        """,
        str(samples),
    ).pl()


def envelope_checks(folder: Path) -> None:
    samples = folder / "samples.parquet"
    envelopes_path = folder / "envelopes.parquet"
    if not samples.is_file() or not envelopes_path.is_file():
        check("seed-paper: envelopes from samples", lambda: expect(False, "samples.parquet or envelopes.parquet missing"))
        return
    envelopes = pl.read_parquet(envelopes_path)
    trajectory_ids = sorted(
        envelopes.filter(pl.col("source_kind") == "trajectory")["case_id"].unique().to_list()
    )
    check("seed-paper: envelopes.parquet has a trajectory case",
          lambda: expect(bool(trajectory_ids), "no row with source_kind = 'trajectory'"))
    if not trajectory_ids:
        return
    recomputed = recompute_envelopes(samples).filter(pl.col("case_id").is_in(trajectory_ids))
    stored = envelopes.filter(pl.col("case_id").is_in(trajectory_ids))
    joined = stored.join(recomputed, on=["case_id", "actuator"], how="full", suffix="_re", coalesce=True)

    def same_cases_and_actuators():
        lonely = joined.filter(pl.col("samples").is_null() | pl.col("samples_re").is_null())
        expect(lonely.is_empty(), f"(case_id, actuator) only on one side: {lonely.select('case_id', 'actuator').rows()}")
        expect(stored.height == len(trajectory_ids) * LEGS, f"{stored.height} envelope rows for {len(trajectory_ids)} case(s)")

    check("seed-paper: samples and envelopes cover the same trajectory cases and actuators", same_cases_and_actuators)

    exact = ["samples", "n_ok", "min_tau", "max_tau", "peak_abs_tau", "peak_abs_qd", "peak_power", "q_min", "q_max"]
    for column in exact:
        def equal(column=column):
            bad = joined.filter(pl.col(column).ne_missing(pl.col(f"{column}_re")))
            expect(bad.is_empty(),
                   "(case_id, actuator, envelopes, from samples): "
                   f"{bad.select('case_id', 'actuator', column, column + '_re').rows()[:6]}")

        check(f"seed-paper: trajectory {column} from samples equals envelopes.parquet", equal)

    def rms():
        bad = [
            (r["case_id"], r["actuator"], r["rms_tau"], r["rms_tau_re"])
            for r in joined.iter_rows(named=True)
            if r["rms_tau"] is None or r["rms_tau_re"] is None
            or not close(r["rms_tau"], r["rms_tau_re"], RMS_RTOL)
        ]
        expect(not bad, f"(case_id, actuator, envelopes, from samples) beyond {RMS_RTOL:g} relative: {bad[:6]}")

    check(f"seed-paper: trajectory rms_tau (RMS of |tau| over ok samples) from samples, to {RMS_RTOL:g} relative", rms)

    def status_counts():
        counts = duck(
            "SELECT case_id, status, count(*) AS n FROM read_parquet(?) GROUP BY ALL", str(samples)
        ).pl()
        bad = []
        for r in stored.filter(pl.col("actuator") == 1).iter_rows(named=True):
            got = {s: n for c, s, n in counts.rows() if c == r["case_id"]}
            for column in [c for c in stored.columns if c.startswith("n_")]:
                status = column[2:]
                if r[column] != got.get(status, 0):
                    bad.append((r["case_id"], column, r[column], got.get(status, 0)))
            unknown = set(got) - {c[2:] for c in stored.columns if c.startswith("n_")}
            if unknown:
                bad.append((r["case_id"], "unknown statuses", sorted(unknown)))
        expect(not bad, f"(case_id, count, envelopes, samples): {bad[:6]}")

    check("seed-paper: per-status sample counts of the trajectory cases match n_<status>", status_counts)

    def peak_place():
        # Where the peak first occurs in sample order (time order on a trajectory).
        s = pl.read_parquet(samples).with_row_index("row")
        bad = []
        for r in stored.iter_rows(named=True):
            tau = f"tau_{r['actuator']}"
            hits = s.filter(
                (pl.col("case_id") == r["case_id"]) & (pl.col("status") == "ok")
                & (pl.col(tau).abs() == r["peak_abs_tau"])
            ).sort("row")
            if hits.is_empty():
                bad.append((r["case_id"], r["actuator"], "no sample at the peak"))
                continue
            first = hits.row(0, named=True)
            for c in ("t", "x", "y", "z", "roll", "pitch", "yaw"):
                if first[c] != r[f"peak_{c}"]:
                    bad.append((r["case_id"], r["actuator"], f"peak_{c}", r[f"peak_{c}"], first[c]))
        expect(not bad, f"{bad[:6]}")

    check("seed-paper: peak_t and peak pose are those of the first sample at the peak", peak_place)


# --------------------------------------------------------------------------
# The workspace map


def grid_size(sweep: dict) -> int:
    n = 1
    for axis in ("x", "y", "z", "roll", "pitch", "yaw"):
        value = sweep.get(axis, 0.0)
        n *= int(value[2]) if isinstance(value, list) else 1
    return n


def map_checks(folder: Path) -> None:
    path = folder / "workspace.parquet"
    if not path.is_file():
        check("workspace-map: workspace.parquet", lambda: expect(False, f"{path} missing"))
        return
    workload_toml = kv_pyarrow(path).get("pardyn.workload_toml")
    if workload_toml is None:
        check("workspace-map: the workload is in workspace.parquet's metadata",
              lambda: expect(False, "no pardyn.workload_toml: cannot derive the grid"))
        return
    workload = tomllib.loads(workload_toml)
    sweeps = {w["name"]: grid_size(w) for w in workload.get("workspaces", [])}
    ws = pl.read_parquet(path)
    payloads = ws["payload"].unique().to_list()

    def row_count():
        implied = len(payloads) * sum(sweeps.values())
        expect(sweeps == {"around-home": 31 * 31 * 5 * 3}, f"grid sizes from the workload: {sweeps}")
        expect(ws.height == implied == 31 * 31 * 5 * 3,
               f"{ws.height} rows, the workload implies {implied} ({len(payloads)} payload(s) x {sweeps})")

    check("workspace-map: row count is the grid size the workload implies (31*31*5*3)", row_count)

    def pose_index():
        bad = []
        for (payload, workspace), group in ws.group_by(["payload", "workspace"], maintain_order=True):
            n = sweeps.get(workspace)
            idx = group["pose_index"].to_list()
            if n is None or idx != list(range(n)):
                bad.append((payload, workspace, n, idx[:3], idx[-3:]))
        expect(not bad, f"pose_index is not 0..n-1 in file order: {bad}")

    check("workspace-map: pose_index is 0..n-1", pose_index)

    def grid_values():
        sweep = next(w for w in workload["workspaces"] if w["name"] == "around-home")
        bad = []
        for axis in ("x", "y", "z", "roll", "pitch", "yaw"):
            value = sweep.get(axis, 0.0)
            lo, hi, n = (value if isinstance(value, list) else [value, value, 1])
            got = ws[axis].unique().sort().to_list()
            if len(got) != n or not (math.isclose(got[0], lo, abs_tol=1e-12) and math.isclose(got[-1], hi, abs_tol=1e-12)):
                bad.append((axis, (lo, hi, n), (got[0], got[-1], len(got))))
        expect(not bad, f"(axis, workload, file): {bad}")

    check("workspace-map: each axis spans the workload's range with its number of steps", grid_values)

    def maxima_match_envelopes():
        env = pl.read_parquet(folder / "envelopes.parquet")
        bad = []
        loads = [c.removesuffix("_max_abs_tau") for c in ws.columns if c.endswith("_max_abs_tau")]
        expect(bool(loads), "no *_max_abs_tau column")
        for load in loads:
            rows = env.filter((pl.col("source_kind") == "workspace") & (pl.col("load") == load))
            if rows.is_empty():
                bad.append((load, "no envelope rows"))
                continue
            if ws[f"{load}_max_abs_tau"].max() != rows["peak_abs_tau"].max():
                bad.append((load, ws[f"{load}_max_abs_tau"].max(), rows["peak_abs_tau"].max()))
            if rows["n_ok"].max() != ws.filter(pl.col(f"{load}_status") == "ok").height:
                bad.append((load, "n_ok", rows["n_ok"].to_list(), ws.filter(pl.col(f"{load}_status") == "ok").height))
        expect(not bad, f"{bad}")

    check("workspace-map: per load, the map's max |tau| and ok count equal the envelopes'", maxima_match_envelopes)

    def capacity_map():
        path = folder / "capacity.parquet"
        expect(path.is_file(), f"{path} missing")
        capacity_loads = [l["name"] for w in workload["workspaces"] for l in w["loads"] if l["kind"] == "capacity"]
        rows = duck("SELECT count(*) FROM read_parquet(?)", str(path)).fetchall()[0][0]
        expect(rows == ws.height * len(capacity_loads), f"{rows} rows for {ws.height} poses x {capacity_loads}")
        # A value exactly where its status is ok; the seed robot has no payload.
        bad = duck(
            """SELECT count(*) FROM read_parquet(?) WHERE
                 (accel_scale_capacity IS NULL) <> (coalesce(accel_scale_status, '') <> 'ok')
              OR (worst_dir_linear_accel IS NULL) <> (coalesce(worst_dir_linear_status, '') <> 'ok')
              OR (status = 'ok' AND payload_status <> 'no_payload')
              OR (status <> 'ok' AND payload_status IS NOT NULL)""",
            str(path),
        ).fetchall()[0][0]
        expect(bad == 0, f"{bad} rows with a capacity value and status that disagree")

    check("workspace-map: capacity.parquet has one row per pose and capacity load, values where ok", capacity_map)


# --------------------------------------------------------------------------


SIMULATION_STATUSES = {
    "ok", "non_finite", "unreachable", "out_of_stroke", "singular_ujoint", "singular_leg",
    "singular_jacobian", "step_size_underflow",
} | {f"reference_{s}" for s in ("non_finite", "unreachable", "out_of_stroke", "singular_ujoint",
                                "singular_leg", "singular_jacobian")}


def simulation_checks(folder: Path) -> None:
    path = folder / "simulation.parquet"
    df = pl.read_parquet(path)
    names = df["simulation"].unique(maintain_order=True).to_list()

    def one_block_per_simulation_in_the_workload():
        kv = kv_pyarrow(path)
        workload = tomllib.loads(kv["pardyn.workload_toml"])
        want = [s["name"] for s in workload.get("simulations", [])]
        expect(names == want, f"simulations {names}, workload has {want}")
        summary = kv.get("pardyn.simulations", "")
        expect(all(f"{n}:" in summary for n in want), f"pardyn.simulations = {summary!r}")

    check("seed-paper/simulation.parquet: one block per [[simulations]] table", one_block_per_simulation_in_the_workload)

    def time_increases_and_only_the_last_row_may_stop():
        for name in names:
            block = df.filter(pl.col("simulation") == name)
            t = block["t"].to_list()
            expect(all(b > a for a, b in zip(t, t[1:])), f"{name}: t does not increase")
            status = block["status"].to_list()
            expect(set(status) <= SIMULATION_STATUSES, f"{name}: unknown status in {set(status)}")
            expect(all(s == "ok" for s in status[:-1]), f"{name}: a non-ok row before the last")

    check("seed-paper/simulation.parquet: time increases, only a last row stops", time_increases_and_only_the_last_row_may_stop)

    def efforts_null_exactly_where_not_ok():
        bad = duck(
            "SELECT count(*) FROM read_parquet(?) WHERE (tau_1 IS NULL) <> (status <> 'ok')",
            str(path),
        ).fetchall()[0][0]
        expect(bad == 0, f"{bad} rows with null efforts and status ok, or the reverse")

    check("seed-paper/simulation.parquet: efforts are null exactly where the status is not ok", efforts_null_exactly_where_not_ok)

    def closed_loop_holds_home():
        rows = duck(
            "SELECT max(abs(x)), max(abs(y)), max(abs(z - 0.533)), max(t) FROM read_parquet(?) "
            "WHERE simulation = 'error-closed-loop'",
            str(path),
        ).fetchall()[0]
        expect(rows[3] == 4.0, f"the closed loop ends at {rows[3]} s, not 4 s")
        expect(max(rows[:3]) < 1e-3, f"the closed loop drifts {rows[:3]} m")

    check("seed-paper/simulation.parquet: the closed loop holds home within 1 mm (DuckDB)", closed_loop_holds_home)


def main() -> int:
    if len(sys.argv) != 3:
        print("usage: python3 tests/python/test_outputs.py DIR_SEED DIR_MAP", file=sys.stderr)
        return 2
    seed, grid = Path(sys.argv[1]), Path(sys.argv[2])
    for folder in (seed, grid):
        if not folder.is_dir():
            print(f"test_outputs.py: error: {folder} is not a folder", file=sys.stderr)
            return 2
    print(f"pyarrow {pyarrow.__version__} / polars {pl.__version__} / duckdb {duckdb.__version__}")
    for name, section in [
        ("seed-paper files", lambda: run_checks("seed-paper", seed)),
        ("workspace-map files", lambda: run_checks("workspace-map", grid)),
        ("seed-paper envelopes from samples", lambda: envelope_checks(seed)),
        ("seed-paper simulations", lambda: simulation_checks(seed)),
        ("workspace-map grid", lambda: map_checks(grid)),
    ]:
        # A crash while setting up a section fails that section, not the run.
        check(f"{name}: section ran to the end", section)
    print(f"{PASSED} passed, {len(FAILED)} failed")
    return 1 if FAILED else 0


if __name__ == "__main__":
    sys.exit(main())
