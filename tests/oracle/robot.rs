//! The oracle's own reading of a robot file, written from
//! `docs/robot-format.md` alone: the TOML text is parsed with the `toml`
//! crate into a generic table and walked by hand, so not even the engine's
//! serde structs are shared. Unknown keys are rejected, as the contract says.

use super::jet::{f_norm, f_unit, F3, F33};

/// A rigid body fixed to the platform (the platform itself or the payload).
#[derive(Clone, Debug)]
pub struct RigidBody {
    pub mass: f64,
    /// Centre of mass, platform frame.
    pub com: F3,
    /// About the centre of mass, platform-frame axes.
    pub inertia: F33,
}

/// A leg body (cylinder, rod, crank): its centre of mass is given by a
/// distance along the leg or crank, its inertia in the body's own frame.
#[derive(Clone, Debug)]
pub struct LegBody {
    pub mass: f64,
    pub com: f64,
    pub inertia: F33,
}

#[derive(Clone, Debug)]
pub enum LegKind {
    Ups {
        base: F3,
        u_axis: F3,
        cylinder: LegBody,
        rod: LegBody,
    },
    Rus {
        base: F3,
        axis: F3,
        crank_zero: F3,
        /// First U-joint axis in crank components (x along the crank, y =
        /// axis x crank, z the motor axis); `None`: the motor axis.
        u_axis: Option<F3>,
        crank_length: f64,
        rod_length: f64,
        branch: f64,
        crank: LegBody,
        rod: LegBody,
    },
    Pus {
        base: F3,
        rail: F3,
        u_axis: F3,
        rod_length: f64,
        branch: f64,
        slider_mass: f64,
        rod: LegBody,
    },
}

#[derive(Clone, Debug)]
pub struct Leg {
    pub kind: LegKind,
    /// S-joint centre `b_i`, platform frame.
    pub platform: F3,
    pub viscous: f64,
    pub coulomb: f64,
    /// Inclusive `[min, max]` of `q_i`, if given.
    pub stroke: Option<[f64; 2]>,
    /// The platform-side axis (platform frame) of a U-joint at `b_i`;
    /// `None` for the default ball joint.
    pub platform_u: Option<F3>,
}

#[derive(Clone, Debug)]
pub struct OracleRobot {
    pub gravity: F3,
    pub platform: RigidBody,
    pub payload: Option<RigidBody>,
    pub wrench_force: F3,
    pub wrench_at: F3,
    pub wrench_moment: F3,
    pub legs: Vec<Leg>,
    /// The platform's free directions as unit twists `[v, w]` in base
    /// axes, one per actuator: the six unit twists without `dof`.
    pub free: Vec<[f64; 6]>,
}

type Table = toml::Table;
type Res<T> = Result<T, String>;

fn check_keys(t: &Table, allowed: &[&str], what: &str) -> Res<()> {
    for k in t.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(format!("unknown key `{k}` in {what}"));
        }
    }
    Ok(())
}

fn num(v: &toml::Value, what: &str) -> Res<f64> {
    match v {
        toml::Value::Float(x) => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as f64),
        _ => Err(format!("{what}: not a number")),
    }
}

fn get<'a>(t: &'a Table, key: &str, what: &str) -> Res<&'a toml::Value> {
    t.get(key)
        .ok_or_else(|| format!("missing key `{key}` in {what}"))
}

fn get_num(t: &Table, key: &str, what: &str) -> Res<f64> {
    num(get(t, key, what)?, &format!("{what}.{key}"))
}

fn opt_num(t: &Table, key: &str, what: &str) -> Res<Option<f64>> {
    t.get(key)
        .map(|v| num(v, &format!("{what}.{key}")))
        .transpose()
}

fn vec3(v: &toml::Value, what: &str) -> Res<F3> {
    let a = v
        .as_array()
        .ok_or_else(|| format!("{what}: not an array"))?;
    if a.len() != 3 {
        return Err(format!("{what}: needs 3 numbers"));
    }
    Ok([num(&a[0], what)?, num(&a[1], what)?, num(&a[2], what)?])
}

fn get_vec3(t: &Table, key: &str, what: &str) -> Res<F3> {
    vec3(get(t, key, what)?, &format!("{what}.{key}"))
}

fn opt_vec3(t: &Table, key: &str, what: &str) -> Res<F3> {
    match t.get(key) {
        Some(v) => vec3(v, &format!("{what}.{key}")),
        None => Ok([0.0; 3]),
    }
}

fn mat3(v: &toml::Value, what: &str) -> Res<F33> {
    let a = v
        .as_array()
        .ok_or_else(|| format!("{what}: not an array"))?;
    if a.len() != 3 {
        return Err(format!("{what}: needs 3 rows"));
    }
    Ok([vec3(&a[0], what)?, vec3(&a[1], what)?, vec3(&a[2], what)?])
}

fn table<'a>(t: &'a Table, key: &str, what: &str) -> Res<&'a Table> {
    get(t, key, what)?
        .as_table()
        .ok_or_else(|| format!("{what}.{key}: not a table"))
}

fn rigid_body(t: &Table, what: &str) -> Res<RigidBody> {
    check_keys(t, &["mass", "com", "inertia"], what)?;
    Ok(RigidBody {
        mass: get_num(t, "mass", what)?,
        com: get_vec3(t, "com", what)?,
        inertia: mat3(get(t, "inertia", what)?, &format!("{what}.inertia"))?,
    })
}

fn leg_body(t: &Table, what: &str) -> Res<LegBody> {
    check_keys(t, &["mass", "com", "inertia"], what)?;
    Ok(LegBody {
        mass: get_num(t, "mass", what)?,
        com: get_num(t, "com", what)?,
        inertia: mat3(get(t, "inertia", what)?, &format!("{what}.inertia"))?,
    })
}

fn branch(t: &Table, what: &str) -> Res<f64> {
    let b = get_num(t, "branch", what)?;
    if b == 1.0 || b == -1.0 {
        Ok(b)
    } else {
        Err(format!("{what}.branch must be +1 or -1"))
    }
}

const COMMON: [&str; 8] = [
    "kind",
    "platform",
    "stroke",
    "force_limit",
    "viscous",
    "coulomb",
    "platform_joint",
    "platform_axis",
];

fn leg(t: &Table, i: usize) -> Res<Leg> {
    let what = format!("legs[{i}]");
    let what = what.as_str();
    let kind = get(t, "kind", what)?
        .as_str()
        .ok_or_else(|| format!("{what}.kind: not a string"))?;
    let extra: &[&str] = match kind {
        "UPS" => &["base", "u_axis", "cylinder", "rod"],
        "RUS" => &[
            "base",
            "axis",
            "crank_zero",
            "u_axis",
            "crank_length",
            "rod_length",
            "branch",
            "crank",
            "rod",
        ],
        "PUS" => &[
            "base",
            "rail",
            "u_axis",
            "rod_length",
            "branch",
            "slider",
            "rod",
        ],
        other => return Err(format!("{what}: unknown kind `{other}`")),
    };
    let allowed: Vec<&str> = COMMON.iter().chain(extra.iter()).copied().collect();
    check_keys(t, &allowed, what)?;
    let rod = || leg_body(table(t, "rod", what)?, &format!("{what}.rod"));
    let nonzero = |v: F3, key: &str| {
        if f_norm(v) > 0.0 {
            Ok(v)
        } else {
            Err(format!("{what}.{key} is zero"))
        }
    };
    let kind = match kind {
        "UPS" => LegKind::Ups {
            base: get_vec3(t, "base", what)?,
            u_axis: nonzero(get_vec3(t, "u_axis", what)?, "u_axis")?,
            cylinder: leg_body(table(t, "cylinder", what)?, &format!("{what}.cylinder"))?,
            rod: rod()?,
        },
        "RUS" => LegKind::Rus {
            base: get_vec3(t, "base", what)?,
            axis: nonzero(get_vec3(t, "axis", what)?, "axis")?,
            crank_zero: get_vec3(t, "crank_zero", what)?,
            u_axis: match t.get("u_axis") {
                Some(v) => Some(nonzero(vec3(v, &format!("{what}.u_axis"))?, "u_axis")?),
                None => None,
            },
            crank_length: get_num(t, "crank_length", what)?,
            rod_length: get_num(t, "rod_length", what)?,
            branch: branch(t, what)?,
            crank: leg_body(table(t, "crank", what)?, &format!("{what}.crank"))?,
            rod: rod()?,
        },
        _ => {
            let slider = table(t, "slider", what)?;
            check_keys(slider, &["mass"], &format!("{what}.slider"))?;
            LegKind::Pus {
                base: get_vec3(t, "base", what)?,
                rail: nonzero(get_vec3(t, "rail", what)?, "rail")?,
                u_axis: nonzero(get_vec3(t, "u_axis", what)?, "u_axis")?,
                rod_length: get_num(t, "rod_length", what)?,
                branch: branch(t, what)?,
                slider_mass: get_num(slider, "mass", &format!("{what}.slider"))?,
                rod: rod()?,
            }
        }
    };
    Ok(Leg {
        kind,
        platform: get_vec3(t, "platform", what)?,
        viscous: opt_num(t, "viscous", what)?.unwrap_or(0.0),
        coulomb: opt_num(t, "coulomb", what)?.unwrap_or(0.0),
        stroke: match t.get("stroke") {
            Some(v) => {
                let a = v
                    .as_array()
                    .filter(|a| a.len() == 2)
                    .ok_or_else(|| format!("{what}.stroke: needs [min, max]"))?;
                Some([num(&a[0], what)?, num(&a[1], what)?])
            }
            None => None,
        },
        platform_u: match t.get("platform_joint").map(|v| v.as_str()) {
            None | Some(Some("S")) => None,
            Some(Some("U")) => Some(f_unit(nonzero(
                get_vec3(t, "platform_axis", what)?,
                "platform_axis",
            )?)),
            _ => return Err(format!("{what}.platform_joint: not \"S\" or \"U\"")),
        },
    })
}

/// The free twists of `dof` (names of pose coordinates), from the contract:
/// x, y, z move the platform along the base axes; a single free angle turns
/// it about its own axis at home (yaw about z, pitch about `Rz(yaw) y`,
/// roll about `Rz(yaw) Ry(pitch) x`), all three about every axis.
fn free_twists(dof: &toml::Value, home: [f64; 6]) -> Res<Vec<[f64; 6]>> {
    let names: Vec<&str> = dof
        .as_array()
        .ok_or("dof: not an array")?
        .iter()
        .map(|v| v.as_str().ok_or_else(|| "dof: not a string".to_string()))
        .collect::<Res<_>>()?;
    let unit = |k: usize| {
        let mut t = [0.0; 6];
        t[k] = 1.0;
        t
    };
    let mut out = Vec::new();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        if names.contains(axis) {
            out.push(unit(k));
        }
    }
    let angles: Vec<&str> = ["roll", "pitch", "yaw"]
        .into_iter()
        .filter(|a| names.contains(a))
        .collect();
    let [_, _, _, _, pitch, yaw] = home;
    let (cy, sy) = (yaw.cos(), yaw.sin());
    match angles.as_slice() {
        [] => {}
        ["yaw"] => out.push(unit(5)),
        ["pitch"] => out.push([0.0, 0.0, 0.0, -sy, cy, 0.0]),
        ["roll"] => {
            let (cp, sp) = (pitch.cos(), pitch.sin());
            out.push([0.0, 0.0, 0.0, cy * cp, sy * cp, -sp]);
        }
        [_, _, _] => out.extend([unit(3), unit(4), unit(5)]),
        _ => return Err("dof: two free angles".to_string()),
    }
    Ok(out)
}

impl OracleRobot {
    pub fn parse(text: &str) -> Res<OracleRobot> {
        let t: Table = toml::from_str(text).map_err(|e| e.to_string())?;
        check_keys(
            &t,
            &[
                "name", "gravity", "home", "platform", "payload", "wrench", "legs", "dof",
            ],
            "robot",
        )?;
        let gravity = match t.get("gravity") {
            Some(v) => vec3(v, "gravity")?,
            None => [0.0, 0.0, -9.81],
        };
        let platform = rigid_body(table(&t, "platform", "robot")?, "platform")?;
        let payload = match t.get("payload") {
            Some(v) => Some(rigid_body(
                v.as_table().ok_or("payload: not a table")?,
                "payload",
            )?),
            None => None,
        };
        let (mut wf, mut wa, mut wm) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        if let Some(v) = t.get("wrench") {
            let w = v.as_table().ok_or("wrench: not a table")?;
            check_keys(w, &["force", "at", "moment"], "wrench")?;
            wf = opt_vec3(w, "force", "wrench")?;
            wa = opt_vec3(w, "at", "wrench")?;
            wm = opt_vec3(w, "moment", "wrench")?;
        }
        let legs_v = get(&t, "legs", "robot")?
            .as_array()
            .ok_or("legs: not an array of tables")?;
        let home = match t.get("home") {
            Some(v) => {
                let a = v
                    .as_array()
                    .filter(|a| a.len() == 6)
                    .ok_or("home: 6 numbers")?;
                let mut h = [0.0; 6];
                for (slot, x) in h.iter_mut().zip(a) {
                    *slot = num(x, "home")?;
                }
                h
            }
            None => [0.0; 6],
        };
        let free = match t.get("dof") {
            Some(v) => free_twists(v, home)?,
            None => (0..6)
                .map(|k| std::array::from_fn(|j| if j == k { 1.0 } else { 0.0 }))
                .collect(),
        };
        if legs_v.len() != free.len() {
            return Err(format!(
                "need one leg per degree of freedom ({}), got {}",
                free.len(),
                legs_v.len()
            ));
        }
        let mut legs = Vec::with_capacity(6);
        for (i, l) in legs_v.iter().enumerate() {
            legs.push(leg(
                l.as_table()
                    .ok_or_else(|| format!("legs[{i}]: not a table"))?,
                i,
            )?);
        }
        Ok(OracleRobot {
            gravity,
            platform,
            payload,
            wrench_force: wf,
            wrench_at: wa,
            wrench_moment: wm,
            legs,
            free,
        })
    }
}
