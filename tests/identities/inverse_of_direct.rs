//! Direct and inverse models are each other's inverse.

use super::*;

fn round_trips(kind: Kind, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..8 {
        let spec = random_robot(&mut rng, kind, FULL);
        let robot = spec.robot();
        let rho = spec.radius;
        for _ in 0..4 {
            let s = random_state(&mut rng, &spec, &robot, false);
            // direct(inverse(state)) = the state's acceleration.
            let t = inverse_dynamics(&robot, &s);
            assert_eq!(t.status, Status::Ok);
            let d = direct_dynamics(&robot, &s, &t.tau);
            assert_eq!(d.status, Status::Ok);
            let a = accel_of(&s);
            let scaled = |x: &[f64]| -> Vec<f64> {
                (0..6)
                    .map(|k| if k < 3 { x[k] } else { x[k] * rho })
                    .collect()
            };
            let expected = scaled(a.as_slice());
            assert_close(
                &scaled(&d.acceleration),
                &expected,
                inf_norm(&expected),
                REL,
                &format!("{kind:?}: direct(inverse(state)) vs the state's [a; rho dw]"),
            );
            // inverse(direct(tau)) = tau, for efforts unrelated to any motion.
            let tau0: [f64; 6] =
                std::array::from_fn(|i| t.tau[i] + u(&mut rng, -1.0, 1.0) * inf_norm(&t.tau));
            let d = direct_dynamics(&robot, &s, &tau0);
            assert_eq!(d.status, Status::Ok);
            let back = inverse_dynamics(
                &robot,
                &with_motion(&s, &twist_of(&s), &V6::from(d.acceleration)),
            );
            assert_eq!(back.status, Status::Ok);
            assert_close(
                &back.tau,
                &tau0,
                inf_norm(&tau0),
                REL,
                &format!("{kind:?}: inverse(direct(tau)) vs tau"),
            );
        }
    }
}

#[test]
fn direct_and_inverse_round_trip_ups() {
    round_trips(Kind::Ups, 401);
}

#[test]
fn direct_and_inverse_round_trip_rus() {
    round_trips(Kind::Rus, 402);
}

#[test]
fn direct_and_inverse_round_trip_pus() {
    round_trips(Kind::Pus, 403);
}

#[test]
fn direct_and_inverse_round_trip_rus_tilted() {
    round_trips(Kind::RusTilted, 404);
}

/// The direct model uses the pose and twist only: the state's own
/// accelerations do not change its answer.
#[test]
fn direct_dynamics_ignores_the_state_acceleration() {
    let mut rng = ChaCha8Rng::seed_from_u64(404);
    let spec = random_robot(&mut rng, Kind::Ups, FULL);
    let robot = spec.robot();
    let s = random_state(&mut rng, &spec, &robot, false);
    let tau0 = [1.0, -2.0, 3.0, 0.5, 0.0, -1.0];
    let a = direct_dynamics(&robot, &s, &tau0);
    let b = direct_dynamics(&robot, &with_motion(&s, &twist_of(&s), &V6::zeros()), &tau0);
    assert_eq!(a.status, Status::Ok);
    assert_eq!(a.acceleration, b.acceleration);
}
