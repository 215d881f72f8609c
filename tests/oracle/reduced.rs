//! Robots with fewer than six degrees of freedom (`dof`, eq. 3-5) against
//! the oracle: its virtual work runs along the free twists only, so it never
//! meets the legs' constraint wrenches, which the engine's projection
//! `J_r^T S^T` must drop on its own. The shipped 3-UPU and Delta robots,
//! and variants of them with the payload, friction and an external wrench.
//!
//! NOTE: these tests read `workloads/robots/tsai-3upu.toml` and
//! `workloads/robots/delta.toml` from the repository and fail (they do not
//! skip) when a file is missing.

use std::path::Path;

use pardyn::kinematics::validate_degrees_of_freedom;
use pardyn::{direct_dynamics, inverse_dynamics, Robot, State, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::model::{self, evaluate, Motion};
use super::robot::OracleRobot;
use super::versus_engine::{compare, engine_ok, load_engine};

fn read_shipped(name: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("workloads/robots")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The shipped robot, and variants carrying a payload, with friction and an
/// external wrench (keys appended to its text).
fn variants(name: &str) -> Vec<String> {
    let text = read_shipped(name);
    let payload = "\n[payload]\nmass = 0.7\ncom = [0.01, -0.02, 0.03]\n\
                   inertia = [[0.002, 0.0001, 0.0], [0.0001, 0.003, 0.0], [0.0, 0.0, 0.004]]\n";
    let wrench = "\n[wrench]\nforce = [1.5, -2.0, -3.0]\nat = [0.02, 0.01, 0.05]\n\
                  moment = [0.1, -0.2, 0.05]\n";
    let friction = text.replace("viscous = ", "coulomb = 0.3\nviscous = ");
    vec![
        text.clone(),
        format!("{text}{payload}"),
        format!("{friction}{wrench}"),
    ]
}

/// A state translating about `home` with random velocity and acceleration.
fn translating_state(rng: &mut ChaCha8Rng, home: [f64; 6], reach: f64) -> [f64; 18] {
    let mut s = [0.0; 18];
    s[..6].copy_from_slice(&home);
    for k in 0..3 {
        s[k] += rng.random_range(-reach..reach);
        s[6 + k] = rng.random_range(-0.5..0.5);
        s[12 + k] = rng.random_range(-5.0..5.0);
    }
    s
}

fn home_of(text: &str) -> [f64; 6] {
    let robot = load_engine(text, "home.toml");
    robot.home.expect("shipped reduced robots have a home")
}

/// tau, q and qd equal the oracle's to 1e-9 relative on 200 states per
/// robot; the engine computes every one (ok), and so does the oracle.
#[test]
fn reduced_robots_agree_with_the_oracle() {
    let mut rng = ChaCha8Rng::seed_from_u64(1501);
    for (name, angles, reach) in [("tsai-3upu.toml", false, 0.08), ("delta.toml", true, 0.08)] {
        for text in variants(name) {
            let oracle = OracleRobot::parse(&text).expect("oracle parses");
            assert_eq!(oracle.free.len(), 3);
            let engine = load_engine(&text, name);
            validate_degrees_of_freedom(&engine, Path::new(name)).expect("valid dof");
            let home = home_of(&text);
            let mut worst: f64 = 0.0;
            for _ in 0..200 {
                let s = translating_state(&mut rng, home, reach);
                let orc = model::inverse_dynamics(&oracle, &s).expect("oracle evaluates");
                let eng = engine_ok(&engine, &s).expect("engine computes");
                match compare(&text, &eng, &orc, &s, angles) {
                    Ok(w) => worst = worst.max(w),
                    Err(msg) => panic!("{name}: {msg}"),
                }
                assert!(eng.tau[3..].iter().all(|&t| t == 0.0));
            }
            eprintln!("{name}: worst |d tau|/|tau| = {worst:.2e}");
        }
    }
}

/// Power balance from the oracle's energies alone:
/// `sum tau_i qd_i = dE/dt - P_ext` without friction.
#[test]
fn reduced_robots_balance_power() {
    let mut rng = ChaCha8Rng::seed_from_u64(1502);
    for name in ["tsai-3upu.toml", "delta.toml"] {
        let text = &variants(name)[1];
        let oracle = OracleRobot::parse(text).expect("oracle parses");
        let engine = load_engine(text, name);
        let home = home_of(text);
        for _ in 0..100 {
            let s = translating_state(&mut rng, home, 0.08);
            let eng = engine_ok(&engine, &s).expect("engine computes");
            let p = model::power(&oracle, &s).expect("oracle evaluates");
            let input: f64 = (0..3).map(|i| eng.tau[i] * eng.qd[i]).sum();
            let rigid = input - viscous_power(&engine, &eng.qd);
            assert!(
                (rigid - (p.de_dt - p.p_ext)).abs() <= 1e-9 * p.scale.max(1e-12),
                "{name}: power {rigid} vs dE/dt - P_ext {} (scale {})",
                p.de_dt - p.p_ext,
                p.scale
            );
        }
    }
}

fn viscous_power(robot: &Robot, qd: &[f64; 6]) -> f64 {
    robot
        .legs
        .iter()
        .zip(qd)
        .map(|(leg, &r)| leg.viscous * r * r + leg.coulomb * r.abs())
        .sum()
}

/// The shipped designs really keep the platform translating: along random
/// translations of every order the oracle's U-joint crosses stay assembled
/// (the residual `x_leg . R a` and its first two time derivatives vanish),
/// while turning the platform by a milliradian takes some cross apart.
#[test]
fn shipped_reduced_designs_hold_their_orientation() {
    let mut rng = ChaCha8Rng::seed_from_u64(1503);
    for name in ["tsai-3upu.toml", "delta.toml"] {
        let text = read_shipped(name);
        let oracle = OracleRobot::parse(&text).expect("oracle parses");
        let home = home_of(&text);
        for _ in 0..50 {
            let s = translating_state(&mut rng, home, 0.08);
            let (p, r) = Motion::from_state(&s).curve();
            let ev = evaluate(&oracle, p, r).expect("assembles");
            assert_eq!(ev.assembly.len(), 3);
            for a in &ev.assembly {
                assert!(a.c0.abs() < 1e-12 && a.c1.abs() < 1e-12 && a.c2.abs() < 1e-12);
            }
        }
        for k in 3..6 {
            let mut s = [0.0; 18];
            s[..6].copy_from_slice(&home);
            s[k] += 1e-3;
            let (p, r) = Motion::from_state(&s).curve();
            assert!(evaluate(&oracle, p, r).is_err(), "{name}: turned about {k}");
            let engine = load_engine(&text, name);
            assert_eq!(
                inverse_dynamics(&engine, &State::from_array(&s)).status,
                Status::Unreachable
            );
        }
    }
}

/// Samples that leave the degrees of freedom are `unreachable`, never
/// numbers: a turned pose, an angular velocity, an angular acceleration.
#[test]
fn motion_outside_the_degrees_of_freedom_is_unreachable() {
    let text = read_shipped("tsai-3upu.toml");
    let engine = load_engine(&text, "tsai-3upu.toml");
    let home = home_of(&text);
    let mut s = [0.0; 18];
    s[..6].copy_from_slice(&home);
    for k in [9, 10, 11, 15, 16, 17] {
        let mut t = s;
        t[k] = 1e-6;
        let out = inverse_dynamics(&engine, &State::from_array(&t));
        assert_eq!(out.status, Status::Unreachable, "column {k}");
        assert!(out.tau.iter().all(|x| x.is_nan()));
    }
    let ok = inverse_dynamics(&engine, &State::from_array(&s));
    assert_eq!(ok.status, Status::Ok);
}

/// `direct(inverse(x)) = x`: the platform acceleration that the inverse
/// model's efforts produce is the one they were computed for.
#[test]
fn reduced_direct_inverts_inverse() {
    let mut rng = ChaCha8Rng::seed_from_u64(1504);
    for name in ["tsai-3upu.toml", "delta.toml"] {
        let text = &variants(name)[2];
        let engine = load_engine(text, name);
        let home = home_of(text);
        for _ in 0..100 {
            let s = translating_state(&mut rng, home, 0.08);
            let state = State::from_array(&s);
            let inv = inverse_dynamics(&engine, &state);
            assert_eq!(inv.status, Status::Ok);
            let dir = direct_dynamics(&engine, &state, &inv.tau);
            assert_eq!(dir.status, Status::Ok);
            let a = &s[12..18];
            let scale = a.iter().map(|x| x * x).sum::<f64>().sqrt();
            for (k, (got, want)) in dir.acceleration.iter().zip(a).enumerate() {
                assert!(
                    (got - want).abs() <= 1e-9 * scale,
                    "{name}: acceleration {k}: {got} vs {want}"
                );
            }
        }
    }
}

/// Statics worked by hand for the 3-UPU at home by virtual work along z:
/// each leg's `q` changes by `u_z dz`, its cylinder's centre of mass rises
/// by `c (1 - u_z^2) / q dz` and its rod's by `(1 - r (1 - u_z^2) / q) dz`,
/// so `3 tau u_z = g [M + 3 m_c c (1 - u_z^2) / q + 3 m_r (1 - r (1 - u_z^2) / q)]`.
#[test]
fn tsai_3upu_statics_by_hand() {
    let text = read_shipped("tsai-3upu.toml");
    let engine = load_engine(&text, "tsai-3upu.toml");
    let (m, m_c, c, m_r, r) = (2.0, 1.0, 0.1, 0.5, 0.15);
    let (dx, h) = (0.25 - 0.10, 0.45);
    let q = f64::hypot(dx, h);
    let uz = h / q;
    let tilt = 1.0 - uz * uz;
    let tau = 9.81 * (m / 3.0 + m_c * c * tilt / q + m_r * (1.0 - r * tilt / q)) / uz;
    let home = engine.home.expect("home");
    let mut s = [0.0; 18];
    s[..6].copy_from_slice(&home);
    let out = inverse_dynamics(&engine, &State::from_array(&s));
    assert_eq!(out.status, Status::Ok);
    for i in 0..3 {
        assert!(
            (out.tau[i] - tau).abs() <= 1e-12 * tau,
            "{} vs {tau}",
            out.tau[i]
        );
        assert!((out.q[i] - q).abs() <= 1e-15);
    }
}

/// Robots whose legs cannot keep the declared subspace are refused with
/// the field named.
#[test]
fn inconsistent_degrees_of_freedom_are_refused() {
    let text = read_shipped("tsai-3upu.toml");
    let first_axis = text.find("platform_axis = ").expect("an axis");
    let line_end = first_axis + text[first_axis..].find('\n').expect("line");
    let with_axis = |axis: &str| {
        format!(
            "{}platform_axis = {axis}{}",
            &text[..first_axis],
            &text[line_end..]
        )
    };
    let cases = [
        (with_axis("[0.0, 0.0, 1.0]"), "legs[1].platform_axis"),
        (
            with_axis("[0.0, -0.31622776601683794, 0.9486832980505138]"),
            "legs[1].platform_axis",
        ),
        (
            text.replacen("platform_joint = \"U\"\n", "", 1).replacen(
                &text[first_axis..=line_end],
                "",
                1,
            ),
            "`dof`",
        ),
        (
            text.replace(
                "dof = [\"x\", \"y\", \"z\"]",
                "dof = [\"x\", \"y\", \"z\", \"yaw\"]",
            ),
            "`legs`",
        ),
        (
            text.replace("dof = [\"x\", \"y\", \"z\"]\n", ""),
            "exactly 6 [[legs]]",
        ),
        (
            read_shipped("seed.toml").replacen(
                "kind = \"UPS\"\n",
                "kind = \"UPS\"\nplatform_joint = \"U\"\nplatform_axis = [1.0, 0.0, 0.0]\n",
                1,
            ),
            "legs[1].platform_joint",
        ),
    ];
    for (bad, field) in cases {
        let error = Robot::from_toml_str(&bad, Path::new("bad.toml"))
            .and_then(|r| validate_degrees_of_freedom(&r, Path::new("bad.toml")).map(|()| r))
            .expect_err("refused")
            .to_string();
        assert!(error.contains(field), "{field}: {error}");
    }
}

/// A Schoenflies robot (`dof = ["x", "y", "z", "yaw"]`) written here: four
/// UPS legs whose base U-joints turn first about the vertical and whose
/// platform U-joints turn about the vertical in the platform, so each
/// cross's constraint is a horizontal couple; legs skewed by 30 deg, one
/// way and the other in turn, so that they can turn the platform (skewed
/// all alike, lifting and turning would move every leg alike). A free angle's axis is a fixed base
/// axis (the oracle builds it from `home` itself).
fn schoenflies(yaw0: f64) -> String {
    let mut text = format!(
        "name = \"schoenflies\"\nhome = [0.0, 0.0, 0.4, 0.0, 0.0, {yaw0:?}]\n\
         dof = [\"x\", \"y\", \"z\", \"yaw\"]\n\n[platform]\nmass = 1.5\n\
         com = [0.01, 0.0, 0.02]\n\
         inertia = [[0.01, 0.0, 0.0], [0.0, 0.012, 0.0], [0.0, 0.0, 0.02]]\n"
    );
    for k in 0..4 {
        let phi = std::f64::consts::FRAC_PI_2 * k as f64;
        // The platform frame is turned by yaw0 at home: its points are
        // placed so that at home they sit 30 deg ahead of the base's.
        let skew = std::f64::consts::FRAC_PI_6 * if k % 2 == 0 { 1.0 } else { -1.0 };
        let psi = phi + skew - yaw0;
        text.push_str(&format!(
            "\n[[legs]]\nkind = \"UPS\"\nbase = [{:?}, {:?}, 0.0]\nplatform = [{:?}, {:?}, 0.0]\n\
             u_axis = [0.0, 0.0, 1.0]\nplatform_joint = \"U\"\nplatform_axis = [0.0, 0.0, 1.0]\n\
             viscous = 3.0\n[legs.cylinder]\nmass = 0.8\ncom = 0.12\n\
             inertia = [[0.004, 0.0, 0.0], [0.0, 0.004, 0.0], [0.0, 0.0, 0.0002]]\n\
             [legs.rod]\nmass = 0.4\ncom = 0.1\n\
             inertia = [[0.002, 0.0, 0.0], [0.0, 0.002, 0.0], [0.0, 0.0, 0.00005]]\n",
            0.3 * phi.cos(),
            0.3 * phi.sin(),
            0.12 * psi.cos(),
            0.12 * psi.sin(),
        ));
    }
    text
}

/// The single free angle's path (a yaw column of `S`, a turning platform
/// whose legs hold roll and pitch) against the oracle, with power balance
/// and `direct(inverse)`, at two home yaws.
#[test]
fn a_schoenflies_robot_agrees_with_the_oracle() {
    let mut rng = ChaCha8Rng::seed_from_u64(1505);
    for yaw0 in [0.0, 0.4] {
        let text = schoenflies(yaw0);
        let oracle = OracleRobot::parse(&text).expect("oracle parses");
        assert_eq!(oracle.free.len(), 4);
        let engine = load_engine(&text, "schoenflies.toml");
        validate_degrees_of_freedom(&engine, Path::new("schoenflies.toml")).expect("valid dof");
        let home = home_of(&text);
        for _ in 0..100 {
            let mut s = translating_state(&mut rng, home, 0.05);
            s[5] += rng.random_range(-0.3..0.3);
            s[11] = rng.random_range(-1.0..1.0);
            s[17] = rng.random_range(-10.0..10.0);
            let orc = model::inverse_dynamics(&oracle, &s).expect("oracle evaluates");
            let eng = engine_ok(&engine, &s).expect("engine computes");
            if let Err(msg) = compare(&text, &eng, &orc, &s, false) {
                panic!("{msg}");
            }
            let p = model::power(&oracle, &s).expect("oracle evaluates");
            let rigid: f64 = (0..4).map(|i| eng.tau[i] * eng.qd[i]).sum::<f64>()
                - viscous_power(&engine, &eng.qd);
            assert!((rigid - (p.de_dt - p.p_ext)).abs() <= 1e-9 * p.scale);
            let state = State::from_array(&s);
            let dir = direct_dynamics(&engine, &state, &eng.tau);
            assert_eq!(dir.status, Status::Ok);
            for k in 0..6 {
                assert!((dir.acceleration[k] - s[12 + k]).abs() <= 1e-9 * (1.0 + s[17].abs()));
            }
        }
        // Roll and pitch are held: a turned pose takes a cross apart.
        let mut s = [0.0; 18];
        s[..6].copy_from_slice(&home);
        s[3] = 1e-3;
        assert_eq!(
            inverse_dynamics(&engine, &State::from_array(&s)).status,
            Status::Unreachable
        );
    }
}
