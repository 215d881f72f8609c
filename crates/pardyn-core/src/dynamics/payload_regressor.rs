//! The payload's share of the efforts, linear in its inertial parameters.
//!
//! Eq. (6)'s wrench `F_p` is linear in the carried body's ten inertial
//! parameters about the platform origin, platform axes,
//! `pi = [M, MX, MY, MZ, XX, XY, XZ, YY, YZ, ZZ]` (mass, first moments
//! `MS`, inertia `I` about the origin): `F_p = Y(X, V, dV) pi`. A payload
//! adds its parameters to the platform's, so its efforts are
//! `tau = tau_0 + J_p^T Y pi_payload`, with `tau_0` the efforts without
//! payload (eq. 16). Payload variants of one motion therefore share
//! `tau_0` and the 6x10 regressor `J_p^T Y`; each costs one 6x10 product.

use nalgebra::SMatrix;

use crate::math::{Mat3, Real, Vec3};
use crate::model::{LinkInertia, RigidBody};
use crate::state::State;

/// A 6x10 regressor.
pub type Regressor = SMatrix<Real, 6, 10>;

/// `pi` of a payload (zero for none), about the platform origin.
pub fn inertial_parameters(payload: Option<&RigidBody>) -> [Real; 10] {
    let Some(p) = payload else {
        return [0.0; 10];
    };
    let l = LinkInertia::from_body(p.mass, p.com, &Mat3::identity(), &p.inertia);
    let (ms, i) = (l.first_moment, l.inertia);
    [
        l.mass,
        ms.x,
        ms.y,
        ms.z,
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 2)],
    ]
}

/// `L(v)` with `I v = L(v) [XX, XY, XZ, YY, YZ, ZZ]` for a symmetric `I`.
fn inertia_action(v: &Vec3) -> SMatrix<Real, 3, 6> {
    SMatrix::<Real, 3, 6>::new(
        v.x, v.y, v.z, 0.0, 0.0, 0.0, //
        0.0, v.x, 0.0, v.y, v.z, 0.0, //
        0.0, 0.0, v.x, 0.0, v.y, v.z,
    )
}

/// `Y` of `F_p = Y pi` at the motion of `state` (base axes; force, then
/// moment about the platform origin). From eq. (6) with `MS = R ms`,
/// `I = R I_p R^T`: the force `M (a - g) + (dw^ + w^ w^) R ms`, the moment
/// `-(a - g)^ R ms + R (L(R^T dw) + (R^T w)^ L(R^T w)) I_p`.
pub fn wrench_regressor(rotation: &Mat3, state: &State, gravity: &Vec3) -> Regressor {
    let (w, dw) = (&state.angular_velocity, &state.angular_acceleration);
    let a = state.acceleration - gravity;
    let mut y = Regressor::zeros();
    y.fixed_view_mut::<3, 1>(0, 0).copy_from(&a);
    let w_hat = w.cross_matrix();
    y.fixed_view_mut::<3, 3>(0, 1)
        .copy_from(&((dw.cross_matrix() + w_hat * w_hat) * rotation));
    y.fixed_view_mut::<3, 3>(3, 1)
        .copy_from(&(-a.cross_matrix() * rotation));
    let (u, wp) = (rotation.transpose() * dw, rotation.transpose() * w);
    y.fixed_view_mut::<3, 6>(3, 4)
        .copy_from(&(rotation * (inertia_action(&u) + wp.cross_matrix() * inertia_action(&wp))));
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::platform_wrench;
    use crate::model::CarriedBody;
    use nalgebra::SVector;

    /// `Y pi` equals eq. (6) evaluated directly on the same body.
    #[test]
    fn regressor_times_parameters_is_the_platform_wrench() {
        let body = RigidBody {
            mass: 3.2,
            com: Vec3::new(0.04, -0.03, 0.2),
            inertia: Mat3::new(0.05, 0.002, -0.001, 0.002, 0.04, 0.003, -0.001, 0.003, 0.03),
        };
        let link = LinkInertia::from_body(body.mass, body.com, &Mat3::identity(), &body.inertia);
        let carried = CarriedBody {
            mass: link.mass,
            first_moment: link.first_moment,
            inertia: link.inertia,
        };
        let state = State {
            position: Vec3::new(0.1, -0.2, 0.5),
            orientation: Vec3::new(0.3, -0.2, 0.6),
            velocity: Vec3::new(0.2, 0.1, -0.3),
            angular_velocity: Vec3::new(1.5, -0.7, 2.0),
            acceleration: Vec3::new(2.0, -1.0, 3.0),
            angular_acceleration: Vec3::new(-4.0, 2.5, 1.0),
        };
        let g = Vec3::new(0.0, 0.0, -9.81);
        let r = state.rotation();
        let pi = SVector::<Real, 10>::from(inertial_parameters(Some(&body)));
        let via_regressor = wrench_regressor(&r, &state, &g) * pi;
        let direct = platform_wrench(&carried, &r, &state, &g);
        assert!(
            (via_regressor - direct).norm() <= 1e-14 * direct.norm(),
            "{via_regressor} vs {direct}"
        );
        assert_eq!(inertial_parameters(None), [0.0; 10]);
    }
}
