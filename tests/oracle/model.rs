//! The oracle's kinematics and dynamics: closed-form geometry of every body
//! evaluated on jets along the platform's motion curve, and the principle of
//! virtual work.
//!
//! * **Geometry.** For a platform pose given as jets `p(t)`, `R(t)`, every
//!   leg is solved in closed form straight from `docs/robot-format.md`
//!   (`q = |B - A|` for UPS, the `atan2 + branch * acos` crank angle for RUS,
//!   the `d.e + branch * sqrt(..)` slider position for PUS), and every body's
//!   centre of mass and rotation matrix is built from the leg frame
//!   definitions. Because this runs on [`Jet`]s, the results carry exact
//!   first and second time derivatives: no leg Jacobian, no DH parameters, no
//!   velocity or acceleration recursion is ever written down.
//! * **Motion curve.** `p(t) = p + v t + a t^2/2`,
//!   `R(t) = Exp(skew(w t + dw t^2/2)) R0`, truncated after `t^2`:
//!   `R0 + t [w] R0 + t^2/2 ([dw] + [w]^2) R0`, which has angular velocity
//!   `w` and angular acceleration `dw` at `t = 0`.
//! * **Body rates.** From `R = R0 + R1 t + R2 t^2`: `[omega] = R1 R0^T` and
//!   `[domega] = d/dt(Rdot R^T) = 2 R2 R0^T + R1 R1^T`.
//! * **Virtual work.** Six first-order jets along the unit platform twists
//!   give `D = dq/dX` (actuator rates per unit twist, i.e. `J_r^{-1}`) and
//!   each body's 6x3 Jacobians of centre of mass and rotation. With the
//!   inertial-minus-gravity wrench of every body `f = m (c'' - g)`,
//!   `n = I dw + w x (I w)`, the generalised forces solve
//!   `D^T tau = sum_bodies (J_c^T f + J_w^T n) - J_ext^T w_ext`.
//! * **Energy.** `E(t)` (kinetic plus potential, of every body) is itself a
//!   jet, so `dE/dt` is exact; the power balance
//!   `sum tau_i qd_i = dE/dt - P_ext` is an independent check of the above.
//!
//! Nothing here is shared with the engine in `src/`, which uses Khalil's
//! structural decomposition with Newton-Euler recursion over the legs.

use super::jet::*;
use super::robot::{LegKind, OracleRobot};

/// Which body a [`BodyJet`] is, for evaluating only some terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BodyTag {
    Platform,
    Payload,
    Leg(usize),
}

/// A body's centre of mass and orientation as jets, with its mass and
/// inertia (about the centre of mass, body axes).
#[derive(Clone, Debug)]
pub struct BodyJet {
    pub tag: BodyTag,
    pub mass: f64,
    pub c: V3,
    pub r: M3,
    pub inertia: F33,
}

/// Why the oracle could not evaluate a pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OracleFail {
    NonFinite,
    Unreachable(usize),
    SingularUjoint(usize),
}

/// Everything the geometry gives at one pose curve.
#[derive(Clone, Debug)]
pub struct Eval {
    /// Actuated joint variables (RUS angles wrapped into (-pi, pi]).
    pub q: [Jet; 6],
    pub bodies: Vec<BodyJet>,
    /// Point of application of the external force, base frame.
    pub wrench_point: V3,
    pub platform_r: M3,
    /// Per leg, the smallest of its "distance to singularity" sines
    /// (U-joint `|s1 x z|`; RUS `|w.(a x c)|`; PUS `|w.e|`).
    pub margin: [f64; 6],
    /// Per leg with a U-joint at the platform, `x_leg . R a`: zero where
    /// its cross (turning about the leg frame's x in the leg and about `a`
    /// in the platform) can be assembled.
    pub assembly: Vec<Jet>,
}

/// A state row (x y z roll pitch yaw vx vy vz wx wy wz ax ay az dwx dwy dwz).
#[derive(Clone, Copy, Debug)]
pub struct Motion {
    pub p: F3,
    pub r0: F33,
    pub v: F3,
    pub w: F3,
    pub a: F3,
    pub dw: F3,
}

impl Motion {
    pub fn from_state(s: &[f64; 18]) -> Motion {
        let g = |i: usize| [s[i], s[i + 1], s[i + 2]];
        Motion {
            p: g(0),
            r0: rpy_matrix(s[3], s[4], s[5]),
            v: g(6),
            w: g(9),
            a: g(12),
            dw: g(15),
        }
    }

    /// The same pose moving along the twist `t = [v, w]`, with no
    /// acceleration.
    pub fn along(&self, t: [f64; 6]) -> Motion {
        let mut m = *self;
        m.v = [t[0], t[1], t[2]];
        m.w = [t[3], t[4], t[5]];
        m.a = [0.0; 3];
        m.dw = [0.0; 3];
        m
    }

    /// `p(t)` and `R(t)` as second-order jets.
    pub fn curve(&self) -> (V3, M3) {
        let p = [0, 1, 2].map(|i| Jet::new(self.p[i], self.v[i], 0.5 * self.a[i]));
        let sw = f_skew(self.w);
        let r1 = f_mm(sw, self.r0);
        let r2 = f_mscale(f_mm(f_madd(f_skew(self.dw), f_mm(sw, sw)), self.r0), 0.5);
        let mut r = [[Jet::cst(0.0); 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = Jet::new(self.r0[i][j], r1[i][j], r2[i][j]);
            }
        }
        (p, r)
    }

    /// The exact pose at time `t` on the curve (plain f64, with the full
    /// exponential), for finite-difference checks.
    pub fn pose_at(&self, t: f64) -> (F3, F33) {
        let p = f_add(
            self.p,
            f_add(f_scale(self.v, t), f_scale(self.a, 0.5 * t * t)),
        );
        let th = f_add(f_scale(self.w, t), f_scale(self.dw, 0.5 * t * t));
        (p, f_mm(exp_so3(th), self.r0))
    }
}

/// The leg frame on unit direction `z` with unit U-joint first axis `s1`
/// (a jet: on a RUS crank it turns): x = normalize(s1 x z), y = z x x.
/// Also returns `|s1 x z|`.
fn leg_frame(s1: V3, z: V3, i: usize) -> Result<(M3, f64), OracleFail> {
    let x = v_cross(s1, z);
    let m = v_norm(x).c0;
    if m.is_nan() || m < 1e-6 {
        return Err(OracleFail::SingularUjoint(i));
    }
    let x = v_unit(x);
    let y = v_cross(z, x);
    Ok((m_from_cols(x, y, z), m))
}

fn wrap_angle(mut q: f64) -> f64 {
    use std::f64::consts::PI;
    while q > PI {
        q -= 2.0 * PI;
    }
    while q <= -PI {
        q += 2.0 * PI;
    }
    q
}

/// Closed-form geometry of the whole robot along a platform pose curve.
pub fn evaluate(robot: &OracleRobot, p: V3, r: M3) -> Result<Eval, OracleFail> {
    let on_platform = |x: F3| v_add(p, m_vec(r, v_cst(x)));
    let mut bodies = vec![BodyJet {
        tag: BodyTag::Platform,
        mass: robot.platform.mass,
        c: on_platform(robot.platform.com),
        r,
        inertia: robot.platform.inertia,
    }];
    if let Some(pl) = &robot.payload {
        bodies.push(BodyJet {
            tag: BodyTag::Payload,
            mass: pl.mass,
            c: on_platform(pl.com),
            r,
            inertia: pl.inertia,
        });
    }
    let mut q = [Jet::cst(0.0); 6];
    let mut margin = [0.0; 6];
    let mut assembly = Vec::new();
    for (i, leg) in robot.legs.iter().enumerate() {
        let b = on_platform(leg.platform);
        let tag = BodyTag::Leg(i);
        evaluate_leg(leg, i, b, tag, &mut q, &mut margin, &mut bodies)?;
        if let Some(a) = leg.platform_u {
            // Every kind's last body is its rod, in the leg frame.
            let rod = bodies.last().expect("a leg has bodies").r;
            let x = [rod[0][0], rod[1][0], rod[2][0]];
            let residual = v_dot(x, m_vec(r, v_cst(a)));
            if residual.c0.abs() > 1e-9 {
                return Err(OracleFail::Unreachable(i));
            }
            assembly.push(residual);
        }
    }
    Ok(Eval {
        q,
        bodies,
        wrench_point: on_platform(robot.wrench_at),
        platform_r: r,
        margin,
        assembly,
    })
}

/// One leg's closed-form geometry: its actuated variable, margin and bodies.
fn evaluate_leg(
    leg: &super::robot::Leg,
    i: usize,
    b: V3,
    tag: BodyTag,
    q: &mut [Jet; 6],
    margin: &mut [f64; 6],
    bodies: &mut Vec<BodyJet>,
) -> Result<(), OracleFail> {
    {
        match &leg.kind {
            LegKind::Ups {
                base,
                u_axis,
                cylinder,
                rod,
            } => {
                let l = v_sub(b, v_cst(*base));
                let len = v_norm(l);
                let u = v_scale(l, Jet::cst(1.0) / len);
                let (rl, m) = leg_frame(v_cst(f_unit(*u_axis)), u, i)?;
                q[i] = len;
                margin[i] = m;
                bodies.push(BodyJet {
                    tag,
                    mass: cylinder.mass,
                    c: v_add(v_cst(*base), v_scalef(u, cylinder.com)),
                    r: rl,
                    inertia: cylinder.inertia,
                });
                bodies.push(BodyJet {
                    tag,
                    mass: rod.mass,
                    c: v_sub(b, v_scalef(u, rod.com)),
                    r: rl,
                    inertia: rod.inertia,
                });
            }
            LegKind::Rus {
                base,
                axis,
                crank_zero,
                u_axis,
                crank_length,
                rod_length,
                branch,
                crank,
                rod,
            } => {
                let a = f_unit(*axis);
                let e0 = f_unit(f_sub(*crank_zero, f_scale(a, f_dot(*crank_zero, a))));
                let f0 = f_cross(a, e0);
                let (rr, ll) = (*crank_length, *rod_length);
                let d = v_sub(b, v_cst(*base));
                let pp = v_dot(d, v_cst(e0));
                let qq = v_dot(d, v_cst(f0));
                let k = (v_dot(d, d) + (rr * rr - ll * ll)) * (0.5 / rr);
                let rho = (pp * pp + qq * qq).sqrt();
                let arg = k / rho;
                if arg.c0.is_nan() || arg.c0.abs() > 1.0 {
                    return Err(OracleFail::Unreachable(i));
                }
                let mut ang = qq.atan2(pp) + arg.acos() * *branch;
                ang.c0 = wrap_angle(ang.c0);
                let c = v_add(v_scale(v_cst(e0), ang.cos()), v_scale(v_cst(f0), ang.sin()));
                let cpt = v_add(v_cst(*base), v_scalef(c, rr));
                let av = v_cst(a);
                let rc = m_from_cols(c, v_cross(av, c), av);
                let w = v_scalef(v_sub(b, cpt), 1.0 / ll);
                // The U-joint's first axis is fixed in the crank frame
                // (c, a x c, a) and turns with it.
                let s1 = match u_axis {
                    None => av,
                    Some(u) => {
                        let u = f_unit(*u);
                        v_add(
                            v_add(v_scalef(c, u[0]), v_scalef(v_cross(av, c), u[1])),
                            v_scalef(av, u[2]),
                        )
                    }
                };
                let (rl, m) = leg_frame(s1, w, i)?;
                q[i] = ang;
                margin[i] = m.min(v_dot(w, v_cross(av, c)).c0.abs());
                bodies.push(BodyJet {
                    tag,
                    mass: crank.mass,
                    c: v_add(v_cst(*base), v_scalef(c, crank.com)),
                    r: rc,
                    inertia: crank.inertia,
                });
                bodies.push(BodyJet {
                    tag,
                    mass: rod.mass,
                    c: v_sub(b, v_scalef(w, rod.com)),
                    r: rl,
                    inertia: rod.inertia,
                });
            }
            LegKind::Pus {
                base,
                rail,
                u_axis,
                rod_length,
                branch,
                slider_mass,
                rod,
            } => {
                let e = v_cst(f_unit(*rail));
                let ll = *rod_length;
                let d = v_sub(b, v_cst(*base));
                let de = v_dot(d, e);
                let rad = de * de - v_dot(d, d) + ll * ll;
                if rad.c0.is_nan() || rad.c0 < 0.0 {
                    return Err(OracleFail::Unreachable(i));
                }
                let s = de + rad.sqrt() * *branch;
                let cpt = v_add(v_cst(*base), v_scale(e, s));
                let w = v_scalef(v_sub(b, cpt), 1.0 / ll);
                let (rl, m) = leg_frame(v_cst(f_unit(*u_axis)), w, i)?;
                q[i] = s;
                margin[i] = m.min(v_dot(w, e).c0.abs());
                bodies.push(BodyJet {
                    tag,
                    mass: *slider_mass,
                    c: cpt,
                    r: m_cst(F_ID),
                    inertia: [[0.0; 3]; 3],
                });
                bodies.push(BodyJet {
                    tag,
                    mass: rod.mass,
                    c: v_sub(b, v_scalef(w, rod.com)),
                    r: rl,
                    inertia: rod.inertia,
                });
            }
        }
    }
    Ok(())
}

/// A body's kinematics at t = 0 read off its jets.
#[derive(Clone, Copy, Debug)]
pub struct BodyKin {
    pub vel: F3,
    pub acc: F3,
    pub rot: F33,
    pub omega: F3,
    pub domega: F3,
}

pub fn omega_of(r: M3) -> F3 {
    f_vee(f_mm(m_coef(r, 1), f_mt(m_coef(r, 0))))
}

pub fn body_kin(b: &BodyJet) -> BodyKin {
    let (r0, r1, r2) = (m_coef(b.r, 0), m_coef(b.r, 1), m_coef(b.r, 2));
    let dom = f_madd(f_mscale(f_mm(r2, f_mt(r0)), 2.0), f_mm(r1, f_mt(r1)));
    BodyKin {
        vel: v_c1(b.c),
        acc: f_scale(v_c2(b.c), 2.0),
        rot: r0,
        omega: omega_of(b.r),
        domega: f_vee(dom),
    }
}

/// Inertia about the centre of mass in base axes, `R I R^T`.
pub fn world_inertia(rot: F33, local: F33) -> F33 {
    f_mm(rot, f_mm(local, f_mt(rot)))
}

/// The oracle's inverse dynamics of one state.
#[derive(Clone, Debug)]
pub struct Solution {
    pub q: [f64; 6],
    pub qd: [f64; 6],
    /// Rigid-body generalised forces, friction excluded.
    pub tau_rigid: [f64; 6],
    /// `tau_rigid` plus friction.
    pub tau: [f64; 6],
    /// `D[i][k] = dq_i / dX_k`: actuator rates per unit platform twist
    /// (`X = (v, w)`), i.e. the robot's inverse Jacobian.
    pub d: [[f64; 6]; 6],
}

fn sign0(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `D = dq/dX` at the pose of `m` (`X` the coordinates along the robot's
/// free twists: the six unit twists, or the `n` of `dof`), and per body (in
/// [`evaluate`]'s order) the linear and angular velocity of that body per
/// unit rate of each, and the same for the wrench point and the platform
/// rotation. Rows and columns beyond `n` are zero.
pub struct Jacobians {
    pub d: [[f64; 6]; 6],
    pub bodies: Vec<[[F3; 2]; 6]>,
    pub ext: [[F3; 2]; 6],
}

pub fn jacobians(robot: &OracleRobot, m: &Motion) -> Result<Jacobians, OracleFail> {
    let mut d = [[0.0; 6]; 6];
    let mut bodies: Vec<[[F3; 2]; 6]> = Vec::new();
    let mut ext = [[[0.0; 3]; 2]; 6];
    for (k, t) in robot.free.iter().enumerate() {
        let (p, r) = m.along(*t).curve();
        let ev = evaluate(robot, p, r)?;
        if k == 0 {
            bodies = vec![[[[0.0; 3]; 2]; 6]; ev.bodies.len()];
        }
        for (i, row) in d.iter_mut().enumerate() {
            row[k] = ev.q[i].c1;
        }
        for (jb, b) in bodies.iter_mut().zip(&ev.bodies) {
            let kin = body_kin(b);
            jb[k] = [kin.vel, kin.omega];
        }
        ext[k] = [v_c1(ev.wrench_point), omega_of(ev.platform_r)];
    }
    Ok(Jacobians { d, bodies, ext })
}

/// Inverse dynamics by virtual work keeping only the bodies `keep` accepts
/// and, if `external`, the external wrench.
pub fn inverse_dynamics_terms(
    robot: &OracleRobot,
    s: &[f64; 18],
    keep: &dyn Fn(BodyTag) -> bool,
    external: bool,
) -> Result<Solution, OracleFail> {
    if s.iter().any(|x| !x.is_finite()) {
        return Err(OracleFail::NonFinite);
    }
    let m = Motion::from_state(s);
    let (p, r) = m.curve();
    let ev = evaluate(robot, p, r)?;
    let jac = jacobians(robot, &m)?;
    let g = robot.gravity;
    let mut w = [0.0; 6];
    for (b, jb) in ev.bodies.iter().zip(&jac.bodies) {
        if !keep(b.tag) {
            continue;
        }
        let kin = body_kin(b);
        let f = f_scale(f_sub(kin.acc, g), b.mass);
        let iw = world_inertia(kin.rot, b.inertia);
        let n = f_add(
            f_mv(iw, kin.domega),
            f_cross(kin.omega, f_mv(iw, kin.omega)),
        );
        for (wk, col) in w.iter_mut().zip(jb) {
            *wk += f_dot(f, col[0]) + f_dot(n, col[1]);
        }
    }
    if external {
        for (wk, col) in w.iter_mut().zip(&jac.ext) {
            *wk -= f_dot(robot.wrench_force, col[0]) + f_dot(robot.wrench_moment, col[1]);
        }
    }
    let n = robot.free.len();
    let dt = nalgebra::DMatrix::from_fn(n, n, |i, k| jac.d[k][i]);
    let rhs = nalgebra::DVector::from_column_slice(&w[..n]);
    let tau_v = dt
        .lu()
        .solve(&rhs)
        .expect("oracle: D^T is singular at this pose");
    let mut sol = Solution {
        q: ev.q.map(|x| x.c0),
        qd: ev.q.map(|x| x.d1()),
        tau_rigid: [0.0; 6],
        tau: [0.0; 6],
        d: jac.d,
    };
    for i in 0..n {
        let leg = &robot.legs[i];
        sol.tau_rigid[i] = tau_v[i];
        sol.tau[i] = tau_v[i] + leg.viscous * sol.qd[i] + leg.coulomb * sign0(sol.qd[i]);
    }
    Ok(sol)
}

/// Full inverse dynamics: every body, the external wrench and friction.
pub fn inverse_dynamics(robot: &OracleRobot, s: &[f64; 18]) -> Result<Solution, OracleFail> {
    inverse_dynamics_terms(robot, s, &|_| true, true)
}

/// Friction force of every leg at actuator rates `qd`.
pub fn friction(robot: &OracleRobot, qd: &[f64; 6]) -> [f64; 6] {
    let mut f = [0.0; 6];
    for (i, leg) in robot.legs.iter().enumerate() {
        f[i] = leg.viscous * qd[i] + leg.coulomb * sign0(qd[i]);
    }
    f
}

/// Energy rates along a state, all from jets of scalar functions of time.
#[derive(Clone, Copy, Debug)]
pub struct Power {
    /// `dE/dt`, `E` = kinetic + potential energy of every body.
    pub de_dt: f64,
    /// Power of the external wrench, `F . v_at + M . w`.
    pub p_ext: f64,
    /// A magnitude for relative comparisons: the sum of the absolute
    /// rates of every energy term.
    pub scale: f64,
}

pub fn power(robot: &OracleRobot, s: &[f64; 18]) -> Result<Power, OracleFail> {
    let m = Motion::from_state(s);
    let (p, r) = m.curve();
    let ev = evaluate(robot, p, r)?;
    let g = v_cst(robot.gravity);
    let mut de = 0.0;
    let mut scale = 0.0;
    for b in &ev.bodies {
        let cd = v_deriv(b.c);
        let kin_t = v_dot(cd, cd) * (0.5 * b.mass);
        let rd = m_deriv(b.r);
        let om = vee_j(m_mul(rd, m_t(b.r)));
        let iw = m_mul(b.r, m_mul(m_cst(b.inertia), m_t(b.r)));
        let kin_r = v_dot(om, m_vec(iw, om)) * 0.5;
        let pot = v_dot(g, b.c) * (-b.mass);
        let e = kin_t + kin_r + pot;
        de += e.c1;
        scale += kin_t.c1.abs() + kin_r.c1.abs() + pot.c1.abs();
        assert!(e.c1.is_finite(), "energy rate not finite");
    }
    let om_p = omega_of(ev.platform_r);
    let p_ext = f_dot(robot.wrench_force, v_c1(ev.wrench_point)) + f_dot(robot.wrench_moment, om_p);
    scale += p_ext.abs();
    Ok(Power {
        de_dt: de,
        p_ext,
        scale,
    })
}

/// The actuated joint variables at a plain pose (closed form, no rates).
pub fn q_at(robot: &OracleRobot, p: F3, r: F33) -> Result<[f64; 6], OracleFail> {
    let ev = evaluate(robot, v_cst(p), m_cst(r))?;
    Ok(ev.q.map(|x| x.c0))
}

/// Whether every `q_i` lies inside its leg's `stroke` (if any).
pub fn within_strokes(robot: &OracleRobot, q: &[f64; 6]) -> bool {
    robot.legs.iter().zip(q).all(|(leg, &qi)| match leg.stroke {
        Some([lo, hi]) => lo <= qi && qi <= hi,
        None => true,
    })
}
