#!/usr/bin/env python3
"""Checks that the part files of a sharded run read as one dataset per table.

    python3 tests/python/test_shards.py DIR N

DIR is the --out folder of `pardyn run W.toml --shard K/N` for K = 0..N-1,
after `pardyn merge DIR` (so DIR/workspace.parquet is the merged table).
pyarrow, polars and DuckDB must each see every table folder
(DIR/envelopes, DIR/workspace) as one Hive-partitioned dataset with a
`shard` column taking the values 0..N-1, agree on its rows, and the
workspace rows taken in shard order must be those of the merged file.
The last line is `N passed, M failed`; the exit status is non-zero on failure.
"""

import sys
from checks import Checks
from pathlib import Path

try:
    import duckdb
    import polars as pl
    import pyarrow.dataset as ds
    import pyarrow.parquet as pq
except ImportError as error:
    print(f"test_shards.py: error: {error}; pip install pyarrow polars duckdb", file=sys.stderr)
    sys.exit(2)

CHECKS = Checks()
check = CHECKS.check


def main() -> int:
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    folder, shards = Path(sys.argv[1]), int(sys.argv[2])

    for table in ["envelopes", "workspace"]:
        root = folder / table
        glob = str(root / "*" / "*.parquet")

        def same_rows(root=root, glob=glob):
            arrow = ds.dataset(root, format="parquet", partitioning="hive").to_table()
            polars = pl.scan_parquet(glob, hive_partitioning=True).collect()
            duck = duckdb.sql(f"select * from read_parquet('{glob}', hive_partitioning=true)").pl()
            assert arrow.num_rows == polars.height == duck.height > 0, (
                arrow.num_rows, polars.height, duck.height)
            for frame in [pl.from_arrow(arrow), polars, duck]:
                values = sorted(int(v) for v in frame["shard"].unique().to_list())
                assert values == list(range(shards)), values

        check(f"{table}: pyarrow, polars and DuckDB read one dataset of {shards} shards", same_rows)

    def workspace_in_shard_order():
        parts = sorted((folder / "workspace").glob("shard=*/part-*.parquet"),
                       key=lambda p: (int(p.parent.name.split("=")[1]), p.name))
        rows = pl.concat([pl.read_parquet(p) for p in parts])
        merged = pl.read_parquet(folder / "workspace.parquet")
        assert rows.equals(merged), "the parts in shard order are not the merged table"

    check("workspace: the parts in shard order are the merged table", workspace_in_shard_order)

    return CHECKS.summary()


if __name__ == "__main__":
    sys.exit(main())
