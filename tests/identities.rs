//! Identities the engine must satisfy by itself, without the oracle:
//! `J_r^{-1}` against finite differences of the engine's own inverse
//! geometric model, joint rates, statics against `J_p^T`, the direct model
//! as the inverse of the inverse model, symmetry, the shipped robots'
//! published static forces, statuses, and the structure of
//! `tau = A(X) dV + h(X, V)` (affine in `dV`, quadratic in `V`, a symmetric
//! Cartesian mass matrix and the power identity `V . C = V^T dM/dt V / 2`).

pub(crate) mod random;

use std::path::Path;

use nalgebra::{Matrix6, Vector6};
use pardyn::dynamics::actuator_space_model;
use pardyn::kinematics::{robot_geometry, RobotGeometry};
use pardyn::math::rotation_rpy;
use pardyn::{direct_dynamics, inverse_dynamics, InverseSample, Robot, State, Status};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use random::{
    exp_so3, random_robot, random_state, u, u3, Kind, Spec, Wrench, BARE, FULL, LOADS, M3, V3,
};

type M6 = Matrix6<f64>;
type V6 = Vector6<f64>;

/// Relative tolerance of the exact identities.
const REL: f64 = 1e-9;

fn read_shipped(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("workloads/robots")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn load(text: &str, name: &str) -> Robot {
    Robot::from_toml_str(text, Path::new(name))
        .unwrap_or_else(|e| panic!("the engine rejects {name}: {e}\n{text}"))
}

/// `[roll, pitch, yaw]` of `R = Rz(yaw) Ry(pitch) Rx(roll)` (pitch in
/// `[-pi/2, pi/2]`).
fn rpy_from_matrix(r: &M3) -> V3 {
    let pitch = (-r[(2, 0)]).atan2(r[(0, 0)].hypot(r[(1, 0)]));
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    V3::new(roll, pitch, yaw)
}

fn pose(p: V3, r: &M3) -> State {
    State::at_rest(p, rpy_from_matrix(r))
}

fn with_motion(s: &State, twist: &V6, accel: &V6) -> State {
    State {
        velocity: twist.fixed_rows::<3>(0).into_owned(),
        angular_velocity: twist.fixed_rows::<3>(3).into_owned(),
        acceleration: accel.fixed_rows::<3>(0).into_owned(),
        angular_acceleration: accel.fixed_rows::<3>(3).into_owned(),
        ..*s
    }
}

fn twist_of(s: &State) -> V6 {
    let (v, w) = (s.velocity, s.angular_velocity);
    V6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

fn accel_of(s: &State) -> V6 {
    let (a, dw) = (s.acceleration, s.angular_acceleration);
    V6::new(a.x, a.y, a.z, dw.x, dw.y, dw.z)
}

/// The engine's q at a pose, NaN where a leg has none.
fn q_at(robot: &Robot, p: V3, r: &M3) -> [f64; 6] {
    robot_geometry(robot, &pose(p, r)).q
}

/// `a - b`, angles (RUS) taken modulo 2 pi.
fn dq(a: f64, b: f64, kind: Kind) -> f64 {
    let d = a - b;
    if kind == Kind::Rus {
        d.sin().atan2(d.cos())
    } else {
        d
    }
}

fn geometry(robot: &Robot, s: &State) -> RobotGeometry {
    robot_geometry(robot, s)
        .geometry
        .unwrap_or_else(|status| panic!("status {status} at {s:?}"))
}

fn tau(robot: &Robot, s: &State) -> V6 {
    let out = inverse_dynamics(robot, s);
    assert_eq!(out.status, Status::Ok, "inverse dynamics at {s:?}");
    V6::from(out.tau)
}

fn inf_norm(x: &[f64]) -> f64 {
    x.iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// `|a - b|_inf <= rel * scale`, with a message.
fn assert_close(a: &[f64], b: &[f64], scale: f64, rel: f64, what: &str) {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let err = inf_norm(&d);
    assert!(
        err <= rel * scale,
        "{what}: |difference| = {err:.3e} > {rel:.0e} * {scale:.3e}\n  got      {a:?}\n  expected {b:?}"
    );
}

/// The platform pose moved by `t` along the twist `V` with acceleration
/// `dV`: `p + v t + a t^2/2`, `Exp(skew(w t + dw t^2/2)) R0` (whose angular
/// velocity and acceleration at `t = 0` are `w` and `dw`).
fn moved(p0: V3, r0: &M3, twist: &V6, accel: &V6, t: f64) -> (V3, M3) {
    let lin = |x: &V6| x.fixed_rows::<3>(0).into_owned();
    let ang = |x: &V6| x.fixed_rows::<3>(3).into_owned();
    let p = p0 + lin(twist) * t + lin(accel) * (0.5 * t * t);
    let r = exp_so3(ang(twist) * t + ang(accel) * (0.5 * t * t)) * r0;
    (p, r)
}

/// First and second derivatives at 0 of `f: R -> R^6`, central differences
/// with one Richardson step (error O(h^4)).
fn derivatives(f: impl Fn(f64) -> [f64; 6], h: f64, kind: Kind) -> ([f64; 6], [f64; 6]) {
    let f0 = f(0.0);
    let d = |h: f64| {
        let (fp, fm) = (f(h), f(-h));
        let d1: [f64; 6] =
            std::array::from_fn(|i| (dq(fp[i], f0[i], kind) - dq(fm[i], f0[i], kind)) / (2.0 * h));
        let d2: [f64; 6] =
            std::array::from_fn(|i| (dq(fp[i], f0[i], kind) + dq(fm[i], f0[i], kind)) / (h * h));
        (d1, d2)
    };
    let (a1, a2) = d(h);
    let (b1, b2) = d(h / 2.0);
    (
        std::array::from_fn(|i| (4.0 * b1[i] - a1[i]) / 3.0),
        std::array::from_fn(|i| (4.0 * b2[i] - a2[i]) / 3.0),
    )
}

#[test]
fn rpy_helper_inverts_the_contract_rotation() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..100 {
        let a = V3::new(
            u(&mut rng, -3.0, 3.0),
            u(&mut rng, -1.5, 1.5),
            u(&mut rng, -3.0, 3.0),
        );
        let r = rotation_rpy(a.x, a.y, a.z);
        let b = rpy_from_matrix(&r);
        assert!((b - a).amax() < 1e-12, "{a:?} -> {b:?}");
        // And Exp is a rotation about its argument by its length.
        let phi = u3(&mut rng, 1.5);
        let e = exp_so3(phi);
        assert!((e * e.transpose() - M3::identity()).amax() < 1e-14);
        assert!((e * phi - phi).amax() < 1e-14);
        let angle = ((e.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        assert!(
            (angle - phi.norm()).abs() < 1e-7,
            "{angle} vs {}",
            phi.norm()
        );
    }
}

// 1. J_r^{-1} against finite differences of q(X) -------------------------

/// Column k of `J_r^{-1}` is `dq/dt` along the unit twist `e_k`: translation
/// of `p`, or rotation `Exp(t skew(e_k)) R0` about the platform origin.
fn jacobian_inv_by_differences(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..6 {
        let spec = random_robot(&mut rng, kind, FULL);
        let robot = spec.robot();
        for _ in 0..3 {
            let s = random_state(&mut rng, &spec, &robot, true);
            let g = geometry(&robot, &s);
            let r0 = s.rotation();
            let scale = g.jacobian_inv.amax();
            for k in 0..6 {
                let mut e = V6::zeros();
                e[k] = 1.0;
                let (d1, _) = derivatives(
                    |t| {
                        let (p, r) = moved(s.position, &r0, &e, &V6::zeros(), t);
                        q_at(&robot, p, &r)
                    },
                    2e-4,
                    kind,
                );
                let col: Vec<f64> = g.jacobian_inv.column(k).iter().copied().collect();
                let err = inf_norm(&d1.iter().zip(&col).map(|(a, b)| a - b).collect::<Vec<_>>());
                worst = worst.max(err / scale);
                assert_close(
                    &col,
                    &d1,
                    scale,
                    1e-7,
                    &format!(
                        "{kind:?}: column {k} of J_r^-1 vs dq/dt along e_{k}\n{}",
                        spec.toml()
                    ),
                );
            }
        }
    }
    eprintln!("{kind:?}: worst |J_r^-1 - FD| / max|J_r^-1| = {worst:.2e}");
}

#[test]
fn jacobian_inv_is_the_derivative_of_q_ups() {
    jacobian_inv_by_differences(Kind::Ups, 101);
}

#[test]
fn jacobian_inv_is_the_derivative_of_q_rus() {
    jacobian_inv_by_differences(Kind::Rus, 102);
}

#[test]
fn jacobian_inv_is_the_derivative_of_q_pus() {
    jacobian_inv_by_differences(Kind::Pus, 103);
}

/// `J_p` is the inverse of `J_r^{-1}`.
#[test]
fn jacobian_is_the_inverse_of_jacobian_inv() {
    let mut rng = ChaCha8Rng::seed_from_u64(104);
    for kind in Kind::ALL {
        for _ in 0..5 {
            let spec = random_robot(&mut rng, kind, BARE);
            let robot = spec.robot();
            let s = random_state(&mut rng, &spec, &robot, true);
            let g = geometry(&robot, &s);
            let cond = g.jacobian_inv.amax() * g.jacobian.amax();
            let e = (g.jacobian_inv * g.jacobian - M6::identity()).amax();
            assert!(e < 1e-12 * cond, "{kind:?}: |J_r^-1 J_p - E| = {e:.3e}");
            assert!(g.condition.is_finite() && g.condition >= 1.0);
        }
    }
}

// 2. Joint rates and accelerations --------------------------------------

/// `qd` of the inverse model is `J_r^{-1} V` (exactly) and the derivative
/// of the engine's `q` along the motion; the actuated joint accelerations of
/// the legs' kinematics are its second derivative.
fn joint_rates(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..6 {
        let spec = random_robot(&mut rng, kind, FULL);
        let robot = spec.robot();
        for _ in 0..3 {
            let s = random_state(&mut rng, &spec, &robot, false);
            let g = geometry(&robot, &s);
            let (twist, accel) = (twist_of(&s), accel_of(&s));
            let out = inverse_dynamics(&robot, &s);
            assert_eq!(out.status, Status::Ok);
            let jv = g.jacobian_inv * twist;
            for i in 0..6 {
                let bound: f64 = (0..6)
                    .map(|k| (g.jacobian_inv[(i, k)] * twist[k]).abs())
                    .sum();
                assert!(
                    (out.qd[i] - jv[i]).abs() <= 1e-12 * bound,
                    "{kind:?}: qd[{i}] = {} but (J_r^-1 V)[{i}] = {}",
                    out.qd[i],
                    jv[i]
                );
            }
            let r0 = s.rotation();
            let (d1, d2) = derivatives(
                |t| {
                    let (p, r) = moved(s.position, &r0, &twist, &accel, t);
                    q_at(&robot, p, &r)
                },
                3e-4,
                kind,
            );
            assert_close(
                &out.qd,
                &d1,
                inf_norm(&out.qd),
                1e-7,
                &format!("{kind:?}: qd vs dq/dt"),
            );
            let qdd: Vec<f64> = (0..6)
                .map(|i| {
                    let leg = &robot.legs[i];
                    let (vb, ab) = g.attachment_motion(&s, i);
                    g.legs[i].joint_motion(&leg.chain, &vb, &ab).qdd[leg.chain.actuated]
                })
                .collect();
            assert_close(
                &qdd,
                &d2,
                inf_norm(&qdd),
                1e-6,
                &format!("{kind:?}: qdd vs d2q/dt2"),
            );
        }
    }
}

#[test]
fn joint_rates_ups() {
    joint_rates(Kind::Ups, 201);
}

#[test]
fn joint_rates_rus() {
    joint_rates(Kind::Rus, 202);
}

#[test]
fn joint_rates_pus() {
    joint_rates(Kind::Pus, 203);
}

// 3. Statics ------------------------------------------------------------

/// At rest, a mass `dm` added to the platform at its centre of mass `c`
/// changes tau by `J_p^T [-dm g; (R c) x (-dm g)]`, and an external wrench
/// by `-J_p^T [f; (R at) x f + m]`.
#[test]
fn statics_project_through_the_jacobian_transpose() {
    let mut rng = ChaCha8Rng::seed_from_u64(301);
    for kind in Kind::ALL {
        for _ in 0..6 {
            let spec = random_robot(&mut rng, kind, FULL);
            let base = Spec {
                wrench: None,
                ..spec.clone()
            };
            let robot = base.robot();
            let mut heavier = base.clone();
            let dm = u(&mut rng, 0.5, 3.0);
            heavier.platform.mass += dm;
            let heavier = heavier.robot();
            let w = Wrench {
                force: u3(&mut rng, 20.0),
                at: u3(&mut rng, 0.2),
                moment: u3(&mut rng, 5.0),
            };
            let loaded = Spec {
                wrench: Some(w),
                ..base.clone()
            }
            .robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &base, &robot, true);
                let g = geometry(&robot, &s);
                let r = s.rotation();
                let t0 = tau(&robot, &s);
                let force = -base.gravity * dm;
                let moment = (r * base.platform.com).cross(&force);
                let weight = V6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
                let expected = g.jacobian.transpose() * weight;
                let got = tau(&heavier, &s) - t0;
                assert_close(
                    got.as_slice(),
                    expected.as_slice(),
                    expected.amax(),
                    REL,
                    &format!("{kind:?}: tau(m + dm) - tau(m) vs J_p^T weight"),
                );
                let m = (r * w.at).cross(&w.force) + w.moment;
                let ext = V6::new(w.force.x, w.force.y, w.force.z, m.x, m.y, m.z);
                let expected = -(g.jacobian.transpose() * ext);
                let got = tau(&loaded, &s) - t0;
                assert_close(
                    got.as_slice(),
                    expected.as_slice(),
                    expected.amax(),
                    REL,
                    &format!("{kind:?}: tau(wrench) - tau(none) vs -J_p^T wrench"),
                );
            }
        }
    }
}

/// A payload `dm` at `c` acts at rest like the same mass added to the
/// platform's: `J_p^T [-dm g; (R c) x (-dm g)]`.
#[test]
fn payload_weight_projects_through_the_jacobian_transpose() {
    let mut rng = ChaCha8Rng::seed_from_u64(302);
    for kind in Kind::ALL {
        for _ in 0..4 {
            let mut spec = random_robot(&mut rng, kind, FULL);
            spec.payload = None;
            let robot = spec.robot();
            let mut with = spec.clone();
            let dm = u(&mut rng, 0.2, 3.0);
            let c = u3(&mut rng, 0.15);
            with.payload = Some(random::Rigid {
                mass: dm,
                com: c,
                inertia: M3::from_diagonal(&V3::new(0.01, 0.012, 0.015)),
            });
            let with = with.robot();
            let s = random_state(&mut rng, &spec, &robot, true);
            let g = geometry(&robot, &s);
            let force = -spec.gravity * dm;
            let moment = (s.rotation() * c).cross(&force);
            let weight = V6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
            let expected = g.jacobian.transpose() * weight;
            let got = tau(&with, &s) - tau(&robot, &s);
            assert_close(
                got.as_slice(),
                expected.as_slice(),
                expected.amax(),
                REL,
                &format!("{kind:?}: payload weight"),
            );
        }
    }
}

// 4. Direct and inverse models are each other's inverse ----------------

fn round_trips(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..8 {
        let spec = random_robot(&mut rng, kind, FULL);
        let robot = spec.robot();
        let rho = spec.radius;
        for _ in 0..4 {
            let s = random_state(&mut rng, &spec, &robot, false);
            // direct(inverse(state)) = the state's acceleration.
            let t = inverse_dynamics(&robot, &s);
            assert_eq!(t.status, Status::Ok);
            let d = direct_dynamics(&robot, &s, &t.tau);
            assert_eq!(d.status, Status::Ok);
            let a = accel_of(&s);
            let scaled = |x: &[f64]| -> Vec<f64> {
                (0..6)
                    .map(|k| if k < 3 { x[k] } else { x[k] * rho })
                    .collect()
            };
            let expected = scaled(a.as_slice());
            assert_close(
                &scaled(&d.acceleration),
                &expected,
                inf_norm(&expected),
                REL,
                &format!("{kind:?}: direct(inverse(state)) vs the state's [a; rho dw]"),
            );
            // inverse(direct(tau)) = tau, for efforts unrelated to any motion.
            let tau0: [f64; 6] =
                std::array::from_fn(|i| t.tau[i] + u(&mut rng, -1.0, 1.0) * inf_norm(&t.tau));
            let d = direct_dynamics(&robot, &s, &tau0);
            assert_eq!(d.status, Status::Ok);
            let back = inverse_dynamics(
                &robot,
                &with_motion(&s, &twist_of(&s), &V6::from(d.acceleration)),
            );
            assert_eq!(back.status, Status::Ok);
            assert_close(
                &back.tau,
                &tau0,
                inf_norm(&tau0),
                REL,
                &format!("{kind:?}: inverse(direct(tau)) vs tau"),
            );
        }
    }
}

#[test]
fn direct_and_inverse_round_trip_ups() {
    round_trips(Kind::Ups, 401);
}

#[test]
fn direct_and_inverse_round_trip_rus() {
    round_trips(Kind::Rus, 402);
}

#[test]
fn direct_and_inverse_round_trip_pus() {
    round_trips(Kind::Pus, 403);
}

/// The direct model uses the pose and twist only: the state's own
/// accelerations do not change its answer.
#[test]
fn direct_dynamics_ignores_the_state_acceleration() {
    let mut rng = ChaCha8Rng::seed_from_u64(404);
    let spec = random_robot(&mut rng, Kind::Ups, FULL);
    let robot = spec.robot();
    let s = random_state(&mut rng, &spec, &robot, false);
    let tau0 = [1.0, -2.0, 3.0, 0.5, 0.0, -1.0];
    let a = direct_dynamics(&robot, &s, &tau0);
    let b = direct_dynamics(&robot, &with_motion(&s, &twist_of(&s), &V6::zeros()), &tau0);
    assert_eq!(a.status, Status::Ok);
    assert_eq!(a.acceleration, b.acceleration);
}

// 5. Symmetry -------------------------------------------------------------

/// The seed robot is symmetric under 120-degree turns and a mirror; in pure
/// vertical translation its six actuators carry equal forces.
#[test]
fn seed_in_vertical_translation_loads_every_actuator_alike() {
    let robot = load(&read_shipped("seed.toml"), "seed.toml");
    for (z, vz, az) in [
        (0.45, 0.3, -2.0),
        (0.533, -0.1, 5.0),
        (0.62, 0.8, 0.7),
        (0.75, -0.5, -9.0),
        (0.9, 0.05, 1.5),
    ] {
        let s = State {
            position: V3::new(0.0, 0.0, z),
            velocity: V3::new(0.0, 0.0, vz),
            acceleration: V3::new(0.0, 0.0, az),
            ..State::default()
        };
        let out = inverse_dynamics(&robot, &s);
        assert_eq!(out.status, Status::Ok, "z = {z}");
        let mean = out.tau.iter().sum::<f64>() / 6.0;
        for (i, t) in out.tau.iter().enumerate() {
            assert!(
                (t - mean).abs() <= REL * mean.abs(),
                "z = {z}, vz = {vz}, az = {az}: tau[{i}] = {t} vs mean {mean} ({:?})",
                out.tau
            );
        }
        let q0 = out.q[0];
        assert!(
            out.q.iter().all(|q| (q - q0).abs() <= 1e-12 * q0),
            "{:?}",
            out.q
        );
        assert!(
            out.qd
                .iter()
                .all(|qd| (qd - out.qd[0]).abs() <= 1e-12 * vz.abs()),
            "{:?}",
            out.qd
        );
    }
}

// 6. Shipped robots' static forces -----------------------------------------

/// A regression pin of the shipped seed robot (1.65 N per actuator at home
/// is what this engine gave when the robot was shipped); the independent
/// check of the value is the oracle's (`tests/oracle`).
#[test]
fn regression_pin_seed_robot_holds_1_65_n_per_actuator_at_home() {
    let robot = load(&read_shipped("seed.toml"), "seed.toml");
    let s = State::at_rest(V3::new(0.0, 0.0, 0.533), V3::zeros());
    let out = inverse_dynamics(&robot, &s);
    assert_eq!(out.status, Status::Ok);
    for (i, t) in out.tau.iter().enumerate() {
        assert!(
            (t - 1.65).abs() <= REL * 1.65,
            "tau[{i}] = {t}, expected 1.65 N"
        );
    }
}

#[test]
fn tsai2000_static_forces_at_the_published_pose() {
    let robot = load(&read_shipped("tsai2000.toml"), "tsai2000.toml");
    let s = State::at_rest(V3::new(-1.5, 0.0, 1.0), V3::zeros());
    let out = inverse_dynamics(&robot, &s);
    assert_eq!(out.status, Status::Ok);
    for (i, t) in out.tau.iter().enumerate() {
        assert!(
            (7.2154..=7.2178).contains(t),
            "tau[{i}] = {t} N, expected 7.2154..7.2178 ({:?})",
            out.tau
        );
    }
}

// 7. Statuses ---------------------------------------------------------------

/// One UPS leg: base point, platform point, first U-joint axis, stroke.
type UpsLeg = (V3, V3, V3, Option<[f64; 2]>);

fn fmt3(x: V3) -> String {
    format!("[{:?}, {:?}, {:?}]", x.x, x.y, x.z)
}

/// A 6-UPS robot file from its legs.
fn ups_toml(legs: &[UpsLeg]) -> String {
    let mut s = String::from(
        "name = \"status\"\n[platform]\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\n\
         inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.02]]\n",
    );
    for (base, platform, u_axis, stroke) in legs {
        s.push_str(&format!(
            "\n[[legs]]\nkind = \"UPS\"\nbase = {}\nplatform = {}\nu_axis = {}\n",
            fmt3(*base),
            fmt3(*platform),
            fmt3(*u_axis)
        ));
        if let Some([lo, hi]) = stroke {
            s.push_str(&format!("stroke = [{lo:?}, {hi:?}]\n"));
        }
        s.push_str(
            "[legs.cylinder]\nmass = 0.1\ncom = 0.1\ninertia = [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-6]]\n\
             [legs.rod]\nmass = 0.05\ncom = 0.1\ninertia = [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-6]]\n",
        );
    }
    s
}

/// A seed-like hexapod: base joints on radius 0.5 in pairs 30 degrees apart,
/// platform joints on radius 0.3 in pairs 90 degrees apart, U-joint axes
/// tangent to the base circle.
fn hexapod_legs(stroke: Option<[f64; 2]>) -> Vec<UpsLeg> {
    let d = std::f64::consts::PI / 180.0;
    (0..6)
        .map(|i| {
            let j = (i / 2) as f64 * 120.0;
            let s = if i % 2 == 0 { -1.0 } else { 1.0 };
            let (tb, tp) = ((j + s * 15.0) * d, (j + s * 45.0) * d);
            let base = V3::new(0.5 * tb.cos(), 0.5 * tb.sin(), 0.0);
            let platform = V3::new(0.3 * tp.cos(), 0.3 * tp.sin(), 0.0);
            let u_axis = V3::new(-tb.sin(), tb.cos(), 0.0);
            (base, platform, u_axis, stroke)
        })
        .collect()
}

#[test]
fn status_out_of_stroke_gives_q_and_no_efforts() {
    let legs = hexapod_legs(Some([0.4, 1.1]));
    let robot = load(&ups_toml(&legs), "stroke.toml");
    let ok = inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, 0.6), V3::zeros()));
    assert_eq!(ok.status, Status::Ok);
    for (z, out_of) in [(0.2, true), (1.3, true), (0.6, false)] {
        let p = V3::new(0.0, 0.0, z);
        let out = inverse_dynamics(&robot, &State::at_rest(p, V3::zeros()));
        if !out_of {
            assert_eq!(out.status, Status::Ok);
            continue;
        }
        assert_eq!(out.status, Status::OutOfStroke, "z = {z}");
        assert_eq!(out.status.as_str(), "out_of_stroke");
        for (i, (base, platform, _, _)) in legs.iter().enumerate() {
            let expected = (p + platform - base).norm();
            assert!(
                (out.q[i] - expected).abs() <= 1e-14,
                "z = {z}: q[{i}] = {} but |B - A| = {expected}",
                out.q[i]
            );
            assert!(
                out.tau[i].is_nan() && out.qd[i].is_nan(),
                "z = {z}: {out:?}"
            );
        }
    }
    // One leg alone out of its stroke is enough.
    let mut legs1 = hexapod_legs(None);
    let q4 = (V3::new(0.0, 0.0, 0.6) + legs1[3].1 - legs1[3].0).norm();
    legs1[3].3 = Some([q4 + 1e-6, q4 + 0.5]);
    let robot = load(&ups_toml(&legs1), "stroke1.toml");
    let out = inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, 0.6), V3::zeros()));
    assert_eq!(out.status, Status::OutOfStroke);
    assert!(out.q.iter().all(|q| q.is_finite()), "{:?}", out.q);
    // The stroke is inclusive.
    legs1[3].3 = Some([q4 - 0.5, q4]);
    let robot = load(&ups_toml(&legs1), "stroke2.toml");
    let out = inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, 0.6), V3::zeros()));
    assert_eq!(out.status, Status::Ok);
}

/// A leg along its U-joint's first axis, within 1e-6 rad, is
/// `singular_ujoint`; 2e-6 rad away it is not.
#[test]
fn status_singular_ujoint() {
    let p = V3::new(0.0, 0.0, 0.55);
    for (tilt, singular) in [
        (0.0_f64, true),
        (5e-7, true),
        (-5e-7, true),
        (2e-6, false),
        (1e-3, false),
    ] {
        let mut legs = hexapod_legs(None);
        let (base, platform, _, _) = legs[2];
        let l = (p + platform - base).normalize();
        let side = l.cross(&V3::z()).normalize();
        legs[2].2 = (l + side * tilt.tan()) * 3.0;
        let robot = load(&ups_toml(&legs), "ujoint.toml");
        let out = inverse_dynamics(&robot, &State::at_rest(p, V3::zeros()));
        if singular {
            assert_eq!(out.status, Status::SingularUjoint, "tilt {tilt}");
            assert_eq!(out.status.as_str(), "singular_ujoint");
            assert!(out.tau.iter().chain(&out.qd).all(|t| t.is_nan()));
            let others = out.q.iter().enumerate().filter(|(i, _)| *i != 2);
            assert!(others.clone().all(|(_, q)| q.is_finite()), "{:?}", out.q);
        } else {
            assert_eq!(out.status, Status::Ok, "tilt {tilt}");
        }
    }
    // The reversed axis is the same line.
    let mut legs = hexapod_legs(None);
    let (base, platform, _, _) = legs[0];
    legs[0].2 = base - (p + platform);
    let robot = load(&ups_toml(&legs), "ujoint-reversed.toml");
    let out = inverse_dynamics(&robot, &State::at_rest(p, V3::zeros()));
    assert_eq!(out.status, Status::SingularUjoint);
}

/// The contract: a sample that is not `ok` has "q cells [that] hold the
/// joint variables where the inverse geometric model gave them
/// (out_of_stroke and the singular cases, so a user sees how far out a leg
/// is)". A UPS leg's `q_i = |B_i - A_i|` is given whatever its U-joint
/// does, so a `singular_ujoint` sample reports it for the singular leg too.
#[test]
fn singular_ujoint_reports_q_of_every_leg() {
    let p = V3::new(0.0, 0.0, 0.55);
    let mut legs = hexapod_legs(None);
    let (base, platform, _, _) = legs[2];
    legs[2].2 = p + platform - base;
    let robot = load(&ups_toml(&legs), "ujoint.toml");
    let out = inverse_dynamics(&robot, &State::at_rest(p, V3::zeros()));
    assert_eq!(out.status, Status::SingularUjoint);
    let expected = (p + platform - base).norm();
    assert!(
        (out.q[2] - expected).abs() <= 1e-14,
        "q[2] of the singular leg: got {}, expected |B - A| = {expected} (q = {:?})",
        out.q[2],
        out.q
    );
}

/// A NaN or infinity in any of the 18 state values is `non_finite`.
#[test]
fn status_non_finite_in_every_state_value() {
    let robot = load(&read_shipped("seed.toml"), "seed.toml");
    let good = State {
        position: V3::new(0.01, -0.02, 0.55),
        orientation: V3::new(0.02, -0.01, 0.03),
        velocity: V3::new(0.1, 0.2, -0.1),
        angular_velocity: V3::new(0.3, -0.2, 0.1),
        acceleration: V3::new(1.0, -0.5, 0.2),
        angular_acceleration: V3::new(-2.0, 1.0, 0.5),
    };
    assert_eq!(inverse_dynamics(&robot, &good).status, Status::Ok);
    for k in 0..18 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut x = good.to_array();
            x[k] = bad;
            let s = State::from_array(&x);
            let out = inverse_dynamics(&robot, &s);
            let col = State::COLUMNS[k];
            assert_eq!(out.status, Status::NonFinite, "{col} = {bad}");
            assert_eq!(out.status.as_str(), "non_finite");
            assert!(
                out.q
                    .iter()
                    .chain(&out.qd)
                    .chain(&out.tau)
                    .all(|x| x.is_nan()),
                "{col} = {bad}: {out:?}"
            );
            let d = direct_dynamics(&robot, &s, &[1.0; 6]);
            if k < 12 {
                assert_eq!(d.status, Status::NonFinite, "direct, {col} = {bad}");
                assert!(d.acceleration.iter().all(|x| x.is_nan()));
            } else {
                // The direct model does not read the state's accelerations.
                assert_eq!(d.status, Status::Ok, "direct, {col} = {bad}");
            }
        }
    }
    for i in 0..6 {
        let mut t = [1.0; 6];
        t[i] = f64::NAN;
        let d = direct_dynamics(&robot, &good, &t);
        assert_eq!(d.status, Status::NonFinite, "tau[{i}] = NaN");
    }
}

/// RUS and PUS legs that cannot reach their S-joint centres.
#[test]
fn status_unreachable() {
    let mut rng = ChaCha8Rng::seed_from_u64(701);
    for kind in [Kind::Rus, Kind::Pus] {
        for _ in 0..3 {
            let spec = random_robot(&mut rng, kind, BARE);
            let robot = spec.robot();
            let n = spec.nominal_state();
            assert_eq!(inverse_dynamics(&robot, &n).status, Status::Ok);
            for dp in [
                V3::new(0.0, 0.0, 5.0),
                V3::new(3.0, 0.0, 0.0),
                V3::new(0.0, -4.0, 1.0),
            ] {
                let s = State::at_rest(n.position + dp, n.orientation);
                let out = inverse_dynamics(&robot, &s);
                assert_eq!(out.status, Status::Unreachable, "{kind:?} moved by {dp:?}");
                assert_eq!(out.status.as_str(), "unreachable");
                assert!(out.tau.iter().chain(&out.qd).all(|x| x.is_nan()));
                assert!(
                    out.q.iter().any(|q| q.is_nan()),
                    "{kind:?}: some leg has no q: {:?}",
                    out.q
                );
                assert_eq!(
                    direct_dynamics(&robot, &s, &[0.0; 6]).status,
                    Status::Unreachable
                );
            }
        }
    }
}

/// Poses where `J_r^{-1}` is singular: the platform lowered into the base
/// plane (every leg horizontal, nothing resists a vertical force), and a
/// robot whose six legs are parallel (nothing resists a sideways force).
#[test]
fn status_singular_jacobian() {
    let robot = load(&ups_toml(&hexapod_legs(None)), "flat.toml");
    for z in [0.0, 1e-12] {
        let out = inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, z), V3::zeros()));
        assert_eq!(out.status, Status::SingularJacobian, "z = {z}");
        assert_eq!(out.status.as_str(), "singular_jacobian");
        assert!(out.q.iter().all(|q| q.is_finite()), "{:?}", out.q);
        assert!(out.tau.iter().all(|t| t.is_nan()));
    }
    assert_eq!(
        inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, 0.5), V3::zeros())).status,
        Status::Ok
    );
    let parallel: Vec<UpsLeg> = hexapod_legs(None)
        .into_iter()
        .map(|(_, platform, u_axis, stroke)| {
            (platform - V3::new(0.0, 0.0, 0.6), platform, u_axis, stroke)
        })
        .collect();
    let robot = load(&ups_toml(&parallel), "parallel.toml");
    for p in [V3::zeros(), V3::new(0.05, -0.02, 0.1)] {
        let s = State::at_rest(p, V3::zeros());
        let out = inverse_dynamics(&robot, &s);
        assert_eq!(
            out.status,
            Status::SingularJacobian,
            "parallel legs at {p:?}"
        );
        assert_eq!(
            direct_dynamics(&robot, &s, &[1.0; 6]).status,
            Status::SingularJacobian
        );
    }
}

/// A PUS leg whose rod is perpendicular to its rail (the two slider
/// positions coincide) has a singular leg Jacobian: `singular_leg`. The
/// numbers are dyadic, so the radicand is exactly zero.
#[test]
fn status_singular_leg() {
    let mut s = String::from(
        "[platform]\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\n\
         inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.02]]\n",
    );
    let d = std::f64::consts::PI / 180.0;
    for i in 0..6 {
        let (tb, tp) = if i == 0 {
            (0.0, 0.0)
        } else {
            (60.0 * i as f64 * d, (60.0 * i as f64 + 20.0) * d)
        };
        let base = if i == 0 {
            V3::new(1.0, 0.0, 0.0)
        } else {
            V3::new(tb.cos(), tb.sin(), 0.0)
        };
        let platform = if i == 0 {
            V3::new(0.5, 0.0, 0.0)
        } else {
            V3::new(0.5 * tp.cos(), 0.5 * tp.sin(), 0.0)
        };
        let rod = if i == 0 { 0.5 } else { 0.8 };
        s.push_str(&format!(
            "\n[[legs]]\nkind = \"PUS\"\nbase = {}\nplatform = {}\nrail = [0.0, 0.0, 1.0]\n\
             u_axis = {}\nrod_length = {rod:?}\nbranch = -1\n[legs.slider]\nmass = 0.2\n\
             [legs.rod]\nmass = 0.1\ncom = 0.2\ninertia = [[1e-3, 0, 0], [0, 1e-3, 0], [0, 0, 0]]\n",
            fmt3(base),
            fmt3(platform),
            fmt3(V3::new(-tb.sin(), tb.cos(), 0.0)),
        ));
    }
    let robot = load(&s, "singular-leg.toml");
    let out = inverse_dynamics(
        &robot,
        &State::at_rest(V3::new(0.0, 0.0, 0.25), V3::zeros()),
    );
    assert_eq!(out.status, Status::SingularLeg, "{out:?}");
    assert_eq!(out.status.as_str(), "singular_leg");
    assert!(out.tau.iter().chain(&out.qd).all(|x| x.is_nan()));
    assert_eq!(
        out.q[0], 0.25,
        "the singular leg's slider position: {:?}",
        out.q
    );
    assert!(out.q.iter().all(|q| q.is_finite()), "{:?}", out.q);
}

/// The order of the status table: a pose both out of stroke and singular is
/// `out_of_stroke`; a non-finite one is `non_finite` whatever else.
#[test]
fn status_first_reason_in_table_order() {
    let robot = load(&ups_toml(&hexapod_legs(Some([0.4, 1.1]))), "order.toml");
    let flat = State::at_rest(V3::zeros(), V3::zeros());
    assert_eq!(inverse_dynamics(&robot, &flat).status, Status::OutOfStroke);
    let mut x = flat.to_array();
    x[7] = f64::NAN;
    assert_eq!(
        inverse_dynamics(&robot, &State::from_array(&x)).status,
        Status::NonFinite
    );
}

// 8. Structure of tau = A(X) dV + h(X, V) ------------------------------------

/// `tau` is affine in the acceleration: `tau(a1) + tau(a2) - tau(0) = tau(a1 + a2)`.
#[test]
fn tau_is_affine_in_the_acceleration() {
    let mut rng = ChaCha8Rng::seed_from_u64(801);
    for kind in Kind::ALL {
        for _ in 0..5 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let twist = twist_of(&s);
                let a1 = accel_of(&random_state(&mut rng, &spec, &robot, false));
                let a2 = accel_of(&s);
                let at = |a: &V6| tau(&robot, &with_motion(&s, &twist, a));
                let (t1, t2, t0, t12) = (at(&a1), at(&a2), at(&V6::zeros()), at(&(a1 + a2)));
                let scale = t1.amax() + t2.amax() + t0.amax();
                assert_close(
                    (t1 + t2 - t0).as_slice(),
                    t12.as_slice(),
                    scale,
                    REL,
                    &format!("{kind:?}: tau(a1) + tau(a2) - tau(0) vs tau(a1 + a2)"),
                );
                let t3 = at(&(a1 * 2.5));
                assert_close(
                    (t0 + (t1 - t0) * 2.5).as_slice(),
                    t3.as_slice(),
                    scale * 2.5,
                    REL,
                    &format!("{kind:?}: tau(2.5 a1)"),
                );
            }
        }
    }
}

/// Without friction, the velocity terms are quadratic in the twist:
/// `tau(s V) - tau(0) = s^2 (tau(V) - tau(0))` at the same pose and
/// accelerations.
#[test]
fn velocity_terms_are_quadratic_without_friction() {
    let mut rng = ChaCha8Rng::seed_from_u64(802);
    for kind in Kind::ALL {
        for _ in 0..5 {
            let spec = random_robot(&mut rng, kind, LOADS);
            let robot = spec.robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let (twist, accel) = (twist_of(&s), accel_of(&s));
                let at = |k: f64| tau(&robot, &with_motion(&s, &(twist * k), &accel));
                let (t0, t1) = (at(0.0), at(1.0));
                let c = t1 - t0;
                for k in [-1.0, 0.5, 2.0, -3.0] {
                    let got = at(k) - t0;
                    let expected = c * (k * k);
                    assert_close(
                        got.as_slice(),
                        expected.as_slice(),
                        (t0.amax() + c.amax()) * k * k,
                        REL,
                        &format!("{kind:?}: velocity terms at {k} V"),
                    );
                }
            }
        }
    }
}

/// Friction adds `viscous qd + coulomb sign(qd)` to each actuator.
#[test]
fn friction_adds_viscous_and_coulomb_terms() {
    let mut rng = ChaCha8Rng::seed_from_u64(803);
    for kind in Kind::ALL {
        let bare = random_robot(&mut rng, kind, BARE);
        let mut rough = bare.clone();
        let mut coefficients = Vec::new();
        for leg in rough.legs.iter_mut() {
            leg.viscous = u(&mut rng, 0.0, 20.0);
            leg.coulomb = u(&mut rng, 0.0, 5.0);
            coefficients.push((leg.viscous, leg.coulomb));
        }
        let (robot, rough) = (bare.robot(), rough.robot());
        let s = random_state(&mut rng, &bare, &robot, false);
        let (a, b) = (inverse_dynamics(&robot, &s), inverse_dynamics(&rough, &s));
        let expected: Vec<f64> = (0..6)
            .map(|i| a.tau[i] + coefficients[i].0 * a.qd[i] + coefficients[i].1 * a.qd[i].signum())
            .collect();
        assert_close(
            &b.tau,
            &expected,
            inf_norm(&expected),
            REL,
            &format!("{kind:?}: friction"),
        );
        // At rest, sign(0) = 0: friction does nothing.
        let rest = State::at_rest(s.position, s.orientation);
        assert_eq!(
            tau(&robot, &rest),
            tau(&rough, &rest),
            "{kind:?}: friction at rest"
        );
    }
}

/// `M = J_r^{-T} A` is the Cartesian mass matrix: symmetric, positive
/// definite, and `V . J_r^{-T} (h(X, V) - h(X, 0)) = V^T (dM/dt) V / 2`
/// along the motion (power balance of the velocity terms; gravity and the
/// external wrench are in `h(X, 0)`). Without friction.
fn mass_matrix_and_power(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..5 {
        let spec = random_robot(&mut rng, kind, LOADS);
        let robot = spec.robot();
        for _ in 0..3 {
            let s = random_state(&mut rng, &spec, &robot, false);
            let twist = twist_of(&s);
            let mass = |st: &State| -> (M6, V6, V6) {
                let g = geometry(&robot, st);
                let (a, h) = actuator_space_model(&robot, &g, st);
                let (_, h0) =
                    actuator_space_model(&robot, &g, &State::at_rest(st.position, st.orientation));
                let jt = g.jacobian_inv.transpose();
                (jt * a, jt * h, jt * h0)
            };
            let (m, h, h0) = mass(&s);
            let asym = (m - m.transpose()).amax();
            assert!(
                asym <= REL * m.amax(),
                "{kind:?}: M not symmetric by {asym:.3e}\n{m}"
            );
            let sym = (m + m.transpose()) * 0.5;
            assert!(
                sym.cholesky().is_some(),
                "{kind:?}: M not positive definite\n{m}"
            );
            // dM/dt along X(t) = (p + v t, Exp(t w) R0), Richardson.
            let r0 = s.rotation();
            let m_at = |t: f64| {
                let (p, r) = moved(s.position, &r0, &twist, &V6::zeros(), t);
                mass(&pose(p, &r)).0
            };
            let fd = |h: f64| (m_at(h) - m_at(-h)) / (2.0 * h);
            let mdot = (fd(5e-4) * 4.0 - fd(1e-3)) / 3.0;
            let lhs = twist.dot(&(h - h0));
            let rhs = 0.5 * twist.dot(&(mdot * twist));
            let scale = twist.norm() * (h - h0).norm();
            worst = worst.max((lhs - rhs).abs() / scale);
            assert!(
                (lhs - rhs).abs() <= 1e-7 * scale,
                "{kind:?}: V . C = {lhs} but V^T dM/dt V / 2 = {rhs} (scale {scale:.3e})"
            );
        }
    }
    eprintln!("{kind:?}: worst |V.C - V^T dM/dt V/2| / (|V| |C|) = {worst:.2e}");
}

#[test]
fn mass_matrix_and_power_ups() {
    mass_matrix_and_power(Kind::Ups, 811);
}

#[test]
fn mass_matrix_and_power_rus() {
    mass_matrix_and_power(Kind::Rus, 812);
}

#[test]
fn mass_matrix_and_power_pus() {
    mass_matrix_and_power(Kind::Pus, 813);
}

/// With zero gravity and no external wrench, a robot at rest (even with
/// friction and a payload) needs no effort at all.
#[test]
fn no_gravity_no_wrench_no_effort_at_rest() {
    let mut rng = ChaCha8Rng::seed_from_u64(821);
    for kind in Kind::ALL {
        let mut spec = random_robot(&mut rng, kind, FULL);
        spec.gravity = V3::zeros();
        spec.wrench = None;
        let robot = spec.robot();
        let s = random_state(&mut rng, &spec, &robot, true);
        let t = tau(&robot, &s);
        assert!(t.amax() == 0.0, "{kind:?}: {t:?}");
    }
}

// 9. Invariance under changes of frame and of description ------------------

fn flip_xz_yz(i: &M3) -> M3 {
    let d = M3::from_diagonal(&V3::new(-1.0, -1.0, 1.0));
    d * i * d
}

/// The same robot described in a base frame moved by `(Q, t)`: every
/// base-frame point `x -> Q x + t`, every base-frame direction `d -> Q d`
/// (scaled by `k`, which the contract says does not matter), gravity and
/// the external force and couple turned by `Q`.
fn move_base(spec: &Spec, q: &M3, t: V3, k: f64) -> Spec {
    use random::LegSpec;
    let mut out = spec.clone();
    out.gravity = q * spec.gravity;
    if let Some(w) = &mut out.wrench {
        w.force = q * w.force;
        w.moment = q * w.moment;
    }
    for leg in &mut out.legs {
        leg.spec = match leg.spec {
            LegSpec::Ups {
                base,
                u_axis,
                cylinder,
                rod,
            } => LegSpec::Ups {
                base: q * base + t,
                u_axis: q * u_axis * k,
                cylinder,
                rod,
            },
            LegSpec::Rus {
                base,
                axis,
                crank_zero,
                crank_length,
                rod_length,
                branch,
                crank,
                rod,
            } => LegSpec::Rus {
                base: q * base + t,
                axis: q * axis * k,
                crank_zero: q * crank_zero / k,
                crank_length,
                rod_length,
                branch,
                crank,
                rod,
            },
            LegSpec::Pus {
                base,
                rail,
                u_axis,
                rod_length,
                branch,
                slider_mass,
                rod,
            } => LegSpec::Pus {
                base: q * base + t,
                rail: q * rail / k,
                u_axis: q * u_axis * k,
                rod_length,
                branch,
                slider_mass,
                rod,
            },
        };
    }
    out
}

/// A random rotation.
fn random_rotation(rng: &mut ChaCha8Rng) -> M3 {
    exp_so3(u3(rng, 2.0))
}

/// The engine's answer does not depend on where the base frame is: moving
/// the whole robot and its motion by a rigid transformation (and rescaling
/// every direction) leaves q, qd and tau unchanged.
#[test]
fn base_frame_invariance() {
    let mut rng = ChaCha8Rng::seed_from_u64(901);
    for kind in Kind::ALL {
        for _ in 0..4 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            let q = random_rotation(&mut rng);
            let t = u3(&mut rng, 1.0);
            let moved_robot = move_base(&spec, &q, t, u(&mut rng, 0.3, 3.0)).robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let s2 = State {
                    position: q * s.position + t,
                    orientation: rpy_from_matrix(&(q * s.rotation())),
                    velocity: q * s.velocity,
                    angular_velocity: q * s.angular_velocity,
                    acceleration: q * s.acceleration,
                    angular_acceleration: q * s.angular_acceleration,
                };
                let (a, b) = (
                    inverse_dynamics(&robot, &s),
                    inverse_dynamics(&moved_robot, &s2),
                );
                assert_eq!(b.status, Status::Ok, "{kind:?}: moved base");
                let what = format!("{kind:?}: base frame moved by Q = {q:?}, t = {t:?}");
                assert_same_sample(&a, &b, kind, &what);
            }
        }
    }
}

/// `a` and `b` describe the same motion of the same robot: equal q
/// (RUS angles modulo 2 pi), qd and tau.
fn assert_same_sample(a: &InverseSample, b: &InverseSample, kind: Kind, what: &str) {
    let qs: Vec<f64> = (0..6).map(|i| dq(b.q[i], a.q[i], kind)).collect();
    assert_close(
        &qs,
        &[0.0; 6],
        inf_norm(&a.q).max(1.0),
        REL,
        &format!("{what}: q"),
    );
    assert_close(&b.qd, &a.qd, inf_norm(&a.qd), REL, &format!("{what}: qd"));
    assert_close(
        &b.tau,
        &a.tau,
        inf_norm(&a.tau),
        REL,
        &format!("{what}: tau"),
    );
}

/// The engine's answer does not depend on the choice of the platform frame:
/// a frame turned by `Qp` and moved to `c` (platform coordinates) changes
/// `b_i -> Qp^T (b_i - c)`, the centres of mass and the wrench's point
/// likewise, the inertias to `Qp^T I Qp`, and the pose to `p + R c`,
/// `R Qp` with the velocity and acceleration of the new origin.
#[test]
fn platform_frame_invariance() {
    let mut rng = ChaCha8Rng::seed_from_u64(902);
    for kind in Kind::ALL {
        for _ in 0..4 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            // A small turn keeps the new frame's roll-pitch-yaw far from
            // gimbal lock; the offset is a few cm.
            let qp = exp_so3(u3(&mut rng, 0.3));
            let c = u3(&mut rng, 0.05);
            let mut other = spec.clone();
            let to_new = |x: V3| qp.transpose() * (x - c);
            let turn = |i: &M3| qp.transpose() * i * qp;
            for leg in &mut other.legs {
                leg.platform = to_new(leg.platform);
            }
            other.platform.com = to_new(spec.platform.com);
            other.platform.inertia = turn(&spec.platform.inertia);
            if let Some(p) = &mut other.payload {
                p.com = to_new(p.com);
                p.inertia = turn(&p.inertia);
            }
            if let Some(w) = &mut other.wrench {
                w.at = to_new(w.at);
            }
            let other = other.robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let r = s.rotation();
                let rc = r * c;
                let (w, dw) = (s.angular_velocity, s.angular_acceleration);
                let s2 = State {
                    position: s.position + rc,
                    orientation: rpy_from_matrix(&(r * qp)),
                    velocity: s.velocity + w.cross(&rc),
                    acceleration: s.acceleration + dw.cross(&rc) + w.cross(&w.cross(&rc)),
                    ..s
                };
                let (a, b) = (inverse_dynamics(&robot, &s), inverse_dynamics(&other, &s2));
                assert_eq!(b.status, Status::Ok, "{kind:?}: other platform frame");
                let what = format!("{kind:?}: platform frame turned by {qp:?} and moved to {c:?}");
                assert_same_sample(&a, &b, kind, &what);
            }
        }
    }
}

/// Reversing a U-joint's first axis flips the leg frame's x and y axes, so
/// the same physical leg bodies have the opposite xz and yz products of
/// inertia in the file: reversing both describes the same robot (UPS and
/// PUS, whose `u_axis` is free).
#[test]
fn reversed_u_axis_with_flipped_products_is_the_same_robot() {
    use random::LegSpec;
    let mut rng = ChaCha8Rng::seed_from_u64(903);
    for kind in [Kind::Ups, Kind::Pus] {
        for _ in 0..4 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            let mut other = spec.clone();
            let mut only_axis = spec.clone();
            for (leg, bare) in other.legs.iter_mut().zip(only_axis.legs.iter_mut()) {
                match &mut leg.spec {
                    LegSpec::Ups {
                        u_axis,
                        cylinder,
                        rod,
                        ..
                    } => {
                        *u_axis *= -0.6;
                        cylinder.inertia = flip_xz_yz(&cylinder.inertia);
                        rod.inertia = flip_xz_yz(&rod.inertia);
                    }
                    LegSpec::Pus { u_axis, rod, .. } => {
                        *u_axis *= -0.6;
                        rod.inertia = flip_xz_yz(&rod.inertia);
                    }
                    LegSpec::Rus { .. } => unreachable!(),
                }
                if let LegSpec::Ups { u_axis, .. } | LegSpec::Pus { u_axis, .. } = &mut bare.spec {
                    *u_axis *= -1.0;
                }
            }
            let (other, only_axis) = (other.robot(), only_axis.robot());
            let mut differs: f64 = 0.0;
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let (a, b) = (inverse_dynamics(&robot, &s), inverse_dynamics(&other, &s));
                assert_eq!(b.status, Status::Ok);
                let what = format!("{kind:?}: reversed u_axis, flipped products");
                assert_close(&b.q, &a.q, inf_norm(&a.q), REL, &format!("{what}: q"));
                assert_close(&b.qd, &a.qd, inf_norm(&a.qd), REL, &format!("{what}: qd"));
                assert_close(
                    &b.tau,
                    &a.tau,
                    inf_norm(&a.tau),
                    REL,
                    &format!("{what}: tau"),
                );
                let c = inverse_dynamics(&only_axis, &s);
                let d: Vec<f64> = (0..6).map(|i| c.tau[i] - a.tau[i]).collect();
                differs = differs.max(inf_norm(&d) / inf_norm(&a.tau));
            }
            // The sign is data: reversing the axis alone changes the robot.
            assert!(
                differs > 1e-6,
                "{kind:?}: reversing u_axis alone changed nothing ({differs:.2e})"
            );
        }
    }
}
