//! Closed-form geometry of a UPS leg: no MDH frames, no trigonometry.
//! The same quantities as the chain path (`leg`), which a test holds equal.

use super::leg::{LegGeometry, LEG_JACOBIAN_THRESHOLD, UJOINT_THRESHOLD};
use crate::math::{Mat3, Real, Vec3};
use crate::state::Status;

/// Fills `g` for a UPS leg with U-joint centre `base` and unit first axis
/// `s1` reaching the S-joint centre `b_o`: `q = |B - A|`, `u = L / q`,
/// `s2 = normalize(s1 x u)`, `J_i = [s1 x L, s2 x L, u]` (eq. 13, joints
/// at `A`) and its inverse from the reciprocal basis
/// `J_i^{-1}` rows `= (c_{j+1} x c_{j+2}) / det J_i`. On failure returns
/// the reason with `q` where known.
pub fn ups_geometry(
    base: &Vec3,
    s1: &Vec3,
    b_o: &Vec3,
    g: &mut LegGeometry,
) -> Result<(), (Status, Real)> {
    let l = b_o - base;
    let q = l.norm();
    let u = l * (1.0 / q);
    let c = s1.cross(&u);
    let n = c.norm();
    if n < UJOINT_THRESHOLD {
        return Err((Status::SingularUjoint, q));
    }
    let s2 = c * (1.0 / n);
    let columns = [s1.cross(&l), s2.cross(&l), u];
    let det = columns[0].dot(&columns[1].cross(&columns[2]));
    // |det| <= threshold * |c0| |c1| |u|, squared to spare two roots.
    let scale_sq = columns[0].norm_squared() * columns[1].norm_squared();
    if det.is_nan() || det * det <= LEG_JACOBIAN_THRESHOLD * LEG_JACOBIAN_THRESHOLD * scale_sq {
        return Err((Status::SingularLeg, q));
    }
    g.q = q;
    g.closed = true;
    g.axes = [*s1, s2, u];
    let inv_det = 1.0 / det;
    g.jacobian = Mat3::from_columns(&columns);
    g.jacobian_inv = Mat3::from_rows(&[
        (columns[1].cross(&columns[2]) * inv_det).transpose(),
        (columns[2].cross(&columns[0]) * inv_det).transpose(),
        (columns[0].cross(&columns[1]) * inv_det).transpose(),
    ]);
    Ok(())
}
