//! Design studies: which geometry of a robot family carries a duty with
//! the smallest drives, the whole workspace and a well-conditioned
//! Jacobian. A family ([`family`]) writes a 6-UPS robot from a few
//! numbers; a study ([`study`]) draws variants of them ([`sampling`]) and
//! evaluates each on the workload's duty; [`figures`] reduces a variant's
//! envelopes to the figures a designer compares, and [`pareto`] marks the
//! variants no other beats in all of them. See `docs/design.md`.

pub mod family;
pub mod figures;
pub mod pareto;
pub mod sampling;
pub mod study;

pub use family::{Family, Parameters, PARAMETERS, PARAMETER_UNITS};
pub use figures::{DriveFit, Figures, Verdict};
pub use pareto::pareto_optimal;
pub use sampling::Sampling;
pub use study::{Requirements, Study};
