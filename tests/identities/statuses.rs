//! Statuses.

use super::*;

/// One UPS leg: base point, platform point, first U-joint axis, stroke.
type UpsLeg = (V3, V3, V3, Option<[f64; 2]>);

fn fmt3(x: V3) -> String {
    format!("[{:?}, {:?}, {:?}]", x.x, x.y, x.z)
}

/// A 6-UPS robot file from its legs.
fn ups_toml(legs: &[UpsLeg]) -> String {
    let mut s = String::from(
        "name = \"status\"\n[platform]\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\n\
         inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.02]]\n",
    );
    for (base, platform, u_axis, stroke) in legs {
        s.push_str(&format!(
            "\n[[legs]]\nkind = \"UPS\"\nbase = {}\nplatform = {}\nu_axis = {}\n",
            fmt3(*base),
            fmt3(*platform),
            fmt3(*u_axis)
        ));
        if let Some([lo, hi]) = stroke {
            s.push_str(&format!("stroke = [{lo:?}, {hi:?}]\n"));
        }
        s.push_str(
            "[legs.cylinder]\nmass = 0.1\ncom = 0.1\ninertia = [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-6]]\n\
             [legs.rod]\nmass = 0.05\ncom = 0.1\ninertia = [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-6]]\n",
        );
    }
    s
}

/// A seed-like hexapod: base joints on radius 0.5 in pairs 30 degrees apart,
/// platform joints on radius 0.3 in pairs 90 degrees apart, U-joint axes
/// tangent to the base circle.
fn hexapod_legs(stroke: Option<[f64; 2]>) -> Vec<UpsLeg> {
    let d = std::f64::consts::PI / 180.0;
    (0..6)
        .map(|i| {
            let j = (i / 2) as f64 * 120.0;
            let s = if i % 2 == 0 { -1.0 } else { 1.0 };
            let (tb, tp) = ((j + s * 15.0) * d, (j + s * 45.0) * d);
            let base = V3::new(0.5 * tb.cos(), 0.5 * tb.sin(), 0.0);
            let platform = V3::new(0.3 * tp.cos(), 0.3 * tp.sin(), 0.0);
            let u_axis = V3::new(-tb.sin(), tb.cos(), 0.0);
            (base, platform, u_axis, stroke)
        })
        .collect()
}

#[test]
fn status_out_of_stroke_gives_q_and_no_efforts() {
    let legs = hexapod_legs(Some([0.4, 1.1]));
    let robot = load(&ups_toml(&legs), "stroke.toml");
    let ok = inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, 0.6), V3::zeros()));
    assert_eq!(ok.status, Status::Ok);
    for (z, out_of) in [(0.2, true), (1.3, true), (0.6, false)] {
        let p = V3::new(0.0, 0.0, z);
        let out = inverse_dynamics(&robot, &State::at_rest(p, V3::zeros()));
        if !out_of {
            assert_eq!(out.status, Status::Ok);
            continue;
        }
        assert_eq!(out.status, Status::OutOfStroke, "z = {z}");
        assert_eq!(out.status.as_str(), "out_of_stroke");
        for (i, (base, platform, _, _)) in legs.iter().enumerate() {
            let expected = (p + platform - base).norm();
            assert!(
                (out.q[i] - expected).abs() <= 1e-14,
                "z = {z}: q[{i}] = {} but |B - A| = {expected}",
                out.q[i]
            );
            assert!(
                out.tau[i].is_nan() && out.qd[i].is_nan(),
                "z = {z}: {out:?}"
            );
        }
    }
    // One leg alone out of its stroke is enough.
    let mut legs1 = hexapod_legs(None);
    let q4 = (V3::new(0.0, 0.0, 0.6) + legs1[3].1 - legs1[3].0).norm();
    legs1[3].3 = Some([q4 + 1e-6, q4 + 0.5]);
    let robot = load(&ups_toml(&legs1), "stroke1.toml");
    let out = inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, 0.6), V3::zeros()));
    assert_eq!(out.status, Status::OutOfStroke);
    assert!(out.q.iter().all(|q| q.is_finite()), "{:?}", out.q);
    // The stroke is inclusive.
    legs1[3].3 = Some([q4 - 0.5, q4]);
    let robot = load(&ups_toml(&legs1), "stroke2.toml");
    let out = inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, 0.6), V3::zeros()));
    assert_eq!(out.status, Status::Ok);
}

/// A leg along its U-joint's first axis, within 1e-6 rad, is
/// `singular_ujoint`; 2e-6 rad away it is not.
#[test]
fn status_singular_ujoint() {
    let p = V3::new(0.0, 0.0, 0.55);
    for (tilt, singular) in [
        (0.0_f64, true),
        (5e-7, true),
        (-5e-7, true),
        (2e-6, false),
        (1e-3, false),
    ] {
        let mut legs = hexapod_legs(None);
        let (base, platform, _, _) = legs[2];
        let l = (p + platform - base).normalize();
        let side = l.cross(&V3::z()).normalize();
        legs[2].2 = (l + side * tilt.tan()) * 3.0;
        let robot = load(&ups_toml(&legs), "ujoint.toml");
        let out = inverse_dynamics(&robot, &State::at_rest(p, V3::zeros()));
        if singular {
            assert_eq!(out.status, Status::SingularUjoint, "tilt {tilt}");
            assert_eq!(out.status.as_str(), "singular_ujoint");
            assert!(out.tau.iter().chain(&out.qd).all(|t| t.is_nan()));
            let others = out.q.iter().enumerate().filter(|(i, _)| *i != 2);
            assert!(others.clone().all(|(_, q)| q.is_finite()), "{:?}", out.q);
        } else {
            assert_eq!(out.status, Status::Ok, "tilt {tilt}");
        }
    }
    // The reversed axis is the same line.
    let mut legs = hexapod_legs(None);
    let (base, platform, _, _) = legs[0];
    legs[0].2 = base - (p + platform);
    let robot = load(&ups_toml(&legs), "ujoint-reversed.toml");
    let out = inverse_dynamics(&robot, &State::at_rest(p, V3::zeros()));
    assert_eq!(out.status, Status::SingularUjoint);
}

/// The contract: a sample that is not `ok` has "q cells [that] hold the
/// joint variables where the inverse geometric model gave them
/// (out_of_stroke and the singular cases, so a user sees how far out a leg
/// is)". A UPS leg's `q_i = |B_i - A_i|` is given whatever its U-joint
/// does, so a `singular_ujoint` sample reports it for the singular leg too.
#[test]
fn singular_ujoint_reports_q_of_every_leg() {
    let p = V3::new(0.0, 0.0, 0.55);
    let mut legs = hexapod_legs(None);
    let (base, platform, _, _) = legs[2];
    legs[2].2 = p + platform - base;
    let robot = load(&ups_toml(&legs), "ujoint.toml");
    let out = inverse_dynamics(&robot, &State::at_rest(p, V3::zeros()));
    assert_eq!(out.status, Status::SingularUjoint);
    let expected = (p + platform - base).norm();
    assert!(
        (out.q[2] - expected).abs() <= 1e-14,
        "q[2] of the singular leg: got {}, expected |B - A| = {expected} (q = {:?})",
        out.q[2],
        out.q
    );
}

/// A NaN or infinity in any of the 18 state values is `non_finite`.
#[test]
fn status_non_finite_in_every_state_value() {
    let robot = load(&read_shipped("seed.toml"), "seed.toml");
    let good = State {
        position: V3::new(0.01, -0.02, 0.55),
        orientation: V3::new(0.02, -0.01, 0.03),
        velocity: V3::new(0.1, 0.2, -0.1),
        angular_velocity: V3::new(0.3, -0.2, 0.1),
        acceleration: V3::new(1.0, -0.5, 0.2),
        angular_acceleration: V3::new(-2.0, 1.0, 0.5),
    };
    assert_eq!(inverse_dynamics(&robot, &good).status, Status::Ok);
    for k in 0..18 {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut x = good.to_array();
            x[k] = bad;
            let s = State::from_array(&x);
            let out = inverse_dynamics(&robot, &s);
            let col = State::COLUMNS[k];
            assert_eq!(out.status, Status::NonFinite, "{col} = {bad}");
            assert_eq!(out.status.as_str(), "non_finite");
            assert!(
                out.q
                    .iter()
                    .chain(&out.qd)
                    .chain(&out.tau)
                    .all(|x| x.is_nan()),
                "{col} = {bad}: {out:?}"
            );
            let d = direct_dynamics(&robot, &s, &[1.0; 6]);
            if k < 12 {
                assert_eq!(d.status, Status::NonFinite, "direct, {col} = {bad}");
                assert!(d.acceleration.iter().all(|x| x.is_nan()));
            } else {
                // The direct model does not read the state's accelerations.
                assert_eq!(d.status, Status::Ok, "direct, {col} = {bad}");
            }
        }
    }
    for i in 0..6 {
        let mut t = [1.0; 6];
        t[i] = f64::NAN;
        let d = direct_dynamics(&robot, &good, &t);
        assert_eq!(d.status, Status::NonFinite, "tau[{i}] = NaN");
    }
}

/// RUS and PUS legs that cannot reach their S-joint centres.
#[test]
fn status_unreachable() {
    let mut rng = ChaCha8Rng::seed_from_u64(701);
    for kind in [Kind::Rus, Kind::Pus] {
        for _ in 0..3 {
            let spec = random_robot(&mut rng, kind, BARE);
            let robot = spec.robot();
            let n = spec.nominal_state();
            assert_eq!(inverse_dynamics(&robot, &n).status, Status::Ok);
            for dp in [
                V3::new(0.0, 0.0, 5.0),
                V3::new(3.0, 0.0, 0.0),
                V3::new(0.0, -4.0, 1.0),
            ] {
                let s = State::at_rest(n.position + dp, n.orientation);
                let out = inverse_dynamics(&robot, &s);
                assert_eq!(out.status, Status::Unreachable, "{kind:?} moved by {dp:?}");
                assert_eq!(out.status.as_str(), "unreachable");
                assert!(out.tau.iter().chain(&out.qd).all(|x| x.is_nan()));
                assert!(
                    out.q.iter().any(|q| q.is_nan()),
                    "{kind:?}: some leg has no q: {:?}",
                    out.q
                );
                assert_eq!(
                    direct_dynamics(&robot, &s, &[0.0; 6]).status,
                    Status::Unreachable
                );
            }
        }
    }
}

/// Poses where `J_r^{-1}` is singular: the platform lowered into the base
/// plane (every leg horizontal, nothing resists a vertical force), and a
/// robot whose six legs are parallel (nothing resists a sideways force).
#[test]
fn status_singular_jacobian() {
    let robot = load(&ups_toml(&hexapod_legs(None)), "flat.toml");
    for z in [0.0, 1e-12] {
        let out = inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, z), V3::zeros()));
        assert_eq!(out.status, Status::SingularJacobian, "z = {z}");
        assert_eq!(out.status.as_str(), "singular_jacobian");
        assert!(out.q.iter().all(|q| q.is_finite()), "{:?}", out.q);
        assert!(out.tau.iter().all(|t| t.is_nan()));
    }
    assert_eq!(
        inverse_dynamics(&robot, &State::at_rest(V3::new(0.0, 0.0, 0.5), V3::zeros())).status,
        Status::Ok
    );
    let parallel: Vec<UpsLeg> = hexapod_legs(None)
        .into_iter()
        .map(|(_, platform, u_axis, stroke)| {
            (platform - V3::new(0.0, 0.0, 0.6), platform, u_axis, stroke)
        })
        .collect();
    let robot = load(&ups_toml(&parallel), "parallel.toml");
    for p in [V3::zeros(), V3::new(0.05, -0.02, 0.1)] {
        let s = State::at_rest(p, V3::zeros());
        let out = inverse_dynamics(&robot, &s);
        assert_eq!(
            out.status,
            Status::SingularJacobian,
            "parallel legs at {p:?}"
        );
        assert_eq!(
            direct_dynamics(&robot, &s, &[1.0; 6]).status,
            Status::SingularJacobian
        );
    }
}

/// A PUS leg whose rod is perpendicular to its rail (the two slider
/// positions coincide) has a singular leg Jacobian: `singular_leg`. The
/// numbers are dyadic, so the radicand is exactly zero.
#[test]
fn status_singular_leg() {
    let mut s = String::from(
        "[platform]\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\n\
         inertia = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.02]]\n",
    );
    let d = std::f64::consts::PI / 180.0;
    for i in 0..6 {
        let (tb, tp) = if i == 0 {
            (0.0, 0.0)
        } else {
            (60.0 * i as f64 * d, (60.0 * i as f64 + 20.0) * d)
        };
        let base = if i == 0 {
            V3::new(1.0, 0.0, 0.0)
        } else {
            V3::new(tb.cos(), tb.sin(), 0.0)
        };
        let platform = if i == 0 {
            V3::new(0.5, 0.0, 0.0)
        } else {
            V3::new(0.5 * tp.cos(), 0.5 * tp.sin(), 0.0)
        };
        let rod = if i == 0 { 0.5 } else { 0.8 };
        s.push_str(&format!(
            "\n[[legs]]\nkind = \"PUS\"\nbase = {}\nplatform = {}\nrail = [0.0, 0.0, 1.0]\n\
             u_axis = {}\nrod_length = {rod:?}\nbranch = -1\n[legs.slider]\nmass = 0.2\n\
             [legs.rod]\nmass = 0.1\ncom = 0.2\ninertia = [[1e-3, 0, 0], [0, 1e-3, 0], [0, 0, 0]]\n",
            fmt3(base),
            fmt3(platform),
            fmt3(V3::new(-tb.sin(), tb.cos(), 0.0)),
        ));
    }
    let robot = load(&s, "singular-leg.toml");
    let out = inverse_dynamics(
        &robot,
        &State::at_rest(V3::new(0.0, 0.0, 0.25), V3::zeros()),
    );
    assert_eq!(out.status, Status::SingularLeg, "{out:?}");
    assert_eq!(out.status.as_str(), "singular_leg");
    assert!(out.tau.iter().chain(&out.qd).all(|x| x.is_nan()));
    assert_eq!(
        out.q[0], 0.25,
        "the singular leg's slider position: {:?}",
        out.q
    );
    assert!(out.q.iter().all(|q| q.is_finite()), "{:?}", out.q);
}

/// The order of the status table: a pose both out of stroke and singular is
/// `out_of_stroke`; a non-finite one is `non_finite` whatever else.
#[test]
fn status_first_reason_in_table_order() {
    let robot = load(&ups_toml(&hexapod_legs(Some([0.4, 1.1]))), "order.toml");
    let flat = State::at_rest(V3::zeros(), V3::zeros());
    assert_eq!(inverse_dynamics(&robot, &flat).status, Status::OutOfStroke);
    let mut x = flat.to_array();
    x[7] = f64::NAN;
    assert_eq!(
        inverse_dynamics(&robot, &State::from_array(&x)).status,
        Status::NonFinite
    );
}
