#!/usr/bin/env python3
"""State files written by users' tools, read by `pardyn inverse`.

    python3 tests/python/test_state_files.py PARDYN ROBOT DIR

Writes the same states with pyarrow (every codec, v1 and v2 data pages,
dictionary on and off, byte-stream-split, row groups of 7 rows, float32
and integer state columns), pandas (`to_parquet`, with and without its
index as a column), polars (its default and lz4), DuckDB (`COPY ... TO` a
file, and a Hive-partitioned `PARTITION_BY` folder) and Spark
(`DataFrame.write.parquet`: a folder of part files with `_SUCCESS` and
`.crc` files beside them, snappy and Hadoop-framed lz4) into DIR, runs `PARDYN inverse --robot ROBOT` on each and checks that every
row's efforts and status equal, bit for bit, those of the same values
written as CSV (for float32 and integer columns: the CSV of the values
widened to f64, which is exact). The states carry an `id` column, passed
through, that identifies rows whatever order a dataset's parts give them;
one row is out of reach and one has a null state cell, so statuses and
`missing_input` are compared too (exit code 3). Last, the folder of parts
`PARDYN inverse --part-rows` writes must read, in pyarrow, polars and
DuckDB, as the single file.
The last line is `N passed, M failed`; the exit status is non-zero on failure.
"""

import math
import subprocess
import sys
from checks import Checks
from pathlib import Path

try:
    import duckdb
    import numpy as np
    import pandas as pd
    import polars as pl
    import pyarrow as pa
    import pyarrow.parquet as pq
    from pyspark.sql import SparkSession
except ImportError as error:
    print(f"test_state_files.py: error: {error}; pip install pyarrow pandas polars duckdb "
          "pyspark (Spark needs a Java runtime)", file=sys.stderr)
    sys.exit(2)

STATE_COLUMNS = ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz",
                 "wx", "wy", "wz", "ax", "ay", "az", "dwx", "dwy", "dwz"]
ROWS = 1000
OUT_OF_REACH_ROW = 17  # z far above the base: out_of_stroke
NULL_ROW = 400          # a null in one state column: missing_input
PART_ROWS = 300         # `--part-rows`: four parts, the last short
HOME = {"x": 0.0, "y": 0.0, "z": 0.533, "roll": 0.0, "pitch": 0.0, "yaw": 0.0}

CHECKS = Checks()
check = CHECKS.check


def states(kind: str) -> pa.Table:
    """ROWS random states within 2 cm / 0.05 rad of the seed robot's home,
    moving, with an `id` column; `kind` is `f64`, `f32` (every state column
    float32) or `int` (twist and acceleration columns int32 and int64,
    small whole numbers; the pose float64)."""
    rng = np.random.default_rng(12)
    columns = {}
    for name in STATE_COLUMNS:
        if name in HOME:
            spread = 0.02 if name in ("x", "y", "z") else 0.05
            values = HOME[name] + rng.uniform(-spread, spread, ROWS)
        elif kind == "int":
            values = rng.integers(-2, 3, ROWS)
        else:
            values = rng.uniform(-0.5, 0.5, ROWS)
        if name == "z":
            values[OUT_OF_REACH_ROW] = 3.0
        if kind == "f32":
            array = pa.array(values.astype(np.float32), type=pa.float32())
        elif kind == "int" and name not in HOME:
            array = pa.array(values, type=pa.int32() if name[0] in "vw" else pa.int64())
        else:
            array = pa.array(values, type=pa.float64())
        if name == "vy":
            mask = np.zeros(ROWS, dtype=bool)
            mask[NULL_ROW] = True
            array = pa.array(array.to_pylist(), type=array.type, mask=mask)
        columns[name] = array
    columns["id"] = pa.array(np.arange(ROWS, dtype=np.int64))
    return pa.table(columns)


def write_csv(table: pa.Table, path: Path) -> None:
    """The table's values widened to f64, each written so that it reads back
    exactly (Python's repr is the shortest round-trip form); nulls empty."""
    names = table.column_names
    columns = [table.column(n).to_pylist() for n in names]
    with open(path, "w") as out:
        out.write(",".join(names) + "\n")
        for r in range(table.num_rows):
            cells = []
            for column in columns:
                v = column[r]
                cells.append("" if v is None else repr(float(v)) if isinstance(v, float) else str(v))
            out.write(",".join(cells) + "\n")


def inverse(pardyn: str, robot: str, states_path: Path, out: Path) -> pa.Table:
    """`pardyn inverse` of a state file, the output sorted by `id`."""
    done = subprocess.run(
        [pardyn, "inverse", "--robot", robot, "--states", str(states_path),
         "--out", str(out), "-q"],
        capture_output=True, text=True)
    # One row out of reach and one null: computed, with exit code 3.
    assert done.returncode == 3, (
        f"exit {done.returncode}\n--- stdout ---\n{done.stdout}\n--- stderr ---\n{done.stderr}")
    table = pq.read_table(out)
    assert table.num_rows == ROWS, table.num_rows
    ids = table.column("id").cast(pa.int64())
    return table.take(pa.compute.sort_indices(ids))


def bits(column: pa.ChunkedArray) -> tuple[np.ndarray, np.ndarray]:
    """A float column as (null mask, the values' bit patterns, nulls as 0)."""
    array = column.combine_chunks()
    nulls = array.is_null().to_numpy(zero_copy_only=False)
    values = array.fill_null(0.0).to_numpy(zero_copy_only=False).astype(np.float64)
    return nulls, values.view(np.uint64)


def assert_same_efforts(got: pa.Table, want: pa.Table) -> None:
    assert got.column("id").cast(pa.int64()).to_pylist() == list(range(ROWS))
    statuses = got.column("status").to_pylist()
    assert statuses == want.column("status").to_pylist(), "statuses differ"
    assert statuses[OUT_OF_REACH_ROW] == "out_of_stroke", statuses[OUT_OF_REACH_ROW]
    assert statuses[NULL_ROW] == "missing_input", statuses[NULL_ROW]
    assert statuses.count("ok") == ROWS - 2, statuses.count("ok")
    for name in [f"{p}_{i}" for p in ("q", "qd", "tau") for i in range(1, 7)]:
        (gn, gv), (wn, wv) = bits(got.column(name)), bits(want.column(name))
        assert (gn == wn).all(), f"{name}: null cells differ"
        differ = np.flatnonzero(gv != wv)
        assert differ.size == 0, (
            f"{name}: {differ.size} rows differ from the CSV's bits, first row {differ[0]}")
    # The reference itself is plausible: finite, nonzero forces where ok.
    tau = want.column("tau_1").to_pylist()
    assert all(math.isfinite(tau[r]) and tau[r] != 0.0
               for r in range(ROWS) if statuses[r] == "ok")


def main() -> int:
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    pardyn, robot, folder = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    folder.mkdir(parents=True, exist_ok=True)

    tables = {kind: states(kind) for kind in ("f64", "f32", "int")}
    references = {}
    for kind, table in tables.items():
        csv = folder / f"reference-{kind}.csv"
        write_csv(table, csv)
        references[kind] = inverse(pardyn, robot, csv, folder / f"reference-{kind}.parquet")
    # Widening is exact but rounding to float32 is not: the f32 reference
    # must differ from the f64 one, or the f32 case would prove nothing.
    assert not references["f32"].column("tau_1").equals(references["f64"].column("tau_1"))

    def pyarrow_case(kind: str, **options):
        def write(path: Path):
            pq.write_table(tables[kind], path, **options)
        return write

    def polars_case(**options):
        def write(path: Path):
            pl.from_arrow(tables["f64"]).write_parquet(path, **options)
        return write

    def pandas_case(index: bool, **options):
        # pyarrow-backed columns keep the null cell a null; numpy-backed
        # ones would turn it into NaN, which is another status.
        def write(path: Path):
            frame = tables["f64"].to_pandas(types_mapper=pd.ArrowDtype)
            if index:
                frame = frame.set_index("id")
            frame.to_parquet(path, **options)
            names = pq.read_schema(path).names
            assert names[-1] == "id" and b"pandas" in pq.read_schema(path).metadata, names
        return write

    spark = {}

    def spark_case(**options):
        # Spark reads the pyarrow file and writes three parts, each a range
        # of ids; the output is compared by id, whatever the parts' order.
        def write(path: Path):
            if "session" not in spark:
                spark["session"] = (SparkSession.builder.master("local[1]")
                                    .config("spark.ui.enabled", "false")
                                    .config("spark.sql.shuffle.partitions", "3")
                                    .getOrCreate())
                spark["session"].sparkContext.setLogLevel("ERROR")
            source = folder / "spark-source.parquet"
            pq.write_table(tables["f64"], source)
            frame = spark["session"].read.parquet(str(source))
            writer = frame.repartitionByRange(3, "id").sortWithinPartitions("id").write
            for key, value in options.items():
                writer = writer.option(key, value)
            writer.parquet(str(path))
            names = sorted(p.name for p in path.iterdir())
            assert "_SUCCESS" in names and any(n.endswith(".crc") for n in names), names
            suffix = {"lz4": ".lz4hadoop.parquet"}.get(options.get("compression"), ".snappy.parquet")
            assert len(list(path.glob(f"part-*{suffix}"))) == 3, names
        return write

    def duckdb_file(path: Path):
        con = duckdb.connect()
        con.register("states", tables["f64"])
        con.execute(f"COPY states TO '{path}' (FORMAT parquet)")

    def duckdb_hive(path: Path):
        # Four partitions; DuckDB drops the partition column from the files
        # (it is in the folder names), so the files hold exactly the states.
        con = duckdb.connect()
        con.register("states", tables["f64"])
        con.execute(
            f"COPY (SELECT *, id % 4 AS part FROM states) TO '{path}' "
            "(FORMAT parquet, PARTITION_BY (part))")
        parts = sorted(path.rglob("*.parquet"))
        assert len(parts) == 4 and all(p.parent.name.startswith("part=") for p in parts), parts

    # Each case: a name, which states, how they are written, and the codec
    # and rows per row group the writer must have used (so that a tool's
    # changed default cannot turn a case into another one unnoticed; None
    # where the tool splits the rows as it likes).
    cases = [
        ("pyarrow default (snappy)", "f64", pyarrow_case("f64"), "SNAPPY", 1000),
        ("pyarrow gzip", "f64", pyarrow_case("f64", compression="gzip"), "GZIP", 1000),
        ("pyarrow brotli", "f64", pyarrow_case("f64", compression="brotli"), "BROTLI", 1000),
        ("pyarrow lz4", "f64", pyarrow_case("f64", compression="lz4"), "LZ4", 1000),
        ("pyarrow zstd", "f64", pyarrow_case("f64", compression="zstd"), "ZSTD", 1000),
        ("pyarrow none", "f64", pyarrow_case("f64", compression="none"), "UNCOMPRESSED", 1000),
        ("pyarrow v2 pages, dictionary", "f64",
         pyarrow_case("f64", data_page_version="2.0", use_dictionary=True), "SNAPPY", 1000),
        ("pyarrow v1 pages, no dictionary", "f64",
         pyarrow_case("f64", data_page_version="1.0", use_dictionary=False), "SNAPPY", 1000),
        ("pyarrow v2 pages, byte-stream-split, zstd", "f64",
         pyarrow_case("f64", data_page_version="2.0", use_dictionary=False,
                      use_byte_stream_split=True, compression="zstd"), "ZSTD", 1000),
        ("pyarrow row groups of 7 rows, pages of 64 bytes", "f64",
         pyarrow_case("f64", row_group_size=7, data_page_size=64), "SNAPPY", 7),
        ("pyarrow float32 state columns", "f32", pyarrow_case("f32"), "SNAPPY", 1000),
        ("pyarrow float32, v2 pages, dictionary, row groups of 7", "f32",
         pyarrow_case("f32", data_page_version="2.0", use_dictionary=True, row_group_size=7), "SNAPPY", 7),
        ("pyarrow int32 and int64 state columns", "int", pyarrow_case("int"), "SNAPPY", 1000),
        ("pyarrow integers, v2 pages, dictionary, gzip", "int",
         pyarrow_case("int", data_page_version="2.0", use_dictionary=True, compression="gzip"), "GZIP", 1000),
        ("polars default", "f64", polars_case(), "ZSTD", 1000),
        ("polars lz4", "f64", polars_case(compression="lz4"), "LZ4", 1000),
        ("polars snappy, row groups of 7", "f64", polars_case(compression="snappy", row_group_size=7), "SNAPPY", 7),
        ("duckdb COPY TO a file (default)", "f64", duckdb_file, "SNAPPY", 1000),
        ("duckdb COPY PARTITION_BY, a Hive-partitioned folder", "f64", duckdb_hive, "SNAPPY", 250),
        ("pandas to_parquet (default), pyarrow-backed columns", "f64",
         pandas_case(False), "SNAPPY", 1000),
        ("pandas to_parquet, its index a column, gzip", "f64",
         pandas_case(True, compression="gzip"), "GZIP", 1000),
        ("Spark write.parquet (default), three parts, _SUCCESS and .crc files", "f64",
         spark_case(), "SNAPPY", None),
        # pyarrow names the codec of parquet-mr's Hadoop-framed LZ4 (the
        # format's deprecated LZ4 id) "UNKNOWN"; Spark names the parts
        # `*.lz4hadoop.parquet`, which spark_case checks.
        ("Spark write.parquet, lz4 (Hadoop framing)", "f64",
         spark_case(compression="lz4"), "UNKNOWN", None),
    ]
    # The cases that write a folder (a dataset) rather than a file.
    folders = {duckdb_hive} | {write for name, _, write, _, _ in cases if name.startswith("Spark")}
    for n, (name, kind, write, codec, group_rows) in enumerate(cases):
        def body(n=n, kind=kind, write=write, codec=codec, group_rows=group_rows):
            path = folder / (f"case-{n}" if write in folders else f"case-{n}.parquet")
            write(path)
            for part in sorted(path.rglob("[!.]*.parquet")) if path.is_dir() else [path]:
                meta = pq.ParquetFile(part).metadata
                assert meta.row_group(0).column(0).compression == codec, (
                    part, meta.row_group(0).column(0).compression)
                assert group_rows is None or meta.row_group(0).num_rows == group_rows, (
                    part, meta.row_group(0).num_rows)
            got = inverse(pardyn, robot, path, folder / f"out-{n}.parquet")
            assert_same_efforts(got, references[kind])
        check(name, body)

    def parts_read_as_the_single_file():
        parts = folder / "out-parts"
        done = subprocess.run(
            [pardyn, "inverse", "--robot", robot, "--states", str(folder / "reference-f64.csv"),
             "--out", str(parts), "-q", "--part-rows", str(PART_ROWS)],
            capture_output=True, text=True)
        assert done.returncode == 3, f"exit {done.returncode}\n{done.stderr}"
        names = sorted(p.name for p in parts.iterdir())
        assert names == [f"part-{k:06}.parquet" for k in range(math.ceil(ROWS / PART_ROWS))], names
        single = pq.read_table(folder / "reference-f64.parquet")
        glob = str(parts / "*.parquet")
        read = {
            "pyarrow": pq.read_table(parts),
            "polars": pl.read_parquet(glob).to_arrow(),
            # DuckDB keeps the files' and their rows' order by default.
            "DuckDB": duckdb.sql(f"select * from read_parquet('{glob}')").to_arrow_table(),
        }
        for tool, table in read.items():
            assert table.column_names == single.column_names, (tool, table.column_names)
            for name in single.column_names:
                got, want = table.column(name), single.column(name)
                if pa.types.is_floating(want.type):
                    # Bit for bit, NaN included.
                    (gn, gv), (wn, wv) = bits(got), bits(want)
                    assert (gn == wn).all() and (gv == wv).all(), f"{tool}: {name}"
                else:
                    assert got.to_pylist() == want.to_pylist(), f"{tool}: {name}"

    check("pardyn inverse --part-rows: pyarrow, polars and DuckDB read the folder as the single "
          "file", parts_read_as_the_single_file)

    if "session" in spark:
        spark["session"].stop()
    return CHECKS.summary()


if __name__ == "__main__":
    sys.exit(main())
