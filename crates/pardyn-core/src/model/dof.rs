//! The platform's degrees of freedom: the constant subspace of twists the
//! legs keep it in, the `S` of eq. (3-5), `V_p = S V_r`.
//!
//! A robot file without `dof` has all six (`S = E_6`). A reduced robot
//! names its free pose coordinates (`dof = ["x", "y", "z"]`); every other
//! coordinate stays at its `home` value. The twists of such a platform form
//! a constant subspace (the same columns of `S` at every pose, in base
//! axes) only for the translations with none, one or all three of the
//! rotations: `yaw` turns about the base z, `pitch` about `Rz(yaw0) y`,
//! `roll` about `Rz(yaw0) Ry(pitch0) x` with the fixed angles at home, and
//! all three give every angular velocity. Two free angles would turn the
//! axis of one with the other, so they are refused.

use crate::math::{rotation_rpy, Mat6, Real, Vec3, Vec6};

/// Names of the six pose coordinates, in the contract's order.
pub const COORDINATES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// How far (m or rad) a fixed pose coordinate may be from its home value,
/// and a twist or acceleration from the subspace (relative to its norm plus
/// one), before a sample is outside the robot's degrees of freedom.
pub const DOF_TOLERANCE: Real = 1e-9;

/// The platform's free coordinates and the twist subspace they span.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dof {
    /// `n`, the number of free coordinates and of actuators.
    count: usize,
    /// Which pose coordinates are free, in [`COORDINATES`] order.
    free: [bool; 6],
    /// The values of the fixed coordinates (the home pose's).
    fixed: [Real; 6],
    /// An orthonormal basis of twists: columns `0..n` are `S` (one per free
    /// coordinate, in [`COORDINATES`] order but for all three angles,
    /// which are the angular velocity's base axes), the rest span the
    /// twists the legs forbid.
    basis: Mat6,
}

impl Dof {
    /// All six degrees of freedom: `S = E_6`.
    pub fn full() -> Self {
        Self {
            count: 6,
            free: [true; 6],
            fixed: [0.0; 6],
            basis: Mat6::identity(),
        }
    }

    /// The subspace of the free coordinates `free` with the others held at
    /// `home`'s values; `Err` says why the coordinates do not span a
    /// constant subspace of twists.
    pub fn new(free: [bool; 6], home: &[Real; 6]) -> Result<Self, String> {
        let angles = free[3..].iter().filter(|&&f| f).count();
        if angles == 2 {
            return Err(
                "two free angles do not give a constant subspace of twists (the axis of one \
                 turns with the other); free none, one or all three of roll, pitch, yaw"
                    .to_string(),
            );
        }
        let count = free.iter().filter(|&&f| f).count();
        if count == 0 {
            return Err("must name at least one coordinate".to_string());
        }
        let mut columns: Vec<Vec6> = Vec::with_capacity(6);
        for (k, &f) in free[..3].iter().enumerate() {
            if f {
                let mut c = Vec6::zeros();
                c[k] = 1.0;
                columns.push(c);
            }
        }
        if angles == 3 {
            for k in 3..6 {
                let mut c = Vec6::zeros();
                c[k] = 1.0;
                columns.push(c);
            }
        } else if angles == 1 {
            let [_, _, _, _, pitch, yaw] = *home;
            let axis = if free[5] {
                Vec3::z()
            } else if free[4] {
                rotation_rpy(0.0, 0.0, yaw) * Vec3::y()
            } else {
                rotation_rpy(0.0, pitch, yaw) * Vec3::x()
            };
            columns.push(Vec6::new(0.0, 0.0, 0.0, axis.x, axis.y, axis.z));
        }
        // The complement by Gram-Schmidt against the unit twists, which
        // span everything.
        for k in 0..6 {
            if columns.len() == 6 {
                break;
            }
            let mut c = Vec6::zeros();
            c[k] = 1.0;
            for b in &columns {
                c -= b * b.dot(&c);
            }
            if c.norm() > 1e-6 {
                columns.push(c.normalize());
            }
        }
        let mut fixed = [0.0; 6];
        for k in 0..6 {
            if !free[k] {
                fixed[k] = home[k];
            }
        }
        Ok(Self {
            count,
            free,
            fixed,
            basis: Mat6::from_columns(&columns),
        })
    }

    /// `n`.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Whether all six are free (`S = E_6`).
    pub fn is_full(&self) -> bool {
        self.count == 6
    }

    /// Whether pose coordinate `k` ([`COORDINATES`] order) is free.
    pub fn is_free(&self, k: usize) -> bool {
        self.free[k]
    }

    /// The free coordinates' names, in [`COORDINATES`] order.
    pub fn names(&self) -> Vec<&'static str> {
        (0..6)
            .filter(|&k| self.free[k])
            .map(|k| COORDINATES[k])
            .collect()
    }

    /// Whether column `k` of `S` turns the platform (rather than moving
    /// it): the columns of angles, which need the platform radius to
    /// compare with the others.
    pub fn is_angular(&self, k: usize) -> bool {
        let c = self.basis.column(k);
        c.fixed_rows::<3>(3).norm() > c.fixed_rows::<3>(0).norm()
    }

    /// Column `k < n` of `S`: the twist per unit rate of free coordinate k.
    pub fn column(&self, k: usize) -> Vec6 {
        self.basis.column(k).into_owned()
    }

    /// `V_r = S^T V`, padded with zeros to six entries.
    pub fn reduce(&self, twist: &Vec6) -> Vec6 {
        self.reduction() * twist
    }

    /// `S^T` padded with zero rows to 6 x 6: the map of [`Dof::reduce`].
    pub fn reduction(&self) -> Mat6 {
        let mut r = self.basis.transpose();
        for k in self.count..6 {
            r.row_mut(k).fill(0.0);
        }
        r
    }

    /// `S V_r` from the first `n` entries of `reduced`.
    pub fn expand(&self, reduced: &Vec6) -> Vec6 {
        let mut v = Vec6::zeros();
        for k in 0..self.count {
            v += self.basis.column(k) * reduced[k];
        }
        v
    }

    /// Whether a pose keeps every fixed coordinate at its home value.
    pub fn holds_pose(&self, pose: &[Real; 6]) -> bool {
        (0..6).all(|k| self.free[k] || (pose[k] - self.fixed[k]).abs() <= DOF_TOLERANCE)
    }

    /// Whether a twist (or acceleration) lies in the subspace.
    pub fn holds_twist(&self, twist: &Vec6) -> bool {
        if self.is_full() {
            return true;
        }
        let off: Real = (self.count..6)
            .map(|k| self.basis.column(k).dot(twist).powi(2))
            .sum();
        off.sqrt() <= DOF_TOLERANCE * (1.0 + twist.norm())
    }

    /// Column `k` of the complement (`n <= k < 6`): a twist the legs forbid.
    pub fn forbidden(&self, k: usize) -> Vec6 {
        self.basis.column(k).into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free(names: &[&str]) -> [bool; 6] {
        std::array::from_fn(|k| names.contains(&COORDINATES[k]))
    }

    #[test]
    fn the_basis_is_orthonormal_and_starts_with_s() {
        let home = [0.1, 0.2, 0.5, 0.3, -0.2, 0.7];
        for names in [
            &["x", "y", "z"][..],
            &["x", "y", "z", "yaw"],
            &["x", "y", "roll"],
            &["z", "pitch"],
            &["roll", "pitch", "yaw"],
        ] {
            let dof = Dof::new(free(names), &home).expect("constant subspace");
            assert_eq!(dof.count(), names.len());
            assert!((dof.basis.transpose() * dof.basis - Mat6::identity()).amax() < 1e-14);
            let v = Vec6::new(0.3, -1.0, 2.0, 0.5, 0.25, -4.0);
            let inside = dof.expand(&dof.reduce(&v));
            assert!(dof.holds_twist(&inside));
            assert!((dof.reduce(&inside) - dof.reduce(&v)).amax() < 1e-14);
        }
    }

    #[test]
    fn a_single_angle_turns_about_its_own_axis_at_home() {
        // Pitch with yaw fixed at 0.7: the angular velocity of
        // R = Rz(0.7) Ry(p) Rx(0.3) as p moves is along Rz(0.7) y.
        let home = [0.0, 0.0, 0.5, 0.3, -0.2, 0.7];
        let dof = Dof::new(free(&["pitch"]), &home).expect("constant subspace");
        let h = 1e-6;
        let r = |p: Real| rotation_rpy(0.3, p, 0.7);
        let rdot = (r(-0.2 + h) - r(-0.2 - h)) / (2.0 * h);
        let w = rdot * r(-0.2).transpose();
        let omega = Vec6::new(0.0, 0.0, 0.0, w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert!((omega - dof.column(0)).amax() < 1e-9);
    }

    #[test]
    fn two_free_angles_and_no_coordinate_are_refused() {
        let home = [0.0; 6];
        assert!(Dof::new(free(&["x", "roll", "yaw"]), &home).is_err());
        assert!(Dof::new(free(&[]), &home).is_err());
    }

    #[test]
    fn fixed_coordinates_and_forbidden_twists_are_detected() {
        let home = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0];
        let dof = Dof::new(free(&["x", "y", "z"]), &home).expect("translations");
        assert!(dof.holds_pose(&[0.1, -0.2, 0.6, 0.0, 0.0, 0.0]));
        assert!(!dof.holds_pose(&[0.1, -0.2, 0.6, 1e-6, 0.0, 0.0]));
        assert!(dof.holds_twist(&Vec6::new(1.0, 2.0, 3.0, 0.0, 0.0, 0.0)));
        assert!(!dof.holds_twist(&Vec6::new(1.0, 2.0, 3.0, 0.0, 1e-6, 0.0)));
    }
}
