//! Inverse geometric and kinematic models of one leg: from the S-joint
//! centre `B_i` to the leg's joint variables (closed form per kind), its MDH
//! frames, its Jacobian `J_i` of eq. (13) and the joint rates and
//! accelerations that a given motion of `B_i` implies.

use crate::math::{Mat3, Real, Vec3};
use crate::model::{Chain, Joint, JointType, Leg, LegKind};
use crate::state::Status;

/// A leg whose direction is closer than this (sine of the angle) to its
/// U-joint's first axis is at a U-joint singularity.
pub const UJOINT_THRESHOLD: Real = 1e-6;

/// A leg Jacobian whose `|det J_i|` is below this times the product of its
/// column norms (a unit-free measure, 1 for orthogonal columns) is singular.
pub const LEG_JACOBIAN_THRESHOLD: Real = 1e-9;

/// The leg's three joint positions in MDH form: `cos/sin theta_j` and
/// `r_j`, with the joint variable in whichever of them the joint moves.
#[derive(Clone, Copy, Debug)]
pub struct JointPositions {
    /// `cos(theta_j)`.
    pub cos_theta: [Real; 3],
    /// `sin(theta_j)`.
    pub sin_theta: [Real; 3],
    /// `r_j`, m.
    pub r: [Real; 3],
}

/// Everything about a leg's geometry at one pose.
#[derive(Clone, Copy, Debug)]
pub struct LegGeometry {
    /// The actuated joint variable `q_i` (m or rad).
    pub q: Real,
    /// `R_{j-1,j}`: frame j's axes in frame j-1.
    pub rotation: [Mat3; 3],
    /// `P_{j-1,j}`: frame j's origin in frame j-1, m.
    pub offset: [Vec3; 3],
    /// Joint axis `z_j` in the base frame.
    pub o_axis: [Vec3; 3],
    /// Orientation of frame 3 (the last link) in the base frame.
    pub o_end_rotation: Mat3,
    /// Origin of frame j in the base frame, m.
    pub o_origin: [Vec3; 3],
    /// `J_i` of eq. (13): `v_Bi = J_i qd_i`, base frame (columns per joint).
    pub jacobian: Mat3,
    /// `J_i^{-1}`; its actuated row is the `L_i` of eq. (24).
    pub jacobian_inv: Mat3,
}

/// Joint rates and accelerations of a leg, eq. (12)'s `qd_i` and its
/// derivative.
#[derive(Clone, Copy, Debug)]
pub struct LegMotion {
    /// `qd_i`.
    pub qd: [Real; 3],
    /// `qdd_i`.
    pub qdd: [Real; 3],
    /// Link velocities and bias accelerations from `qd_i` alone.
    pub bias: LinkMotion,
}

/// Solves the kind's inverse geometric model for the S-joint centre
/// `b_o` (base frame). Returns the actuated variable alongside the joint
/// positions, or why there are none with the actuated variable where it
/// is known (a U-joint singularity still has one; NaN if unreachable).
pub fn inverse_geometry(leg: &Leg, b_o: &Vec3) -> Result<(Real, JointPositions), (Status, Real)> {
    let chain = &leg.chain;
    let x0 = chain.rotation.column(0).into_owned();
    let y0 = chain.rotation.column(1).into_owned();
    let mut jp = JointPositions {
        cos_theta: [1.0; 3],
        sin_theta: [0.0; 3],
        r: [0.0; 3],
    };
    for (j, joint) in chain.joints.iter().enumerate() {
        jp.r[j] = joint.r;
        if joint.kind == JointType::Prismatic {
            jp.cos_theta[j] = joint.cos_theta;
            jp.sin_theta[j] = joint.sin_theta;
        }
    }
    // cos/sin of the rotation about `axis` taking unit `from` to unit `to`
    // (both perpendicular to `axis`).
    let angle = |from: &Vec3, to: &Vec3, axis: &Vec3| (from.dot(to), from.cross(to).dot(axis));
    let second_axis = |s1: &Vec3, z: &Vec3, q: Real| {
        let c = s1.cross(z);
        let n = c.norm();
        if n < UJOINT_THRESHOLD {
            Err((Status::SingularUjoint, q))
        } else {
            Ok(c / n)
        }
    };
    match leg.kind {
        LegKind::Ups { base, u_axis, .. } => {
            let l = b_o - base;
            let q = l.norm();
            let u = l / q;
            let s2 = second_axis(&u_axis, &u, q)?;
            let x1 = s2.cross(&u_axis);
            let x2 = u.cross(&s2);
            (jp.cos_theta[0], jp.sin_theta[0]) = (x0.dot(&x1), y0.dot(&x1));
            (jp.cos_theta[1], jp.sin_theta[1]) = angle(&x1, &x2, &s2);
            jp.r[2] = q;
            Ok((q, jp))
        }
        LegKind::Rus {
            base,
            axis,
            u_axis,
            crank_length: r,
            rod_length: l,
            branch,
            ..
        } => {
            let d = b_o - base;
            let (p, q) = (d.dot(&x0), d.dot(&y0));
            let k = (d.norm_squared() + r * r - l * l) / (2.0 * r);
            let rho = p.hypot(q);
            if k.is_nan() || k.abs() > rho || rho == 0.0 {
                return Err((Status::Unreachable, Real::NAN));
            }
            let mut theta = q.atan2(p) + branch * (k / rho).acos();
            if theta > std::f64::consts::PI {
                theta -= std::f64::consts::TAU;
            } else if theta <= -std::f64::consts::PI {
                theta += std::f64::consts::TAU;
            }
            let (s, c) = theta.sin_cos();
            let crank = x0 * c + y0 * s;
            // Crank-frame vectors in the base frame: frame 1 is
            // (crank, axis x crank, axis) at this angle.
            let across = y0 * c - x0 * s;
            let in_crank = |v: &Vec3| crank * v.x + across * v.y + axis * v.z;
            let s1 = in_crank(&u_axis);
            // Joint 2's angle is measured from its frame F_2's x axis.
            let x_f2 = in_crank(&chain.joints[1].fixed_rotation.column(0).into_owned());
            let rod = b_o - (base + crank * r);
            let w = rod / rod.norm();
            let s2 = second_axis(&s1, &w, theta)?;
            let x2 = s2.cross(&s1);
            (jp.cos_theta[0], jp.sin_theta[0]) = (c, s);
            (jp.cos_theta[1], jp.sin_theta[1]) = angle(&x_f2, &x2, &s1);
            (jp.cos_theta[2], jp.sin_theta[2]) = angle(&x2, &w, &s2);
            Ok((theta, jp))
        }
        LegKind::Pus {
            base,
            rail,
            u_axis,
            rod_length: l,
            branch,
        } => {
            let d = b_o - base;
            let de = d.dot(&rail);
            let disc = de * de - d.norm_squared() + l * l;
            if disc.is_nan() || disc < 0.0 {
                return Err((Status::Unreachable, Real::NAN));
            }
            let q = de + branch * disc.sqrt();
            let rod = b_o - (base + rail * q);
            let w = rod / rod.norm();
            let s2 = second_axis(&u_axis, &w, q)?;
            let x2 = s2.cross(&u_axis);
            jp.r[0] = q;
            (jp.cos_theta[1], jp.sin_theta[1]) = angle(&x0, &x2, &u_axis);
            (jp.cos_theta[2], jp.sin_theta[2]) = angle(&x2, &w, &s2);
            Ok((q, jp))
        }
    }
}

/// Velocities and accelerations of a leg's links, each in its own frame j.
#[derive(Clone, Copy, Debug)]
pub struct LinkMotion {
    /// `w_j`, rad/s.
    pub angular_velocity: [Vec3; 3],
    /// `dw_j`, rad/s^2.
    pub angular_acceleration: [Vec3; 3],
    /// `dV_j`: acceleration of the origin O_j, m/s^2.
    pub linear_acceleration: [Vec3; 3],
}

/// Khalil's forward recursion of link velocities and accelerations along
/// the MDH chain (Khalil & Dombre 2002, eq. 9.89-9.91) with the joint
/// rates `qd` alone: zero joint accelerations, base at rest. Its
/// accelerations are the velocity-product (bias) terms.
pub fn velocity_recursion(chain: &Chain, g: &LegGeometry, qd: &[Real; 3]) -> LinkMotion {
    let mut m = LinkMotion {
        angular_velocity: [Vec3::zeros(); 3],
        angular_acceleration: [Vec3::zeros(); 3],
        linear_acceleration: [Vec3::zeros(); 3],
    };
    let (mut w, mut dw, mut dv) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
    for (j, joint) in chain.joints.iter().enumerate() {
        let rt = g.rotation[j].transpose();
        let p = &g.offset[j];
        let w_carried = rt * w;
        let dv_origin = rt * (dv + dw.cross(p) + w.cross(&w.cross(p)));
        let qd_z = Vec3::new(0.0, 0.0, qd[j]);
        match joint.kind {
            JointType::Revolute => {
                w = w_carried + qd_z;
                dw = rt * dw + w_carried.cross(&qd_z);
                dv = dv_origin;
            }
            JointType::Prismatic => {
                w = w_carried;
                dw = rt * dw;
                dv = dv_origin + w_carried.cross(&qd_z) * 2.0;
            }
        }
        m.angular_velocity[j] = w;
        m.angular_acceleration[j] = dw;
        m.linear_acceleration[j] = dv;
    }
    m
}

/// The same recursion completed with joint accelerations `qdd` and the
/// base origin accelerating at `base_acceleration` (frame 0; `-g` folds
/// gravity into Newton-Euler). With velocities fixed the recursion is
/// linear in these, so only their own terms are added to `bias`.
pub fn acceleration_recursion(
    chain: &Chain,
    g: &LegGeometry,
    bias: &LinkMotion,
    qdd: &[Real; 3],
    base_acceleration: &Vec3,
) -> LinkMotion {
    let mut m = *bias;
    let (mut dw, mut dv) = (Vec3::zeros(), *base_acceleration);
    for (j, joint) in chain.joints.iter().enumerate() {
        let rt = g.rotation[j].transpose();
        let dv_origin = rt * (dv + dw.cross(&g.offset[j]));
        let qdd_z = Vec3::new(0.0, 0.0, qdd[j]);
        match joint.kind {
            JointType::Revolute => {
                dw = rt * dw + qdd_z;
                dv = dv_origin;
            }
            JointType::Prismatic => {
                dw = rt * dw;
                dv = dv_origin + qdd_z;
            }
        }
        m.angular_acceleration[j] += dw;
        m.linear_acceleration[j] += dv;
    }
    m
}

/// `R_{j-1,j}` and `P_{j-1,j}` of the joint's transform
/// `F_j Rot(z, theta) Trans(z, r)`: `R = F_j Rot(z, theta)` column by
/// column and `P = d_j + z_j r`. For an MDH joint (`F_j = Rot(x, alpha)`,
/// `d_j = (d, 0, 0)`) every entry is the single product of the MDH matrix
/// (`ca st`, `sa ct`, ...) plus exact zeros, so these are its values bit
/// for bit.
fn joint_transform(joint: &Joint, cos_theta: Real, sin_theta: Real, r: Real) -> (Mat3, Vec3) {
    let f = &joint.fixed_rotation;
    let (x, y, z) = (f.column(0), f.column(1), f.column(2));
    let rotation = Mat3::from_columns(&[
        x * cos_theta + y * sin_theta,
        y * cos_theta - x * sin_theta,
        z.into_owned(),
    ]);
    (rotation, joint.fixed_offset + z * r)
}

impl Default for LegGeometry {
    fn default() -> Self {
        Self {
            q: 0.0,
            rotation: [Mat3::identity(); 3],
            offset: [Vec3::zeros(); 3],
            o_axis: [Vec3::z(); 3],
            o_end_rotation: Mat3::identity(),
            o_origin: [Vec3::zeros(); 3],
            jacobian: Mat3::identity(),
            jacobian_inv: Mat3::identity(),
        }
    }
}

/// Fills `g` with the leg's frames, Jacobian and its inverse at the joint
/// positions `jp`; `Err(SingularLeg)` where `J_i` is not invertible.
pub fn leg_geometry(
    chain: &Chain,
    q: Real,
    jp: &JointPositions,
    g: &mut LegGeometry,
) -> Result<(), Status> {
    g.q = q;
    let (mut o_rot, mut o_org) = (chain.rotation, chain.origin);
    for (j, joint) in chain.joints.iter().enumerate() {
        let (rot, off) = joint_transform(joint, jp.cos_theta[j], jp.sin_theta[j], jp.r[j]);
        o_org += o_rot * off;
        o_rot *= rot;
        g.rotation[j] = rot;
        g.offset[j] = off;
        g.o_axis[j] = o_rot.column(2).into_owned();
        g.o_origin[j] = o_org;
    }
    g.o_end_rotation = o_rot;
    let end = g.o_origin[2] + o_rot * chain.end;
    for (j, joint) in chain.joints.iter().enumerate() {
        let z = g.o_axis[j];
        let column = match joint.kind {
            JointType::Revolute => z.cross(&(end - g.o_origin[j])),
            JointType::Prismatic => z,
        };
        g.jacobian.set_column(j, &column);
    }
    let scale: Real = (0..3).map(|j| g.jacobian.column(j).norm()).product();
    let det = g.jacobian.determinant();
    if det.is_nan() || det.abs() <= LEG_JACOBIAN_THRESHOLD * scale {
        return Err(Status::SingularLeg);
    }
    g.jacobian_inv = g.jacobian.try_inverse().ok_or(Status::SingularLeg)?;
    Ok(())
}

impl LegGeometry {
    /// The S-joint centre according to the chain, base frame.
    pub fn end_point(&self, chain: &Chain) -> Vec3 {
        self.o_origin[2] + self.o_end_rotation * chain.end
    }

    /// Joint rates `qd_i = J_i^{-1} v_Bi` (eq. 13 solved).
    pub fn joint_rates(&self, b_velocity: &Vec3) -> [Real; 3] {
        (self.jacobian_inv * b_velocity).into()
    }

    /// Joint accelerations `qdd_i = J_i^{-1} (a_Bi - Jdot_i qd_i)`, where
    /// `Jdot_i qd_i` is the acceleration of `B_i` the joint rates alone
    /// give: the MDH velocity recursion run with `qdd = 0` and no gravity.
    pub fn joint_motion(
        &self,
        chain: &Chain,
        b_velocity: &Vec3,
        b_acceleration: &Vec3,
    ) -> LegMotion {
        let qd = self.joint_rates(b_velocity);
        let k = velocity_recursion(chain, self, &qd);
        let end = chain.end;
        let bias_local = k.linear_acceleration[2]
            + k.angular_acceleration[2].cross(&end)
            + k.angular_velocity[2].cross(&k.angular_velocity[2].cross(&end));
        let bias = self.o_end_rotation * bias_local;
        let qdd = (self.jacobian_inv * (b_acceleration - bias)).into();
        LegMotion { qd, qdd, bias: k }
    }
}
