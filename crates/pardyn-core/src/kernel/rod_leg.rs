//! RUS and PUS legs on lanes: an actuated crank or slider carrying the
//! U-joint centre `C_i`, a rod from `C_i` to the S-joint centre `B_i`. The
//! model of `dynamics::inverse_dynamics` (MDH chains, recursive
//! Newton-Euler, eq. 10-16) in closed form, every branch on data a mask.
//!
//! Per leg, with `d = B_i - A_i`:
//! - The actuated variable by the robot file's closed forms (crank: `P
//!   cos q + Q sin q = K`, whose `cos q`, `sin q` are rational in `P`,
//!   `Q`, `K` and `sqrt(P^2 + Q^2 - K^2)`, so that the crank's direction
//!   needs no trigonometry and `q` itself only for the stroke and the
//!   output, from a half-angle tangent where the stroke allows (see
//!   [`CrankReference`]); slider: `q = d.e + branch
//!   sqrt((d.e)^2 - |d|^2 + l^2)`), the rod direction `w = (d - (C_i -
//!   A_i)) / l` and the leg frame `(t, s2, w)`, `s2 = s1 x w / n`, `n = |s1
//!   x w|`, `t = s2 x w`, in which `s1 = (-n, 0, s1.w)` and `nu = s1 x s2 =
//!   (-s1.w, 0, -n)`.
//! - The leg Jacobian (eq. 13) has columns `j_a` (the actuated joint's:
//!   `a x d` for the crank, `e` for the slider), `l n s2` and `l t`, so
//!   `det J_i = -l^2 n (j_a . w)`, the actuated row of `J_i^{-1}` (eq.
//!   24) is `L_i = w / (j_a . w)`, and U-joint efforts `H1, H2` (about
//!   `s1`, `s2`) reach `B_i` through `J_i^{-T}` as `f = (H2 / l, H1 / (l
//!   n), -(H1 j_s + H2 n j_t) / (l n j_w))` in the leg frame.
//! - Velocities: `v_C = qd dC/dq` (`r e_y` with `e_y = a x c`, or `e`);
//!   `qd = v_B . w / j_w`, `w_rod x w = (v_B - v_C) / l = (a_t, a_s, 0)`,
//!   so `w_rod = (-a_s, a_t, lambda)`, and `lambda` from the U-joint: the
//!   rod turns relative to the crank or slider about `s1` and `s2` only,
//!   `(w_rod - qd a) . nu = 0` (no `a` term for the slider).
//! - Accelerations likewise, with `a_C = qdd dC/dq + qd^2 d2C/dq2` and the
//!   derivative of the constraint, `(dw - qdd a) . nu + (w_rod - qd a) .
//!   d(nu)/dt = 0`, `d(nu)/dt = ds1/dt x s2 + s1 x (w_rod x s2)`.
//! - Newton-Euler of the rod about `C_i` with its inertial parameters in
//!   MDH frame 3 `(w, t, s2)`, the actuator's effort from the moment
//!   about `A_i` along `a` (crank) or the force along `e` (slider).

use super::leg::{LegResult, PlatformMotion};
use super::vec3::{inertia_mul, Rot, V3};
use super::{array3, array9, KernelLeg, KernelModel};
use crate::lanes::trig::{atan2, atan_reduced, ATAN_REDUCED_RANGE};
use crate::lanes::Lanes;
use crate::math::Real;
use crate::model::{Chain, LegKind};

/// What drives `C_i`.
#[derive(Clone, Copy, Debug)]
pub enum Drive {
    /// A crank turning about `axis` through `A_i`.
    Crank {
        axis: [Real; 3],
        /// The crank's direction at the reference's angle (0 without one)
        /// and `axis x` it, times `radius`: `C_i - A_i` and `dC/dq` at that
        /// angle.
        zero: [Real; 3],
        across: [Real; 3],
        reference: Option<CrankReference>,
        radius: Real,
        /// The U-joint's first axis in the crank frame, its first two
        /// components over `radius` (for the scaled `zero` and `across`);
        /// `None` where it is the motor axis (the default), so that it does
        /// not turn.
        u_axis: Option<[Real; 3]>,
        /// The crank's moment of inertia about the motor axis through
        /// `A_i`, and its first moment of mass along the crank.
        inertia: Real,
        first: Real,
    },
    /// A slider on a rail along `rail` through `A_i`.
    Slider {
        rail: [Real; 3],
        /// The U-joint's first axis, base-fixed.
        s1: [Real; 3],
        mass: Real,
    },
}

/// The angle a crank's `q` is measured from in the kernel, where the
/// stroke lies within `2 atan(ATAN_REDUCED_RANGE)` of its middle (and
/// that range within `(-pi, pi)`): the middle, so that `q - angle = 2
/// atan(sin / (1 + cos))` of the angle from it takes the rational
/// approximation of `atan` alone, without `atan2`'s octant reduction.
/// Without one, `q = atan2(sin q, cos q)` from the crank's zero.
#[derive(Clone, Copy, Debug)]
pub struct CrankReference {
    pub angle: Real,
    pub cos_sin: [Real; 2],
}

impl CrankReference {
    fn new(stroke: Option<[Real; 2]>) -> Option<Self> {
        // How far from the reference the half-angle rational holds.
        let half_angle_range = 2.0 * ATAN_REDUCED_RANGE.atan();
        let [lo, hi] = stroke?;
        let angle = 0.5 * (lo + hi);
        (0.5 * (hi - lo) < half_angle_range
            && angle.abs() + half_angle_range < std::f64::consts::PI)
            .then(|| Self {
                angle,
                cos_sin: [angle.cos(), angle.sin()],
            })
    }
}

/// A RUS or PUS leg's constants, flattened for broadcasting into lanes.
#[derive(Clone, Copy, Debug)]
pub struct RodLeg {
    pub base: [Real; 3],
    pub drive: Drive,
    pub branch: Real,
    pub length: Real,
    pub inv_length: Real,
    pub rod_mass: Real,
    /// The rod's first moment of mass about `C_i`, along `w`.
    pub rod_first: Real,
    /// Its inertia about `C_i` in MDH frame 3 `(w, t, s2)`, row-major.
    pub rod_inertia: [Real; 9],
    pub rod_inertia_diagonal: bool,
}

impl RodLeg {
    /// The leg's constants, or `None` for a UPS leg.
    pub fn new(kind: &LegKind, chain: &Chain, stroke: Option<[Real; 2]>) -> Option<Self> {
        let rod = &chain.links[2];
        let rod_inertia = array9(&rod.inertia);
        let (base, drive, branch, length) = match *kind {
            LegKind::Ups { .. } => return None,
            LegKind::Rus {
                base,
                axis,
                crank_zero,
                u_axis,
                crank_length,
                rod_length,
                branch,
            } => {
                let crank = &chain.links[0];
                let tilted = u_axis != crate::math::Vec3::z();
                let reference = CrankReference::new(stroke);
                let [c, s] = reference.map_or([1.0, 0.0], |r| r.cos_sin);
                let across = axis.cross(&crank_zero);
                let r = crank_length;
                let drive = Drive::Crank {
                    axis: array3(&axis),
                    zero: array3(&((crank_zero * c + across * s) * r)),
                    across: array3(&((across * c - crank_zero * s) * r)),
                    reference,
                    radius: r,
                    u_axis: tilted.then(|| [u_axis.x / r, u_axis.y / r, u_axis.z]),
                    inertia: crank.inertia[(2, 2)],
                    first: crank.first_moment.x,
                };
                (base, drive, branch, rod_length)
            }
            LegKind::Pus {
                base,
                rail,
                u_axis,
                rod_length,
                branch,
            } => {
                let drive = Drive::Slider {
                    rail: array3(&rail),
                    s1: array3(&u_axis),
                    mass: chain.links[0].mass,
                };
                (base, drive, branch, rod_length)
            }
        };
        Some(Self {
            base: array3(&base),
            drive,
            branch,
            length,
            inv_length: 1.0 / length,
            rod_mass: rod.mass,
            rod_first: rod.first_moment.x,
            rod_inertia,
            rod_inertia_diagonal: super::vec3::is_diagonal(&rod_inertia),
        })
    }
}

/// The crank's `q` from the cosine and sine of `q` less the reference's
/// angle (see [`CrankReference`]). A reachable lane beyond the half-angle range
/// (out of stroke then) takes `atan2` of the angle itself, so that every
/// lane's `q` is the scalar engine's, in `(-pi, pi]`.
#[inline(always)]
fn crank_angle<L: Lanes>(
    reference: Option<CrankReference>,
    sin_q: L,
    cos_q: L,
    reachable: L::Mask,
) -> L {
    if let Some(reference) = reference {
        let t = sin_q / (L::splat(1.0) + cos_q);
        let beyond = L::and(reachable, L::not(t.abs().le(L::splat(ATAN_REDUCED_RANGE))));
        let q = L::splat(2.0).mul_add(atan_reduced(t), L::splat(reference.angle));
        if L::bits(beyond) == 0 {
            return q;
        }
        // Lane by lane, so that a lane's `q` does not depend on the
        // others in its batch.
        let [c, s] = reference.cos_sin.map(L::splat);
        let far = atan2(sin_q.mul_add(c, cos_q * s), cos_q.mul_add(c, -(sin_q * s)));
        return L::select(beyond, far, q);
    }
    atan2(sin_q, cos_q)
}

/// A RUS or PUS leg at the platform's `motion` (see the module's header):
/// its geometry, or-ing into `failed` (unreachable, out of stroke, U-joint
/// singular, leg singular) the lanes where it fails; then its dynamics,
/// its passive efforts added to the platform's `force` and `moment`.
#[inline(always)]
pub fn rod_leg_dynamics<L: Lanes>(
    m: &KernelModel,
    common: &KernelLeg,
    leg: &RodLeg,
    motion: &PlatformMotion<'_, L>,
    failed: &mut [L::Mask; 4],
    force: &mut V3<L>,
    moment: &mut V3<L>,
) -> (LegResult<L>, [L; 6]) {
    let PlatformMotion {
        r,
        p,
        v,
        w,
        a_g,
        turning,
        gravity,
    } = *motion;
    let zero = L::splat(0.0);
    let arm = r.apply_const(&common.platform_point);
    let d = p.sub(V3::splat(&leg.base)).add(arm);
    let inv_l = L::splat(leg.inv_length);

    // The actuated variable, `C_i - A_i`, its derivative per `q` (`dc`;
    // for the crank also `crank = C_i - A_i = -d2C/dq2`), `|j_a|^2` of the
    // actuated column of `J_i` and the U-joint's first axis.
    let dd = d.dot(d);
    let (q, rod, dc, crank, ja2, s1, reachable) = match leg.drive {
        Drive::Crank {
            axis,
            zero: e0,
            across: e1,
            reference,
            radius,
            u_axis,
            ..
        } => {
            // `P`, `Q`, `K` times the radius (`e0`, `e1` are scaled): the
            // cosine and sine below are of degree 0 in them.
            let (e0, e1, a) = (V3::splat(&e0), V3::splat(&e1), V3::splat(&axis));
            let (pc, qc) = (d.dot(e0), d.dot(e1));
            let rho2 = pc.mul_add(pc, qc * qc);
            let l = leg.length;
            let k = dd.mul_add(L::splat(0.5), L::splat(0.5 * (radius * radius - l * l)));
            let radicand = (-k).mul_add(k, rho2);
            let reachable = L::and(zero.le(radicand), zero.lt(rho2));
            let root = radicand.sqrt() * L::splat(leg.branch);
            // `q` less the reference's angle is `atan2(Q, P) + branch
            // acos(K / rho)`: its cosine and sine.
            let inv_rho2 = L::splat(1.0) / rho2;
            let cos_q = pc.mul_add(k, -(qc * root)) * inv_rho2;
            let sin_q = qc.mul_add(k, pc * root) * inv_rho2;
            // `C_i - A_i = r c` and `dC/dq = r e_y`, `e_y = a x c`.
            let crank = e0.scale_add(cos_q, e1.scale(sin_q));
            let dc = e1.scale_add(cos_q, e0.scale(-sin_q));
            let s1 = match u_axis {
                None => a,
                Some(u) => crank.scale_add(
                    L::splat(u[0]),
                    dc.scale_add(L::splat(u[1]), a.scale(L::splat(u[2]))),
                ),
            };
            // `|a x d|^2 = |d|^2 - (a . d)^2`.
            let ad = a.dot(d);
            (
                crank_angle(reference, sin_q, cos_q, reachable),
                d.sub(crank),
                dc,
                Some(crank),
                (-ad).mul_add(ad, dd),
                s1,
                reachable,
            )
        }
        Drive::Slider { rail, s1, .. } => {
            let e = V3::splat(&rail);
            let de = d.dot(e);
            let l = leg.length;
            let radicand = de.mul_add(de, L::splat(l * l) - dd);
            let reachable = zero.le(radicand);
            // (`+ 0` makes a zero position `+0.0`, as the envelopes from
            // the lanes assume, see `reduce`.)
            let q = radicand.sqrt().mul_add(L::splat(leg.branch), de) + zero;
            (
                q,
                d.sub(e.scale(q)),
                e,
                None,
                L::splat(1.0),
                V3::splat(&s1),
                reachable,
            )
        }
    };
    let w_dir = rod.scale(inv_l);
    let c = s1.cross(w_dir);
    let n2 = c.dot(c);
    // `j_a . w = dc . w`: `a x d = dc + l (a x w)` for the crank.
    let j_w = dc.dot(w_dir);
    let [lo, hi] = common.stroke;
    let in_stroke = L::and(L::splat(lo).le(q), q.le(L::splat(hi)));
    failed[0] = L::or(failed[0], L::not(reachable));
    failed[1] = L::or(failed[1], L::not(in_stroke));
    failed[2] = L::or(failed[2], n2.lt(L::splat(m.ujoint_threshold_sq)));
    // |det J_i| <= threshold * product of its columns' norms, that is
    // |j_a . w| <= threshold |j_a|.
    failed[3] = L::or(
        failed[3],
        L::not((L::splat(m.leg_threshold_sq) * ja2).lt(j_w * j_w)),
    );
    let n = n2.sqrt();
    // `1 / n` and `1 / j_w` from one division.
    let inv_n_jw = L::splat(1.0) / (n * j_w);
    let inv_n = j_w * inv_n_jw;
    let inv_jw = n * inv_n_jw;
    let s2 = c.scale(inv_n);
    let t = s2.cross(w_dir);
    let s1_w = s1.dot(w_dir);
    let frame = Rot { c: [t, s2, w_dir] };

    // Velocities: qd from the part of v_B along w, then `w_rod x w`.
    let v_b = frame.apply_transpose(v.add(w.cross(arm)));
    let qd = v_b.z * inv_jw;
    // `dc . w` is `j_w`.
    let dc_f = V3::new(dc.dot(t), dc.dot(s2), j_w);
    let al_t = (-qd).mul_add(dc_f.x, v_b.x) * inv_l;
    let al_s = (-qd).mul_add(dc_f.y, v_b.y) * inv_l;
    // `a . nu` for the crank's turning of the U-joint's first axis.
    // Where the U-joint's first axis is the motor axis (`s1 = a`), `a` is
    // `(-n, 0, s1.w)` in the frame and `a . nu = 0` exactly; `a_nu` is
    // `None` where it vanishes (that, or the slider).
    let (a_f, a_nu) = match leg.drive {
        Drive::Crank { u_axis: None, .. } => (Some(V3::new(-n, zero, s1_w)), None),
        Drive::Crank { axis, .. } => {
            let a_f = frame.apply_transpose(V3::splat(&axis));
            (Some(a_f), Some(-(s1_w.mul_add(a_f.x, n * a_f.z))))
        }
        Drive::Slider { .. } => (None, None),
    };
    let lambda = match a_nu {
        Some(a_nu) => (-qd).mul_add(a_nu, al_s * s1_w) * inv_n,
        None => al_s * s1_w * inv_n,
    };
    let ww = al_t.mul_add(al_t, al_s * al_s);

    // Accelerations: `a_B` less gravity and gravity, in the frame.
    let a_bg = frame.apply_transpose(turning.apply_add(arm, a_g));
    let g_f = frame.apply_transpose(gravity);
    let a_b = a_bg.add(g_f);
    let qd2 = qd * qd;
    let l_ww = L::splat(leg.length) * ww;
    let (qdd, a_c) = match crank {
        Some(crank) => {
            let crank_f = frame.apply_transpose(crank);
            let qdd = qd2.mul_add(crank_f.z, a_b.z + l_ww) * inv_jw;
            (qdd, crank_f.scale_add(-qd2, dc_f.scale(qdd)))
        }
        None => {
            let qdd = (a_b.z + l_ww) * inv_jw;
            (qdd, dc_f.scale(qdd))
        }
    };
    let be_t = lambda.mul_add(al_s, (a_b.x - a_c.x) * inv_l);
    let be_s = (-lambda).mul_add(al_t, (a_b.y - a_c.y) * inv_l);
    // `(w_rod - qd a) . d(nu)/dt`, with `s1 x (w_rod x s2) = (0, -n a_s -
    // lambda s1.w, 0)` and, for a tilted first axis on the crank, `ds1/dt
    // x s2 = qd ((a x s1) x s2) = qd (-z, 0, x)` of `a x s1 = (x, y, z)`.
    let nu_dot_s = (-n).mul_add(al_s, -(lambda * s1_w));
    let (rel_t, rel_s, rel_w) = match a_f {
        Some(a_f) => (
            (-qd).mul_add(a_f.x, -al_s),
            (-qd).mul_add(a_f.y, al_t),
            (-qd).mul_add(a_f.z, lambda),
        ),
        None => (-al_s, al_t, lambda),
    };
    let mut rel_nu_dot = rel_s * nu_dot_s;
    if let Drive::Crank {
        axis,
        u_axis: Some(_),
        ..
    } = leg.drive
    {
        let a_s1 = frame.apply_transpose(V3::splat(&axis).cross(s1));
        rel_nu_dot = qd.mul_add(rel_w * a_s1.x - rel_t * a_s1.z, rel_nu_dot);
    }
    let mu = match a_nu {
        Some(a_nu) => (-qdd).mul_add(a_nu, be_s.mul_add(s1_w, rel_nu_dot)),
        None => be_s.mul_add(s1_w, rel_nu_dot),
    } * inv_n;

    // The rod about C_i in frame 3 `(w, t, s2)`: `w_rod = (lambda, -a_s,
    // a_t)`, `dw_rod = (mu, -b_s, b_t)`.
    let w3 = V3::new(lambda, -al_s, al_t);
    let dw3 = V3::new(mu, -be_s, be_t);
    let inertia = &leg.rod_inertia;
    let diagonal = leg.rod_inertia_diagonal;
    let sigma =
        inertia_mul(inertia, diagonal, dw3).add(w3.cross(inertia_mul(inertia, diagonal, w3)));
    // `M_C = sigma + ms w x (a_C - g)`, `F = m (a_C - g) + ms (a_B -
    // a_C) / l` (the rod's centre at `ms / m` along `w` from C_i).
    let acg = a_c.sub(g_f);
    let ms = L::splat(leg.rod_first);
    let m_t = (-ms).mul_add(acg.y, sigma.y);
    let m_s = ms.mul_add(acg.x, sigma.z);
    let m_w = sigma.x;
    let ms_l = L::splat(leg.rod_first * leg.inv_length);
    let rod_mass = L::splat(leg.rod_mass);
    let f_rod = a_b.sub(a_c).scale(ms_l).add(acg.scale(rod_mass));
    let h1 = (-n).mul_add(m_t, s1_w * m_w);
    let h2 = m_s;

    // The actuator's effort: the crank's own (about its fixed axis) and
    // the rod's moment about A_i, `M_C + (C_i - A_i) x F`, along `a`; or
    // the slider's and the rod's force along `e`.
    let (h_actuated, j_a_f) = match leg.drive {
        Drive::Crank {
            radius,
            inertia,
            first,
            ..
        } => {
            let a_f = a_f.unwrap_or(V3::new(zero, zero, zero));
            // `(C_i - A_i) x F . a = F . (a x c) r = F . dc`.
            let own = L::splat(inertia).mul_add(qdd, -(L::splat(first / radius) * g_f.dot(dc_f)));
            let about_a = a_f.x.mul_add(m_t, a_f.y.mul_add(m_s, a_f.z * m_w));
            let l = L::splat(leg.length);
            // `j_a = a x d = dc + l (a x w)`, `a x w = (a_s, -a_t, 0)`.
            let j_a_f = V3::new(l.mul_add(a_f.y, dc_f.x), (-l).mul_add(a_f.x, dc_f.y), j_w);
            (own + about_a + f_rod.dot(dc_f), j_a_f)
        }
        Drive::Slider { mass, .. } => {
            let own = L::splat(mass) * (qdd - g_f.dot(dc_f));
            (own + f_rod.dot(dc_f), dc_f)
        }
    };

    // The U-joint's efforts through `J_i^{-T}` onto B_i, then the platform.
    let inv_ln = inv_l * inv_n;
    let f_w = -(h1.mul_add(j_a_f.y, h2 * n * j_a_f.x) * inv_ln * inv_jw);
    let f = frame.apply(V3::new(h2 * inv_l, h1 * inv_ln, f_w));
    *force = force.add(f);
    *moment = moment.add(arm.cross(f));

    let l_row = w_dir.scale(inv_jw);
    let angular = arm.cross(l_row);
    (
        LegResult {
            q,
            qd,
            h_actuated,
            // `|L_i| = 1 / |j_a . w|`.
            row_bound: inv_jw.abs() * L::splat(common.row_scale),
        },
        [l_row.x, l_row.y, l_row.z, angular.x, angular.y, angular.z],
    )
}
