//! Checks of the oracle on its own, without the engine: the jets against
//! finite differences, statics against the two-force-member equilibrium of
//! the platform, the virtual-work forces against the energy balance, `D`
//! against finite differences of the closed-form geometry, and Tsai's
//! published static example.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::generate::{random_robot, random_state, Kind};
use super::jet::*;
use super::model::*;
use super::robot::{LegKind, OracleRobot};

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Random (robot, state) pairs of one kind.
fn samples(kind: Kind, seed: u64, robots: usize, states: usize) -> Vec<(OracleRobot, [f64; 18])> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for _ in 0..robots {
        let g = random_robot(&mut rng, kind);
        let robot = OracleRobot::parse(&g.toml).expect("generated robot parses");
        for _ in 0..states {
            let s = random_state(&mut rng, &robot, &g.nominal, false);
            out.push((robot.clone(), s));
        }
    }
    out
}

/// First and second derivatives at 0 of a vector function by central
/// differences with steps `h`, `h/2` and `h/4`, Richardson-extrapolated
/// twice (the `h^2` and `h^4` terms of their error removed, error
/// `O(h^6)`): near a crank's dead point a leg's angle has large higher
/// derivatives, and one extrapolation (`O(h^4)`) is then no more accurate
/// than some 1e-6 relative.
fn richardson(f: &dyn Fn(f64) -> Vec<f64>, h: f64) -> (Vec<f64>, Vec<f64>) {
    let f0 = f(0.0);
    let cd = |h: f64| {
        let (fp, fm) = (f(h), f(-h));
        let d1: Vec<f64> = (0..f0.len()).map(|j| (fp[j] - fm[j]) / (2.0 * h)).collect();
        let d2: Vec<f64> = (0..f0.len())
            .map(|j| (fp[j] - 2.0 * f0[j] + fm[j]) / (h * h))
            .collect();
        (d1, d2)
    };
    // `(k a_fine - a_coarse) / (k - 1)` removes the term of order
    // `log2(k)` of a step halved.
    let ex = |k: f64, coarse: &[f64], fine: &[f64]| -> Vec<f64> {
        coarse
            .iter()
            .zip(fine)
            .map(|(a, b)| (k * b - a) / (k - 1.0))
            .collect()
    };
    let ((a1, a2), (b1, b2), (c1, c2)) = (cd(h), cd(0.5 * h), cd(0.25 * h));
    let (ab1, bc1) = (ex(4.0, &a1, &b1), ex(4.0, &b1, &c1));
    let (ab2, bc2) = (ex(4.0, &a2, &b2), ex(4.0, &b2, &c2));
    (ex(16.0, &ab1, &bc1), ex(16.0, &ab2, &bc2))
}

/// A nontrivial composite of every jet operation, as a function of `t`.
fn composite(t: Jet) -> Jet {
    let a = (t * 0.7 + 0.3).sin() * (t * t + 2.0).sqrt();
    let b = (t * 1.3 - 0.2).cos() / (t * 0.5 + 1.5);
    let c = a.atan2(b - 0.4);
    let d = (t * 0.25 + 0.1).acos();
    c * d + a / b - (t * 3.0).sin() * (-t + 1.2).cos()
}

#[test]
fn oracle_jet_derivatives_match_finite_differences() {
    let h = 1e-4;
    for &t0 in &[-0.9, -0.3, 0.0, 0.4, 1.1] {
        let j = composite(Jet::new(t0, 1.0, 0.0));
        let f = |t: f64| composite(Jet::cst(t)).c0;
        let d1 = (f(t0 + h) - f(t0 - h)) / (2.0 * h);
        let d2 = (f(t0 + h) - 2.0 * f(t0) + f(t0 - h)) / (h * h);
        assert!((j.c0 - f(t0)).abs() < 1e-15 * (1.0 + f(t0).abs()));
        assert!(
            (j.d1() - d1).abs() < 1e-6 * (1.0 + d1.abs()),
            "t0 {t0}: {} vs {d1}",
            j.d1()
        );
        assert!(
            (j.d2() - d2).abs() < 1e-6 * (1.0 + d2.abs()),
            "t0 {t0}: {} vs {d2}",
            j.d2()
        );
    }
}

/// Along the exact motion curve (full exponential, not the truncated jet),
/// the jets' q, qd, qdd, body COM velocities and accelerations and body
/// angular velocities and accelerations equal central finite differences.
#[test]
fn oracle_motion_jets_match_finite_differences_along_the_exact_curve() {
    for (ki, kind) in Kind::ALL.into_iter().enumerate() {
        for (robot, s) in samples(kind, 100 + ki as u64, 10, 3) {
            let m = Motion::from_state(&s);
            let (p, r) = m.curve();
            let ev = evaluate(&robot, p, r).unwrap();
            let at = |t: f64| {
                let (p, r) = m.pose_at(t);
                evaluate(&robot, v_cst(p), m_cst(r)).unwrap()
            };
            // Central differences of q and of every body's centre of mass,
            // Richardson-extrapolated (error O(h^4)).
            let sample = |t: f64| {
                let e = at(t);
                let mut v: Vec<f64> = e.q.iter().map(|x| x.c0).collect();
                for b in &e.bodies {
                    v.extend_from_slice(&v_c0(b.c));
                }
                v
            };
            let (fd1, fd2) = richardson(&sample, 1e-3);
            let mut jet1: Vec<f64> = ev.q.iter().map(|x| x.d1()).collect();
            let mut jet2: Vec<f64> = ev.q.iter().map(|x| x.d2()).collect();
            for b in &ev.bodies {
                let kin = body_kin(b);
                jet1.extend_from_slice(&kin.vel);
                jet2.extend_from_slice(&kin.acc);
            }
            for j in 0..fd1.len() {
                let what = if j < 6 { "q" } else { "body centre of mass" };
                let tol = 1e-6 * (1.0 + fd1[j].abs());
                assert!(
                    (jet1[j] - fd1[j]).abs() < tol,
                    "{kind:?} {what} {j}: rate {} vs {}",
                    jet1[j],
                    fd1[j]
                );
                let tol = 1e-6 * (1.0 + fd2[j].abs());
                assert!(
                    (jet2[j] - fd2[j]).abs() < tol,
                    "{kind:?} {what} {j}: acc {} vs {}",
                    jet2[j],
                    fd2[j]
                );
            }
            for (b, body) in ev.bodies.iter().enumerate() {
                let kin = body_kin(body);
                // omega(t) = vee(Rdot R^T) by an inner difference, then its
                // derivative by an outer one.
                let omega_fd = |t: f64| {
                    let hi = 1e-5;
                    let (rp, r0, rm) = (
                        m_coef(at(t + hi).bodies[b].r, 0),
                        m_coef(at(t).bodies[b].r, 0),
                        m_coef(at(t - hi).bodies[b].r, 0),
                    );
                    let rd = f_mscale(f_madd(rp, f_mscale(rm, -1.0)), 0.5 / hi);
                    f_vee(f_mm(rd, f_mt(r0)))
                };
                // Richardson extrapolation of the outer central difference,
                // twice as in `richardson`.
                let ho = 1e-3;
                let w0 = omega_fd(0.0);
                let cd = |h: f64| {
                    let (wp, wm) = (omega_fd(h), omega_fd(-h));
                    [0, 1, 2].map(|k| (wp[k] - wm[k]) / (2.0 * h))
                };
                let (c1, c2, c3) = (cd(ho), cd(0.5 * ho), cd(0.25 * ho));
                for k in 0..3 {
                    let (c12, c23) = ((4.0 * c2[k] - c1[k]) / 3.0, (4.0 * c3[k] - c2[k]) / 3.0);
                    let dw = (16.0 * c23 - c12) / 15.0;
                    let tol = 1e-5 * (1.0 + max_abs(&[w0[k], dw]));
                    assert!(
                        (kin.omega[k] - w0[k]).abs() < tol,
                        "{kind:?} body {b} omega"
                    );
                    assert!(
                        (kin.domega[k] - dw).abs() < tol,
                        "{kind:?} body {b} domega {:?} vs {dw} (omega {:?} vs {w0:?})",
                        kin.domega,
                        kin.omega
                    );
                }
            }
            // The platform's own rates are exactly the state's.
            let kin = body_kin(&ev.bodies[0]);
            for k in 0..3 {
                assert!((kin.omega[k] - m.w[k]).abs() < 1e-14 * (1.0 + m.w[k].abs()));
                assert!((kin.domega[k] - m.dw[k]).abs() < 1e-13 * (1.0 + m.dw[k].abs()));
            }
        }
    }
}

/// Statics with the platform (and payload) as the only massive bodies,
/// against an independent formulation: every leg is then a two-force
/// member, so the platform is in equilibrium under six line forces
/// `f_i w_i` through `B_i` (rod direction `w_i`), its weight and the
/// external wrench; the drive then holds `tau_i = f_i` (UPS),
/// `f_i a.((C_i - A_i) x w_i)` (RUS) or `f_i w_i.e_i` (PUS). Also
/// `D^T tau` equals the weight-and-load wrench directly.
#[test]
fn oracle_platform_statics_match_two_force_member_equilibrium() {
    for (ki, kind) in Kind::ALL.into_iter().enumerate() {
        for (robot, mut s) in samples(kind, 200 + ki as u64, 20, 2) {
            for x in s.iter_mut().skip(6) {
                *x = 0.0;
            }
            let sol = inverse_dynamics_terms(
                &robot,
                &s,
                &|t| matches!(t, BodyTag::Platform | BodyTag::Payload),
                true,
            )
            .unwrap();
            let m = Motion::from_state(&s);
            let (p, r) = (m.p, m.r0);
            let g = robot.gravity;
            // The wrench (about P's origin) the legs must supply.
            let mut need = [0.0; 6];
            let mut load = |force: F3, point: F3, moment: F3| {
                let arm = f_mv(r, point);
                let mo = f_add(f_cross(arm, force), moment);
                for k in 0..3 {
                    need[k] -= force[k];
                    need[k + 3] -= mo[k];
                }
            };
            load(
                f_scale(g, robot.platform.mass),
                robot.platform.com,
                [0.0; 3],
            );
            if let Some(pl) = &robot.payload {
                load(f_scale(g, pl.mass), pl.com, [0.0; 3]);
            }
            load(robot.wrench_force, robot.wrench_at, robot.wrench_moment);
            // D^T tau = that wrench.
            let scale = max_abs(&need);
            for (k, nk) in need.iter().enumerate() {
                let dt: f64 = (0..6).map(|i| sol.d[i][k] * sol.tau_rigid[i]).sum();
                assert!((dt - nk).abs() < 1e-10 * scale, "{kind:?} D^T tau");
            }
            // Line forces from plain f64 geometry.
            let q = q_at(&robot, p, r).unwrap();
            let mut lines = nalgebra::Matrix6::zeros();
            let mut gain = [0.0; 6];
            for (i, leg) in robot.legs.iter().enumerate() {
                let bpt = f_add(p, f_mv(r, leg.platform));
                let (w, gi) = match &leg.kind {
                    LegKind::Ups { base, .. } => (f_unit(f_sub(bpt, *base)), 1.0),
                    LegKind::Rus {
                        base,
                        axis,
                        crank_zero,
                        crank_length,
                        ..
                    } => {
                        let a = f_unit(*axis);
                        let e0 = f_unit(f_sub(*crank_zero, f_scale(a, f_dot(*crank_zero, a))));
                        let c = f_add(f_scale(e0, q[i].cos()), f_scale(f_cross(a, e0), q[i].sin()));
                        let arm = f_scale(c, *crank_length);
                        let w = f_unit(f_sub(bpt, f_add(*base, arm)));
                        (w, f_dot(a, f_cross(arm, w)))
                    }
                    LegKind::Pus { base, rail, .. } => {
                        let e = f_unit(*rail);
                        let w = f_unit(f_sub(bpt, f_add(*base, f_scale(e, q[i]))));
                        (w, f_dot(w, e))
                    }
                };
                let mo = f_cross(f_sub(bpt, p), w);
                for k in 0..3 {
                    lines[(k, i)] = w[k];
                    lines[(k + 3, i)] = mo[k];
                }
                gain[i] = gi;
            }
            let f = lines
                .lu()
                .solve(&nalgebra::Vector6::from_column_slice(&need))
                .unwrap();
            let tau_static: Vec<f64> = (0..6).map(|i| f[i] * gain[i]).collect();
            let tscale = max_abs(&tau_static);
            for (i, ts) in tau_static.iter().enumerate() {
                assert!(
                    (sol.tau_rigid[i] - ts).abs() < 1e-9 * tscale,
                    "{kind:?} leg {i}: virtual work {} vs statics {}",
                    sol.tau_rigid[i],
                    ts
                );
            }
        }
    }
}

/// Power balance inside the oracle: `sum tau_i qd_i` (no friction) equals
/// `dE/dt - P_ext`, with `E` the total kinetic plus potential energy of all
/// bodies, differentiated exactly as a jet.
#[test]
fn oracle_power_balance() {
    let mut worst: f64 = 0.0;
    for (ki, kind) in Kind::ALL.into_iter().enumerate() {
        for (robot, s) in samples(kind, 300 + ki as u64, 30, 4) {
            let sol = inverse_dynamics(&robot, &s).unwrap();
            let pw = power(&robot, &s).unwrap();
            let lhs: f64 = (0..6).map(|i| sol.tau_rigid[i] * sol.qd[i]).sum();
            let rhs = pw.de_dt - pw.p_ext;
            let scale = pw.scale
                + (0..6)
                    .map(|i| (sol.tau_rigid[i] * sol.qd[i]).abs())
                    .sum::<f64>();
            let rel = (lhs - rhs).abs() / scale;
            worst = worst.max(rel);
            assert!(rel < 1e-11, "{kind:?}: {lhs} vs {rhs} (scale {scale})");
        }
    }
    eprintln!("oracle power balance: worst relative residual {worst:.2e}");
}

/// `D = dq/dX` against central differences of the closed-form `q` over the
/// six unit platform displacements (`R = Exp(h [e_k]) R0` for the angular
/// ones).
#[test]
fn oracle_d_matrix_matches_finite_differences_of_q() {
    for (ki, kind) in Kind::ALL.into_iter().enumerate() {
        for (robot, s) in samples(kind, 400 + ki as u64, 20, 2) {
            let m = Motion::from_state(&s);
            let jac = jacobians(&robot, &m).unwrap();
            let h = 1e-6;
            let dmax = jac.d.iter().map(|r| max_abs(r)).fold(0.0, f64::max);
            for k in 0..6 {
                let disp = |sg: f64| {
                    let mut e = [0.0; 3];
                    e[k % 3] = sg * h;
                    if k < 3 {
                        q_at(&robot, f_add(m.p, e), m.r0).unwrap()
                    } else {
                        q_at(&robot, m.p, f_mm(exp_so3(e), m.r0)).unwrap()
                    }
                };
                let (qp, qm) = (disp(1.0), disp(-1.0));
                for i in 0..6 {
                    let fd = (qp[i] - qm[i]) / (2.0 * h);
                    assert!(
                        (jac.d[i][k] - fd).abs() < 1e-6 * dmax,
                        "{kind:?} D[{i}][{k}] = {} vs FD {fd}",
                        jac.d[i][k]
                    );
                }
            }
        }
    }
}

/// Tsai's 6-UPS example (L.-W. Tsai, "Solving the inverse dynamics of a
/// Stewart-Gough manipulator by the principle of virtual work", J. Mech.
/// Des. 122, 2000): the platform frame is at the platform's centre of mass.
pub const TSAI2000: &str = r#"
name = "tsai2000-oracle"
gravity = [0.0, 0.0, -9.80665]

[platform]
mass = 1.5
com = [0.0, 0.0, 0.0]
inertia = [[0.08, 0.0, 0.0], [0.0, 0.08, 0.0], [0.0, 0.0, 0.08]]

[[legs]]
kind = "UPS"
base = [-2.12, 1.374, 0.0]
platform = [0.17, 0.595, -0.4]
u_axis = [0.0, 0.0, 1.0]
cylinder = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }
rod = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }

[[legs]]
kind = "UPS"
base = [-2.38, 1.224, 0.0]
platform = [-0.6, 0.15, -0.4]
u_axis = [0.0, 0.0, 1.0]
cylinder = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }
rod = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }

[[legs]]
kind = "UPS"
base = [-2.38, -1.224, 0.0]
platform = [-0.6, -0.15, -0.4]
u_axis = [0.0, 0.0, 1.0]
cylinder = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }
rod = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }

[[legs]]
kind = "UPS"
base = [-2.12, -1.374, 0.0]
platform = [0.17, -0.595, -0.4]
u_axis = [0.0, 0.0, 1.0]
cylinder = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }
rod = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }

[[legs]]
kind = "UPS"
base = [0.0, -0.15, 0.0]
platform = [0.43, -0.445, -0.4]
u_axis = [0.0, 0.0, 1.0]
cylinder = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }
rod = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }

[[legs]]
kind = "UPS"
base = [0.0, 0.15, 0.0]
platform = [0.43, 0.445, -0.4]
u_axis = [0.0, 0.0, 1.0]
cylinder = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }
rod = { mass = 0.1, com = 0.5, inertia = [[0.00625, 0, 0], [0, 0.00625, 0], [0, 0, 0]] }
"#;

/// Tsai's example at rest at p = (-1.5, 0, 1), zero orientation: every
/// actuator force is 7.2154..7.2178 N in magnitude.
#[test]
fn oracle_tsai2000_static_forces() {
    let robot = OracleRobot::parse(TSAI2000).unwrap();
    let mut s = [0.0; 18];
    s[..3].copy_from_slice(&[-1.5, 0.0, 1.0]);
    let sol = inverse_dynamics(&robot, &s).unwrap();
    eprintln!(
        "tsai2000 oracle at rest: tau = {:?}, q = {:?}",
        sol.tau, sol.q
    );
    for (i, t) in sol.tau.iter().enumerate() {
        assert!(
            (7.2154..=7.2178).contains(&t.abs()),
            "leg {i}: |tau| = {} outside 7.2154..7.2178",
            t.abs()
        );
    }
}
