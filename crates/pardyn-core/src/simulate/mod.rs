//! Simulation: the direct dynamic model integrated over time under a force
//! program, from an initial pose and twist.
//!
//! The integrated state is `y = [p, q, v, w]`: the platform origin `p`, the
//! orientation as a unit quaternion `q` (so no roll/pitch/yaw singularity
//! lies in the way), the velocity `v` and the angular velocity `w`, all in
//! the base frame (the contract's twist). It obeys
//!
//! - `dp/dt = v`, `dv/dt = a`, `dw/dt = dw` with `[a; dw]` from the direct
//!   model `A(X) dV = tau - h(X, V)` (`dynamics::direct`, eq. 16 inverted);
//! - `dq/dt = (0, w) q / 2`: `dR/dt = skew(w) R` written for a quaternion,
//!   with `w` in the base frame, hence on the left.
//!
//! After every step `q` is scaled back to unit length; the output gives
//! roll, pitch and yaw of `R(q)` (`trajectory::rpy_from_rotation`), roll and
//! yaw unwrapped to stay continuous.
//!
//! Integration runs from one breakpoint to the next (output times, the
//! force program's breakpoints), so a step never straddles a jump of the
//! forces. The methods ([`Method`]) are classical RK4 with a fixed step and
//! Dormand-Prince 5(4) with error control.
//!
//! A run stops early with a status when the plant cannot be evaluated:
//! `out_of_stroke`, `singular_ujoint`, `singular_leg`, `singular_jacobian`
//! (also when `det J_r^{-1}` changes sign between two steps: the motion went
//! through a parallel singularity), a reference that cannot be computed
//! (`reference_<status>`), or a step size below `1e-12` relative to the time
//! (`step_size_underflow`). The step is halved down to `stop_resolution`
//! to find where: the last row is the first state found that failed.

mod forces;
mod integrator;
mod spec;

pub use forces::{
    Actuation, ForceFileError, ForceProgram, ForceTable, Gains, Instant, PlantView, Program,
};
pub use integrator::{dopri5_step, error_ratio, rk4_step, OdeSystem, Vector};
pub use spec::{ProgramKind, SimulationSpec};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rotation_rpy;

    #[test]
    fn the_rotation_vector_keeps_small_angles_exact() {
        for angle in [1e-14, 1e-9, 1e-4, 0.3, 1.5, 3.0] {
            let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
            let m = *nalgebra::Rotation3::from_scaled_axis(axis * angle).matrix();
            let v = rotation_vector(&m);
            assert!((v - axis * angle).norm() <= 1e-12 * angle, "{angle}: {v}");
        }
        let m = rotation_rpy(0.1, -0.2, 0.3);
        let back = nalgebra::Rotation3::from_scaled_axis(rotation_vector(&m));
        assert!((back.matrix() - m).amax() < 1e-15);
    }
}

use nalgebra::{Quaternion, UnitQuaternion};

use crate::dynamics::{solve_in_subspace, RobotDynamics, Workspace};
use crate::kernel::Condition;
use crate::kinematics::robot_geometry_into;
use crate::math::{Real, Vec3, Vec6, LEGS};
use crate::model::Robot;
use crate::state::{State, Status};
use crate::trajectory::rpy_from_rotation;

/// Size of the integrated state `[p, q, v, w]`.
pub const STATE_SIZE: usize = 13;

/// The integrated state.
pub type SimVector = Vector<STATE_SIZE>;

/// How to integrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Classical fourth-order Runge-Kutta, fixed `step` (s; shortened to
    /// land on breakpoints).
    Rk4 {
        /// s.
        step: Real,
    },
    /// Dormand-Prince 5(4): a step is accepted when every component's error
    /// estimate is below `absolute + relative |y_i|`.
    DormandPrince {
        /// Relative tolerance.
        relative: Real,
        /// Absolute tolerance (m, m/s, rad/s and quaternion units alike).
        absolute: Real,
        /// First step tried, s.
        initial_step: Real,
        /// Longest step, s.
        max_step: Real,
    },
}

/// What to integrate and what to record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// s: rows at `k / rate` up to it, both ends included.
    pub duration: Real,
    /// Output rows per second.
    pub rate: Real,
    /// The integrator.
    pub method: Method,
    /// How finely a stop is located, s.
    pub stop_resolution: Real,
}

/// What became of a simulated row, or why the run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Computed (the run reached its end if this is its last row).
    Ok,
    /// The plant could not be evaluated there.
    Plant(Status),
    /// The force program's reference state could not be computed.
    Reference(Status),
    /// The adaptive step became too small.
    StepSizeUnderflow,
}

impl Outcome {
    /// The name written in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Ok => "ok",
            Outcome::Plant(s) => s.as_str(),
            Outcome::Reference(s) => match s {
                Status::Ok => "ok",
                Status::NonFinite => "reference_non_finite",
                Status::Unreachable => "reference_unreachable",
                Status::OutOfStroke => "reference_out_of_stroke",
                Status::SingularUjoint => "reference_singular_ujoint",
                Status::SingularLeg => "reference_singular_leg",
                Status::SingularJacobian => "reference_singular_jacobian",
            },
            Outcome::StepSizeUnderflow => "step_size_underflow",
        }
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One output row.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// s.
    pub t: Real,
    /// Pose, twist and the direct model's acceleration (NaN unless ok).
    pub state: State,
    /// `q_i` (NaN where unknown).
    pub q: [Real; LEGS],
    /// `qd_i` (NaN unless ok).
    pub qd: [Real; LEGS],
    /// The applied efforts (NaN unless ok).
    pub tau: [Real; LEGS],
    /// `ok`, or why the run stopped here.
    pub outcome: Outcome,
}

/// Work done.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (error too large, or a failure being located).
    pub rejected: u64,
    /// Evaluations of the direct model.
    pub evaluations: u64,
}

/// A finished simulation.
#[derive(Clone, Debug)]
pub struct Record {
    /// Rows at the output times, then possibly one stop row.
    pub rows: Vec<Row>,
    /// `ok` if the run reached its end, else why it stopped.
    pub outcome: Outcome,
    /// Work done.
    pub stats: Stats,
}

/// Settings that cannot be run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimulateError {
    /// A setting out of range.
    #[error("simulation setting `{0}` must be a positive finite number")]
    Setting(&'static str),
}

/// The derivative's evaluation at one state, kept for the output row.
#[derive(Clone, Copy, Debug)]
struct Evaluation {
    state: State,
    q: [Real; LEGS],
    qd: [Real; LEGS],
    tau: [Real; LEGS],
    /// `det J_r^{-1}`: its sign flips through a parallel singularity.
    det: Real,
}

/// A state at which the plant could not be evaluated.
#[derive(Clone, Copy, Debug)]
struct Failure {
    t: Real,
    y: SimVector,
    q: [Real; LEGS],
    outcome: Outcome,
}

/// The plant and its force program as an ODE.
struct Plant<'a> {
    robot: &'a Robot,
    /// The plant's `A` and `h`, through the batched kernel for 6-UPS.
    dynamics: RobotDynamics,
    dynamics_workspace: Workspace,
    actuation: &'a mut dyn Actuation,
    workspace: Workspace,
    last: Option<Evaluation>,
    evaluations: u64,
}

/// `[p, q, v, w]` of a state.
fn pack(s: &State) -> SimVector {
    let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
        s.rotation(),
    ));
    let mut y = SimVector::zeros();
    y.fixed_rows_mut::<3>(0).copy_from(&s.position);
    y.fixed_rows_mut::<4>(3).copy_from(&q.coords);
    y.fixed_rows_mut::<3>(7).copy_from(&s.velocity);
    y.fixed_rows_mut::<3>(10).copy_from(&s.angular_velocity);
    y
}

/// The pose and twist of `y` (its quaternion normalised), roll/pitch/yaw as
/// `rpy_from_rotation` gives them.
fn unpack(y: &SimVector) -> State {
    let q = UnitQuaternion::new_normalize(Quaternion::from(y.fixed_rows::<4>(3).into_owned()));
    State {
        position: y.fixed_rows::<3>(0).into_owned(),
        orientation: rpy_from_rotation(q.to_rotation_matrix().matrix()),
        velocity: y.fixed_rows::<3>(7).into_owned(),
        angular_velocity: y.fixed_rows::<3>(10).into_owned(),
        ..State::default()
    }
}

/// `rpy` with roll and yaw moved by whole turns to within pi of `reference`.
fn unwrap_near(rpy: Vec3, reference: &Vec3) -> Vec3 {
    let turn = std::f64::consts::TAU;
    let near = |x: Real, r: Real| x + turn * ((r - x) / turn).round();
    Vec3::new(near(rpy.x, reference.x), rpy.y, near(rpy.z, reference.z))
}

impl Plant<'_> {
    fn evaluate(
        &mut self,
        t: Real,
        at_step_end: bool,
        y: &SimVector,
    ) -> Result<SimVector, Box<Failure>> {
        self.evaluations += 1;
        let fail = |q, outcome| {
            Box::new(Failure {
                t,
                y: *y,
                q,
                outcome,
            })
        };
        let mut state = unpack(y);
        if !y.iter().all(|x| x.is_finite()) {
            return Err(fail([Real::NAN; LEGS], Outcome::Plant(Status::NonFinite)));
        }
        let mut q = [Real::NAN; LEGS];
        robot_geometry_into(self.robot, &state, &mut self.workspace.geometry, &mut q)
            .map_err(|s| fail(q, Outcome::Plant(s)))?;
        let geometry = &self.workspace.geometry;
        let qd = geometry.joint_rates(self.robot, &state);
        let view = PlantView {
            state: &state,
            geometry,
            q: &q,
            qd: &qd,
        };
        let tau = self
            .actuation
            .efforts(Instant { t, at_step_end }, &view)
            .map_err(|s| fail(q, Outcome::Reference(s)))?;
        let model = self
            .dynamics
            .actuator_space(&mut self.dynamics_workspace, &state, Condition::Omitted)
            .map_err(|u| fail(q, Outcome::Plant(u.status)))?;
        let solved = solve_in_subspace(&self.robot.dof, &model.inertia, &model.bias, &tau);
        if solved.status != Status::Ok {
            return Err(fail(q, Outcome::Plant(solved.status)));
        }
        let dv = Vec6::from(solved.acceleration);
        state.set_acceleration(&dv);
        let quaternion = Quaternion::from(y.fixed_rows::<4>(3).into_owned());
        let rate = Quaternion::from_imag(state.angular_velocity) * quaternion * 0.5;
        let mut dy = SimVector::zeros();
        dy.fixed_rows_mut::<3>(0).copy_from(&state.velocity);
        dy.fixed_rows_mut::<4>(3).copy_from(&rate.coords);
        dy.fixed_rows_mut::<6>(7).copy_from(&dv);
        self.last = Some(Evaluation {
            state,
            q,
            qd,
            tau,
            det: geometry.jacobian_inv.determinant(),
        });
        Ok(dy)
    }
}

impl OdeSystem<STATE_SIZE> for Plant<'_> {
    type Failure = Box<Failure>;
    fn derivative(
        &mut self,
        t: Real,
        at_step_end: bool,
        y: &SimVector,
    ) -> Result<SimVector, Box<Failure>> {
        self.evaluate(t, at_step_end, y)
    }
}

/// Two times closer than this (relative past 1 s) are one breakpoint.
fn same_time(a: Real, b: Real) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// Integrates `robot` under `actuation` from `start` (its pose and twist).
pub fn simulate(
    robot: &Robot,
    actuation: &mut dyn Actuation,
    start: &State,
    settings: &Settings,
) -> Result<Record, SimulateError> {
    let positive = |x: Real, name| {
        if x.is_finite() && x > 0.0 {
            Ok(())
        } else {
            Err(SimulateError::Setting(name))
        }
    };
    positive(settings.duration, "duration")?;
    positive(settings.rate, "rate")?;
    positive(settings.stop_resolution, "stop_resolution")?;
    match settings.method {
        Method::Rk4 { step } => positive(step, "step")?,
        Method::DormandPrince {
            relative,
            absolute,
            initial_step,
            max_step,
        } => {
            positive(relative, "tolerance")?;
            positive(absolute, "absolute_tolerance")?;
            positive(initial_step, "initial_step")?;
            positive(max_step, "max_step")?;
        }
    }
    let outputs = (settings.duration * settings.rate + 1e-9).floor() as usize;
    let end = outputs as Real / settings.rate;
    // Targets: (time, output row index if it is one).
    let mut targets: Vec<(Real, Option<usize>)> = (1..=outputs)
        .map(|k| (k as Real / settings.rate, Some(k)))
        .collect();
    for b in actuation.breakpoints() {
        if b > 0.0 && b < end && !targets.iter().any(|(t, _)| same_time(*t, b)) {
            targets.push((b, None));
        }
    }
    targets.sort_by(|a, b| a.0.total_cmp(&b.0));

    let mut plant = Plant {
        robot,
        dynamics: RobotDynamics::new(robot),
        dynamics_workspace: Workspace::default(),
        actuation,
        workspace: Workspace::default(),
        last: None,
        evaluations: 0,
    };
    let mut stats = Stats::default();
    let mut rows = Vec::with_capacity(outputs + 2);
    let mut rpy = start.orientation;
    let row_of = |t: Real, e: &Evaluation, rpy: &mut Vec3| {
        let mut state = e.state;
        state.orientation = unwrap_near(state.orientation, rpy);
        *rpy = state.orientation;
        Row {
            t,
            state,
            q: e.q,
            qd: e.qd,
            tau: e.tau,
            outcome: Outcome::Ok,
        }
    };
    let stop_row = |f: &Failure, rpy: &Vec3| {
        let mut state = unpack(&f.y);
        state.orientation = unwrap_near(state.orientation, rpy);
        state.acceleration = Vec3::repeat(Real::NAN);
        state.angular_acceleration = Vec3::repeat(Real::NAN);
        Row {
            t: f.t,
            state,
            q: f.q,
            qd: [Real::NAN; LEGS],
            tau: [Real::NAN; LEGS],
            outcome: f.outcome,
        }
    };

    let mut t = 0.0;
    let mut y = pack(start);
    let mut k1 = match plant.evaluate(t, false, &y) {
        Ok(k) => k,
        Err(f) => {
            rows.push(stop_row(&f, &rpy));
            stats.evaluations = plant.evaluations;
            return Ok(Record {
                rows,
                outcome: f.outcome,
                stats,
            });
        }
    };
    let mut current = plant.last.expect("a successful evaluation is recorded");
    rows.push(row_of(t, &current, &mut rpy));

    let mut h = match settings.method {
        Method::Rk4 { step } => step,
        Method::DormandPrince { initial_step, .. } => initial_step,
    };
    // After a failure, steps stay below half the failed one: the run closes in on it.
    let mut cap = Real::INFINITY;
    let mut outcome = Outcome::Ok;
    'targets: for &(target, output) in &targets {
        while !same_time(t, target) && t < target {
            let lands = t + h * (1.0 + 1e-9) >= target;
            let hh = if lands { target - t } else { h };
            let t_new = if lands { target } else { t + hh };
            let attempt = match settings.method {
                Method::Rk4 { .. } => rk4_step(&mut plant, t, &y, &k1, hh).map(|y| (y, 0.0)),
                Method::DormandPrince {
                    relative, absolute, ..
                } => dopri5_step(&mut plant, t, &y, &k1, hh)
                    .map(|(yn, e)| (yn, error_ratio(&y, &yn, &e, absolute, relative))),
            };
            let failure = match attempt {
                Ok((_, ratio)) if ratio > 1.0 => {
                    stats.rejected += 1;
                    h = hh * (0.9 * ratio.powf(-0.2)).max(0.2);
                    if h < 1e-12 * t.abs().max(1.0) {
                        outcome = Outcome::StepSizeUnderflow;
                        let f = Failure {
                            t,
                            y,
                            q: current.q,
                            outcome,
                        };
                        rows.push(stop_row(&f, &rpy));
                        break 'targets;
                    }
                    continue;
                }
                Ok((mut y_new, ratio)) => {
                    let norm = y_new.fixed_rows::<4>(3).norm();
                    y_new.fixed_rows_mut::<4>(3).unscale_mut(norm);
                    match plant.evaluate(t_new, false, &y_new) {
                        Ok(k) => {
                            let next = plant.last.expect("a successful evaluation is recorded");
                            if next.det.signum() != current.det.signum() {
                                Some(Box::new(Failure {
                                    t: t_new,
                                    y: y_new,
                                    q: next.q,
                                    outcome: Outcome::Plant(Status::SingularJacobian),
                                }))
                            } else {
                                stats.steps += 1;
                                t = t_new;
                                y = y_new;
                                k1 = k;
                                current = next;
                                h = match settings.method {
                                    Method::Rk4 { step } => step,
                                    Method::DormandPrince { max_step, .. } => {
                                        let grown = hh * (0.9 * ratio.powf(-0.2)).clamp(0.2, 5.0);
                                        // A step shortened to land keeps the longer proposal.
                                        let proposal = if lands { grown.max(h) } else { grown };
                                        proposal.min(max_step)
                                    }
                                }
                                .min(cap);
                                None
                            }
                        }
                        Err(f) => Some(f),
                    }
                }
                Err(f) => Some(f),
            };
            if let Some(f) = failure {
                if hh <= settings.stop_resolution {
                    outcome = f.outcome;
                    rows.push(stop_row(&f, &rpy));
                    break 'targets;
                }
                stats.rejected += 1;
                cap = 0.5 * hh;
                h = cap;
            }
        }
        if output.is_some() {
            rows.push(row_of(t, &current, &mut rpy));
        }
    }
    stats.evaluations = plant.evaluations;
    Ok(Record {
        rows,
        outcome,
        stats,
    })
}

/// How far `state` is from `reference`: `p - p_ref` (m) and the rotation
/// vector of `R R_ref^T` (rad, base frame).
pub fn deviation(state: &State, reference: &State) -> [Real; 6] {
    let dp = state.position - reference.position;
    let dr = rotation_vector(&(state.rotation() * reference.rotation().transpose()));
    [dp.x, dp.y, dp.z, dr.x, dr.y, dr.z]
}

/// The rotation vector `theta n` of a rotation matrix (its logarithm).
///
/// Below a quarter turn from `sin(theta) n = vee(M - M^T) / 2` and
/// `cos(theta) = (trace M - 1) / 2` by `atan2`, which keeps full relative
/// precision for small angles (an `acos` of the trace loses half the
/// digits: nothing below ~1e-8 rad); beyond, nalgebra's axis-angle.
pub fn rotation_vector(m: &crate::math::Mat3) -> Vec3 {
    let sin_axis = 0.5
        * Vec3::new(
            m[(2, 1)] - m[(1, 2)],
            m[(0, 2)] - m[(2, 0)],
            m[(1, 0)] - m[(0, 1)],
        );
    let cos = 0.5 * (m.trace() - 1.0);
    let sin = sin_axis.norm();
    if cos <= 0.0 {
        return nalgebra::Rotation3::from_matrix_unchecked(*m).scaled_axis();
    }
    if sin == 0.0 {
        return Vec3::zeros();
    }
    sin_axis * (sin.atan2(cos) / sin)
}

/// The state a simulation is compared with at `t`: its reference
/// trajectory's, or else the start pose at rest.
pub fn compared_state(spec: &SimulationSpec, t: Real) -> State {
    match &spec.reference {
        Some(r) => r.state_at(t),
        None => State::at_rest(spec.start.position, spec.start.orientation),
    }
}
