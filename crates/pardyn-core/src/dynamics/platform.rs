//! The platform subsystem: Newton-Euler in Cartesian space.

use crate::math::{Mat3, Vec3, Vec6};
use crate::model::{CarriedBody, ExternalWrench};
use crate::state::State;

/// `F_p` of eq. (6): the wrench (force; moment about the platform origin,
/// base axes) that the legs must apply to the carried body (platform plus
/// payload) to give it the motion of `state` under `gravity`:
///
/// `F_p = I_s [dv_p - g; dw_p] + [w x (w x MS_p); w x (I_p w)]`, with
/// `I_s = [[M_p E_3, -skew(MS_p)], [skew(MS_p), I_p]]` (eq. 9), `MS_p` and
/// `I_p` turned into base axes by `rotation`.
pub fn platform_wrench(body: &CarriedBody, rotation: &Mat3, state: &State, gravity: &Vec3) -> Vec6 {
    let ms = rotation * body.first_moment;
    let inertia = rotation * body.inertia * rotation.transpose();
    let (w, dw) = (&state.angular_velocity, &state.angular_acceleration);
    let a = state.acceleration - gravity;
    let force = a * body.mass + dw.cross(&ms) + w.cross(&w.cross(&ms));
    let moment = ms.cross(&a) + inertia * dw + w.cross(&(inertia * w));
    Vec6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
}

/// The external wrench on the platform, reduced to the platform origin:
/// `[f; (R at) x f + m]`.
pub fn external_wrench(wrench: &ExternalWrench, rotation: &Mat3) -> Vec6 {
    let moment = (rotation * wrench.at).cross(&wrench.force) + wrench.moment;
    let f = wrench.force;
    Vec6::new(f.x, f.y, f.z, moment.x, moment.y, moment.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The wrench about the origin equals the Newton-Euler wrench about the
    /// centre of mass, moved: an independent check of eq. (6)'s coupling
    /// terms.
    #[test]
    fn platform_wrench_equals_newton_euler_about_the_centre_of_mass() {
        let com = Vec3::new(0.03, -0.02, 0.05);
        let i_com = Mat3::new(
            0.02, 0.001, -0.002, 0.001, 0.03, 0.0005, -0.002, 0.0005, 0.04,
        );
        let mass = 1.7;
        let body = CarriedBody {
            mass,
            first_moment: com * mass,
            inertia: i_com + (Mat3::identity() * com.norm_squared() - com * com.transpose()) * mass,
        };
        let state = State {
            position: Vec3::new(0.1, 0.2, 0.5),
            orientation: Vec3::new(0.2, -0.3, 0.4),
            velocity: Vec3::new(0.3, -0.1, 0.2),
            angular_velocity: Vec3::new(1.0, -2.0, 0.5),
            acceleration: Vec3::new(-1.0, 0.5, 2.0),
            angular_acceleration: Vec3::new(3.0, 1.0, -2.0),
        };
        let g = Vec3::new(0.0, 0.0, -9.81);
        let r = state.rotation();
        let f = platform_wrench(&body, &r, &state, &g);
        let c = r * com;
        let (w, dw) = (state.angular_velocity, state.angular_acceleration);
        let a_com = state.acceleration + dw.cross(&c) + w.cross(&w.cross(&c));
        let force = (a_com - g) * mass;
        let i_o = r * i_com * r.transpose();
        let moment = c.cross(&force) + i_o * dw + w.cross(&(i_o * w));
        let expected = Vec6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        assert!((f - expected).norm() < 1e-13 * expected.norm());
    }
}
