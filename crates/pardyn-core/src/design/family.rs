//! A robot family: a 6-UPS hexapod described by a few numbers, from which
//! each member's robot file is written. The geometry is the usual
//! "semi-regular" hexapod (the seed robot is one member):
//!
//! - base joints on a circle of radius `base_radius`, in three pairs
//!   centred at 0, 120 and 240 deg, the two joints of a pair
//!   `base_spacing` deg apart: leg `2k+1` at `120 k - base_spacing / 2`,
//!   leg `2k+2` at `120 k + base_spacing / 2`;
//! - platform joints on a circle of radius `platform_radius`, in pairs
//!   centred at 60, 180 and 300 deg, `platform_spacing` deg apart: leg
//!   `2k+1` at `120 k - 60 + platform_spacing / 2`, leg `2k+2` at
//!   `120 k + 60 - platform_spacing / 2`, so each leg crosses to the
//!   neighbouring pair;
//! - each U-joint's first axis horizontal and tangent to the base circle;
//! - home `[0, 0, home_height, 0, 0, 0]`, stroke `[stroke_min, stroke_max]`.
//!
//! The legs' bodies are either the same for every member (`mass_rule =
//! "fixed"`) or follow from the stroke (`"per_length"`): the cylinder is a
//! solid cylinder of length `stroke_min` (the retracted leg) and the rod
//! one of length `stroke_max - stroke_min` (the travel), each of the given
//! radius and linear density, centre of mass at mid-length. See
//! `docs/design.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::math::{Mat3, Real, Vec3, LEGS};
use crate::model::reader::{parse_toml, TableReader};
use crate::model::{ModelError, Robot};

/// The parameters of a family, in this order everywhere (`designs.parquet`
/// columns, `--set`).
pub const PARAMETERS: [&str; 7] = [
    "base_radius",
    "platform_radius",
    "base_spacing",
    "platform_spacing",
    "home_height",
    "stroke_min",
    "stroke_max",
];

/// Unit of each parameter of [`PARAMETERS`].
pub const PARAMETER_UNITS: [&str; 7] = ["m", "m", "deg", "deg", "m", "m", "m"];

/// Number of parameters.
pub const PARAMETER_COUNT: usize = PARAMETERS.len();

/// Values of every parameter, in [`PARAMETERS`] order.
pub type Parameters = [Real; PARAMETER_COUNT];

/// How a member's leg bodies are made.
#[derive(Clone, Debug, PartialEq)]
enum LegBodies {
    /// The same cylinder and rod for every member, as robot-file tables.
    Fixed { cylinder: Body, rod: Body },
    /// Solid cylinders from the stroke: `density` kg/m, `radius` m.
    PerLength {
        cylinder_density: Real,
        rod_density: Real,
        radius: Real,
    },
}

/// A leg body as the robot file writes it: mass, centre-of-mass distance
/// along the leg, inertia about the centre of mass in the leg frame.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Body {
    mass: Real,
    com: Real,
    inertia: Mat3,
}

/// A validated family file.
#[derive(Clone, Debug, PartialEq)]
pub struct Family {
    /// The family's `name`: members are named `<name>-<variant>`.
    pub name: String,
    /// The family file.
    pub path: PathBuf,
    /// Its text, for provenance.
    pub text: String,
    /// The nominal member: the `[parameters]` table.
    pub nominal: Parameters,
    gravity: Vec3,
    platform: (Real, Vec3, Mat3),
    legs: LegBodies,
    force_limit: Option<Real>,
    friction: (Real, Real),
}

impl Family {
    /// Reads and validates a family file.
    pub fn from_file(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|error| ModelError::Read {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Validates family text; `path` names the file in messages.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, ModelError> {
        let table = parse_toml(text, path)?;
        let mut root = TableReader::new(path, String::new(), &table);
        let name = root.string("name")?.to_string();
        let kind = root.string("kind")?;
        if kind != "UPS" {
            return Err(root.error(
                "kind",
                format!("`{kind}`: families are 6-UPS hexapods (`kind = \"UPS\"`)"),
            ));
        }
        let gravity = root
            .optional_vector("gravity")?
            .unwrap_or(Vec3::from(crate::model::DEFAULT_GRAVITY));
        let mut p = root.table("parameters")?;
        let mut nominal = [0.0; PARAMETER_COUNT];
        for (k, key) in PARAMETERS.iter().enumerate() {
            nominal[k] = p.number(key)?;
        }
        if let Err((k, problem)) = check_parameters(&nominal) {
            return Err(p.error(PARAMETERS[k], problem));
        }
        p.finish()?;
        let mut t = root.table("platform")?;
        let platform = (t.positive("mass")?, t.vector("com")?, t.matrix("inertia")?);
        crate::model::check_inertia(&t, "inertia", &platform.2, true)?;
        t.finish()?;
        let mut l = root.table("legs")?;
        let force_limit = match l.optional_number("force_limit")? {
            Some(x) if x > 0.0 => Some(x),
            Some(x) => return Err(l.error("force_limit", format!("must be positive, found {x}"))),
            None => None,
        };
        let friction = (
            l.non_negative_or_zero("viscous")?,
            l.non_negative_or_zero("coulomb")?,
        );
        let rule = l.string("mass_rule")?;
        let legs = match rule {
            "fixed" => LegBodies::Fixed {
                cylinder: leg_body(l.table("cylinder")?)?,
                rod: leg_body(l.table("rod")?)?,
            },
            "per_length" => LegBodies::PerLength {
                cylinder_density: l.positive("cylinder_density")?,
                rod_density: l.positive("rod_density")?,
                radius: l.positive("radius")?,
            },
            other => {
                return Err(l.error(
                    "mass_rule",
                    format!("`{other}`: expected \"fixed\" or \"per_length\""),
                ))
            }
        };
        l.finish()?;
        root.finish()?;
        Ok(Self {
            name,
            path: path.to_path_buf(),
            text: text.to_string(),
            nominal,
            gravity,
            platform,
            legs,
            force_limit,
            friction,
        })
    }

    /// Index of a parameter by name.
    pub fn parameter(name: &str) -> Option<usize> {
        PARAMETERS.iter().position(|p| *p == name)
    }

    /// The robot-file table of the member with `values`, named `name`.
    pub fn robot_table(&self, values: &Parameters, name: &str) -> toml::Table {
        let [rb, rp, sb, sp, height, lo, hi] = *values;
        let mut root = toml::Table::new();
        root.insert("name".into(), name.into());
        root.insert("gravity".into(), vector(&self.gravity));
        root.insert("home".into(), numbers(&[0.0, 0.0, height, 0.0, 0.0, 0.0]));
        let (mass, com, inertia) = &self.platform;
        let mut platform = toml::Table::new();
        platform.insert("mass".into(), (*mass).into());
        platform.insert("com".into(), vector(com));
        platform.insert("inertia".into(), matrix(inertia));
        root.insert("platform".into(), platform.into());
        let (cylinder, rod) = self.leg_bodies(lo, hi);
        let legs: Vec<toml::Value> = (0..LEGS)
            .map(|i| {
                let (base, platform) = joint_angles(i, sb, sp);
                let mut leg = toml::Table::new();
                leg.insert("kind".into(), "UPS".into());
                leg.insert(
                    "base".into(),
                    vector(&Vec3::new(rb * base.cos(), rb * base.sin(), 0.0)),
                );
                leg.insert(
                    "platform".into(),
                    vector(&Vec3::new(rp * platform.cos(), rp * platform.sin(), 0.0)),
                );
                leg.insert(
                    "u_axis".into(),
                    vector(&Vec3::new(-base.sin(), base.cos(), 0.0)),
                );
                leg.insert("stroke".into(), numbers(&[lo, hi]));
                if let Some(f) = self.force_limit {
                    leg.insert("force_limit".into(), f.into());
                }
                let (viscous, coulomb) = self.friction;
                if viscous > 0.0 {
                    leg.insert("viscous".into(), viscous.into());
                }
                if coulomb > 0.0 {
                    leg.insert("coulomb".into(), coulomb.into());
                }
                for (key, body) in [("cylinder", &cylinder), ("rod", &rod)] {
                    let mut t = toml::Table::new();
                    t.insert("mass".into(), body.mass.into());
                    t.insert("com".into(), body.com.into());
                    t.insert("inertia".into(), matrix(&body.inertia));
                    leg.insert(key.into(), t.into());
                }
                leg.into()
            })
            .collect();
        root.insert("legs".into(), legs.into());
        root
    }

    /// The robot file of the member with `values`, named `name`: the
    /// member's table, so it reads back to exactly the robot a study
    /// evaluates, under a comment giving the family and the parameters.
    pub fn robot_toml(&self, values: &Parameters, name: &str) -> String {
        let mut s = String::with_capacity(4096);
        let _ = writeln!(
            s,
            "# Member of the robot family `{}` ({}):",
            self.name,
            self.path.display()
        );
        for (k, key) in PARAMETERS.iter().enumerate() {
            let _ = writeln!(s, "#   {key} = {:?} {}", values[k], PARAMETER_UNITS[k]);
        }
        s.push_str(&toml::to_string(&self.robot_table(values, name)).unwrap_or_default());
        s
    }

    /// The member with `values` as a validated robot; `path` names it in
    /// messages and provenance.
    pub fn member(
        &self,
        values: &Parameters,
        name: &str,
        path: &Path,
    ) -> Result<Robot, ModelError> {
        Robot::from_table(&self.robot_table(values, name), path)
    }

    fn leg_bodies(&self, lo: Real, hi: Real) -> (Body, Body) {
        match &self.legs {
            LegBodies::Fixed { cylinder, rod } => (*cylinder, *rod),
            LegBodies::PerLength {
                cylinder_density,
                rod_density,
                radius,
            } => (
                solid_cylinder(*cylinder_density, lo, *radius),
                solid_cylinder(*rod_density, hi - lo, *radius),
            ),
        }
    }
}

/// Checks a member's parameters: `Err((index, problem))` for the first
/// value no hexapod of this family can have.
pub fn check_parameters(values: &Parameters) -> Result<(), (usize, String)> {
    let [rb, rp, sb, sp, height, lo, hi] = *values;
    let positive = [(0, rb), (1, rp), (4, height), (5, lo)];
    for (k, x) in positive {
        if !(x.is_finite() && x > 0.0) {
            return Err((k, format!("must be positive, found {x}")));
        }
    }
    for (k, x) in [(2, sb), (3, sp)] {
        if !(x.is_finite() && (0.0..120.0).contains(&x)) {
            return Err((
                k,
                format!(
                    "the two joints of a pair must be 0 to 120 deg apart (exclusive), found {x}"
                ),
            ));
        }
    }
    if !(hi.is_finite() && hi > lo) {
        return Err((6, format!("must be above stroke_min ({lo}), found {hi}")));
    }
    Ok(())
}

/// Base and platform joint angles of leg `i` (rad).
fn joint_angles(i: usize, base_spacing: Real, platform_spacing: Real) -> (Real, Real) {
    let centre = 120.0 * (i / 2) as Real;
    let (base, platform) = if i.is_multiple_of(2) {
        (
            centre - base_spacing / 2.0,
            centre - 60.0 + platform_spacing / 2.0,
        )
    } else {
        (
            centre + base_spacing / 2.0,
            centre + 60.0 - platform_spacing / 2.0,
        )
    };
    (base.to_radians(), platform.to_radians())
}

/// A solid cylinder of `density` kg/m, `length` and `radius`, its centre
/// of mass at mid-length; leg frame z along its axis.
fn solid_cylinder(density: Real, length: Real, radius: Real) -> Body {
    let mass = density * length;
    let transverse = mass * (3.0 * radius * radius + length * length) / 12.0;
    let axial = mass * radius * radius / 2.0;
    Body {
        mass,
        com: length / 2.0,
        inertia: Mat3::from_diagonal(&Vec3::new(transverse, transverse, axial)),
    }
}

fn leg_body(mut t: TableReader<'_>) -> Result<Body, ModelError> {
    let body = Body {
        mass: t.positive("mass")?,
        com: t.number("com")?,
        inertia: t.matrix("inertia")?,
    };
    crate::model::check_inertia(&t, "inertia", &body.inertia, false)?;
    t.finish()?;
    Ok(body)
}

fn numbers(x: &[Real]) -> toml::Value {
    x.iter()
        .map(|&v| toml::Value::Float(v))
        .collect::<Vec<_>>()
        .into()
}

fn vector(v: &Vec3) -> toml::Value {
    numbers(v.as_slice())
}

fn matrix(m: &Mat3) -> toml::Value {
    (0..3)
        .map(|r| numbers(&[m[(r, 0)], m[(r, 1)], m[(r, 2)]]))
        .collect::<Vec<_>>()
        .into()
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) const SEED_FAMILY: &str = r#"
name = "seed-family"
kind = "UPS"

[parameters]
base_radius = 0.50
platform_radius = 0.30
base_spacing = 30.0
platform_spacing = 30.0
home_height = 0.533
stroke_min = 0.40
stroke_max = 1.10

[platform]
mass = 0.8294487223190397
com = [0.0, 0.0, 0.0]
inertia = [[0.0080, 0.0, 0.0], [0.0, 0.0080, 0.0], [0.0, 0.0, 0.0150]]

[legs]
force_limit = 20.0
mass_rule = "fixed"

[legs.cylinder]
mass = 0.020
com = 0.10
inertia = [[8.0e-5, 0.0, 0.0], [0.0, 8.0e-5, 0.0], [0.0, 0.0, 2.0e-6]]

[legs.rod]
mass = 0.010
com = 0.12
inertia = [[5.0e-5, 0.0, 0.0], [0.0, 5.0e-5, 0.0], [0.0, 0.0, 1.0e-6]]
"#;

    fn family(text: &str) -> Family {
        Family::from_toml_str(text, Path::new("f.toml")).expect("family")
    }

    /// The seed robot's file gives its joints to 15 digits; the family's
    /// nominal member must place them there.
    #[test]
    fn the_nominal_seed_family_member_is_the_seed_robot() {
        let f = family(SEED_FAMILY);
        let robot = f
            .member(&f.nominal, "m", Path::new("m.toml"))
            .expect("member");
        let base = [
            [0.482962913144534, -0.12940952255126],
            [0.482962913144534, 0.12940952255126],
            [-0.12940952255126, 0.482962913144534],
            [-0.353553390593274, 0.353553390593274],
            [-0.353553390593274, -0.353553390593274],
            [-0.12940952255126, -0.482962913144534],
        ];
        let platform = [
            [0.212132034355964, -0.212132034355964],
            [0.212132034355964, 0.212132034355964],
            [0.077645713530756, 0.289777747886721],
            [-0.28977774788672, 0.077645713530756],
            [-0.289777747886721, -0.077645713530756],
            [0.077645713530756, -0.289777747886721],
        ];
        for (i, leg) in robot.legs.iter().enumerate() {
            let crate::model::LegKind::Ups {
                base: a, u_axis, ..
            } = leg.kind
            else {
                panic!("UPS expected");
            };
            let b = leg.platform_point;
            assert!((a.x - base[i][0]).abs() < 1e-14 && (a.y - base[i][1]).abs() < 1e-14);
            assert!((b.x - platform[i][0]).abs() < 1e-14 && (b.y - platform[i][1]).abs() < 1e-14);
            assert!(
                u_axis.dot(&a).abs() < 1e-15,
                "u_axis tangent to the base circle"
            );
            assert_eq!(leg.stroke, Some([0.40, 1.10]));
            assert_eq!(leg.force_limit, Some(20.0));
        }
        assert_eq!(robot.home, Some([0.0, 0.0, 0.533, 0.0, 0.0, 0.0]));
    }

    /// The written file is what a study evaluates: read back, it is the
    /// same robot to the last bit.
    #[test]
    fn a_members_robot_file_reads_back_to_the_member() {
        let f = family(SEED_FAMILY);
        let mut values = f.nominal;
        values[0] = 0.1 + 0.2 + 0.3;
        values[3] = 1.0 / 3.0;
        let member = f.member(&values, "m", Path::new("m.toml")).expect("member");
        let text = f.robot_toml(&values, "m");
        let read = Robot::from_toml_str(&text, Path::new("m.toml")).expect("robot file");
        assert_eq!(format!("{read:?}"), format!("{member:?}"));
        assert!(text.starts_with("# Member of the robot family `seed-family`"));
    }

    #[test]
    fn per_length_legs_are_solid_cylinders_of_the_stroke() {
        let text = SEED_FAMILY.replace(
            "mass_rule = \"fixed\"",
            "mass_rule = \"per_length\"\ncylinder_density = 0.5\nrod_density = 0.25\nradius = 0.02",
        );
        let cut = text.find("\n[legs.cylinder]").expect("cylinder table");
        let f = family(&text[..cut]);
        let robot = f
            .member(&f.nominal, "m", Path::new("m.toml"))
            .expect("member");
        // Cylinder 0.5 kg/m x 0.40 m, rod 0.25 kg/m x 0.70 m.
        let leg = &robot.legs[0];
        assert!((leg.mass - (0.2 + 0.175)).abs() < 1e-15, "{}", leg.mass);
        let (_, rod) = f.leg_bodies(0.4, 1.1);
        let (l, r) = (1.1 - 0.4, 0.02);
        let m = 0.25 * l;
        assert_eq!(rod.inertia[(0, 0)], m * (3.0 * r * r + l * l) / 12.0);
        assert_eq!(rod.inertia[(2, 2)], m * r * r / 2.0);
        assert_eq!(rod.com, l / 2.0);
    }

    #[test]
    fn bad_families_name_the_field() {
        let e = Family::from_toml_str(
            &SEED_FAMILY.replace("stroke_max = 1.10", "stroke_max = 0.3"),
            Path::new("f.toml"),
        )
        .expect_err("stroke");
        assert_eq!(
            e.to_string(),
            "f.toml: `parameters.stroke_max`: must be above stroke_min (0.4), found 0.3"
        );
        let e = Family::from_toml_str(
            &SEED_FAMILY.replace("kind = \"UPS\"", "kind = \"RUS\""),
            Path::new("f.toml"),
        )
        .expect_err("kind");
        assert!(e.to_string().contains("`kind`: `RUS`"), "{e}");
        let e = Family::from_toml_str(
            &SEED_FAMILY.replace("base_spacing = 30.0", "base_spacing = 130.0"),
            Path::new("f.toml"),
        )
        .expect_err("spacing");
        assert!(e.to_string().contains("`parameters.base_spacing`"), "{e}");
    }
}
