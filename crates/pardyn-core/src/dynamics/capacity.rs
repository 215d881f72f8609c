//! Capacity in closed form: how much more payload or acceleration the
//! drives' `force_limit`s allow at a state, without search.
//!
//! Every question here has the same shape. The efforts are affine in the
//! quantity asked about, `tau(x) = b + x r` with `x >= 0`:
//!
//! - payload mass `m` (centre of mass kept, inertia scaled with the mass):
//!   the carried body's inertial parameters are linear in `m`, and eq. (6)
//!   is linear in them, so `tau(m) = tau_0 + m t_1` with `tau_0` the
//!   efforts without payload and `t_1` those of a unit mass of the
//!   payload's shape;
//! - acceleration scale `s` along the state's own acceleration `a`:
//!   `tau(s) = h + s A a` (`Gamma = A dV + h`, see `direct`).
//!
//! Each actuator's `|b_i + x r_i| <= L_i` holds on an interval of `x`
//! starting at 0 if `|b_i| <= L_i`; it ends at
//! `x_i = (L_i - sign(r_i) b_i) / |r_i|`, and the capacity is `min_i x_i`.
//!
//! Over a ball of accelerations, `|a| <= rho` (angular zero), actuator i
//! ranges over `h_i +- rho |A_i,lin|` (Cauchy-Schwarz, as in
//! `acceleration_set`), so the largest radius every direction holds is
//! `min_i (L_i - |h_i|) / |A_i,lin|`, reached along
//! `sign(h_i) A_i,lin / |A_i,lin|`; likewise for angular accelerations.

use super::inverse::Workspace;
use super::robot_dynamics::RobotDynamics;
use crate::kernel::Condition;
use crate::math::{Real, Vec3, ACTUATOR_TIE, LEGS};
use crate::model::{RigidBody, Robot};
use crate::state::{State, Status};

/// The answer to one capacity question.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Capacity {
    /// The largest value, and the actuator (0-based) that reaches its
    /// limit there (the first of equals).
    Limited {
        /// Capacity (kg, scale factor, m/s^2 or rad/s^2).
        value: Real,
        /// Limiting actuator.
        actuator: usize,
    },
    /// Already beyond a limit at zero; the actuator furthest beyond its
    /// limit (relative to it).
    Infeasible {
        /// That actuator.
        actuator: usize,
    },
    /// No limited actuator's effort depends on the quantity.
    Unbounded,
    /// Payload capacity of a robot that carries no payload (no shape to
    /// scale).
    NoPayload,
}

impl Capacity {
    /// The name written in outputs.
    pub fn as_str(&self) -> &'static str {
        match self {
            Capacity::Limited { .. } => "ok",
            Capacity::Infeasible { .. } => "infeasible",
            Capacity::Unbounded => "unbounded",
            Capacity::NoPayload => "no_payload",
        }
    }

    /// The value where there is one.
    pub fn value(&self) -> Option<Real> {
        match self {
            Capacity::Limited { value, .. } => Some(*value),
            _ => None,
        }
    }

    /// The limiting (or furthest exceeded) actuator, 0-based.
    pub fn actuator(&self) -> Option<usize> {
        match self {
            Capacity::Limited { actuator, .. } | Capacity::Infeasible { actuator } => {
                Some(*actuator)
            }
            _ => None,
        }
    }
}

/// Worst-direction capacity over a ball of accelerations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallCapacity {
    /// The radius, as a capacity.
    pub capacity: Capacity,
    /// The unit direction that reaches the limit first (base frame), where
    /// the capacity is limited.
    pub direction: Option<Vec3>,
}

/// The capacities of one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapacitySample {
    /// `ok`, or why the state could not be computed (then nothing else is).
    pub status: Status,
    /// Largest payload mass of the payload's shape, kg.
    pub payload: Capacity,
    /// Largest factor on the state's acceleration.
    pub accel_scale: Capacity,
    /// Largest translational acceleration held in every direction (angular
    /// zero), m/s^2.
    pub linear: BallCapacity,
    /// Largest angular acceleration held in every direction (translational
    /// zero), rad/s^2.
    pub angular: BallCapacity,
    /// Efforts at the state itself.
    pub tau: [Real; LEGS],
}

/// Largest `x >= 0` with `|base_i + x rate_i| <= limit_i` for every
/// actuator with a limit.
pub fn affine_capacity(
    base: &[Real; LEGS],
    rate: &[Real; LEGS],
    limits: &[Option<Real>; LEGS],
) -> Capacity {
    if let Some(actuator) = exceeded(base, limits) {
        return Capacity::Infeasible { actuator };
    }
    smallest(limits, |i, limit| {
        (rate[i] != 0.0).then(|| (limit - rate[i].signum() * base[i]) / rate[i].abs())
    })
}

/// Largest `rho >= 0` with `|bias_i| + rho norm_i <= limit_i` for every
/// actuator with a limit: the radius of the ball of accelerations whose
/// every point the drives hold, where `norm_i` is the norm of the part of
/// row i of `A` that the ball moves.
pub fn ball_capacity(
    bias: &[Real; LEGS],
    norm: &[Real; LEGS],
    limits: &[Option<Real>; LEGS],
) -> Capacity {
    if let Some(actuator) = exceeded(bias, limits) {
        return Capacity::Infeasible { actuator };
    }
    smallest(limits, |i, limit| {
        (norm[i] != 0.0).then(|| (limit - bias[i].abs()) / norm[i])
    })
}

/// The actuator furthest beyond its limit at zero (relative to it), if any
/// is; the first of equals.
fn exceeded(base: &[Real; LEGS], limits: &[Option<Real>; LEGS]) -> Option<usize> {
    let ratio = |i: usize| {
        limits[i].and_then(|limit| (base[i].abs() > limit).then(|| base[i].abs() / limit))
    };
    let worst = (0..LEGS)
        .filter_map(ratio)
        .fold(None, |m: Option<Real>, r| Some(m.map_or(r, |m| m.max(r))))?;
    (0..LEGS).find(|&i| ratio(i).is_some_and(|r| r >= worst * (1.0 - ACTUATOR_TIE)))
}

/// The smallest of the per-actuator bounds `bound(i, limit)` (`None`: the
/// actuator does not bound), with the first actuator of those within
/// [`ACTUATOR_TIE`] of it.
fn smallest(
    limits: &[Option<Real>; LEGS],
    bound: impl Fn(usize, Real) -> Option<Real>,
) -> Capacity {
    let x = |i: usize| limits[i].and_then(|l| bound(i, l));
    let Some(value) = (0..LEGS).filter_map(x).reduce(Real::min) else {
        return Capacity::Unbounded;
    };
    let tied = |v: Real| v <= value + ACTUATOR_TIE * value.abs();
    match (0..LEGS).find(|&i| x(i).is_some_and(tied)) {
        Some(actuator) => Capacity::Limited { value, actuator },
        None => Capacity::Unbounded,
    }
}

/// A robot prepared for capacity questions: the same robot without its
/// payload, and the payload's shape per kilogram. Built once, so that the
/// per-state path allocates nothing.
#[derive(Clone, Debug)]
pub struct CapacityModel {
    /// The robot as given (payload included).
    robot: RobotDynamics,
    /// The same robot without payload.
    bare: RobotDynamics,
    /// The payload's mass, if it has one.
    payload_mass: Option<Real>,
    limits: [Option<Real>; LEGS],
}

impl CapacityModel {
    /// For `robot` and its own `[payload]` (if any), whose centre of mass
    /// is kept and whose inertia scales with the mass.
    pub fn new(robot: &Robot) -> Self {
        Self {
            robot: RobotDynamics::new(robot),
            bare: RobotDynamics::new(&robot.with_payload(None)),
            payload_mass: robot.payload.map(|p| p.mass),
            limits: std::array::from_fn(|i| robot.legs.get(i).and_then(|l| l.force_limit)),
        }
    }

    /// The payload of `mass` kg of this robot's payload's shape (none at 0).
    pub fn scaled_payload(&self, mass: Real) -> Option<RigidBody> {
        let p = self.robot.robot().payload?;
        (mass > 0.0).then(|| RigidBody {
            mass,
            com: p.com,
            inertia: p.inertia * (mass / p.mass),
        })
    }

    /// The robot as given (payload included).
    pub fn robot(&self) -> &Robot {
        self.robot.robot()
    }

    /// Every limit (`None`: the actuator has no `force_limit`).
    pub fn limits(&self) -> &[Option<Real>; LEGS] {
        &self.limits
    }

    /// The capacities at `state`.
    pub fn evaluate(&self, ws: &mut Workspace, state: &State) -> CapacitySample {
        let nothing = BallCapacity {
            capacity: Capacity::Unbounded,
            direction: None,
        };
        let mut out = CapacitySample {
            status: Status::Ok,
            payload: Capacity::Unbounded,
            accel_scale: Capacity::Unbounded,
            linear: nothing,
            angular: nothing,
            tau: [Real::NAN; LEGS],
        };
        if !state.is_finite() {
            out.status = Status::NonFinite;
            return out;
        }
        let sample = self.robot.inverse(ws, state);
        if sample.status != Status::Ok {
            out.status = sample.status;
            return out;
        }
        let tau = sample.tau;
        let model = match self.robot.actuator_space(ws, state, Condition::Omitted) {
            Ok(m) => m,
            Err(u) => {
                out.status = u.status;
                return out;
            }
        };
        let (inertia, bias) = (model.inertia, <[Real; LEGS]>::from(model.bias));
        // `tau - h` as `A a`, not as a difference: exactly zero at rest.
        let along: [Real; LEGS] = (inertia * state.acceleration_twist()).into();
        let payload = self.payload_mass.map(|mass| {
            let bare = self.bare.inverse(ws, state).tau;
            let per_kg: [Real; LEGS] = std::array::from_fn(|i| (tau[i] - bare[i]) / mass);
            (bare, per_kg)
        });
        let lin: [Real; LEGS] = std::array::from_fn(|i| inertia.fixed_view::<1, 3>(i, 0).norm());
        let ang: [Real; LEGS] = std::array::from_fn(|i| inertia.fixed_view::<1, 3>(i, 3).norm());
        let finite = |x: &[Real; LEGS]| x.iter().all(|v| v.is_finite());
        if !finite(&along) || payload.is_some_and(|(b, r)| !(finite(&b) && finite(&r))) {
            out.status = Status::NonFinite;
            return out;
        }
        out.tau = tau;
        out.payload = match payload {
            Some((bare, per_kg)) => affine_capacity(&bare, &per_kg, &self.limits),
            None => Capacity::NoPayload,
        };
        out.accel_scale = affine_capacity(&bias, &along, &self.limits);
        let ball = |norm: &[Real; LEGS], column: usize| {
            let capacity = ball_capacity(&bias, norm, &self.limits);
            let direction = match capacity {
                Capacity::Limited { actuator, .. } => {
                    let row = inertia.fixed_view::<1, 3>(actuator, column).transpose();
                    // Where the bias is zero either sign reaches the limit.
                    let sign = if bias[actuator] < 0.0 { -1.0 } else { 1.0 };
                    Some(row * (sign / norm[actuator]))
                }
                _ => None,
            };
            BallCapacity {
                capacity,
                direction,
            }
        };
        out.linear = ball(&lin, 0);
        out.angular = ball(&ang, 3);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L: [Option<Real>; LEGS] = [
        Some(10.0),
        Some(10.0),
        None,
        Some(5.0),
        Some(5.0),
        Some(8.0),
    ];

    #[test]
    fn affine_capacity_is_the_first_limit_reached() {
        let base = [1.0, -2.0, 100.0, 0.0, 4.0, 0.0];
        let rate = [1.0, -1.0, 50.0, 0.5, 0.0, 0.0];
        // Actuator 2: -2 - x reaches -10 at x = 8; actuator 4: x/2 reaches 5 at 10;
        // actuator 1: 1 + x reaches 10 at 9. Actuator 3 has no limit.
        assert_eq!(
            affine_capacity(&base, &rate, &L),
            Capacity::Limited {
                value: 8.0,
                actuator: 1
            }
        );
    }

    /// Figures a rounding apart tie: the first actuator is reported, with
    /// the smallest value; a real difference still decides.
    #[test]
    fn rounding_does_not_choose_between_tied_actuators() {
        let limits = [Some(10.0); LEGS];
        let base = [0.0; LEGS];
        let mut rate = [0.5, 2.0, 1.0, 0.5, 2.0, 1.0];
        rate[4] = 2.0 * (1.0 + 4.0 * Real::EPSILON);
        assert_eq!(
            affine_capacity(&base, &rate, &limits),
            Capacity::Limited {
                value: 10.0 / rate[4],
                actuator: 1
            }
        );
        rate[4] = 2.0 * (1.0 + 1e-9);
        assert_eq!(affine_capacity(&base, &rate, &limits).actuator(), Some(4));
        let over = [
            0.0,
            20.0,
            0.0,
            0.0,
            -20.0 * (1.0 + 4.0 * Real::EPSILON),
            0.0,
        ];
        assert_eq!(
            affine_capacity(&over, &rate, &limits),
            Capacity::Infeasible { actuator: 1 }
        );
    }

    #[test]
    fn affine_capacity_reports_infeasible_and_unbounded() {
        let rate = [1.0; LEGS];
        let base = [0.0, 0.0, 0.0, 6.0, -9.0, 0.0];
        // Actuator 5 is 1.8 times its limit, actuator 4 1.2 times.
        assert_eq!(
            affine_capacity(&base, &rate, &L),
            Capacity::Infeasible { actuator: 4 }
        );
        let rate = [0.0, 0.0, 3.0, 0.0, 0.0, 0.0];
        assert_eq!(
            affine_capacity(&[0.0; LEGS], &rate, &L),
            Capacity::Unbounded
        );
    }

    #[test]
    fn ball_capacity_takes_the_magnitude_of_the_bias() {
        let bias = [-6.0, 2.0, 0.0, 1.0, 0.0, 0.0];
        let norm = [1.0, 1.0, 1.0, 1.0, 2.0, 0.0];
        // (10 - 6)/1 = 4, (10 - 2) = 8, (5 - 1) = 4, (5 - 0)/2 = 2.5.
        assert_eq!(
            ball_capacity(&bias, &norm, &L),
            Capacity::Limited {
                value: 2.5,
                actuator: 4
            }
        );
    }
}
