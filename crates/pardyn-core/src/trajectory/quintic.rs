//! `kind = "quintic"`: point-to-point moves through poses, each a quintic
//! with zero velocity and acceleration at both ends.
//!
//! Move `i` goes from pose `P_i` to `P_{i+1}` (six coordinates
//! `[x, y, z, roll, pitch, yaw]`) in `T_i` seconds: with
//! `tau = (t - t_i) / T_i` and `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`,
//! `q = (1 - s) P_i + s P_{i+1}` (so each pose is reached exactly),
//! `q' = (P_{i+1} - P_i) s'(tau) / T_i`, `q'' = (P_{i+1} - P_i) s''(tau) / T_i^2`,
//! `s' = 30 tau^2 - 60 tau^3 + 30 tau^4`, `s'' = 60 tau - 180 tau^2 + 120 tau^3`.
//! Orientation is interpolated in roll/pitch/yaw; `w`, `dw` follow exactly
//! from the angle rates ([`angular_motion`]).

use super::{boundary_index, near, required6, state_from_pose_derivatives, Start};
use crate::math::Real;
use crate::model::reader::TableReader;
use crate::model::ModelError;
use crate::state::State;

/// A chain of quintic point-to-point moves.
#[derive(Clone, Debug)]
pub(crate) struct Quintic {
    /// `P_0 .. P_n`.
    poses: Vec<[Real; 6]>,
    /// `t_0 = 0 .. t_{n-1}`: start time of each move, s.
    starts: Vec<Real>,
    /// `T_0 .. T_{n-1}`, s.
    durations: Vec<Real>,
}

impl Quintic {
    /// Reads `start`, `duration` and `[[moves]]` (each `pose`, `duration`).
    pub(crate) fn from_table(t: &mut TableReader<'_>, start: Start) -> Result<Self, ModelError> {
        let first = required6(t, "start", start)?;
        let default_duration = match t.optional_number("duration")? {
            Some(d) if d <= 0.0 => {
                return Err(t.error("duration", format!("must be positive, found {d}")))
            }
            d => d,
        };
        let tables = t.tables("moves")?;
        if tables.is_empty() {
            return Err(t.error("moves", "needs at least one [[moves]] table"));
        }
        let mut poses = vec![first];
        let mut durations = Vec::with_capacity(tables.len());
        for mut m in tables {
            let pose = m.optional_numbers::<6>("pose")?.ok_or_else(|| {
                m.error(
                    "pose",
                    "missing; expected [x, y, z, roll, pitch, yaw] to move to",
                )
            })?;
            let duration = match (m.optional_number("duration")?, default_duration) {
                (Some(d), _) if d <= 0.0 => {
                    return Err(m.error("duration", format!("must be positive, found {d}")))
                }
                (Some(d), _) | (None, Some(d)) => d,
                (None, None) => {
                    return Err(m.error(
                        "duration",
                        "missing; give each move a duration (s) or the trajectory one for all",
                    ))
                }
            };
            m.finish()?;
            poses.push(pose);
            durations.push(duration);
        }
        Ok(Self::new(poses, durations))
    }

    /// Moves through `poses` (`durations.len() + 1` of them).
    pub(crate) fn new(poses: Vec<[Real; 6]>, durations: Vec<Real>) -> Self {
        assert_eq!(poses.len(), durations.len() + 1);
        let mut starts = Vec::with_capacity(durations.len());
        let mut t = 0.0;
        for d in &durations {
            starts.push(t);
            t += d;
        }
        Self {
            poses,
            starts,
            durations,
        }
    }

    /// Total duration, s.
    pub(crate) fn duration(&self) -> Real {
        self.starts.last().expect("at least one move") + self.durations.last().unwrap()
    }

    /// Move starts after 0, s: where the jerk jumps.
    pub(crate) fn boundaries(&self) -> Vec<Real> {
        self.starts.iter().skip(1).copied().collect()
    }

    /// The state at `t`: at a boundary, the move that starts there; before
    /// 0 and after the end, at rest at the first or last pose.
    pub(crate) fn state_at(&self, t: Real) -> State {
        let i = boundary_index(&self.starts, |s| *s, t);
        let duration = self.durations[i];
        let end = self.starts[i] + duration;
        let tau = if near(t, end) {
            1.0
        } else {
            ((t - self.starts[i]) / duration).clamp(0.0, 1.0)
        };
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
        let ds = t2 * (30.0 - 60.0 * tau + 30.0 * t2) / duration;
        let dds = tau * (60.0 - 180.0 * tau + 120.0 * t2) / (duration * duration);
        let (a, b) = (&self.poses[i], &self.poses[i + 1]);
        let q: [Real; 6] = std::array::from_fn(|k| (1.0 - s) * a[k] + s * b[k]);
        let dq: [Real; 6] = std::array::from_fn(|k| (b[k] - a[k]) * ds);
        let ddq: [Real; 6] = std::array::from_fn(|k| (b[k] - a[k]) * dds);
        state_from_pose_derivatives(&q, &dq, &ddq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::trajectory::tests::check_derivatives;

    fn example() -> Quintic {
        Quintic::new(
            vec![
                [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
                [0.1, -0.05, 0.55, 0.2, -0.1, 0.4],
                [0.3, 0.1, 0.45, -0.3, 0.35, -1.2],
                [0.25, 0.12, 0.46, -0.2, 0.3, -1.0],
            ],
            vec![0.7, 1.3, 0.1],
        )
    }

    #[test]
    fn passes_through_each_pose_at_rest() {
        let m = example();
        assert!((m.duration() - 2.1).abs() < 1e-15);
        for (k, &t) in [0.0, 0.7, 2.0, m.duration()].iter().enumerate() {
            let s = m.state_at(t);
            let pose = m.poses[k];
            let (p, rpy) = crate::trajectory::vec3_pair(&pose);
            assert_eq!(s.position, p, "pose {k}");
            assert_eq!(s.orientation, rpy, "pose {k}");
            for v in [
                s.velocity,
                s.angular_velocity,
                s.acceleration,
                s.angular_acceleration,
            ] {
                assert_eq!(v, Vec3::zeros(), "pose {k}");
            }
        }
        // At rest beyond the ends.
        assert_eq!(m.state_at(5.0).position, Vec3::new(0.25, 0.12, 0.46));
        assert_eq!(m.state_at(-1.0).velocity, Vec3::zeros());
    }

    #[test]
    fn halfway_is_the_midpoint() {
        let m = example();
        let s = m.state_at(0.35);
        assert!((s.position - Vec3::new(0.05, -0.025, 0.525)).norm() < 1e-15);
        // s'(1/2) = 15/8: peak speed 15/8 * distance / duration.
        assert!((s.velocity.x - 15.0 / 8.0 * 0.1 / 0.7).abs() < 1e-14);
        assert!(s.acceleration.norm() < 1e-14);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let m = example();
        for &t in &[0.1, 0.35, 0.69, 0.9, 1.5, 1.99, 2.05] {
            check_derivatives(|t| m.state_at(t), t);
        }
    }
}
