//! Simulation of the direct model: convergence of the integrators on the
//! seed robot, Fig. 3's forces giving back Fig. 2's trajectory, stop
//! statuses, and `pardyn simulate` on the shipped workload.

use crate::support::root;
use std::path::Path;
use std::process::Command;

use arrow::array::{Array, Float64Array, StringArray};
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use pardyn::kinematics::robot_geometry;
use pardyn::math::LEGS;
use pardyn::simulate::{
    deviation, simulate, Actuation, ForceProgram, ForceTable, Gains, Instant, Method, Outcome,
    PlantView, Program, Record, Settings,
};
use pardyn::workload::Workload;
use pardyn::{inverse_dynamics, Robot, State, Status};

fn seed_text() -> String {
    std::fs::read_to_string(root().join("workloads/robots/seed.toml")).expect("seed robot")
}

fn seed() -> Robot {
    Robot::from_toml_str(&seed_text(), Path::new("seed.toml")).expect("seed robot")
}

fn paper() -> Workload {
    Workload::from_file(
        &root().join("workloads/seed-paper.toml"),
        &pardyn::io::TableFiles,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn home() -> State {
    State::at_rest(
        nalgebra::Vector3::new(0.0, 0.0, 0.533),
        nalgebra::Vector3::zeros(),
    )
}

fn dopri(tolerance: f64) -> Method {
    Method::DormandPrince {
        relative: tolerance,
        absolute: tolerance,
        initial_step: 1e-3,
        max_step: 0.1,
    }
}

fn settings(duration: f64, method: Method) -> Settings {
    Settings {
        duration,
        rate: 50.0,
        method,
        stop_resolution: 1e-7,
    }
}

/// Legs as springs about their length at home, preloaded with the static
/// force: `tau_i = 1.65 - k (q_i - q0_i)`. Conservative, and stable where
/// constant forces alone are not (see the error experiment).
pub struct Springs {
    pub stiffness: f64,
    pub rest: [f64; LEGS],
    pub preload: f64,
}

impl Springs {
    pub fn seed(stiffness: f64) -> Self {
        let q = robot_geometry(&seed(), &home()).q;
        Self {
            stiffness,
            rest: q,
            preload: 1.65,
        }
    }
}

impl Actuation for Springs {
    fn efforts(&mut self, _: Instant, plant: &PlantView<'_>) -> Result<[f64; LEGS], Status> {
        Ok(std::array::from_fn(|i| {
            self.preload - self.stiffness * (plant.q[i] - self.rest[i])
        }))
    }
}

/// A displaced, moving start from which the springs make the platform swing.
pub fn swinging_start() -> State {
    let mut s = home();
    s.position += nalgebra::Vector3::new(0.004, -0.003, 0.006);
    s.orientation = nalgebra::Vector3::new(0.02, -0.015, 0.03);
    s.velocity = nalgebra::Vector3::new(0.01, 0.02, -0.01);
    s.angular_velocity = nalgebra::Vector3::new(-0.05, 0.04, 0.1);
    s
}

fn run(robot: &Robot, actuation: &mut dyn Actuation, start: &State, s: &Settings) -> Record {
    simulate(robot, actuation, start, s).expect("valid settings")
}

/// Largest deviation (position, m; rotation, rad, scaled by 0.3 m) between
/// two records' rows.
fn difference(a: &Record, b: &Record) -> f64 {
    assert_eq!(a.rows.len(), b.rows.len());
    a.rows
        .iter()
        .zip(&b.rows)
        .map(|(x, y)| {
            assert!((x.t - y.t).abs() < 1e-12);
            let d = deviation(&x.state, &y.state);
            let v = (x.state.velocity - y.state.velocity).norm();
            (0..3)
                .map(|k| d[k].abs().max(0.3 * d[3 + k].abs()))
                .fold(v, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn rk4_converges_with_order_four_on_the_robot() {
    let robot = seed();
    let start = swinging_start();
    let reference = run(
        &robot,
        &mut Springs::seed(100.0),
        &start,
        &settings(1.0, dopri(1e-13)),
    );
    assert_eq!(reference.outcome, Outcome::Ok);
    let errors: Vec<f64> = [8e-3, 4e-3, 2e-3]
        .iter()
        .map(|&step| {
            let r = run(
                &robot,
                &mut Springs::seed(100.0),
                &start,
                &settings(1.0, Method::Rk4 { step }),
            );
            assert_eq!(r.outcome, Outcome::Ok);
            difference(&r, &reference)
        })
        .collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (order - 4.0).abs() < 0.3,
            "order {order}, errors {errors:?}"
        );
    }
}

#[test]
fn dormand_prince_error_follows_its_tolerance() {
    let robot = seed();
    let start = swinging_start();
    let reference = run(
        &robot,
        &mut Springs::seed(100.0),
        &start,
        &settings(1.0, dopri(1e-13)),
    );
    let tolerances = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
    let errors: Vec<f64> = tolerances
        .iter()
        .map(|&tol| {
            let r = run(
                &robot,
                &mut Springs::seed(100.0),
                &start,
                &settings(1.0, dopri(tol)),
            );
            assert_eq!(r.outcome, Outcome::Ok);
            difference(&r, &reference)
        })
        .collect();
    // Error per unit step control: the global error scales like tol^(5/4)
    // at most and like tol at least; fit the slope over four decades.
    let slope = (errors[0] / errors[4]).log10() / 4.0;
    assert!(
        (0.7..=1.3).contains(&slope),
        "slope {slope}, errors {errors:?}"
    );
    for (e, tol) in errors.iter().zip(tolerances) {
        assert!(*e < 100.0 * tol, "error {e} at tolerance {tol}");
    }
}

/// The exact inverse-model forces along the paper's trajectory.
fn fig3_program(w: &Workload) -> ForceProgram {
    let reference = w.trajectories[0].clone();
    ForceProgram::new(
        Program::Inverse {
            reference,
            model: w.robot.clone(),
        },
        [1.0; LEGS],
        [0.0; LEGS],
    )
}

fn drift_from_paper(w: &Workload, r: &Record) -> f64 {
    r.rows
        .iter()
        .map(|row| {
            let d = deviation(&row.state, &w.trajectories[0].state_at(row.t));
            d.iter().map(|x| x.abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn fig3_forces_give_back_fig2_until_the_open_loop_instability_takes_over() {
    let w = paper();
    let start = w.trajectories[0].state_at(0.0);
    // Constant-force legs make the platform unstable in twist (the legs
    // lengthen to second order as it turns); an error grows about e^(9 t),
    // so over 1 s the integration error is amplified some 10^4 times.
    let drift: Vec<f64> = [1e-8, 1e-10, 1e-12]
        .iter()
        .map(|&tol| {
            let r = run(
                &w.robot,
                &mut fig3_program(&w),
                &start,
                &settings(1.0, dopri(tol)),
            );
            assert_eq!(r.outcome, Outcome::Ok);
            drift_from_paper(&w, &r)
        })
        .collect();
    // 1.5e-11 (m and rad) at tolerance 1e-12; every hundredfold tightening
    // divides it by more than five: it is the integrator's error, amplified.
    assert!(drift[2] < 1e-10, "drift {drift:?}");
    assert!(
        drift[0] > 5.0 * drift[1] && drift[1] > 5.0 * drift[2],
        "{drift:?}"
    );
}

#[test]
fn fig3_forces_with_a_feedback_that_does_nothing_give_fig2_over_four_seconds() {
    // Computed torque with the exact model: the feed-forward is Fig. 3's
    // forces exactly, and the PD term only sees the integration error.
    let w = paper();
    let start = w.trajectories[0].state_at(0.0);
    let mut program = ForceProgram::new(
        Program::ComputedTorque {
            reference: Some(w.trajectories[0].clone()),
            hold: start,
            gains: Gains {
                kp: [100.0; 6],
                kd: [20.0; 6],
            },
            model: w.robot.clone(),
        },
        [1.0; LEGS],
        [0.0; LEGS],
    );
    let r = run(&w.robot, &mut program, &start, &settings(4.0, dopri(1e-11)));
    assert_eq!(r.outcome, Outcome::Ok);
    assert_eq!(r.rows.len(), 201);
    let drift = drift_from_paper(&w, &r);
    assert!(drift < 1e-9, "drift {drift}");
    let mut force_error: f64 = 0.0;
    for row in &r.rows {
        let fig3 = inverse_dynamics(&w.robot, &w.trajectories[0].state_at(row.t));
        for i in 0..LEGS {
            force_error = force_error.max((row.tau[i] - fig3.tau[i]).abs());
        }
    }
    assert!(
        force_error < 1e-7,
        "largest |tau - tau_fig3| {force_error} N"
    );
}

#[test]
fn the_shipped_fig3_table_is_the_inverse_model_of_the_paper_trajectory() {
    let w = paper();
    let table = ForceTable::from_file(
        &root().join("workloads/forces/seed-paper-fig3.csv"),
        &pardyn::io::TableFiles,
        6,
    )
    .expect("force table");
    assert_eq!(table.time.len(), 401);
    for (t, tau) in table.time.iter().zip(&table.tau) {
        let s = inverse_dynamics(&w.robot, &w.trajectories[0].state_at(*t));
        for (i, (a, b)) in tau.iter().zip(&s.tau).enumerate() {
            assert!((a - b).abs() < 1e-12, "t = {t}, actuator {}", i + 1);
        }
    }
}

#[test]
fn simulated_rows_are_the_inverse_model_of_their_own_states() {
    // Every ok row's acceleration came from the direct model under the row's
    // efforts: the inverse model of the row's full state gives them back.
    let w = paper();
    for spec in &w.simulations {
        let r = spec.run().expect("runs");
        for row in r.rows.iter().filter(|r| r.outcome == Outcome::Ok) {
            let s = inverse_dynamics(&spec.plant, &row.state);
            assert_eq!(s.status, Status::Ok);
            for i in 0..LEGS {
                let scale = row.tau[i].abs().max(1.0);
                assert!(
                    (s.tau[i] - row.tau[i]).abs() < 1e-9 * scale,
                    "{} at t = {}: {} vs {}",
                    spec.name,
                    row.t,
                    s.tau[i],
                    row.tau[i]
                );
                assert!((s.q[i] - row.q[i]).abs() < 1e-12);
                assert!((s.qd[i] - row.qd[i]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn leaving_the_stroke_stops_with_out_of_stroke_where_the_leg_reaches_its_end() {
    let robot = seed();
    let mut pushing = ForceProgram::new(Program::Constant([20.0; LEGS]), [1.0; LEGS], [0.0; LEGS]);
    let r = run(&robot, &mut pushing, &home(), &settings(2.0, dopri(1e-10)));
    assert_eq!(r.outcome, Outcome::Plant(Status::OutOfStroke));
    let (last, before) = (r.rows[r.rows.len() - 1], r.rows[r.rows.len() - 2]);
    assert_eq!(last.outcome.as_str(), "out_of_stroke");
    assert!(
        last.tau.iter().all(|x| x.is_nan()),
        "no efforts at the stop row"
    );
    assert!(before.outcome == Outcome::Ok && before.t < last.t);
    let longest = last.q.iter().copied().fold(f64::MIN, f64::max);
    // Found within the stop resolution: the leg is past 1.10 m by at most
    // its speed times 1e-7 s.
    let speed = before.qd.iter().map(|x| x.abs()).fold(0.0, f64::max);
    assert!(
        longest > 1.10 && longest - 1.10 < 10.0 * speed * 1e-7,
        "q = {longest}"
    );
}

#[test]
fn falling_through_the_base_plane_stops_at_the_singularity() {
    // Without strokes and without forces the platform falls; where it passes
    // the base joints' plane every leg is horizontal and J_r^{-1} singular.
    let text = seed_text().replace("stroke = [0.40, 1.10]", "");
    let robot = Robot::from_toml_str(&text, Path::new("no-stroke.toml")).expect("robot");
    let mut none = ForceProgram::new(Program::Constant([0.0; LEGS]), [1.0; LEGS], [0.0; LEGS]);
    let r = run(&robot, &mut none, &home(), &settings(2.0, dopri(1e-10)));
    assert_eq!(
        r.outcome,
        Outcome::Plant(Status::SingularJacobian),
        "{:?}",
        r.rows.last()
    );
    let last = r.rows.last().expect("rows");
    assert!(
        last.state.position.z.abs() < 1e-3,
        "z = {}",
        last.state.position.z
    );
    assert!(last.t > 0.2 && last.t < 0.5, "t = {}", last.t);
}

#[test]
fn a_start_outside_the_stroke_gives_one_stop_row() {
    let robot = seed();
    let mut start = home();
    start.position.z = 1.5;
    let mut f = ForceProgram::new(Program::Constant([1.65; LEGS]), [1.0; LEGS], [0.0; LEGS]);
    let r = run(
        &robot,
        &mut f,
        &start,
        &settings(1.0, Method::Rk4 { step: 1e-3 }),
    );
    assert_eq!(r.outcome, Outcome::Plant(Status::OutOfStroke));
    assert_eq!(r.rows.len(), 1);
    assert_eq!(r.rows[0].t, 0.0);
}

#[test]
fn a_reference_that_cannot_be_computed_stops_the_run() {
    // The inverse model is asked for the forces of a motion that starts
    // beyond the stroke.
    let text = format!(
        r#"name = "far"
robot = "{}"

[[trajectories]]
name = "too-high"
kind = "quintic"
rate = 10.0
start = [0.0, 0.0, 1.5, 0.0, 0.0, 0.0]
moves = [{{ pose = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0], duration = 1.0 }}]

[[simulations]]
name = "follow"
duration = 1.0
rate = 10.0
start = [0.0, 0.0, 0.533, 0.0, 0.0, 0.0]

[simulations.forces]
kind = "inverse"
trajectory = "too-high"
"#,
        root().join("workloads/robots/seed.toml").display()
    );
    let w = Workload::from_toml_str(&text, Path::new("far.toml"), &pardyn::io::TableFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    let r = w.simulations[0].run().expect("runs");
    assert_eq!(r.outcome, Outcome::Reference(Status::OutOfStroke));
    assert_eq!(r.outcome.as_str(), "reference_out_of_stroke");
    assert_eq!(r.rows.len(), 1);
}

fn read(path: &Path) -> RecordBatch {
    let file = std::fs::File::open(path).expect("open");
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).expect("parquet");
    let meta = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned();
    let keys: Vec<String> = meta
        .unwrap_or_default()
        .into_iter()
        .map(|kv| kv.key)
        .collect();
    for k in [
        "pardyn.version",
        "pardyn.robot_sha256",
        "pardyn.workload",
        "pardyn.simulations",
    ] {
        assert!(keys.iter().any(|x| x == k), "provenance key {k}");
    }
    let batches: Vec<RecordBatch> = builder
        .build()
        .expect("reader")
        .map(|b| b.expect("batch"))
        .collect();
    arrow::compute::concat_batches(&batches[0].schema(), &batches).expect("concat")
}

#[test]
fn pardyn_simulate_writes_simulation_parquet_and_plots() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .args(["simulate", "workloads/seed-paper.toml", "-q", "--out"])
        .arg(dir.path())
        .current_dir(root())
        .output()
        .expect("runs");
    // The open-loop runs stop early (the platform tips over): exit code 3.
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let b = read(&dir.path().join("simulation.parquet"));
    let schema = b.schema();
    for (name, unit) in [
        ("t", "s"),
        ("x", "m"),
        ("wz", "rad/s"),
        ("tau_1", "N"),
        ("qd_6", "m/s"),
    ] {
        let field = schema.field_with_name(name).expect("column");
        assert_eq!(field.metadata().get("unit").map(String::as_str), Some(unit));
    }
    let names = b
        .column_by_name("simulation")
        .and_then(|c| c.as_any().downcast_ref::<StringArray>())
        .expect("simulation column");
    let status = b
        .column_by_name("status")
        .and_then(|c| c.as_any().downcast_ref::<StringArray>())
        .expect("status column");
    let tau = b
        .column_by_name("tau_1")
        .and_then(|c| c.as_any().downcast_ref::<Float64Array>())
        .expect("tau_1");
    let mut closed = 0;
    for r in 0..b.num_rows() {
        assert_eq!(tau.is_null(r), status.value(r) != "ok");
        if names.value(r) == "error-closed-loop" {
            closed += 1;
            assert_eq!(status.value(r), "ok");
        }
        if names.value(r) == "error-open-loop"
            && r + 1 < b.num_rows()
            && names.value(r + 1) != "error-open-loop"
        {
            assert_eq!(status.value(r), "singular_jacobian");
        }
    }
    assert_eq!(closed, 401);
    for stem in ["forces", "coordinates", "drift"] {
        for ext in ["png", "svg"] {
            let p = dir
                .path()
                .join(format!("simulation-error-open-loop-{stem}.{ext}"));
            let bytes = std::fs::read(&p).unwrap_or_else(|_| panic!("{}", p.display()));
            assert!(bytes.len() > 5000, "{} has content", p.display());
            if ext == "png" {
                assert_eq!(&bytes[1..4], b"PNG");
            }
        }
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());

    let only = Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .args([
            "simulate",
            "workloads/seed-paper.toml",
            "-q",
            "--no-plots",
            "--only",
            "error-closed-loop",
            "--out",
        ])
        .arg(dir.path().join("only"))
        .current_dir(root())
        .output()
        .expect("runs");
    assert!(
        only.status.success(),
        "{}",
        String::from_utf8_lossy(&only.stderr)
    );
    assert!(!dir
        .path()
        .join("only/simulation-error-closed-loop-forces.png")
        .exists());
}

#[test]
fn a_bad_simulation_table_names_file_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(root().join("workloads/seed-paper.toml"))
        .expect("workload")
        .replace(
            "robot = \"robots/seed.toml\"",
            &format!(
                "robot = \"{}\"",
                root().join("workloads/robots/seed.toml").display()
            ),
        )
        .replace(
            "path = \"forces/seed-paper-fig3.csv\"",
            &format!(
                "path = \"{}\"",
                root()
                    .join("workloads/forces/seed-paper-fig3.csv")
                    .display()
            ),
        );
    for (from, to, field) in [
        ("trajectory = \"paper\"\n\n[[simulations]]", "trajectory = \"papr\"\n\n[[simulations]]", "simulations[2].forces.trajectory"),
        ("integrator = \"dopri5\"\ntolerance = 1e-11\n\n[simulations.forces]\nkind = \"inverse\"", "integrator = \"euler\"\n\n[simulations.forces]\nkind = \"inverse\"", "simulations[2].integrator"),
        ("kp = 100.0\nkd = 20.0\nscale", "kp = -1.0\nkd = 20.0\nscale", "simulations[5].forces.kp"),
        ("tau = [1.6665, 1.65, 1.65, 1.65, 1.65, 1.65]", "tau = [1.6665, 1.65]", "simulations[4].forces.tau"),
    ] {
        assert!(text.contains(from), "{from}");
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, text.replacen(from, to, 1)).expect("write");
        let e = Workload::from_file(&path, &pardyn::io::TableFiles).expect_err("rejected").to_string();
        assert!(e.contains("bad.toml") && e.contains(field), "{field}: {e}");
    }
}

#[test]
fn open_loop_drift_grows_at_the_unstable_eigenvalue_of_the_linearised_model() {
    // Under its static forces the seed robot is at equilibrium at home, but
    // constant-force legs give it a negative stiffness in twist. The
    // linearised direct model (central differences of `dV/dt` over pose and
    // twist, angles as small rotations) has an eigenvalue lambda > 0; a
    // small disturbance then grows like e^(lambda t), and so does the drift
    // of the error experiment and of Fig. 3's forces replayed.
    let robot = seed();
    let tau = [1.65; LEGS];
    let f = |x: &[f64; 12]| -> [f64; 12] {
        let mut s = home();
        s.position += nalgebra::Vector3::new(x[0], x[1], x[2]);
        s.orientation = nalgebra::Vector3::new(x[3], x[4], x[5]);
        s.velocity = nalgebra::Vector3::new(x[6], x[7], x[8]);
        s.angular_velocity = nalgebra::Vector3::new(x[9], x[10], x[11]);
        let a = pardyn::direct_dynamics(&robot, &s, &tau);
        assert_eq!(a.status, Status::Ok);
        let mut dx = [0.0; 12];
        dx[..6].copy_from_slice(&x[6..]);
        dx[6..].copy_from_slice(&a.acceleration);
        dx
    };
    let at_rest = f(&[0.0; 12]);
    assert!(
        at_rest.iter().all(|x| x.abs() < 1e-12),
        "home is an equilibrium: {at_rest:?}"
    );
    let h = 1e-6;
    let jacobian = nalgebra::SMatrix::<f64, 12, 12>::from_fn(|r, c| {
        let (mut plus, mut minus) = ([0.0; 12], [0.0; 12]);
        plus[c] = h;
        minus[c] = -h;
        (f(&plus)[r] - f(&minus)[r]) / (2.0 * h)
    });
    let lambda = jacobian
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::MIN, f64::max);
    assert!(lambda > 1.0, "an unstable mode: lambda = {lambda}");

    let mut start = home();
    start.orientation.z = 1e-9;
    let mut hold = ForceProgram::new(Program::Constant(tau), [1.0; LEGS], [0.0; LEGS]);
    let r = run(&robot, &mut hold, &start, &settings(2.0, dopri(1e-12)));
    assert_eq!(r.outcome, Outcome::Ok);
    let size = |t: f64| {
        let row = r
            .rows
            .iter()
            .find(|row| (row.t - t).abs() < 1e-9)
            .expect("row");
        let d = deviation(&row.state, &home());
        d[3..].iter().map(|x| x * x).sum::<f64>().sqrt()
    };
    let rate = (size(2.0) / size(1.0)).ln();
    assert!(
        (rate - lambda).abs() < 0.02 * lambda,
        "growth {rate}/s, eigenvalue {lambda}/s"
    );
}

#[test]
fn the_closed_loop_settles_where_the_pd_term_balances_the_drive_error() {
    // At rest, the plant needs its static forces h(X); the drives deliver
    // S (A(X) K_p e + h(X)) with S = diag(1.01, 1, ..): so
    // K_p A e = (S^{-1} - 1) h, to first order in e = X_ref - X.
    let w = paper();
    let spec = w
        .simulations
        .iter()
        .find(|s| s.name == "error-closed-loop")
        .expect("the closed-loop error experiment");
    let r = spec.run().expect("runs");
    let last = r.rows.last().expect("rows");
    assert_eq!((r.outcome, last.t), (Outcome::Ok, 4.0));
    let geometry = robot_geometry(&spec.plant, &home()).geometry.expect("home");
    let (a, h) = pardyn::dynamics::actuator_space_model(&spec.plant, &geometry, &home());
    let mut rhs = nalgebra::Vector6::zeros();
    rhs[0] = (1.0 / 1.01 - 1.0) * h[0];
    let e = a.lu().solve(&(rhs / 100.0)).expect("A invertible");
    let d = deviation(&last.state, &home());
    for k in 0..6 {
        assert!(
            (-d[k] - e[k]).abs() < 0.01 * e.amax(),
            "coordinate {k}: settled at {} , predicted {}",
            -d[k],
            e[k]
        );
    }
}

#[test]
fn pardyn_run_draws_envelopes_and_a_heatmap_slice_of_the_right_poses() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .args(["run", "workloads/workspace-map.toml", "-q", "--out"])
        .arg(dir.path())
        .current_dir(root())
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for stem in [
        "envelopes",
        "workspace-around-home-static",
        "workspace-around-home-any_2ms2",
    ] {
        for ext in ["png", "svg"] {
            let p = dir.path().join(format!("{stem}.{ext}"));
            assert!(
                std::fs::metadata(&p).is_ok_and(|m| m.len() > 5000),
                "{}",
                p.display()
            );
        }
    }
    let w = Workload::from_file(
        &root().join("workloads/workspace-map.toml"),
        &pardyn::io::TableFiles,
    )
    .expect("workload");
    let slices =
        pardyn::plot::workspace_slices(&w, &dir.path().join("workspace.parquet")).expect("slices");
    let (stem, s) = &slices[0];
    assert_eq!(stem, "workspace-around-home-static");
    // x and y have 31 steps, z 5 and yaw 3: the slice is x-y at z = 0.55, yaw = 0.
    assert_eq!(s.axes, [0, 1]);
    assert_eq!((s.values[0].len(), s.values[1].len()), (31, 31));
    let mut computed = 0;
    for (k, cell) in s.cells.iter().enumerate() {
        let (x, y) = (s.values[0][k % 31], s.values[1][k / 31]);
        let state = State::at_rest(
            nalgebra::Vector3::new(x, y, 0.55),
            nalgebra::Vector3::zeros(),
        );
        let r = inverse_dynamics(&w.robot, &state);
        match (cell, r.status) {
            (Some(v), Status::Ok) => {
                let peak = r.tau.iter().map(|t| t.abs()).fold(0.0, f64::max);
                assert!((v - peak).abs() < 1e-9 * peak, "({x}, {y}): {v} vs {peak}");
                computed += 1;
            }
            (None, s) => assert_ne!(s, Status::Ok, "({x}, {y})"),
            (Some(v), s) => panic!("({x}, {y}): {v} where the pose is {s}"),
        }
    }
    assert!(computed > 900, "{computed} cells computed");
}

#[test]
fn large_rotations_are_integrated_as_the_contract_defines_the_angular_velocity() {
    // A motion turning in roll, pitch and yaw at once (w in the base frame
    // from the angle rates, as the trajectory module defines it), replayed
    // open loop from its inverse-model forces: the quaternion integration
    // of dR/dt = skew(w) R must land on the same roll, pitch and yaw.
    let text = format!(
        r#"name = "turning"
robot = "{}"

[[trajectories]]
name = "wobble"
kind = "sinusoid"
rate = 50.0
duration = 0.6
centre = [0.0, 0.0, 0.6, 0.0, 0.0, 0.0]
amplitude = [0.02, 0.01, 0.01, 0.25, 0.2, 0.35]
frequency = [1.0, 1.0, 1.0, 1.0, 1.3, 0.8]
phase = [0.0, 1.0, 0.0, 0.3, 0.0, 0.5]

[[simulations]]
name = "replay"
duration = 0.6
rate = 50.0
tolerance = 1e-12

[simulations.forces]
kind = "inverse"
trajectory = "wobble"
"#,
        root().join("workloads/robots/seed.toml").display()
    );
    let w = Workload::from_toml_str(&text, Path::new("turning.toml"), &pardyn::io::TableFiles)
        .unwrap_or_else(|e| panic!("{e}"));
    let r = w.simulations[0].run().expect("runs");
    assert_eq!(r.outcome, Outcome::Ok);
    let mut largest_angle: f64 = 0.0;
    let mut drift: f64 = 0.0;
    for row in &r.rows {
        let reference = w.trajectories[0].state_at(row.t);
        largest_angle = largest_angle.max(reference.orientation.amax());
        let d = deviation(&row.state, &reference);
        drift = drift.max(d.iter().map(|x| x.abs()).fold(0.0, f64::max));
        assert!((row.state.orientation - reference.orientation).amax() < 1e-8);
        assert!((row.state.angular_velocity - reference.angular_velocity).amax() < 1e-8);
    }
    assert!(largest_angle > 0.3, "the motion turns: {largest_angle} rad");
    assert!(drift < 1e-9, "drift {drift}");
}

#[test]
fn envelopes_only_writes_no_plots_and_runs_no_simulation() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .args([
            "run",
            "workloads/seed-paper.toml",
            "-q",
            "--envelopes-only",
            "--out",
        ])
        .arg(dir.path())
        .current_dir(root())
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let files: Vec<String> = std::fs::read_dir(dir.path())
        .expect("dir")
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect();
    assert_eq!(files, vec!["envelopes.parquet".to_string()]);
}
