//! Capacity closed forms against brute force on the full inverse model:
//! bisection on the payload mass and the acceleration scale, 10^5 sampled
//! directions for the worst-direction capacity, and the limiting actuator
//! exactly at its limit at the reported capacity.

use crate::support::{read_parquet, root};
use std::path::Path;

use pardyn::dynamics::capacity::{BallCapacity, Capacity, CapacityModel};
use pardyn::dynamics::Workspace;
use pardyn::math::{Mat3, Real, Vec3, LEGS};
use pardyn::model::RigidBody;
use pardyn::{inverse_dynamics, Robot, State, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The industrial hexapod with its nominal payload (the robot file's
/// comment): 1000 kg, centre of mass 0.30 m up, a 1.0 x 1.0 x 0.6 m block.
fn industrial(mass: Real) -> Robot {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/robots/industrial.toml");
    let robot = Robot::from_file(&path).unwrap_or_else(|e| panic!("{e}"));
    robot.with_payload(Some(RigidBody {
        mass,
        com: Vec3::new(0.0, 0.0, 0.30),
        inertia: Mat3::from_diagonal(&Vec3::new(113.333, 113.333, 166.667)) * (mass / 1000.0),
    }))
}

fn uniform(rng: &mut ChaCha8Rng, half: Real) -> Vec3 {
    Vec3::from_fn(|_, _| rng.random_range(-half..half))
}

/// Poses in the box around home with speeds and accelerations of a fast move.
fn random_state(rng: &mut ChaCha8Rng) -> State {
    State {
        position: Vec3::new(0.0, 0.0, 1.2) + uniform(rng, 0.1),
        orientation: uniform(rng, 0.08),
        velocity: uniform(rng, 0.5),
        angular_velocity: uniform(rng, 0.5),
        acceleration: uniform(rng, 5.0),
        angular_acceleration: uniform(rng, 5.0),
    }
}

fn limit(robot: &Robot, i: usize) -> Real {
    robot.legs[i].force_limit.expect("every leg has a limit")
}

/// The largest `x` for which `feasible(x)`, by bisection to the last bit,
/// feasible being monotone (an interval from 0).
fn bisect(feasible: impl Fn(Real) -> bool) -> Real {
    assert!(feasible(0.0));
    let mut hi = 1.0;
    while feasible(hi) {
        hi *= 2.0;
        assert!(hi < 1e12, "no bound found");
    }
    let mut lo = 0.0;
    while hi - lo > 1e-15 * hi {
        let mid = 0.5 * (lo + hi);
        if feasible(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

fn tau(robot: &Robot, state: &State) -> [Real; LEGS] {
    let out = inverse_dynamics(robot, state);
    assert_eq!(out.status, Status::Ok);
    out.tau
}

fn within_limits(robot: &Robot, tau: &[Real; LEGS]) -> bool {
    (0..LEGS).all(|i| tau[i].abs() <= limit(robot, i))
}

/// At the capacity the limiting actuator is at its limit (1e-9 relative)
/// and no actuator is beyond its limit by more than rounding.
fn at_the_limit(robot: &Robot, tau: &[Real; LEGS], actuator: usize, what: &str) {
    let l = limit(robot, actuator);
    assert!(
        (tau[actuator].abs() - l).abs() <= 1e-9 * l,
        "{what}: actuator {} at {} of {l}",
        actuator + 1,
        tau[actuator]
    );
    for (i, t) in tau.iter().enumerate() {
        assert!(
            t.abs() <= limit(robot, i) * (1.0 + 1e-12),
            "{what}: actuator {} beyond its limit: {t}",
            i + 1
        );
    }
}

fn limited(c: Capacity, what: &str) -> (Real, usize) {
    match c {
        Capacity::Limited { value, actuator } => (value, actuator),
        other => panic!("{what}: expected a limited capacity, found {other:?}"),
    }
}

fn relative(a: Real, b: Real) -> Real {
    (a - b).abs() / b.abs()
}

#[test]
fn payload_capacity_equals_bisection_on_the_full_model() {
    let robot = industrial(1000.0);
    let model = CapacityModel::new(&robot);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut ws = Workspace::default();
    for k in 0..20 {
        let state = random_state(&mut rng);
        let c = model.evaluate(&mut ws, &state);
        assert_eq!(c.status, Status::Ok);
        let (m, actuator) = limited(c.payload, "payload");
        let carrying = |m: Real| robot.with_payload(model.scaled_payload(m));
        let brute = bisect(|m| within_limits(&robot, &tau(&carrying(m), &state)));
        assert!(
            relative(m, brute) < 1e-9,
            "state {k}: closed form {m} kg, bisection {brute} kg"
        );
        at_the_limit(&robot, &tau(&carrying(m), &state), actuator, "payload");
    }
}

#[test]
fn acceleration_scale_equals_bisection_on_the_full_model() {
    let robot = industrial(1000.0);
    let model = CapacityModel::new(&robot);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut ws = Workspace::default();
    let scaled = |state: &State, s: Real| State {
        acceleration: state.acceleration * s,
        angular_acceleration: state.angular_acceleration * s,
        ..*state
    };
    for k in 0..20 {
        let state = random_state(&mut rng);
        let c = model.evaluate(&mut ws, &state);
        let (s, actuator) = limited(c.accel_scale, "scale");
        let brute = bisect(|s| within_limits(&robot, &tau(&robot, &scaled(&state, s))));
        assert!(
            relative(s, brute) < 1e-9,
            "state {k}: closed form {s}, bisection {brute}"
        );
        at_the_limit(&robot, &tau(&robot, &scaled(&state, s)), actuator, "scale");
    }
}

/// Per sampled unit direction `u`, the largest `rho` with the state's
/// efforts within limits at acceleration `rho u` (the other part zero),
/// from two evaluations of the full model: `tau(rho u) = h + rho (tau(u) - h)`.
fn along(robot: &Robot, state: &State, u: Vec3, angular: bool) -> Real {
    let mut rest = *state;
    rest.acceleration = Vec3::zeros();
    rest.angular_acceleration = Vec3::zeros();
    let h = tau(robot, &rest);
    let mut moved = rest;
    if angular {
        moved.angular_acceleration = u;
    } else {
        moved.acceleration = u;
    }
    let t = tau(robot, &moved);
    (0..LEGS)
        .map(|i| {
            let d = t[i] - h[i];
            (limit(robot, i) - d.signum() * h[i]) / d.abs()
        })
        .fold(Real::INFINITY, Real::min)
}

#[test]
fn worst_direction_is_the_minimum_over_10_5_sampled_directions() {
    let robot = industrial(1000.0);
    let model = CapacityModel::new(&robot);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut ws = Workspace::default();
    for _ in 0..2 {
        let state = random_state(&mut rng);
        let c = model.evaluate(&mut ws, &state);
        for (ball, angular) in [(c.linear, false), (c.angular, true)] {
            let BallCapacity {
                capacity,
                direction,
            } = ball;
            let (rho, actuator) = limited(capacity, "ball");
            let u = direction.expect("a limited ball has a direction");
            assert!((u.norm() - 1.0).abs() < 1e-14);
            assert!(relative(along(&robot, &state, u, angular), rho) < 1e-9);
            let mut s = State {
                acceleration: Vec3::zeros(),
                angular_acceleration: Vec3::zeros(),
                ..state
            };
            if angular {
                s.angular_acceleration = u * rho;
            } else {
                s.acceleration = u * rho;
            }
            at_the_limit(&robot, &tau(&robot, &s), actuator, "worst direction");
            let mut sampled = Real::INFINITY;
            for _ in 0..100_000 {
                let v =
                    Vec3::from_fn(|_, _| rng.sample::<Real, _>(rand::distr::StandardUniform) - 0.5);
                if v.norm() < 1e-3 || v.norm() > 0.5 {
                    continue;
                }
                sampled = sampled.min(along(&robot, &state, v.normalize(), angular));
            }
            assert!(
                sampled >= rho * (1.0 - 1e-12),
                "a sampled direction {sampled} below the closed form {rho}"
            );
            assert!(
                relative(sampled, rho) < 1e-3,
                "sampled minimum {sampled}, closed form {rho}"
            );
        }
    }
}

#[test]
fn infeasible_unbounded_and_no_payload_have_no_value() {
    let mut ws = Workspace::default();
    let home = State::at_rest(Vec3::new(0.0, 0.0, 1.2), Vec3::zeros());
    // 20 t on the platform: every drive beyond 20 kN at rest already, but
    // the empty platform is within limits.
    let heavy = CapacityModel::new(&industrial(20_000.0));
    let c = heavy.evaluate(&mut ws, &home);
    assert!(matches!(c.accel_scale, Capacity::Infeasible { .. }));
    assert!(matches!(c.linear.capacity, Capacity::Infeasible { .. }));
    assert_eq!(c.linear.direction, None);
    assert!(matches!(c.angular.capacity, Capacity::Infeasible { .. }));
    assert!(matches!(c.payload, Capacity::Limited { .. }));
    // An acceleration of 80 g upwards is beyond the drives without payload.
    let mut violent = home;
    violent.acceleration.z = 800.0;
    let c = CapacityModel::new(&industrial(1000.0)).evaluate(&mut ws, &violent);
    assert!(matches!(c.payload, Capacity::Infeasible { .. }));
    assert!(matches!(c.accel_scale, Capacity::Limited { value, .. } if value < 1.0));
    // At rest there is no acceleration to scale.
    let c = CapacityModel::new(&industrial(1000.0)).evaluate(&mut ws, &home);
    assert_eq!(c.accel_scale, Capacity::Unbounded);
    assert_eq!(c.accel_scale.value(), None);
    // Without force limits nothing is bounded; without payload there is no shape.
    let mut free = industrial(1000.0);
    for leg in &mut free.legs {
        leg.force_limit = None;
    }
    let c = CapacityModel::new(&free).evaluate(&mut ws, &violent);
    assert_eq!(c.payload, Capacity::Unbounded);
    assert_eq!(c.accel_scale, Capacity::Unbounded);
    assert_eq!(c.linear.capacity, Capacity::Unbounded);
    let bare = CapacityModel::new(&industrial(1000.0).with_payload(None));
    assert_eq!(
        bare.evaluate(&mut ws, &violent).payload,
        Capacity::NoPayload
    );
    // A pose out of reach is a status, not a number.
    let far = State::at_rest(Vec3::new(0.0, 0.0, 3.0), Vec3::zeros());
    assert_eq!(bare.evaluate(&mut ws, &far).status, Status::OutOfStroke);
}

fn column<'a, T: 'static>(b: &'a arrow::record_batch::RecordBatch, name: &str) -> &'a T {
    b.column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .as_any()
        .downcast_ref::<T>()
        .unwrap_or_else(|| panic!("type of {name}"))
}

fn value(b: &arrow::record_batch::RecordBatch, name: &str, row: usize) -> Option<Real> {
    use arrow::array::Array;
    let c = column::<arrow::array::Float64Array>(b, name);
    c.is_valid(row).then(|| c.value(row))
}

fn text(b: &arrow::record_batch::RecordBatch, name: &str, row: usize) -> Option<String> {
    use arrow::array::Array;
    let c = column::<arrow::array::StringArray>(b, name);
    c.is_valid(row).then(|| c.value(row).to_string())
}

fn actuator(b: &arrow::record_batch::RecordBatch, name: &str, row: usize) -> Option<usize> {
    use arrow::array::Array;
    let c = column::<arrow::array::UInt8Array>(b, name);
    c.is_valid(row).then(|| c.value(row) as usize - 1)
}

/// Every capacity column of `row` against the library's answer.
fn row_matches(
    b: &arrow::record_batch::RecordBatch,
    row: usize,
    c: &pardyn::dynamics::CapacitySample,
) {
    assert_eq!(text(b, "status", row).as_deref(), Some(c.status.as_str()));
    let ok = c.status == Status::Ok;
    for (name, act, status, cap) in [
        (
            "payload_capacity",
            "payload_limiting_actuator",
            "payload_status",
            c.payload,
        ),
        (
            "accel_scale_capacity",
            "accel_limiting_actuator",
            "accel_scale_status",
            c.accel_scale,
        ),
        (
            "worst_dir_linear_accel",
            "worst_dir_linear_actuator",
            "worst_dir_linear_status",
            c.linear.capacity,
        ),
        (
            "worst_dir_angular_accel",
            "worst_dir_angular_actuator",
            "worst_dir_angular_status",
            c.angular.capacity,
        ),
    ] {
        assert_eq!(
            value(b, name, row),
            cap.value().filter(|_| ok),
            "{name} row {row}"
        );
        assert_eq!(
            actuator(b, act, row),
            cap.actuator().filter(|_| ok),
            "{act} row {row}"
        );
        assert_eq!(
            text(b, status, row).as_deref(),
            ok.then(|| cap.as_str()),
            "{status} row {row}"
        );
    }
    for (prefix, ball) in [
        ("worst_dir_linear", c.linear),
        ("worst_dir_angular", c.angular),
    ] {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let want = ball.direction.filter(|_| ok).map(|d| d[k]);
            assert_eq!(value(b, &format!("{prefix}_{axis}"), row), want);
        }
    }
}

#[test]
fn capacity_command_writes_the_closed_forms_row_by_row() {
    let dir = tempfile::tempdir().expect("tempdir");
    let industrial = std::fs::read_to_string(root().join("workloads/robots/industrial.toml"))
        .expect("robot file");
    let robot_path = dir.path().join("loaded.toml");
    std::fs::write(
        &robot_path,
        format!(
            "{industrial}\n[payload]\nmass = 1000.0\ncom = [0.0, 0.0, 0.30]\n\
             inertia = [[113.333, 0, 0], [0, 113.333, 0], [0, 0, 166.667]]\n"
        ),
    )
    .expect("write robot");
    let states = dir.path().join("states.csv");
    std::fs::write(
        &states,
        "x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,ax,ay,az,dwx,dwy,dwz,label\n\
         0.05,-0.02,1.22,0.03,0,0.05,0.2,0,0.1,0,0.3,0,1,2,3,0.5,0,2,moving\n\
         0,0,1.2,0,0,0,0,0,0,0,0,0,0,0,800,0,0,0,violent\n\
         0,0,1.2,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,rest\n\
         0,0,3.0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,far\n",
    )
    .expect("write states");
    let out = dir.path().join("capacity.parquet");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .args(["capacity", "--robot"])
        .arg(&robot_path)
        .arg("--states")
        .arg(&states)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run pardyn");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "one row out of stroke: {stderr}");
    assert!(stderr.contains("1 out_of_stroke"), "{stderr}");
    let b = read_parquet(&out);
    assert_eq!(b.num_rows(), 4);
    assert_eq!(
        text(&b, "label", 1).as_deref(),
        Some("violent"),
        "inputs pass through"
    );
    let robot = Robot::from_file(&robot_path).expect("robot");
    let model = CapacityModel::new(&robot);
    let mut ws = Workspace::default();
    let rows = [
        [
            0.05, -0.02, 1.22, 0.03, 0.0, 0.05, 0.2, 0.0, 0.1, 0.0, 0.3, 0.0, 1.0, 2.0, 3.0, 0.5,
            0.0, 2.0,
        ],
        [
            0.0, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 800.0, 0.0, 0.0,
            0.0,
        ],
        [
            0.0, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0,
        ],
        [
            0.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            0.0,
        ],
    ];
    for (row, s) in rows.iter().enumerate() {
        row_matches(&b, row, &model.evaluate(&mut ws, &State::from_array(s)));
    }
    assert_eq!(text(&b, "payload_status", 1).as_deref(), Some("infeasible"));
    assert_eq!(
        text(&b, "accel_scale_status", 2).as_deref(),
        Some("unbounded")
    );
    assert_eq!(
        text(&b, "payload_status", 3),
        None,
        "nothing for a pose out of stroke"
    );
    let unit = |name: &str| {
        b.schema()
            .field_with_name(name)
            .expect("field")
            .metadata()
            .get("unit")
            .cloned()
    };
    assert_eq!(unit("payload_capacity").as_deref(), Some("kg"));
    assert_eq!(unit("worst_dir_linear_accel").as_deref(), Some("m/s^2"));
    assert_eq!(unit("worst_dir_angular_accel").as_deref(), Some("rad/s^2"));
}

#[test]
fn capacity_command_refuses_a_robot_without_force_limits() {
    let dir = tempfile::tempdir().expect("tempdir");
    let seed = std::fs::read_to_string(root().join("workloads/robots/seed.toml")).expect("seed");
    let robot_path = dir.path().join("free.toml");
    let free: String = seed
        .lines()
        .filter(|l| !l.starts_with("force_limit"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&robot_path, free).expect("write");
    let out = dir.path().join("c.csv");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_pardyn"))
        .args(["capacity", "-r"])
        .arg(&robot_path)
        .args(["-s", "workloads/states/seed-paper.csv", "-o"])
        .arg(&out)
        .current_dir(root())
        .output()
        .expect("run pardyn");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("free.toml") && stderr.contains("force_limit"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn capacity_map_rows_are_the_closed_forms_at_each_grid_pose() {
    let mut w = pardyn::workload::Workload::from_file(
        &root().join("workloads/capacity-map.toml"),
        &pardyn::io::TableFiles,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    // A smaller grid keeps the test quick.
    w.workspaces[0].axes[0].steps = 3;
    w.workspaces[0].axes[1].steps = 2;
    let dir = tempfile::tempdir().expect("tempdir");
    let options = pardyn::exec::RunOptions {
        out_dir: dir.path().to_path_buf(),
        chunk: 7,
        samples: false,
        workspace: true,
        simulations: false,
        stop: None,
    };
    let files = pardyn::pipeline::run_workload(&w, &options, &|_| {})
        .expect("run")
        .files;
    let path = dir.path().join("capacity.parquet");
    assert!(files.contains(&path));
    let b = read_parquet(&path);
    let sweep = &w.workspaces[0];
    let loads: Vec<_> = sweep.loads.iter().collect();
    assert_eq!(b.num_rows() as u64, sweep.poses() * loads.len() as u64);
    let robot = w.robot.with_payload(w.payloads[0].body);
    let model = CapacityModel::new(&robot);
    let mut ws = Workspace::default();
    for row in 0..b.num_rows() {
        let pose = sweep.pose((row / loads.len()) as u64);
        let load = loads[row % loads.len()];
        assert_eq!(text(&b, "load", row).as_deref(), Some(load.name.as_str()));
        assert_eq!(value(&b, "x", row), Some(pose.position.x));
        let state = pardyn::exec::load_state(&pose, &load.kind);
        row_matches(&b, row, &model.evaluate(&mut ws, &state));
    }
    // The heatmap slices (x, y at the middle z) hold the same capacities.
    let slices = pardyn::plot::capacity_slices(&w, &path).expect("slices");
    assert_eq!(slices.len(), 2 * loads.len(), "payload and linear per load");
    let (stem, slice) = &slices[0];
    assert_eq!(stem, "capacity-box-at_rest-payload");
    // The two axes with the most steps: x (3) and z (5); y held at its middle.
    assert_eq!(slice.axes, [0, 2]);
    let (nx, nz) = (sweep.axes[0].steps, sweep.axes[2].steps);
    for j in 0..nz {
        for i in 0..nx {
            let mut pose = sweep.pose(0);
            pose.position.x = sweep.axes[0].value(i);
            pose.position.y = sweep.axes[1].value(sweep.axes[1].steps / 2);
            pose.position.z = sweep.axes[2].value(j);
            let c = model.evaluate(&mut ws, &pardyn::exec::load_state(&pose, &loads[0].kind));
            assert_eq!(slice.cells[j * nx + i], c.payload.value(), "cell {i}, {j}");
        }
    }
}
