//! Inverse dynamics of a 6-UPS robot on lanes of samples: the model of
//! `dynamics::inverse_dynamics` (MDH chains, recursive Newton-Euler, eq.
//! 10-16) in closed form for UPS legs, written once over [`Lanes`] with
//! every branch on data a mask.
//!
//! The leg turns with its U-joint, `w = th1' s1 + th2' s2`, so `w` has no
//! component along `s1 x s2`. From `B = A + q u`: `qd = u . v_B`,
//! `w x u = (v_B - qd u) / q`, `qdd = u . a_B + q |w x u|^2` and
//! `dw x u = (a_B - qdd u - 2 qd (w x u)) / q - w x (w x u)`; `w` and `dw`
//! are recovered from their parts across `u` by the constraint below.
//!
//! Per leg, with `l = B_i - A_i`, `q = |l|`, `u = l / q`:
//! - `c = s1 x l = q |s1 x u| s2`, so `s2 = c / |c|` and `t = s2 x u`
//!   complete the orthonormal leg frame `(t, s2, u)`; in it
//!   `s1 = -n t + (s1.u) u` with `n = |s1 x u|`.
//! - `J_i = [q n s2, q t, u]` (eq. 13), hence `det J_i = -q^2 n` and the
//!   rows of `J_i^{-1}` are `s2 / (q n)`, `t / q` and `u`: the actuated row
//!   `L_i` of eq. (24) is `u`, and a U-joint's efforts `h0, h1` reach `B_i`
//!   as `f = h0 s2 / (q n) + h1 t / q`.
//! - With `nu = s1 x s2 = -n u - (s1.u / q) t`, the leg's angular velocity
//!   `w = u x (w x u) + lambda u` has `w . nu = 0`, so
//!   `lambda = -k (u x (w x u)) . t` with `k = (s1.l) / |c|`; likewise
//!   for `dw`, whose constraint `d/dt (w . nu) = 0` adds
//!   `-(w . s1)(w . s2) / n` (`s1 x s2` turns as `-(w . s1) s2`: `s1` is
//!   fixed, `s2` turns about it).
//! - The U-joint efforts about `A_i`, from the moment `M = u x X + R sigma`
//!   of the leg's inertial and gravity wrenches (`X` the moment arms
//!   times the bodies' forces, `sigma` the rotational terms in the leg
//!   frame `[s2, -t, u]`): `h0 = s1 . M = n (X . s2 + sigma_y) +
//!   (s1.u) sigma_z`, `h1 = s2 . M = X . t + sigma_x`.
//! - Between `v_B` and `f`, a leg's dynamics are in its frame: `v_B`,
//!   `a_B - g` and `g` are projected on `(t, s2, u)` once, where
//!   `u = (0, 0, 1)` makes every product with `u` a swap of components,
//!   and `w x u`, `w`, `dw` and `X` have closed forms of a few terms
//!   (see the loop).

use super::leg::{LegResult, PlatformMotion};
use super::lu::{max, Lu, Mat6};
use super::rod_leg::rod_leg_dynamics;
use super::vec3::{inertia_mul, Rot, V3};
use super::{KernelLeg, KernelLegKind, KernelModel, UpsLeg};
use crate::lanes::{trig::sin_cos, Lanes};
use crate::math::{Real, LEGS};
use std::mem::MaybeUninit;

/// One lane group's results.
pub struct LaneResults<L: Lanes> {
    pub q: [L; 6],
    pub qd: [L; 6],
    pub tau: [L; 6],
    /// 1-norm condition number of the scaled `J_r^{-1}`, if asked for.
    pub condition: Option<L>,
    /// A non-finite input.
    pub non_finite: L::Mask,
    /// Some RUS or PUS leg that cannot reach its S-joint centre.
    pub unreachable: L::Mask,
    /// Some leg outside its stroke.
    pub out_of_stroke: L::Mask,
    /// Some leg along its U-joint's first axis.
    pub singular_ujoint: L::Mask,
    /// Some leg of zero length.
    pub singular_leg: L::Mask,
    /// `J_r^{-1}` singular or too badly conditioned.
    pub singular_jacobian: L::Mask,
}

/// Leg `i` at the platform's `motion`, by its kind's closed form: its
/// geometry, or-ing into `failed` (unreachable, out of stroke, U-joint
/// singular, leg singular) the lanes where it fails; then its dynamics,
/// its passive efforts added to the platform's `force` and `moment`.
#[inline(always)]
fn leg_dynamics<L: Lanes>(
    m: &KernelModel,
    i: usize,
    motion: &PlatformMotion<'_, L>,
    failed: &mut [L::Mask; 4],
    force: &mut V3<L>,
    moment: &mut V3<L>,
) -> (LegResult<L>, [L; 6]) {
    let common = &m.legs[i];
    match &common.kind {
        KernelLegKind::Ups(leg) => ups_leg_dynamics(m, common, leg, motion, failed, force, moment),
        KernelLegKind::Rod(leg) => rod_leg_dynamics(m, common, leg, motion, failed, force, moment),
    }
}

/// A UPS leg at the platform's `motion` (see the module's header): as
/// [`leg_dynamics`], a UPS leg being never unreachable and singular only
/// at zero length.
#[inline(always)]
fn ups_leg_dynamics<L: Lanes>(
    m: &KernelModel,
    common: &KernelLeg,
    leg: &UpsLeg,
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
    let l = p.sub(V3::splat(&leg.base)).add(arm);
    let s1 = V3::splat(&leg.s1);
    let q2 = l.dot(l);
    let qi = q2.sqrt();
    let c = s1.cross(l);
    let c2 = c.dot(c);
    let [lo, hi] = common.stroke;
    let in_stroke = L::and(L::splat(lo).le(qi), qi.le(L::splat(hi)));
    failed[1] = L::or(failed[1], L::not(in_stroke));
    // |s1 x u| < threshold, squared and times q^2.
    failed[2] = L::or(failed[2], c2.lt(L::splat(m.ujoint_threshold_sq) * q2));
    failed[3] = L::or(failed[3], L::not(zero.lt(q2)));
    let cn = c2.sqrt();
    let reciprocal = L::splat(1.0) / (qi * cn);
    let inv_q = cn * reciprocal;
    let inv_c = qi * reciprocal;
    let u = l.scale(inv_q);
    let s2 = c.scale(inv_c);
    let s1_l = s1.dot(l);
    let t = s2.cross(u);
    let s1_u = s1_l * inv_q;
    let n = cn * inv_q;
    let k = s1_l * inv_c;
    // From here on in the leg frame `(t, s2, u)`: a base vector's
    // components along its axes, and every product with `u` a swap.
    let frame = Rot { c: [t, s2, u] };

    // Velocities (eq. 14): v_B = v + w x R b_i; `qd` is its `u` part
    // and `w x u = (v_B - qd u) / q = (a, b, 0)`, `(a, b)` = `(wu_t,
    // wu_s)`.
    let w_arm = w.cross(arm);
    let v_b = frame.apply_transpose(v.add(w_arm));
    let qdi = v_b.z;
    let (wu_t, wu_s) = (v_b.x * inv_q, v_b.y * inv_q);
    // |w x u|^2, and `u x (w x u) = (-b, a, 0)`, whose part along `t`
    // gives `lambda = k b`: `w = (-b, a, k b)`.
    let ww = wu_t.mul_add(wu_t, wu_s * wu_s);
    let kb = k * wu_s;
    // Accelerations, `a_bg` less gravity: `a_B - g = a - g + dw x R b_i +
    // w x (w x R b_i)`, the platform's turning applied to the arm. `turning = dw x u + w x (w x u)` is what a point
    // of the leg at distance d from A_i gains beyond its sliding,
    // `a_B = q turning + qdd u + 2 qd (w x u)`: across `u` that is
    // `(a_B - 2 qd (w x u)) / q`, along `u` it is `-|w x u|^2`.
    let a_bg = frame.apply_transpose(turning.apply_add(arm, a_g));
    let (g_t, g_s) = (gravity.dot(t), gravity.dot(s2));
    let two_qd = qdi + qdi;
    let turning_t = (-two_qd).mul_add(wu_t, a_bg.x + g_t) * inv_q;
    let turning_s = (-two_qd).mul_add(wu_s, a_bg.y + g_s) * inv_q;
    // dw x u = turning - w x (w x u), with `w x (w x u) = (-k b^2,
    // k a b, -|w x u|^2)`: no part along `u`.
    let dwu_t = kb.mul_add(wu_s, turning_t);
    let dwu_s = (-kb).mul_add(wu_t, turning_s);
    // dw = u x (dw x u) + mu u = (-dwu_s, dwu_t, mu), `mu` from the
    // derivative of the constraint: `-(w . s1)(w . s2) q / |c| - k (u x
    // (dw x u)) . t`, with `w . s1 = b (n + k s1.u)` (`s1 = -n t +
    // (s1.u) u`) and `w . s2 = a`.
    let mu = k.mul_add(dwu_s, -(k.mul_add(s1_u, n) * (qi * inv_c) * wu_t * wu_s));

    // Newton-Euler of cylinder and rod, one inertia in the frame
    // `[s2, -t, u]`, where `w = (a, b, k b)` and `dw = (dwu_t, dwu_s,
    // mu)`.
    let wl = V3::new(wu_t, wu_s, kb);
    let sigma = inertia_mul(
        &leg.inertia,
        leg.inertia_diagonal,
        V3::new(dwu_t, dwu_s, mu),
    )
    .add(wl.cross(inertia_mul(&leg.inertia, leg.inertia_diagonal, wl)));
    // `X` about A_i: cylinder at `c` (acceleration `c turning`), rod at
    // `d = q - r` (acceleration `a_B - r turning`): `X = (m_c c^2 - m_r r
    // d) turning + m_r d (a_B - g) - m_c c g`.
    let rod_d = L::splat(leg.rod_mass).mul_add(qi, L::splat(-leg.rod_first));
    let turning_arm = L::splat(-leg.rod_com).mul_add(rod_d, L::splat(leg.cylinder_second));
    let cylinder_first = L::splat(leg.cylinder_first);
    let x_t = turning_arm.mul_add(turning_t, rod_d.mul_add(a_bg.x, -(cylinder_first * g_t)));
    let x_s = turning_arm.mul_add(turning_s, rod_d.mul_add(a_bg.y, -(cylinder_first * g_s)));
    let h0 = n.mul_add(x_s + sigma.y, s1_u * sigma.z);
    let h1 = x_t + sigma.x;
    // The passive efforts through J_i^{-T} onto B_i, then the platform.
    let f = s2.scale_add(h0 * inv_c, t.scale(h1 * inv_q));
    *force = force.add(f);
    *moment = moment.add(arm.cross(f));

    // The rod's force along `u`: `m_r ((a_B - g) . u + r |w x u|^2)`.
    let h_actuated = L::splat(leg.rod_mass).mul_add(a_bg.z, L::splat(leg.rod_first) * ww);
    let angular = arm.cross(u);
    (
        LegResult {
            q: qi,
            qd: qdi,
            h_actuated,
            row_bound: L::splat(common.row_scale),
        },
        [u.x, u.y, u.z, angular.x, angular.y, angular.z],
    )
}

/// The 1-norm of the scaled `J_r^{-1}` (angular columns over `rho`) from
/// its rows. (A function, not a closure, so that it is inlined.)
#[inline(always)]
fn rows_norm<L: Lanes>(rows: &Mat6<L>, inv_rho: L) -> L {
    let mut norm = L::splat(0.0);
    for k in 0..6 {
        let mut column = L::splat(0.0);
        for row in rows {
            column = column + row[k].abs();
        }
        norm = max(norm, if k < 3 { column } else { column * inv_rho });
    }
    norm
}

/// True in the lanes where every one of `x` is finite: `x_k 0` is NaN
/// where `x_k` is NaN or infinite and a zero otherwise, so their sum is
/// zero exactly where all are finite (one fused operation per value,
/// against three for a test of each).
#[inline(always)]
pub fn all_finite<L: Lanes>(x: &[L]) -> L::Mask {
    let zero = L::splat(0.0);
    let mut poison = zero;
    for v in x {
        poison = v.mul_add(zero, poison);
    }
    poison.eq(zero)
}

/// `R = Rz(yaw) Ry(pitch) Rx(roll)` by columns.
#[inline(always)]
fn rotation<L: Lanes>(roll: L, pitch: L, yaw: L) -> Rot<L> {
    let (sr, cr) = sin_cos(roll);
    let (sp, cp) = sin_cos(pitch);
    let (sy, cy) = sin_cos(yaw);
    let (cy_sp, sy_sp) = (cy * sp, sy * sp);
    Rot {
        c: [
            V3::new(cy * cp, sy * cp, -sp),
            V3::new(
                cy_sp.mul_add(sr, -(sy * cr)),
                sy_sp.mul_add(sr, cy * cr),
                cp * sr,
            ),
            V3::new(
                cy_sp.mul_add(cr, sy * sr),
                sy_sp.mul_add(cr, -(cy * sr)),
                cp * cr,
            ),
        ],
    }
}

/// Below this fraction of the condition limit, the upper bound of
/// `Lu::inverse_norm_bound` clears a lane without the exact figure. The
/// bound holds for the computed factors, whose product differs from
/// `J_r^{-1}` by rounding (Higham 9.3); the inverse's norm then differs
/// from theirs by a relative `~ condition * eps`, some 1e-8 at the limit,
/// and the rows' computed norm from `KernelModel::norm_bound` by a few ulp at
/// most, so that half the limit leaves a margin of seven orders of
/// magnitude.
const BOUND_MARGIN: f64 = 0.5;

/// The platform's motion as a carried body's wrench reads it (see
/// `payload`).
pub struct CarriedMotion<'a, L> {
    pub r: &'a Rot<L>,
    /// `x -> dw x x + w x (w x x)`, as below.
    pub turning: &'a Rot<L>,
    /// `a - g`.
    pub a_g: V3<L>,
    /// `R^T w` and `R^T dw`, platform axes.
    pub w_p: V3<L>,
    pub dw_p: V3<L>,
}

impl<L: Lanes> CarriedMotion<'_, L> {
    /// Eq. (6)'s wrench of a body carried by the platform, with mass
    /// `mass`, first moment `first_moment` and inertia `inertia` (row-major,
    /// `diagonal` if it is) about the platform origin in platform axes:
    /// force `turning (R ms) + m (a - g)`, moment `(R ms) x (a - g) + R (I
    /// dw_p + w_p x I w_p)`, base axes. The platform's own, and a payload
    /// direction's (`payload`).
    #[inline(always)]
    pub fn wrench(
        &self,
        mass: Real,
        first_moment: &[Real; 3],
        inertia: &[Real; 9],
        diagonal: bool,
    ) -> (V3<L>, V3<L>) {
        let ms = self.r.apply_const(first_moment);
        let force = self.turning.apply_add(ms, self.a_g.scale(L::splat(mass)));
        let spin = inertia_mul(inertia, diagonal, self.dw_p)
            .add(self.w_p.cross(inertia_mul(inertia, diagonal, self.w_p)));
        let moment = ms.cross(self.a_g).add(self.r.apply(spin));
        (force, moment)
    }
}

/// What [`ups_inverse_with`] hands the platform's motion and the factors
/// of `J_r^{-1}` to once it has the robot's efforts: nothing for
/// [`ups_inverse`], the carried body's regressor columns for `payload`.
pub trait WithFactors<L: Lanes> {
    fn with_factors(&mut self, motion: &CarriedMotion<'_, L>, lu: &Lu<'_, L>);
}

impl<L: Lanes> WithFactors<L> for () {
    #[inline(always)]
    fn with_factors(&mut self, _: &CarriedMotion<'_, L>, _: &Lu<'_, L>) {}
}

/// Inverse dynamics of `L::WIDTH` samples, `x` the 18 state columns; with
/// the exact condition number if `EXACT`.
#[inline(always)]
pub fn ups_inverse<L: Lanes, const EXACT: bool>(m: &KernelModel, x: &[L; 18]) -> LaneResults<L> {
    ups_inverse_with::<L, EXACT, _>(m, x, &mut ())
}

/// [`ups_inverse`], handing `extra` the platform's motion and the factors
/// of `J_r^{-1}` once they are known (`payload`).
#[inline(always)]
pub fn ups_inverse_with<L: Lanes, const EXACT: bool, E: WithFactors<L>>(
    m: &KernelModel,
    x: &[L; 18],
    extra: &mut E,
) -> LaneResults<L> {
    let zero = L::splat(0.0);
    let finite = all_finite(x);
    let p = V3::new(x[0], x[1], x[2]);
    let v = V3::new(x[6], x[7], x[8]);
    let w = V3::new(x[9], x[10], x[11]);
    let a = V3::new(x[12], x[13], x[14]);
    let dw = V3::new(x[15], x[16], x[17]);
    let r = rotation(x[3], x[4], x[5]);
    let gravity = V3::splat(&m.gravity);

    // F_p of eq. (6) with the external wrench taken off; the legs add theirs.
    // `dw x x + w x (w x x) = ([dw]x + w w^T - |w|^2 I) x`, by columns:
    // one matrix for the platform's centre of mass and every leg's arm,
    // nine operations each instead of eighteen.
    let ww = w.dot(w);
    let turning = Rot {
        c: [
            V3::new(
                w.x.mul_add(w.x, -ww),
                w.y.mul_add(w.x, dw.z),
                w.z.mul_add(w.x, -dw.y),
            ),
            V3::new(
                w.x.mul_add(w.y, -dw.z),
                w.y.mul_add(w.y, -ww),
                w.z.mul_add(w.y, dw.x),
            ),
            V3::new(
                w.x.mul_add(w.z, dw.y),
                w.y.mul_add(w.z, -dw.x),
                w.z.mul_add(w.z, -ww),
            ),
        ],
    };
    let a_g = a.sub(gravity);
    let carried = CarriedMotion {
        r: &r,
        turning: &turning,
        a_g,
        w_p: r.apply_transpose(w),
        dw_p: r.apply_transpose(dw),
    };
    let (mut force, mut moment) =
        carried.wrench(m.mass, &m.first_moment, &m.inertia, m.inertia_diagonal);
    if m.has_wrench {
        let f = V3::splat(&m.wrench_force);
        force = force.sub(f);
        moment = moment
            .sub(r.apply_const(&m.wrench_at).cross(f))
            .sub(V3::splat(&m.wrench_moment));
    }

    // Each leg whole, geometry then dynamics, one after the other: its
    // values die with it, so that few stay live beyond the platform's
    // motion and wrench (with the six legs' geometry first, 84 values
    // crossed the dynamics and were spilled). A loop whose body is two
    // legs', so that the kernel's hot loop fits the processor's decoded
    // instruction cache: unrolled, with both leg kinds' code six times
    // over, it did not, and was 8 % slower (Zen 3); two legs an iteration
    // store and reload the accumulators half as often as one (2 % fewer
    // instructions; three, 0.5 % fewer again, were slower by the clock).
    // Neither the six legs' geometry first nor a leg's geometry pipelined
    // with the previous leg's dynamics gained anything on top.
    let mut failed = [zero.lt(zero); 4];
    let motion = PlatformMotion {
        r: &r,
        p,
        v,
        w,
        a_g,
        turning,
        gravity,
    };
    // Not zeroed first: that was a `memset` of the six results (1,920
    // bytes with AVX2) every batch, which the loop overwrites. The rows of
    // `J_r^{-1}` go where the factorisation works on them.
    let mut legs = [MaybeUninit::<LegResult<L>>::uninit(); LEGS];
    let mut rows = [MaybeUninit::<[L; 6]>::uninit(); LEGS];
    // (A macro, not a closure: a closure is not inlined into the entry
    // points, and the lanes' intrinsics would be called out of line.)
    macro_rules! leg {
        ($i:expr) => {
            leg_dynamics(m, $i, &motion, &mut failed, &mut force, &mut moment)
        };
    }
    for (pair, (two, two_rows)) in legs
        .chunks_exact_mut(2)
        .zip(rows.chunks_exact_mut(2))
        .enumerate()
    {
        let (leg, row) = leg!(2 * pair);
        two[0].write(leg);
        two_rows[0].write(row);
        let (leg, row) = leg!(2 * pair + 1);
        two[1].write(leg);
        two_rows[1].write(row);
    }
    // SAFETY: the loop wrote every leg and row, and `MaybeUninit<T>` has
    // the layout of `T`.
    let legs: &[LegResult<L>; LEGS] = unsafe { &*legs.as_ptr().cast() };
    let jr_inv: &mut Mat6<L> = unsafe { &mut *rows.as_mut_ptr().cast() };
    let [unreachable, out_of_stroke, singular_ujoint, singular_leg] = failed;
    let q = [
        legs[0].q, legs[1].q, legs[2].q, legs[3].q, legs[4].q, legs[5].q,
    ];
    let qd = [
        legs[0].qd, legs[1].qd, legs[2].qd, legs[3].qd, legs[4].qd, legs[5].qd,
    ];

    // Condition number of the scaled J_r^{-1} (angular columns over rho):
    // its 1-norm from the rows (taken before the factors below take their
    // place; unused, and so not computed, without `EXACT`), its inverse's
    // from the factors.
    let rho = L::splat(m.platform_radius);
    let rows_norm = rows_norm(jr_inv, L::splat(1.0 / m.platform_radius));
    let lu = Lu::new(jr_inv);
    let non_finite = L::not(finite);
    let (condition, singular_jacobian) = if EXACT {
        let condition = rows_norm * lu.inverse_norm(rho);
        let singular = L::or(
            lu.singular,
            L::not(condition.le(L::splat(m.condition_limit))),
        );
        (Some(condition), singular)
    } else {
        // The exact figure only where the bound does not clear a lane that
        // no earlier status has failed (statuses are reported in order).
        let failed = L::or(
            L::or(L::or(non_finite, unreachable), out_of_stroke),
            L::or(singular_ujoint, singular_leg),
        );
        // The rows' norm bounded by the robot's constant (`norm_bound`):
        // no pass over the rows unless the bound fails.
        let norm = match m.norm_bound {
            Some(bound) => L::splat(bound),
            // Each column sums to at most the sum of the rows' bounds.
            None => {
                let [b0, b1, b2, b3, b4, b5] = legs.map(|l| l.row_bound);
                ((b0 + b1) + (b2 + b3)) + (b4 + b5)
            }
        };
        let bound = norm * lu.inverse_norm_bound(rho);
        let cleared = bound.le(L::splat(m.condition_limit * BOUND_MARGIN));
        let unsure = L::and(L::not(cleared), L::not(failed));
        if L::bits(unsure) != 0 {
            // The rows are gone: the batch again, with the exact figure
            // (rarely: only near the limit), without it.
            let mut exact = ups_inverse_with::<L, true, E>(m, x, extra);
            exact.condition = None;
            return exact;
        }
        (None, zero.lt(zero))
    };

    // Eq. (16): Gamma = H^a + J_p^T W, plus friction; J_p^T W solves
    // J_r^{-T} x = W (J_p = (J_r^{-1})^{-1}), x in the legs' (rows') order.
    let wrench = [force.x, force.y, force.z, moment.x, moment.y, moment.z];
    let projected = lu.solve_transposed(wrench);
    // The same motion and factors serve a carried body's regressor
    // columns, where asked for (`payload`).
    extra.with_factors(&carried, &lu);
    let mut tau = [zero; 6];
    for (i, leg) in m.legs.iter().enumerate() {
        let sign = L::select(qd[i].gt(zero), L::splat(1.0), zero)
            - L::select(qd[i].lt(zero), L::splat(1.0), zero);
        tau[i] = L::splat(leg.viscous).mul_add(
            qd[i],
            L::splat(leg.coulomb).mul_add(sign, legs[i].h_actuated + projected[i]),
        );
    }

    LaneResults {
        q,
        qd,
        tau,
        condition,
        non_finite,
        unreachable,
        out_of_stroke,
        singular_ujoint,
        singular_leg,
        singular_jacobian,
    }
}
