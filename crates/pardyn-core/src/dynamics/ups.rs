//! Closed-form dynamics of a UPS leg, in the base frame: the same `H_i` as
//! the recursive Newton-Euler algorithm on its MDH chain (`leg`), without
//! frames, recursion or trigonometry. A test holds the two equal.
//!
//! The leg turns with its U-joint, `w = th1' s1 + th2' s2`, so `w` has no
//! component along `n = s1 x s2`. From `B = A + q u`:
//! - `qd = u . v_B`; `w x u = (v_B - qd u) / q`, so
//!   `w = u x (w x u) + lambda u` with `lambda` such that `w . n = 0`;
//! - `qdd = u . a_B + q |w x u|^2`;
//! - `dw x u = (a_B - qdd u - 2 qd (w x u)) / q - w x (w x u)`, and
//!   `dw = u x (dw x u) + mu u` with `mu` from `d/dt (w . n) = 0`, where
//!   `dn/dt = -(w . s1) s2` (s1 is fixed, s2 turns with the cross).
//!
//! Newton-Euler per body (cylinder at `A + c u`, rod at `B - r u`) gives
//! the inertial wrenches; the U-joint efforts are their moment about `A`
//! along `s1` and `s2`, the actuator's the rod's force along `u`.

use super::leg::LegContribution;
use crate::kinematics::LegGeometry;
use crate::math::{Mat3, Vec3, Vec6};
use crate::model::LegBody;

/// Leg i's contribution (see [`LegContribution`]) for a UPS leg whose
/// closed-form geometry is `g`, at S-joint velocity `v_b` and acceleration
/// `a_b`, with arm `R b_i`.
pub fn ups_leg_contribution(
    cylinder: &LegBody,
    rod: &LegBody,
    g: &LegGeometry,
    arm: &Vec3,
    v_b: &Vec3,
    a_b: &Vec3,
    gravity: &Vec3,
) -> LegContribution {
    let [s1, s2, u] = g.axes;
    let q = g.q;
    let n = s1.cross(&s2);
    let inv_un = 1.0 / u.dot(&n);
    let inv_q = 1.0 / q;
    let qd = u.dot(v_b);
    let w_x_u = (v_b - u * qd) * inv_q;
    let w_perp = u.cross(&w_x_u);
    let w = w_perp - u * (w_perp.dot(&n) * inv_un);
    let qdd = u.dot(a_b) + q * w_x_u.norm_squared();
    let centripetal = w.cross(&w_x_u);
    let dw_x_u = (a_b - u * qdd - w_x_u * (2.0 * qd)) * inv_q - centripetal;
    let dw_perp = u.cross(&dw_x_u);
    let dw = dw_perp + u * ((w.dot(&s1) * w.dot(&s2) - dw_perp.dot(&n)) * inv_un);
    // Acceleration of a point at distance d from A along the leg, less
    // the sliding terms of the rod.
    let turning = dw_x_u + centripetal;
    // Cylinder and rod share the leg frame, so their rotational terms add
    // up through one inertia: `R (I_c + I_r) R^T`, applied as R I R^T v.
    let rotation = Mat3::from_columns(&[s2, u.cross(&s2), u]);
    let inertia = cylinder.inertia + rod.inertia;
    let w_leg = rotation.tr_mul(&w);
    let spin = rotation * (inertia * rotation.tr_mul(&dw) + w_leg.cross(&(inertia * w_leg)));
    let cylinder_force = (turning * cylinder.com - gravity) * cylinder.mass;
    let d_rod = q - rod.com;
    let rod_force = (turning * d_rod + u * qdd + w_x_u * (2.0 * qd) - gravity) * rod.mass;
    let moment_a = u.cross(&(cylinder_force * cylinder.com + rod_force * d_rod)) + spin;
    let h = [s1.dot(&moment_a), s2.dot(&moment_a)];
    let force = g.jacobian_inv.row(0).transpose() * h[0] + g.jacobian_inv.row(1).transpose() * h[1];
    let moment = arm.cross(&force);
    LegContribution {
        actuated_effort: u.dot(&rod_force),
        actuated_rate: qd,
        platform_wrench: Vec6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z),
    }
}
