//! Kinematics of the whole robot at one sample: every leg's inverse
//! geometric model and Jacobian, the robot's inverse Jacobian `J_r^{-1}`
//! from the legs (eq. 26) and its inverse `J_r` (`J_p = S J_r`, eq. 2-5),
//! the legs' constraints where the platform has fewer than six degrees of
//! freedom, and the legs' joint rates and accelerations from the platform
//! motion.

mod constraints;
pub mod leg;

use crate::math::{invert6, Mat3, Mat6, Real, Vec3, Vec6, LEGS};
use crate::model::{Leg, Robot};
use crate::state::{State, Status};
pub use constraints::{cross_axis, validate_degrees_of_freedom};
pub use leg::{
    acceleration_recursion, inverse_geometry, leg_geometry, velocity_recursion, JointPositions,
    LegGeometry, LegMotion, LinkMotion, LEG_JACOBIAN_THRESHOLD, UJOINT_THRESHOLD,
};

/// Largest 1-norm condition number of the scaled `J_r^{-1}` (angular
/// columns times the platform radius, so that the matrix is unit-free)
/// before a pose is reported `singular_jacobian`.
pub const JACOBIAN_CONDITION_LIMIT: Real = 1e8;

/// Position-level kinematics of the robot at one pose.
#[derive(Clone, Copy, Debug)]
pub struct RobotGeometry {
    /// `R`, platform orientation.
    pub rotation: Mat3,
    /// `R b_i`: each S-joint centre relative to the platform origin, base
    /// axes, m (the first `n` entries).
    pub arm: [Vec3; LEGS],
    /// Each leg's geometry (the first `n` entries).
    pub legs: [LegGeometry; LEGS],
    /// `J_r^{-1}` of eq. (26): `qd_a = J_r^{-1} V_r`, rows `L_i J_vi S`
    /// (`V_r = V_p`, `S = E_6` for six degrees of freedom). For `n < 6`
    /// its `n x n` block is `J_r^{-1}` and the rest is the identity's, so
    /// that it inverts as a whole.
    pub jacobian_inv: Mat6,
    /// `J_r`: `V_r = J_r qd_a`, `V_p = S J_r qd_a` (eq. 2-5); padded as
    /// `jacobian_inv` is.
    pub jacobian: Mat6,
    /// 1-norm condition number of the scaled `J_r^{-1}`.
    pub condition: Real,
}

/// What the inverse geometric model gives for a pose: every leg's
/// actuated variable where it could be solved (NaN otherwise) and the
/// geometry if every check passed.
pub struct GeometryOutcome {
    /// `q_i` per leg, NaN where unknown.
    pub q: [Real; LEGS],
    /// The geometry, or the first failing reason in reporting order.
    pub geometry: Result<RobotGeometry, Status>,
}

impl Default for RobotGeometry {
    fn default() -> Self {
        Self {
            rotation: Mat3::identity(),
            arm: [Vec3::zeros(); LEGS],
            legs: [LegGeometry::default(); LEGS],
            jacobian_inv: Mat6::identity(),
            jacobian: Mat6::identity(),
            condition: 1.0,
        }
    }
}

/// Inverse geometric model of the robot and its Jacobians at the pose of
/// `state` (its velocities are not used), as a value: for tools and
/// tests. The per-sample path uses [`robot_geometry_into`].
pub fn robot_geometry(robot: &Robot, state: &State) -> GeometryOutcome {
    let mut g = RobotGeometry::default();
    let mut q = [Real::NAN; LEGS];
    let geometry = robot_geometry_into(robot, state, &mut g, &mut q).map(|()| g);
    GeometryOutcome { q, geometry }
}

/// Fills `g` with the robot's geometry at the pose of `state`, and `q`
/// with every leg's actuated variable where the leg's inverse geometric
/// model could be solved (NaN otherwise; zero beyond the robot's legs). Fails with the first reason in
/// reporting order; `g` is then incomplete.
pub fn robot_geometry_into(
    robot: &Robot,
    state: &State,
    g: &mut RobotGeometry,
    q: &mut [Real; LEGS],
) -> Result<(), Status> {
    *q = [Real::NAN; LEGS];
    if !(state.position.iter().chain(state.orientation.iter())).all(|x| x.is_finite()) {
        return Err(Status::NonFinite);
    }
    if !robot.dof.is_full() {
        let (p, o) = (state.position, state.orientation);
        if !robot.dof.holds_pose(&[p.x, p.y, p.z, o.x, o.y, o.z]) {
            return Err(Status::Unreachable);
        }
    }
    let (placed, stroke) = place_legs(robot, state, g, q);
    let status = placed.worst(stroke);
    if status != Status::Ok {
        return Err(status);
    }
    if !robot.dof.is_full() {
        constraints::check(robot, g)?;
    }
    robot_jacobian(robot, g)
}

/// Every leg's inverse geometric model and geometry at the pose of `state`
/// into `g` and `q` (`q` as [`robot_geometry_into`] says). Returns the
/// worst reason a leg's geometry could not be computed (`ok` if `g` is
/// complete) and, apart, the worst of the strokes.
pub(crate) fn place_legs(
    robot: &Robot,
    state: &State,
    g: &mut RobotGeometry,
    q: &mut [Real; LEGS],
) -> (Status, Status) {
    g.rotation = state.rotation();
    let (mut placed, mut stroke) = (Status::Ok, Status::Ok);
    for (i, leg) in robot.legs.iter().enumerate() {
        g.arm[i] = g.rotation * leg.platform_point;
        let b_o = state.position + g.arm[i];
        let (qa, jp) = match inverse_geometry(leg, &b_o) {
            Ok(x) => x,
            Err((s, qa)) => {
                q[i] = qa;
                placed = placed.worst(s);
                stroke = stroke.worst(stroke_status(leg, qa));
                continue;
            }
        };
        q[i] = qa;
        stroke = stroke.worst(stroke_status(leg, qa));
        if let Err(s) = leg_geometry(&leg.chain, qa, &jp, &mut g.legs[i]) {
            placed = placed.worst(s);
        }
    }
    q[robot.legs.len()..].fill(0.0);
    (placed, stroke)
}

/// `out_of_stroke` if `q` is outside the leg's stroke, else `ok`.
fn stroke_status(leg: &Leg, q: Real) -> Status {
    match leg.stroke {
        Some([lo, hi]) if q.is_nan() || q < lo || q > hi => Status::OutOfStroke,
        _ => Status::Ok,
    }
}

/// Eq. (26): row i of `J_r^{-1}` is `L_i J_vi S`, with
/// `L_i J_vi = [L_i, (R b_i x L_i^T)^T]`, `L_i` the actuated row of
/// `J_i^{-1}` (eq. 24) and `J_vi = [E_3, -skew(R b_i)]` (eq. 14); then
/// `J_r` and the condition number of the scaled `J_r^{-1}`.
fn robot_jacobian(robot: &Robot, g: &mut RobotGeometry) -> Result<(), Status> {
    let dof = &robot.dof;
    for (i, leg) in robot.legs.iter().enumerate() {
        let l = g.legs[i].jacobian_inv.row(leg.chain.actuated).transpose();
        let angular = g.arm[i].cross(&l);
        let row = Vec6::new(l.x, l.y, l.z, angular.x, angular.y, angular.z);
        if dof.is_full() {
            for k in 0..6 {
                g.jacobian_inv[(i, k)] = row[k];
            }
        } else {
            for k in 0..dof.count() {
                g.jacobian_inv[(i, k)] = row.dot(&dof.column(k));
            }
        }
    }
    g.jacobian = invert6(&g.jacobian_inv).ok_or(Status::SingularJacobian)?;
    // 1-norms of J_r^{-1} D and of its inverse D^{-1} J_r, with D scaling
    // the angular columns by 1/rho, without forming them.
    let rho = robot.platform_radius;
    let n = dof.count();
    let scale = |k: usize| if dof.is_angular(k) { rho } else { 1.0 };
    let mut norm = 0.0;
    let mut norm_inv = 0.0;
    for k in 0..n {
        let column: Real = (0..n).map(|r| g.jacobian_inv[(r, k)].abs()).sum();
        norm = Real::max(norm, column / scale(k));
        let column_inv: Real = (0..n).map(|r| g.jacobian[(r, k)].abs() * scale(r)).sum();
        norm_inv = Real::max(norm_inv, column_inv);
    }
    g.condition = norm * norm_inv;
    if g.condition.is_nan() || g.condition > JACOBIAN_CONDITION_LIMIT {
        return Err(Status::SingularJacobian);
    }
    Ok(())
}

impl RobotGeometry {
    /// Velocity and acceleration of `B_i` from the platform's twist and
    /// acceleration: `v_Bi = v + w x R b_i` (eq. 14) and its derivative.
    pub fn attachment_motion(&self, state: &State, i: usize) -> (Vec3, Vec3) {
        let (w, r) = (state.angular_velocity, self.arm[i]);
        let v = state.velocity + w.cross(&r);
        let a = state.acceleration + state.angular_acceleration.cross(&r) + w.cross(&w.cross(&r));
        (v, a)
    }

    /// Actuated joint rates `qd_a = J_r^{-1} S^T V_p` (eq. 2-5, 26) at the
    /// twist of `state` (zero beyond the robot's `n` actuators).
    pub fn joint_rates(&self, robot: &Robot, state: &State) -> [Real; LEGS] {
        let twist = state.twist();
        let mut qd: [Real; LEGS] = if robot.dof.is_full() {
            (self.jacobian_inv * twist).into()
        } else {
            (self.jacobian_inv * robot.dof.reduce(&twist)).into()
        };
        qd[robot.dof.count()..].fill(0.0);
        qd
    }
}
