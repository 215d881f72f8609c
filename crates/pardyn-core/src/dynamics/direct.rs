//! Direct dynamic model: platform acceleration from actuator efforts.
//!
//! The inverse model is affine in the platform acceleration `dV`:
//! `Gamma = A(X) dV + h(X, V)`. Its Cartesian-to-actuator inertia `A` and
//! bias `h` therefore come from the inverse model itself, `h` at zero
//! acceleration and column k of `A` at unit acceleration k less `h`; then
//! `dV` solves `A dV = Gamma - h`. With fewer than six degrees of freedom
//! the unit accelerations are the columns of `S` (`dV = S dV_r`, `S`
//! constant), which give `A S`; `A = (A S) S^T` (its `n` rows) holds for
//! every acceleration in the subspace, and `dV_r` solves `A S dV_r = Gamma
//! - h`.

use super::inverse::actuator_efforts;
use super::inverse::Workspace;
use crate::kinematics::{robot_geometry_into, RobotGeometry};
use crate::math::{Mat6, Real, Vec3, Vec6, LEGS};
use crate::model::{Dof, Robot};
use crate::state::{State, Status};

/// One sample's direct dynamics.
#[derive(Clone, Copy, Debug)]
pub struct DirectSample {
    /// `ok`, or why the sample could not be computed.
    pub status: Status,
    /// `[a; dw]`, base frame (m/s^2, rad/s^2); NaN unless `status` is `ok`.
    pub acceleration: [Real; 6],
}

/// `A(X)` and `h(X, V)` of `Gamma = A dV + h` at the pose and twist of
/// `state` (its acceleration is not used). For a robot with `n < 6`
/// degrees of freedom `A` has `n` rows (the rest zero) and holds for
/// accelerations `dV` in its subspace.
pub fn actuator_space_model(
    robot: &Robot,
    geometry: &RobotGeometry,
    state: &State,
) -> (Mat6, Vec6) {
    let mut s = *state;
    s.acceleration = Vec3::zeros();
    s.angular_acceleration = Vec3::zeros();
    let bias = Vec6::from(actuator_efforts(robot, geometry, &s).0);
    let mut inertia = Mat6::zeros();
    let dof = &robot.dof;
    // The unit accelerations along S's columns (the six unit twists for
    // six degrees of freedom).
    for k in 0..dof.count() {
        let mut unit = s;
        unit.set_acceleration(&dof.column(k));
        let column = Vec6::from(actuator_efforts(robot, geometry, &unit).0) - bias;
        inertia.set_column(k, &column);
    }
    if !dof.is_full() {
        let reduced = inertia;
        inertia = Mat6::zeros();
        for k in 0..dof.count() {
            inertia += reduced.column(k) * dof.column(k).transpose();
        }
    }
    (inertia, bias)
}

/// Direct dynamics of one sample: the platform acceleration that the
/// efforts `tau` produce at the pose and twist of `state`.
pub fn direct_dynamics(robot: &Robot, state: &State, tau: &[Real; LEGS]) -> DirectSample {
    direct_dynamics_with(robot, &mut Workspace::default(), state, tau)
}

/// [`direct_dynamics`] with a reusable workspace.
pub fn direct_dynamics_with(
    robot: &Robot,
    ws: &mut Workspace,
    state: &State,
    tau: &[Real; LEGS],
) -> DirectSample {
    let mut out = DirectSample {
        status: Status::Ok,
        acceleration: [Real::NAN; 6],
    };
    let mut s = *state;
    s.acceleration = Vec3::zeros();
    s.angular_acceleration = Vec3::zeros();
    if !s.is_finite() || !tau.iter().all(|x| x.is_finite()) {
        out.status = Status::NonFinite;
        return out;
    }
    let mut q = [Real::NAN; LEGS];
    if let Err(status) = robot_geometry_into(robot, &s, &mut ws.geometry, &mut q) {
        out.status = status;
        return out;
    }
    if !super::inverse::moves_within_dof(robot, &s) {
        out.status = Status::Unreachable;
        return out;
    }
    let (inertia, bias) = actuator_space_model(robot, &ws.geometry, &s);
    solve_in_subspace(&robot.dof, &inertia, &bias, tau)
}

/// `dV` from `A dV = Gamma - h` in the subspace `dof`: `dV = S dV_r` with
/// `A S dV_r = Gamma - h` (the efforts beyond its `n` actuators ignored).
pub fn solve_in_subspace(
    dof: &Dof,
    inertia: &Mat6,
    bias: &Vec6,
    tau: &[Real; LEGS],
) -> DirectSample {
    if dof.is_full() {
        return solve_for_acceleration(inertia, bias, tau);
    }
    // A S, padded with the identity so that it solves as a whole.
    let mut reduced = Mat6::identity();
    for k in 0..dof.count() {
        reduced.set_column(k, &(inertia * dof.column(k)));
    }
    let mut tau = *tau;
    tau[dof.count()..].fill(0.0);
    let mut sample = solve_for_acceleration(&reduced, bias, &tau);
    if sample.status == Status::Ok {
        sample.acceleration = dof.expand(&Vec6::from(sample.acceleration)).into();
    }
    sample
}

/// `dV` from `A dV = Gamma - h`; `singular_jacobian` if `A` cannot be
/// solved or the result is not finite.
pub fn solve_for_acceleration(inertia: &Mat6, bias: &Vec6, tau: &[Real; LEGS]) -> DirectSample {
    match inertia.lu().solve(&(Vec6::from(*tau) - bias)) {
        Some(a) if a.iter().all(|x| x.is_finite()) => DirectSample {
            status: Status::Ok,
            acceleration: a.into(),
        },
        _ => DirectSample {
            status: Status::SingularJacobian,
            acceleration: [Real::NAN; 6],
        },
    }
}
