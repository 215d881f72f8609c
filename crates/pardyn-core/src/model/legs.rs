//! The three leg kinds, each a three-joint MDH chain ending at the S-joint:
//! UPS (prismatic actuator, Gough-Stewart), RUS (rotary crank, 6-RUS) and
//! PUS (slider on a rail, hexaglide). Each kind's file keys are read here
//! and turned into its chain; see `docs/robot-format.md` for the geometry.

use std::f64::consts::FRAC_PI_2;

use super::chain::{Chain, Joint, LinkInertia};
use super::reader::TableReader;
use super::{check_inertia, Leg, ModelError};
use crate::math::{Mat3, Real, Vec3};

/// Geometry of one leg, as the file gives it (directions made unit).
#[derive(Clone, Copy, Debug)]
pub enum LegKind {
    /// U-joint at `base`, prismatic actuator, S-joint.
    Ups {
        /// U-joint centre `A_i`, base frame.
        base: Vec3,
        /// Unit first U-joint axis `s1_i`, base frame.
        u_axis: Vec3,
        /// The cylinder: `com` is its distance from `A_i` along `u_i`.
        cylinder: LegBody,
        /// The rod: `com` is its distance from `B_i` back towards `A_i`.
        rod: LegBody,
    },
    /// Motor at `base` turning a crank, U-joint at the crank end, rod, S-joint.
    Rus {
        /// Crank pivot `A_i`, base frame.
        base: Vec3,
        /// Unit motor axis `a_i`, base frame.
        axis: Vec3,
        /// Unit crank direction at angle 0, perpendicular to `axis`.
        crank_zero: Vec3,
        /// Unit first U-joint axis `s1_i` in the crank frame (x along the
        /// crank, z the motor axis): `(0, 0, 1)` unless the file tilts it.
        u_axis: Vec3,
        /// `r_i`, m.
        crank_length: Real,
        /// `l_i`, m.
        rod_length: Real,
        /// +1 or -1: which of the two crank angles reaching `B_i`.
        branch: Real,
    },
    /// Slider on a rail, U-joint on the slider, rod, S-joint.
    Pus {
        /// Rail origin `A_i`, base frame.
        base: Vec3,
        /// Unit rail direction `e_i`, base frame.
        rail: Vec3,
        /// Unit first U-joint axis `s1_i`, base frame.
        u_axis: Vec3,
        /// `l_i`, m.
        rod_length: Real,
        /// +1 or -1: which of the two slider positions reaching `B_i`.
        branch: Real,
    },
}

/// The joint between a leg and the platform at `B_i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlatformJoint {
    /// A ball joint: it transmits a force and no moment (the contract's
    /// default).
    Spherical,
    /// A U-joint whose cross turns about the leg frame's x axis `s2_i` in
    /// the leg and about `axis` in the platform. Its crosses are massless;
    /// it transmits, besides a force, a couple about `s2_i x R axis`.
    Universal {
        /// The platform-side axis, unit, platform frame.
        axis: Vec3,
    },
}

/// What the actuator is: a linear drive or a rotary one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Actuator {
    /// Force along a line; q in m, tau in N.
    Linear,
    /// Torque about an axis; q in rad, tau in N m.
    Rotary,
}

impl Actuator {
    /// Unit of the joint variable q.
    pub fn position_unit(self) -> &'static str {
        match self {
            Actuator::Linear => "m",
            Actuator::Rotary => "rad",
        }
    }
    /// Unit of the joint rate qd.
    pub fn speed_unit(self) -> &'static str {
        match self {
            Actuator::Linear => "m/s",
            Actuator::Rotary => "rad/s",
        }
    }
    /// Unit of the actuator effort tau.
    pub fn effort_unit(self) -> &'static str {
        match self {
            Actuator::Linear => "N",
            Actuator::Rotary => "N m",
        }
    }
}

impl LegKind {
    /// The file's name of this kind.
    pub fn name(&self) -> &'static str {
        match self {
            LegKind::Ups { .. } => "UPS",
            LegKind::Rus { .. } => "RUS",
            LegKind::Pus { .. } => "PUS",
        }
    }

    /// Linear or rotary drive.
    pub fn actuator(&self) -> Actuator {
        match self {
            LegKind::Rus { .. } => Actuator::Rotary,
            LegKind::Ups { .. } | LegKind::Pus { .. } => Actuator::Linear,
        }
    }
}

/// The leg frame's axes (x = s2, y = z x x, z = leg direction) in the last
/// MDH frame of a RUS or PUS leg, whose z is s2 and x the rod direction.
fn rod_frame_in_link3() -> Mat3 {
    Mat3::new(0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0)
}

/// A unit vector perpendicular to `z`, chosen deterministically.
pub(crate) fn perpendicular(z: &Vec3) -> Vec3 {
    let helper = if z.x.abs() <= z.y.abs() && z.x.abs() <= z.z.abs() {
        Vec3::x()
    } else if z.y.abs() <= z.z.abs() {
        Vec3::y()
    } else {
        Vec3::z()
    };
    z.cross(&helper).normalize()
}

fn frame(x: Vec3, z: Vec3) -> Mat3 {
    Mat3::from_columns(&[x, z.cross(&x), z])
}

/// A direction key: any non-zero length, returned unit.
fn direction(t: &mut TableReader<'_>, key: &'static str) -> Result<Vec3, ModelError> {
    let v = t.vector(key)?;
    unit(t, key, v)
}

/// An optional direction key, returned unit.
fn optional_direction(
    t: &mut TableReader<'_>,
    key: &'static str,
) -> Result<Option<Vec3>, ModelError> {
    match t.optional_vector(key)? {
        None => Ok(None),
        Some(v) => unit(t, key, v).map(Some),
    }
}

fn unit(t: &TableReader<'_>, key: &str, v: Vec3) -> Result<Vec3, ModelError> {
    let n = v.norm();
    if n < 1e-12 {
        return Err(t.error(key, "must not be the zero vector (it gives a direction)"));
    }
    Ok(v / n)
}

fn branch(t: &mut TableReader<'_>) -> Result<Real, ModelError> {
    match t.number("branch")? {
        b if b == 1.0 || b == -1.0 => Ok(b),
        b => Err(t.error("branch", format!("must be 1 or -1, found {b}"))),
    }
}

/// A leg body as the file gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegBody {
    /// kg.
    pub mass: Real,
    /// Position of its centre of mass along the leg, m (see the kind).
    pub com: Real,
    /// Inertia about its centre of mass, in its body frame, kg m^2.
    pub inertia: Mat3,
}

/// A leg body: `mass`, and `com` (a distance along the leg) and `inertia`
/// unless `mass_only`.
fn body(
    t: &mut TableReader<'_>,
    key: &'static str,
    mass_only: bool,
) -> Result<LegBody, ModelError> {
    let mut b = t.table(key)?;
    let mass = b.positive("mass")?;
    let (com, inertia) = if mass_only {
        (0.0, Mat3::zeros())
    } else {
        let com = b.number("com")?;
        let inertia = b.matrix("inertia")?;
        check_inertia(&b, "inertia", &inertia, false)?;
        (com, inertia)
    };
    b.finish()?;
    Ok(LegBody { mass, com, inertia })
}

/// One `[[legs]]` table.
pub(crate) fn leg(mut t: TableReader<'_>) -> Result<Leg, ModelError> {
    let kind_name = t.string("kind")?;
    let platform_point = t.vector("platform")?;
    let stroke = t.optional_numbers::<2>("stroke")?;
    if let Some([lo, hi]) = stroke {
        if lo >= hi {
            return Err(t.error(
                "stroke",
                format!("[min, max] must have min < max, found [{lo}, {hi}] (reversed?)"),
            ));
        }
    }
    let force_limit = t.optional_number("force_limit")?;
    if let Some(f) = force_limit {
        if f <= 0.0 {
            return Err(t.error("force_limit", format!("must be positive, found {f}")));
        }
    }
    let viscous = t.non_negative_or_zero("viscous")?;
    let coulomb = t.non_negative_or_zero("coulomb")?;
    let platform_joint = match t.optional_string("platform_joint")? {
        None | Some("S") => {
            if t.optional_vector("platform_axis")?.is_some() {
                return Err(t.error(
                    "platform_axis",
                    "only a U-joint at the platform has an axis (set platform_joint = \"U\")",
                ));
            }
            PlatformJoint::Spherical
        }
        Some("U") => PlatformJoint::Universal {
            axis: direction(&mut t, "platform_axis")?,
        },
        Some(other) => {
            return Err(t.error(
                "platform_joint",
                format!("unknown joint `{other}` (known: \"S\", \"U\")"),
            ))
        }
    };
    let base = t.vector("base")?;
    let (kind, chain, mass) = match kind_name {
        "UPS" => ups(&mut t, base)?,
        "RUS" => rus(&mut t, base)?,
        "PUS" => pus(&mut t, base)?,
        other => {
            return Err(t.error(
                "kind",
                format!("unknown leg kind `{other}` (known: \"UPS\", \"RUS\", \"PUS\")"),
            ))
        }
    };
    t.finish()?;
    Ok(Leg {
        kind,
        platform_point,
        platform_joint,
        stroke,
        force_limit,
        viscous,
        coulomb,
        mass,
        chain,
    })
}

/// UPS: frame 0 at `A_i` with z0 = s1. Joints: theta1 about s1, theta2
/// about s2 (alpha2 = -pi/2), then r3 = q_i along u_i (alpha3 = -pi/2,
/// theta3 = -pi/2), which makes frame 3 the leg frame with origin `B_i`.
/// The cylinder rides link 2 (z2 = s2, x2 = u x s2, y2 = u), the rod link 3.
fn ups(t: &mut TableReader<'_>, base: Vec3) -> Result<(LegKind, Chain, Real), ModelError> {
    let u_axis = direction(t, "u_axis")?;
    let cylinder = body(t, "cylinder", false)?;
    let rod = body(t, "rod", false)?;
    let leg_in_link2 = Mat3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0);
    let chain = Chain {
        origin: base,
        rotation: frame(perpendicular(&u_axis), u_axis),
        joints: [
            Joint::revolute(0.0, 0.0, 0.0),
            Joint::revolute(-FRAC_PI_2, 0.0, 0.0),
            Joint::prismatic(-FRAC_PI_2, 0.0, -FRAC_PI_2),
        ],
        links: [
            LinkInertia::massless(),
            LinkInertia::from_body(
                cylinder.mass,
                Vec3::new(0.0, cylinder.com, 0.0),
                &leg_in_link2,
                &cylinder.inertia,
            ),
            LinkInertia::from_body(
                rod.mass,
                Vec3::new(0.0, 0.0, -rod.com),
                &Mat3::identity(),
                &rod.inertia,
            ),
        ],
        end: Vec3::zeros(),
        actuated: 2,
    };
    let mass = cylinder.mass + rod.mass;
    let kind = LegKind::Ups {
        base,
        u_axis,
        cylinder,
        rod,
    };
    Ok((kind, chain, mass))
}

/// RUS: frame 0 at `A_i`, z0 = motor axis, x0 = crank at angle 0. Joints:
/// theta1 = crank angle (actuated), which makes frame 1 the crank frame;
/// theta2 about the U-joint's first axis `s1` at the crank end, from the
/// frame `F_2` = (x along the crank's component across `s1`, z = `s1`) at
/// `(r_i, 0, 0)`; theta3 about s2 (alpha3 = -pi/2) with x3 along the rod,
/// which ends at `(l_i, 0, 0)` in frame 3. With `s1` the motor axis (the
/// default) `F_2` is the identity and joint 2 is MDH's `alpha2 = 0`,
/// `d2 = r_i`.
fn rus(t: &mut TableReader<'_>, base: Vec3) -> Result<(LegKind, Chain, Real), ModelError> {
    let axis = direction(t, "axis")?;
    let zero = t.vector("crank_zero")?;
    let zero_perp = zero - axis * axis.dot(&zero);
    if zero_perp.norm() < 1e-9 * zero.norm().max(1e-300) || zero_perp.norm() < 1e-12 {
        return Err(t.error(
            "crank_zero",
            "must have a component perpendicular to `axis` (it is the crank's direction at angle 0)",
        ));
    }
    let crank_zero = zero_perp.normalize();
    // Crank-frame components; every direction is a mechanism (the leg's
    // Jacobian has det = -r l^2 |s1 x w| (a x c).w whatever `s1` is), so
    // only a zero vector is refused.
    let u_axis = optional_direction(t, "u_axis")?.unwrap_or(Vec3::z());
    let crank_length = t.positive("crank_length")?;
    let rod_length = t.positive("rod_length")?;
    let branch = branch(t)?;
    let crank = body(t, "crank", false)?;
    let rod = body(t, "rod", false)?;
    let chain = Chain {
        origin: base,
        rotation: frame(crank_zero, axis),
        joints: [
            Joint::revolute(0.0, 0.0, 0.0),
            Joint::revolute_from(
                frame(across(&Vec3::x(), &u_axis), u_axis),
                Vec3::new(crank_length, 0.0, 0.0),
                0.0,
            ),
            Joint::revolute(-FRAC_PI_2, 0.0, 0.0),
        ],
        links: [
            LinkInertia::from_body(
                crank.mass,
                Vec3::new(crank.com, 0.0, 0.0),
                &Mat3::identity(),
                &crank.inertia,
            ),
            LinkInertia::massless(),
            LinkInertia::from_body(
                rod.mass,
                Vec3::new(rod_length - rod.com, 0.0, 0.0),
                &rod_frame_in_link3(),
                &rod.inertia,
            ),
        ],
        end: Vec3::new(rod_length, 0.0, 0.0),
        actuated: 0,
    };
    let kind = LegKind::Rus {
        base,
        axis,
        crank_zero,
        u_axis,
        crank_length,
        rod_length,
        branch,
    };
    Ok((kind, chain, crank.mass + rod.mass))
}

/// The unit component of `x` across the unit `z`, the origin of a joint's
/// angle about `z`; `y` where `x` is within 30 degrees of `z`, so that the
/// component is never a difference of nearly equal vectors. With `z` the
/// default `(0, 0, 1)` it is `x` itself, exactly.
fn across(x: &Vec3, z: &Vec3) -> Vec3 {
    let v = x - z * z.dot(x);
    if v.norm_squared() >= 0.25 {
        v.normalize()
    } else {
        let y = Vec3::y();
        (y - z * z.dot(&y)).normalize()
    }
}

/// PUS: frame 0 at `A_i`, z0 = rail, x0 = normalize(rail x s1). Joints:
/// r1 = slider position (actuated); theta2 about s1 (alpha2 turns the rail
/// onto s1 about x1); theta3 about s2 (alpha3 = -pi/2) with x3 along the rod.
fn pus(t: &mut TableReader<'_>, base: Vec3) -> Result<(LegKind, Chain, Real), ModelError> {
    let rail = direction(t, "rail")?;
    let u_axis = direction(t, "u_axis")?;
    let rod_length = t.positive("rod_length")?;
    let branch = branch(t)?;
    let slider = body(t, "slider", true)?;
    let rod = body(t, "rod", false)?;
    let cross = rail.cross(&u_axis);
    let x0 = if cross.norm() > 1e-9 {
        cross.normalize()
    } else {
        perpendicular(&rail)
    };
    let rotation = frame(x0, rail);
    let y0 = rotation.column(1).into_owned();
    let chain = Chain {
        origin: base,
        rotation,
        joints: [
            Joint::prismatic(0.0, 0.0, 0.0),
            Joint::revolute_cs(u_axis.dot(&rail), -u_axis.dot(&y0), 0.0, 0.0),
            Joint::revolute(-FRAC_PI_2, 0.0, 0.0),
        ],
        links: [
            LinkInertia::from_body(
                slider.mass,
                Vec3::zeros(),
                &Mat3::identity(),
                &Mat3::zeros(),
            ),
            LinkInertia::massless(),
            LinkInertia::from_body(
                rod.mass,
                Vec3::new(rod_length - rod.com, 0.0, 0.0),
                &rod_frame_in_link3(),
                &rod.inertia,
            ),
        ],
        end: Vec3::new(rod_length, 0.0, 0.0),
        actuated: 0,
    };
    let kind = LegKind::Pus {
        base,
        rail,
        u_axis,
        rod_length,
        branch,
    };
    Ok((kind, chain, slider.mass + rod.mass))
}
