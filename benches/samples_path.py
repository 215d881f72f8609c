#!/usr/bin/env python3
"""`pardyn run --samples` against an envelope-only run and pyarrow (issue 12).

    python3 benches/samples_path.py [--workload W.toml] [--pardyn BIN]
                                    [--threads T] [--dir DIR] [--repeat K]

On a workspace sweep (default `workloads/cluster/sweep.toml`, 10^7 poses of
the seed robot at rest) it times, on T threads (default 2):

  (e) `pardyn run` writing envelopes only;
  (s) `pardyn run --samples`, which writes every sample's row too;
  (p) pyarrow writing the same samples table (`samples.parquet` as pardyn
      wrote it, read into memory first, untimed) with the same columns,
      codec and level, row groups and dictionary choices, its thread pools
      set to T threads;

and prints them with the issue's target: (s) at most 1.3x the larger of (e)
and (p). Each time is the median of K runs (default 1), with (s)'s peak
resident memory. Needs pyarrow; build pardyn first. The samples file of the
default sweep is about 1.3 GB, held in memory once for (p); --dir chooses
where the scratch files go (default a temporary folder, removed at the end).
"""

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

try:
    import pyarrow as pa
    import pyarrow.parquet as pq
except ImportError as error:
    print(f"samples_path.py: error: {error}; pip install pyarrow", file=sys.stderr)
    sys.exit(2)

from data_path import ROOT, output_layout, run_measured


def pyarrow_write_seconds(table: pa.Table, layout: dict, out: Path, threads: int) -> float:
    pa.set_cpu_count(threads)
    pa.set_io_thread_count(threads)
    options = dict(layout)
    if options["compression"] == "zstd":
        options["compression_level"] = 1  # pardyn's default level
    start = time.perf_counter()
    pq.write_table(table, out, **options)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workload", type=Path, default=ROOT / "workloads/cluster/sweep.toml")
    parser.add_argument("--pardyn", default=str(ROOT / "target/release/pardyn"))
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--dir", type=Path, help="scratch folder (default: a temporary one)")
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    if not Path(args.pardyn).is_file():
        parser.error(f"{args.pardyn}: no such binary; build pardyn first")

    with tempfile.TemporaryDirectory(prefix="pardyn-samples-path-", dir=args.dir) as scratch:
        scratch = Path(scratch)
        command = [args.pardyn, "run", str(args.workload), "--no-plots", "--quiet",
                   "--threads", str(args.threads)]
        envelopes = [run_measured(command + ["--out", str(scratch / f"e{k}")])
                     for k in range(args.repeat)]
        samples = [run_measured(command + ["--samples", "--out", str(scratch / f"s{k}")])
                   for k in range(args.repeat)]
        path = scratch / "s0" / "samples.parquet"
        layout = output_layout(path)
        table = pq.read_table(path)
        rows, size = table.num_rows, path.stat().st_size
        pyarrow = [pyarrow_write_seconds(table, layout, scratch / "pyarrow.parquet", args.threads)
                   for _ in range(args.repeat)]
        del table

    e = statistics.median(w for w, _ in envelopes)
    s = statistics.median(w for w, _ in samples)
    p = statistics.median(pyarrow)
    peak = max(r for _, r in samples) / 1e6
    print(f"{args.workload.name}: {rows:,} sample rows, samples.parquet {size / 1e6:,.0f} MB "
          f"({layout['compression']}, row groups of {layout['row_group_size']:,}), "
          f"{args.threads} thread(s)")
    print()
    print("| | wall |")
    print("| --- | ---: |")
    print(f"| (e) `pardyn run`, envelopes only | {e:.2f} s |")
    print(f"| (s) `pardyn run --samples` | {s:.2f} s (peak RSS {peak:.0f} MB) |")
    print(f"| (p) pyarrow writing the same samples table | {p:.2f} s |")
    print()
    ratio = s / max(e, p)
    print(f"(s) / max((e), (p)) = {ratio:.2f}x (target <= 1.3x: {'met' if ratio <= 1.3 else 'not met'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
