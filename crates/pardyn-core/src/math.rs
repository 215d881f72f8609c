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

/// Relative difference below which two actuators' figures count as equal
/// when one is named (the limiting or most loaded actuator): the mirrored
/// actuators of a symmetric robot tie exactly in exact arithmetic, and
/// rounding, which differs between the kernel's lanes and the chains, must
/// not choose between them. The first of equals is named.
pub const ACTUATOR_TIE: Real = 1e-12;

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

/// Inverse of a 6x6 matrix by Gauss-Jordan elimination with partial
/// pivoting, on the stack; `None` if a pivot is zero or not finite.
/// (nalgebra's general LU inverse costs about three times as much here.)
pub fn invert6(m: &Mat6) -> Option<Mat6> {
    // Row-major working copy: a = [m | inverse so far], built in place.
    let mut a = [[0.0; 6]; 6];
    let mut inv = [[0.0; 6]; 6];
    for r in 0..6 {
        for c in 0..6 {
            a[r][c] = m[(r, c)];
        }
        inv[r][r] = 1.0;
    }
    for col in 0..6 {
        let mut pivot = col;
        for r in col + 1..6 {
            if a[r][col].abs() > a[pivot][col].abs() {
                pivot = r;
            }
        }
        a.swap(col, pivot);
        inv.swap(col, pivot);
        let p = a[col][col];
        if p == 0.0 || !p.is_finite() {
            return None;
        }
        let scale = 1.0 / p;
        for c in 0..6 {
            a[col][c] *= scale;
            inv[col][c] *= scale;
        }
        let (pa, pi) = (a[col], inv[col]);
        for r in 0..6 {
            if r != col {
                let f = a[r][col];
                for c in 0..6 {
                    a[r][c] -= f * pa[c];
                    inv[r][c] -= f * pi[c];
                }
            }
        }
    }
    Some(Mat6::from_fn(|r, c| inv[r][c]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invert6_inverts_and_refuses_singular_matrices() {
        let m = Mat6::from_fn(|r, c| {
            ((r * 7 + c * 3) % 11) as Real - 4.0 + if r == c { 9.0 } else { 0.0 }
        });
        let inv = invert6(&m).expect("invertible");
        assert!((m * inv - Mat6::identity()).amax() < 1e-14);
        let reference = m.try_inverse().expect("invertible");
        assert!((inv - reference).amax() < 1e-14 * reference.amax());
        let mut singular = m;
        let row = singular.row(0).into_owned();
        singular.set_row(3, &(row * 2.0));
        assert!(invert6(&singular).is_none_or(|i| i.amax() > 1e12));
    }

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
