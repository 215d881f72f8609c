//! A sample's platform state (the contract's 18 state columns) and what
//! can become of it (its status).

use crate::math::{rotation_rpy, Mat3, Real, Vec3, Vec6};

/// The platform's pose, twist and acceleration at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// `p`: position of the platform origin, base frame, m.
    pub position: Vec3,
    /// `[roll, pitch, yaw]` with `R = Rz(yaw) Ry(pitch) Rx(roll)`, rad.
    pub orientation: Vec3,
    /// `v`: velocity of the platform origin, base frame, m/s.
    pub velocity: Vec3,
    /// `w`: angular velocity, base frame, rad/s.
    pub angular_velocity: Vec3,
    /// `a = dv/dt`, base frame, m/s^2.
    pub acceleration: Vec3,
    /// `dw = dw/dt`, base frame, rad/s^2.
    pub angular_acceleration: Vec3,
}

impl State {
    /// Column names in contract order, the order of `from_array`.
    pub const COLUMNS: [&'static str; 18] = [
        "x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz", "ax", "ay",
        "az", "dwx", "dwy", "dwz",
    ];

    /// Units of `COLUMNS`.
    pub const UNITS: [&'static str; 18] = [
        "m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s",
        "m/s^2", "m/s^2", "m/s^2", "rad/s^2", "rad/s^2", "rad/s^2",
    ];

    /// A state from its 18 values in `COLUMNS` order.
    // Called per sample from the engine, in another crate.
    #[inline]
    pub fn from_array(x: &[Real; 18]) -> Self {
        let v = |i: usize| Vec3::new(x[i], x[i + 1], x[i + 2]);
        Self {
            position: v(0),
            orientation: v(3),
            velocity: v(6),
            angular_velocity: v(9),
            acceleration: v(12),
            angular_acceleration: v(15),
        }
    }

    /// The 18 values in `COLUMNS` order.
    // Called per sample from the engine, in another crate.
    #[inline]
    pub fn to_array(&self) -> [Real; 18] {
        let mut x = [0.0; 18];
        for (k, v) in [
            self.position,
            self.orientation,
            self.velocity,
            self.angular_velocity,
            self.acceleration,
            self.angular_acceleration,
        ]
        .iter()
        .enumerate()
        {
            x[3 * k..3 * k + 3].copy_from_slice(v.as_slice());
        }
        x
    }

    /// A platform at rest at `position` with orientation `orientation`.
    pub fn at_rest(position: Vec3, orientation: Vec3) -> Self {
        Self {
            position,
            orientation,
            ..Self::default()
        }
    }

    /// The twist `[v; w]`.
    pub fn twist(&self) -> Vec6 {
        let (v, w) = (&self.velocity, &self.angular_velocity);
        Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z)
    }

    /// The acceleration `[a; dw]`.
    pub fn acceleration_twist(&self) -> Vec6 {
        let (a, dw) = (&self.acceleration, &self.angular_acceleration);
        Vec6::new(a.x, a.y, a.z, dw.x, dw.y, dw.z)
    }

    /// Sets the acceleration to `[a; dw]`.
    pub fn set_acceleration(&mut self, acceleration: &Vec6) {
        self.acceleration = acceleration.fixed_rows::<3>(0).into_owned();
        self.angular_acceleration = acceleration.fixed_rows::<3>(3).into_owned();
    }

    /// `R`, the platform's orientation matrix.
    pub fn rotation(&self) -> Mat3 {
        rotation_rpy(self.orientation.x, self.orientation.y, self.orientation.z)
    }

    /// True if every value is finite.
    // Called per sample from the engine, in another crate.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|x| x.is_finite())
    }
}

/// What became of a sample. Where several reasons apply, the first in this
/// order is reported.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// Computed.
    Ok,
    /// A NaN or infinite input (or a result that overflowed).
    NonFinite,
    /// A RUS or PUS leg cannot reach its S-joint centre.
    Unreachable,
    /// An actuated joint variable outside its `stroke`.
    OutOfStroke,
    /// A leg along its U-joint's first axis (`|s1 x z| < UJOINT_THRESHOLD`).
    SingularUjoint,
    /// A leg Jacobian `J_i` not invertible.
    SingularLeg,
    /// The robot's Jacobian not invertible or too badly conditioned.
    SingularJacobian,
}

impl Status {
    /// Every status, in reporting order.
    pub const ALL: [Status; 7] = [
        Status::Ok,
        Status::NonFinite,
        Status::Unreachable,
        Status::OutOfStroke,
        Status::SingularUjoint,
        Status::SingularLeg,
        Status::SingularJacobian,
    ];

    /// The name written in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NonFinite => "non_finite",
            Status::Unreachable => "unreachable",
            Status::OutOfStroke => "out_of_stroke",
            Status::SingularUjoint => "singular_ujoint",
            Status::SingularLeg => "singular_leg",
            Status::SingularJacobian => "singular_jacobian",
        }
    }

    /// Whether the inverse geometric model gave the actuated joint variables
    /// `q` (written in outputs so a user sees how far out a leg is): every
    /// status but `non_finite` and `unreachable`.
    // Called per sample from the engine, in another crate.
    #[inline]
    pub fn has_joint_positions(self) -> bool {
        !matches!(self, Status::NonFinite | Status::Unreachable)
    }

    /// Keeps the reason that comes first in reporting order.
    // Called per sample from the engine, in another crate.
    #[inline]
    pub fn worst(self, other: Status) -> Status {
        match (self, other) {
            (Status::Ok, s) | (s, Status::Ok) => s,
            (a, b) => a.min(b),
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_round_trip_keeps_column_order() {
        let x: [Real; 18] = std::array::from_fn(|i| i as Real * 0.5 - 3.0);
        let s = State::from_array(&x);
        assert_eq!(s.to_array(), x);
        assert_eq!(s.angular_velocity, Vec3::new(1.5, 2.0, 2.5));
    }

    #[test]
    fn worst_keeps_the_first_reason_in_reporting_order() {
        assert_eq!(Status::Ok.worst(Status::SingularLeg), Status::SingularLeg);
        assert_eq!(
            Status::SingularJacobian.worst(Status::OutOfStroke),
            Status::OutOfStroke
        );
        assert_eq!(Status::Ok.worst(Status::Ok), Status::Ok);
    }
}
