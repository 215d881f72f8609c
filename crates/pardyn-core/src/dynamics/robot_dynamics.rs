//! One robot's dynamics sample by sample, through the one model each leg
//! kind has: the batched kernel (`kernel::KernelModel`, on as many lanes as a
//! question needs) for 6-UPS robots, the MDH chains and recursive
//! Newton-Euler (`inverse`, `direct`) otherwise. Capacity, worst-case
//! loads, direct dynamics and the simulator ask their questions here, so
//! that no second copy of a leg's model exists.

use super::acceleration_set::efforts_over_accelerations;
use super::direct::{actuator_space_model, solve_in_subspace, DirectSample};
use super::inverse::{inverse_dynamics_with, moves_within_dof, InverseSample, Workspace};
use crate::kernel::{Condition, KernelModel};
use crate::kinematics::robot_geometry_into;
use crate::lanes::Isa;
use crate::math::{Mat6, Real, Vec3, Vec6, LEGS};
use crate::model::Robot;
use crate::state::{State, Status};

/// `Gamma = A dV + h` at one pose and twist (see `direct`), with the
/// actuated joint variables and rates there.
#[derive(Clone, Copy, Debug)]
pub struct ActuatorSpace {
    /// `A`: row i is actuator i's effort per unit platform acceleration.
    pub inertia: Mat6,
    /// `h`: the efforts at zero platform acceleration, friction included.
    pub bias: Vec6,
    /// `q_i` (m or rad).
    pub q: [Real; LEGS],
    /// `qd_i` (m/s or rad/s).
    pub qd: [Real; LEGS],
    /// 1-norm condition number of the scaled `J_r^{-1}` at the pose; NaN
    /// unless asked for (`Condition::Exact`).
    pub condition: Real,
}

/// Why a pose has no actuator-space model, with `q_i` where known (NaN
/// otherwise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unsolved {
    /// The sample's status.
    pub status: Status,
    /// `q_i` where the leg's inverse geometric model could be solved.
    pub q: [Real; LEGS],
}

/// A robot and the model its dynamics are computed with. Shared between
/// threads; each thread brings its own [`Workspace`].
#[derive(Clone, Debug)]
pub struct RobotDynamics {
    robot: Robot,
    kernel: Option<KernelModel>,
    isa: Isa,
}

impl RobotDynamics {
    /// `robot` through the kernel if every leg is UPS, with the lanes
    /// `PARDYN_ISA` or the processor gives ([`Isa::configured`]).
    pub fn new(robot: &Robot) -> Self {
        Self::with_isa(robot, Isa::configured())
    }

    /// [`RobotDynamics::new`] on the lanes of `isa` (the widest available
    /// if `isa` is not).
    pub fn with_isa(robot: &Robot, isa: Isa) -> Self {
        Self {
            robot: robot.clone(),
            kernel: KernelModel::new(robot),
            isa,
        }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The batched kernel's form of the robot, if it has one (6-UPS).
    pub fn kernel(&self) -> Option<&KernelModel> {
        self.kernel.as_ref()
    }

    /// The lanes batched questions run on.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Inverse dynamics of one sample. The kernel runs it on one `f64`
    /// lane: wider units would compute copies of the sample.
    pub fn inverse(&self, ws: &mut Workspace, state: &State) -> InverseSample {
        let Some(kernel) = &self.kernel else {
            return inverse_dynamics_with(&self.robot, ws, state);
        };
        let x = state.to_array();
        kernel.inverse_with(
            Isa::Scalar,
            x.each_ref().map(std::slice::from_ref),
            Condition::Omitted,
            &mut ws.kernel,
        );
        let k = &ws.kernel;
        InverseSample {
            status: k.status[0],
            q: std::array::from_fn(|i| k.q[i][0]),
            qd: std::array::from_fn(|i| k.qd[i][0]),
            tau: std::array::from_fn(|i| k.tau[i][0]),
        }
    }

    /// `A`, `h`, `q` and `qd` at the pose and twist of `state` (its
    /// acceleration is not used), and the condition number as `condition`
    /// asks, or why there are none. Non-finite input or model values fail
    /// with `non_finite`.
    pub fn actuator_space(
        &self,
        ws: &mut Workspace,
        state: &State,
        condition: Condition,
    ) -> Result<ActuatorSpace, Unsolved> {
        let mut x = state.to_array();
        x[12..].fill(0.0);
        let mut q = [Real::NAN; LEGS];
        if !x.iter().all(|v| v.is_finite()) {
            return Err(Unsolved {
                status: Status::NonFinite,
                q,
            });
        }
        let model = match &self.kernel {
            Some(kernel) => {
                let solved = kernel.actuator_space_model(self.isa, &x, condition, &mut ws.kernel);
                q = std::array::from_fn(|i| ws.kernel.q[i][0]);
                let (a, h) = solved.map_err(|status| Unsolved { status, q })?;
                ActuatorSpace {
                    inertia: Mat6::from_fn(|r, c| a[r][c]),
                    bias: Vec6::from(h),
                    q,
                    qd: std::array::from_fn(|i| ws.kernel.qd[i][0]),
                    condition: ws.kernel.condition.first().copied().unwrap_or(Real::NAN),
                }
            }
            None => {
                let mut s = *state;
                s.acceleration = Vec3::zeros();
                s.angular_acceleration = Vec3::zeros();
                robot_geometry_into(&self.robot, &s, &mut ws.geometry, &mut q)
                    .map_err(|status| Unsolved { status, q })?;
                if !moves_within_dof(&self.robot, &s) {
                    return Err(Unsolved {
                        status: Status::Unreachable,
                        q: [Real::NAN; LEGS],
                    });
                }
                let (inertia, bias) = actuator_space_model(&self.robot, &ws.geometry, &s);
                ActuatorSpace {
                    inertia,
                    bias,
                    q,
                    qd: ws.geometry.joint_rates(&self.robot, &s),
                    condition: match condition {
                        Condition::Exact => ws.geometry.condition,
                        Condition::Omitted => Real::NAN,
                    },
                }
            }
        };
        let finite = model
            .inertia
            .iter()
            .chain(model.bias.iter())
            .chain(&model.qd);
        if finite.copied().all(Real::is_finite) {
            Ok(model)
        } else {
            Err(Unsolved {
                status: Status::NonFinite,
                q,
            })
        }
    }

    /// Direct dynamics of one sample: the platform acceleration that the
    /// efforts `tau` produce at the pose and twist of `state`.
    pub fn direct(&self, ws: &mut Workspace, state: &State, tau: &[Real; LEGS]) -> DirectSample {
        if !tau.iter().all(|x| x.is_finite()) {
            return DirectSample {
                status: Status::NonFinite,
                acceleration: [Real::NAN; 6],
            };
        }
        match self.actuator_space(ws, state, Condition::Omitted) {
            Ok(m) => solve_in_subspace(&self.robot.dof, &m.inertia, &m.bias, tau),
            Err(u) => DirectSample {
                status: u.status,
                acceleration: [Real::NAN; 6],
            },
        }
    }

    /// Lowest and highest effort of each actuator over every acceleration
    /// of magnitude up to `linear` (m/s^2) and `angular` (rad/s^2) at the
    /// pose and twist of `state` (see `acceleration_set`), with the model
    /// they come from (its condition number as `condition` asks).
    pub fn worst_case_efforts(
        &self,
        ws: &mut Workspace,
        state: &State,
        linear: Real,
        angular: Real,
        condition: Condition,
    ) -> Result<([Real; LEGS], [Real; LEGS], ActuatorSpace), Unsolved> {
        let m = self.actuator_space(ws, state, condition)?;
        let (lo, hi) = efforts_over_accelerations(&m.inertia, &m.bias, linear, angular);
        Ok((lo, hi, m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped seed robot (6-UPS) through the kernel and through the
    /// chains: one actuator-space model, one inverse, and direct dynamics
    /// that give back the acceleration the efforts were computed for.
    #[test]
    fn kernel_and_chains_give_one_actuator_space_model() {
        let robot = crate::model::Robot::from_toml_str(
            include_str!("../../../../workloads/robots/seed.toml"),
            std::path::Path::new("seed.toml"),
        )
        .expect("seed robot");
        let batched = RobotDynamics::new(&robot);
        assert!(batched.kernel().is_some());
        let chains = RobotDynamics {
            kernel: None,
            ..batched.clone()
        };
        let home = robot.home.expect("seed robot has a home");
        let mut state = State::at_rest(
            Vec3::new(home[0] + 0.01, home[1] - 0.02, home[2] + 0.03),
            Vec3::new(0.05, -0.04, 0.1),
        );
        state.velocity = Vec3::new(0.1, -0.2, 0.15);
        state.angular_velocity = Vec3::new(0.3, 0.2, -0.4);
        state.acceleration = Vec3::new(1.0, 2.0, -3.0);
        state.angular_acceleration = Vec3::new(-2.0, 1.0, 0.5);
        let mut ws = Workspace::default();
        let a = batched
            .actuator_space(&mut ws, &state, Condition::Exact)
            .expect("reachable");
        let b = chains
            .actuator_space(&mut ws, &state, Condition::Exact)
            .expect("reachable");
        assert!((a.condition - b.condition).abs() <= 1e-9 * b.condition);
        let c = batched
            .actuator_space(&mut ws, &state, Condition::Omitted)
            .expect("reachable");
        assert!(c.condition.is_nan() && c.bias == a.bias && c.inertia == a.inertia);
        let scale = b.inertia.norm() + b.bias.norm();
        assert!((a.inertia - b.inertia).norm() <= 1e-12 * scale);
        assert!((a.bias - b.bias).norm() <= 1e-12 * scale);
        for i in 0..LEGS {
            assert!((a.q[i] - b.q[i]).abs() <= 1e-14 * b.q[i].abs());
            assert!((a.qd[i] - b.qd[i]).abs() <= 1e-12);
        }
        let (x, y) = (
            batched.inverse(&mut ws, &state),
            chains.inverse(&mut ws, &state),
        );
        assert_eq!((x.status, y.status), (Status::Ok, Status::Ok));
        for i in 0..LEGS {
            assert!(
                (x.tau[i] - y.tau[i]).abs() <= 1e-12 * scale,
                "{x:?} vs {y:?}"
            );
        }
        let tau = x.tau;
        let d = batched.direct(&mut ws, &state, &tau);
        let dv = [state.acceleration, state.angular_acceleration];
        for k in 0..6 {
            assert!(
                (d.acceleration[k] - dv[k / 3][k % 3]).abs() <= 1e-9,
                "{d:?}"
            );
        }
    }
}
