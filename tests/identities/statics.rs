//! Statics.

use super::*;

/// At rest, a mass `dm` added to the platform at its centre of mass `c`
/// changes tau by `J_p^T [-dm g; (R c) x (-dm g)]`, and an external wrench
/// by `-J_p^T [f; (R at) x f + m]`.
#[test]
fn statics_project_through_the_jacobian_transpose() {
    let mut rng = ChaCha8Rng::seed_from_u64(301);
    for kind in Kind::ALL {
        for _ in 0..6 {
            let spec = random_robot(&mut rng, kind, FULL);
            let base = Spec {
                wrench: None,
                ..spec.clone()
            };
            let robot = base.robot();
            let mut heavier = base.clone();
            let dm = u(&mut rng, 0.5, 3.0);
            heavier.platform.mass += dm;
            let heavier = heavier.robot();
            let w = Wrench {
                force: u3(&mut rng, 20.0),
                at: u3(&mut rng, 0.2),
                moment: u3(&mut rng, 5.0),
            };
            let loaded = Spec {
                wrench: Some(w),
                ..base.clone()
            }
            .robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &base, &robot, true);
                let g = geometry(&robot, &s);
                let r = s.rotation();
                let t0 = tau(&robot, &s);
                let force = -base.gravity * dm;
                let moment = (r * base.platform.com).cross(&force);
                let weight = V6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
                let expected = g.jacobian.transpose() * weight;
                let got = tau(&heavier, &s) - t0;
                assert_close(
                    got.as_slice(),
                    expected.as_slice(),
                    expected.amax(),
                    REL,
                    &format!("{kind:?}: tau(m + dm) - tau(m) vs J_p^T weight"),
                );
                let m = (r * w.at).cross(&w.force) + w.moment;
                let ext = V6::new(w.force.x, w.force.y, w.force.z, m.x, m.y, m.z);
                let expected = -(g.jacobian.transpose() * ext);
                let got = tau(&loaded, &s) - t0;
                assert_close(
                    got.as_slice(),
                    expected.as_slice(),
                    expected.amax(),
                    REL,
                    &format!("{kind:?}: tau(wrench) - tau(none) vs -J_p^T wrench"),
                );
            }
        }
    }
}

/// A payload `dm` at `c` acts at rest like the same mass added to the
/// platform's: `J_p^T [-dm g; (R c) x (-dm g)]`.
#[test]
fn payload_weight_projects_through_the_jacobian_transpose() {
    let mut rng = ChaCha8Rng::seed_from_u64(302);
    for kind in Kind::ALL {
        for _ in 0..4 {
            let mut spec = random_robot(&mut rng, kind, FULL);
            spec.payload = None;
            let robot = spec.robot();
            let mut with = spec.clone();
            let dm = u(&mut rng, 0.2, 3.0);
            let c = u3(&mut rng, 0.15);
            with.payload = Some(random::Rigid {
                mass: dm,
                com: c,
                inertia: M3::from_diagonal(&V3::new(0.01, 0.012, 0.015)),
            });
            let with = with.robot();
            let s = random_state(&mut rng, &spec, &robot, true);
            let g = geometry(&robot, &s);
            let force = -spec.gravity * dm;
            let moment = (s.rotation() * c).cross(&force);
            let weight = V6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
            let expected = g.jacobian.transpose() * weight;
            let got = tau(&with, &s) - tau(&robot, &s);
            assert_close(
                got.as_slice(),
                expected.as_slice(),
                expected.amax(),
                REL,
                &format!("{kind:?}: payload weight"),
            );
        }
    }
}
