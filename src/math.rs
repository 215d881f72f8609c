//! Small geometric vocabulary shared by every module: fixed-size types and
//! the pose convention of the robot-file contract.
//!
//! Frame letters: `o` is the base (world) frame B, `p` the platform frame P,
//! `i` a leg. Twists and wrenches are linear-first (`[v; w]`, `[f; n]`).

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Real scalar of every computation.
pub type Real = f64;
/// A 3-vector.
pub type Vec3 = Vector3<Real>;
/// A 3x3 matrix (rotations, inertias).
pub type Mat3 = Matrix3<Real>;
/// A 6-vector: twist `[v; w]` or wrench `[f; n]`, linear first.
pub type Vec6 = Vector6<Real>;
/// A 6x6 matrix (Jacobians, Cartesian inertia).
pub type Mat6 = Matrix6<Real>;

/// Number of legs, and of actuators, of every robot pardyn models.
pub const LEGS: usize = 6;

/// `R = Rz(yaw) * Ry(pitch) * Rx(roll)`: orientation of the platform frame in
/// the base frame, as the contract defines it.
pub fn rotation_rpy(roll: Real, pitch: Real, yaw: Real) -> Mat3 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The cross-product matrix: `skew(a) * b == a x b`.
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// `sign(x)` with `sign(0) = 0`, as Coulomb friction in the contract uses it.
pub fn sign0(x: Real) -> Real {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_rpy_is_the_product_of_axis_rotations() {
        use nalgebra::Rotation3;
        let (r, p, y) = (0.3, -0.7, 1.9);
        let expected = Rotation3::from_axis_angle(&Vec3::z_axis(), y)
            * Rotation3::from_axis_angle(&Vec3::y_axis(), p)
            * Rotation3::from_axis_angle(&Vec3::x_axis(), r);
        assert!((rotation_rpy(r, p, y) - expected.matrix()).norm() < 1e-15);
    }

    #[test]
    fn skew_is_the_cross_product() {
        let a = Vec3::new(0.3, -1.2, 2.0);
        let b = Vec3::new(-0.5, 0.25, 4.0);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
