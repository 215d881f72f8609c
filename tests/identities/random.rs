//! Seeded random robots of every leg kind and random states near their
//! nominal pose, for the identity tests.
//!
//! The oracle's generator (`tests/oracle/generate.rs`) lives in a private
//! module of `oracle` and rejects with the oracle's model, so it can be
//! neither reached nor used here; this one rejects with the engine's own
//! geometry only, which is all the identities need (they compare the
//! engine with itself).
//!
//! A robot is built around a nominal pose: the platform joints `b_i` and
//! that pose give the S-joint centres `B_i`, and every leg is laid out to
//! reach its `B_i` exactly there, away from its singularities. The robot is
//! kept as a [`Spec`] so that a test can change one thing (a mass, the
//! external wrench) and write the TOML text again.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};
use pardyn::kinematics::robot_geometry;
use pardyn::{Robot, State};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

pub type V3 = Vector3<f64>;
pub type M3 = Matrix3<f64>;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Ups,
    Rus,
    Pus,
    /// RUS legs whose U-joint's first axis is tilted in the crank frame
    /// (`u_axis`).
    RusTilted,
    /// Each leg of one of the kinds of [`Kind::ALL`], drawn at random.
    Mixed,
}

impl Kind {
    pub const ALL: [Kind; 4] = [Kind::Ups, Kind::Rus, Kind::Pus, Kind::RusTilted];

    /// Whether the actuated variable is a crank angle.
    pub fn is_rus(self) -> bool {
        matches!(self, Kind::Rus | Kind::RusTilted)
    }
}

/// A leg body of the file: mass, `com` along the leg, inertia.
#[derive(Clone, Copy, Debug)]
pub struct Body {
    pub mass: f64,
    pub com: f64,
    pub inertia: M3,
}

#[derive(Clone, Copy, Debug)]
pub enum LegSpec {
    Ups {
        base: V3,
        u_axis: V3,
        cylinder: Body,
        rod: Body,
    },
    Rus {
        base: V3,
        axis: V3,
        crank_zero: V3,
        /// Crank-frame components of the U-joint's first axis, if given.
        u_axis: Option<V3>,
        crank_length: f64,
        rod_length: f64,
        branch: i32,
        crank: Body,
        rod: Body,
    },
    Pus {
        base: V3,
        rail: V3,
        u_axis: V3,
        rod_length: f64,
        branch: i32,
        slider_mass: f64,
        rod: Body,
    },
}

#[derive(Clone, Copy, Debug)]
pub struct Leg {
    pub platform: V3,
    pub spec: LegSpec,
    pub viscous: f64,
    pub coulomb: f64,
}

/// A rigid body of the file (`[platform]`, `[payload]`).
#[derive(Clone, Copy, Debug)]
pub struct Rigid {
    pub mass: f64,
    pub com: V3,
    pub inertia: M3,
}

/// External wrench: force, point of application, free couple.
#[derive(Clone, Copy, Debug)]
pub struct Wrench {
    pub force: V3,
    pub at: V3,
    pub moment: V3,
}

/// A robot as data; [`Spec::toml`] writes it as a robot file.
#[derive(Clone, Debug)]
pub struct Spec {
    pub kind: Kind,
    pub gravity: V3,
    pub platform: Rigid,
    pub payload: Option<Rigid>,
    pub wrench: Option<Wrench>,
    pub legs: Vec<Leg>,
    /// x y z roll pitch yaw the legs were laid out for.
    pub nominal: [f64; 6],
    /// Largest `|b_i|`.
    pub radius: f64,
}

/// What the random robot may carry besides its bare mechanics.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Random viscous and Coulomb friction on some legs.
    pub friction: bool,
    /// Random gravity direction, payload and external wrench, each sometimes.
    pub loads: bool,
}

pub const BARE: Options = Options {
    friction: false,
    loads: false,
};
pub const LOADS: Options = Options {
    friction: false,
    loads: true,
};
pub const FULL: Options = Options {
    friction: true,
    loads: true,
};

fn v(x: V3) -> String {
    format!("[{:?}, {:?}, {:?}]", x.x, x.y, x.z)
}

fn m(x: &M3) -> String {
    let row = |r: usize| format!("[{:?}, {:?}, {:?}]", x[(r, 0)], x[(r, 1)], x[(r, 2)]);
    format!("[{}, {}, {}]", row(0), row(1), row(2))
}

fn body_toml(s: &mut String, name: &str, b: &Body) {
    s.push_str(&format!(
        "[legs.{name}]\nmass = {:?}\ncom = {:?}\ninertia = {}\n",
        b.mass,
        b.com,
        m(&b.inertia)
    ));
}

impl Spec {
    /// The robot file.
    pub fn toml(&self) -> String {
        let mut s = format!("name = \"identities-{:?}\"\n", self.kind);
        s.push_str(&format!("gravity = {}\n", v(self.gravity)));
        let rigid = |s: &mut String, name: &str, b: &Rigid| {
            s.push_str(&format!(
                "\n[{name}]\nmass = {:?}\ncom = {}\ninertia = {}\n",
                b.mass,
                v(b.com),
                m(&b.inertia)
            ));
        };
        rigid(&mut s, "platform", &self.platform);
        if let Some(p) = &self.payload {
            rigid(&mut s, "payload", p);
        }
        if let Some(w) = &self.wrench {
            s.push_str(&format!(
                "\n[wrench]\nforce = {}\nat = {}\nmoment = {}\n",
                v(w.force),
                v(w.at),
                v(w.moment)
            ));
        }
        for leg in &self.legs {
            s.push_str("\n[[legs]]\n");
            let kind = match leg.spec {
                LegSpec::Ups { .. } => "UPS",
                LegSpec::Rus { .. } => "RUS",
                LegSpec::Pus { .. } => "PUS",
            };
            s.push_str(&format!(
                "kind = \"{kind}\"\nplatform = {}\n",
                v(leg.platform)
            ));
            if leg.viscous != 0.0 {
                s.push_str(&format!("viscous = {:?}\n", leg.viscous));
            }
            if leg.coulomb != 0.0 {
                s.push_str(&format!("coulomb = {:?}\n", leg.coulomb));
            }
            match &leg.spec {
                LegSpec::Ups {
                    base,
                    u_axis,
                    cylinder,
                    rod,
                } => {
                    s.push_str(&format!("base = {}\nu_axis = {}\n", v(*base), v(*u_axis)));
                    body_toml(&mut s, "cylinder", cylinder);
                    body_toml(&mut s, "rod", rod);
                }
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
                } => {
                    s.push_str(&format!(
                        "base = {}\naxis = {}\ncrank_zero = {}\ncrank_length = {:?}\n\
                         rod_length = {:?}\nbranch = {branch}\n",
                        v(*base),
                        v(*axis),
                        v(*crank_zero),
                        crank_length,
                        rod_length,
                    ));
                    if let Some(u_axis) = u_axis {
                        s.push_str(&format!("u_axis = {}\n", v(*u_axis)));
                    }
                    body_toml(&mut s, "crank", crank);
                    body_toml(&mut s, "rod", rod);
                }
                LegSpec::Pus {
                    base,
                    rail,
                    u_axis,
                    rod_length,
                    branch,
                    slider_mass,
                    rod,
                } => {
                    s.push_str(&format!(
                        "base = {}\nrail = {}\nu_axis = {}\nrod_length = {:?}\nbranch = {branch}\n",
                        v(*base),
                        v(*rail),
                        v(*u_axis),
                        rod_length,
                    ));
                    s.push_str(&format!("[legs.slider]\nmass = {slider_mass:?}\n"));
                    body_toml(&mut s, "rod", rod);
                }
            }
        }
        s
    }

    /// The engine's robot of [`Spec::toml`].
    pub fn robot(&self) -> Robot {
        let text = self.toml();
        Robot::from_toml_str(&text, Path::new("identities-random.toml"))
            .unwrap_or_else(|e| panic!("the engine rejects a generated robot: {e}\n{text}"))
    }

    /// The nominal pose, at rest.
    pub fn nominal_state(&self) -> State {
        let n = &self.nominal;
        State::at_rest(V3::new(n[0], n[1], n[2]), V3::new(n[3], n[4], n[5]))
    }
}

pub fn u(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

pub fn u3(rng: &mut ChaCha8Rng, h: f64) -> V3 {
    V3::new(u(rng, -h, h), u(rng, -h, h), u(rng, -h, h))
}

/// A random direction of random, non-unit length.
fn direction(rng: &mut ChaCha8Rng) -> V3 {
    loop {
        let x = u3(rng, 1.0);
        let n = x.norm();
        if n > 0.3 && n < 1.0 {
            return x * (u(rng, 0.5, 2.0) / n);
        }
    }
}

/// A physically valid inertia about the centre of mass: `mass` spread over
/// four random points in a box of half-sizes `h` (exactly symmetric).
fn inertia(rng: &mut ChaCha8Rng, mass: f64, h: V3) -> M3 {
    let pts: Vec<V3> = (0..4)
        .map(|_| V3::new(u(rng, -h.x, h.x), u(rng, -h.y, h.y), u(rng, -h.z, h.z)))
        .collect();
    let mean = pts.iter().sum::<V3>() / 4.0;
    let mut i = M3::zeros();
    for p in &pts {
        let r = p - mean;
        i += (M3::identity() * r.norm_squared() - r * r.transpose()) * (0.25 * mass);
    }
    for (a, b) in [(1, 0), (2, 0), (2, 1)] {
        i[(a, b)] = i[(b, a)];
    }
    i
}

fn leg_body(rng: &mut ChaCha8Rng, com_max: f64) -> Body {
    let mass = u(rng, 0.05, 1.0);
    Body {
        mass,
        com: u(rng, 0.0, com_max),
        inertia: inertia(rng, mass, V3::new(0.03, 0.03, 0.2)),
    }
}

fn rigid(rng: &mut ChaCha8Rng, mass: f64, com: f64, size: f64) -> Rigid {
    Rigid {
        mass,
        com: u3(rng, com),
        inertia: inertia(rng, mass, V3::new(size, size, 0.4 * size)),
    }
}

/// `Exp(skew(phi))`.
pub fn exp_so3(phi: V3) -> M3 {
    Rotation3::new(phi).into_inner()
}

/// One leg of `kind` reaching `bpt` from near `base`, or `None` when the
/// draw is too close to one of its singularities.
fn leg(rng: &mut ChaCha8Rng, kind: Kind, base: V3, theta: f64, bpt: V3) -> Option<LegSpec> {
    let unit_cross = |a: V3, b: V3| a.normalize().cross(&b.normalize()).norm();
    Some(match kind {
        Kind::Ups => {
            let u_axis = direction(rng);
            if unit_cross(u_axis, bpt - base) < 0.3 {
                return None;
            }
            LegSpec::Ups {
                base,
                u_axis,
                cylinder: leg_body(rng, 0.3),
                rod: leg_body(rng, 0.3),
            }
        }
        Kind::Mixed => unreachable!("each leg is drawn with a kind of its own"),
        Kind::Rus | Kind::RusTilted => {
            let tangent = V3::new(-theta.sin(), theta.cos(), 0.0);
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let axis = (tangent + u3(rng, 0.3)) * (sign * u(rng, 0.5, 2.0));
            let crank_zero = direction(rng);
            let r = u(rng, 0.08, 0.2);
            let q0 = u(rng, -2.0, 2.0);
            let a = axis.normalize();
            let e0 = (crank_zero - a * a.dot(&crank_zero)).normalize();
            let f0 = a.cross(&e0);
            let crank_dir = e0 * q0.cos() + f0 * q0.sin();
            let c = base + crank_dir * r;
            let l = (bpt - c).norm();
            // Tilted: up to some 50 degrees from the motor axis, either sign.
            let u_axis = (kind == Kind::RusTilted).then(|| {
                let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                (V3::z() * sign + u3(rng, 0.6)) * u(rng, 0.5, 2.0)
            });
            let s1 = u_axis.map_or(a, |t| {
                let t = t.normalize();
                crank_dir * t.x + a.cross(&crank_dir) * t.y + a * t.z
            });
            if unit_cross(s1, bpt - c) < 0.3 {
                return None;
            }
            let d = bpt - base;
            let (p, q) = (d.dot(&e0), d.dot(&f0));
            let k = (d.norm_squared() + r * r - l * l) / (2.0 * r);
            let ratio = k / p.hypot(q);
            if ratio.abs() > 0.9 {
                return None;
            }
            let err = |s: f64| {
                let x = q.atan2(p) + s * ratio.acos() - q0;
                x.sin().abs() + (1.0 - x.cos())
            };
            let branch = if err(1.0) < err(-1.0) { 1 } else { -1 };
            let crank_mass = u(rng, 0.05, 1.0);
            LegSpec::Rus {
                base,
                axis,
                crank_zero,
                u_axis,
                crank_length: r,
                rod_length: l,
                branch,
                crank: Body {
                    mass: crank_mass,
                    com: u(rng, 0.0, r),
                    inertia: inertia(rng, crank_mass, V3::new(0.1, 0.02, 0.02)),
                },
                rod: leg_body(rng, 0.3),
            }
        }
        Kind::Pus => {
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let rail = (V3::z() + u3(rng, 0.5)) * (sign * u(rng, 0.5, 2.0));
            let e = rail.normalize();
            let q0 = u(rng, -0.2, 0.2);
            let c = base + e * q0;
            let l = (bpt - c).norm();
            let w = (bpt - c) / l;
            let u_axis = direction(rng);
            if w.dot(&e).abs() < 0.3 || unit_cross(u_axis, w) < 0.3 {
                return None;
            }
            let d = bpt - base;
            let de = d.dot(&e);
            let rad = (de * de - d.norm_squared() + l * l).max(0.0).sqrt();
            let branch = if (de + rad - q0).abs() < (de - rad - q0).abs() {
                1
            } else {
                -1
            };
            LegSpec::Pus {
                base,
                rail,
                u_axis,
                rod_length: l,
                branch,
                slider_mass: u(rng, 0.1, 2.0),
                rod: leg_body(rng, 0.3),
            }
        }
    })
}

/// Largest condition number (scaled 1-norm, the engine's own measure) a
/// generated robot may have at its nominal pose.
const CONDITION_MAX: f64 = 2000.0;

/// A random robot of `kind`: well conditioned at its nominal pose by the
/// engine's own measure, every leg Jacobian far from singular.
pub fn random_robot(rng: &mut ChaCha8Rng, kind: Kind, options: Options) -> Spec {
    for _ in 0..10_000 {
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
        let p0 = V3::new(nominal[0], nominal[1], nominal[2]);
        let r0 = pardyn::math::rotation_rpy(nominal[3], nominal[4], nominal[5]);
        let mut legs = Vec::new();
        for i in 0..6 {
            let j = (i / 2) as f64;
            let s = if i % 2 == 0 { -1.0 } else { 1.0 };
            let tb = 2.0 * PI * j / 3.0 + s * beta_b;
            let tp = 2.0 * PI * j / 3.0 + s * (PI / 3.0 - beta_p);
            let b = V3::new(rp * tp.cos(), rp * tp.sin(), u(rng, -0.05, 0.05)) + u3(rng, 0.02);
            let base = V3::new(rb * tb.cos(), rb * tb.sin(), 0.0) + u3(rng, 0.02);
            let bpt = p0 + r0 * b;
            let leg_kind = match kind {
                Kind::Mixed => Kind::ALL[rng.random_range(0..Kind::ALL.len())],
                kind => kind,
            };
            let spec = (0..100).find_map(|_| leg(rng, leg_kind, base, tb, bpt));
            let Some(spec) = spec else {
                break;
            };
            let (viscous, coulomb) = if options.friction {
                (
                    if rng.random_bool(0.5) {
                        u(rng, 0.0, 20.0)
                    } else {
                        0.0
                    },
                    if rng.random_bool(0.5) {
                        u(rng, 0.0, 5.0)
                    } else {
                        0.0
                    },
                )
            } else {
                (0.0, 0.0)
            };
            legs.push(Leg {
                platform: b,
                spec,
                viscous,
                coulomb,
            });
        }
        if legs.len() < 6 {
            continue;
        }
        let radius = legs.iter().map(|l| l.platform.norm()).fold(0.0, f64::max);
        let platform_mass = u(rng, 0.5, 5.0);
        let mut spec = Spec {
            kind,
            gravity: V3::new(0.0, 0.0, -9.81),
            platform: rigid(rng, platform_mass, 0.05, rp),
            payload: None,
            wrench: None,
            legs,
            nominal,
            radius,
        };
        if options.loads {
            if rng.random_bool(0.5) {
                spec.gravity = direction(rng).normalize() * u(rng, 5.0, 15.0);
            }
            if rng.random_bool(0.5) {
                let mass = u(rng, 0.2, 3.0);
                let mut p = rigid(rng, mass, 0.1, 0.1);
                p.com.z = u(rng, 0.0, 0.15);
                spec.payload = Some(p);
            }
            if rng.random_bool(0.5) {
                spec.wrench = Some(Wrench {
                    force: u3(rng, 20.0),
                    at: u3(rng, 0.2),
                    moment: u3(rng, 5.0),
                });
            }
        }
        if well_posed(&spec.robot(), &spec.nominal_state(), 0.05) {
            return spec;
        }
    }
    panic!("no well-posed {kind:?} robot in 10000 draws: the engine finds every pose singular");
}

/// The pose of `state` is `ok` for the engine, with every leg Jacobian's
/// `|det J_i| / prod |column|` above `margin` and the robot's condition
/// number below [`CONDITION_MAX`].
pub fn well_posed(robot: &Robot, state: &State, margin: f64) -> bool {
    let Ok(g) = robot_geometry(robot, state).geometry else {
        return false;
    };
    let legs_ok = g.legs.iter().all(|l| {
        let scale: f64 = (0..3).map(|j| l.jacobian.column(j).norm()).product();
        l.jacobian.determinant().abs() > margin * scale
    });
    legs_ok && g.condition < CONDITION_MAX
}

/// A random state within a few mm and degrees of the nominal pose, with
/// moderate rates (m/s, rad/s, m/s^2, rad/s^2) unless `at_rest`, re-drawn
/// until the engine finds it well posed.
pub fn random_state(rng: &mut ChaCha8Rng, spec: &Spec, robot: &Robot, at_rest: bool) -> State {
    for _ in 0..10_000 {
        let mut x = [0.0; 18];
        x[..6].copy_from_slice(&spec.nominal);
        for (i, xi) in x.iter_mut().enumerate().take(6) {
            *xi += if i < 3 {
                u(rng, -0.005, 0.005)
            } else {
                u(rng, -0.05, 0.05)
            };
        }
        if !at_rest {
            let scales = [0.3, 1.0, 3.0, 10.0];
            for (i, xi) in x.iter_mut().enumerate().skip(6) {
                let h = scales[(i - 6) / 3];
                *xi = u(rng, -h, h);
            }
        }
        let s = State::from_array(&x);
        if well_posed(robot, &s, 0.03) {
            return s;
        }
    }
    panic!(
        "no well-posed state near the nominal pose in 10000 draws\n{}",
        spec.toml()
    );
}
