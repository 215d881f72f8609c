//! Joint rates and accelerations.

use super::*;

/// `qd` of the inverse model is `J_r^{-1} V` (exactly) and the derivative
/// of the engine's `q` along the motion; the actuated joint accelerations of
/// the legs' kinematics are its second derivative.
fn joint_rates(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..6 {
        let spec = random_robot(&mut rng, kind, FULL);
        let robot = spec.robot();
        for _ in 0..3 {
            let s = random_state(&mut rng, &spec, &robot, false);
            let g = geometry(&robot, &s);
            let (twist, accel) = (twist_of(&s), accel_of(&s));
            let out = inverse_dynamics(&robot, &s);
            assert_eq!(out.status, Status::Ok);
            let jv = g.jacobian_inv * twist;
            for i in 0..6 {
                let bound: f64 = (0..6)
                    .map(|k| (g.jacobian_inv[(i, k)] * twist[k]).abs())
                    .sum();
                assert!(
                    (out.qd[i] - jv[i]).abs() <= 1e-12 * bound,
                    "{kind:?}: qd[{i}] = {} but (J_r^-1 V)[{i}] = {}",
                    out.qd[i],
                    jv[i]
                );
            }
            let r0 = s.rotation();
            let (d1, d2) = derivatives(
                |t| {
                    let (p, r) = moved(s.position, &r0, &twist, &accel, t);
                    q_at(&robot, p, &r)
                },
                3e-4,
                kind,
            );
            assert_close(
                &out.qd,
                &d1,
                inf_norm(&out.qd),
                1e-7,
                &format!("{kind:?}: qd vs dq/dt"),
            );
            let qdd: Vec<f64> = (0..6)
                .map(|i| {
                    let leg = &robot.legs[i];
                    let (vb, ab) = g.attachment_motion(&s, i);
                    g.legs[i].joint_motion(&leg.chain, &vb, &ab).qdd[leg.chain.actuated]
                })
                .collect();
            assert_close(
                &qdd,
                &d2,
                inf_norm(&qdd),
                1e-6,
                &format!("{kind:?}: qdd vs d2q/dt2"),
            );
        }
    }
}

#[test]
fn joint_rates_ups() {
    joint_rates(Kind::Ups, 201);
}

#[test]
fn joint_rates_rus() {
    joint_rates(Kind::Rus, 202);
}

#[test]
fn joint_rates_pus() {
    joint_rates(Kind::Pus, 203);
}
