//! Inverse dynamic model of the whole robot by structural decomposition:
//! platform by Newton-Euler, each leg by recursive Newton-Euler, both
//! projected onto the actuators (eq. 16).

use super::leg::{leg_inverse_dynamics, LegContribution};
use super::platform::{external_wrench, platform_wrench};
use crate::kernel::KernelOutput;
use crate::kinematics::{robot_geometry_into, RobotGeometry};
use crate::math::{sign0, Real, Vec3, Vec6, LEGS};
use crate::model::Robot;
use crate::state::{State, Status};

/// One sample's inverse dynamics.
#[derive(Clone, Copy, Debug)]
pub struct InverseSample {
    /// `ok`, or why the sample could not be computed.
    pub status: Status,
    /// Actuated joint variables `q_i` (m or rad); NaN where unknown.
    pub q: [Real; LEGS],
    /// Actuated joint rates `qd_i`; NaN unless `status` is `ok`.
    pub qd: [Real; LEGS],
    /// Actuator efforts `tau_i` (N or N m), friction included; NaN unless
    /// `status` is `ok`.
    pub tau: [Real; LEGS],
}

/// Every intermediate of one sample, kept between samples so that the
/// per-sample path neither allocates nor copies large values (Pinocchio's
/// `Data`). One per thread.
#[derive(Clone, Debug)]
pub struct Workspace {
    /// The robot's geometry at the current pose.
    pub geometry: RobotGeometry,
    /// The batched kernel's results, where `RobotDynamics` asks it.
    pub kernel: KernelOutput,
}

impl Default for Workspace {
    fn default() -> Self {
        Self {
            geometry: RobotGeometry::default(),
            // The widest question `RobotDynamics` asks: seven lanes.
            kernel: KernelOutput::with_capacity(8),
        }
    }
}

/// Inverse dynamics of one sample: the actuator efforts that produce the
/// platform motion of `state`.
pub fn inverse_dynamics(robot: &Robot, state: &State) -> InverseSample {
    inverse_dynamics_with(robot, &mut Workspace::default(), state)
}

/// [`inverse_dynamics`] with a reusable workspace: the per-sample kernel.
pub fn inverse_dynamics_with(robot: &Robot, ws: &mut Workspace, state: &State) -> InverseSample {
    let mut out = InverseSample {
        status: Status::Ok,
        q: [Real::NAN; LEGS],
        qd: [Real::NAN; LEGS],
        tau: [Real::NAN; LEGS],
    };
    if !state.is_finite() {
        out.status = Status::NonFinite;
        return out;
    }
    if !moves_within_dof(robot, state) {
        out.status = Status::Unreachable;
        return out;
    }
    if let Err(status) = robot_geometry_into(robot, state, &mut ws.geometry, &mut out.q) {
        out.status = status;
        return out;
    }
    let (tau, qd) = actuator_efforts(robot, &ws.geometry, state);
    if tau.iter().chain(&qd).all(|x| x.is_finite()) {
        out.tau = tau;
        out.qd = qd;
    } else {
        out.status = Status::NonFinite;
    }
    out
}

/// Whether the twist and acceleration of `state` lie in the robot's
/// subspace of twists (always, for six degrees of freedom).
pub fn moves_within_dof(robot: &Robot, state: &State) -> bool {
    let dof = &robot.dof;
    dof.is_full()
        || (dof.holds_twist(&state.twist()) && dof.holds_twist(&state.acceleration_twist()))
}

/// Leg `i`'s contribution at the motion of `state`.
pub fn leg_contribution(
    robot: &Robot,
    geometry: &RobotGeometry,
    state: &State,
    i: usize,
) -> LegContribution {
    let leg = &robot.legs[i];
    let g = &geometry.legs[i];
    let (v_b, a_b) = geometry.attachment_motion(state, i);
    let motion = g.joint_motion(&leg.chain, &v_b, &a_b);
    let h = leg_inverse_dynamics(&leg.chain, g, &motion, &robot.gravity);
    let a = leg.chain.actuated;
    // The passive joints' efforts carried to B_i as a force on the platform
    // through J_i^{-T}(:, p_i), then to its origin by J_vi^T.
    let mut force = Vec3::zeros();
    for (j, h_j) in h.iter().enumerate() {
        if j != a {
            force += g.jacobian_inv.row(j).transpose() * *h_j;
        }
    }
    let moment = geometry.arm[i].cross(&force);
    LegContribution {
        actuated_effort: h[a],
        actuated_rate: motion.qd[a],
        platform_wrench: Vec6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z),
    }
}

/// Eq. (16) from the legs' contributions:
/// `Gamma = H^a + J_p^T [F_p + sum_i J_vi^T J_i^{-T}(:, p_i) H_i^p]`, less
/// the external wrench, plus joint friction, with `J_p^T = J_r^T S^T`
/// (eq. 3-5): the constraint wrenches of a platform with fewer than six
/// degrees of freedom do no work on `S` and drop out. Returns the efforts
/// and the actuated joint rates (zero beyond the robot's `n` actuators).
pub fn project_onto_actuators(
    robot: &Robot,
    geometry: &RobotGeometry,
    state: &State,
    legs: &[LegContribution],
) -> ([Real; LEGS], [Real; LEGS]) {
    let mut wrench = platform_wrench(&robot.carried, &geometry.rotation, state, &robot.gravity)
        - external_wrench(&robot.wrench, &geometry.rotation);
    for c in legs {
        wrench += c.platform_wrench;
    }
    let projected = if robot.dof.is_full() {
        geometry.jacobian.transpose() * wrench
    } else {
        geometry.jacobian.transpose() * robot.dof.reduce(&wrench)
    };
    let mut tau = [0.0; LEGS];
    let mut qd = [0.0; LEGS];
    for (i, (leg, c)) in robot.legs.iter().zip(legs).enumerate() {
        qd[i] = c.actuated_rate;
        tau[i] =
            c.actuated_effort + projected[i] + leg.viscous * qd[i] + leg.coulomb * sign0(qd[i]);
    }
    (tau, qd)
}

/// Eq. (16) at the motion of `state`: every leg's contribution, projected.
/// Returns the efforts and the actuated joint rates.
pub fn actuator_efforts(
    robot: &Robot,
    geometry: &RobotGeometry,
    state: &State,
) -> ([Real; LEGS], [Real; LEGS]) {
    let mut legs = [LegContribution::default(); LEGS];
    for (i, slot) in legs.iter_mut().enumerate().take(robot.legs.len()) {
        *slot = leg_contribution(robot, geometry, state, i);
    }
    project_onto_actuators(robot, geometry, state, &legs[..robot.legs.len()])
}
