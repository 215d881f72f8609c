//! pardyn: inverse and direct dynamics of parallel robots (Gough-Stewart
//! hexapods and their kin) in bulk, by Khalil's structural decomposition.
//!
//! Data flows one way: a robot file is read and validated into a
//! [`Robot`] (`model`); a platform [`State`] gives each leg's geometry and
//! Jacobians (`kinematics`); those give actuator efforts (`dynamics`).

pub mod capacity;
pub mod checkpoint;
pub mod drives;
pub mod dynamics;
pub mod envelope;
pub mod exec;
pub mod io;
pub mod kernel;
pub mod kinematics;
pub mod lanes;
pub mod manifest;
pub mod math;
pub mod merge;
pub mod model;
pub mod output;
pub mod payload_sweep;
pub mod plan;
pub mod plot;
pub mod shard;
pub mod simulate;
pub mod state;
pub mod stripes;
pub mod trajectory;
pub mod workload;

pub use dynamics::{direct_dynamics, inverse_dynamics, DirectSample, InverseSample};
pub use model::{ModelError, Robot};
pub use state::{State, Status};
