//! Efforts over a whole set of platform accelerations, exactly.
//!
//! `Gamma = A dV + h` is affine in the acceleration (see `direct`). Over
//! every translational acceleration `a` with `|a| <= L` and every angular
//! acceleration `dw` with `|dw| <= Lambda`, actuator i's effort ranges over
//! `h_i +- (L |A_i,lin| + Lambda |A_i,ang|)`, where `A_i,lin` and `A_i,ang`
//! are the translational and angular halves of row i of `A`: by
//! Cauchy-Schwarz the extremes are reached at `a = +-L A_i,lin / |A_i,lin|`
//! (and likewise for `dw`). No direction is sampled.

use crate::math::{Mat6, Real, Vec6, LEGS};

/// Lowest and highest effort of each actuator of `Gamma = A dV + h` over
/// all accelerations of magnitude up to `linear` (m/s^2) and `angular`
/// (rad/s^2).
pub fn efforts_over_accelerations(
    inertia: &Mat6,
    bias: &Vec6,
    linear: Real,
    angular: Real,
) -> ([Real; LEGS], [Real; LEGS]) {
    let mut lo = [0.0; LEGS];
    let mut hi = [0.0; LEGS];
    for i in 0..LEGS {
        let row = inertia.row(i);
        let radius = linear * row.columns(0, 3).norm() + angular * row.columns(3, 3).norm();
        lo[i] = bias[i] - radius;
        hi[i] = bias[i] + radius;
    }
    (lo, hi)
}
