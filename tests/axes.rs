//! A 6-RUS leg's U-joint first axis fixed at any angle in the crank
//! (`u_axis`, `docs/robot-format.md`): the default means what the format
//! meant before the key existed, bit for bit; the chain's joint axes, the
//! leg's Jacobian and the U-joint singularity follow the tilted axis as
//! the format defines them; the MuJoCo export carries it. The dynamics of
//! tilted robots are held to the oracle in `oracle::versus_engine`.

use std::path::Path;

use pardyn::export::mjcf::{to_mjcf, MjcfOptions, DEFAULT_TIMESTEP};
use pardyn::kinematics::robot_geometry;
use pardyn::math::Vec3;
use pardyn::model::LegKind;
use pardyn::{inverse_dynamics, Robot, State, Status};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::support::root;

fn shipped_rus() -> String {
    std::fs::read_to_string(root().join("workloads/robots/rus.toml")).expect("rus.toml")
}

/// The shipped 6-RUS with `u_axis` (TOML text) in every leg.
fn with_u_axis(text: &str, u_axis: &str) -> String {
    assert_eq!(text.matches("kind = \"RUS\"\n").count(), 6);
    text.replace(
        "kind = \"RUS\"\n",
        &format!("kind = \"RUS\"\nu_axis = {u_axis}\n"),
    )
}

fn load(text: &str) -> Robot {
    Robot::from_toml_str(text, Path::new("rus-tilted.toml")).expect("robot")
}

fn home(robot: &Robot) -> State {
    let h = robot.home.expect("home");
    State::at_rest(Vec3::new(h[0], h[1], h[2]), Vec3::new(h[3], h[4], h[5]))
}

/// A random moving state within a few cm and degrees of `home`.
fn near(rng: &mut ChaCha8Rng, home: &State) -> State {
    let mut x = home.to_array();
    let scales = [0.03, 0.05, 0.2, 0.5, 2.0, 5.0];
    for (i, v) in x.iter_mut().enumerate() {
        *v += rng.random_range(-1.0..1.0) * scales[i / 3];
    }
    State::from_array(&x)
}

/// The crank direction `c`, `a x c` and `a` of a RUS leg at crank angle `q`.
fn crank_frame(kind: &LegKind, q: f64) -> [Vec3; 3] {
    let LegKind::Rus {
        axis, crank_zero, ..
    } = kind
    else {
        panic!("a RUS leg");
    };
    let c = crank_zero * q.cos() + axis.cross(crank_zero) * q.sin();
    [c, axis.cross(&c), *axis]
}

/// `u_axis` along the motor axis, at any length, is the default: every
/// output of every sample is the same bits as without the key.
#[test]
fn a_u_axis_along_the_motor_axis_is_the_default_bit_for_bit() {
    let text = shipped_rus();
    let plain = load(&text);
    let explicit = [
        load(&with_u_axis(&text, "[0.0, 0.0, 1.0]")),
        load(&with_u_axis(&text, "[0, 0, 2.5]")),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(1501);
    let home = home(&plain);
    for n in 0..500 {
        let state = if n == 0 { home } else { near(&mut rng, &home) };
        let a = inverse_dynamics(&plain, &state);
        for robot in &explicit {
            let b = inverse_dynamics(robot, &state);
            assert_eq!(a.status, b.status);
            for (x, y) in
                a.q.iter()
                    .chain(&a.qd)
                    .chain(&a.tau)
                    .zip(b.q.iter().chain(&b.qd).chain(&b.tau))
            {
                assert_eq!(x.to_bits(), y.to_bits(), "{state:?}");
            }
        }
    }
}

/// With a tilt, the chain's second joint turns about `s1 = u_x c + u_y (a
/// x c) + u_z a`, its third about `normalize(s1 x w)`, it ends at `B_i`,
/// and `det J_i = -r l^2 |s1 x w| ((a x c) . w)` (the format's claim that
/// no direction of `u_axis` adds a singularity).
#[test]
fn the_chain_turns_about_the_tilted_axis_as_the_format_defines_it() {
    let tilts = [
        [0.0, 0.3f64.sin(), 0.3f64.cos()],
        [0.4, -0.2, 0.9],
        [1.0, 0.0, 0.0],
        [1e-7, 0.0, 1.0],
        [0.1, 0.5, -0.8],
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(1502);
    let text = shipped_rus();
    for t in tilts {
        let robot = load(&with_u_axis(
            &text,
            &format!("[{:?}, {:?}, {:?}]", t[0], t[1], t[2]),
        ));
        let unit = Vec3::from(t).normalize();
        let home = home(&robot);
        let (mut computed, mut tried) = (0, 0);
        while computed < 20 {
            tried += 1;
            assert!(tried < 2000, "tilt {t:?}: too few poses computed");
            let state = near(&mut rng, &home);
            let Ok(g) = robot_geometry(&robot, &state).geometry else {
                continue;
            };
            computed += 1;
            for (i, (leg, lg)) in robot.legs.iter().zip(&g.legs).enumerate() {
                let LegKind::Rus {
                    base,
                    crank_length: r,
                    rod_length: l,
                    ..
                } = leg.kind
                else {
                    panic!("a RUS leg");
                };
                let [c, ac, a] = crank_frame(&leg.kind, lg.q);
                let b = state.position + state.rotation() * leg.platform_point;
                let w = (b - base - c * r) / l;
                let s1 = c * unit.x + ac * unit.y + a * unit.z;
                let s2 = s1.cross(&w).normalize();
                let what = format!("tilt {t:?}, leg {}", i + 1);
                assert!((lg.end_point(&leg.chain) - b).norm() < 1e-12, "{what}: end");
                assert!((lg.o_axis[0] - a).norm() < 1e-14, "{what}: z1");
                assert!((lg.o_axis[1] - s1).norm() < 1e-14, "{what}: z2 = s1");
                assert!((lg.o_axis[2] - s2).norm() < 1e-12, "{what}: z3 = s2");
                let det = -r * l * l * s1.cross(&w).norm() * ac.dot(&w);
                let got = lg.jacobian.determinant();
                assert!(
                    (got - det).abs() <= 1e-12 * det.abs(),
                    "{what}: det {got} vs {det}"
                );
            }
        }
    }
}

/// `singular_ujoint` is where the rod lies along the tilted axis: leg 1's
/// `u_axis` set to its rod direction at home (crank-frame components) is
/// singular there, 0.5e-6 rad off it too (the threshold is 1e-6 rad), 2e-6
/// rad off it computes; the default axis computes there.
#[test]
fn singular_ujoint_follows_the_tilted_axis() {
    let text = shipped_rus();
    let plain = load(&text);
    let state = home(&plain);
    let g = robot_geometry(&plain, &state).geometry.expect("home is ok");
    let leg = &plain.legs[0];
    let LegKind::Rus {
        base,
        crank_length: r,
        rod_length: l,
        ..
    } = leg.kind
    else {
        panic!("a RUS leg");
    };
    let frame = crank_frame(&leg.kind, g.legs[0].q);
    let b = state.position + state.rotation() * leg.platform_point;
    let w = (b - base - frame[0] * r) / l;
    let w_local = Vec3::new(frame[0].dot(&w), frame[1].dot(&w), frame[2].dot(&w));
    // A unit vector across the rod, in crank components.
    let across = w_local.cross(&Vec3::z()).normalize();
    // Only leg 1 is changed: the first `kind = "RUS"` line.
    let tilted = |angle: f64| {
        let u = w_local * angle.cos() + across * angle.sin();
        let key = format!(
            "kind = \"RUS\"\nu_axis = [{:?}, {:?}, {:?}]\n",
            u.x, u.y, u.z
        );
        load(&text.replacen("kind = \"RUS\"\n", &key, 1))
    };
    assert_eq!(inverse_dynamics(&plain, &state).status, Status::Ok);
    for (angle, status) in [
        (0.0, Status::SingularUjoint),
        (0.5e-6, Status::SingularUjoint),
        (2e-6, Status::Ok),
        (0.3, Status::Ok),
    ] {
        let out = inverse_dynamics(&tilted(angle), &state);
        assert_eq!(out.status, status, "u_axis {angle} rad off the rod");
        // The crank angle does not depend on the U-joint's axes.
        assert!((out.q[0] - g.legs[0].q).abs() < 1e-15, "{angle}");
    }
}

/// The MuJoCo export of a tilted robot puts joint 2 of every leg along
/// `s1`: its axis, written in the frame of the body that carries it
/// (link 3: the U-joint's cross is massless), is `R_3^T s1`, and joint 3's
/// is `R_3^T s2 = (0, 0, 1)`.
#[test]
fn the_mujoco_export_carries_the_tilted_axis() {
    let robot = load(&with_u_axis(&shipped_rus(), "[0.2, 0.3, 0.9]"));
    let state = home(&robot);
    let g = robot_geometry(&robot, &state).geometry.expect("home is ok");
    let xml = to_mjcf(
        &robot,
        &MjcfOptions {
            pose: robot.home.expect("home"),
            timestep: DEFAULT_TIMESTEP,
        },
    )
    .expect("export");
    let axis = |name: &str| -> Vec3 {
        let start = xml.find(&format!("<joint name=\"{name}\"")).expect(name);
        let element = &xml[start..start + xml[start..].find("/>").expect("end")];
        let from = element.find(" axis=\"").expect("axis") + 7;
        let values: Vec<f64> = element[from..from + element[from..].find('"').expect("quote")]
            .split(' ')
            .map(|v| v.parse().expect("number"))
            .collect();
        Vec3::new(values[0], values[1], values[2])
    };
    for (i, lg) in g.legs.iter().enumerate() {
        let r3 = lg.o_end_rotation;
        let q2 = axis(&format!("leg{}_q2", i + 1));
        let q3 = axis(&format!("leg{}_q3", i + 1));
        assert!(
            (q2 - r3.transpose() * lg.o_axis[1]).norm() < 1e-12,
            "leg {}",
            i + 1
        );
        assert!((q3 - Vec3::z()).norm() < 1e-12, "leg {}", i + 1);
        // Not the motor axis: the tilt reached the file.
        assert!(
            (q2 - r3.transpose() * lg.o_axis[0]).norm() > 0.1,
            "leg {}",
            i + 1
        );
    }
}

/// A RUS family's `u_axis` (`docs/design.md`): the shipped family with
/// rus-tilted.toml's axis and flat rods has rus-tilted.toml as its nominal
/// member; legs 2, 4, 6 mirror the axis of legs 1, 3, 5, so that a motion
/// symmetric in the plane between legs 1 and 2 (the xz plane) loads them
/// equally, to 1e-12 relative, with an axis tilted towards the crank too,
/// where the naive mirror `[u_x, -u_y, u_z]` misses by far more; a PUS
/// family refuses the key.
#[test]
fn a_rus_family_tilts_its_u_joints_with_mirrored_pairs() {
    use pardyn::design::Family;
    let text = std::fs::read_to_string(root().join("workloads/families/rus.toml")).expect("family");
    let tilted =
        std::fs::read_to_string(root().join("workloads/robots/rus-tilted.toml")).expect("robot");
    let rod_line = |t: &str| -> String {
        let from = t.find("[legs.rod]").expect("rod");
        t[from..]
            .lines()
            .find(|l| l.starts_with("inertia"))
            .expect("inertia")
            .to_string()
    };
    let family_with = |u_axis: &str| -> Family {
        let text = text
            .replace(
                "mass_rule = \"fixed\"\n",
                &format!("mass_rule = \"fixed\"\nu_axis = {u_axis}\n"),
            )
            .replace(&rod_line(&text), &rod_line(&tilted));
        Family::from_toml_str(&text, Path::new("rus-tilted-family.toml")).expect("family")
    };
    let f = family_with("[0.0, 0.34289780745545134, 0.9393727128473789]");
    let member = f
        .member(&f.nominal, "nominal", Path::new("nominal"))
        .expect("member");
    let shipped = load(&tilted);
    let mut rng = ChaCha8Rng::seed_from_u64(1503);
    let home = home(&shipped);
    for _ in 0..100 {
        let state = near(&mut rng, &home);
        let (a, b) = (
            inverse_dynamics(&member, &state),
            inverse_dynamics(&shipped, &state),
        );
        assert_eq!(a.status, b.status);
        let scale = b.tau.iter().fold(0.0f64, |m, t| m.max(t.abs()));
        for (x, y) in a.tau.iter().zip(&b.tau) {
            assert!(
                (x - y).abs() <= 1e-12 * scale || a.status != Status::Ok,
                "{x} vs {y}"
            );
        }
    }

    let f = family_with("[0.3, 0.2, 0.9]");
    let mirrored = f
        .member(&f.nominal, "nominal", Path::new("nominal"))
        .expect("member");
    let mut naive_table = f.robot_table(&f.nominal, "naive");
    let legs = naive_table
        .get_mut("legs")
        .and_then(|l| l.as_array_mut())
        .expect("legs");
    for (i, leg) in legs.iter_mut().enumerate().filter(|(i, _)| i % 2 == 1) {
        let leg = leg.as_table_mut().unwrap_or_else(|| panic!("leg {i}"));
        leg.insert(
            "u_axis".into(),
            toml::Value::try_from([0.3, -0.2, 0.9]).expect("array"),
        );
    }
    let naive = Robot::from_table(&naive_table, Path::new("naive")).expect("robot");
    let symmetric = |rng: &mut ChaCha8Rng| {
        let mut x = [0.0; 18];
        x[2] = 0.34;
        for k in [0, 2, 6, 8, 12, 14] {
            x[k] += rng.random_range(-1.0..1.0) * if k < 3 { 0.03 } else { 1.0 };
        }
        for k in [4, 10, 16] {
            x[k] = rng.random_range(-1.0..1.0) * if k == 4 { 0.05 } else { 3.0 };
        }
        State::from_array(&x)
    };
    let mut naive_worst: f64 = 0.0;
    for _ in 0..50 {
        let state = symmetric(&mut rng);
        let (good, bad) = (
            inverse_dynamics(&mirrored, &state),
            inverse_dynamics(&naive, &state),
        );
        assert_eq!(good.status, Status::Ok, "{state:?}");
        let scale = good.tau[0].abs().max(good.tau[1].abs());
        assert!(
            (good.tau[0] - good.tau[1]).abs() <= 1e-12 * scale,
            "{:?}",
            good.tau
        );
        naive_worst = naive_worst.max((bad.tau[0] - bad.tau[1]).abs() / scale);
    }
    eprintln!("tilted family: |tau_1 - tau_2| / |tau| of the naive mirror up to {naive_worst:.2e}");
    assert!(
        naive_worst > 1e-6,
        "the naive mirror is as symmetric: {naive_worst:.2e}"
    );

    let pus = std::fs::read_to_string(root().join("workloads/families/pus.toml"))
        .expect("family")
        .replace(
            "mass_rule = \"fixed\"\n",
            "mass_rule = \"fixed\"\nu_axis = [0.0, 0.0, 1.0]\n",
        );
    let e = Family::from_toml_str(&pus, Path::new("pus-family.toml")).expect_err("refused");
    assert!(
        e.to_string().contains("legs.u_axis") && e.to_string().contains("unknown key"),
        "{e}"
    );
}
