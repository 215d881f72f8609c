//! `[[simulations]]` tables of a workload file (docs/workload-format.md),
//! read and validated into everything a run needs.

use super::{
    forces::{ForceProgram, ForceTable, Gains, Program},
    simulate, Method, Record, Settings, SimulateError,
};
use crate::files::DataDir;
use crate::math::{Mat3, Real, Vec3, LEGS};
use crate::model::reader::TableReader;
use crate::model::{ModelError, RigidBody, Robot};
use crate::state::State;
use crate::trajectory::Trajectory;

/// Default relative tolerance of Dormand-Prince.
pub const DEFAULT_TOLERANCE: Real = 1e-9;
/// Default first step of Dormand-Prince, s.
pub const DEFAULT_INITIAL_STEP: Real = 1e-3;
/// Default longest step of Dormand-Prince, s.
pub const DEFAULT_MAX_STEP: Real = 0.1;
/// Default precision of a stop's time, s.
pub const DEFAULT_STOP_RESOLUTION: Real = 1e-6;

/// The force program's `kind`, for summaries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgramKind {
    /// `inverse`.
    Inverse,
    /// `constant`.
    Constant,
    /// `file`.
    File,
    /// `computed_torque`.
    ComputedTorque,
}

impl ProgramKind {
    /// The `kind` key.
    pub fn as_str(self) -> &'static str {
        match self {
            ProgramKind::Inverse => "inverse",
            ProgramKind::Constant => "constant",
            ProgramKind::File => "file",
            ProgramKind::ComputedTorque => "computed_torque",
        }
    }
}

const KINDS: [&str; 4] = ["inverse", "constant", "file", "computed_torque"];

/// One validated `[[simulations]]` table.
#[derive(Clone, Debug)]
pub struct SimulationSpec {
    /// The `name` key.
    pub name: String,
    /// The robot simulated: the workload's robot with this table's `payload`.
    pub plant: Robot,
    /// The initial pose and twist.
    pub start: State,
    /// Integration and output settings.
    pub settings: Settings,
    /// The forces applied.
    pub forces: ForceProgram,
    /// The force program's kind.
    pub kind: ProgramKind,
    /// The trajectory the motion is compared with (drift): the `reference`
    /// key, else the one the force program follows, if any.
    pub reference: Option<Trajectory>,
}

impl SimulationSpec {
    /// Reads one `[[simulations]]` table; `trajectories` are the workload's
    /// (a program names one), `dir` resolves and reads a force file.
    pub(crate) fn from_table(
        mut t: TableReader<'_>,
        robot: &Robot,
        trajectories: &[Trajectory],
        dir: &DataDir<'_>,
    ) -> Result<Self, ModelError> {
        let name = t.string("name")?.to_string();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_".contains(c))
        {
            return Err(t.error(
                "name",
                format!("`{name}` must be letters, digits, - and _ (it names plot files)"),
            ));
        }
        let duration = t.positive("duration")?;
        let rate = t.positive("rate")?;
        let integrator = t.optional_string("integrator")?.unwrap_or("dopri5");
        let step = t.optional_number("step")?;
        if let Some(s) = step {
            if s <= 0.0 {
                return Err(t.error("step", format!("must be positive, found {s}")));
            }
        }
        let method = match integrator {
            "rk4" => {
                for key in ["tolerance", "absolute_tolerance", "max_step"] {
                    if t.optional_number(key)?.is_some() {
                        return Err(t.error(key, "applies to integrator = \"dopri5\" only"));
                    }
                }
                Method::Rk4 {
                    step: step.ok_or_else(|| {
                        t.error("step", "missing: integrator = \"rk4\" needs its step (s)")
                    })?,
                }
            }
            "dopri5" => {
                let relative = positive_or(&mut t, "tolerance", DEFAULT_TOLERANCE)?;
                let absolute = positive_or(&mut t, "absolute_tolerance", relative)?;
                let max_step = positive_or(&mut t, "max_step", DEFAULT_MAX_STEP)?;
                Method::DormandPrince {
                    relative,
                    absolute,
                    initial_step: step.unwrap_or(DEFAULT_INITIAL_STEP),
                    max_step,
                }
            }
            other => {
                return Err(t.error(
                    "integrator",
                    format!("unknown integrator `{other}`; expected rk4 or dopri5"),
                ))
            }
        };
        let stop_resolution = positive_or(&mut t, "stop_resolution", DEFAULT_STOP_RESOLUTION)?;
        let plant = match t.optional_table("payload")? {
            Some(p) => robot.with_payload(payload(p)?),
            None => robot.clone(),
        };
        let start_pose = t.optional_numbers::<6>("start")?;
        let start_velocity = t.optional_numbers::<6>("start_velocity")?;
        let compared = match t.optional_string("reference")? {
            Some(n) => Some(
                trajectories
                    .iter()
                    .find(|tr| tr.name == n)
                    .cloned()
                    .ok_or_else(|| {
                        t.error(
                            "reference",
                            format!("no [[trajectories]] table is named `{n}`"),
                        )
                    })?,
            ),
            None => None,
        };

        let mut f = t.table("forces")?;
        let kind_name = f.string("kind")?;
        let find = |f: &mut TableReader<'_>, required: bool| -> Result<_, ModelError> {
            let key = "trajectory";
            let name = if required {
                Some(f.string(key)?)
            } else {
                f.optional_string(key)?
            };
            name.map(|n| {
                trajectories
                    .iter()
                    .find(|tr| tr.name == n)
                    .cloned()
                    .ok_or_else(|| {
                        f.error(key, format!("no [[trajectories]] table is named `{n}`"))
                    })
            })
            .transpose()
        };
        let model = |f: &mut TableReader<'_>| -> Result<Robot, ModelError> {
            Ok(match f.optional_table("model_payload")? {
                Some(p) => plant.with_payload(payload(p)?),
                None => plant.clone(),
            })
        };
        let home = robot.home.unwrap_or([0.0; 6]);
        let (kind, program, reference) = match kind_name {
            "inverse" => {
                let reference = find(&mut f, true)?.expect("a required trajectory");
                let model = model(&mut f)?;
                (
                    ProgramKind::Inverse,
                    Program::Inverse {
                        reference: reference.clone(),
                        model,
                    },
                    Some(reference),
                )
            }
            "constant" => (
                ProgramKind::Constant,
                Program::Constant(f.padded_array("tau", robot.legs.len())?),
                None,
            ),
            "file" => {
                let path = dir.join(f.string("path")?);
                let table = ForceTable::from_file(&path, dir.files, robot.legs.len())
                    .map_err(|e| f.error("path", e.to_string()))?;
                (ProgramKind::File, Program::File(table), None)
            }
            "computed_torque" => {
                let reference = find(&mut f, false)?;
                let gains = Gains {
                    kp: six(&mut f, "kp")?,
                    kd: six(&mut f, "kd")?,
                };
                let model = model(&mut f)?;
                let hold = pose_state(start_pose.unwrap_or(home), [0.0; 6]);
                (
                    ProgramKind::ComputedTorque,
                    Program::ComputedTorque {
                        reference: reference.clone(),
                        hold,
                        gains,
                        model,
                    },
                    reference,
                )
            }
            other => {
                return Err(f.error(
                    "kind",
                    format!(
                        "unknown kind `{other}`; expected one of {}",
                        KINDS.join(", ")
                    ),
                ))
            }
        };
        let n = robot.legs.len();
        let scale = f.optional_padded("scale", n, 1.0)?.unwrap_or([1.0; LEGS]);
        let offset = f.optional_padded("offset", n, 0.0)?.unwrap_or([0.0; LEGS]);
        f.finish()?;

        // The start: the given pose and twist, else the reference's at t = 0, else home at rest.
        let from_reference = reference.as_ref().map(|r| r.state_at(0.0));
        let start = match (start_pose, from_reference) {
            (Some(p), _) => pose_state(p, start_velocity.unwrap_or([0.0; 6])),
            (None, Some(s)) => match start_velocity {
                Some(v) => pose_state(pose_of(&s), v),
                None => s,
            },
            (None, None) => pose_state(home, start_velocity.unwrap_or([0.0; 6])),
        };
        t.finish()?;
        Ok(Self {
            name,
            plant,
            start,
            settings: Settings {
                duration,
                rate,
                method,
                stop_resolution,
            },
            forces: ForceProgram::new(program, scale, offset),
            kind,
            reference: compared.or(reference),
        })
    }

    /// Runs the simulation.
    pub fn run(&self) -> Result<Record, SimulateError> {
        let mut forces = self.forces.clone();
        simulate(&self.plant, &mut forces, &self.start, &self.settings)
    }

    /// A one-line description: integrator and tolerance or step.
    pub fn method_summary(&self) -> String {
        match self.settings.method {
            Method::Rk4 { step } => format!("rk4, step {step} s"),
            Method::DormandPrince { relative, .. } => format!("dopri5, tolerance {relative:e}"),
        }
    }
}

fn positive_or(
    t: &mut TableReader<'_>,
    key: &'static str,
    default: Real,
) -> Result<Real, ModelError> {
    match t.optional_number(key)? {
        Some(x) if x > 0.0 => Ok(x),
        Some(x) => Err(t.error(key, format!("must be positive, found {x}"))),
        None => Ok(default),
    }
}

/// A number for all six coordinates, or six numbers; none negative.
fn six(t: &mut TableReader<'_>, key: &'static str) -> Result<[Real; 6], ModelError> {
    let values = match t.optional_number_or_array::<6>(key)? {
        Some(Ok(x)) => [x; 6],
        Some(Err(a)) => a,
        None => return Err(t.error(key, "missing; a number or [x, y, z, rx, ry, rz] gains")),
    };
    if values.iter().any(|x| *x < 0.0) {
        return Err(t.error(key, "gains must not be negative"));
    }
    Ok(values)
}

/// A payload table (`mass`, optional `com`, `inertia`); mass 0 is none.
fn payload(mut t: TableReader<'_>) -> Result<Option<RigidBody>, ModelError> {
    let mass = t.number("mass")?;
    if mass < 0.0 {
        return Err(t.error("mass", format!("must not be negative, found {mass}")));
    }
    let com = t.optional_vector("com")?.unwrap_or_default();
    let inertia = match t.optional_matrix("inertia")? {
        Some(m) => {
            crate::model::check_inertia(&t, "inertia", &m, false)?;
            m
        }
        None => Mat3::zeros(),
    };
    t.finish()?;
    Ok((mass > 0.0).then_some(RigidBody { mass, com, inertia }))
}

fn pose_state(pose: [Real; 6], twist: [Real; 6]) -> State {
    State {
        position: Vec3::new(pose[0], pose[1], pose[2]),
        orientation: Vec3::new(pose[3], pose[4], pose[5]),
        velocity: Vec3::new(twist[0], twist[1], twist[2]),
        angular_velocity: Vec3::new(twist[3], twist[4], twist[5]),
        ..State::default()
    }
}

fn pose_of(s: &State) -> [Real; 6] {
    let x = s.to_array();
    std::array::from_fn(|i| x[i])
}
