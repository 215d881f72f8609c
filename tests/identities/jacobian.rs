//! J_r^{-1} against finite differences of q(X).

use super::*;

/// Column k of `J_r^{-1}` is `dq/dt` along the unit twist `e_k`: translation
/// of `p`, or rotation `Exp(t skew(e_k)) R0` about the platform origin.
fn jacobian_inv_by_differences(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..6 {
        let spec = random_robot(&mut rng, kind, FULL);
        let robot = spec.robot();
        for _ in 0..3 {
            let s = random_state(&mut rng, &spec, &robot, true);
            let g = geometry(&robot, &s);
            let r0 = s.rotation();
            let scale = g.jacobian_inv.amax();
            for k in 0..6 {
                let mut e = V6::zeros();
                e[k] = 1.0;
                let (d1, _) = derivatives(
                    |t| {
                        let (p, r) = moved(s.position, &r0, &e, &V6::zeros(), t);
                        q_at(&robot, p, &r)
                    },
                    2e-4,
                    kind,
                );
                let col: Vec<f64> = g.jacobian_inv.column(k).iter().copied().collect();
                let err = inf_norm(&d1.iter().zip(&col).map(|(a, b)| a - b).collect::<Vec<_>>());
                worst = worst.max(err / scale);
                assert_close(
                    &col,
                    &d1,
                    scale,
                    1e-7,
                    &format!(
                        "{kind:?}: column {k} of J_r^-1 vs dq/dt along e_{k}\n{}",
                        spec.toml()
                    ),
                );
            }
        }
    }
    eprintln!("{kind:?}: worst |J_r^-1 - FD| / max|J_r^-1| = {worst:.2e}");
}

#[test]
fn jacobian_inv_is_the_derivative_of_q_ups() {
    jacobian_inv_by_differences(Kind::Ups, 101);
}

#[test]
fn jacobian_inv_is_the_derivative_of_q_rus() {
    jacobian_inv_by_differences(Kind::Rus, 102);
}

#[test]
fn jacobian_inv_is_the_derivative_of_q_pus() {
    jacobian_inv_by_differences(Kind::Pus, 103);
}

/// `J_p` is the inverse of `J_r^{-1}`.
#[test]
fn jacobian_is_the_inverse_of_jacobian_inv() {
    let mut rng = ChaCha8Rng::seed_from_u64(104);
    for kind in Kind::ALL {
        for _ in 0..5 {
            let spec = random_robot(&mut rng, kind, BARE);
            let robot = spec.robot();
            let s = random_state(&mut rng, &spec, &robot, true);
            let g = geometry(&robot, &s);
            let cond = g.jacobian_inv.amax() * g.jacobian.amax();
            let e = (g.jacobian_inv * g.jacobian - M6::identity()).amax();
            assert!(e < 1e-12 * cond, "{kind:?}: |J_r^-1 J_p - E| = {e:.3e}");
            assert!(g.condition.is_finite() && g.condition >= 1.0);
        }
    }
}
