//! The batched kernel (every instruction set this processor runs) against
//! the scalar reference (`inverse_dynamics`, itself held to the MDH chain
//! path and to the oracle) and against the oracle directly: 1e-12 relative
//! on random robots and states, with batches whose lanes mix statuses and
//! tails shorter than a lane.

use pardyn::envelope::{CaseEnvelope, Demand, Place};
use pardyn::kernel::{Condition, KernelModel, KernelOutput};
use pardyn::kinematics::{robot_geometry_into, RobotGeometry, JACOBIAN_CONDITION_LIMIT};
use pardyn::lanes::Isa;
use pardyn::{inverse_dynamics, Robot, State, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::identities::random::{random_robot, random_state, Kind, FULL};

const REL: f64 = 1e-12;

fn isas() -> Vec<Isa> {
    let all = [Isa::Scalar, Isa::Avx2, Isa::Avx512];
    let here: Vec<Isa> = all.into_iter().filter(|i| i.available()).collect();
    eprintln!("instruction sets tested here: {here:?}");
    here
}

fn columns(states: &[State]) -> Vec<Vec<f64>> {
    (0..18)
        .map(|c| states.iter().map(|s| s.to_array()[c]).collect())
        .collect()
}

/// The kernel with the condition number; checks on the way that without
/// it (`Condition::Omitted`) the statuses and values are the same, bit for
/// bit.
fn run(model: &KernelModel, isa: Isa, states: &[State]) -> KernelOutput {
    let cols = columns(states);
    let refs: [&[f64]; 18] = std::array::from_fn(|c| cols[c].as_slice());
    let mut out = KernelOutput::default();
    model.inverse(isa, refs, &mut out);
    let mut cheap = KernelOutput::default();
    model.inverse_with(isa, refs, Condition::Omitted, &mut cheap);
    assert!(cheap.condition.is_empty());
    assert_eq!(cheap.status, out.status, "{}", isa.name());
    let bits = |v: &[Vec<f64>; 6]| -> Vec<Vec<u64>> {
        v.iter()
            .map(|c| c.iter().map(|x| x.to_bits()).collect())
            .collect()
    };
    for (a, b) in [
        (&out.q, &cheap.q),
        (&out.qd, &cheap.qd),
        (&out.tau, &cheap.tau),
    ] {
        assert_eq!(bits(a), bits(b), "{}", isa.name());
    }
    assert_envelopes_match(model, isa, refs, &out);
    out
}

/// The kernel's envelopes from its lanes (`inverse_envelopes`) equal, bit
/// for bit (`{:?}` prints the sign of a zero), the envelopes of `out`'s
/// rows added one by one, in blocks of several sizes (lane groups split
/// across blocks, blocks shorter than a lane, a shorter last block), with
/// times and without.
fn assert_envelopes_match(model: &KernelModel, isa: Isa, refs: [&[f64]; 18], out: &KernelOutput) {
    let n = out.len();
    let time: Vec<f64> = (0..n).map(|k| 0.5 * k as f64).collect();
    for block in [1, 3, 8, 256] {
        for times in [None, Some(time.as_slice())] {
            let mut expected = Vec::new();
            for start in (0..n).step_by(block) {
                let mut e = CaseEnvelope::default();
                for k in start..(start + block).min(n) {
                    let demand = std::array::from_fn(|i| Demand {
                        q: out.q[i][k],
                        qd: out.qd[i][k],
                        tau_lo: out.tau[i][k],
                        tau_hi: out.tau[i][k],
                    });
                    let place = Place {
                        t: times.map_or(f64::NAN, |t| t[k]),
                        pose: std::array::from_fn(|c| refs[c][k]),
                    };
                    e.add(out.status[k], &demand, &place);
                }
                expected.push(e);
            }
            let mut got = Vec::new();
            model.inverse_envelopes(isa, refs, times, block, &mut got);
            assert_eq!(
                format!("{got:?}"),
                format!("{expected:?}"),
                "{}, blocks of {block}",
                isa.name()
            );
        }
    }
}

/// Efforts of exactly zero of either sign (a massless robot without
/// gravity, friction or wrench, at rest and moving): the envelopes from the
/// lanes keep the sign of the first zero as adding sample by sample does.
#[test]
fn envelopes_from_the_lanes_keep_the_first_zero() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/workloads/robots/seed.toml");
    let mut robot = Robot::from_file(std::path::Path::new(path)).expect("seed");
    robot.gravity = [0.0; 3].into();
    robot.carried.mass = 0.0;
    robot.carried.first_moment = [0.0; 3].into();
    robot.carried.inertia = pardyn::math::Mat3::zeros();
    robot.wrench.force = [0.0; 3].into();
    robot.wrench.moment = [0.0; 3].into();
    for leg in robot.legs.iter_mut() {
        leg.viscous = 0.0;
        leg.coulomb = 0.0;
        if let pardyn::model::LegKind::Ups { cylinder, rod, .. } = &mut leg.kind {
            for body in [cylinder, rod] {
                body.mass = 0.0;
                body.inertia = pardyn::math::Mat3::zeros();
            }
        }
    }
    let model = KernelModel::new(&robot).expect("UPS");
    let states: Vec<State> = (0..21)
        .map(|k| {
            let mut s = State::at_rest(
                [0.001 * k as f64, 0.0, 0.533].into(),
                [0.0, 0.0, 0.01 * (k % 5) as f64].into(),
            );
            s.velocity.x = if k % 3 == 0 { -0.1 } else { 0.1 };
            s
        })
        .collect();
    for isa in isas() {
        let out = run(&model, isa, &states);
        let zeros = out.tau[0].iter().filter(|t| **t == 0.0).count();
        assert!(zeros > 0, "{:?}", out.tau[0]);
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// Row `k` of `out` equals the scalar reference for `state`: status,
/// NaN pattern, and values to `REL` of the largest of their kind.
fn assert_row_matches(robot: &Robot, state: &State, out: &KernelOutput, k: usize, what: &str) {
    let reference = inverse_dynamics(robot, state);
    assert_eq!(
        out.status[k], reference.status,
        "{what}: row {k}, state {state:?}"
    );
    let pairs = [
        (
            "q",
            &reference.q,
            std::array::from_fn::<f64, 6, _>(|i| out.q[i][k]),
        ),
        ("qd", &reference.qd, std::array::from_fn(|i| out.qd[i][k])),
        (
            "tau",
            &reference.tau,
            std::array::from_fn(|i| out.tau[i][k]),
        ),
    ];
    for (name, expected, got) in pairs {
        let scale = max_abs(expected).max(1e-300);
        for i in 0..6 {
            assert_eq!(
                expected[i].is_nan(),
                got[i].is_nan(),
                "{what}: {name}_{} row {k}",
                i + 1
            );
            if !expected[i].is_nan() {
                assert!(
                    (expected[i] - got[i]).abs() <= REL * scale,
                    "{what}: {name}_{} row {k}: {} vs {}",
                    i + 1,
                    got[i],
                    expected[i]
                );
            }
        }
    }
}

/// Every leg kind, and robots mixing them.
const KINDS: [Kind; 5] = [
    Kind::Ups,
    Kind::Rus,
    Kind::Pus,
    Kind::RusTilted,
    Kind::Mixed,
];

#[test]
fn batched_equals_the_scalar_reference_on_random_robots_and_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(606);
    let isas = isas();
    let mut compared = 0;
    for r in 0..40 {
        let kind = KINDS[r % KINDS.len()];
        let spec = random_robot(&mut rng, kind, FULL);
        let robot = spec.robot();
        let model =
            KernelModel::new(&robot).expect("a robot of six legs and six degrees of freedom");
        // 19 samples: two full AVX-512 batches and a tail of 3 (four
        // AVX2 batches and a tail of 3).
        let states: Vec<State> = (0..19)
            .map(|k| random_state(&mut rng, &spec, &robot, k == 0 && r % 2 == 0))
            .collect();
        for &isa in &isas {
            let out = run(&model, isa, &states);
            assert_eq!(out.len(), states.len());
            for (k, s) in states.iter().enumerate() {
                assert_eq!(out.status[k], Status::Ok);
                assert!(out.condition[k] >= 1.0 && out.condition[k].is_finite());
                assert_row_matches(&robot, s, &out, k, &format!("{kind:?} {}", isa.name()));
                compared += 1;
            }
        }
    }
    assert_eq!(compared, 40 * 19 * isas.len());
}

/// Lanes of one batch with every status the kernel can give, in shuffled
/// orders: each lane gets its own status and values, untouched by its
/// neighbours.
#[test]
fn lanes_with_mixed_statuses_do_not_disturb_each_other() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/workloads/robots/seed.toml");
    let robot = Robot::from_file(std::path::Path::new(path)).expect("seed");
    let model = KernelModel::new(&robot).expect("UPS");
    let good = |x: f64, vx: f64| {
        State::from_array(&[
            x, 0.01, 0.533, 0.02, -0.01, 0.03, vx, -0.05, 0.02, 0.1, 0.2, -0.1, 0.3, 0.1, -0.2,
            1.0, -0.5, 0.2,
        ])
    };
    let mut bad_nan = good(0.0, 0.1);
    bad_nan.angular_acceleration.y = f64::NAN;
    let mut bad_inf = good(0.0, 0.1);
    bad_inf.position.x = f64::INFINITY;
    let out_of_stroke = State::at_rest([0.0, 0.0, 1.5].into(), [0.0; 3].into());
    let collapsed = State::at_rest([0.0, 0.0, 0.0].into(), [0.0; 3].into());
    let overflow = {
        let mut s = good(0.0, 0.1);
        s.angular_velocity.x = 1e200;
        s
    };
    let mut pool = vec![
        good(0.001, 0.1),
        bad_nan,
        good(-0.002, -0.2),
        out_of_stroke,
        bad_inf,
        collapsed,
        overflow,
        good(0.003, 0.0),
        good(0.0, 0.3),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut seen = std::collections::BTreeSet::new();
    for round in 0..30 {
        for k in (1..pool.len()).rev() {
            pool.swap(k, rng.random_range(0..=k));
        }
        let n = 1 + round % pool.len();
        let states = &pool[..n];
        for isa in isas() {
            let out = run(&model, isa, states);
            for (k, s) in states.iter().enumerate() {
                assert_row_matches(&robot, s, &out, k, isa.name());
                seen.insert(out.status[k]);
            }
        }
    }
    for s in [Status::Ok, Status::NonFinite, Status::OutOfStroke] {
        assert!(seen.contains(&s), "no lane gave {s}");
    }
}

/// A pose with a leg along its U-joint's first axis, and a robot whose
/// legs cross so that J_r^{-1} is singular: the kernel gives the
/// reference's status.
#[test]
fn singular_poses_get_the_reference_status() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/workloads/robots/seed.toml");
    let robot = Robot::from_file(std::path::Path::new(path)).expect("seed");
    let model = KernelModel::new(&robot).expect("UPS");
    let leg = &robot.legs[0];
    let pardyn::model::LegKind::Ups { base, u_axis, .. } = &leg.kind else {
        panic!("UPS")
    };
    // Put B_1 on the line through A_1 along s1, at 0.5 m.
    let target = base + u_axis * 0.5;
    let position = target - leg.platform_point;
    let ujoint = State::at_rest(position, [0.0; 3].into());
    // The platform turned 90 degrees about x makes the legs' lines meet
    // badly or leave the stroke; whichever, the statuses must agree.
    let turned = State::at_rest(
        [0.0, 0.0, 0.533].into(),
        [std::f64::consts::FRAC_PI_2, 0.0, 0.0].into(),
    );
    let states = [ujoint, turned, ujoint];
    for isa in isas() {
        let out = run(&model, isa, &states);
        for (k, s) in states.iter().enumerate() {
            assert_row_matches(&robot, s, &out, k, isa.name());
        }
    }
    let reference = inverse_dynamics(&robot, &ujoint).status;
    assert!(
        matches!(reference, Status::SingularUjoint | Status::OutOfStroke),
        "{reference}"
    );
}

/// Poses on both sides of the condition limit (the seed robot without
/// its strokes, turned about z towards its singular yaw of 90 degrees),
/// alone and in batches with ordinary poses and with one another: the
/// kernel's statuses are the reference's in both modes (`run`), and its
/// exact condition number is the reference's. Values are not compared:
/// at a condition of 1e8 two sound solvers differ by more than 1e-12.
#[test]
fn statuses_agree_with_the_reference_near_the_condition_limit() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/workloads/robots/seed.toml");
    let mut robot = Robot::from_file(std::path::Path::new(path)).expect("seed");
    for leg in robot.legs.iter_mut() {
        leg.stroke = None;
    }
    let model = KernelModel::new(&robot).expect("UPS");
    let pose = |yaw: f64| State::at_rest([0.0, 0.0, 0.533].into(), [0.0, 0.0, yaw].into());
    let condition = |yaw: f64| {
        let mut g = RobotGeometry::default();
        let mut q = [0.0; 6];
        let _ = robot_geometry_into(&robot, &pose(yaw), &mut g, &mut q);
        g.condition
    };
    let singular = std::f64::consts::FRAC_PI_2;
    let mut near = Vec::new();
    for side in [1.0, -1.0] {
        // The offset from the singular yaw where the condition is the limit.
        let (mut close, mut far) = (1e-12, 1e-2);
        assert!(condition(singular + side * close) > JACOBIAN_CONDITION_LIMIT);
        assert!(condition(singular + side * far) < JACOBIAN_CONDITION_LIMIT);
        for _ in 0..100 {
            let mid = (close * far).sqrt();
            if condition(singular + side * mid) > JACOBIAN_CONDITION_LIMIT {
                close = mid;
            } else {
                far = mid;
            }
        }
        for f in [0.5, 0.9, 0.999, 1.001, 1.1, 1.5, 1.9, 2.5, 10.0, 1e3] {
            near.push(pose(singular + side * far * f));
        }
    }
    let ordinary = |k: usize| pose(0.01 * k as f64);
    let mut batches = vec![near.clone()];
    for (k, s) in near.iter().enumerate() {
        // Alone, then with ordinary poses before and after (every lane of
        // a full batch of either width, and tails).
        batches.push(vec![*s]);
        let mut batch: Vec<State> = (0..11).map(ordinary).collect();
        batch.insert(k % 12, *s);
        batches.push(batch);
    }
    let mut seen = std::collections::BTreeSet::new();
    for isa in isas() {
        for states in &batches {
            let out = run(&model, isa, states);
            for (k, s) in states.iter().enumerate() {
                let reference = inverse_dynamics(&robot, s).status;
                assert_eq!(out.status[k], reference, "{}: {s:?}", isa.name());
                if reference == Status::Ok {
                    let expected = condition(s.orientation.z);
                    assert!(
                        (out.condition[k] - expected).abs() <= 1e-6 * expected,
                        "{} vs {expected}",
                        out.condition[k]
                    );
                }
                seen.insert(reference);
            }
        }
    }
    assert!(seen.contains(&Status::Ok) && seen.contains(&Status::SingularJacobian));
}

#[test]
fn robots_with_fewer_than_six_degrees_of_freedom_have_no_batched_form() {
    for name in ["delta", "tsai-3upu"] {
        let path = format!(
            "{}/workloads/robots/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let robot = Robot::from_file(std::path::Path::new(&path)).expect(name);
        assert!(KernelModel::new(&robot).is_none());
    }
}

/// RUS, PUS and mixed robots (the shipped ones and random ones) over poses
/// far from home, with rates: lanes that are unreachable, out of stroke,
/// singular or ok side by side, each with the reference's status, NaN
/// pattern and values.
#[test]
fn rod_legs_get_the_reference_status_and_values_far_from_home() {
    let mut robots = Vec::new();
    for name in ["rus", "rus-tilted", "pus"] {
        let path = format!(
            "{}/workloads/robots/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let robot = Robot::from_file(std::path::Path::new(&path)).expect(name);
        let home = robot.home.expect("home");
        robots.push((name.to_string(), robot, home));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(707);
    for kind in [Kind::Rus, Kind::Pus, Kind::RusTilted, Kind::Mixed] {
        let spec = random_robot(&mut rng, kind, FULL);
        robots.push((format!("{kind:?}"), spec.robot(), spec.nominal));
    }
    let mut seen = std::collections::BTreeSet::new();
    for (name, robot, home) in &robots {
        let model = KernelModel::new(robot).expect(name);
        let states: Vec<State> = (0..64)
            .map(|_| {
                let mut x = [0.0; 18];
                for (i, xi) in x.iter_mut().enumerate() {
                    let spread = if i < 3 { 0.15 } else { 0.6 };
                    *xi = if i < 6 {
                        home[i] + rng.random_range(-spread..spread)
                    } else {
                        rng.random_range(-2.0..2.0)
                    };
                }
                State::from_array(&x)
            })
            .collect();
        for isa in isas() {
            let out = run(&model, isa, &states);
            for (k, s) in states.iter().enumerate() {
                assert_row_matches(robot, s, &out, k, &format!("{name} {}", isa.name()));
                seen.insert(out.status[k]);
            }
        }
    }
    for s in [Status::Ok, Status::Unreachable, Status::OutOfStroke] {
        assert!(seen.contains(&s), "no lane gave {s}: {seen:?}");
    }
}

/// The operation count runs the kernel itself on counting lanes: its
/// efforts equal the reference's, and it counts every square root and
/// division the model needs (two roots and one division per leg, one
/// division per pivot).
#[test]
fn the_operation_count_runs_the_kernel() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/workloads/robots/seed.toml");
    let robot = Robot::from_file(std::path::Path::new(path)).expect("seed");
    let model = KernelModel::new(&robot).expect("UPS");
    let x = [
        0.01, -0.02, 0.54, 0.03, -0.02, 0.05, 0.1, 0.2, -0.1, 0.3, -0.2, 0.1, 1.0, -0.5, 0.3, 2.0,
        1.0, -1.0,
    ];
    let (tau, n) = model.operation_count(&x);
    let reference = inverse_dynamics(&robot, &State::from_array(&x));
    let scale = max_abs(&reference.tau);
    for (t, r) in tau.iter().zip(&reference.tau) {
        assert!((t - r).abs() <= REL * scale);
    }
    assert_eq!(n.sqrt, 12);
    assert_eq!(n.div, 6 + 6);
    assert!(n.flops() > 1000, "{n:?}");
}

/// `pardyn direct` takes its actuator-space model from seven lanes of the
/// kernel: equal to the direct model on the MDH chains to 1e-12, and the kernel's
/// inverse of its accelerations gives back the efforts.
#[test]
fn direct_dynamics_through_the_kernel_equals_the_reference_and_inverts() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let mut ws = pardyn::dynamics::Workspace::default();
    for _ in 0..20 {
        let spec = random_robot(&mut rng, Kind::Ups, FULL);
        let robot = spec.robot();
        let dynamics = pardyn::dynamics::RobotDynamics::new(&robot);
        let model = dynamics.kernel().expect("UPS");
        for _ in 0..5 {
            let state = random_state(&mut rng, &spec, &robot, false);
            let tau: [f64; 6] = std::array::from_fn(|_| rng.random_range(-50.0..50.0));
            let a = dynamics.direct(&mut ws, &state, &tau);
            let b = pardyn::direct_dynamics(&robot, &state, &tau);
            assert_eq!(a.status, Status::Ok);
            assert_eq!(b.status, Status::Ok);
            let scale = max_abs(&b.acceleration);
            for k in 0..6 {
                assert!(
                    (a.acceleration[k] - b.acceleration[k]).abs() <= 1e-12 * scale,
                    "{:?} vs {:?}",
                    a.acceleration,
                    b.acceleration
                );
            }
            let mut s = state;
            s.acceleration = a.acceleration[..3]
                .try_into()
                .map(|v: [f64; 3]| v.into())
                .expect("3");
            s.angular_acceleration = a.acceleration[3..]
                .try_into()
                .map(|v: [f64; 3]| v.into())
                .expect("3");
            let back = run(model, pardyn::exec::kernel_isa(), &[s]);
            let tau_scale = max_abs(&tau);
            for (column, t) in back.tau.iter().zip(&tau) {
                assert!((column[0] - t).abs() <= 1e-12 * tau_scale);
            }
        }
    }
}

/// The robot without its carried body's parameters plus `w` (ten
/// inertial parameters, the order of `inertial_parameters`).
fn carrying(robot: &Robot, w: &[f64; 10]) -> Robot {
    let mut robot = robot.clone();
    let c = &mut robot.carried;
    c.mass += w[0];
    c.first_moment += pardyn::math::Vec3::new(w[1], w[2], w[3]);
    c.inertia += pardyn::math::Mat3::new(w[4], w[5], w[6], w[5], w[7], w[8], w[6], w[8], w[9]);
    robot
}

/// The carried body's regressor columns from the kernel's own lanes
/// (`inverse_payload`, every instruction set here, both condition modes)
/// equal `J_p^T Y w` from the chains' geometry and the regressor of
/// `dynamics::payload_regressor`, and the difference of the efforts of
/// the robot carrying `w` and of the robot as it is, to 1e-12 relative;
/// they are NaN where a sample is not ok, and the robot's own results are
/// `inverse_with`'s bit for bit. Random robots of every leg kind and
/// states, then the seed robot's lanes of mixed statuses; physical and
/// arbitrary directions.
#[test]
fn payload_columns_equal_the_regressor_and_a_difference_of_two_robots() {
    use pardyn::dynamics::payload_regressor::{inertial_parameters, wrench_regressor};
    use pardyn::kernel::PayloadColumns;
    use pardyn::math::{Mat3, Vec3};
    use pardyn::model::RigidBody;
    let mut rng = ChaCha8Rng::seed_from_u64(1313);
    let isas = isas();
    let seed = {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/workloads/robots/seed.toml");
        Robot::from_file(std::path::Path::new(path)).expect("seed")
    };
    let mixed = {
        let good = |x: f64| {
            State::from_array(&[
                x, 0.01, 0.533, 0.02, -0.01, 0.03, 0.1, -0.05, 0.02, 0.1, 0.2, -0.1, 0.3, 0.1,
                -0.2, 1.0, -0.5, 0.2,
            ])
        };
        let mut nan = good(0.0);
        nan.angular_acceleration.y = f64::NAN;
        let out_of_stroke = State::at_rest([0.0, 0.0, 1.5].into(), [0.0; 3].into());
        let collapsed = State::at_rest([0.0, 0.0, 0.0].into(), [0.0; 3].into());
        vec![
            good(0.001),
            nan,
            good(-0.002),
            out_of_stroke,
            good(0.003),
            collapsed,
            good(0.0),
        ]
    };
    let mut cases: Vec<(Robot, Vec<State>)> = (0..20)
        .map(|r| {
            let spec = random_robot(&mut rng, KINDS[r % KINDS.len()], FULL);
            let robot = spec.robot();
            let states = (0..11)
                .map(|k| random_state(&mut rng, &spec, &robot, k == 0))
                .collect();
            (robot, states)
        })
        .collect();
    cases.push((seed, mixed));
    let mut seen = std::collections::BTreeSet::new();
    for (robot, states) in &cases {
        let body = RigidBody {
            mass: rng.random_range(0.5..50.0),
            com: Vec3::from_fn(|_, _| rng.random_range(-0.2..0.2)),
            inertia: {
                let a = Mat3::from_fn(|_, _| rng.random_range(-0.3..0.3));
                a * a.transpose() + Mat3::identity() * 0.01
            },
        };
        let directions = [
            inertial_parameters(Some(&body)),
            std::array::from_fn(|_| rng.random_range(-2.0..2.0)),
            std::array::from_fn(|k| if k == 0 { 1.0 } else { 0.0 }),
        ];
        let model = KernelModel::new(robot).expect("six legs, six degrees of freedom");
        let loaded: Vec<KernelModel> = directions
            .iter()
            .map(|w| KernelModel::new(&carrying(robot, w)).expect("the same robot"))
            .collect();
        let cols = columns(states);
        let refs: [&[f64]; 18] = std::array::from_fn(|c| cols[c].as_slice());
        for &isa in &isas {
            for condition in [Condition::Exact, Condition::Omitted] {
                let mut plain = KernelOutput::default();
                model.inverse_with(isa, refs, condition, &mut plain);
                let mut out = KernelOutput::default();
                let mut payload = PayloadColumns::default();
                model.inverse_payload(isa, refs, condition, &directions, &mut out, &mut payload);
                assert_eq!(format!("{out:?}"), format!("{plain:?}"), "{}", isa.name());
                for (s, w) in directions.iter().enumerate() {
                    let mut other = KernelOutput::default();
                    loaded[s].inverse_with(isa, refs, condition, &mut other);
                    for (k, state) in states.iter().enumerate() {
                        seen.insert(out.status[k]);
                        let got: [f64; 6] = std::array::from_fn(|i| payload.column(s, i)[k]);
                        if out.status[k] != Status::Ok {
                            assert!(got.iter().all(|x| x.is_nan()), "row {k}: {got:?}");
                            continue;
                        }
                        let g = pardyn::kinematics::robot_geometry(robot, state)
                            .geometry
                            .expect("an ok pose");
                        let y = wrench_regressor(&g.rotation, state, &robot.gravity);
                        let regressor =
                            g.jacobian.transpose() * (y * nalgebra::SVector::<f64, 10>::from(*w));
                        let difference: [f64; 6] =
                            std::array::from_fn(|i| other.tau[i][k] - out.tau[i][k]);
                        let scale = max_abs(&got);
                        // The difference loses the digits the two efforts share.
                        let cancelled = scale.max(max_abs(&other.tau.each_ref().map(|c| c[k])));
                        for i in 0..6 {
                            assert!(
                                (got[i] - regressor[i]).abs() <= REL * scale,
                                "{}: direction {s}, row {k}, actuator {i}: {} vs {}",
                                isa.name(),
                                got[i],
                                regressor[i]
                            );
                            assert!(
                                (got[i] - difference[i]).abs() <= REL * cancelled,
                                "{}: direction {s}, row {k}, actuator {i}: {} vs {}",
                                isa.name(),
                                got[i],
                                difference[i]
                            );
                        }
                    }
                }
            }
        }
    }
    for s in [Status::Ok, Status::NonFinite, Status::OutOfStroke] {
        assert!(seen.contains(&s), "no lane gave {s}");
    }
}
