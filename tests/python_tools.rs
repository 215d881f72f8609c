//! The Parquet outputs read back by the Python tools users reach for:
//! pyarrow, polars and DuckDB (`tests/python/test_outputs.py`), and the
//! notebook-style example `examples/notebook.py` (which also needs
//! matplotlib); the MJCF export run in MuJoCo against pardyn's own
//! forces (`tests/python/test_mjcf.py`, which needs mujoco); and state
//! files those tools write, read by `pardyn inverse`
//! (`tests/python/test_state_files.py`).
//!
//! Runs `pardyn run` on the `seed-paper` and `workspace-map` workloads (and
//! `pardyn design` on `design-seed`, checked by `tests/python/test_designs.py`) into a
//! temporary folder, then both scripts on the results. Without Python 3.11+
//! or its packages the test says `skipped: ...` on stderr and passes, unless
//! `PARDYN_REQUIRE_PYTHON=1` (as in CI), where a missing tool is a failure.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const PYTHON: &str = "python3";
const REQUIRE_VAR: &str = "PARDYN_REQUIRE_PYTHON";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn python_required() -> bool {
    std::env::var(REQUIRE_VAR).is_ok_and(|v| matches!(v.trim(), "1" | "true" | "yes"))
}

/// Says why a part is not run: visible on stderr even though the test
/// harness captures `eprintln!`, and a failure when Python is required.
fn skip(what: &str, why: &str) {
    assert!(
        !python_required(),
        "{REQUIRE_VAR} is set but {what} cannot run: {why}"
    );
    let _ = writeln!(
        std::io::stderr().lock(),
        "python_tools: skipped: {what}: {why} (set {REQUIRE_VAR}=1 to make this a failure)"
    );
}

/// `Ok(())` if `python3 -c "import <modules>"` succeeds, else why not.
fn python_has(modules: &str) -> Result<(), String> {
    let output = Command::new(PYTHON)
        .args(["-c", &format!("import {modules}")])
        .output()
        .map_err(|e| format!("cannot start `{PYTHON}`: {e}"))?;
    if output.status.success() {
        Ok(())
    } else {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let last = stderr.lines().last().unwrap_or("").trim();
        Err(format!("`{PYTHON} -c \"import {modules}\"` failed: {last}"))
    }
}

fn describe(what: &str, output: &Output) -> String {
    format!(
        "{what}: {}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// A check script succeeded and its closing line is `N passed, 0 failed`
/// with N > 0; its output is printed for the log.
fn all_passed(checks: &Output, report: &str) {
    assert!(checks.status.success(), "{report}");
    let stdout = String::from_utf8_lossy(&checks.stdout);
    let summary = stdout.lines().last().unwrap_or("");
    assert!(
        summary.ends_with(" passed, 0 failed")
            && summary
                .split(' ')
                .next()
                .is_some_and(|n| n.parse::<u32>().is_ok_and(|n| n > 0)),
        "unexpected closing line {summary:?}\n{report}"
    );
    println!("{stdout}");
}

fn pardyn_run(workload: &str, out: &Path) {
    let output = Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .current_dir(root())
        .arg("run")
        .arg(root().join("workloads").join(format!("{workload}.toml")))
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .output()
        .expect("start pardyn");
    assert!(
        output.status.success(),
        "{}",
        describe(&format!("pardyn run {workload}"), &output)
    );
}

fn python(script: &Path, args: &[&Path], scratch: &Path) -> Output {
    Command::new(PYTHON)
        .current_dir(root())
        .arg(script)
        .args(args)
        .env("PYTHONDONTWRITEBYTECODE", "1")
        // matplotlib caches fonts in its config folder; keep it out of $HOME.
        .env("MPLCONFIGDIR", scratch.join("mplconfig"))
        .env("MPLBACKEND", "Agg")
        .output()
        .unwrap_or_else(|e| panic!("start {PYTHON} {}: {e}", script.display()))
}

#[test]
fn python_tools_read_the_run_outputs() {
    // Python first: without it there is nothing to check the outputs with.
    // tomllib is the standard library's TOML reader (Python 3.11+).
    if let Err(why) = python_has("tomllib, pyarrow, polars, duckdb") {
        skip(
            "tests/python/test_outputs.py and examples/notebook.py",
            &format!("{why} (needs Python 3.11+ with pyarrow, polars, duckdb)"),
        );
        return;
    }

    let tmp = tempfile::Builder::new()
        .prefix("pardyn-python-tools-")
        .tempdir()
        .expect("temporary folder");
    let results = tmp.path().join("results");
    let seed = results.join("seed-paper");
    let map = results.join("workspace-map");
    pardyn_run("seed-paper", &seed);
    pardyn_run("workspace-map", &map);
    for file in ["envelopes.parquet", "workspace.parquet", "samples.parquet"] {
        assert!(seed.join(file).is_file(), "seed-paper did not write {file}");
    }
    for file in ["envelopes.parquet", "workspace.parquet"] {
        assert!(
            map.join(file).is_file(),
            "workspace-map did not write {file}"
        );
    }

    // The checks: three readers, units, provenance, envelopes from samples, grid.
    let checks = python(
        &root().join("tests/python/test_outputs.py"),
        &[&seed, &map],
        tmp.path(),
    );
    let report = describe("tests/python/test_outputs.py", &checks);
    all_passed(&checks, &report);

    // A design study's table, and the notebook's look at it.
    let designs = results.join("design-seed");
    let output = Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .current_dir(root())
        .args([
            "design",
            "workloads/design-seed.toml",
            "--no-plots",
            "--quiet",
            "--out",
        ])
        .arg(&designs)
        .output()
        .expect("start pardyn");
    assert!(
        output.status.success(),
        "{}",
        describe("pardyn design design-seed", &output)
    );
    let checks = python(
        &root().join("tests/python/test_designs.py"),
        &[
            &designs.join("designs.parquet"),
            &root().join("workloads/families/seed.toml"),
        ],
        tmp.path(),
    );
    let report = describe("tests/python/test_designs.py", &checks);
    assert!(checks.status.success(), "{report}");
    let stdout = String::from_utf8_lossy(&checks.stdout);
    assert_eq!(
        stdout.lines().last(),
        Some("5 passed, 0 failed"),
        "{report}"
    );

    // The example a user would run next.
    if let Err(why) = python_has("matplotlib") {
        skip(
            "examples/notebook.py",
            &format!("{why} (pip install matplotlib)"),
        );
        return;
    }
    let notebook = python(
        &root().join("examples/notebook.py"),
        &[&results],
        tmp.path(),
    );
    let report = describe("examples/notebook.py", &notebook);
    assert!(notebook.status.success(), "{report}");
    assert!(
        String::from_utf8_lossy(&notebook.stdout).contains("(d) design study 'design-seed'"),
        "the notebook's design cell did not run\n{report}"
    );
    let png = seed.join("worst-actuator.png");
    let size = std::fs::metadata(&png)
        .unwrap_or_else(|e| panic!("{}: {e}\n{report}", png.display()))
        .len();
    assert!(size > 0, "{} is empty\n{report}", png.display());
    let bytes = std::fs::read(&png).expect("read the PNG");
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG",
        png.display()
    );
    println!("{}", String::from_utf8_lossy(&notebook.stdout));

    // And it fails loudly, not with a traceback, when the results are missing.
    let empty = tmp.path().join("no-results");
    let missing = python(&root().join("examples/notebook.py"), &[&empty], tmp.path());
    let report = describe("examples/notebook.py on a missing folder", &missing);
    assert!(!missing.status.success(), "{report}");
    let stderr = String::from_utf8_lossy(&missing.stderr);
    assert!(
        stderr.contains("missing") && !stderr.contains("Traceback"),
        "{report}"
    );
}

/// The part files of a sharded run, read as one dataset per table by
/// pyarrow, polars and DuckDB (`tests/python/test_shards.py`).
#[test]
fn python_tools_read_the_shards_as_one_dataset() {
    if let Err(why) = python_has("pyarrow, polars, duckdb") {
        skip(
            "tests/python/test_shards.py",
            &format!("{why} (needs pyarrow, polars, duckdb)"),
        );
        return;
    }
    let tmp = tempfile::Builder::new()
        .prefix("pardyn-python-shards-")
        .tempdir()
        .expect("temporary folder");
    // 252 150 poses: four stripes of 65 536, so each of three shards has some.
    let robot = root().join("workloads/robots/seed.toml");
    let workload = tmp.path().join("sweep.toml");
    std::fs::write(
        &workload,
        format!(
            "name = \"shards\"\nrobot = {robot:?}\n[[workspaces]]\nname = \"g\"\n\
             x = [-0.1, 0.1, 41]\ny = [-0.1, 0.1, 41]\nz = [0.45, 0.6, 5]\nyaw = [-0.2, 0.2, 30]\n\
             [[workspaces.loads]]\nname = \"static\"\nkind = \"static\"\n"
        ),
    )
    .expect("write the workload");
    let out = tmp.path().join("out");
    for k in 0..3 {
        let output = Command::new(env!("CARGO_BIN_EXE_pardyn"))
            .arg("run")
            .arg(&workload)
            .arg("--out")
            .arg(&out)
            .args(["--shard", &format!("{k}/3"), "--segment-stripes", "1", "-q"])
            .output()
            .expect("start pardyn");
        assert!(
            output.status.success(),
            "{}",
            describe("pardyn run --shard", &output)
        );
    }
    let output = Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .arg("merge")
        .arg(&out)
        .arg("-q")
        .output()
        .expect("start pardyn");
    assert!(
        output.status.success(),
        "{}",
        describe("pardyn merge", &output)
    );
    let checks = python(
        &root().join("tests/python/test_shards.py"),
        &[&out, Path::new("3")],
        tmp.path(),
    );
    let report = describe("tests/python/test_shards.py", &checks);
    assert!(checks.status.success(), "{report}");
    let stdout = String::from_utf8_lossy(&checks.stdout);
    assert!(
        stdout.lines().last() == Some("3 passed, 0 failed"),
        "{report}"
    );
}

/// The MJCF export in MuJoCo (`tests/python/test_mjcf.py`): it loads with
/// its loops closed, its static actuator forces at home equal pardyn's,
/// and pardyn's inverse-dynamics forces drive it along the shipped
/// trajectories within the documented tolerance (docs/mjcf.md).
#[test]
fn python_mujoco_runs_the_exported_model_as_pardyn_computes_it() {
    if let Err(why) = python_has("tomllib, numpy, pyarrow, mujoco") {
        skip(
            "tests/python/test_mjcf.py",
            &format!("{why} (needs Python 3.11+ with mujoco and pyarrow)"),
        );
        return;
    }
    let tmp = tempfile::Builder::new()
        .prefix("pardyn-python-mjcf-")
        .tempdir()
        .expect("temporary folder");
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_pardyn"));
    let checks = python(
        &root().join("tests/python/test_mjcf.py"),
        &[&bin, &root(), tmp.path()],
        tmp.path(),
    );
    let report = describe("tests/python/test_mjcf.py", &checks);
    all_passed(&checks, &report);
}

/// State files as users' tools write them (pyarrow under every codec and
/// page layout, float32 and integer columns, tiny row groups; pandas;
/// polars; DuckDB, a file and a Hive-partitioned folder; Spark, a folder of
/// part files), read by `pardyn inverse` with the efforts of the same
/// values read from CSV, bit for bit; and the folder of parts `--part-rows`
/// writes, read by pyarrow, polars and DuckDB as the single file
/// (`tests/python/test_state_files.py`).
#[test]
fn python_tools_write_state_files_pardyn_inverse_reads() {
    if let Err(why) = python_has("numpy, pyarrow, pandas, polars, duckdb, pyspark") {
        skip(
            "tests/python/test_state_files.py",
            &format!("{why} (needs numpy, pyarrow, pandas, polars, duckdb, pyspark and Java)"),
        );
        return;
    }
    let tmp = tempfile::Builder::new()
        .prefix("pardyn-python-states-")
        .tempdir()
        .expect("temporary folder");
    let checks = python(
        &root().join("tests/python/test_state_files.py"),
        &[
            Path::new(env!("CARGO_BIN_EXE_pardyn")),
            &root().join("workloads/robots/seed.toml"),
            tmp.path(),
        ],
        tmp.path(),
    );
    let report = describe("tests/python/test_state_files.py", &checks);
    assert!(checks.status.success(), "{report}");
    let stdout = String::from_utf8_lossy(&checks.stdout);
    assert!(
        stdout.lines().last() == Some("24 passed, 0 failed"),
        "{report}"
    );
}
