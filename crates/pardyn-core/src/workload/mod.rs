//! Workloads: one TOML file that describes a sizing study (a robot, its
//! payload variants, trajectories and workspace sweeps, and what to
//! write), read and validated with every error naming the file and field.
//! See `docs/workload-format.md`.

mod sweep;

use std::path::{Path, PathBuf};

pub use sweep::{Axis, GridCursor, LoadCase, LoadKind, WorkspaceSweep};

use crate::drives::{Catalogue, DriveChoice, DriveError};
use crate::files::{DataDir, DataFiles};
use crate::math::{Mat3, Real};
use crate::model::reader::TableReader;
use crate::model::{ModelError, RigidBody, Robot};
use crate::simulate::SimulationSpec;
use crate::trajectory::Trajectory;

/// Why a workload cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorkloadError {
    /// The workload file or a field of it.
    #[error(transparent)]
    Field(#[from] ModelError),
    /// The drive catalogue it names.
    #[error("{workload}: `drives.catalogue`: {error}")]
    Drives {
        /// The workload file.
        workload: PathBuf,
        /// What is wrong with the catalogue.
        error: DriveError,
    },
    /// The robot file it names.
    #[error("{workload}: `robot`: {error}")]
    Robot {
        /// The workload file.
        workload: PathBuf,
        /// What is wrong with the robot file.
        error: ModelError,
    },
}

/// Most payload variants a `[payload_range]` makes.
pub const MAX_PAYLOAD_STEPS: usize = 10_000;

/// One payload variant of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct PayloadVariant {
    /// Name shown in outputs.
    pub name: String,
    /// The payload, or none.
    pub body: Option<RigidBody>,
}

impl PayloadVariant {
    /// Payload mass, kg (0 without payload).
    pub fn mass(&self) -> Real {
        self.body.map_or(0.0, |b| b.mass)
    }
}

/// What a run writes besides the envelopes.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputOptions {
    /// Write `samples.parquet`, one row per sample.
    pub samples: bool,
    /// Write `workspace.parquet`, one row per grid pose (when there are sweeps).
    pub workspace: bool,
}

impl Default for OutputOptions {
    fn default() -> Self {
        Self {
            samples: false,
            workspace: true,
        }
    }
}

/// Drive selection asked for by `[drives]`.
#[derive(Clone, Debug, PartialEq)]
pub struct DriveSelection {
    /// The catalogue, read and validated.
    pub catalogue: Catalogue,
    /// Fraction above every requirement (0.2: 20 %).
    pub margin: Real,
    /// One part number for all actuators (the default) or one each.
    pub choice: DriveChoice,
}

/// A validated workload.
#[derive(Clone, Debug)]
pub struct Workload {
    /// The file's `name`: names the output folder.
    pub name: String,
    /// The workload file.
    pub path: PathBuf,
    /// Its text, for provenance.
    pub text: String,
    /// The robot file, resolved against the workload's folder.
    pub robot_path: PathBuf,
    /// The robot file's text, for provenance.
    pub robot_text: String,
    /// The robot as its file describes it.
    pub robot: Robot,
    /// Payload variants (at least one).
    pub payloads: Vec<PayloadVariant>,
    /// Trajectories, each one case per payload.
    pub trajectories: Vec<Trajectory>,
    /// Workspace sweeps, each one case per payload and load case.
    pub workspaces: Vec<WorkspaceSweep>,
    /// What to write.
    pub output: OutputOptions,
    /// Simulations of the direct model (`[[simulations]]`).
    pub simulations: Vec<SimulationSpec>,
    /// Drive selection from a catalogue, if asked for.
    pub drives: Option<DriveSelection>,
}

impl Workload {
    /// Reads and validates a workload file and the robot file it names;
    /// `files` reads the data files it names (state and force files).
    pub fn from_file(path: &Path, files: &dyn DataFiles) -> Result<Self, WorkloadError> {
        Self::from_toml_str(&crate::model::reader::read_text(path)?, path, files)
    }

    /// Validates workload text; `path` names the file and anchors relative
    /// paths, `files` reads the data files it names.
    pub fn from_toml_str(
        text: &str,
        path: &Path,
        files: &dyn DataFiles,
    ) -> Result<Self, WorkloadError> {
        let table = crate::model::reader::parse_toml(text, path)?;
        Self::from_table(&table, text, path, files, None)
    }

    /// Validates a parsed workload (`text` is kept for provenance). With
    /// `given`, the robot is that one and the table must not name a
    /// `robot` file: a design study hands each of its variants in this way.
    pub fn from_table(
        table: &toml::Table,
        text: &str,
        path: &Path,
        files: &dyn DataFiles,
        given: Option<GivenRobot>,
    ) -> Result<Self, WorkloadError> {
        let base_dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let dir = DataDir {
            base: &base_dir,
            files,
        };
        let mut root = TableReader::new(path, String::new(), table);
        let name = root.string("name")?.to_string();
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
            || name.starts_with('.')
        {
            return Err(root
                .error(
                    "name",
                    format!("`{name}` must be a non-empty file name of letters, digits, - _ ."),
                )
                .into());
        }
        root.optional_string("description")?;
        let GivenRobot {
            path: robot_path,
            text: robot_text,
            robot,
        } = match given {
            Some(given) => {
                if root.optional_string("robot")?.is_some() {
                    return Err(root
                        .error(
                            "robot",
                            "a design study takes its robots from `design.family`: remove `robot`",
                        )
                        .into());
                }
                given
            }
            None if table.contains_key("design") => {
                return Err(root
                    .error(
                        "design",
                        "this is a design study: run it with `pardyn design` (docs/design.md)",
                    )
                    .into())
            }
            None => robot_file(&mut root, &base_dir, path)?,
        };
        let payloads = payloads(&mut root, &robot)?;
        let start = robot.home;
        let mut steps_left = crate::trajectory::MAX_INTEGRATION_STEPS;
        let trajectories = match root.optional_tables("trajectories")? {
            Some(tables) => tables
                .into_iter()
                .map(|t| Trajectory::from_table(t, start, &dir, &mut steps_left))
                .collect::<Result<Vec<_>, _>>()?,
            None => Vec::new(),
        };
        let workspaces = match root.optional_tables("workspaces")? {
            Some(tables) => tables
                .into_iter()
                .map(|t| WorkspaceSweep::from_table(t, start, &robot.dof))
                .collect::<Result<Vec<_>, _>>()?,
            None => Vec::new(),
        };
        if trajectories.is_empty() && workspaces.is_empty() {
            return Err(root
                .error(
                    "trajectories",
                    "a workload needs at least one [[trajectories]] or [[workspaces]] table",
                )
                .into());
        }
        unique_names(
            &root,
            "trajectories",
            trajectories.iter().map(|t| t.name.as_str()),
        )?;
        unique_names(
            &root,
            "workspaces",
            workspaces.iter().map(|w| w.name.as_str()),
        )?;
        let simulations = match root.optional_tables("simulations")? {
            Some(tables) => tables
                .into_iter()
                .map(|t| SimulationSpec::from_table(t, &robot, &trajectories, &dir))
                .collect::<Result<Vec<_>, _>>()?,
            None => Vec::new(),
        };
        unique_names(
            &root,
            "simulations",
            simulations.iter().map(|s| s.name.as_str()),
        )?;
        let output = match root.optional_table("output")? {
            Some(mut t) => {
                let samples = t.optional_bool("samples")?.unwrap_or(false);
                let workspace = t.optional_bool("workspace")?.unwrap_or(true);
                t.finish()?;
                OutputOptions { samples, workspace }
            }
            None => OutputOptions::default(),
        };
        let drives = match root.optional_table("drives")? {
            Some(mut t) => {
                let file = base_dir.join(t.string("catalogue")?);
                let margin = t.non_negative_or_zero("margin")?;
                let choice = match t.optional_string("choice")? {
                    None | Some("common") => DriveChoice::Common,
                    Some("per_actuator") => DriveChoice::PerActuator,
                    Some(other) => {
                        return Err(t
                            .error(
                                "choice",
                                format!("`{other}`: expected \"common\" or \"per_actuator\""),
                            )
                            .into())
                    }
                };
                t.finish()?;
                let catalogue =
                    Catalogue::from_file(&file).map_err(|error| WorkloadError::Drives {
                        workload: path.to_path_buf(),
                        error,
                    })?;
                Some(DriveSelection {
                    catalogue,
                    margin,
                    choice,
                })
            }
            None => None,
        };
        root.finish()?;
        Ok(Self {
            name,
            path: path.to_path_buf(),
            text: text.to_string(),
            robot_path,
            robot_text,
            robot,
            payloads,
            trajectories,
            workspaces,
            output,
            simulations,
            drives,
        })
    }
}

/// A robot given to [`Workload::from_table`] instead of a file to read.
#[derive(Clone, Debug)]
pub struct GivenRobot {
    /// Names it in messages and provenance (a family member:
    /// `FAMILY#member`).
    pub path: PathBuf,
    /// Its robot-file text, for provenance (a family member: the family
    /// file's text, its parameters being the study's).
    pub text: String,
    /// The robot that text describes.
    pub robot: Robot,
}

/// The robot file the workload's `robot` field names, read and validated.
fn robot_file(
    root: &mut TableReader<'_>,
    base_dir: &Path,
    workload: &Path,
) -> Result<GivenRobot, WorkloadError> {
    let robot_path = base_dir.join(root.string("robot")?);
    let text = std::fs::read_to_string(&robot_path).map_err(|e| WorkloadError::Robot {
        workload: workload.to_path_buf(),
        error: ModelError::Read {
            path: robot_path.clone(),
            error: e,
        },
    })?;
    let robot = Robot::from_toml_str(&text, &robot_path)
        .and_then(|robot| {
            crate::kinematics::validate_degrees_of_freedom(&robot, &robot_path)?;
            Ok(robot)
        })
        .map_err(|error| WorkloadError::Robot {
            workload: workload.to_path_buf(),
            error,
        })?;
    Ok(GivenRobot {
        path: robot_path,
        text,
        robot,
    })
}

fn unique_names<'a>(
    root: &TableReader<'_>,
    key: &str,
    names: impl Iterator<Item = &'a str>,
) -> Result<(), ModelError> {
    let mut seen = std::collections::BTreeSet::new();
    for name in names {
        if !seen.insert(name) {
            return Err(root.error(key, format!("the name `{name}` is used twice")));
        }
    }
    Ok(())
}

/// `[[payloads]]` (explicit variants) or `[payload_range]` (masses evenly
/// spaced, inertia from radii of gyration); neither: the robot's own.
fn payloads(root: &mut TableReader<'_>, robot: &Robot) -> Result<Vec<PayloadVariant>, ModelError> {
    let list = root.optional_tables("payloads")?;
    let range = root.optional_table("payload_range")?;
    match (list, range) {
        (Some(_), Some(_)) => Err(root.error(
            "payload_range",
            "give either [[payloads]] or [payload_range], not both",
        )),
        (Some(tables), None) => tables.into_iter().map(payload_variant).collect(),
        (None, Some(mut r)) => {
            let [lo, hi] = r.array::<2>("mass")?;
            if lo < 0.0 || lo > hi {
                return Err(r.error(
                    "mass",
                    format!("expected [min, max] with 0 <= min <= max, found [{lo}, {hi}]"),
                ));
            }
            let steps = r.count("steps")?;
            if steps > MAX_PAYLOAD_STEPS {
                return Err(r.error(
                    "steps",
                    format!("at most {MAX_PAYLOAD_STEPS} payload variants, found {steps}"),
                ));
            }
            let com = r.optional_vector("com")?.unwrap_or_default();
            let k = r.optional_vector("gyration")?.unwrap_or_default();
            if k.iter().any(|x| *x < 0.0) {
                return Err(r.error("gyration", "radii of gyration must not be negative"));
            }
            r.finish()?;
            Ok((0..steps)
                .map(|s| {
                    let mass = if steps == 1 {
                        lo
                    } else {
                        lo + (hi - lo) * s as Real / (steps - 1) as Real
                    };
                    let inertia = Mat3::from_diagonal(&k.component_mul(&k)) * mass;
                    PayloadVariant {
                        name: format!("{mass} kg"),
                        body: (mass > 0.0).then_some(RigidBody { mass, com, inertia }),
                    }
                })
                .collect())
        }
        (None, None) => Ok(vec![PayloadVariant {
            name: if robot.payload.is_some() {
                "robot file"
            } else {
                "none"
            }
            .to_string(),
            body: robot.payload,
        }]),
    }
}

fn payload_variant(mut t: TableReader<'_>) -> Result<PayloadVariant, ModelError> {
    let name = t.string("name")?.to_string();
    let mass = t.number("mass")?;
    if mass < 0.0 {
        return Err(t.error("mass", format!("must not be negative, found {mass}")));
    }
    let body = if mass == 0.0 {
        None
    } else {
        let com = t.optional_vector("com")?.unwrap_or_default();
        let inertia = match t.optional_matrix("inertia")? {
            Some(m) => {
                crate::model::check_inertia(&t, "inertia", &m, false)?;
                m
            }
            None => Mat3::zeros(),
        };
        Some(RigidBody { mass, com, inertia })
    };
    t.finish()?;
    Ok(PayloadVariant { name, body })
}
