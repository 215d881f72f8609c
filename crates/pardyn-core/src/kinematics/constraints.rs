//! The legs' constraints on a platform with fewer than six degrees of
//! freedom: what keeps it in the subspace `V_p = S V_r` of eq. (3-5).
//!
//! A leg ending in a U-joint at `B_i` lets the platform take the twists
//! `v_B` arbitrary (its three joints to `B_i`), `w = W_i v_B + alpha s2_i +
//! beta a_i`: the rod turns with `W_i = sum_{revolute j} z_j J_i^{-1}(j, :)`
//! and the cross about the rod's `s2_i` and the platform's `a_i = R axis`.
//! The one wrench reciprocal to all of them (Joshi and Tsai 2002, a leg's
//! constraint wrench) is the couple `c_i = s2_i x a_i` with the force
//! `f_i = -W_i^T c_i` at `B_i`. The platform stays in the subspace when
//! every constraint wrench does no work on it (`zeta_i^T S = 0`: the legs
//! allow the declared motion) and together they span every twist outside
//! it (the legs forbid the rest).

use std::path::Path;

use super::{place_legs, LegGeometry, RobotGeometry, JACOBIAN_CONDITION_LIMIT};
use crate::math::{invert6, Mat3, Mat6, Real, Vec3, Vec6, LEGS};
use crate::model::{JointType, Leg, ModelError, PlatformJoint, Robot, DOF_TOLERANCE};
use crate::state::{State, Status};

/// The leg frame's x axis `s2_i` at the geometry `g` (base frame): the
/// axis of the chain's last revolute joint, the U-joint's second, which a
/// U-joint at the platform's cross also turns about in the leg. Zero for a
/// chain without revolute joints, which no leg kind has.
pub fn cross_axis(leg: &Leg, g: &LegGeometry) -> Vec3 {
    leg.chain
        .joints
        .iter()
        .rposition(|joint| joint.kind == JointType::Revolute)
        .map_or_else(Vec3::zeros, |j| g.o_axis[j])
}

/// Leg `i`'s constraint wrench `[f; n]` about the platform origin (base
/// axes, linear first), unit couple, or `None` for a ball joint; `Err`
/// where its U-joint cannot be assembled (its axes not perpendicular).
pub(crate) fn constraint_wrench(
    robot: &Robot,
    g: &RobotGeometry,
    i: usize,
) -> Result<Option<Vec6>, Status> {
    let leg = &robot.legs[i];
    let PlatformJoint::Universal { axis } = leg.platform_joint else {
        return Ok(None);
    };
    let lg = &g.legs[i];
    let s2 = cross_axis(leg, lg);
    let mut w = Mat3::zeros();
    for (j, joint) in leg.chain.joints.iter().enumerate() {
        if joint.kind == JointType::Revolute {
            w += lg.o_axis[j] * lg.jacobian_inv.row(j);
        }
    }
    let a = g.rotation * axis;
    if s2.dot(&a).abs() > DOF_TOLERANCE {
        return Err(Status::Unreachable);
    }
    let c = s2.cross(&a);
    let f = -(w.transpose() * c);
    let n = c + g.arm[i].cross(&f);
    Ok(Some(Vec6::new(f.x, f.y, f.z, n.x, n.y, n.z)))
}

/// Whether the legs hold the platform in its subspace at the geometry `g`:
/// `unreachable` if a leg's U-joint cannot be assembled or its constraint
/// works against an allowed twist (the pose or the subspace is not the
/// legs'), `singular_jacobian` if the constraints no longer forbid every
/// other twist (a constraint singularity).
pub(crate) fn check(robot: &Robot, g: &RobotGeometry) -> Result<(), Status> {
    let dof = &robot.dof;
    let n = dof.count();
    let rho = robot.platform_radius;
    let mut forbidden = [[0.0; 6]; LEGS];
    let mut count = 0;
    for i in 0..robot.legs.len() {
        let Some(zeta) = constraint_wrench(robot, g, i)? else {
            continue;
        };
        if first_blocked(robot, &zeta).is_some() {
            return Err(Status::Unreachable);
        }
        let size = wrench_size(&zeta, rho);
        let mut row = [0.0; 6];
        for (k, slot) in row.iter_mut().enumerate().skip(n) {
            *slot = zeta.dot(&dof.forbidden(k)) / (size * twist_size(robot, k));
        }
        forbidden[count] = row;
        count += 1;
    }
    // The constraints span the forbidden twists when their Gram matrix
    // G = C C^T (over the 6 - n forbidden coordinates) is well conditioned:
    // its condition number is that of C squared.
    let mut gram = Mat6::identity();
    for r in n..6 {
        for c in n..6 {
            gram[(r, c)] = forbidden[..count].iter().map(|z| z[r] * z[c]).sum();
        }
    }
    let Some(inverse) = invert6(&gram) else {
        return Err(Status::SingularJacobian);
    };
    let norm = |m: &Mat6| {
        (n..6)
            .map(|c| (n..6).map(|r| m[(r, c)].abs()).sum::<Real>())
            .fold(0.0, Real::max)
    };
    let condition = (norm(&gram) * norm(&inverse)).sqrt();
    if condition.is_nan() || condition > JACOBIAN_CONDITION_LIMIT {
        return Err(Status::SingularJacobian);
    }
    Ok(())
}

/// Unit-free sizes: a wrench with its moment per platform radius, a basis
/// twist (a pure translation or rotation) with its angular velocity times
/// it; their pairing is the same power.
fn wrench_size(zeta: &Vec6, rho: Real) -> Real {
    Vec6::new(
        zeta[0],
        zeta[1],
        zeta[2],
        zeta[3] / rho,
        zeta[4] / rho,
        zeta[5] / rho,
    )
    .norm()
}

fn twist_size(robot: &Robot, k: usize) -> Real {
    if robot.dof.is_angular(k) {
        robot.platform_radius
    } else {
        1.0
    }
}

/// The first free coordinate whose twist the constraint wrench `zeta`
/// works against (unit-free, beyond `DOF_TOLERANCE`).
fn first_blocked(robot: &Robot, zeta: &Vec6) -> Option<usize> {
    let size = wrench_size(zeta, robot.platform_radius);
    (0..robot.dof.count()).find(|&k| {
        zeta.dot(&robot.dof.column(k)).abs() > DOF_TOLERANCE * size * twist_size(robot, k)
    })
}

/// A robot file's degrees of freedom checked at `home`: the legs must
/// allow every free coordinate and forbid every other, or the error names
/// the field and says which leg or direction is wrong.
pub fn validate_degrees_of_freedom(robot: &Robot, path: &Path) -> Result<(), ModelError> {
    let dof = &robot.dof;
    if dof.is_full() {
        return Ok(());
    }
    let error = |field: String, problem: String| ModelError::Field {
        path: path.to_path_buf(),
        field,
        problem,
    };
    let home = robot.home.unwrap_or_default();
    let state = State::at_rest(
        Vec3::new(home[0], home[1], home[2]),
        Vec3::new(home[3], home[4], home[5]),
    );
    let mut g = RobotGeometry::default();
    let mut q = [Real::NAN; LEGS];
    // The strokes do not matter to the constraints.
    let (status, _) = place_legs(robot, &state, &mut g, &mut q);
    if status != Status::Ok {
        return Err(error(
            "home".to_string(),
            format!(
                "the legs' joints cannot be solved at home ({status}), so the degrees of \
                 freedom cannot be checked there; give a home pose the legs reach"
            ),
        ));
    }
    let names = dof.names();
    for i in 0..robot.legs.len() {
        let field = format!("legs[{}].platform_axis", i + 1);
        let zeta = match constraint_wrench(robot, &g, i) {
            Ok(Some(z)) => z,
            Ok(None) => continue,
            Err(_) => {
                return Err(error(
                    field,
                    "at home this axis is not perpendicular to the leg frame's x axis s2 (the \
                     cross's other axis), so the U-joint cannot be assembled"
                        .to_string(),
                ))
            }
        };
        if let Some(k) = first_blocked(robot, &zeta) {
            return Err(error(
                field,
                format!(
                    "this U-joint does not let the platform move along `{}` (one of `dof`) at \
                     home: its axes must leave that motion free",
                    names[k]
                ),
            ));
        }
    }
    match check(robot, &g) {
        Err(Status::SingularJacobian) => Err(error(
            "dof".to_string(),
            format!(
                "the legs do not hold the platform in dof = {names:?} at home: their \
                 platform joints leave other motions free (give more legs a U-joint at \
                 the platform, or axes that forbid the other motions)"
            ),
        )),
        _ => Ok(()),
    }
}
