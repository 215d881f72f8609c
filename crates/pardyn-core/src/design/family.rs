//! A robot family: a hexapod (6-UPS, 6-RUS or 6-PUS) described by seven
//! numbers, or a translational robot (a rotary Delta or Tsai's 3-UPU)
//! described by five, from which each member's robot is built. The
//! hexapods' geometry is the usual "semi-regular" one (the seed,
//! industrial, rus and pus robots are members):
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
//! - UPS: each U-joint's first axis horizontal and tangent to the base
//!   circle; stroke `[stroke_min, stroke_max]`;
//! - RUS: each motor axis horizontal and tangent to the base circle
//!   (clockwise), the crank at angle 0 horizontal and radially outwards,
//!   `crank_length` and `rod_length`; the U-joints' first axes the motor
//!   axes, or tilted in the cranks by the family's `u_axis` (legs 2, 4, 6
//!   mirroring legs 1, 3, 5);
//! - PUS: each rail in the vertical plane through the centre and its
//!   origin, leaning `rail_tilt` deg from the vertical towards the centre,
//!   the U-joint's first axis tangent to the base circle, `rod_length`;
//! - home `[0, 0, home_height, 0, 0, 0]`.
//!
//! The translational robots (the delta and tsai-3upu robots are members)
//! have three legs, leg `k+1` at `90 + 120 k` deg on the base circle
//! (`base_radius`) and the platform circle (`platform_radius`), each ending
//! in a U-joint at the platform whose platform-side axis is parallel to
//! the leg's base axis, and `dof = ["x", "y", "z"]`:
//!
//! - Delta (RUS legs): each motor axis horizontal and tangent to the base
//!   circle (clockwise), the crank at angle 0 horizontal and outwards,
//!   `crank_length` and `rod_length` (the parallelogram's centre line);
//! - 3-UPU (UPS legs): each base U-joint's first axis horizontal and
//!   tangent to the base circle, stroke `[stroke_min, stroke_max]`;
//! - home `[0, 0, home_height, 0, 0, 0]` (a Delta hangs: negative).
//!
//! The legs' bodies are either the same for every member (`mass_rule =
//! "fixed"`, every kind) or, for UPS legs, follow from the stroke
//! (`"per_length"`): the cylinder is a
//! solid cylinder of length `stroke_min` (the retracted leg) and the rod
//! one of length `stroke_max - stroke_min` (the travel), each of the given
//! radius and linear density, centre of mass at mid-length. See
//! `docs/design.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::math::{Mat3, Real, Vec3, LEGS};
use crate::model::reader::{parse_toml, read_text, TableReader};
use crate::model::{ModelError, Robot};

/// The kind of robot a family builds, which fixes its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FamilyKind {
    /// 6-UPS: prismatic legs.
    Ups,
    /// 6-RUS: base motors turning cranks.
    Rus,
    /// 6-PUS: sliders on inclined rails.
    Pus,
    /// Rotary Delta: three RUS legs with U-joints at the platform.
    Delta,
    /// Tsai's 3-UPU: three UPS legs with U-joints at the platform.
    Upu,
}

impl FamilyKind {
    /// The parameters, in this order everywhere (`designs.parquet`
    /// columns, `--set`).
    pub fn parameters(self) -> &'static [&'static str] {
        match self {
            FamilyKind::Ups => &[
                "base_radius",
                "platform_radius",
                "base_spacing",
                "platform_spacing",
                "home_height",
                "stroke_min",
                "stroke_max",
            ],
            FamilyKind::Rus => &[
                "base_radius",
                "platform_radius",
                "base_spacing",
                "platform_spacing",
                "home_height",
                "crank_length",
                "rod_length",
            ],
            FamilyKind::Pus => &[
                "base_radius",
                "platform_radius",
                "base_spacing",
                "platform_spacing",
                "home_height",
                "rod_length",
                "rail_tilt",
            ],
            FamilyKind::Delta => &[
                "base_radius",
                "platform_radius",
                "home_height",
                "crank_length",
                "rod_length",
            ],
            FamilyKind::Upu => &[
                "base_radius",
                "platform_radius",
                "home_height",
                "stroke_min",
                "stroke_max",
            ],
        }
    }

    /// The unit of each parameter.
    pub fn units(self) -> &'static [&'static str] {
        match self {
            FamilyKind::Ups | FamilyKind::Rus => &["m", "m", "deg", "deg", "m", "m", "m"],
            FamilyKind::Pus => &["m", "m", "deg", "deg", "m", "m", "deg"],
            FamilyKind::Delta | FamilyKind::Upu => &["m"; 5],
        }
    }

    /// The drives' kind.
    pub fn actuator(self) -> crate::model::Actuator {
        match self {
            FamilyKind::Rus | FamilyKind::Delta => crate::model::Actuator::Rotary,
            FamilyKind::Ups | FamilyKind::Pus | FamilyKind::Upu => crate::model::Actuator::Linear,
        }
    }

    /// The robot file's name of the legs' kind.
    pub fn name(self) -> &'static str {
        match self {
            FamilyKind::Ups | FamilyKind::Upu => "UPS",
            FamilyKind::Rus | FamilyKind::Delta => "RUS",
            FamilyKind::Pus => "PUS",
        }
    }

    /// Whether members are hexapods (six legs, six degrees of freedom)
    /// rather than three-legged translational robots.
    fn is_hexapod(self) -> bool {
        matches!(self, FamilyKind::Ups | FamilyKind::Rus | FamilyKind::Pus)
    }

    /// Index of `home_height` among the parameters.
    fn home_height(self) -> usize {
        if self.is_hexapod() {
            4
        } else {
            2
        }
    }

    /// Checks a member's parameters: `Err((index, problem))` for the first
    /// value no robot of this kind can have.
    pub fn check(self, values: &Parameters) -> Result<(), (usize, String)> {
        let positive = |k: usize| -> Result<(), (usize, String)> {
            let x = values[k];
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err((k, format!("must be positive, found {x}")))
            }
        };
        // `stroke_max` (at `hi`) above `stroke_min` (just before it).
        let stroke = |hi: usize| -> Result<(), (usize, String)> {
            let (lo, hi_value) = (values[hi - 1], values[hi]);
            if hi_value.is_finite() && hi_value > lo {
                Ok(())
            } else {
                Err((
                    hi,
                    format!("must be above stroke_min ({lo}), found {hi_value}"),
                ))
            }
        };
        if !self.is_hexapod() {
            for k in [0, 1, 3] {
                positive(k)?;
            }
            let h = values[2];
            if !(h.is_finite() && h != 0.0) {
                return Err((2, format!("must be finite and not zero, found {h}")));
            }
            return match self {
                FamilyKind::Delta => positive(4),
                // 3-UPU.
                _ => stroke(4),
            };
        }
        for k in [0, 1, 4, 5] {
            positive(k)?;
        }
        for k in [2, 3] {
            let x = values[k];
            if !(x.is_finite() && (0.0..120.0).contains(&x)) {
                return Err((
                    k,
                    format!(
                        "the two joints of a pair must be 0 to 120 deg apart (exclusive), found {x}"
                    ),
                ));
            }
        }
        match self {
            FamilyKind::Ups => stroke(6),
            FamilyKind::Pus => {
                let x = values[6];
                if x.is_finite() && (0.0..90.0).contains(&x) {
                    Ok(())
                } else {
                    Err((6, format!("a tilt from 0 to 90 deg (exclusive), found {x}")))
                }
            }
            // RUS (the translational kinds returned above).
            _ => positive(6),
        }
    }
}

/// The most parameters a family has (a hexapod's seven).
pub const PARAMETER_COUNT: usize = 7;

/// Values of every parameter, in the kind's [`FamilyKind::parameters`]
/// order; slots beyond the kind's count are zero.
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
    /// RUS and PUS: the body tables (`crank` or `slider`, and `rod`) as
    /// the family gives them, copied into every leg.
    Tables(Vec<(&'static str, toml::Table)>),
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
    /// The legs' kind.
    pub kind: FamilyKind,
    /// The nominal member: the `[parameters]` table.
    pub nominal: Parameters,
    gravity: Vec3,
    platform: (Real, Vec3, Mat3),
    legs: LegBodies,
    force_limit: Option<Real>,
    friction: (Real, Real),
    /// RUS and PUS: the stroke (rad or m) and the branch of every leg.
    stroke: Option<[Real; 2]>,
    branch: Real,
    /// RUS: the U-joint's first axis of legs 1, 3, 5 in crank components,
    /// if the family tilts it (legs 2, 4, 6 get its mirror image).
    u_axis: Option<Vec3>,
}

impl Family {
    /// Reads and validates a family file.
    pub fn from_file(path: &Path) -> Result<Self, ModelError> {
        Self::from_toml_str(&read_text(path)?, path)
    }

    /// Validates family text; `path` names the file in messages.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, ModelError> {
        let table = parse_toml(text, path)?;
        let mut root = TableReader::new(path, String::new(), &table);
        let name = root.string("name")?.to_string();
        let kind = match root.string("kind")? {
            "UPS" => FamilyKind::Ups,
            "RUS" => FamilyKind::Rus,
            "PUS" => FamilyKind::Pus,
            "Delta" => FamilyKind::Delta,
            "3-UPU" => FamilyKind::Upu,
            other => {
                return Err(root.error(
                    "kind",
                    format!(
                        "`{other}`: expected \"UPS\", \"RUS\" or \"PUS\" (hexapods), \"Delta\" or \
                         \"3-UPU\""
                    ),
                ))
            }
        };
        let gravity = root
            .optional_vector("gravity")?
            .unwrap_or(Vec3::from(crate::model::DEFAULT_GRAVITY));
        let mut p = root.table("parameters")?;
        let mut nominal = [0.0; PARAMETER_COUNT];
        let names = kind.parameters();
        for (k, key) in names.iter().enumerate() {
            nominal[k] = p.number(key)?;
        }
        if let Err((k, problem)) = kind.check(&nominal) {
            return Err(p.error(names[k], problem));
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
        // Validated (not zero) with the nominal member below.
        let u_axis = match kind {
            FamilyKind::Rus => l.optional_vector("u_axis")?,
            FamilyKind::Ups | FamilyKind::Pus | FamilyKind::Delta | FamilyKind::Upu => None,
        };
        let (stroke, branch) = match kind {
            FamilyKind::Ups | FamilyKind::Upu => (None, -1.0),
            FamilyKind::Rus | FamilyKind::Pus | FamilyKind::Delta => {
                let stroke = l.optional_numbers::<2>("stroke")?;
                let branch = l.optional_number("branch")?.unwrap_or(-1.0);
                if branch != 1.0 && branch != -1.0 {
                    return Err(l.error("branch", format!("must be 1 or -1, found {branch}")));
                }
                (stroke, branch)
            }
        };
        let rule = l.string("mass_rule")?;
        let legs = match (kind, rule) {
            (FamilyKind::Ups | FamilyKind::Upu, "fixed") => LegBodies::Fixed {
                cylinder: leg_body(l.table("cylinder")?)?,
                rod: leg_body(l.table("rod")?)?,
            },
            (FamilyKind::Ups | FamilyKind::Upu, "per_length") => LegBodies::PerLength {
                cylinder_density: l.positive("cylinder_density")?,
                rod_density: l.positive("rod_density")?,
                radius: l.positive("radius")?,
            },
            (FamilyKind::Rus | FamilyKind::Pus | FamilyKind::Delta, "fixed") => {
                let first = if kind == FamilyKind::Pus {
                    "slider"
                } else {
                    "crank"
                };
                let mut tables = Vec::new();
                for key in [first, "rod"] {
                    // Validated with the nominal member below.
                    l.table(key)?;
                    let raw = table
                        .get("legs")
                        .and_then(|v| v.get(key))
                        .and_then(|v| v.as_table())
                        .cloned()
                        .unwrap_or_default();
                    tables.push((key, raw));
                }
                LegBodies::Tables(tables)
            }
            (_, other) => {
                return Err(l.error(
                    "mass_rule",
                    format!(
                        "`{other}`: expected \"fixed\"{}",
                        if matches!(kind, FamilyKind::Ups | FamilyKind::Upu) {
                            " or \"per_length\""
                        } else {
                            " (for RUS and PUS legs)"
                        }
                    ),
                ))
            }
        };
        l.finish()?;
        root.finish()?;
        let family = Self {
            name,
            path: path.to_path_buf(),
            text: text.to_string(),
            kind,
            nominal,
            gravity,
            platform,
            legs,
            force_limit,
            friction,
            stroke,
            branch,
            u_axis,
        };
        // What the robot reader checks of the legs (body tables, stroke),
        // checked once here and named as the family's fields.
        if let Err(e) = family.member(&family.nominal, "nominal", path) {
            let problem = match e {
                ModelError::Field { field, problem, .. } => format!("{field}: {problem}"),
                other => other.to_string(),
            };
            return Err(root_error(
                path,
                "legs",
                &format!("the nominal member's {problem}"),
            ));
        }
        Ok(family)
    }

    /// Index of a parameter by name.
    pub fn parameter(&self, name: &str) -> Option<usize> {
        self.kind.parameters().iter().position(|p| *p == name)
    }

    /// The robot-file table of the member with `values`, named `name`.
    pub fn robot_table(&self, values: &Parameters, name: &str) -> toml::Table {
        let height = values[self.kind.home_height()];
        let mut root = toml::Table::new();
        root.insert("name".into(), name.into());
        root.insert("gravity".into(), vector(&self.gravity));
        root.insert("home".into(), numbers(&[0.0, 0.0, height, 0.0, 0.0, 0.0]));
        let legs = if self.kind.is_hexapod() {
            LEGS
        } else {
            root.insert(
                "dof".into(),
                vec![toml::Value::from("x"), "y".into(), "z".into()].into(),
            );
            3
        };
        let (mass, com, inertia) = &self.platform;
        let mut platform = toml::Table::new();
        platform.insert("mass".into(), (*mass).into());
        platform.insert("com".into(), vector(com));
        platform.insert("inertia".into(), matrix(inertia));
        root.insert("platform".into(), platform.into());
        let legs: Vec<toml::Value> = (0..legs)
            .map(|i| self.leg_table(i, values).into())
            .collect();
        root.insert("legs".into(), legs.into());
        root
    }

    /// The robot file of the member with `values`, named `name`: the
    /// member's table, so it reads back to exactly the robot a study
    /// evaluates, under a comment giving the family and the parameters.
    pub fn robot_toml(&self, values: &Parameters, name: &str) -> Result<String, ModelError> {
        let mut s = String::with_capacity(4096);
        let _ = writeln!(
            s,
            "# Member of the robot family `{}` ({}):",
            self.name,
            self.path.display()
        );
        let units = self.kind.units();
        for (k, key) in self.kind.parameters().iter().enumerate() {
            let _ = writeln!(s, "#   {key} = {:?} {}", values[k], units[k]);
        }
        let table = toml::to_string(&self.robot_table(values, name)).map_err(|e| {
            root_error(
                &self.path,
                "parameters",
                &format!("member `{name}` cannot be written as TOML: {e}"),
            )
        })?;
        s.push_str(&table);
        Ok(s)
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

    /// Leg `i`'s `[[legs]]` table.
    fn leg_table(&self, i: usize, values: &Parameters) -> toml::Table {
        let (rb, rp, base, platform, a, b) = if self.kind.is_hexapod() {
            let [rb, rp, sb, sp, _, a, b] = *values;
            let (base, platform) = joint_angles(i, sb, sp);
            (rb, rp, base, platform, a, b)
        } else {
            let [rb, rp, _, a, b, ..] = *values;
            let angle = (90.0 + 120.0 * i as Real).to_radians();
            (rb, rp, angle, angle, a, b)
        };
        let (cos, sin) = (base.cos(), base.sin());
        let mut leg = toml::Table::new();
        leg.insert("kind".into(), self.kind.name().into());
        leg.insert("base".into(), vector(&Vec3::new(rb * cos, rb * sin, 0.0)));
        leg.insert(
            "platform".into(),
            vector(&Vec3::new(rp * platform.cos(), rp * platform.sin(), 0.0)),
        );
        let tangent = Vec3::new(-sin, cos, 0.0);
        let outwards = Vec3::new(cos, sin, 0.0);
        match self.kind {
            FamilyKind::Ups => {
                leg.insert("u_axis".into(), vector(&tangent));
                leg.insert("stroke".into(), numbers(&[a, b]));
            }
            FamilyKind::Rus => {
                leg.insert("axis".into(), vector(&-tangent));
                leg.insert("crank_zero".into(), vector(&outwards));
                leg.insert("crank_length".into(), a.into());
                leg.insert("rod_length".into(), b.into());
                leg.insert("branch".into(), (self.branch as i64).into());
                if let Some(u) = self.u_axis {
                    // Leg 2k+2 is leg 2k+1 mirrored in the plane between
                    // them, which takes the crank frame (c, a x c, a) of one
                    // to (c, a x c, -a) of the other: the mirrored axis, up
                    // to its sign, is (-u_x, -u_y, u_z).
                    let u = if i.is_multiple_of(2) {
                        u
                    } else {
                        Vec3::new(-u.x, -u.y, u.z)
                    };
                    leg.insert("u_axis".into(), vector(&u));
                }
            }
            FamilyKind::Pus => {
                let tilt = b.to_radians();
                let rail = Vec3::z() * tilt.cos() - outwards * tilt.sin();
                leg.insert("rail".into(), vector(&rail));
                leg.insert("u_axis".into(), vector(&tangent));
                leg.insert("rod_length".into(), a.into());
                leg.insert("branch".into(), (self.branch as i64).into());
            }
            // The platform-side axis parallel to the base axis keeps the
            // platform's orientation (Tsai; a Delta's parallelogram).
            FamilyKind::Delta => {
                leg.insert("axis".into(), vector(&-tangent));
                leg.insert("crank_zero".into(), vector(&outwards));
                leg.insert("crank_length".into(), a.into());
                leg.insert("rod_length".into(), b.into());
                leg.insert("branch".into(), (self.branch as i64).into());
                leg.insert("platform_joint".into(), "U".into());
                leg.insert("platform_axis".into(), vector(&-tangent));
            }
            FamilyKind::Upu => {
                leg.insert("u_axis".into(), vector(&tangent));
                leg.insert("stroke".into(), numbers(&[a, b]));
                leg.insert("platform_joint".into(), "U".into());
                leg.insert("platform_axis".into(), vector(&tangent));
            }
        }
        if let Some(stroke) = self.stroke {
            leg.insert("stroke".into(), numbers(&stroke));
        }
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
        if let LegBodies::Tables(tables) = &self.legs {
            for (key, t) in tables {
                leg.insert((*key).into(), t.clone().into());
            }
        }
        if let Some((cylinder, rod)) = self.leg_bodies(a, b) {
            for (key, body) in [("cylinder", &cylinder), ("rod", &rod)] {
                let mut t = toml::Table::new();
                t.insert("mass".into(), body.mass.into());
                t.insert("com".into(), body.com.into());
                t.insert("inertia".into(), matrix(&body.inertia));
                leg.insert(key.into(), t.into());
            }
        }
        leg
    }

    /// A UPS leg's cylinder and rod for the stroke `[lo, hi]` (RUS and
    /// PUS legs keep their tables: `None`).
    fn leg_bodies(&self, lo: Real, hi: Real) -> Option<(Body, Body)> {
        Some(match &self.legs {
            LegBodies::Fixed { cylinder, rod } => (*cylinder, *rod),
            LegBodies::Tables(_) => return None,
            LegBodies::PerLength {
                cylinder_density,
                rod_density,
                radius,
            } => (
                solid_cylinder(*cylinder_density, lo, *radius),
                solid_cylinder(*rod_density, hi - lo, *radius),
            ),
        })
    }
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

fn root_error(path: &Path, field: &str, problem: &str) -> ModelError {
    ModelError::Field {
        path: path.to_path_buf(),
        field: field.to_string(),
        problem: problem.to_string(),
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
    use crate::model::PlatformJoint;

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
        let text = f.robot_toml(&values, "m").expect("robot file");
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
        let (_, rod) = f.leg_bodies(0.4, 1.1).expect("UPS legs");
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
            &SEED_FAMILY.replace("kind = \"UPS\"", "kind = \"RPS\""),
            Path::new("f.toml"),
        )
        .expect_err("kind");
        assert!(e.to_string().contains("`kind`: `RPS`"), "{e}");
        let e = Family::from_toml_str(
            &SEED_FAMILY.replace("base_spacing = 30.0", "base_spacing = 130.0"),
            Path::new("f.toml"),
        )
        .expect_err("spacing");
        assert!(e.to_string().contains("`parameters.base_spacing`"), "{e}");
    }

    const DELTA_FAMILY: &str = r#"
name = "delta-family"
kind = "Delta"

[parameters]
base_radius = 0.20
platform_radius = 0.05
home_height = -0.35
crank_length = 0.20
rod_length = 0.45

[platform]
mass = 0.3
com = [0.0, 0.0, 0.0]
inertia = [[0.00027, 0.0, 0.0], [0.0, 0.00027, 0.0], [0.0, 0.0, 0.00054]]

[legs]
branch = 1
mass_rule = "fixed"

[legs.crank]
mass = 0.25
com = 0.1
inertia = [[2.7e-05, 0.0, 0.0], [0.0, 0.00084, 0.0], [0.0, 0.0, 0.00085]]

[legs.rod]
mass = 0.08
com = 0.225
inertia = [[0.00135, 0.0, 0.0], [0.0, 0.00135, 0.0], [0.0, 0.0, 0.0]]
"#;

    /// A Delta member: three legs at 90, 210 and 330 deg, each with a
    /// U-joint at the platform whose axis is the motor axis, translations
    /// only, hanging at home.
    #[test]
    fn a_delta_member_has_three_legs_whose_platform_axes_are_the_motor_axes() {
        let f = family(DELTA_FAMILY);
        assert_eq!(f.kind.parameters().len(), 5);
        let robot = f
            .member(&f.nominal, "m", Path::new("m.toml"))
            .expect("member");
        assert_eq!(robot.legs.len(), 3);
        assert_eq!(robot.dof.names(), vec!["x", "y", "z"]);
        assert_eq!(robot.home, Some([0.0, 0.0, -0.35, 0.0, 0.0, 0.0]));
        for (k, leg) in robot.legs.iter().enumerate() {
            let angle = (90.0 + 120.0 * k as Real).to_radians();
            let crate::model::LegKind::Rus { base, axis, .. } = leg.kind else {
                panic!("RUS expected");
            };
            let outwards = Vec3::new(angle.cos(), angle.sin(), 0.0);
            assert!((base - outwards * 0.2).amax() < 1e-15);
            assert!((leg.platform_point - outwards * 0.05).amax() < 1e-15);
            assert!(axis.dot(&outwards).abs() < 1e-15 && axis.z == 0.0);
            let PlatformJoint::Universal { axis: a } = leg.platform_joint else {
                panic!("a U-joint at the platform expected");
            };
            assert!((a - axis).amax() < 1e-15);
        }
    }

    #[test]
    fn bad_translational_families_name_the_field() {
        let e = Family::from_toml_str(
            &DELTA_FAMILY.replace("home_height = -0.35", "home_height = 0.0"),
            Path::new("f.toml"),
        )
        .expect_err("height");
        assert_eq!(
            e.to_string(),
            "f.toml: `parameters.home_height`: must be finite and not zero, found 0"
        );
        let e = Family::from_toml_str(
            &DELTA_FAMILY.replace("rod_length = 0.45", "rod_length = -0.45"),
            Path::new("f.toml"),
        )
        .expect_err("rod");
        assert!(
            e.to_string()
                .contains("`parameters.rod_length`: must be positive"),
            "{e}"
        );
        let e = Family::from_toml_str(
            &DELTA_FAMILY.replace("base_radius = 0.20\n", ""),
            Path::new("f.toml"),
        )
        .expect_err("missing");
        assert!(e.to_string().contains("`parameters.base_radius`"), "{e}");
    }
}
