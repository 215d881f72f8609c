//! Force programs: what the drives apply over time. The forces of the
//! inverse model along a reference trajectory (open loop), constant
//! forces, forces from a file, or a computed-torque controller with PD
//! feedback on a reference (closed loop); each with per-actuator drive
//! errors `tau_applied = scale * tau + offset`.

use std::path::Path;

use crate::dynamics::{RobotDynamics, Workspace};
use crate::files::{DataFileError, DataFiles, NumericLayout};
use crate::kernel::Condition;
use crate::kinematics::RobotGeometry;
use crate::math::{Real, Vec6, LEGS};
use crate::model::Robot;
use crate::state::{State, Status};
use crate::trajectory::Trajectory;

/// When a force program is asked: the time and whether it is the end of an
/// integration step (then a program with a jump there gives its left limit).
#[derive(Clone, Copy, Debug)]
pub struct Instant {
    /// s.
    pub t: Real,
    /// The stage sits at its step's end.
    pub at_step_end: bool,
}

/// The plant as a force program sees it at one instant.
#[derive(Clone, Copy, Debug)]
pub struct PlantView<'a> {
    /// Pose and twist (no acceleration).
    pub state: &'a State,
    /// The plant's geometry at that pose.
    pub geometry: &'a RobotGeometry,
    /// Actuated joint variables `q_i`.
    pub q: &'a [Real; LEGS],
    /// Actuated joint rates `qd_i`.
    pub qd: &'a [Real; LEGS],
}

/// Anything that gives actuator efforts over time: the shipped
/// [`ForceProgram`]s, or a test's own (a spring, say).
pub trait Actuation {
    /// The efforts `tau_i` (N or N m) applied at `at` to the plant in
    /// `plant`; the error is the status of a reference state that could not
    /// be computed.
    fn efforts(&mut self, at: Instant, plant: &PlantView<'_>) -> Result<[Real; LEGS], Status>;

    /// Times where the efforts are not smooth in time (integration steps end
    /// there).
    fn breakpoints(&self) -> Vec<Real> {
        Vec::new()
    }
}

/// Why a force file cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ForceFileError {
    /// The file could not be read as a table with `t, tau_1 .. tau_6`.
    #[error(transparent)]
    Read(DataFileError),
    /// It has no `t` column.
    #[error("{path}: a force file needs a `t` column (s)")]
    NoTime {
        /// The file.
        path: std::path::PathBuf,
    },
    /// A bad row.
    #[error("{path}: row {row}: {problem}")]
    Row {
        /// The file.
        path: std::path::PathBuf,
        /// 1-based data row.
        row: usize,
        /// What is wrong.
        problem: String,
    },
}

/// Actuator efforts at given times, linearly interpolated between them and
/// held before the first and after the last.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceTable {
    /// Strictly increasing times, s.
    pub time: Vec<Real>,
    /// `tau_1 .. tau_6` at each time.
    pub tau: Vec<[Real; LEGS]>,
}

impl ForceTable {
    /// Reads a table file (through `files`) with columns `t` and
    /// `tau_1 .. tau_n` for a robot of `actuators` actuators (other columns
    /// are ignored: the output of `pardyn inverse` serves); efforts beyond
    /// them are zero.
    pub fn from_file(
        path: &Path,
        files: &dyn DataFiles,
        actuators: usize,
    ) -> Result<Self, ForceFileError> {
        let names: Vec<String> = (1..=actuators).map(|i| format!("tau_{i}")).collect();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let layout =
            NumericLayout::new(&names, &["N"; LEGS][..actuators], actuators, "a force file");
        let table = files
            .read_numeric(path, &layout)
            .map_err(ForceFileError::Read)?;
        let time = table.time.ok_or_else(|| ForceFileError::NoTime {
            path: path.to_path_buf(),
        })?;
        let row_error = |row: usize, problem: String| ForceFileError::Row {
            path: path.to_path_buf(),
            row: row + 1,
            problem,
        };
        let mut tau = Vec::with_capacity(table.rows);
        for row in 0..table.rows {
            let values: [Real; LEGS] =
                std::array::from_fn(|i| table.columns.get(i).map_or(0.0, |c| c[row]));
            if !time[row].is_finite() || values.iter().any(|x| !x.is_finite()) {
                return Err(row_error(
                    row,
                    "a time or effort is not a finite number".into(),
                ));
            }
            if row > 0 && time[row] <= time[row - 1] {
                return Err(row_error(
                    row,
                    format!(
                        "`t` must increase strictly, found {} after {}",
                        time[row],
                        time[row - 1]
                    ),
                ));
            }
            tau.push(values);
        }
        if tau.is_empty() {
            return Err(row_error(0, "the file has no rows".into()));
        }
        Ok(Self { time, tau })
    }

    /// The efforts at `t`.
    pub fn at(&self, t: Real) -> [Real; LEGS] {
        let k = self.time.partition_point(|&x| x <= t);
        if k == 0 {
            return self.tau[0];
        }
        if k == self.time.len() {
            return self.tau[k - 1];
        }
        let (t0, t1) = (self.time[k - 1], self.time[k]);
        let s = (t - t0) / (t1 - t0);
        let (a, b) = (&self.tau[k - 1], &self.tau[k]);
        std::array::from_fn(|i| {
            let rise = b[i] - a[i];
            if rise.is_finite() {
                a[i] + s * rise
            } else {
                // Efforts near the largest float: the difference overflows.
                (1.0 - s) * a[i] + s * b[i]
            }
        })
    }
}

/// PD gains of the computed-torque controller, per Cartesian coordinate
/// (`x, y, z` then the three rotation-error components).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// `K_p`, 1/s^2.
    pub kp: [Real; 6],
    /// `K_d`, 1/s.
    pub kd: [Real; 6],
}

/// The shape of a force program, before its drive errors.
// One per simulation, built once: the size of its largest variant costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Program {
    /// The inverse model's efforts along `reference`, computed with `model`
    /// (the plant, or a robot that differs from it).
    Inverse {
        /// The reference motion.
        reference: Trajectory,
        /// The robot the inverse model uses.
        model: Robot,
    },
    /// The same efforts throughout.
    Constant([Real; LEGS]),
    /// Efforts interpolated from a table.
    File(ForceTable),
    /// Computed torque plus PD: `tau = A_m(X) (dV_ref + K_d (V_ref - V) +
    /// K_p e) + h_m(X, V)` with `e = [p_ref - p; log(R_ref R^T)]`, the model
    /// `m` a robot that may differ from the plant in its payload (it shares
    /// the plant's geometry). Without a reference it holds `hold` at rest.
    ComputedTorque {
        /// The reference motion, or none to hold `hold`.
        reference: Option<Trajectory>,
        /// The pose held without a reference.
        hold: State,
        /// PD gains.
        gains: Gains,
        /// The controller's model of the robot.
        model: Robot,
    },
}

/// A [`Program`] with per-actuator drive errors: the drives apply
/// `scale_i tau_i + offset_i`.
#[derive(Clone, Debug)]
pub struct ForceProgram {
    /// What is commanded.
    program: Program,
    /// Per-actuator gain error (1: none).
    pub scale: [Real; LEGS],
    /// Per-actuator offset, N or N m (0: none).
    pub offset: [Real; LEGS],
    /// The program's model of the robot: `Some` for the programs that
    /// have one (`program` is fixed at construction).
    dynamics: Option<RobotDynamics>,
    workspace: Workspace,
}

impl ForceProgram {
    /// `program` with drive errors `scale` and `offset`.
    pub fn new(program: Program, scale: [Real; LEGS], offset: [Real; LEGS]) -> Self {
        let dynamics = match &program {
            Program::Inverse { model, .. } | Program::ComputedTorque { model, .. } => {
                Some(RobotDynamics::new(model))
            }
            Program::Constant(_) | Program::File(_) => None,
        };
        Self {
            program,
            scale,
            offset,
            dynamics,
            workspace: Workspace::default(),
        }
    }

    /// What is commanded.
    pub fn program(&self) -> &Program {
        &self.program
    }

    /// The reference motion, if the program follows one.
    pub fn reference(&self) -> Option<&Trajectory> {
        match &self.program {
            Program::Inverse { reference, .. } => Some(reference),
            Program::ComputedTorque { reference, .. } => reference.as_ref(),
            Program::Constant(_) | Program::File(_) => None,
        }
    }

    fn commanded(&mut self, at: Instant, plant: &PlantView<'_>) -> Result<[Real; LEGS], Status> {
        let reference_at = |r: &Trajectory| {
            if at.at_step_end {
                r.state_before(at.t)
            } else {
                r.state_at(at.t)
            }
        };
        match &self.program {
            Program::Constant(tau) => Ok(*tau),
            Program::File(table) => Ok(table.at(at.t)),
            Program::Inverse { reference, .. } => {
                let model = self.dynamics.as_ref().ok_or(Status::NonFinite)?;
                let s = model.inverse(&mut self.workspace, &reference_at(reference));
                match s.status {
                    Status::Ok => Ok(s.tau),
                    status => Err(status),
                }
            }
            Program::ComputedTorque {
                reference,
                hold,
                gains,
                ..
            } => {
                let r = reference.as_ref().map_or(*hold, reference_at);
                if !r.is_finite() {
                    return Err(Status::NonFinite);
                }
                let s = plant.state;
                let rotation_error =
                    super::rotation_vector(&(r.rotation() * plant.geometry.rotation.transpose()));
                let e = Vec6::from_iterator(
                    (r.position - s.position)
                        .iter()
                        .chain(rotation_error.iter())
                        .copied(),
                );
                let de = Vec6::from_iterator(
                    (r.velocity - s.velocity)
                        .iter()
                        .chain((r.angular_velocity - s.angular_velocity).iter())
                        .copied(),
                );
                let dv_ref = Vec6::from_iterator(
                    r.acceleration
                        .iter()
                        .chain(r.angular_acceleration.iter())
                        .copied(),
                );
                let dv = dv_ref
                    + Vec6::from(gains.kd).component_mul(&de)
                    + Vec6::from(gains.kp).component_mul(&e);
                let model = self.dynamics.as_ref().ok_or(Status::NonFinite)?;
                let m = model
                    .actuator_space(&mut self.workspace, s, Condition::Omitted)
                    .map_err(|u| u.status)?;
                Ok((m.inertia * dv + m.bias).into())
            }
        }
    }
}

impl Actuation for ForceProgram {
    fn efforts(&mut self, at: Instant, plant: &PlantView<'_>) -> Result<[Real; LEGS], Status> {
        let tau = self.commanded(at, plant)?;
        Ok(std::array::from_fn(|i| {
            self.scale[i] * tau[i] + self.offset[i]
        }))
    }

    fn breakpoints(&self) -> Vec<Real> {
        match &self.program {
            Program::File(table) => table.time.clone(),
            _ => self
                .reference()
                .map_or_else(Vec::new, Trajectory::breakpoints),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_force_table_interpolates_linearly_and_holds_its_ends() {
        let table = ForceTable {
            time: vec![0.0, 1.0, 3.0],
            tau: vec![[0.0; LEGS], [2.0; LEGS], [-2.0; LEGS]],
        };
        assert_eq!(table.at(-1.0), [0.0; LEGS]);
        assert_eq!(table.at(0.5), [1.0; LEGS]);
        assert_eq!(table.at(1.0), [2.0; LEGS]);
        assert_eq!(table.at(2.0), [0.0; LEGS]);
        assert_eq!(table.at(7.0), [-2.0; LEGS]);
    }

    #[test]
    fn efforts_near_the_largest_float_interpolate_without_overflow() {
        // Found by fuzzing: `b - a` overflowed to inf, and `at(t0)` was NaN.
        let table = ForceTable {
            time: vec![0.0, 1.0],
            tau: vec![[-1e308; LEGS], [1e308; LEGS]],
        };
        assert_eq!(table.at(0.0), [-1e308; LEGS]);
        assert_eq!(table.at(0.5), [0.0; LEGS]);
        assert_eq!(table.at(0.75)[0], 0.5e308);
    }
}
