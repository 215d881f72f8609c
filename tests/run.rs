//! Workload runs: results independent of threads and chunking, the same
//! kernel as `pardyn inverse`, envelopes that follow from the samples.

use std::path::{Path, PathBuf};

use arrow::array::{Array, Float64Array, StringArray, UInt32Array};
use arrow::record_batch::RecordBatch;

use pardyn::exec::RunOptions;
use pardyn::exec::RunSummary;
use pardyn::pipeline::run_workload;
use pardyn::workload::Workload;
use pardyn::{inverse_dynamics, State, Status};

use crate::support::read_parquet;

fn workload(name: &str) -> Workload {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("workloads")
        .join(name);
    Workload::from_file(&path, &pardyn::io::TableFiles).unwrap_or_else(|e| panic!("{e}"))
}

fn run(w: &Workload, dir: &Path, threads: usize, chunk: usize) -> Vec<PathBuf> {
    run_with(w, dir, threads, chunk, true).files
}

/// A plain run, writing the per-sample tables too if `records`.
fn run_with(w: &Workload, dir: &Path, threads: usize, chunk: usize, records: bool) -> RunSummary {
    let options = RunOptions {
        out_dir: dir.to_path_buf(),
        chunk,
        samples: records,
        workspace: records,
        simulations: false,
        stop: None,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| run_workload(w, &options, &|_| {}))
        .expect("run")
}

fn f64s<'a>(b: &'a RecordBatch, name: &str) -> &'a Float64Array {
    b.column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .as_any()
        .downcast_ref::<Float64Array>()
        .expect("f64 column")
}

/// The state columns of `rows` of a samples table, and the batched
/// kernel's results on them.
fn kernel_on_rows(
    w: &Workload,
    b: &RecordBatch,
    rows: &[usize],
) -> (Vec<Vec<f64>>, pardyn::kernel::KernelOutput) {
    let columns: Vec<Vec<f64>> = State::COLUMNS
        .iter()
        .map(|name| rows.iter().map(|r| f64s(b, name).value(*r)).collect())
        .collect();
    let model = pardyn::kernel::KernelModel::new(&w.robot).expect("the seed robot is 6-UPS");
    let mut batched = pardyn::kernel::KernelOutput::default();
    model.inverse(
        pardyn::exec::kernel_isa(),
        std::array::from_fn(|k| columns[k].as_slice()),
        &mut batched,
    );
    (columns, batched)
}

#[test]
fn outputs_are_identical_whatever_threads_and_chunk_size() {
    let w = workload("workspace-map.toml");
    let mut w_small = w.clone();
    // A smaller grid keeps the test quick; chunk sizes below still split it unevenly.
    w_small.workspaces[0].axes[2].steps = 2;
    w_small.workspaces[0].axes[5].steps = 1;
    let seed = workload("seed-paper.toml");
    for w in [&w_small, &seed] {
        let base = tempfile::tempdir().expect("tempdir");
        let reference = run(w, base.path(), 1, 4096);
        for (threads, chunk) in [(2, 1), (2, 7), (1, 333), (2, 4096)] {
            let dir = tempfile::tempdir().expect("tempdir");
            let files = run(w, dir.path(), threads, chunk);
            assert_eq!(files.len(), reference.len());
            for (a, b) in reference.iter().zip(&files) {
                let (x, y) = (
                    std::fs::read(a).expect("read"),
                    std::fs::read(b).expect("read"),
                );
                assert!(
                    x == y,
                    "{} differs with {threads} threads, chunk {chunk}",
                    b.display()
                );
            }
        }
    }
}

/// A run that writes only envelopes keeps no per-sample records: the
/// kernel reduces each block from its lanes. Its `envelopes.parquet` is
/// the one of the run that writes every table, byte for byte, whatever
/// the threads and chunks: trajectories, sweeps whose loads the kernel
/// computes (grids reaching out of the strokes, so that lanes of one
/// batch differ in status), and a sweep with a worst-case load (records
/// kept, the condition number skipped).
#[test]
fn envelope_only_runs_write_the_envelopes_of_full_runs() {
    let mut batched = workload("workspace-map.toml");
    batched.workspaces[0]
        .loads
        .retain(|l| !matches!(l.kind, pardyn::workload::LoadKind::WorstAcceleration { .. }));
    // z up to 1.5 m: the top layer is out of the strokes.
    batched.workspaces[0].axes[2] = pardyn::workload::Axis {
        lo: 0.45,
        hi: 1.5,
        steps: 3,
    };
    let mut mixed = workload("workspace-map.toml");
    mixed.workspaces[0].axes[2].steps = 1;
    mixed.workspaces[0].axes[5].steps = 1;
    let mut failed = false;
    for w in [
        batched,
        mixed,
        workload("seed-paper.toml"),
        workload("capacity-map.toml"),
    ] {
        let full = tempfile::tempdir().expect("tempdir");
        run(&w, full.path(), 1, 4096);
        let expected = std::fs::read(full.path().join("envelopes.parquet")).expect("read");
        for (threads, chunk) in [(1, 4096), (2, 7)] {
            let dir = tempfile::tempdir().expect("tempdir");
            let summary = run_with(&w, dir.path(), threads, chunk, false);
            assert_eq!(summary.files.len(), 1, "{}", w.name);
            failed |= summary.envelopes.iter().any(|e| e.ok() < e.samples());
            let got = std::fs::read(dir.path().join("envelopes.parquet")).expect("read");
            assert!(
                got == expected,
                "{}: envelopes differ with {threads} threads, chunk {chunk}",
                w.name
            );
        }
    }
    assert!(
        failed,
        "no sample failed: the lanes' statuses were not mixed"
    );
}

/// A run that writes only envelopes takes a workload's payload variants
/// through the payload sweep, a source at a time (`tau_0 + J_p^T Y pi_v`
/// from the robot without payload): the envelopes of the run that
/// evaluates each payload on its own, to rounding. Statuses, rates and
/// strokes come from the same geometry, so they are equal exactly; the
/// efforts' statistics to 1e-12 of the actuator's peak |tau| (the sum of
/// squares: of its square times the samples); a peak's place is the
/// sample whose |tau| is the peak to that rounding (a tie between
/// samples may be broken the other way). Threads and chunks change no
/// bit, and a source with a worst-case load stays on the payloads' own
/// robots (the 6-RUS's box).
#[test]
fn envelope_only_runs_of_payload_variants_agree_with_full_runs() {
    for name in ["sizing-industrial.toml", "rus.toml"] {
        let w = workload(name);
        assert!(w.payloads.len() > 1, "{name}: payload variants");
        let full_dir = tempfile::tempdir().expect("tempdir");
        let full = run_with(&w, full_dir.path(), 2, 4096, true);
        let samples = read_parquet(&full_dir.path().join("samples.parquet"));
        let case_ids = samples
            .column_by_name("case_id")
            .expect("case_id")
            .as_any()
            .downcast_ref::<UInt32Array>()
            .expect("u32")
            .clone();
        let mut bytes = None;
        for (threads, chunk) in [(1, 4096), (2, 300)] {
            let dir = tempfile::tempdir().expect("tempdir");
            let swept = run_with(&w, dir.path(), threads, chunk, false);
            let got = std::fs::read(dir.path().join("envelopes.parquet")).expect("read");
            match &bytes {
                None => bytes = Some(got),
                Some(first) => assert!(got == *first, "{name}: threads and chunks changed bits"),
            }
            for (c, (a, b)) in full.envelopes.iter().zip(&swept.envelopes).enumerate() {
                assert_eq!(a.counts, b.counts, "{name} case {c}");
                for (i, (x, y)) in a.actuators.iter().zip(&b.actuators).enumerate() {
                    let at = format!("{name} case {c} actuator {}", i + 1);
                    assert_eq!(
                        (x.peak_abs_qd, x.q_min, x.q_max),
                        (y.peak_abs_qd, y.q_min, y.q_max),
                        "{at}"
                    );
                    let scale = x.peak_abs_tau.max(1e-300);
                    let close = |p: f64, q: f64, unit: f64| (p - q).abs() <= 1e-12 * unit;
                    assert!(close(x.min_tau, y.min_tau, scale), "{at}: min");
                    assert!(close(x.max_tau, y.max_tau, scale), "{at}: max");
                    assert!(close(x.peak_abs_tau, y.peak_abs_tau, scale), "{at}: peak");
                    let n = a.ok() as f64;
                    assert!(
                        close(x.sum_sq_tau, y.sum_sq_tau, n * scale * scale),
                        "{at}: sum of squares {} {}",
                        x.sum_sq_tau,
                        y.sum_sq_tau
                    );
                    let power = (x.peak_abs_qd * scale).max(1e-300);
                    assert!(close(x.peak_power, y.peak_power, power), "{at}: power");
                    let bits =
                        |p: &pardyn::envelope::Place| (p.t.to_bits(), p.pose.map(f64::to_bits));
                    if bits(&x.peak_place) != bits(&y.peak_place) {
                        // Both places' samples reach the peak.
                        let tau = f64s(&samples, &format!("tau_{}", i + 1));
                        let t = f64s(&samples, "t");
                        let at_place = |p: &pardyn::envelope::Place| {
                            let case = &full.plan.cases[c];
                            if let pardyn::plan::Source::Workspace(k) = case.source {
                                // A grid pose under its load.
                                let mut x = [0.0; 18];
                                x[..6].copy_from_slice(&p.pose);
                                let load = &w.workspaces[k].loads[case.load.expect("a load")];
                                let state =
                                    pardyn::exec::load_state(&State::from_array(&x), &load.kind);
                                let robot = w.robot.with_payload(w.payloads[case.payload].body);
                                return inverse_dynamics(&robot, &state).tau[i].abs();
                            }
                            (0..samples.num_rows())
                                .find(|&r| {
                                    case_ids.value(r) == c as u32
                                        && t.value(r).to_bits() == p.t.to_bits()
                                })
                                .map(|r| tau.value(r).abs())
                                .unwrap_or_else(|| panic!("{at}: no sample at the place"))
                        };
                        assert!(
                            close(at_place(&y.peak_place), x.peak_abs_tau, scale),
                            "{at}: place"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn an_interrupted_run_leaves_no_file_behind() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let w = workload("seed-paper.toml");
    let dir = tempfile::tempdir().expect("tempdir");
    let options = RunOptions {
        out_dir: dir.path().to_path_buf(),
        chunk: 16,
        samples: true,
        workspace: true,
        simulations: false,
        stop: Some(Arc::new(AtomicBool::new(true))),
    };
    let result = run_workload(&w, &options, &|_| {});
    assert!(matches!(result, Err(pardyn::exec::RunError::Interrupted)));
    let left: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert!(left.is_empty(), "nothing left: {left:?}");
}

/// `pardyn run` computes trajectories through the batched kernel, as
/// `pardyn inverse` does: its samples are bit-equal to the kernel's on the
/// same states, and within 1e-12 of the scalar reference.
#[test]
fn trajectory_samples_equal_inverse_dynamics_of_their_states() {
    let w = workload("seed-paper.toml");
    let dir = tempfile::tempdir().expect("tempdir");
    run(&w, dir.path(), 2, 64);
    let b = read_parquet(&dir.path().join("samples.parquet"));
    let case = b
        .column_by_name("case_id")
        .and_then(|c| c.as_any().downcast_ref::<UInt32Array>())
        .expect("case_id");
    let status = b
        .column_by_name("status")
        .and_then(|c| c.as_any().downcast_ref::<StringArray>())
        .expect("status");
    let rows: Vec<usize> = (0..b.num_rows()).filter(|r| case.value(*r) == 0).collect();
    let (columns, batched) = kernel_on_rows(&w, &b, &rows);
    let mut checked = 0;
    for (j, r) in rows.iter().copied().enumerate() {
        let x: [f64; 18] = std::array::from_fn(|k| columns[k][j]);
        let expected = inverse_dynamics(&w.robot, &State::from_array(&x));
        assert_eq!(status.value(r), expected.status.as_str());
        assert_eq!(batched.status[j], expected.status);
        let scale = expected.tau.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
        for i in 0..6 {
            let tau = f64s(&b, &format!("tau_{}", i + 1)).value(r);
            assert_eq!(tau.to_bits(), batched.tau[i][j].to_bits(), "row {r}");
            assert!((tau - expected.tau[i]).abs() <= 1e-12 * scale, "row {r}");
        }
        checked += 1;
    }
    assert_eq!(checked, 401, "the paper's trajectory at 100 Hz over 4 s");
}

#[test]
fn envelopes_follow_from_the_samples() {
    let w = workload("seed-paper.toml");
    let dir = tempfile::tempdir().expect("tempdir");
    run(&w, dir.path(), 2, 50);
    let s = read_parquet(&dir.path().join("samples.parquet"));
    let e = read_parquet(&dir.path().join("envelopes.parquet"));
    let case = s
        .column_by_name("case_id")
        .and_then(|c| c.as_any().downcast_ref::<UInt32Array>())
        .expect("case_id");
    let e_case = e
        .column_by_name("case_id")
        .and_then(|c| c.as_any().downcast_ref::<UInt32Array>())
        .expect("case_id");
    let actuator = e.column_by_name("actuator").expect("actuator");
    let actuator =
        arrow::compute::cast(actuator, &arrow::datatypes::DataType::UInt32).expect("cast");
    let actuator = actuator
        .as_any()
        .downcast_ref::<UInt32Array>()
        .expect("u32");
    for row in 0..e.num_rows() {
        let (c, i) = (e_case.value(row), actuator.value(row) as usize);
        let tau = f64s(&s, &format!("tau_{i}"));
        let qd = f64s(&s, &format!("qd_{i}"));
        let rows: Vec<usize> = (0..s.num_rows())
            .filter(|&r| case.value(r) == c && tau.is_valid(r))
            .collect();
        assert!(!rows.is_empty());
        let max = rows
            .iter()
            .map(|&r| tau.value(r))
            .fold(f64::NEG_INFINITY, f64::max);
        let min = rows
            .iter()
            .map(|&r| tau.value(r))
            .fold(f64::INFINITY, f64::min);
        let peak = rows.iter().map(|&r| tau.value(r).abs()).fold(0.0, f64::max);
        let rms =
            (rows.iter().map(|&r| tau.value(r).powi(2)).sum::<f64>() / rows.len() as f64).sqrt();
        let power = rows
            .iter()
            .map(|&r| (tau.value(r) * qd.value(r)).abs())
            .fold(0.0, f64::max);
        assert_eq!(f64s(&e, "max_tau").value(row), max);
        assert_eq!(f64s(&e, "min_tau").value(row), min);
        assert_eq!(f64s(&e, "peak_abs_tau").value(row), peak);
        assert!((f64s(&e, "rms_tau").value(row) - rms).abs() <= 1e-12 * rms);
        assert!((f64s(&e, "peak_power").value(row) - power).abs() <= 1e-12 * power);
    }
}

/// A regression pin of the shipped seed robot through `pardyn run` (see
/// `regression_pin_seed_robot_holds_1_65_n_per_actuator_at_home`).
#[test]
fn regression_pin_the_paper_static_case_gives_six_times_1_65_n() {
    let w = workload("seed-paper.toml");
    let dir = tempfile::tempdir().expect("tempdir");
    run(&w, dir.path(), 1, 4096);
    let e = read_parquet(&dir.path().join("envelopes.parquet"));
    let source = e
        .column_by_name("source")
        .and_then(|c| c.as_any().downcast_ref::<StringArray>())
        .expect("source");
    let rows: Vec<usize> = (0..e.num_rows())
        .filter(|&r| source.value(r) == "home")
        .collect();
    assert_eq!(rows.len(), 6);
    for r in rows {
        let peak = f64s(&e, "peak_abs_tau").value(r);
        assert!((peak - 1.65).abs() < 1e-9 * 1.65, "{peak}");
    }
}

#[test]
fn the_paper_trajectory_ends_at_4_cm_and_40_cm() {
    let w = workload("seed-paper.toml");
    let t = &w.trajectories[0];
    let (time, s) = t.sample(t.sample_count() - 1);
    assert_eq!(time, 4.0);
    assert!((s.position.x - 0.04).abs() < 1e-12 && (s.position.y - 0.40).abs() < 1e-12);
    assert!(s.velocity.x.abs() < 1e-12 && (s.velocity.y - 0.2).abs() < 1e-12);
    let out = inverse_dynamics(&w.robot, &s);
    assert_eq!(
        out.status,
        Status::Ok,
        "the seed robot keeps the paper's path in stroke"
    );
}

/// A sweep evaluates each load with the model it allows: in
/// `workloads/workspace-map.toml` the `static` load goes through the
/// batched kernel (bit-equal to it) although the same sweep has a
/// `worst_acceleration` load, which the scalar engine computes.
#[test]
fn each_sweep_load_takes_the_batched_kernel_unless_it_is_a_worst_case() {
    let w = workload("workspace-map.toml");
    assert!(w.workspaces[0]
        .loads
        .iter()
        .any(|l| matches!(l.kind, pardyn::workload::LoadKind::WorstAcceleration { .. })));
    let dir = tempfile::tempdir().expect("tempdir");
    run(&w, dir.path(), 2, 64);
    let plan = pardyn::plan::Plan::new(&w);
    let load = |c: &pardyn::plan::Case| c.load.map(|l| w.workspaces[0].loads[l].name.as_str());
    let static_case = plan
        .cases
        .iter()
        .find(|c| load(c) == Some("static"))
        .expect("a static load")
        .id;
    let b = read_parquet(&dir.path().join("samples.parquet"));
    let case = b
        .column_by_name("case_id")
        .and_then(|c| c.as_any().downcast_ref::<UInt32Array>())
        .expect("case_id");
    let rows: Vec<usize> = (0..b.num_rows())
        .filter(|r| case.value(*r) == static_case)
        .collect();
    assert!(rows.len() > 100, "{} static rows", rows.len());
    let (_, batched) = kernel_on_rows(&w, &b, &rows);
    let mut ok = 0;
    for (j, r) in rows.iter().copied().enumerate() {
        if batched.status[j] != Status::Ok {
            continue;
        }
        for i in 0..6 {
            let tau = f64s(&b, &format!("tau_{}", i + 1)).value(r);
            assert_eq!(tau.to_bits(), batched.tau[i][j].to_bits(), "row {r}");
        }
        ok += 1;
    }
    assert!(ok > 100, "{ok} ok static rows");
}
