//! Invariance under changes of frame and of description.

use super::*;

fn flip_xz_yz(i: &M3) -> M3 {
    let d = M3::from_diagonal(&V3::new(-1.0, -1.0, 1.0));
    d * i * d
}

/// The same robot described in a base frame moved by `(Q, t)`: every
/// base-frame point `x -> Q x + t`, every base-frame direction `d -> Q d`
/// (scaled by `k`, which the contract says does not matter), gravity and
/// the external force and couple turned by `Q`.
fn move_base(spec: &Spec, q: &M3, t: V3, k: f64) -> Spec {
    use random::LegSpec;
    let mut out = spec.clone();
    out.gravity = q * spec.gravity;
    if let Some(w) = &mut out.wrench {
        w.force = q * w.force;
        w.moment = q * w.moment;
    }
    for leg in &mut out.legs {
        leg.spec = match leg.spec {
            LegSpec::Ups {
                base,
                u_axis,
                cylinder,
                rod,
            } => LegSpec::Ups {
                base: q * base + t,
                u_axis: q * u_axis * k,
                cylinder,
                rod,
            },
            LegSpec::Rus {
                base,
                axis,
                crank_zero,
                u_axis,
                crank_length,
                rod_length,
                branch,
                crank,
                rod,
            } => LegSpec::Rus {
                base: q * base + t,
                axis: q * axis * k,
                crank_zero: q * crank_zero / k,
                // Crank-frame components: the base frame does not turn them.
                u_axis: u_axis.map(|u| u * k),
                crank_length,
                rod_length,
                branch,
                crank,
                rod,
            },
            LegSpec::Pus {
                base,
                rail,
                u_axis,
                rod_length,
                branch,
                slider_mass,
                rod,
            } => LegSpec::Pus {
                base: q * base + t,
                rail: q * rail / k,
                u_axis: q * u_axis * k,
                rod_length,
                branch,
                slider_mass,
                rod,
            },
        };
    }
    out
}

/// A random rotation.
fn random_rotation(rng: &mut ChaCha8Rng) -> M3 {
    exp_so3(u3(rng, 2.0))
}

/// The engine's answer does not depend on where the base frame is: moving
/// the whole robot and its motion by a rigid transformation (and rescaling
/// every direction) leaves q, qd and tau unchanged.
#[test]
fn base_frame_invariance() {
    let mut rng = ChaCha8Rng::seed_from_u64(901);
    for kind in Kind::ALL {
        for _ in 0..4 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            let q = random_rotation(&mut rng);
            let t = u3(&mut rng, 1.0);
            let moved_robot = move_base(&spec, &q, t, u(&mut rng, 0.3, 3.0)).robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let s2 = State {
                    position: q * s.position + t,
                    orientation: rpy_from_matrix(&(q * s.rotation())),
                    velocity: q * s.velocity,
                    angular_velocity: q * s.angular_velocity,
                    acceleration: q * s.acceleration,
                    angular_acceleration: q * s.angular_acceleration,
                };
                let (a, b) = (
                    inverse_dynamics(&robot, &s),
                    inverse_dynamics(&moved_robot, &s2),
                );
                assert_eq!(b.status, Status::Ok, "{kind:?}: moved base");
                let what = format!("{kind:?}: base frame moved by Q = {q:?}, t = {t:?}");
                assert_same_sample(&a, &b, kind, &what);
            }
        }
    }
}

/// `a` and `b` describe the same motion of the same robot: equal q
/// (RUS angles modulo 2 pi), qd and tau.
fn assert_same_sample(a: &InverseSample, b: &InverseSample, kind: Kind, what: &str) {
    let qs: Vec<f64> = (0..6).map(|i| dq(b.q[i], a.q[i], kind)).collect();
    assert_close(
        &qs,
        &[0.0; 6],
        inf_norm(&a.q).max(1.0),
        REL,
        &format!("{what}: q"),
    );
    assert_close(&b.qd, &a.qd, inf_norm(&a.qd), REL, &format!("{what}: qd"));
    assert_close(
        &b.tau,
        &a.tau,
        inf_norm(&a.tau),
        REL,
        &format!("{what}: tau"),
    );
}

/// The engine's answer does not depend on the choice of the platform frame:
/// a frame turned by `Qp` and moved to `c` (platform coordinates) changes
/// `b_i -> Qp^T (b_i - c)`, the centres of mass and the wrench's point
/// likewise, the inertias to `Qp^T I Qp`, and the pose to `p + R c`,
/// `R Qp` with the velocity and acceleration of the new origin.
#[test]
fn platform_frame_invariance() {
    let mut rng = ChaCha8Rng::seed_from_u64(902);
    for kind in Kind::ALL {
        for _ in 0..4 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            // A small turn keeps the new frame's roll-pitch-yaw far from
            // gimbal lock; the offset is a few cm.
            let qp = exp_so3(u3(&mut rng, 0.3));
            let c = u3(&mut rng, 0.05);
            let mut other = spec.clone();
            let to_new = |x: V3| qp.transpose() * (x - c);
            let turn = |i: &M3| qp.transpose() * i * qp;
            for leg in &mut other.legs {
                leg.platform = to_new(leg.platform);
            }
            other.platform.com = to_new(spec.platform.com);
            other.platform.inertia = turn(&spec.platform.inertia);
            if let Some(p) = &mut other.payload {
                p.com = to_new(p.com);
                p.inertia = turn(&p.inertia);
            }
            if let Some(w) = &mut other.wrench {
                w.at = to_new(w.at);
            }
            let other = other.robot();
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let r = s.rotation();
                let rc = r * c;
                let (w, dw) = (s.angular_velocity, s.angular_acceleration);
                let s2 = State {
                    position: s.position + rc,
                    orientation: rpy_from_matrix(&(r * qp)),
                    velocity: s.velocity + w.cross(&rc),
                    acceleration: s.acceleration + dw.cross(&rc) + w.cross(&w.cross(&rc)),
                    ..s
                };
                let (a, b) = (inverse_dynamics(&robot, &s), inverse_dynamics(&other, &s2));
                assert_eq!(b.status, Status::Ok, "{kind:?}: other platform frame");
                let what = format!("{kind:?}: platform frame turned by {qp:?} and moved to {c:?}");
                assert_same_sample(&a, &b, kind, &what);
            }
        }
    }
}

/// Reversing a U-joint's first axis flips the leg frame's x and y axes, so
/// the same physical leg bodies have the opposite xz and yz products of
/// inertia in the file: reversing both describes the same robot (UPS and
/// PUS, whose `u_axis` is free).
#[test]
fn reversed_u_axis_with_flipped_products_is_the_same_robot() {
    use random::LegSpec;
    let mut rng = ChaCha8Rng::seed_from_u64(903);
    for kind in [Kind::Ups, Kind::Pus] {
        for _ in 0..4 {
            let spec = random_robot(&mut rng, kind, FULL);
            let robot = spec.robot();
            let mut other = spec.clone();
            let mut only_axis = spec.clone();
            for (leg, bare) in other.legs.iter_mut().zip(only_axis.legs.iter_mut()) {
                match &mut leg.spec {
                    LegSpec::Ups {
                        u_axis,
                        cylinder,
                        rod,
                        ..
                    } => {
                        *u_axis *= -0.6;
                        cylinder.inertia = flip_xz_yz(&cylinder.inertia);
                        rod.inertia = flip_xz_yz(&rod.inertia);
                    }
                    LegSpec::Pus { u_axis, rod, .. } => {
                        *u_axis *= -0.6;
                        rod.inertia = flip_xz_yz(&rod.inertia);
                    }
                    LegSpec::Rus { .. } => unreachable!(),
                }
                if let LegSpec::Ups { u_axis, .. } | LegSpec::Pus { u_axis, .. } = &mut bare.spec {
                    *u_axis *= -1.0;
                }
            }
            let (other, only_axis) = (other.robot(), only_axis.robot());
            let mut differs: f64 = 0.0;
            for _ in 0..3 {
                let s = random_state(&mut rng, &spec, &robot, false);
                let (a, b) = (inverse_dynamics(&robot, &s), inverse_dynamics(&other, &s));
                assert_eq!(b.status, Status::Ok);
                let what = format!("{kind:?}: reversed u_axis, flipped products");
                assert_close(&b.q, &a.q, inf_norm(&a.q), REL, &format!("{what}: q"));
                assert_close(&b.qd, &a.qd, inf_norm(&a.qd), REL, &format!("{what}: qd"));
                assert_close(
                    &b.tau,
                    &a.tau,
                    inf_norm(&a.tau),
                    REL,
                    &format!("{what}: tau"),
                );
                let c = inverse_dynamics(&only_axis, &s);
                let d: Vec<f64> = (0..6).map(|i| c.tau[i] - a.tau[i]).collect();
                differs = differs.max(inf_norm(&d) / inf_norm(&a.tau));
            }
            // The sign is data: reversing the axis alone changes the robot.
            assert!(
                differs > 1e-6,
                "{kind:?}: reversing u_axis alone changed nothing ({differs:.2e})"
            );
        }
    }
}
