#!/usr/bin/env python3
"""The data path against the kernel and against pyarrow (issue 12's targets).

    python3 benches/data_path.py [--rows N] [--pardyn BIN] [--robot R.toml]
                                 [--dir DIR] [--kernel-samples M] [--repeat K]

On N (default 10^7) random, non-repeating valid states of the robot (the
seed robot by default: uniform within 2 cm / 0.05 rad of its home pose,
moving; no state is a copy of another), written once as a Parquet state
file (zstd, as pardyn writes), it times, on 1 and on 2 threads:

  (a) the batched kernel alone: `pardyn bench`'s batched ns per sample (on M
      states, default 10^6, in memory) times N;
  (b) pyarrow reading the input file and writing the same output table
      `pardyn inverse` writes (the same columns, compression, row groups and
      dictionary choices, taken from pardyn's own output file), with
      pyarrow's thread pools set to that many threads;
  (c) `pardyn inverse --threads T` end to end, file to file, and its peak
      resident memory (the child's own, from wait4).

and prints them with the issue's target ratios: (c) on 2 threads within
1.3x the larger of (a) and (b); (c) on 2 threads at least 1.7x faster than
on 1; peak RSS under 300 MB. Each time is the median of K runs (default 1).
Needs Python 3.11+ (tomllib) with pyarrow and numpy (which pyarrow installs); build
pardyn first (`cargo test --release --no-run` or `cargo build --release`).
The scratch files take roughly 0.7 KB per row (about 7 GB at 10^7): --dir chooses
where (default a temporary folder, removed at the end).
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

try:
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq
except ImportError as error:
    print(f"data_path.py: error: {error}; pip install pyarrow", file=sys.stderr)
    sys.exit(2)

ROOT = Path(__file__).resolve().parent.parent
STATE_COLUMNS = ["x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz",
                 "wx", "wy", "wz", "ax", "ay", "az", "dwx", "dwy", "dwz"]
# Rows generated and written at a time, so that the generator's memory stays
# small whatever N.
WRITE_ROWS = 1 << 20
THREADS = (1, 2)


def home_pose(robot: Path) -> list[float]:
    import tomllib  # Python 3.11+; only for the robot's home pose
    with open(robot, "rb") as f:
        return [float(v) for v in tomllib.load(f)["home"]]


def write_states(path: Path, rows: int, home: list[float]) -> None:
    rng = np.random.default_rng(2026)
    spread = [0.02] * 3 + [0.05] * 3
    schema = pa.schema([(name, pa.float64()) for name in STATE_COLUMNS])
    with pq.ParquetWriter(path, schema, compression="zstd", use_dictionary=False) as writer:
        for start in range(0, rows, WRITE_ROWS):
            n = min(WRITE_ROWS, rows - start)
            columns = [home[c] + rng.uniform(-spread[c], spread[c], n) for c in range(6)]
            columns += [rng.uniform(-0.2, 0.2, n) for _ in range(6)]   # twist
            columns += [rng.uniform(-2.0, 2.0, n) for _ in range(6)]   # acceleration
            writer.write_table(pa.table(dict(zip(STATE_COLUMNS, columns)), schema=schema),
                               row_group_size=131_072)


def kernel_ns(pardyn: str, robot: Path, samples: int, threads: int) -> float:
    done = subprocess.run(
        [pardyn, "bench", "--robot", str(robot), "--samples", str(samples),
         "--threads", str(threads), "--json"],
        capture_output=True, text=True, check=True)
    return float(json.loads(done.stdout)["batched_ns_per_sample"])


# Runs a command and prints its wall seconds, its peak RSS in KiB and its
# exit code. It runs in a fresh interpreter because Linux counts in a
# child's peak RSS the memory of the process it was forked from (this one
# holds a whole output table); a fresh interpreter's ~10 MB is below any
# figure measured here.
MEASURE = """
import json, resource, subprocess, sys, time
start = time.perf_counter()
done = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
print(json.dumps({"wall": time.perf_counter() - start, "code": done.returncode,
                  "stderr": done.stderr,
                  "maxrss": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


def run_measured(command: list[str]) -> tuple[float, int]:
    """Wall seconds and peak RSS (bytes) of one run of `command`."""
    done = subprocess.run([sys.executable, "-c", MEASURE, *command],
                          capture_output=True, text=True, check=True)
    result = json.loads(done.stdout)
    if result["code"] != 0:
        raise SystemExit(f"{' '.join(command)}: exit {result['code']}\n{result['stderr']}")
    return result["wall"], result["maxrss"] * 1024  # ru_maxrss is in KiB on Linux


def output_layout(path: Path) -> dict:
    """What pardyn's output file used, so that pyarrow writes it the same way."""
    meta = pq.ParquetFile(path).metadata
    first = meta.row_group(0)
    dictionary = [first.column(i).path_in_schema for i in range(meta.num_columns)
                  if any("DICTIONARY" in e for e in first.column(i).encodings)]
    codec = first.column(0).compression.lower()
    return {
        "compression": "none" if codec == "uncompressed" else codec,
        "row_group_size": first.num_rows,
        "use_dictionary": dictionary,
    }


def pyarrow_seconds(states: Path, output: pa.Table, layout: dict, out: Path,
                    threads: int) -> float:
    pa.set_cpu_count(threads)
    pa.set_io_thread_count(threads)
    start = time.perf_counter()
    table = pq.read_table(states, use_threads=True)
    read = time.perf_counter() - start
    assert table.num_rows == output.num_rows
    del table
    start = time.perf_counter()
    options = dict(layout)
    if options["compression"] == "zstd":
        options["compression_level"] = 1  # pardyn's default level
    pq.write_table(output, out, **options)
    return read + time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rows", type=int, default=10_000_000)
    parser.add_argument("--pardyn", default=str(ROOT / "target/release/pardyn"))
    parser.add_argument("--robot", type=Path, default=ROOT / "workloads/robots/seed.toml")
    parser.add_argument("--dir", type=Path, help="scratch folder (default: a temporary one)")
    parser.add_argument("--kernel-samples", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    if not Path(args.pardyn).is_file():
        parser.error(f"{args.pardyn}: no such binary; build pardyn first")

    with tempfile.TemporaryDirectory(prefix="pardyn-data-path-", dir=args.dir) as scratch:
        scratch = Path(scratch)
        states = scratch / "states.parquet"
        start = time.perf_counter()
        write_states(states, args.rows, home_pose(args.robot))
        print(f"{args.rows:,} states written in {time.perf_counter() - start:.1f} s "
              f"({states.stat().st_size / 1e6:,.0f} MB)", file=sys.stderr)

        times: dict[str, dict[int, float]] = {"a": {}, "b": {}, "c": {}}
        rss: dict[int, int] = {}
        out = scratch / "out.parquet"
        for threads in THREADS:
            runs = [run_measured([args.pardyn, "inverse", "--robot", str(args.robot),
                                  "--states", str(states), "--out", str(out),
                                  "--threads", str(threads), "--quiet"])
                    for _ in range(args.repeat)]
            times["c"][threads] = statistics.median(w for w, _ in runs)
            rss[threads] = max(r for _, r in runs)
            times["a"][threads] = statistics.median(
                kernel_ns(args.pardyn, args.robot, args.kernel_samples, threads)
                for _ in range(args.repeat)) * 1e-9 * args.rows
            print(f"{threads} thread(s): (a) and (c) done", file=sys.stderr)

        output = pq.read_table(out)
        assert output.num_rows == args.rows
        statuses = output.column("status").value_counts().to_pylist()
        layout = output_layout(out)
        for threads in THREADS:
            times["b"][threads] = statistics.median(
                pyarrow_seconds(states, output, layout, scratch / "pyarrow.parquet", threads)
                for _ in range(args.repeat))
        del output

    counts = ", ".join(f"{s['values']}: {s['counts']:,}" for s in statuses)
    print(f"pardyn inverse, {args.rows:,} random states of {args.robot.name}; statuses {counts}")
    print(f"output as pardyn writes it: {layout['compression']}, row groups of "
          f"{layout['row_group_size']:,}, dictionary on {len(layout['use_dictionary'])} column(s)")
    print()
    print("| | 1 thread | 2 threads |")
    print("| --- | ---: | ---: |")
    names = {"a": "(a) batched kernel alone", "b": "(b) pyarrow read + write",
             "c": "(c) pardyn inverse, end to end"}
    for key, name in names.items():
        print(f"| {name} | {times[key][1]:.2f} s | {times[key][2]:.2f} s |")
    print(f"| (c) peak RSS | {rss[1] / 1e6:.0f} MB | {rss[2] / 1e6:.0f} MB |")
    print()
    bound = max(times["a"][2], times["b"][2])
    ratio = times["c"][2] / bound
    scaling = times["c"][1] / times["c"][2]
    peak = max(rss.values()) / 1e6
    print("| target | measured | met |")
    print("| --- | ---: | --- |")
    print(f"| (c) 2 threads <= 1.3x max((a), (b)) 2 threads | {ratio:.2f}x | "
          f"{'yes' if ratio <= 1.3 else 'no'} |")
    print(f"| (c) 1 thread / (c) 2 threads >= 1.7 | {scaling:.2f}x | "
          f"{'yes' if scaling >= 1.7 else 'no'} |")
    print(f"| peak RSS < 300 MB | {peak:.0f} MB | {'yes' if peak < 300 else 'no'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
