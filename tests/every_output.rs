//! Every way of running a shipped workload writes the same files: N local
//! shards merged (N = 1, 3, 7), and a resumable run killed with SIGKILL at
//! several moments and then resumed, give byte-identical files to a plain
//! run, for every output (envelopes, workspace, samples, capacity, drives,
//! simulation) and every plot.

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::support::{assert_same_files, files_under, ok, root, run, s, spawn_quiet, tmp};

fn shipped_workloads() -> Vec<PathBuf> {
    let mut w: Vec<PathBuf> = std::fs::read_dir(root().join("workloads"))
        .expect("workloads/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        // Design studies run with `pardyn design` (tests/design.rs).
        .filter(|p| {
            let text = std::fs::read_to_string(p).expect("workload");
            !text.lines().any(|l| l.trim() == "[design]")
        })
        .collect();
    w.sort();
    assert!(w.len() >= 6, "{w:?}");
    w
}

fn plain(w: &Path, out: &Path) {
    ok(run(&["run", s(w), "--out", s(out), "-q", "--samples"]));
}

#[test]
fn shards_merged_write_the_files_of_a_plain_run_for_every_shipped_workload() {
    let dir = tmp();
    for w in shipped_workloads() {
        let name = w.file_stem().and_then(|n| n.to_str()).expect("name");
        let reference = dir.path().join(name).join("plain");
        plain(&w, &reference);
        let written = files_under(&reference);
        for table in ["envelopes.parquet", "samples.parquet"] {
            assert!(written.contains(&PathBuf::from(table)), "{name}: {table}");
        }
        for n in [1u64, 3, 7] {
            let parts = dir.path().join(name).join(format!("parts-{n}"));
            for k in 0..n {
                ok(run(&[
                    "run",
                    s(&w),
                    "--out",
                    s(&parts),
                    "-q",
                    "--samples",
                    "--shard",
                    &format!("{k}/{n}"),
                ]));
            }
            let merged = dir.path().join(name).join(format!("merged-{n}"));
            ok(run(&["merge", s(&parts), "--out", s(&merged), "-q"]));
            assert_same_files(&reference, &merged);
        }
    }
}

#[test]
fn the_shipped_outputs_include_capacity_drives_and_simulation() {
    // The test above is only as strong as what the workloads write.
    let dir = tmp();
    let mut seen = std::collections::BTreeSet::new();
    for w in shipped_workloads() {
        let out = dir.path().join(w.file_stem().expect("name"));
        plain(&w, &out);
        seen.extend(files_under(&out).into_iter().filter_map(|f| {
            f.extension()
                .is_some_and(|e| e == "parquet")
                .then(|| f.display().to_string())
        }));
    }
    for table in [
        "capacity.parquet",
        "drives.parquet",
        "envelopes.parquet",
        "samples.parquet",
        "simulation.parquet",
        "workspace.parquet",
    ] {
        assert!(
            seen.contains(table),
            "no shipped workload writes {table}: {seen:?}"
        );
    }
}

#[test]
fn a_resumable_run_killed_and_resumed_writes_the_files_of_a_plain_run() {
    let dir = tmp();
    for w in shipped_workloads() {
        let name = w.file_stem().and_then(|n| n.to_str()).expect("name");
        let reference = dir.path().join(name).join("plain");
        plain(&w, &reference);
        for (i, after_ms) in [0u64, 40, 150].into_iter().enumerate() {
            let out = dir.path().join(name).join(format!("resumed-{i}"));
            let args = [
                "run",
                s(&w),
                "--out",
                s(&out),
                "-q",
                "--samples",
                "--resumable",
                "--segment-stripes",
                "1",
            ];
            let mut child = spawn_quiet(&args);
            std::thread::sleep(Duration::from_millis(after_ms));
            // SIGKILL: no handler runs, whatever was being written stays.
            let _ = child.kill();
            child.wait().expect("wait");
            ok(run(&args));
            assert_same_files(&reference, &out);
        }
    }
}
