//! Design studies: which geometry of a robot family carries a duty with
//! the smallest drives, the whole workspace and a well-conditioned
//! Jacobian. A family ([`family`]) builds a 6-UPS, 6-RUS or 6-PUS robot
//! from seven numbers; a study ([`study`]) draws variants of them ([`sampling`]) and
//! evaluates each on the workload's duty; [`figures`] reduces a variant's
//! envelopes to the figures a designer compares, and [`pareto`] marks the
//! variants no other beats in all of them. See `docs/design.md`.

pub mod family;
pub mod figures;
pub mod pareto;
pub mod sampling;
pub mod study;

pub use family::{Family, FamilyKind, Parameters, PARAMETER_COUNT};
pub use figures::{DriveFit, Figures, Verdict};
pub use pareto::pareto_optimal;
pub use sampling::Sampling;
pub use study::{Requirements, Study};
