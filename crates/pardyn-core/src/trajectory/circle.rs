//! `kind = "circle"`: the platform origin on a circle (or a helix) at a
//! fixed orientation.
//!
//! With `n` the unit `axis`, `u` the normalised component of `x` perpendicular
//! to `n` (of `y` when `x` is within 1e-6 of parallel to `n`), `e = n x u`,
//! `k = rise / (2 pi)` and `theta(t)` the angle turned (right hand about `n`):
//!
//! - `p = centre + radius (u cos theta + e sin theta) + k theta n`,
//! - `v = theta' c`, with `c = radius (-u sin theta + e cos theta) + k n`,
//! - `a = theta'' c - theta'^2 radius (u cos theta + e sin theta)`,
//! - `w = dw = 0`.
//!
//! So the motion starts at `centre + radius u`. The cruise rate is
//! `Omega = 2 pi / period`, or `Omega = speed / sqrt(radius^2 + k^2)` (the
//! speed along the path), and the total angle `Theta = 2 pi turns`.
//!
//! Without a ramp `theta = Omega t` and the duration is `Theta / Omega`. With
//! `ramp = r > 0` the angle starts and ends at rest through quartic blends
//! (the lowest-degree polynomial of the quintic family with
//! `theta = theta' = theta'' = 0` at rest and `theta' = Omega`, `theta'' = 0`
//! at cruise): for `0 <= t <= r`, `tau = t / r`,
//! `theta = Omega r (tau^3 - tau^4 / 2)`, `theta' = Omega (3 tau^2 - 2 tau^3)`,
//! `theta'' = 6 Omega (tau - tau^2) / r`; then `theta = Omega (t - r / 2)` at
//! cruise; the end mirrors the start (`sigma = (T - t) / r`,
//! `theta = Theta - Omega r (sigma^3 - sigma^4 / 2)`). Each ramp covers half
//! the angle the cruise would in the same time, so the duration is
//! `T = Theta / Omega + r`, and `r <= Theta / Omega` is required. The
//! acceleration is continuous; the jerk jumps at the blend ends.

use super::Start;
use crate::math::{Real, Vec3};
use crate::model::reader::TableReader;
use crate::model::ModelError;
use crate::state::State;

use std::f64::consts::PI;

/// A circle or helix at constant orientation.
#[derive(Clone, Debug)]
pub(crate) struct Circle {
    centre: Vec3,
    radius: Real,
    /// `n`, `u`, `e` of the module docs.
    n: Vec3,
    u: Vec3,
    e: Vec3,
    /// `rise / (2 pi)`, m/rad.
    k: Real,
    /// Cruise rate `Omega`, rad/s.
    omega: Real,
    /// `Theta`, rad.
    total: Real,
    /// `r`, s (0: none).
    ramp: Real,
    orientation: Vec3,
}

/// The parameters of a circle, as the TOML gives them (`speed` resolved).
#[derive(Clone, Copy, Debug)]
pub(crate) struct CircleSpec {
    pub centre: Vec3,
    pub radius: Real,
    pub axis: Vec3,
    /// `Omega`, rad/s.
    pub omega: Real,
    pub turns: Real,
    pub rise: Real,
    pub ramp: Real,
    pub orientation: Vec3,
}

impl Circle {
    /// Reads `centre`, `radius`, `axis`, `period` or `speed`, `turns`,
    /// `rise`, `orientation`, `ramp`.
    pub(crate) fn from_table(t: &mut TableReader<'_>, _start: Start) -> Result<Self, ModelError> {
        let centre = t.vector("centre")?;
        let radius = t.positive("radius")?;
        let axis = t.optional_vector("axis")?.unwrap_or(Vec3::z());
        if !axis.norm().is_normal() {
            return Err(t.error("axis", "must be a non-zero direction"));
        }
        let period = t.optional_number("period")?;
        let speed = t.optional_number("speed")?;
        let turns = t.optional_number("turns")?.unwrap_or(1.0);
        if turns <= 0.0 {
            return Err(t.error("turns", format!("must be positive, found {turns}")));
        }
        let rise = t.optional_number("rise")?.unwrap_or(0.0);
        let k = rise / (2.0 * PI);
        let omega = match (period, speed) {
            (Some(_), Some(_)) => {
                return Err(t.error("speed", "give either `period` or `speed`, not both"))
            }
            (None, None) => {
                return Err(t.error(
                    "period",
                    "missing; give `period` (s per turn) or `speed` (m/s along the path)",
                ))
            }
            (Some(p), None) if p > 0.0 => 2.0 * PI / p,
            (Some(p), None) => {
                return Err(t.error("period", format!("must be positive, found {p}")))
            }
            (None, Some(s)) if s > 0.0 => s / radius.hypot(k),
            (None, Some(s)) => return Err(t.error("speed", format!("must be positive, found {s}"))),
        };
        if !(omega.is_finite() && omega > 0.0) {
            return Err(t.error(
                if period.is_some() { "period" } else { "speed" },
                format!("gives an unusable turning rate {omega} rad/s"),
            ));
        }
        let orientation = t.optional_vector("orientation")?.unwrap_or_default();
        let ramp = t.non_negative_or_zero("ramp")?;
        let cruise = 2.0 * PI * turns / omega;
        if ramp > cruise {
            return Err(t.error(
                "ramp",
                format!(
                    "too long: at most turns / turning rate = {cruise} s (each ramp covers half the angle of cruising as long)"
                ),
            ));
        }
        Ok(Self::new(CircleSpec {
            centre,
            radius,
            axis,
            omega,
            turns,
            rise,
            ramp,
            orientation,
        }))
    }

    /// A circle from its parameters (`axis` non-zero, `omega`, `radius`,
    /// `turns` positive, `ramp <= 2 pi turns / omega`).
    pub(crate) fn new(spec: CircleSpec) -> Self {
        let n = spec.axis.normalize();
        let perpendicular = |a: Vec3| a - n * n.dot(&a);
        let ux = perpendicular(Vec3::x());
        let u = if ux.norm() > 1e-6 {
            ux.normalize()
        } else {
            perpendicular(Vec3::y()).normalize()
        };
        Self {
            centre: spec.centre,
            radius: spec.radius,
            n,
            u,
            e: n.cross(&u),
            k: spec.rise / (2.0 * PI),
            omega: spec.omega,
            total: 2.0 * PI * spec.turns,
            ramp: spec.ramp,
            orientation: spec.orientation,
        }
    }

    /// `T = Theta / Omega + r`, s.
    pub(crate) fn duration(&self) -> Real {
        self.total / self.omega + self.ramp
    }

    /// Where the ramps end and begin, s (the jerk jumps there); none without a ramp.
    pub(crate) fn ramp_ends(&self) -> Vec<Real> {
        if self.ramp > 0.0 {
            vec![self.ramp, self.duration() - self.ramp]
        } else {
            Vec::new()
        }
    }

    /// `(theta, theta', theta'')` at `t`. Without a ramp the turning goes on
    /// outside `[0, T]`; with one it rests at the ends.
    fn angle(&self, t: Real) -> (Real, Real, Real) {
        let (w, r) = (self.omega, self.ramp);
        if r == 0.0 {
            return (w * t, w, 0.0);
        }
        let end = self.duration();
        let blend = |tau: Real| {
            let t2 = tau * tau;
            (
                w * r * t2 * tau * (1.0 - 0.5 * tau),
                w * t2 * (3.0 - 2.0 * tau),
                6.0 * w * tau * (1.0 - tau) / r,
            )
        };
        if t <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if t < r {
            blend(t / r)
        } else if t <= end - r {
            (w * (t - 0.5 * r), w, 0.0)
        } else if t < end {
            let (a, b, c) = blend((end - t) / r);
            (self.total - a, b, -c)
        } else {
            (self.total, 0.0, 0.0)
        }
    }

    /// The state at `t`.
    pub(crate) fn state_at(&self, t: Real) -> State {
        let (theta, rate, accel) = self.angle(t);
        let (s, c) = theta.sin_cos();
        let radial = (self.u * c + self.e * s) * self.radius;
        let tangent = (self.e * c - self.u * s) * self.radius + self.n * self.k;
        State {
            position: self.centre + radial + self.n * (self.k * theta),
            orientation: self.orientation,
            velocity: tangent * rate,
            angular_velocity: Vec3::zeros(),
            acceleration: tangent * accel - radial * (rate * rate),
            angular_acceleration: Vec3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::tests::check_derivatives;

    fn spec() -> CircleSpec {
        CircleSpec {
            centre: Vec3::new(0.1, -0.05, 0.5),
            radius: 0.08,
            axis: Vec3::new(0.2, -0.1, 1.0),
            omega: 2.0 * PI / 1.5,
            turns: 2.0,
            rise: 0.0,
            ramp: 0.0,
            orientation: Vec3::new(0.1, -0.2, 0.3),
        }
    }

    #[test]
    fn stays_on_the_circle_and_returns_to_its_start() {
        let m = Circle::new(spec());
        assert!((m.duration() - 3.0).abs() < 1e-15);
        let start = m.state_at(0.0).position;
        // Starts at centre + radius * (normalised projection of x).
        let n = spec().axis.normalize();
        let u = (Vec3::x() - n * n.x).normalize();
        assert!((start - (spec().centre + u * 0.08)).norm() < 1e-16);
        for k in 0..=30 {
            let t = k as Real * 0.1;
            let s = m.state_at(t);
            let d = s.position - spec().centre;
            assert!((d.norm() - 0.08).abs() < 1e-15, "t = {t}");
            assert!(d.dot(&n).abs() < 1e-15, "t = {t}: in the plane");
            // Tangential speed radius * Omega.
            assert!((s.velocity.norm() - 0.08 * 2.0 * PI / 1.5).abs() < 1e-15);
            assert_eq!(s.orientation, spec().orientation);
        }
        assert!(
            (m.state_at(1.5).position - start).norm() < 1e-15,
            "one turn"
        );
        assert!(
            (m.state_at(3.0).position - start).norm() < 1e-15,
            "two turns"
        );
        // Right hand about the axis.
        let v0 = m.state_at(0.0).velocity;
        assert!(u.cross(&v0).dot(&n) > 0.0);
    }

    #[test]
    fn x_parallel_to_the_axis_uses_y() {
        let m = Circle::new(CircleSpec {
            axis: Vec3::new(-2.0, 0.0, 0.0),
            ..spec()
        });
        assert!((m.state_at(0.0).position - (spec().centre + Vec3::y() * 0.08)).norm() < 1e-16);
    }

    #[test]
    fn helix_rises_per_turn() {
        let m = Circle::new(CircleSpec {
            rise: 0.03,
            ..spec()
        });
        let n = spec().axis.normalize();
        let (p0, p1) = (m.state_at(0.0).position, m.state_at(1.5).position);
        assert!((p1 - p0 - n * 0.03).norm() < 1e-15);
        let speed = (0.08f64.powi(2) + (0.03 / (2.0 * PI)).powi(2)).sqrt() * 2.0 * PI / 1.5;
        assert!((m.state_at(0.4).velocity.norm() - speed).abs() < 1e-15);
    }

    #[test]
    fn ramp_starts_and_ends_at_rest() {
        let m = Circle::new(CircleSpec {
            ramp: 0.4,
            rise: 0.02,
            ..spec()
        });
        assert!((m.duration() - 3.4).abs() < 1e-15);
        let (a, b) = (m.state_at(0.0), m.state_at(m.duration()));
        for s in [a, b] {
            assert_eq!(s.velocity, Vec3::zeros());
            assert_eq!(s.acceleration, Vec3::zeros());
        }
        assert!((b.position - a.position - spec().axis.normalize() * 0.04).norm() < 1e-15);
        // Cruise at full rate between the ramps, continuous at the joins.
        let (theta, rate, accel) = m.angle(1.0);
        assert!((rate - m.omega).abs() < 1e-15 && accel == 0.0);
        assert!((theta - m.omega * 0.8).abs() < 1e-14);
        for b in [0.4, 3.0] {
            let (l, r) = (m.angle(b - 1e-9), m.angle(b + 1e-9));
            assert!((l.0 - r.0).abs() < 1e-8 && (l.1 - r.1).abs() < 1e-7);
            assert!((l.2 - r.2).abs() < 1e-6);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        for ramp in [0.0, 0.4] {
            let m = Circle::new(CircleSpec {
                ramp,
                rise: 0.05,
                ..spec()
            });
            for &t in &[0.05, 0.2, 0.37, 1.1, 2.9, 3.2] {
                check_derivatives(|t| m.state_at(t), t);
            }
        }
    }
}
