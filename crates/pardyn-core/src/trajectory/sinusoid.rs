//! `kind = "sinusoid"`: each pose coordinate oscillating about a centre pose.
//!
//! Coordinate `k` of `[x, y, z, roll, pitch, yaw]`:
//! `q_k = c_k + A_k sin(2 pi f_k t + phi_k)`,
//! `q_k' = A_k 2 pi f_k cos(2 pi f_k t + phi_k)`,
//! `q_k'' = -A_k (2 pi f_k)^2 sin(2 pi f_k t + phi_k)`;
//! `w`, `dw` follow exactly from the angle rates ([`angular_motion`]).

use super::{required6, state_from_pose_derivatives, Start};
use crate::math::Real;
use crate::model::reader::TableReader;
use crate::model::ModelError;
use crate::state::State;

use std::f64::consts::PI;

/// A per-coordinate sinusoidal motion.
#[derive(Clone, Debug)]
pub(crate) struct Sinusoid {
    centre: [Real; 6],
    amplitude: [Real; 6],
    /// `2 pi f_k`, rad/s.
    omega: [Real; 6],
    phase: [Real; 6],
    duration: Real,
}

impl Sinusoid {
    /// Reads `centre`, `amplitude`, `frequency`, `phase`, `duration`.
    pub(crate) fn from_table(t: &mut TableReader<'_>, start: Start) -> Result<Self, ModelError> {
        let centre = required6(t, "centre", start)?;
        let amplitude = t.optional_numbers::<6>("amplitude")?.ok_or_else(|| {
            t.error(
                "amplitude",
                "missing; expected 6 amplitudes [x, y, z, roll, pitch, yaw] (m, rad)",
            )
        })?;
        let frequency = t.optional_numbers::<6>("frequency")?.ok_or_else(|| {
            t.error(
                "frequency",
                "missing; expected 6 frequencies (Hz), one per coordinate",
            )
        })?;
        if let Some(k) = frequency.iter().position(|f| *f < 0.0) {
            return Err(t.error(
                &format!("frequency[{k}]"),
                format!("must not be negative, found {}", frequency[k]),
            ));
        }
        let phase = t.optional_numbers::<6>("phase")?.unwrap_or([0.0; 6]);
        let duration = t.positive("duration")?;
        Ok(Self::new(centre, amplitude, frequency, phase, duration))
    }

    /// The motion `q_k = centre_k + amplitude_k sin(2 pi frequency_k t + phase_k)`.
    pub(crate) fn new(
        centre: [Real; 6],
        amplitude: [Real; 6],
        frequency: [Real; 6],
        phase: [Real; 6],
        duration: Real,
    ) -> Self {
        Self {
            centre,
            amplitude,
            omega: frequency.map(|f| 2.0 * PI * f),
            phase,
            duration,
        }
    }

    /// The `duration` key, s.
    pub(crate) fn duration(&self) -> Real {
        self.duration
    }

    /// The state at `t` (the oscillation goes on outside `[0, duration]`).
    pub(crate) fn state_at(&self, t: Real) -> State {
        let mut q = [0.0; 6];
        let mut dq = [0.0; 6];
        let mut ddq = [0.0; 6];
        for k in 0..6 {
            let (s, c) = (self.omega[k] * t + self.phase[k]).sin_cos();
            let a = self.amplitude[k];
            let w = self.omega[k];
            q[k] = self.centre[k] + a * s;
            dq[k] = a * w * c;
            ddq[k] = -a * w * w * s;
        }
        state_from_pose_derivatives(&q, &dq, &ddq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::trajectory::tests::check_derivatives;

    fn example() -> Sinusoid {
        Sinusoid::new(
            [0.0, 0.01, 0.5, 0.0, 0.05, -0.1],
            [0.02, 0.01, 0.015, 0.1, 0.08, 0.3],
            [0.5, 1.0, 2.0, 0.7, 1.3, 0.25],
            [0.0, 0.3, -1.0, 0.5, 2.0, 0.0],
            4.0,
        )
    }

    #[test]
    fn follows_the_formula() {
        let m = example();
        let s = m.state_at(0.3);
        let x = 0.02 * (2.0 * PI * 0.5 * 0.3).sin();
        assert!((s.position.x - x).abs() < 1e-17);
        let yaw = -0.1 + 0.3 * (2.0 * PI * 0.25 * 0.3).sin();
        assert!((s.orientation.z - yaw).abs() < 1e-16);
        let vz = 0.015 * 4.0 * PI * (4.0 * PI * 0.3 - 1.0).cos();
        assert!((s.velocity.z - vz).abs() < 1e-16);
        // Yaw alone turns about z: w = yaw' z.
        let m = Sinusoid::new(
            [0.0; 6],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.4],
            [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
            [0.0; 6],
            1.0,
        );
        let s = m.state_at(0.1);
        let rate = 0.4 * 2.0 * PI * (2.0 * PI * 0.1).cos();
        assert!((s.angular_velocity - Vec3::new(0.0, 0.0, rate)).norm() < 1e-15);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let m = example();
        for &t in &[0.0, 0.13, 0.9, 2.2, 3.7] {
            check_derivatives(|t| m.state_at(t), t);
        }
    }
}
