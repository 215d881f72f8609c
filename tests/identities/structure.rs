//! Structure of tau = A(X) dV + h(X, V).

use super::*;

/// `tau` is affine in the acceleration: `tau(a1) + tau(a2) - tau(0) = tau(a1 + a2)`.
#[test]
fn tau_is_affine_in_the_acceleration() {
    let mut rng = ChaCha8Rng::seed_from_u64(801);
    for kind in Kind::ALL {
        for _ in 0..5 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let twist = twist_of(&s);
                let a1 = accel_of(&random_state(&mut rng, &spec, &robot, false));
                let a2 = accel_of(&s);
                let at = |a: &V6| tau(&robot, &with_motion(&s, &twist, a));
                let (t1, t2, t0, t12) = (at(&a1), at(&a2), at(&V6::zeros()), at(&(a1 + a2)));
                let scale = t1.amax() + t2.amax() + t0.amax();
                assert_close(
                    (t1 + t2 - t0).as_slice(),
                    t12.as_slice(),
                    scale,
                    REL,
                    &format!("{kind:?}: tau(a1) + tau(a2) - tau(0) vs tau(a1 + a2)"),
                );
                let t3 = at(&(a1 * 2.5));
                assert_close(
                    (t0 + (t1 - t0) * 2.5).as_slice(),
                    t3.as_slice(),
                    scale * 2.5,
                    REL,
                    &format!("{kind:?}: tau(2.5 a1)"),
                );
            }
        }
    }
}

/// Without friction, the velocity terms are quadratic in the twist:
/// `tau(s V) - tau(0) = s^2 (tau(V) - tau(0))` at the same pose and
/// accelerations.
#[test]
fn velocity_terms_are_quadratic_without_friction() {
    let mut rng = ChaCha8Rng::seed_from_u64(802);
    for kind in Kind::ALL {
        for _ in 0..5 {
            let spec = random_robot(&mut rng, kind, LOADS);
            let robot = spec.robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let (twist, accel) = (twist_of(&s), accel_of(&s));
                let at = |k: f64| tau(&robot, &with_motion(&s, &(twist * k), &accel));
                let (t0, t1) = (at(0.0), at(1.0));
                let c = t1 - t0;
                for k in [-1.0, 0.5, 2.0, -3.0] {
                    let got = at(k) - t0;
                    let expected = c * (k * k);
                    assert_close(
                        got.as_slice(),
                        expected.as_slice(),
                        (t0.amax() + c.amax()) * k * k,
                        REL,
                        &format!("{kind:?}: velocity terms at {k} V"),
                    );
                }
            }
        }
    }
}

/// Friction adds `viscous qd + coulomb sign(qd)` to each actuator.
#[test]
fn friction_adds_viscous_and_coulomb_terms() {
    let mut rng = ChaCha8Rng::seed_from_u64(803);
    for kind in Kind::ALL {
        let bare = random_robot(&mut rng, kind, BARE);
        let mut rough = bare.clone();
        let mut coefficients = Vec::new();
        for leg in rough.legs.iter_mut() {
            leg.viscous = u(&mut rng, 0.0, 20.0);
            leg.coulomb = u(&mut rng, 0.0, 5.0);
            coefficients.push((leg.viscous, leg.coulomb));
        }
        let (robot, rough) = (bare.robot(), rough.robot());
        let s = random_state(&mut rng, &bare, &robot, false);
        let (a, b) = (inverse_dynamics(&robot, &s), inverse_dynamics(&rough, &s));
        let expected: Vec<f64> = (0..6)
            .map(|i| a.tau[i] + coefficients[i].0 * a.qd[i] + coefficients[i].1 * a.qd[i].signum())
            .collect();
        assert_close(
            &b.tau,
            &expected,
            inf_norm(&expected),
            REL,
            &format!("{kind:?}: friction"),
        );
        // At rest, sign(0) = 0: friction does nothing.
        let rest = State::at_rest(s.position, s.orientation);
        assert_eq!(
            tau(&robot, &rest),
            tau(&rough, &rest),
            "{kind:?}: friction at rest"
        );
    }
}

/// `M = J_r^{-T} A` is the Cartesian mass matrix: symmetric, positive
/// definite, and `V . J_r^{-T} (h(X, V) - h(X, 0)) = V^T (dM/dt) V / 2`
/// along the motion (power balance of the velocity terms; gravity and the
/// external wrench are in `h(X, 0)`). Without friction.
fn mass_matrix_and_power(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..5 {
        let spec = random_robot(&mut rng, kind, LOADS);
        let robot = spec.robot();
        for _ in 0..3 {
            let s = random_state(&mut rng, &spec, &robot, false);
            let twist = twist_of(&s);
            let mass = |st: &State| -> (M6, V6, V6) {
                let g = geometry(&robot, st);
                let (a, h) = actuator_space_model(&robot, &g, st);
                let (_, h0) =
                    actuator_space_model(&robot, &g, &State::at_rest(st.position, st.orientation));
                let jt = g.jacobian_inv.transpose();
                (jt * a, jt * h, jt * h0)
            };
            let (m, h, h0) = mass(&s);
            let asym = (m - m.transpose()).amax();
            assert!(
                asym <= REL * m.amax(),
                "{kind:?}: M not symmetric by {asym:.3e}\n{m}"
            );
            let sym = (m + m.transpose()) * 0.5;
            assert!(
                sym.cholesky().is_some(),
                "{kind:?}: M not positive definite\n{m}"
            );
            // dM/dt along X(t) = (p + v t, Exp(t w) R0), Richardson.
            let r0 = s.rotation();
            let m_at = |t: f64| {
                let (p, r) = moved(s.position, &r0, &twist, &V6::zeros(), t);
                mass(&pose(p, &r)).0
            };
            let fd = |h: f64| (m_at(h) - m_at(-h)) / (2.0 * h);
            let mdot = (fd(5e-4) * 4.0 - fd(1e-3)) / 3.0;
            let lhs = twist.dot(&(h - h0));
            let rhs = 0.5 * twist.dot(&(mdot * twist));
            let scale = twist.norm() * (h - h0).norm();
            worst = worst.max((lhs - rhs).abs() / scale);
            assert!(
                (lhs - rhs).abs() <= 1e-7 * scale,
                "{kind:?}: V . C = {lhs} but V^T dM/dt V / 2 = {rhs} (scale {scale:.3e})"
            );
        }
    }
    eprintln!("{kind:?}: worst |V.C - V^T dM/dt V/2| / (|V| |C|) = {worst:.2e}");
}

#[test]
fn mass_matrix_and_power_ups() {
    mass_matrix_and_power(Kind::Ups, 811);
}

#[test]
fn mass_matrix_and_power_rus() {
    mass_matrix_and_power(Kind::Rus, 812);
}

#[test]
fn mass_matrix_and_power_pus() {
    mass_matrix_and_power(Kind::Pus, 813);
}

#[test]
fn mass_matrix_and_power_rus_tilted() {
    mass_matrix_and_power(Kind::RusTilted, 814);
}

/// With zero gravity and no external wrench, a robot at rest (even with
/// friction and a payload) needs no effort at all.
#[test]
fn no_gravity_no_wrench_no_effort_at_rest() {
    let mut rng = ChaCha8Rng::seed_from_u64(821);
    for kind in Kind::ALL {
        let mut spec = random_robot(&mut rng, kind, FULL);
        spec.gravity = V3::zeros();
        spec.wrench = None;
        let robot = spec.robot();
        let s = random_state(&mut rng, &spec, &robot, true);
        let t = tau(&robot, &s);
        assert!(t.amax() == 0.0, "{kind:?}: {t:?}");
    }
}
