#!/usr/bin/env python3
"""Checks designs.parquet from Python's side: pyarrow, polars and DuckDB read
it alike, units and provenance are there, and the Pareto flags and ranks
are what their definitions in docs/design.md give.

    python3 tests/python/test_designs.py DESIGNS.parquet FAMILY.toml

Plain Python, no pytest: every check prints a line, the last line is
`N passed, M failed`, and the exit status is non-zero if anything failed.
"""

import hashlib
import sys
from pathlib import Path

from checks import Checks

try:
    import duckdb
    import polars as pl
    import pyarrow.parquet as pq
except ImportError as error:
    print(f"test_designs.py: error: {error}; pip install pyarrow polars duckdb", file=sys.stderr)
    sys.exit(2)

DESIGNS, FAMILY = Path(sys.argv[1]), Path(sys.argv[2])
CHECKS = Checks()


def check(name):
    """Registers and runs the decorated function as a check named `name`."""
    def run(body):
        CHECKS.check(name, body)
        return body
    return run


table = pq.read_table(DESIGNS)
frame = pl.read_parquet(DESIGNS)


@check("pyarrow, polars and DuckDB read the same rows")
def _():
    n = duckdb.execute("SELECT count(*) FROM read_parquet(?)", [str(DESIGNS)]).fetchone()[0]
    assert table.num_rows == frame.height == n > 0, (table.num_rows, frame.height, n)
    best = duckdb.execute(
        "SELECT variant FROM read_parquet(?) WHERE rank = 1", [str(DESIGNS)]
    ).fetchone()[0]
    assert frame.filter(pl.col("rank") == 1)["variant"][0] == best


@check("units in the field metadata")
def _():
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}
    for column, unit in {
        "base_radius": "m", "base_spacing": "deg", "home_height": "m",
        "peak_force": "N", "peak_speed": "m/s", "peak_power": "W",
        "stroke_used": "m", "coverage": "1", "worst_condition": "1",
    }.items():
        assert units[column] == unit, (column, units[column])


@check("provenance: version, workload, the family file's text and hash")
def _():
    kv = {k.decode(): v.decode() for k, v in (pq.read_metadata(DESIGNS).metadata or {}).items()}
    text = FAMILY.read_text()
    assert kv["pardyn.command"] == "design"
    assert kv["pardyn.family_toml"] == text
    assert kv["pardyn.family_sha256"] == hashlib.sha256(text.encode()).hexdigest()
    assert int(kv["pardyn.variants"]) == table.num_rows
    assert kv["pardyn.version"] and kv["pardyn.workload_sha256"]


@check("Pareto flags: no feasible variant dominates a flagged one, one dominates each other")
def _():
    rows = frame.to_dicts()
    def objectives(r):
        return (r["peak_force"], r["stroke_used"], 1.0 - r["coverage"], r["worst_condition"])
    feasible = [r for r in rows if r["feasible"]]
    def dominates(a, b):
        return all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b))
    for r in rows:
        expected = r["feasible"] and not any(
            dominates(objectives(q), objectives(r)) for q in feasible
        )
        assert r["pareto"] == expected, (r["variant"], r["pareto"], expected)


@check("ranks: 1..F over the feasible variants by drive mass, peak force, condition, variant")
def _():
    rows = [r for r in frame.to_dicts() if r["feasible"]]
    key = lambda r: (r["drive_mass"] or 0.0, r["peak_force"], r["worst_condition"], r["variant"])
    expected = {r["variant"]: k + 1 for k, r in enumerate(sorted(rows, key=key))}
    for r in frame.to_dicts():
        assert r["rank"] == expected.get(r["variant"]), (r["variant"], r["rank"])


sys.exit(CHECKS.summary())
