//! Sharded and resumable runs through the command: N shards as local
//! processes merge into exactly the outputs of an unsharded run; missing,
//! duplicated, foreign and tampered shards are refused; a run killed with
//! SIGKILL, or stopped by a full disk, resumes to the same outputs.

use crate::support::{ok, pardyn, run, s, stderr, tmp};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use arrow::array::Array;
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

/// A workload of several jobs, each of several stripes (65 536 samples):
/// two payloads, a trajectory of 80 001 samples, a sweep of 100 000
/// poses with a static and a worst-case load.
fn workload(dir: &Path, samples: bool) -> PathBuf {
    stripes_workload(
        dir,
        "stripes",
        &format!(
            "[output]\nsamples = {samples}\n\
             [[payloads]]\nname = \"empty\"\nmass = 0.0\n\
             [[payloads]]\nname = \"tool\"\nmass = 0.2\ncom = [0.0, 0.0, 0.02]\n"
        ),
        "[[workspaces.loads]]\nname = \"any\"\nkind = \"worst_acceleration\"\n\
         linear = 2.0\nangular = 5.0\n",
    )
}

/// `NAME.toml` in `dir`: the seed robot with `head` (output and payloads),
/// a trajectory of 80 001 samples and a sweep of 100 000 poses with a
/// static load and `loads`.
fn stripes_workload(dir: &Path, name: &str, head: &str, loads: &str) -> PathBuf {
    let robot = Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/robots/seed.toml");
    let text = format!(
        "name = \"{name}\"\n\
         robot = {robot:?}\n\
         {head}\
         [[trajectories]]\nname = \"paper\"\nkind = \"segments\"\nrate = 20000.0\n\
         start = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0]\n\
         [[trajectories.segments]]\nduration = 4.0\nacceleration = [0.01, 0.05, 0.0, 0.0, 0.0, 0.0]\n\
         [[workspaces]]\nname = \"grid\"\nx = [-0.1, 0.1, 40]\ny = [-0.1, 0.1, 50]\n\
         z = [0.45, 0.62, 5]\nyaw = [-0.3, 0.3, 10]\n\
         [[workspaces.loads]]\nname = \"static\"\nkind = \"static\"\n\
         {loads}"
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("write the workload");
    path
}

/// A Parquet file's rows and its footer's key-value metadata.
fn read(path: &Path) -> (RecordBatch, HashMap<String, String>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).expect("parquet");
    let meta = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|e| (e.key.clone(), e.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let batches: Vec<RecordBatch> = builder
        .build()
        .expect("reader")
        .map(|b| b.expect("batch"))
        .collect();
    let batch = arrow::compute::concat_batches(&batches[0].schema(), &batches).expect("concat");
    (batch, meta)
}

/// Same column names, types and values (floats compared bit for bit
/// where valid, so sums of squares must be reduced identically).
fn assert_same_table(a: &Path, b: &Path) {
    let ((x, mx), (y, my)) = (read(a), read(b));
    assert_eq!(x.num_rows(), y.num_rows(), "{}", b.display());
    assert_eq!(x.num_columns(), y.num_columns(), "{}", b.display());
    for (i, field) in x.schema().fields().iter().enumerate() {
        assert_eq!(field.name(), y.schema().field(i).name());
        assert_eq!(
            field.metadata(),
            y.schema().field(i).metadata(),
            "unit of {}",
            field.name()
        );
        let (cx, cy) = (x.column(i), y.column(i));
        if let (Some(fx), Some(fy)) = (
            cx.as_any().downcast_ref::<arrow::array::Float64Array>(),
            cy.as_any().downcast_ref::<arrow::array::Float64Array>(),
        ) {
            for r in 0..fx.len() {
                assert_eq!(fx.is_valid(r), fy.is_valid(r), "{} row {r}", field.name());
                if fx.is_valid(r) {
                    assert_eq!(
                        fx.value(r).to_bits(),
                        fy.value(r).to_bits(),
                        "{} row {r} of {}",
                        field.name(),
                        b.display()
                    );
                }
            }
        } else {
            assert_eq!(cx, cy, "{} of {}", field.name(), b.display());
        }
    }
    for key in [
        "pardyn.workload_sha256",
        "pardyn.robot_sha256",
        "pardyn.command",
    ] {
        assert_eq!(mx.get(key), my.get(key), "{key}");
        assert!(mx.contains_key(key), "{key} missing");
    }
}

/// The unsharded reference run.
fn reference(w: &Path, dir: &Path) -> PathBuf {
    let out = dir.join("plain");
    ok(run(&["run", s(w), "--out", s(&out), "-q"]));
    out
}

fn assert_same_outputs(reference: &Path, out: &Path, tables: &[&str]) {
    for t in tables {
        assert_same_table(
            &reference.join(format!("{t}.parquet")),
            &out.join(format!("{t}.parquet")),
        );
    }
}

/// Runs shards `0..n` of `w` into `out` as concurrent processes.
fn run_shards(w: &Path, out: &Path, n: u64) {
    let children: Vec<_> = (0..n)
        .map(|k| {
            pardyn()
                .args(["run", s(w), "--out", s(out), "-q", "-j", "1"])
                .args(["--shard", &format!("{k}/{n}"), "--segment-stripes", "2"])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .expect("start a shard")
        })
        .collect();
    for c in children {
        ok(c.wait_with_output().expect("wait for a shard"));
    }
}

#[test]
fn n_shards_as_local_processes_merge_into_the_unsharded_outputs() {
    let dir = tmp();
    let w = workload(dir.path(), true);
    let plain = reference(&w, dir.path());
    for n in [1, 3, 7] {
        let out = dir.path().join(format!("shards-{n}"));
        run_shards(&w, &out, n);
        assert!(out.join("envelopes/shard=0").is_dir());
        let merged = dir.path().join(format!("merged-{n}"));
        ok(run(&["merge", s(&out), "--out", s(&merged), "-q"]));
        assert_same_outputs(&plain, &merged, &["envelopes", "workspace", "samples"]);
    }
}

/// Envelopes only, so a source's payload variants go through the payload
/// sweep together: three payloads, a trajectory and a sweep of a static
/// and a motion load, each job two stripes. Shards cut between the jobs
/// of one source (and inside them) and compute each part's variants
/// apart, yet merge into the unsharded run's envelopes bit for bit.
#[test]
fn shards_that_cut_between_payload_variants_merge_into_the_unsharded_envelopes() {
    let dir = tmp();
    let w = stripes_workload(
        dir.path(),
        "variants",
        "[payload_range]\nmass = [0.0, 0.4]\nsteps = 3\ncom = [0.0, 0.0, 0.02]\n\
         gyration = [0.05, 0.05, 0.05]\n",
        "[[workspaces.loads]]\nname = \"cruise\"\nkind = \"motion\"\n\
         twist = [0.1, 0.0, 0.0, 0.0, 0.0, 0.2]\nacceleration = [1.0, 0.0, 0.0, 0.0, 0.5, 0.0]\n",
    );
    let plain = reference(&w, dir.path());
    for n in [3, 5] {
        let out = dir.path().join(format!("shards-{n}"));
        run_shards(&w, &out, n);
        let merged = dir.path().join(format!("merged-{n}"));
        ok(run(&["merge", s(&out), "--out", s(&merged), "-q"]));
        assert_same_outputs(&plain, &merged, &["envelopes"]);
    }
}

/// A complete split of `w` into 3 shards, for the refusals below.
fn split(dir: &Path) -> PathBuf {
    let w = workload(dir, false);
    let out = dir.join("split");
    run_shards(&w, &out, 3);
    out
}

fn copy_dir(from: &Path, to: &Path) {
    for entry in std::fs::read_dir(from).expect("read_dir") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            std::fs::create_dir_all(&target).expect("mkdir");
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).expect("copy");
        }
    }
}

#[test]
fn merge_refuses_missing_duplicated_foreign_and_altered_shards() {
    let dir = tmp();
    let good = split(dir.path());
    type Spoil = fn(&Path);
    let cases: [(&str, Spoil, &str); 6] = [
        (
            "missing",
            |d| std::fs::remove_file(d.join("_pardyn/shard=1.toml")).expect("rm"),
            "shard(s) 1 of 3 missing",
        ),
        (
            "duplicated",
            |d| {
                std::fs::copy(
                    d.join("_pardyn/shard=1.toml"),
                    d.join("_pardyn/shard=2.toml"),
                )
                .map(drop)
                .expect("cp")
            },
            "duplicated shard",
        ),
        (
            "foreign workload",
            |d| {
                let path = d.join("_pardyn/shard=2.toml");
                let text = std::fs::read_to_string(&path).expect("read");
                let text = text.replacen("workload_sha256 = \"", "workload_sha256 = \"0", 1);
                std::fs::write(&path, text).expect("write")
            },
            "foreign shard",
        ),
        (
            "other split",
            |d| {
                let path = d.join("_pardyn/shard=2.toml");
                let text = std::fs::read_to_string(&path).expect("read");
                std::fs::write(&path, text.replacen("shards = 3", "shards = 4", 1)).expect("write")
            },
            "foreign shard",
        ),
        (
            "altered part",
            |d| {
                let path = d.join("envelopes/shard=1/part-000000.parquet");
                let mut bytes = std::fs::read(&path).expect("read");
                let middle = bytes.len() / 2;
                bytes[middle] ^= 1;
                std::fs::write(&path, bytes).expect("write")
            },
            "checksum mismatch",
        ),
        (
            "incomplete",
            |d| {
                let path = d.join("_pardyn/shard=0.toml");
                let text = std::fs::read_to_string(&path).expect("read");
                let cut = text.rfind("[[done]]").expect("a done segment");
                std::fs::write(&path, &text[..cut]).expect("write")
            },
            "is incomplete",
        ),
    ];
    for (what, spoil, message) in cases {
        let d = dir.path().join(what.replace(' ', "-"));
        copy_dir(&good, &d);
        spoil(&d);
        let o = run(&["merge", s(&d), "-q"]);
        assert_eq!(o.status.code(), Some(1), "{what}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(message), "{what}: {e}");
        assert!(!e.contains("panicked"), "{what}: {e}");
        assert!(
            !d.join("envelopes.parquet").exists(),
            "{what}: wrote a result"
        );
    }
    let empty = dir.path().join("empty");
    std::fs::create_dir_all(&empty).expect("mkdir");
    let o = run(&["merge", s(&empty)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no shard manifests"), "{}", stderr(&o));
    // The untouched split still merges.
    ok(run(&["merge", s(&good), "-q"]));
}

#[test]
fn the_shard_comes_from_slurm_or_kubernetes_when_not_given() {
    let dir = tmp();
    let w = workload(dir.path(), false);
    let plain = reference(&w, dir.path());
    let out = dir.path().join("env");
    for (k, vars) in [
        (
            0,
            vec![("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "1")],
        ),
        (1, vec![("JOB_COMPLETION_INDEX", "1")]),
    ] {
        let mut c = pardyn();
        c.args(["run", s(&w), "--out", s(&out), "-q"]);
        if k == 0 {
            c.env("SLURM_ARRAY_TASK_COUNT", "2");
        } else {
            c.args(["--shards", "2"]);
        }
        c.env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("JOB_COMPLETION_INDEX");
        for (var, value) in vars {
            c.env(var, value);
        }
        ok(c.output().expect("start pardyn"));
        assert!(out.join(format!("_pardyn/shard={k}.toml")).is_file());
    }
    ok(run(&["merge", s(&out), "-q"]));
    assert_same_outputs(&plain, &out, &["envelopes", "workspace"]);
}

fn done_segments(manifest: &Path) -> usize {
    std::fs::read_to_string(manifest)
        .map(|t| t.matches("[[done]]").count())
        .unwrap_or(0)
}

/// Files under `dir` whose names are not final (temporaries).
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                found.extend(temporaries(&p));
            } else if e.file_name().to_string_lossy().contains(".tmp-") {
                found.push(p);
            }
        }
    }
    found
}

#[test]
fn a_run_killed_mid_way_resumes_to_the_outputs_of_an_uninterrupted_run() {
    let dir = tmp();
    let w = workload(dir.path(), false);
    let plain = reference(&w, dir.path());
    let out = dir.path().join("resumed");
    let args = [
        "run",
        s(&w),
        "--out",
        s(&out),
        "--resumable",
        "--segment-stripes",
        "1",
        "-j",
        "1",
        "-q",
    ];
    let manifest = out.join("_pardyn/shard=0.toml");
    let mut child = crate::support::spawn_quiet(&args);
    let start = Instant::now();
    while done_segments(&manifest) < 2 {
        assert!(
            child.try_wait().expect("poll").is_none(),
            "the run ended before it could be killed"
        );
        assert!(start.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("SIGKILL");
    child.wait().expect("reap");
    let done = done_segments(&manifest);
    assert!(
        done < 8,
        "{done} segments of 8 done: killed too late to test anything"
    );
    assert!(!out.join("envelopes.parquet").exists());
    let o = ok(run(&args));
    let e = stderr(&o);
    assert!(e.contains(&format!("resumed: {done} of 8 segments")), "{e}");
    assert_same_outputs(&plain, &out, &["envelopes", "workspace"]);
    // The merged run leaves the usual files only.
    assert!(!out.join("envelopes").exists() && !out.join("_pardyn").exists());
    assert!(temporaries(&out).is_empty(), "{:?}", temporaries(&out));
}

#[test]
fn a_full_disk_stops_the_run_cleanly_and_keeps_what_was_done() {
    let dir = tmp();
    let w = workload(dir.path(), false);
    let plain = reference(&w, dir.path());
    let out = dir.path().join("full");
    let args = [
        "run",
        s(&w),
        "--out",
        s(&out),
        "--resumable",
        "--segment-stripes",
        "2",
        "-q",
    ];
    let o = pardyn()
        .args(args)
        .env(pardyn::scale::checkpoint::FAIL_SEGMENT_VAR, "2")
        .output()
        .expect("start pardyn");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("No space left on device"), "{e}");
    assert!(
        e.contains("part-000002.parquet"),
        "the message names the file: {e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    // Nothing half-written under a final name, nothing done lost.
    assert!(!out.join("envelopes/shard=0/part-000002.parquet").exists());
    assert!(!out.join("envelopes.parquet").exists());
    assert!(temporaries(&out).is_empty(), "{:?}", temporaries(&out));
    assert_eq!(done_segments(&out.join("_pardyn/shard=0.toml")), 2);
    let o = ok(run(&args));
    assert!(
        stderr(&o).contains("resumed: 2 of 4 segments"),
        "{}",
        stderr(&o)
    );
    assert_same_outputs(&plain, &out, &["envelopes", "workspace"]);
}

#[test]
fn an_output_folder_that_cannot_be_made_is_a_clear_error() {
    let dir = tmp();
    let w = workload(dir.path(), false);
    let file = dir.path().join("a-file");
    std::fs::write(&file, "not a folder").expect("write");
    let out = file.join("out");
    for extra in [&[][..], &["--shard", "0/2"][..], &["--resumable"][..]] {
        let o = pardyn()
            .args(["run", s(&w), "--out", s(&out), "-q"])
            .args(extra)
            .output()
            .expect("start pardyn");
        assert_eq!(o.status.code(), Some(1), "{extra:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("cannot create the output folder") && e.contains(s(&out)),
            "{e}"
        );
    }
    assert_eq!(
        std::fs::read_to_string(&file).expect("read"),
        "not a folder"
    );
}
