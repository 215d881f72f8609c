//! pardyn-core: the model of a parallel robot and its dynamics, with no
//! output format, no threads and no command line, so that a control loop
//! or another tool can embed it alone.
//!
//! Data flows one way, top to bottom in this list:
//!
//! - [`math`]: fixed-size types and the pose convention.
//! - [`model`]: a robot file read and validated into a [`Robot`]: legs as
//!   MDH chains, bodies' inertial parameters.
//! - [`state`]: a sample's platform state and its [`Status`].
//! - [`kinematics`]: each leg's inverse geometric model and Jacobian, the
//!   robot's Jacobians (paper eq. 2-5, 26).
//! - [`dynamics`]: Khalil's structural decomposition: platform by
//!   Newton-Euler, legs by recursive Newton-Euler, projected onto the
//!   actuators (eq. 6-26); the direct model, capacity and the payload
//!   regressor follow from it.
//! - [`lanes`] and [`kernel`]: the 6-UPS model written once over SIMD
//!   lanes, structure of arrays, equal to [`dynamics`] to 1e-12.
//! - [`trajectory`], [`simulate`]: motions sampled into states; the direct
//!   model integrated under a force program.
//! - [`drives`], [`files`], [`workload`], [`plan`]: a workload file read
//!   and validated (its data files through a [`files::DataFiles`] the
//!   caller gives), expanded into cases and chunks.
//! - [`envelope`], [`sizing`]: per-actuator envelopes reduced in sample
//!   order, and what they ask of a drive.
//! - [`design`]: robot families, the variants a design study draws from
//!   them, their figures and Pareto front.
//!
//! The core reads the text files it parses (robot, workload, drive
//! catalogue) and nothing else; it writes nothing.

pub mod design;
pub mod drives;
pub mod dynamics;
pub mod envelope;
pub mod files;
pub mod kernel;
pub mod kinematics;
pub mod lanes;
pub mod math;
pub mod model;
pub mod plan;
pub mod simulate;
pub mod sizing;
pub mod state;
pub mod trajectory;
pub mod workload;

pub use dynamics::{direct_dynamics, inverse_dynamics, DirectSample, InverseSample};
pub use model::{ModelError, Robot};
pub use state::{State, Status};
