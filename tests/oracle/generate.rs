//! Seeded random robots and states, well inside the workspace.
//!
//! Each robot is built around a nominal pose: platform joints `b_i` and a
//! pose give the S-joint centres `B_i`; then every leg is laid out so that it
//! reaches `B_i` exactly there (UPS: any base point; RUS: a crank pivot, axis,
//! crank length and angle give `C_i`, `rod_length = |B_i - C_i|` and the
//! `branch` that reproduces the chosen angle; PUS: a rail and slider position
//! likewise). Legs far from their singularities and a well-conditioned
//! `J_r^{-1}` are ensured by rejection, using the oracle. The robot is then
//! written as TOML text following `docs/robot-format.md` key by key (with
//! optional keys sometimes present, sometimes left to their defaults), so the
//! engine's and the oracle's parsers both read the very same text.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::jet::*;
use super::model::{evaluate, jacobians, q_at, within_strokes, Motion};
use super::robot::{Leg, LegBody, LegKind, OracleRobot, RigidBody};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Ups,
    Rus,
    Pus,
    /// RUS legs whose U-joint's first axis is tilted in the crank frame
    /// (`u_axis`, see [`rand_tilt`]).
    RusTilted,
}

impl Kind {
    pub const ALL: [Kind; 4] = [Kind::Ups, Kind::Rus, Kind::Pus, Kind::RusTilted];

    /// Whether the actuated variable is a crank angle.
    pub fn is_rus(self) -> bool {
        matches!(self, Kind::Rus | Kind::RusTilted)
    }
}

/// A first U-joint axis in crank components (x along the crank, z the
/// motor axis), of random non-unit length: one leg in five along the crank
/// itself, one in five reversed, one in ten tilted by only 1e-7 rad towards
/// the crank (where the common normal of the two axes, which MDH would
/// use, is some 1e7 crank lengths away), the others tilted by up to about
/// 50 degrees in any direction.
fn rand_tilt(rng: &mut ChaCha8Rng) -> F3 {
    let length = u(rng, 0.5, 2.0);
    let x = u(rng, 0.0, 1.0);
    let axis = if x < 0.2 {
        [1.0, 0.0, 0.0]
    } else if x < 0.3 {
        [1e-7, 0.0, 1.0]
    } else {
        let tilt = u3(rng, 0.6);
        let sign = if x < 0.5 { -1.0 } else { 1.0 };
        [tilt[0], tilt[1], sign + tilt[2]]
    };
    f_scale(axis, length)
}

/// A generated robot: its TOML text, the nominal pose it was built around
/// (x y z roll pitch yaw) and its platform radius.
#[derive(Clone, Debug)]
pub struct Generated {
    pub toml: String,
    pub nominal: [f64; 6],
    pub radius: f64,
}

/// Optional per-leg keys.
#[derive(Clone, Debug, Default)]
struct LegExtra {
    stroke: Option<[f64; 2]>,
    force_limit: Option<f64>,
    viscous: Option<f64>,
    coulomb: Option<f64>,
}

fn u(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

fn u3(rng: &mut ChaCha8Rng, h: f64) -> F3 {
    [u(rng, -h, h), u(rng, -h, h), u(rng, -h, h)]
}

/// A random direction scaled to a random non-unit length (the contract
/// says any non-zero length).
fn rand_dir(rng: &mut ChaCha8Rng) -> F3 {
    loop {
        let v = u3(rng, 1.0);
        let n = f_norm(v);
        if n > 0.3 && n < 1.0 {
            return f_scale(v, u(rng, 0.5, 2.0) / n);
        }
    }
}

/// A physically valid inertia (about the centre of mass) of `mass` spread
/// over four random point masses in a box of half-sizes `h`: symmetric,
/// positive semi-definite and satisfying the triangle inequality by
/// construction, with non-zero products of inertia.
fn rand_inertia(rng: &mut ChaCha8Rng, mass: f64, h: F3) -> F33 {
    let pts: Vec<F3> = (0..4)
        .map(|_| {
            [
                u(rng, -h[0], h[0]),
                u(rng, -h[1], h[1]),
                u(rng, -h[2], h[2]),
            ]
        })
        .collect();
    let mean = f_scale(pts.iter().fold([0.0; 3], |acc, p| f_add(acc, *p)), 0.25);
    let mut ii = [[0.0; 3]; 3];
    for p in &pts {
        let r = f_sub(*p, mean);
        let r2 = f_dot(r, r);
        for (i, row) in ii.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                let delta = if i == j { r2 } else { 0.0 };
                *e += 0.25 * mass * (delta - r[i] * r[j]);
            }
        }
    }
    // Mirror the upper triangle so the matrix is exactly symmetric.
    for (i, j) in [(1, 0), (2, 0), (2, 1)] {
        ii[i][j] = ii[j][i];
    }
    ii
}

fn rand_leg_body(rng: &mut ChaCha8Rng, com_max: f64) -> LegBody {
    let mass = u(rng, 0.05, 1.0);
    let inertia = if rng.random_bool(0.2) {
        // A thin rod: nothing about the leg axis.
        let t = mass * u(rng, 0.001, 0.02);
        [[t, 0.0, 0.0], [0.0, t, 0.0], [0.0, 0.0, 0.0]]
    } else {
        rand_inertia(rng, mass, [0.03, 0.03, 0.2])
    };
    LegBody {
        mass,
        com: u(rng, 0.0, com_max),
        inertia,
    }
}

fn rand_rigid(rng: &mut ChaCha8Rng, mass: f64, com_h: f64, size: f64) -> RigidBody {
    RigidBody {
        mass,
        com: u3(rng, com_h),
        inertia: rand_inertia(rng, mass, [size, size, 0.4 * size]),
    }
}

/// Geometry of one leg reaching `bpt` at the nominal pose.
fn rand_leg(rng: &mut ChaCha8Rng, kind: Kind, base_pt: F3, theta: f64, b: F3, bpt: F3) -> Leg {
    let lk = match kind {
        Kind::Ups => LegKind::Ups {
            base: base_pt,
            u_axis: rand_dir(rng),
            cylinder: rand_leg_body(rng, 0.3),
            rod: rand_leg_body(rng, 0.3),
        },
        Kind::Rus | Kind::RusTilted => {
            let tangent = [-theta.sin(), theta.cos(), 0.0];
            let mut axis = f_add(tangent, u3(rng, 0.3));
            if rng.random_bool(0.5) {
                axis = f_scale(axis, -1.0);
            }
            let axis = f_scale(axis, u(rng, 0.5, 2.0));
            let crank_zero = rand_dir(rng);
            let r = u(rng, 0.08, 0.2);
            let q0 = u(rng, -2.0, 2.0);
            let a = f_unit(axis);
            let e0 = f_unit(f_sub(crank_zero, f_scale(a, f_dot(crank_zero, a))));
            let f0 = f_cross(a, e0);
            let c = f_add(f_scale(e0, q0.cos()), f_scale(f0, q0.sin()));
            let cpt = f_add(base_pt, f_scale(c, r));
            let l = f_norm(f_sub(bpt, cpt));
            // The branch that reproduces q0.
            let d = f_sub(bpt, base_pt);
            let (pp, qq) = (f_dot(d, e0), f_dot(d, f0));
            let k = (f_dot(d, d) + r * r - l * l) / (2.0 * r);
            let ac = (k / (pp * pp + qq * qq).sqrt()).clamp(-1.0, 1.0).acos();
            let err = |s: f64| {
                let x = qq.atan2(pp) + s * ac - q0;
                x.sin().abs() + (1.0 - x.cos())
            };
            let branch = if err(1.0) < err(-1.0) { 1.0 } else { -1.0 };
            let crank_mass = u(rng, 0.05, 1.0);
            let u_axis = (kind == Kind::RusTilted).then(|| rand_tilt(rng));
            LegKind::Rus {
                base: base_pt,
                axis,
                crank_zero,
                u_axis,
                crank_length: r,
                rod_length: l,
                branch,
                crank: LegBody {
                    mass: crank_mass,
                    com: u(rng, 0.0, r),
                    inertia: rand_inertia(rng, crank_mass, [0.1, 0.02, 0.02]),
                },
                rod: rand_leg_body(rng, 0.3),
            }
        }
        Kind::Pus => {
            let mut rail = f_add([0.0, 0.0, 1.0], u3(rng, 0.5));
            if rng.random_bool(0.5) {
                rail = f_scale(rail, -1.0);
            }
            let rail = f_scale(rail, u(rng, 0.5, 2.0));
            let e = f_unit(rail);
            let q0 = u(rng, -0.2, 0.2);
            let cpt = f_add(base_pt, f_scale(e, q0));
            let l = f_norm(f_sub(bpt, cpt));
            let d = f_sub(bpt, base_pt);
            let de = f_dot(d, e);
            let rad = (de * de - f_dot(d, d) + l * l).max(0.0).sqrt();
            let branch = if (de + rad - q0).abs() < (de - rad - q0).abs() {
                1.0
            } else {
                -1.0
            };
            LegKind::Pus {
                base: base_pt,
                rail,
                u_axis: rand_dir(rng),
                rod_length: l,
                branch,
                slider_mass: u(rng, 0.1, 2.0),
                rod: rand_leg_body(rng, 0.3),
            }
        }
    };
    Leg {
        kind: lk,
        platform: b,
        viscous: 0.0,
        coulomb: 0.0,
        stroke: None,
        platform_u: None,
    }
}

/// 2-norm condition number of `D` with its angular columns divided by the
/// platform radius (so all columns are per m/s).
pub fn scaled_condition(d: &[[f64; 6]; 6], radius: f64) -> f64 {
    let m = nalgebra::Matrix6::from_fn(|i, k| if k < 3 { d[i][k] } else { d[i][k] / radius });
    let sv = m.singular_values();
    sv.max() / sv.min()
}

pub fn nominal_state(nominal: &[f64; 6]) -> [f64; 18] {
    let mut s = [0.0; 18];
    s[..6].copy_from_slice(nominal);
    s
}

/// A random robot of `kind`, written as TOML.
pub fn random_robot(rng: &mut ChaCha8Rng, kind: Kind) -> Generated {
    use std::f64::consts::PI;
    'outer: loop {
        let rp = u(rng, 0.15, 0.35);
        let rb = u(rng, 0.35, 0.6);
        let (beta_p, beta_b) = (u(rng, 0.15, 0.45), u(rng, 0.15, 0.45));
        let nominal = [
            u(rng, -0.05, 0.05),
            u(rng, -0.05, 0.05),
            u(rng, 0.35, 0.7),
            u(rng, -0.15, 0.15),
            u(rng, -0.15, 0.15),
            u(rng, -0.15, 0.15),
        ];
        let p0 = [nominal[0], nominal[1], nominal[2]];
        let r0 = rpy_matrix(nominal[3], nominal[4], nominal[5]);
        let mut geo = Vec::new();
        for i in 0..6 {
            let j = (i / 2) as f64;
            let (tb, tp) = if i % 2 == 0 {
                (
                    2.0 * PI * j / 3.0 - beta_b,
                    2.0 * PI * j / 3.0 - PI / 3.0 + beta_p,
                )
            } else {
                (
                    2.0 * PI * j / 3.0 + beta_b,
                    2.0 * PI * j / 3.0 + PI / 3.0 - beta_p,
                )
            };
            let b = f_add(
                [rp * tp.cos(), rp * tp.sin(), u(rng, -0.05, 0.05)],
                u3(rng, 0.02),
            );
            let base = f_add([rb * tb.cos(), rb * tb.sin(), 0.0], u3(rng, 0.02));
            let bpt = f_add(p0, f_mv(r0, b));
            geo.push((base, tb, b, bpt));
        }
        let pm = u(rng, 0.5, 5.0);
        let mut robot = OracleRobot {
            gravity: [0.0, 0.0, -9.81],
            platform: rand_rigid(rng, pm, 0.05, rp),
            payload: None,
            wrench_force: [0.0; 3],
            wrench_at: [0.0; 3],
            wrench_moment: [0.0; 3],
            legs: geo
                .iter()
                .map(|&(base, tb, b, bpt)| rand_leg(rng, kind, base, tb, b, bpt))
                .collect(),
            free: (0..6)
                .map(|k| std::array::from_fn(|j| if j == k { 1.0 } else { 0.0 }))
                .collect(),
        };
        // Re-draw single legs that are near a singularity at the nominal pose.
        let mut tries = 0;
        loop {
            let ev = evaluate(&robot, v_cst(p0), m_cst(r0));
            let bad: Vec<usize> = match ev {
                Ok(ev) => (0..6).filter(|&i| ev.margin[i] < 0.3).collect(),
                Err(_) => (0..6).collect(),
            };
            if bad.is_empty() {
                break;
            }
            tries += 1;
            if tries > 200 {
                continue 'outer;
            }
            for i in bad {
                let (base, tb, b, bpt) = geo[i];
                robot.legs[i] = rand_leg(rng, kind, base, tb, b, bpt);
            }
        }
        let jac = match jacobians(&robot, &Motion::from_state(&nominal_state(&nominal))) {
            Ok(j) => j,
            Err(_) => continue,
        };
        if scaled_condition(&jac.d, rp) > 200.0 {
            continue;
        }
        // Mass properties, loads and friction: all optional features.
        let mut gravity_given = false;
        if rng.random_bool(0.5) {
            gravity_given = true;
            robot.gravity = if rng.random_bool(0.3) {
                [0.0, 0.0, -9.81]
            } else {
                f_scale(f_unit(rand_dir(rng)), u(rng, 5.0, 15.0))
            };
        }
        if rng.random_bool(0.5) {
            let m = u(rng, 0.2, 3.0);
            let mut pl = rand_rigid(rng, m, 0.1, 0.1);
            pl.com[2] = u(rng, 0.0, 0.15);
            robot.payload = Some(pl);
        }
        let mut wrench_keys = None;
        if rng.random_bool(0.5) {
            let keys = [
                rng.random_bool(0.7),
                rng.random_bool(0.7),
                rng.random_bool(0.7),
            ];
            if keys[0] {
                robot.wrench_force = u3(rng, 20.0);
            }
            if keys[1] {
                robot.wrench_at = u3(rng, 0.2);
            }
            if keys[2] {
                robot.wrench_moment = u3(rng, 5.0);
            }
            wrench_keys = Some(keys);
        }
        let q0 = q_at(&robot, p0, r0).expect("nominal pose evaluates");
        let mut extras = Vec::new();
        for (i, leg) in robot.legs.iter_mut().enumerate() {
            let mut ex = LegExtra::default();
            if rng.random_bool(0.3) {
                ex.stroke = Some(match kind {
                    Kind::Rus | Kind::RusTilted => [-PI, PI],
                    _ => [q0[i] - u(rng, 0.1, 0.5), q0[i] + u(rng, 0.1, 0.5)],
                });
                leg.stroke = ex.stroke;
            }
            if rng.random_bool(0.2) {
                ex.force_limit = Some(1e9);
            }
            if rng.random_bool(0.5) {
                leg.viscous = u(rng, 0.0, 20.0);
                ex.viscous = Some(leg.viscous);
            }
            if rng.random_bool(0.5) {
                leg.coulomb = u(rng, 0.0, 5.0);
                ex.coulomb = Some(leg.coulomb);
            }
            extras.push(ex);
        }
        let toml = to_toml(&robot, gravity_given, wrench_keys, &extras);
        return Generated {
            toml,
            nominal,
            radius: rp,
        };
    }
}

fn fv(v: F3) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

fn fm(m: F33) -> String {
    format!("[{}, {}, {}]", fv(m[0]), fv(m[1]), fv(m[2]))
}

fn leg_body_toml(s: &mut String, name: &str, b: &LegBody) {
    s.push_str(&format!(
        "[legs.{name}]\nmass = {:?}\ncom = {:?}\ninertia = {}\n",
        b.mass,
        b.com,
        fm(b.inertia)
    ));
}

fn to_toml(
    robot: &OracleRobot,
    gravity_given: bool,
    wrench_keys: Option<[bool; 3]>,
    extras: &[LegExtra],
) -> String {
    let mut s = String::from("name = \"oracle-random\"\n");
    if gravity_given {
        s.push_str(&format!("gravity = {}\n", fv(robot.gravity)));
    }
    let body = |s: &mut String, name: &str, b: &RigidBody| {
        s.push_str(&format!(
            "\n[{name}]\nmass = {:?}\ncom = {}\ninertia = {}\n",
            b.mass,
            fv(b.com),
            fm(b.inertia)
        ));
    };
    body(&mut s, "platform", &robot.platform);
    if let Some(pl) = &robot.payload {
        body(&mut s, "payload", pl);
    }
    if let Some(keys) = wrench_keys {
        s.push_str("\n[wrench]\n");
        if keys[0] {
            s.push_str(&format!("force = {}\n", fv(robot.wrench_force)));
        }
        if keys[1] {
            s.push_str(&format!("at = {}\n", fv(robot.wrench_at)));
        }
        if keys[2] {
            s.push_str(&format!("moment = {}\n", fv(robot.wrench_moment)));
        }
    }
    for (leg, ex) in robot.legs.iter().zip(extras) {
        s.push_str("\n[[legs]]\n");
        let kind = match leg.kind {
            LegKind::Ups { .. } => "UPS",
            LegKind::Rus { .. } => "RUS",
            LegKind::Pus { .. } => "PUS",
        };
        s.push_str(&format!(
            "kind = \"{kind}\"\nplatform = {}\n",
            fv(leg.platform)
        ));
        if let Some(st) = ex.stroke {
            s.push_str(&format!("stroke = [{:?}, {:?}]\n", st[0], st[1]));
        }
        if let Some(f) = ex.force_limit {
            s.push_str(&format!("force_limit = {f:?}\n"));
        }
        if let Some(v) = ex.viscous {
            s.push_str(&format!("viscous = {v:?}\n"));
        }
        if let Some(c) = ex.coulomb {
            s.push_str(&format!("coulomb = {c:?}\n"));
        }
        match &leg.kind {
            LegKind::Ups {
                base,
                u_axis,
                cylinder,
                rod,
            } => {
                s.push_str(&format!("base = {}\nu_axis = {}\n", fv(*base), fv(*u_axis)));
                leg_body_toml(&mut s, "cylinder", cylinder);
                leg_body_toml(&mut s, "rod", rod);
            }
            LegKind::Rus {
                base,
                axis,
                crank_zero,
                u_axis,
                crank_length,
                rod_length,
                branch,
                crank,
                rod,
            } => {
                s.push_str(&format!(
                    "base = {}\naxis = {}\ncrank_zero = {}\ncrank_length = {:?}\nrod_length = {:?}\nbranch = {}\n",
                    fv(*base),
                    fv(*axis),
                    fv(*crank_zero),
                    crank_length,
                    rod_length,
                    *branch as i64
                ));
                if let Some(u) = u_axis {
                    s.push_str(&format!("u_axis = {}\n", fv(*u)));
                }
                leg_body_toml(&mut s, "crank", crank);
                leg_body_toml(&mut s, "rod", rod);
            }
            LegKind::Pus {
                base,
                rail,
                u_axis,
                rod_length,
                branch,
                slider_mass,
                rod,
            } => {
                s.push_str(&format!(
                    "base = {}\nrail = {}\nu_axis = {}\nrod_length = {:?}\nbranch = {}\n",
                    fv(*base),
                    fv(*rail),
                    fv(*u_axis),
                    rod_length,
                    *branch as i64
                ));
                s.push_str(&format!("[legs.slider]\nmass = {slider_mass:?}\n"));
                leg_body_toml(&mut s, "rod", rod);
            }
        }
    }
    s
}

/// A random state near the nominal pose (a few mm, a few degrees) with
/// moderate rates; `at_rest` zeroes the twist and accelerations. Re-drawn
/// until the oracle finds every leg comfortably away from singularities.
pub fn random_state(
    rng: &mut ChaCha8Rng,
    robot: &OracleRobot,
    nominal: &[f64; 6],
    at_rest: bool,
) -> [f64; 18] {
    loop {
        let mut s = nominal_state(nominal);
        for (i, x) in s.iter_mut().enumerate().take(6) {
            *x += if i < 3 {
                u(rng, -0.005, 0.005)
            } else {
                u(rng, -0.05, 0.05)
            };
        }
        if !at_rest {
            let scales = [0.3, 1.0, 3.0, 10.0];
            for (i, x) in s.iter_mut().enumerate().skip(6) {
                let h = scales[(i - 6) / 3];
                *x = u(rng, -h, h);
            }
        }
        let m = Motion::from_state(&s);
        let (p, r) = m.curve();
        if let Ok(ev) = evaluate(robot, p, r) {
            if ev.margin.iter().all(|&x| x > 0.15) && within_strokes(robot, &ev.q.map(|x| x.c0)) {
                return s;
            }
        }
    }
}
