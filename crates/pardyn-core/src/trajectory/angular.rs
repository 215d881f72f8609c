//! Orientation kinematics shared by the trajectory kinds: roll/pitch/yaw
//! rates to angular velocity and acceleration, roll/pitch/yaw of a rotation
//! matrix, and the exact rotation of a rotation vector.
//!
//! Convention (the contract's): `R = Rz(yaw) Ry(pitch) Rx(roll)`, `w` the
//! angular velocity in the base frame, `skew(w) = dR/dt R^T`.

use nalgebra::UnitQuaternion;

use crate::math::{Mat3, Real, Vec3};

/// Angular velocity `w` and acceleration `dw = dw/dt` (base frame) of a
/// platform whose angles `rpy = [roll, pitch, yaw]` move with rates
/// `rpy_dot` and `rpy_ddot`.
///
/// With `R = Rz(y) Ry(p) Rx(r)` the three rates turn about the axes
/// `e_y = z`, `e_p = Rz(y) y = (-sin y, cos y, 0)` and
/// `e_r = Rz(y) Ry(p) x = (cos y cos p, sin y cos p, -sin p)`, so
///
/// - `w = r' e_r + p' e_p + y' e_y`,
/// - `dw = r'' e_r + p'' e_p + y'' e_y + r' de_r/dt + p' de_p/dt`, with
///   `de_p/dt = y' (z x e_p)` and `de_r/dt = (y' z + p' e_p) x e_r` (each axis
///   is carried by the rotations applied after it).
///
/// Exact; no numerical differentiation.
pub fn angular_motion(rpy: &Vec3, rpy_dot: &Vec3, rpy_ddot: &Vec3) -> (Vec3, Vec3) {
    let (sp, cp) = rpy.y.sin_cos();
    let (sy, cy) = rpy.z.sin_cos();
    let e_r = Vec3::new(cy * cp, sy * cp, -sp);
    let e_p = Vec3::new(-sy, cy, 0.0);
    let e_y = Vec3::z();
    let (rd, pd, yd) = (rpy_dot.x, rpy_dot.y, rpy_dot.z);
    let w = e_r * rd + e_p * pd + e_y * yd;
    let de_p = Vec3::new(-cy, -sy, 0.0) * yd;
    let de_r = (e_y * yd + e_p * pd).cross(&e_r);
    let dw = e_r * rpy_ddot.x + e_p * rpy_ddot.y + e_y * rpy_ddot.z + de_r * rd + de_p * pd;
    (w, dw)
}

/// `[roll, pitch, yaw]` of a rotation matrix, `R = Rz(yaw) Ry(pitch) Rx(roll)`:
/// `pitch = atan2(-R31, hypot(R11, R21))` in `[-pi/2, pi/2]`,
/// `roll = atan2(R32, R33)`, `yaw = atan2(R21, R11)`, both in `(-pi, pi]`.
///
/// At gimbal lock (`hypot(R11, R21) < 1e-12`, pitch at `+-pi/2`) roll and yaw
/// are not separable: roll is set to 0 and `yaw = atan2(-R12, R22)`, which
/// reproduces `R`.
pub fn rpy_from_rotation(r: &Mat3) -> Vec3 {
    let cp = r[(0, 0)].hypot(r[(1, 0)]);
    let pitch = (-r[(2, 0)]).atan2(cp);
    if cp < 1e-12 {
        Vec3::new(0.0, pitch, (-r[(0, 1)]).atan2(r[(1, 1)]))
    } else {
        Vec3::new(
            r[(2, 1)].atan2(r[(2, 2)]),
            pitch,
            r[(1, 0)].atan2(r[(0, 0)]),
        )
    }
}

/// `rpy` with roll and yaw moved by whole turns to lie within `pi` of
/// `reference`'s (the same rotation; keeps sampled angles continuous).
pub(crate) fn unwrap_near(rpy: Vec3, reference: &Vec3) -> Vec3 {
    let turn = 2.0 * std::f64::consts::PI;
    let near = |x: Real, r: Real| x + turn * ((r - x) / turn).round();
    Vec3::new(near(rpy.x, reference.x), rpy.y, near(rpy.z, reference.z))
}

/// The unit quaternion of `R = rotation_rpy(roll, pitch, yaw)`.
pub(crate) fn quaternion_rpy(rpy: &Vec3) -> UnitQuaternion<Real> {
    UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rotation_rpy, skew};

    fn rpy_path(t: Real) -> [Vec3; 3] {
        // A smooth, generic path of the angles and its exact derivatives.
        let f = |a: Real, b: Real, c: Real| {
            [
                a * (b * t).sin() + c,
                a * b * (b * t).cos(),
                -a * b * b * (b * t).sin(),
            ]
        };
        let r = f(0.7, 1.3, 0.2);
        let p = f(0.5, 2.1, -0.3);
        let y = f(1.9, 0.8, 0.6);
        [
            Vec3::new(r[0], p[0], y[0]),
            Vec3::new(r[1], p[1], y[1]),
            Vec3::new(r[2], p[2], y[2]),
        ]
    }

    #[test]
    fn angular_velocity_is_the_rotation_rate() {
        let h = 1e-5;
        for &t in &[0.0, 0.37, 1.1, 2.9] {
            let [rpy, rd, rdd] = rpy_path(t);
            let (w, dw) = angular_motion(&rpy, &rd, &rdd);
            let rot = |t: Real| {
                let a = rpy_path(t)[0];
                rotation_rpy(a.x, a.y, a.z)
            };
            let rdot = (rot(t + h) - rot(t - h)) / (2.0 * h);
            let fd = rdot * rot(t).transpose();
            assert!((fd - skew(&w)).norm() < 1e-8, "t = {t}: {fd} vs {w}");
            let wt = |t: Real| {
                let [a, b, c] = rpy_path(t);
                angular_motion(&a, &b, &c).0
            };
            let fd_dw = (wt(t + h) - wt(t - h)) / (2.0 * h);
            assert!((fd_dw - dw).norm() < 1e-8, "t = {t}: {fd_dw} vs {dw}");
        }
    }

    #[test]
    fn rpy_round_trips_through_the_rotation() {
        for &(r, p, y) in &[
            (0.3, -0.7, 1.9),
            (-3.0, 1.5, -2.5),
            (2.0, -1.4, 3.1),
            (0.0, 0.0, 0.0),
        ] {
            let back = rpy_from_rotation(&rotation_rpy(r, p, y));
            assert!((back - Vec3::new(r, p, y)).norm() < 1e-12, "{back}");
        }
        // Gimbal lock: a different triple, the same rotation.
        for &p in &[std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
            let rot = rotation_rpy(0.4, p, -1.0);
            let back = rpy_from_rotation(&rot);
            assert!((rotation_rpy(back.x, back.y, back.z) - rot).norm() < 1e-12);
        }
    }

    #[test]
    fn quaternion_matches_the_contract_rotation() {
        let a = Vec3::new(0.3, -0.7, 1.9);
        let q = quaternion_rpy(&a);
        assert!((q.to_rotation_matrix().into_inner() - rotation_rpy(a.x, a.y, a.z)).norm() < 1e-15);
    }

    #[test]
    fn unwrap_keeps_the_rotation_and_the_nearest_angles() {
        let a = unwrap_near(Vec3::new(-3.1, 0.2, 3.1), &Vec3::new(3.0, 0.0, -3.0));
        let turn = 2.0 * std::f64::consts::PI;
        assert!((a - Vec3::new(turn - 3.1, 0.2, 3.1 - turn)).norm() < 1e-15);
    }
}
