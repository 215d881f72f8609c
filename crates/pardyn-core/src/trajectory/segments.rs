//! `kind = "segments"`: piecewise-constant acceleration from a start state.
//!
//! Translation is exact: on segment `i` (starting at `t_i`, `tau = t - t_i`)
//! `a = a_i`, `v = v_i + a_i tau`, `p = p_i + v_i tau + a_i tau^2 / 2`, with
//! `p_i`, `v_i` the end values of the segment before.
//!
//! Rotation: `w = w_i + dw_i tau` (base frame) and `dR/dt = skew(w) R`, which
//! has no closed form when `dw_i` is not parallel to `w_i`. It is integrated
//! by the sixth-order Magnus expansion, exact for linear `w(t)` up to
//! `O(delta^7)` per step: over a step of length `delta` starting where the
//! angular velocity is `w_s`, with `a = w_s + dw delta / 2` (the mid-step
//! value) and `b = dw`,
//!
//! `phi = delta a - (delta^3 / 12) a x b - (delta^5 / 240) b x (a x b)
//!        + (delta^5 / 720) a x (a x (a x b))`,
//!
//! `R(t_s + delta) = exp(skew(phi)) R(t_s)` (Blanes, Casas, Oteo & Ros, "The
//! Magnus expansion and some of its applications", Phys. Rep. 470 (2009),
//! the order-6 scheme in terms of the moments `alpha_1 = delta a`,
//! `alpha_2 = delta^2 b`, `alpha_3 = 0`; `[X, Y]` of so(3) is the cross
//! product). At construction each segment is cut into `N >= 1` equal steps
//! with `u = |w|max delta <= 0.01` and `v = |dw| delta^2 <= 5e-4`, and the
//! orientation is stored (as a unit quaternion, renormalised) at those knots;
//! `state_at(t)` takes one Magnus step of length `t - knot` from the knot at
//! or before `t`. The truncation error per step, measured against a fine
//! RK4 reference, is about `1.5e-4 u v^3` (plus smaller `u^3 v^2`, `u^5 v`
//! terms): at most about 2e-16 rad at those bounds, so the orientation error
//! after `N` steps is below `N * 1e-15` rad (the tests measure order 6, and
//! below 1e-12 rad for a general 1.5 s segment). It is zero up to rounding
//! when `w` and `dw` are parallel (every commutator vanishes: rotation about
//! a fixed axis is exact) or both zero (the start
//! orientation is kept bit for bit).

use nalgebra::UnitQuaternion;

use super::angular::{quaternion_rpy, rpy_from_rotation, unwrap_near};
use super::{boundary_index, near, required6, vec3_pair, Start};
use crate::math::{Real, Vec3};
use crate::model::reader::TableReader;
use crate::model::ModelError;
use crate::state::State;

/// Most integration steps of the `segments` trajectories of one workload
/// together (56 bytes each, so at most about 235 MB).
pub(crate) const MAX_STEPS: usize = 1 << 22;
/// Largest `|w| delta` of an integration step, rad.
const STEP_RATE: Real = 0.01;
/// Largest `|dw| delta^2` of an integration step, rad.
const STEP_ACCELERATION: Real = 5e-4;

/// One segment, with its start state.
#[derive(Clone, Debug)]
struct Segment {
    /// Start time, s.
    t0: Real,
    /// Length, s.
    duration: Real,
    p0: Vec3,
    v0: Vec3,
    a: Vec3,
    w0: Vec3,
    dw: Vec3,
    /// Integration step, s: `duration / (knots.len() - 1)`.
    step: Real,
    /// Orientation at `t0 + j step`, `j = 0..=N`.
    knots: Vec<Knot>,
}

#[derive(Clone, Copy, Debug)]
struct Knot {
    q: UnitQuaternion<Real>,
    /// `rpy` of `q`, unwrapped along the trajectory.
    rpy: Vec3,
}

/// A piecewise-constant-acceleration motion.
#[derive(Clone, Debug)]
pub(crate) struct Segments {
    segments: Vec<Segment>,
}

/// The Magnus vector `phi` of a step of length `delta` from angular velocity
/// `w_start` with constant angular acceleration `dw` (see the module docs).
fn magnus(w_start: &Vec3, dw: &Vec3, delta: Real) -> Vec3 {
    let a = w_start + dw * (0.5 * delta);
    let ab = a.cross(dw);
    let d2 = delta * delta;
    let d3 = d2 * delta;
    let d5 = d3 * d2;
    a * delta - ab * (d3 / 12.0) - dw.cross(&ab) * (d5 / 240.0)
        + a.cross(&a.cross(&ab)) * (d5 / 720.0)
}

/// Steps a knot by `phi`; `phi == 0` keeps it bit for bit.
fn advance(knot: &Knot, phi: &Vec3) -> Knot {
    if *phi == Vec3::zeros() {
        return *knot;
    }
    let mut q = UnitQuaternion::from_scaled_axis(*phi) * knot.q;
    q.renormalize_fast();
    let rpy = unwrap_near(
        rpy_from_rotation(q.to_rotation_matrix().matrix()),
        &knot.rpy,
    );
    Knot { q, rpy }
}

/// Number of integration steps for a segment (see [`STEP_RATE`],
/// [`STEP_ACCELERATION`]).
fn step_count(w0: &Vec3, dw: &Vec3, duration: Real) -> usize {
    let w_max = w0.norm().max((w0 + dw * duration).norm());
    let by_rate = w_max * duration / STEP_RATE;
    let by_acceleration = duration * (dw.norm() / STEP_ACCELERATION).sqrt();
    // Saturates for absurd inputs; the reader rejects more than MAX_STEPS.
    (by_rate.max(by_acceleration).ceil() as usize).max(1)
}

/// Integrates the orientation over `duration` in `n` Magnus steps.
fn knots(first: Knot, w0: &Vec3, dw: &Vec3, duration: Real, n: usize) -> Vec<Knot> {
    let step = duration / n as Real;
    let mut out = Vec::with_capacity(n + 1);
    out.push(first);
    for j in 0..n {
        let w = w0 + dw * (j as Real * step);
        let next = advance(&out[j], &magnus(&w, dw, step));
        out.push(next);
    }
    out
}

impl Segments {
    /// Reads `start`, `start_velocity` and `[[segments]]`; `steps_left` is
    /// what remains of the workload's budget of integration steps
    /// ([`MAX_STEPS`]), and what this trajectory takes is taken off it.
    pub(crate) fn from_table(
        t: &mut TableReader<'_>,
        start: Start,
        steps_left: &mut usize,
    ) -> Result<Self, ModelError> {
        let pose = required6(t, "start", start)?;
        let velocity = t
            .optional_numbers::<6>("start_velocity")?
            .unwrap_or([0.0; 6]);
        let tables = t.tables("segments")?;
        if tables.is_empty() {
            return Err(t.error("segments", "needs at least one [[segments]] table"));
        }
        let mut pieces: Vec<(Real, [Real; 6])> = Vec::with_capacity(tables.len());
        let mut steps = 0;
        let mut w = vec3_pair(&velocity).1;
        for mut s in tables {
            let duration = s.positive("duration")?;
            let acceleration = s.optional_numbers::<6>("acceleration")?.ok_or_else(|| {
                s.error(
                    "acceleration",
                    "missing; expected [ax, ay, az, dwx, dwy, dwz] (m/s^2, rad/s^2, base frame)",
                )
            })?;
            pieces.push((duration, acceleration));
            let dw = vec3_pair(&acceleration).1;
            // Saturating: a sum that wrapped around would pass the check below.
            steps = step_count(&w, &dw, duration).saturating_add(steps);
            w += dw * duration;
            if steps > *steps_left {
                return Err(s.error(
                    "acceleration",
                    format!(
                        "the rotation is too fast to integrate: the workload's segments trajectories would need more than {MAX_STEPS} steps of |w| delta <= {STEP_RATE} rad, |dw| delta^2 <= {STEP_ACCELERATION} rad in all"
                    ),
                ));
            }
            s.finish()?;
        }
        *steps_left -= steps;
        Ok(Self::new(pose, velocity, &pieces))
    }

    /// The motion from pose `[x, y, z, roll, pitch, yaw]` and twist
    /// `[v; w]` through `(duration, [a; dw])` pieces.
    pub(crate) fn new(pose: [Real; 6], velocity: [Real; 6], pieces: &[(Real, [Real; 6])]) -> Self {
        Self::with_steps(pose, velocity, pieces, None)
    }

    /// As [`Segments::new`], with `steps` integration steps per segment
    /// instead of the automatic count (for convergence tests).
    fn with_steps(
        pose: [Real; 6],
        velocity: [Real; 6],
        pieces: &[(Real, [Real; 6])],
        steps: Option<usize>,
    ) -> Self {
        let (mut p, rpy) = vec3_pair(&pose);
        let (mut v, mut w) = vec3_pair(&velocity);
        let mut knot = Knot {
            q: quaternion_rpy(&rpy),
            rpy,
        };
        let mut t0 = 0.0;
        let mut segments = Vec::with_capacity(pieces.len());
        for &(duration, acc) in pieces {
            let (a, dw) = vec3_pair(&acc);
            let n = steps.unwrap_or_else(|| step_count(&w, &dw, duration));
            let ks = knots(knot, &w, &dw, duration, n);
            knot = *ks.last().expect("at least one knot");
            segments.push(Segment {
                t0,
                duration,
                p0: p,
                v0: v,
                a,
                w0: w,
                dw,
                step: duration / n as Real,
                knots: ks,
            });
            p += v * duration + a * (0.5 * duration * duration);
            v += a * duration;
            w += dw * duration;
            t0 += duration;
        }
        Self { segments }
    }

    /// Total duration, s.
    pub(crate) fn duration(&self) -> Real {
        let last = self.segments.last().expect("at least one segment");
        last.t0 + last.duration
    }

    /// The state at `t`; at a boundary, the segment that starts there gives
    /// the acceleration (the last one at the end); outside `[0, duration]`
    /// the first or last segment's acceleration continues.
    pub(crate) fn state_at(&self, t: Real) -> State {
        Self::state_on(
            &self.segments[boundary_index(&self.segments, |s| s.t0, t)],
            t,
        )
    }

    /// The state at `t` as the segment ending there gives it (the left
    /// limit at a boundary; [`Segments::state_at`] elsewhere).
    pub(crate) fn state_before(&self, t: Real) -> State {
        let i = boundary_index(&self.segments, |s| s.t0, t);
        let i = if i > 0 && near(t, self.segments[i].t0) {
            i - 1
        } else {
            i
        };
        Self::state_on(&self.segments[i], t)
    }

    /// Segment starts after 0, s: where the acceleration jumps.
    pub(crate) fn boundaries(&self) -> Vec<Real> {
        self.segments.iter().skip(1).map(|s| s.t0).collect()
    }

    /// Segment `s`'s formulas at `t`.
    fn state_on(s: &Segment, t: Real) -> State {
        let tau = t - s.t0;
        let n = s.knots.len() - 1;
        let j = if tau <= 0.0 {
            0
        } else {
            ((tau / s.step).floor() as usize).min(n)
        };
        let t_knot = j as Real * s.step;
        let w_knot = s.w0 + s.dw * t_knot;
        let at = advance(&s.knots[j], &magnus(&w_knot, &s.dw, tau - t_knot));
        State {
            position: s.p0 + s.v0 * tau + s.a * (0.5 * tau * tau),
            orientation: at.rpy,
            velocity: s.v0 + s.a * tau,
            angular_velocity: s.w0 + s.dw * tau,
            acceleration: s.a,
            angular_acceleration: s.dw,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rotation_rpy;
    use crate::trajectory::tests::check_derivatives;

    fn paper() -> Segments {
        Segments::new(
            [0.0, 0.0, 0.533, 0.0, 0.0, 0.0],
            [0.0; 6],
            &[
                (2.0, [0.01, 0.05, 0.0, 0.0, 0.0, 0.0]),
                (2.0, [-0.01, 0.05, 0.0, 0.0, 0.0, 0.0]),
            ],
        )
    }

    #[test]
    fn the_papers_example() {
        let m = paper();
        assert_eq!(m.duration(), 4.0);
        let s = m.state_at(4.0);
        assert!(
            (s.position - Vec3::new(0.04, 0.40, 0.533)).norm() < 1e-15,
            "{}",
            s.position
        );
        assert!(
            (s.velocity - Vec3::new(0.0, 0.2, 0.0)).norm() < 1e-15,
            "{}",
            s.velocity
        );
        assert_eq!(s.acceleration, Vec3::new(-0.01, 0.05, 0.0));
        assert_eq!(s.orientation, Vec3::zeros());
        let mid = m.state_at(2.0);
        assert!((mid.position - Vec3::new(0.02, 0.1, 0.533)).norm() < 1e-15);
        assert!((mid.velocity - Vec3::new(0.02, 0.1, 0.0)).norm() < 1e-15);
        // The boundary takes the acceleration of the segment that starts there.
        assert_eq!(mid.acceleration, Vec3::new(-0.01, 0.05, 0.0));
        assert_eq!(m.state_at(0.0).acceleration, Vec3::new(0.01, 0.05, 0.0));
        // A boundary reached by a sum that rounds differently still counts.
        assert_eq!(
            m.state_at(2.0 - 1e-15).acceleration,
            Vec3::new(-0.01, 0.05, 0.0)
        );
    }

    #[test]
    fn the_left_limit_at_a_boundary_is_the_ending_segments() {
        let m = paper();
        assert_eq!(m.boundaries(), vec![2.0]);
        let (before, after) = (m.state_before(2.0), m.state_at(2.0));
        assert_eq!(before.acceleration, Vec3::new(0.01, 0.05, 0.0));
        assert_eq!(after.acceleration, Vec3::new(-0.01, 0.05, 0.0));
        assert!((before.position - after.position).norm() < 1e-15);
        assert!((before.velocity - after.velocity).norm() < 1e-15);
        // Away from a boundary, and at the start, the two agree.
        assert_eq!(m.state_before(1.3), m.state_at(1.3));
        assert_eq!(m.state_before(0.0), m.state_at(0.0));
    }

    #[test]
    fn translation_is_exact_quadratic() {
        let m = Segments::new(
            [0.1, -0.2, 0.5, 0.3, -0.2, 2.9],
            [0.3, 0.0, -0.1, 0.0, 0.0, 0.0],
            &[
                (0.5, [1.0, -2.0, 0.5, 0.0, 0.0, 0.0]),
                (0.25, [-3.0, 0.0, 1.0, 0.0, 0.0, 0.0]),
            ],
        );
        for &t in &[0.0, 0.1, 0.5, 0.6, 0.75] {
            let s = m.state_at(t);
            let (p, v) = if t < 0.5 {
                (
                    Vec3::new(
                        0.1 + 0.3 * t + 0.5 * t * t,
                        -0.2 - t * t,
                        0.5 - 0.1 * t + 0.25 * t * t,
                    ),
                    Vec3::new(0.3 + t, -2.0 * t, -0.1 + 0.5 * t),
                )
            } else {
                let (p1, v1) = (
                    Vec3::new(0.1 + 0.15 + 0.125, -0.2 - 0.25, 0.5 - 0.05 + 0.0625),
                    Vec3::new(0.8, -1.0, 0.15),
                );
                let u = t - 0.5;
                let a = Vec3::new(-3.0, 0.0, 1.0);
                (p1 + v1 * u + a * (0.5 * u * u), v1 + a * u)
            };
            assert!((s.position - p).norm() < 1e-15, "t = {t}");
            assert!((s.velocity - v).norm() < 1e-15, "t = {t}");
            // The orientation is the start's, bit for bit.
            assert_eq!(s.orientation, Vec3::new(0.3, -0.2, 2.9));
            assert_eq!(s.angular_velocity, Vec3::zeros());
        }
    }

    #[test]
    fn velocity_is_continuous_across_boundaries() {
        let m = Segments::new(
            [0.0, 0.0, 0.5, 0.1, 0.0, 0.0],
            [0.1, 0.0, 0.0, 0.2, 0.0, 0.1],
            &[
                (0.3, [1.0, 2.0, -1.0, 0.5, -1.0, 0.2]),
                (0.2, [-4.0, 0.0, 3.0, -2.0, 0.3, 0.0]),
                (0.4, [0.0, 1.0, 0.0, 0.0, 0.0, 3.0]),
            ],
        );
        let eps = 1e-6;
        for &b in &[0.3, 0.5] {
            let (l, r) = (m.state_at(b - eps), m.state_at(b + eps));
            // Within eps of the boundary each side moves by at most |a| eps.
            let da = l.acceleration.norm() + r.acceleration.norm();
            let ddw = l.angular_acceleration.norm() + r.angular_acceleration.norm();
            assert!((l.velocity - r.velocity).norm() <= da * eps * 1.001);
            assert!((l.angular_velocity - r.angular_velocity).norm() <= ddw * eps * 1.001);
            let speed = l.velocity.norm() + r.velocity.norm();
            assert!((l.position - r.position).norm() <= speed * eps * 1.001);
            let spin = l.angular_velocity.norm() + r.angular_velocity.norm();
            assert!((l.rotation() - r.rotation()).norm() <= 2.0 * spin * eps);
            assert!(l.acceleration != r.acceleration);
        }
    }

    #[test]
    fn rotation_about_a_fixed_axis_is_exact() {
        let axis = Vec3::new(1.0, -2.0, 0.5).normalize();
        let m = Segments::new(
            [0.0, 0.0, 0.5, 0.2, -0.4, 0.3],
            [0.0, 0.0, 0.0, 1.5 * axis.x, 1.5 * axis.y, 1.5 * axis.z],
            &[
                (
                    1.0,
                    [0.0, 0.0, 0.0, 2.0 * axis.x, 2.0 * axis.y, 2.0 * axis.z],
                ),
                (0.7, [0.0, 0.0, 0.0, -axis.x, -axis.y, -axis.z]),
            ],
        );
        let r0 = rotation_rpy(0.2, -0.4, 0.3);
        for &t in &[0.0, 0.3, 1.0, 1.33, 1.7] {
            // angle(t) = integral of |w| along the fixed axis.
            let angle = if t <= 1.0 {
                1.5 * t + t * t
            } else {
                let u = t - 1.0;
                2.5 + 3.5 * u - 0.5 * u * u
            };
            let expected =
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
                    .into_inner()
                    * r0;
            let got = m.state_at(t).rotation();
            assert!(
                (got - expected).norm() < 1e-13,
                "t = {t}: {}",
                (got - expected).norm()
            );
        }
    }

    /// Reference orientation by classical RK4 on the quaternion, many steps.
    fn reference(
        q0: UnitQuaternion<Real>,
        w0: Vec3,
        dw: Vec3,
        duration: Real,
    ) -> UnitQuaternion<Real> {
        let n = 200_000;
        let h = duration / n as Real;
        let f = |t: Real, q: &nalgebra::Quaternion<Real>| {
            let w = w0 + dw * t;
            nalgebra::Quaternion::from_imag(w) * q * 0.5
        };
        let mut q = *q0.quaternion();
        for k in 0..n {
            let t = k as Real * h;
            let k1 = f(t, &q);
            let k2 = f(t + h / 2.0, &(q + k1 * (h / 2.0)));
            let k3 = f(t + h / 2.0, &(q + k2 * (h / 2.0)));
            let k4 = f(t + h, &(q + k3 * h));
            q += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        UnitQuaternion::from_quaternion(q)
    }

    #[test]
    fn general_rotation_converges_at_sixth_order() {
        let rpy = Vec3::new(0.2, -0.5, 1.0);
        let w0 = Vec3::new(2.0, -1.0, 0.5);
        let dw = Vec3::new(-1.0, 3.0, 2.0);
        let duration = 1.5;
        let exact = reference(quaternion_rpy(&rpy), w0, dw, duration);
        let pose = [0.0, 0.0, 0.0, rpy.x, rpy.y, rpy.z];
        let vel = [0.0, 0.0, 0.0, w0.x, w0.y, w0.z];
        let acc = [0.0, 0.0, 0.0, dw.x, dw.y, dw.z];
        let error = |steps: Option<usize>| {
            let m = Segments::with_steps(pose, vel, &[(duration, acc)], steps);
            let q = m.segments[0].knots.last().unwrap().q;
            q.angle_to(&exact)
        };
        let (e8, e16) = (error(Some(8)), error(Some(16)));
        let order = (e8 / e16).log2();
        assert!(order > 5.5 && order < 6.8, "order {order}: {e8} {e16}");
        let automatic = error(None);
        assert!(automatic < 1e-12, "{automatic}");
        // The state between knots agrees with the reference too.
        let m = Segments::new(pose, vel, &[(duration, acc)]);
        let q_mid = quaternion_rpy(&m.state_at(0.8123).orientation);
        let exact_mid = reference(quaternion_rpy(&rpy), w0, dw, 0.8123);
        assert!(q_mid.angle_to(&exact_mid) < 1e-12);
    }

    #[test]
    fn one_step_error_at_the_step_bound_is_tiny() {
        // |w| delta and |dw| delta^2 at their bounds, w and dw perpendicular.
        let delta = 0.1;
        let w0 = Vec3::new(STEP_RATE / delta, 0.0, 0.0);
        let dw = Vec3::new(0.0, STEP_ACCELERATION / (delta * delta), 0.0);
        let exact = reference(UnitQuaternion::identity(), w0, dw, delta);
        let q = UnitQuaternion::from_scaled_axis(magnus(&w0, &dw, delta));
        assert!(q.angle_to(&exact) < 1e-15, "{}", q.angle_to(&exact));
        // Ten times the acceleration bound: the v^3 term, 1000 times larger.
        let exact = reference(UnitQuaternion::identity(), w0, dw * 10.0, delta);
        let q = UnitQuaternion::from_scaled_axis(magnus(&w0, &(dw * 10.0), delta));
        let error = q.angle_to(&exact);
        assert!(error > 1e-14 && error < 1e-12, "{error}");
    }

    #[test]
    fn step_counts_follow_the_bounds() {
        assert_eq!(step_count(&Vec3::zeros(), &Vec3::zeros(), 3.0), 1);
        assert_eq!(
            step_count(&Vec3::new(0.0, 2.0, 0.0), &Vec3::zeros(), 1.0),
            200
        );
        // |dw| = 0.05: sqrt(0.05 / 5e-4) = 10 steps per second; w reaches 0.1.
        let n = step_count(&Vec3::zeros(), &Vec3::new(0.0, 0.0, 0.05), 2.0);
        assert_eq!(n, 20);
    }

    #[test]
    fn too_fast_a_rotation_is_refused() {
        let text = "start = [0, 0, 0.5, 0, 0, 0]\n[[segments]]\nduration = 1\nacceleration = [0, 0, 0, 0, 0, 0]\n[[segments]]\nduration = 1000\nacceleration = [0, 0, 0, 0, 0, 10]";
        let table: toml::Table = text.parse().unwrap();
        let file = std::path::Path::new("w.toml");
        let mut t = TableReader::new(file, "trajectories[2]".into(), &table);
        match Segments::from_table(&mut t, None, &mut MAX_STEPS.clone()) {
            Err(ModelError::Field { field, .. }) => {
                assert_eq!(field, "trajectories[2].segments[2].acceleration")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let m = Segments::new(
            [0.1, 0.0, 0.5, 0.3, 0.2, -0.1],
            [0.1, -0.2, 0.0, 0.5, -0.3, 0.8],
            &[
                (0.4, [1.0, 2.0, -1.0, 1.5, -1.0, 0.7]),
                (0.6, [-4.0, 0.0, 3.0, -2.0, 2.3, 0.0]),
            ],
        );
        for &t in &[0.05, 0.2, 0.37, 0.55, 0.9] {
            check_derivatives(|t| m.state_at(t), t);
        }
    }
}
