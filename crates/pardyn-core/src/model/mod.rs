//! The robot: its description read from a robot file, validated, and turned
//! into what the kinematics and dynamics need (per-leg MDH chains and the
//! carried body's inertial parameters). A `Robot` is never mutated after
//! it is built.

mod chain;
mod dof;
mod error;
mod legs;
pub(crate) mod reader;

use std::path::Path;

use nalgebra::SymmetricEigen;

pub use chain::{Chain, Joint, JointType, LinkInertia};
pub use dof::{Dof, COORDINATES, DOF_TOLERANCE};
pub use error::ModelError;
pub use legs::{Actuator, LegBody, LegKind, PlatformJoint};

use crate::math::{Mat3, Real, Vec3, LEGS};
use reader::TableReader;

/// Default gravity of the contract, m/s^2.
pub const DEFAULT_GRAVITY: [Real; 3] = [0.0, 0.0, -9.81];

/// A rigid body given by mass, centre of mass and inertia about it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidBody {
    /// kg.
    pub mass: Real,
    /// Centre of mass, platform frame, m.
    pub com: Vec3,
    /// Inertia about the centre of mass, platform axes, kg m^2.
    pub inertia: Mat3,
}

/// An external wrench acting on the platform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExternalWrench {
    /// Force, base frame, N.
    pub force: Vec3,
    /// Point of application, platform frame, m.
    pub at: Vec3,
    /// Free couple, base frame, N m.
    pub moment: Vec3,
}

/// The body the legs carry (platform plus payload) as Khalil's inertial
/// parameters about the platform frame's origin, platform axes: the
/// `M_p`, `MS_p`, `I_p` of eq. (6), (9).
#[derive(Clone, Copy, Debug)]
pub struct CarriedBody {
    /// `M_p`, kg.
    pub mass: Real,
    /// `MS_p` = mass times centre of mass, platform frame, kg m.
    pub first_moment: Vec3,
    /// `I_p`: inertia about the platform frame's origin, platform axes, kg m^2.
    pub inertia: Mat3,
}

/// One leg: its kind's geometry, its actuator and its MDH chain.
#[derive(Clone, Debug)]
pub struct Leg {
    /// Kind and the geometry the file gives.
    pub kind: LegKind,
    /// S-joint centre `b_i`, platform frame, m.
    pub platform_point: Vec3,
    /// The joint at `b_i`: spherical, or a U-joint that also holds the
    /// platform's orientation about one axis.
    pub platform_joint: PlatformJoint,
    /// Inclusive `[min, max]` of the actuated variable, if limited.
    pub stroke: Option<[Real; 2]>,
    /// Limit of `|tau_i|`, if given.
    pub force_limit: Option<Real>,
    /// Viscous friction coefficient of the actuated joint.
    pub viscous: Real,
    /// Coulomb friction of the actuated joint.
    pub coulomb: Real,
    /// Total mass of the leg's moving bodies, kg.
    pub mass: Real,
    /// The serial chain from the base to `B_i`.
    pub chain: Chain,
}

/// A validated robot.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The file's `name`.
    pub name: String,
    /// The file's `home` pose `[x, y, z, roll, pitch, yaw]`, if given: where
    /// `pardyn check` evaluates statics and workloads start by default.
    pub home: Option<[Real; 6]>,
    /// Gravity, base frame, m/s^2.
    pub gravity: Vec3,
    /// The platform alone.
    pub platform: RigidBody,
    /// The payload fixed to the platform, if any.
    pub payload: Option<RigidBody>,
    /// External wrench on the platform (zero if the file gives none).
    pub wrench: ExternalWrench,
    /// The platform's degrees of freedom, `S` of eq. (3-5).
    pub dof: Dof,
    /// The legs, one per degree of freedom, in actuator order.
    pub legs: Vec<Leg>,
    /// Platform plus payload, eq. (9)'s parameters.
    pub carried: CarriedBody,
    /// Largest `|b_i|`: the length that makes the angular columns of
    /// `J_r^{-1}` commensurate with the linear ones, m.
    pub platform_radius: Real,
}

impl Robot {
    /// Reads and validates a robot file.
    pub fn from_file(path: &Path) -> Result<Self, ModelError> {
        Self::from_toml_str(&reader::read_text(path)?, path)
    }

    /// Validates robot-file text; `path` names the file in messages.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, ModelError> {
        Self::from_table(&reader::parse_toml(text, path)?, path)
    }

    /// Validates a robot file's parsed table; `path` names it in messages.
    pub fn from_table(table: &toml::Table, path: &Path) -> Result<Self, ModelError> {
        let mut root = TableReader::new(path, String::new(), table);
        let name = root.optional_string("name")?.unwrap_or("robot").to_string();
        let home = root.optional_numbers::<6>("home")?;
        let gravity = root
            .optional_vector("gravity")?
            .unwrap_or(Vec3::from(DEFAULT_GRAVITY));
        let platform = rigid_body(root.table("platform")?, true)?;
        let payload = match root.optional_table("payload")? {
            Some(t) => Some(rigid_body(t, false)?),
            None => None,
        };
        let wrench = match root.optional_table("wrench")? {
            Some(mut t) => {
                let w = ExternalWrench {
                    force: t.optional_vector("force")?.unwrap_or_default(),
                    at: t.optional_vector("at")?.unwrap_or_default(),
                    moment: t.optional_vector("moment")?.unwrap_or_default(),
                };
                t.finish()?;
                w
            }
            None => ExternalWrench {
                force: Vec3::zeros(),
                at: Vec3::zeros(),
                moment: Vec3::zeros(),
            },
        };
        let dof = degrees_of_freedom(&mut root, home)?;
        let n = dof.count();
        let leg_tables = root.tables("legs")?;
        if leg_tables.len() != n {
            let why = if dof.is_full() {
                format!("a robot needs exactly {LEGS} [[legs]] tables (one per actuator)")
            } else {
                format!(
                    "a robot with dof = {:?} needs exactly {n} [[legs]] tables (one actuator per degree of freedom)",
                    dof.names()
                )
            };
            return Err(root.error("legs", format!("{why}, found {}", leg_tables.len())));
        }
        let mut legs = Vec::with_capacity(n);
        for t in leg_tables {
            legs.push(legs::leg(t)?);
        }
        root.finish()?;
        if dof.is_full() {
            if let Some(i) = legs
                .iter()
                .position(|l| l.platform_joint != PlatformJoint::Spherical)
            {
                return Err(root_error(
                    path,
                    &format!("legs[{}].platform_joint", i + 1),
                    "a U-joint at the platform holds the platform's orientation about an axis, \
                     so a robot with it has fewer than six degrees of freedom: declare them \
                     with `dof` (e.g. dof = [\"x\", \"y\", \"z\"])",
                ));
            }
        }
        let carried = carried_body(&platform, payload.as_ref());
        let platform_radius = legs
            .iter()
            .map(|l| l.platform_point.norm())
            .fold(0.0, Real::max);
        if platform_radius <= 0.0 {
            return Err(root_error(
                path,
                "legs",
                "every platform point is at the platform origin; the robot cannot carry a moment",
            ));
        }
        Ok(Self {
            name,
            home,
            gravity,
            platform,
            payload,
            wrench,
            dof,
            legs,
            carried,
            platform_radius,
        })
    }

    /// The same robot carrying another payload (or none).
    pub fn with_payload(&self, payload: Option<RigidBody>) -> Self {
        let mut robot = self.clone();
        robot.carried = carried_body(&robot.platform, payload.as_ref());
        robot.payload = payload;
        robot
    }
}

/// `dof`: the free pose coordinates, each at most once; without it all
/// six. A reduced robot needs `home`, which holds the fixed coordinates.
fn degrees_of_freedom(
    root: &mut TableReader<'_>,
    home: Option<[Real; 6]>,
) -> Result<Dof, ModelError> {
    let Some(names) = root.optional_strings("dof")? else {
        return Ok(Dof::full());
    };
    let mut free = [false; 6];
    for name in &names {
        let Some(k) = COORDINATES.iter().position(|c| c == name) else {
            return Err(root.error(
                "dof",
                format!(
                    "unknown coordinate `{name}` (known: {})",
                    COORDINATES.join(", ")
                ),
            ));
        };
        if free[k] {
            return Err(root.error("dof", format!("`{name}` is named twice")));
        }
        free[k] = true;
    }
    if free.iter().all(|&f| f) {
        return Ok(Dof::full());
    }
    let Some(home) = home else {
        return Err(root.error(
            "dof",
            "a robot with fewer than six degrees of freedom needs `home`: the coordinates \
             not in `dof` keep their home values",
        ));
    };
    Dof::new(free, &home).map_err(|problem| root.error("dof", problem))
}

fn root_error(path: &Path, field: &str, problem: &str) -> ModelError {
    ModelError::Field {
        path: path.to_path_buf(),
        field: field.to_string(),
        problem: problem.to_string(),
    }
}

/// Combines platform and payload about the platform origin (parallel axes).
fn carried_body(platform: &RigidBody, payload: Option<&RigidBody>) -> CarriedBody {
    let mut carried = CarriedBody {
        mass: 0.0,
        first_moment: Vec3::zeros(),
        inertia: Mat3::zeros(),
    };
    for body in std::iter::once(platform).chain(payload) {
        let link = LinkInertia::from_body(body.mass, body.com, &Mat3::identity(), &body.inertia);
        carried.mass += link.mass;
        carried.first_moment += link.first_moment;
        carried.inertia += link.inertia;
    }
    carried
}

/// `[platform]` or `[payload]`.
fn rigid_body(mut t: TableReader<'_>, definite: bool) -> Result<RigidBody, ModelError> {
    let mass = t.positive("mass")?;
    let com = t.vector("com")?;
    let inertia = t.matrix("inertia")?;
    check_inertia(&t, "inertia", &inertia, definite)?;
    t.finish()?;
    Ok(RigidBody { mass, com, inertia })
}

/// An inertia about a centre of mass must be symmetric, positive
/// semi-definite (definite for the platform) and its principal moments must
/// satisfy the triangle inequality `I1 + I2 >= I3`, all to 1e-9 relative.
pub(crate) fn check_inertia(
    t: &TableReader<'_>,
    key: &str,
    inertia: &Mat3,
    definite: bool,
) -> Result<(), ModelError> {
    const TOL: Real = 1e-9;
    let scale = inertia.amax();
    if (inertia - inertia.transpose()).amax() > TOL * scale {
        return Err(t.error(key, "not symmetric (xy must equal yx, xz zx, yz zy)"));
    }
    let moments = SymmetricEigen::new(*inertia).eigenvalues;
    let (lo, hi) = (moments.min(), moments.max());
    if definite && lo <= TOL * hi {
        return Err(t.error(
            key,
            format!(
                "not positive definite (principal moments {:.6e}, {:.6e}, {:.6e} kg m^2)",
                moments[0], moments[1], moments[2]
            ),
        ));
    }
    if lo < -TOL * hi {
        return Err(t.error(
            key,
            format!(
                "not positive semi-definite (principal moments {:.6e}, {:.6e}, {:.6e} kg m^2)",
                moments[0], moments[1], moments[2]
            ),
        ));
    }
    let sum = moments.sum();
    if moments.iter().any(|&m| sum - m < m - TOL * hi) {
        return Err(t.error(
            key,
            format!(
                "principal moments {:.6e}, {:.6e}, {:.6e} kg m^2 violate the triangle inequality \
                 (each must be at most the sum of the other two): no rigid body has them",
                moments[0], moments[1], moments[2]
            ),
        ));
    }
    Ok(())
}
