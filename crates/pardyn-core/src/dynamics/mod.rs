//! Dynamics by structural decomposition (Khalil): the platform
//! (`platform`), each leg (`leg`), their projection onto the actuators
//! (`inverse`) and the direct model that follows from it (`direct`), on
//! the MDH chains of every leg kind; `robot_dynamics` asks the same
//! questions of the batched kernel where the robot has one (6-UPS).

pub mod acceleration_set;
pub mod capacity;
pub mod direct;
pub mod inverse;
pub mod leg;
pub mod payload_regressor;
pub mod platform;
pub mod robot_dynamics;

pub use acceleration_set::efforts_over_accelerations;
pub use capacity::{Capacity, CapacityModel, CapacitySample};
pub use direct::{
    actuator_space_model, direct_dynamics, direct_dynamics_with, solve_for_acceleration,
    solve_in_subspace, DirectSample,
};
pub use inverse::{
    actuator_efforts, inverse_dynamics, inverse_dynamics_with, leg_contribution, moves_within_dof,
    project_onto_actuators, InverseSample, Workspace,
};
pub use leg::{leg_inverse_dynamics, LegContribution};
pub use platform::{external_wrench, platform_wrench};
pub use robot_dynamics::{ActuatorSpace, RobotDynamics, Unsolved};
