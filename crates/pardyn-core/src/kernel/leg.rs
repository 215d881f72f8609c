//! What a leg reads of the platform's motion and what it gives back to the
//! projection (eq. 16, 26): the interface between the robot's part of the
//! kernel (`ups`) and each leg kind's closed form (`ups`, `rod_leg`).

use super::vec3::{Rot, V3};

/// The platform's pose and motion, as every leg reads them.
#[derive(Clone, Copy)]
pub struct PlatformMotion<'a, L> {
    pub r: &'a Rot<L>,
    pub p: V3<L>,
    pub v: V3<L>,
    pub w: V3<L>,
    /// `a - g`.
    pub a_g: V3<L>,
    /// `x -> dw x x + w x (w x x)`: the acceleration, beyond the origin's,
    /// of a point of the platform at `x` from it.
    pub turning: Rot<L>,
    pub gravity: V3<L>,
}

/// What a leg gives beyond its efforts on the platform and its row of
/// `J_r^{-1}`.
#[derive(Clone, Copy)]
pub struct LegResult<L> {
    pub q: L,
    pub qd: L,
    /// The actuated row of `H^a` (eq. 16): the effort the leg's own
    /// bodies need of the actuator.
    pub h_actuated: L,
    /// An upper bound on every entry of its row of `J_r^{-1}`, `[L_i, R
    /// b_i x L_i]` (eq. 26, returned beside this), scaled as the condition
    /// number scales it (angular entries over `rho`): `|L_i| max(1, |b_i|
    /// / rho)`.
    pub row_bound: L,
}
