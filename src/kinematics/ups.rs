//! Closed-form geometry of a UPS leg: no MDH frames, no trigonometry.
//! The same quantities as the chain path (`leg`), which a test holds equal.

use super::leg::{LegGeometry, LEG_JACOBIAN_THRESHOLD, UJOINT_THRESHOLD};
use crate::math::{Real, Vec3};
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
    let u = l / q;
    let c = s1.cross(&u);
    let n = c.norm();
    if n < UJOINT_THRESHOLD {
        return Err((Status::SingularUjoint, q));
    }
    let s2 = c / n;
    let columns = [s1.cross(&l), s2.cross(&l), u];
    let det = columns[0].dot(&columns[1].cross(&columns[2]));
    let scale = columns[0].norm() * columns[1].norm();
    if det.is_nan() || det.abs() <= LEG_JACOBIAN_THRESHOLD * scale {
        return Err((Status::SingularLeg, q));
    }
    g.q = q;
    g.closed = true;
    g.axes = [*s1, s2, u];
    for (j, column) in columns.iter().enumerate() {
        g.jacobian.set_column(j, column);
        let row = columns[(j + 1) % 3].cross(&columns[(j + 2) % 3]) / det;
        g.jacobian_inv.set_row(j, &row.transpose());
    }
    Ok(())
}
