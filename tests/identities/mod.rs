//! Identities the engine must satisfy by itself, without the oracle:
//! `J_r^{-1}` against finite differences of the engine's own inverse
//! geometric model, joint rates, statics against `J_p^T`, the direct model
//! as the inverse of the inverse model, symmetry, the shipped robots'
//! published static forces, statuses, and the structure of
//! `tau = A(X) dV + h(X, V)` (affine in `dV`, quadratic in `V`, a symmetric
//! Cartesian mass matrix and the power identity `V . C = V^T dM/dt V / 2`).

mod frames;
mod inverse_of_direct;
mod jacobian;
pub(crate) mod random;
mod rates;
mod shipped;
mod statics;
mod statuses;
mod structure;
mod symmetry;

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
    if kind.is_rus() {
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
