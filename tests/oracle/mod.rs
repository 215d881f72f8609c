//! An independent second formulation of inverse dynamics, and the tests
//! that hold the engine to it.
//!
//! # What the oracle is
//!
//! The engine (`src/`) follows Khalil's structural decomposition: each leg is
//! a serial chain with modified Denavit-Hartenberg parameters, its rates and
//! loads come from Newton-Euler recursion, and the legs are joined through
//! the platform. The oracle shares none of that, nor any code:
//!
//! 1. It reads the robot TOML itself ([`robot`]), from
//!    `docs/robot-format.md` alone.
//! 2. It evaluates the closed-form geometry of that document, the position
//!    of every body's centre of mass and its rotation matrix, on truncated
//!    Taylor series ([`jet`]) along the platform's motion curve, which gives
//!    exact velocities and accelerations of everything (automatic
//!    differentiation in Taylor mode) without ever writing a Jacobian or a
//!    recursion ([`model`]).
//! 3. It obtains the generalised forces from the principle of virtual work:
//!    the actuator rates and body velocities per unit platform twist (again
//!    jets) project every body's inertia-minus-gravity wrench and the
//!    external wrench onto the platform's six degrees of freedom, and
//!    `D^T tau = W` is solved for `tau`.
//! 4. Separately, it differentiates the total energy `E(t)` as a jet, for
//!    power-balance checks that do not use the virtual-work projection.
//!
//! # Tests
//!
//! * [`self_checks`]: the oracle alone (jets vs finite differences, statics
//!   vs two-force-member equilibrium, power balance, `D` vs finite
//!   differences of `q`, Tsai's published static forces).
//! * [`versus_engine`]: engine vs oracle on seeded random UPS, RUS (also
//!   with U-joint axes tilted in the cranks) and PUS robots (tau, q, qd to
//!   1e-9 relative), the engine's output against the oracle's energy
//!   balance, and Tsai's robot.
//! * [`shipped`]: the robots in `workloads/robots/` against the oracle.
//! * [`reduced`]: robots with fewer than six degrees of freedom (the
//!   shipped 3-UPU and Delta): virtual work along the free twists only,
//!   power balance, the crosses' assembly, statics by hand, direct of
//!   inverse, and refused inconsistent designs.
//! * [`simulation_energy`]: energy of simulated motions (the oracle's
//!   energies of every body) conserved without friction.

mod generate;
mod jet;
mod model;
mod reduced;
mod robot;
mod self_checks;
mod shipped;
mod simulation_energy;
mod versus_engine;
