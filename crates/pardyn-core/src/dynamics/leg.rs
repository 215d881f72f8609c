//! The leg subsystem: the inverse dynamic model `H_i` of one leg alone
//! (free at the S-joint) by Khalil's recursive Newton-Euler algorithm in
//! MDH link frames (Khalil & Dombre 2002, eq. 9.89-9.97).

use crate::kinematics::{acceleration_recursion, LegGeometry, LegMotion};
use crate::math::{Real, Vec3, Vec6};
use crate::model::{Chain, JointType};

/// `H_i(q_i, qd_i, qdd_i)`: the joint efforts that give leg i alone its
/// joint motion under `gravity` (base frame), nothing acting at its end.
///
/// Forward: link velocities and accelerations with the base accelerating at
/// `-g` (gravity folded in). Backward, per link j:
/// `F_j = M_j dV_j + dw_j x MS_j + w_j x (w_j x MS_j)`,
/// `N_j = J_j dw_j + w_j x (J_j w_j) + MS_j x dV_j`,
/// `f_j = F_j + R_{j,j+1} f_{j+1}`,
/// `n_j = N_j + R_{j,j+1} n_{j+1} + P_{j,j+1} x R_{j,j+1} f_{j+1}`,
/// and the effort is `f_j . z_j` (prismatic) or `n_j . z_j` (revolute).
pub fn leg_inverse_dynamics(
    chain: &Chain,
    geometry: &LegGeometry,
    motion: &LegMotion,
    gravity: &Vec3,
) -> [Real; 3] {
    let gravity_0 = chain.rotation.transpose() * gravity;
    let k = acceleration_recursion(chain, geometry, &motion.bias, &motion.qdd, &(-gravity_0));
    let mut effort = [0.0; 3];
    let (mut f, mut n) = (Vec3::zeros(), Vec3::zeros());
    for j in (0..3).rev() {
        let link = &chain.links[j];
        let (w, dw, dv) = (
            &k.angular_velocity[j],
            &k.angular_acceleration[j],
            &k.linear_acceleration[j],
        );
        // The U-joint cross is massless: it only passes its child's wrench on.
        let (force, moment) = if link.mass == 0.0 {
            (Vec3::zeros(), Vec3::zeros())
        } else {
            let ms = &link.first_moment;
            (
                dv * link.mass + dw.cross(ms) + w.cross(&w.cross(ms)),
                link.inertia * dw + w.cross(&(link.inertia * w)) + ms.cross(dv),
            )
        };
        if j < 2 {
            let rot = &geometry.rotation[j + 1];
            let f_next = rot * f;
            n = moment + rot * n + geometry.offset[j + 1].cross(&f_next);
            f = force + f_next;
        } else {
            f = force;
            n = moment;
        }
        effort[j] = match chain.joints[j].kind {
            JointType::Prismatic => f.z,
            JointType::Revolute => n.z,
        };
    }
    effort
}

/// What one leg contributes to eq. (16): its actuated joint's own effort
/// `H_i^a`, its actuated joint rate, and the wrench on the platform (about
/// its origin) of its passive joints' efforts,
/// `J_vi^T J_i^{-T}(:, p_i) H_i^p`. Legs are independent of each other
/// (the paper's m processors).
#[derive(Clone, Copy, Debug, Default)]
pub struct LegContribution {
    /// `H_i^a`.
    pub actuated_effort: Real,
    /// `qd_a,i`.
    pub actuated_rate: Real,
    /// `J_vi^T J_i^{-T}(:, p_i) H_i^p`.
    pub platform_wrench: Vec6,
}
