//! The tables a workload run writes: `envelopes.parquet` (one row per case
//! and actuator), `workspace.parquet` (one row per grid pose) and
//! `samples.parquet` (one row per sample and case).

use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array, StringArray, UInt32Array, UInt64Array, UInt8Array};
use arrow::datatypes::{DataType, Field, Schema, SchemaRef};
use arrow::record_batch::RecordBatch;

use super::tables::{
    column_with_validity, joint_positions, nullable, nullable_column, per_leg, robot_provenance,
    status_column, validity, OutputError,
};
use crate::envelope::{most_loaded, CaseEnvelope};
use crate::exec::{load_motion, ChunkResult};
use crate::io::{field_with_unit, sha256_hex, Provenance};
use crate::math::Real;
use crate::model::{Actuator, Robot};
use crate::plan::{Plan, Source};
use crate::state::{State, Status};
use crate::workload::{LoadKind, Workload};

/// Provenance of every file of a run: pardyn, the robot and the workload.
pub fn run_provenance(workload: &Workload) -> Provenance {
    let mut p = robot_provenance(
        &workload.robot,
        &workload.robot_path.display().to_string(),
        &workload.robot_text,
    );
    p.push("pardyn.command", "run");
    p.push("pardyn.workload", workload.name.clone());
    p.push("pardyn.workload_file", workload.path.display().to_string());
    p.push(
        "pardyn.workload_sha256",
        sha256_hex(workload.text.as_bytes()),
    );
    p.push("pardyn.workload_toml", workload.text.clone());
    p
}

/// A unit shared by every actuator, or a pointer to the `unit` column.
pub(super) fn effort_unit(robot: &Robot, unit: fn(Actuator) -> &'static str) -> String {
    let first = unit(robot.legs[0].kind.actuator());
    if robot.legs.iter().all(|l| unit(l.kind.actuator()) == first) {
        first.to_string()
    } else {
        "per actuator, see the `unit` column".to_string()
    }
}

fn floats(values: impl Iterator<Item = Real>) -> ArrayRef {
    nullable(values.collect())
}

fn finite_or_nan(x: Real) -> Real {
    if x.is_finite() {
        x
    } else {
        Real::NAN
    }
}

/// `q_i`, `qd_i`, `tau_i` for every actuator, nullable, with the units of
/// each leg's drive (linear or rotary).
pub fn joint_fields(robot: &Robot) -> Vec<Field> {
    let kinds: Vec<Actuator> = robot.legs.iter().map(|l| l.kind.actuator()).collect();
    let mut fields = Vec::with_capacity(3 * kinds.len());
    for (names, unit) in [
        (
            per_leg("q"),
            Actuator::position_unit as fn(Actuator) -> &'static str,
        ),
        (per_leg("qd"), Actuator::speed_unit),
        (per_leg("tau"), Actuator::effort_unit),
    ] {
        for (name, kind) in names.iter().zip(&kinds) {
            fields.push(field_with_unit(name, DataType::Float64, true, unit(*kind)));
        }
    }
    fields
}

/// Schema of `samples.parquet`.
pub fn samples_schema(robot: &Robot) -> SchemaRef {
    let mut fields = vec![
        field_with_unit("case_id", DataType::UInt32, false, ""),
        field_with_unit("t", DataType::Float64, true, "s"),
    ];
    for (name, unit) in State::COLUMNS.iter().zip(State::UNITS) {
        fields.push(field_with_unit(name, DataType::Float64, false, unit));
    }
    fields.extend(joint_fields(robot));
    fields.push(field_with_unit("status", DataType::Utf8, false, ""));
    Arc::new(Schema::new(fields))
}

/// The rows of one chunk: one per sample and case, except for worst-case
/// load cases, which stand for a set of states and appear in
/// `workspace.parquet` only. `schema` is [`samples_schema`] of the
/// workload's robot. Built column by column from the chunk's results,
/// without a row in between: this runs for every sample of a run.
pub fn samples_batch(
    workload: &Workload,
    plan: &Plan,
    result: &ChunkResult,
    schema: &SchemaRef,
) -> Result<RecordBatch, OutputError> {
    let job = &plan.jobs[result.chunk.job];
    // Per case with rows: its id, and the twist and acceleration a sweep's
    // load puts on every pose (`load_state`).
    let mut cases: Vec<(usize, u32, Option<[Real; 12]>)> = Vec::with_capacity(job.cases);
    for c in 0..job.cases {
        let case = &plan.cases[job.first_case + c];
        match (job.source, case.load) {
            (Source::Workspace(w), Some(l)) => {
                let kind = &workload.workspaces[w].loads[l].kind;
                if !matches!(kind, LoadKind::WorstAcceleration { .. }) {
                    cases.push((c, case.id, Some(load_motion(kind))));
                }
            }
            _ => cases.push((c, case.id, None)),
        }
    }
    let rows = if job.cases == 1 && cases.len() == 1 {
        ChunkRows::OnePerSample(result.states.len())
    } else {
        ChunkRows::Listed(
            (0..result.states.len())
                .flat_map(|s| {
                    cases
                        .iter()
                        .enumerate()
                        .map(move |(k, &(c, _, _))| (s, k, s * job.cases + c))
                })
                .collect(),
        )
    };
    let n = rows.len();
    let status: Vec<Status> = rows.map(|r| result.status[r.2]);
    let mut columns: Vec<ArrayRef> = Vec::with_capacity(schema.fields().len());
    columns.push(Arc::new(UInt32Array::from(rows.map(|r| cases[r.1].1))));
    columns.push(nullable(rows.map(|r| result.time[r.0])));
    for j in 0..18 {
        let values = rows.map(|r| match cases[r.1].2 {
            Some(motion) if j >= 6 => motion[j - 6],
            _ => result.states[r.0][j],
        });
        columns.push(Arc::new(Float64Array::from(values)));
    }
    let actuators = workload.robot.legs.len();
    for i in 0..actuators {
        columns.push(joint_positions(
            rows.map(|r| result.demand[r.2][i].q),
            &status,
        ));
    }
    let ok_only = |value: Vec<Real>| {
        let valid = validity(n, |r| status[r] == Status::Ok && !value[r].is_nan());
        column_with_validity(value, valid)
    };
    for i in 0..actuators {
        columns.push(ok_only(rows.map(|r| result.demand[r.2][i].qd)));
    }
    for i in 0..actuators {
        columns.push(ok_only(rows.map(|r| result.demand[r.2][i].tau_lo)));
    }
    columns.push(status_column(&status));
    Ok(RecordBatch::try_new(Arc::clone(schema), columns)?)
}

/// A chunk's rows of `samples.parquet`, each as its sample, its case among
/// those with rows, and its results' index.
enum ChunkRows {
    /// A job of one case: row, sample and index alike (the common sweep
    /// and every trajectory), without a list to read.
    OnePerSample(usize),
    Listed(Vec<(usize, usize, usize)>),
}

impl ChunkRows {
    fn len(&self) -> usize {
        match self {
            Self::OnePerSample(n) => *n,
            Self::Listed(rows) => rows.len(),
        }
    }

    /// A column's values, row by row.
    fn map<T>(&self, value: impl Fn((usize, usize, usize)) -> T) -> Vec<T> {
        match self {
            Self::OnePerSample(n) => (0..*n).map(|s| value((s, 0, s))).collect(),
            Self::Listed(rows) => rows.iter().map(|&r| value(r)).collect(),
        }
    }
}

/// The columns of `workspace.parquet`: the union of every sweep's load
/// case names, in order of first appearance.
pub struct WorkspaceColumns {
    loads: Vec<String>,
    schema: SchemaRef,
}

impl WorkspaceColumns {
    /// For a workload's sweeps.
    pub fn new(workload: &Workload) -> Self {
        let mut loads: Vec<String> = Vec::new();
        for w in &workload.workspaces {
            for l in &w.loads {
                if !loads.contains(&l.name) {
                    loads.push(l.name.clone());
                }
            }
        }
        let unit = effort_unit(&workload.robot, Actuator::effort_unit);
        let mut fields = vec![
            field_with_unit("payload", DataType::Utf8, false, ""),
            field_with_unit("workspace", DataType::Utf8, false, ""),
            field_with_unit("pose_index", DataType::UInt64, false, ""),
        ];
        for (name, unit) in State::COLUMNS[..6].iter().zip(&State::UNITS[..6]) {
            fields.push(field_with_unit(name, DataType::Float64, false, unit));
        }
        fields.push(field_with_unit("status", DataType::Utf8, false, ""));
        fields.push(field_with_unit("condition", DataType::Float64, true, ""));
        for l in &loads {
            fields.push(field_with_unit(
                &format!("{l}_max_abs_tau"),
                DataType::Float64,
                true,
                &unit,
            ));
            fields.push(field_with_unit(
                &format!("{l}_actuator"),
                DataType::UInt8,
                true,
                "",
            ));
            fields.push(field_with_unit(
                &format!("{l}_status"),
                DataType::Utf8,
                true,
                "",
            ));
        }
        Self {
            loads,
            schema: Arc::new(Schema::new(fields)),
        }
    }

    /// The schema.
    pub fn schema(&self) -> SchemaRef {
        Arc::clone(&self.schema)
    }

    /// One row per grid pose of a workspace chunk.
    pub fn batch(
        &self,
        workload: &Workload,
        plan: &Plan,
        result: &ChunkResult,
    ) -> Result<RecordBatch, OutputError> {
        let job = &plan.jobs[result.chunk.job];
        let Source::Workspace(w) = job.source else {
            return Ok(RecordBatch::new_empty(self.schema()));
        };
        let sweep = &workload.workspaces[w];
        let n = result.states.len();
        let payload = &workload.payloads[job.payload].name;
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(StringArray::from_iter_values(std::iter::repeat_n(
                payload, n,
            ))),
            Arc::new(StringArray::from_iter_values(std::iter::repeat_n(
                &sweep.name,
                n,
            ))),
            Arc::new(UInt64Array::from_iter_values(
                (0..n as u64).map(|s| result.chunk.start + s),
            )),
        ];
        for k in 0..6 {
            columns.push(Arc::new(Float64Array::from_iter_values(
                result.states.iter().map(|s| s[k]),
            )));
        }
        let geometry: Vec<Status> = (0..n)
            .map(|s| {
                if result.condition[s].is_nan() {
                    result.status[s * job.cases]
                } else {
                    Status::Ok
                }
            })
            .collect();
        columns.push(status_column(&geometry));
        columns.push(nullable_column(&result.condition));
        for name in &self.loads {
            let l = sweep.loads.iter().position(|x| &x.name == name);
            let mut peak = Vec::with_capacity(n);
            let mut which = Vec::with_capacity(n);
            let mut status = Vec::with_capacity(n);
            for s in 0..n {
                let Some(l) = l else {
                    peak.push(Real::NAN);
                    which.push(None);
                    status.push(None);
                    continue;
                };
                let k = s * job.cases + l;
                status.push(Some(result.status[k].as_str()));
                if result.status[k] == Status::Ok {
                    let (i, d) = most_loaded(&result.demand[k]);
                    peak.push(d);
                    which.push(Some(i as u8 + 1));
                } else {
                    peak.push(Real::NAN);
                    which.push(None);
                }
            }
            columns.push(nullable(peak));
            columns.push(Arc::new(UInt8Array::from(which)));
            columns.push(Arc::new(StringArray::from(status)));
        }
        Ok(RecordBatch::try_new(self.schema(), columns)?)
    }
}

/// `envelopes.parquet`: one row per case and actuator.
pub fn envelope_table(
    workload: &Workload,
    plan: &Plan,
    envelopes: &[CaseEnvelope],
) -> Result<RecordBatch, OutputError> {
    let robot = &workload.robot;
    let tau_unit = effort_unit(robot, Actuator::effort_unit);
    let q_unit = effort_unit(robot, Actuator::position_unit);
    let qd_unit = effort_unit(robot, Actuator::speed_unit);
    // N times m/s and N m times rad/s are both watts.
    let power_unit = "W";
    struct Row<'a> {
        case: &'a crate::plan::Case,
        env: &'a CaseEnvelope,
        i: usize,
    }
    let rows: Vec<Row> = plan
        .cases
        .iter()
        .zip(envelopes)
        .flat_map(|(case, env)| (0..robot.legs.len()).map(move |i| Row { case, env, i }))
        .collect();
    let mut fields = Vec::new();
    let mut columns: Vec<ArrayRef> = Vec::new();
    let mut push = |name: &str, dt: DataType, nullable: bool, unit: &str, a: ArrayRef| {
        fields.push(field_with_unit(name, dt, nullable, unit));
        columns.push(a);
    };
    push(
        "case_id",
        DataType::UInt32,
        false,
        "",
        Arc::new(rows.iter().map(|r| r.case.id).collect::<UInt32Array>()),
    );
    push(
        "payload",
        DataType::Utf8,
        false,
        "",
        Arc::new(StringArray::from_iter_values(
            rows.iter()
                .map(|r| workload.payloads[r.case.payload].name.clone()),
        )),
    );
    push(
        "payload_mass",
        DataType::Float64,
        false,
        "kg",
        Arc::new(Float64Array::from_iter_values(
            rows.iter()
                .map(|r| workload.payloads[r.case.payload].mass()),
        )),
    );
    let (kind, source): (Vec<&str>, Vec<&str>) = rows
        .iter()
        .map(|r| match r.case.source {
            Source::Trajectory(t) => ("trajectory", workload.trajectories[t].name.as_str()),
            Source::Workspace(w) => ("workspace", workload.workspaces[w].name.as_str()),
        })
        .unzip();
    push(
        "source_kind",
        DataType::Utf8,
        false,
        "",
        Arc::new(StringArray::from(kind)),
    );
    push(
        "source",
        DataType::Utf8,
        false,
        "",
        Arc::new(StringArray::from(source)),
    );
    let load: Vec<Option<&str>> = rows
        .iter()
        .map(|r| match (r.case.source, r.case.load) {
            (Source::Workspace(w), Some(l)) => Some(workload.workspaces[w].loads[l].name.as_str()),
            _ => None,
        })
        .collect();
    push(
        "load",
        DataType::Utf8,
        true,
        "",
        Arc::new(StringArray::from(load)),
    );
    push(
        "actuator",
        DataType::UInt8,
        false,
        "",
        Arc::new(rows.iter().map(|r| r.i as u8 + 1).collect::<UInt8Array>()),
    );
    push(
        "unit",
        DataType::Utf8,
        false,
        "",
        Arc::new(StringArray::from_iter_values(
            rows.iter()
                .map(|r| robot.legs[r.i].kind.actuator().effort_unit()),
        )),
    );
    push(
        "samples",
        DataType::UInt64,
        false,
        "",
        Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| r.env.samples()),
        )),
    );
    for (k, status) in Status::ALL.iter().enumerate() {
        push(
            &format!("n_{status}"),
            DataType::UInt64,
            false,
            "",
            Arc::new(UInt64Array::from_iter_values(
                rows.iter().map(|r| r.env.counts[k]),
            )),
        );
    }
    let a = |r: &Row, f: fn(&crate::envelope::ActuatorEnvelope) -> Real| {
        finite_or_nan(f(&r.env.actuators[r.i]))
    };
    let stat =
        |f: fn(&crate::envelope::ActuatorEnvelope) -> Real| floats(rows.iter().map(|r| a(r, f)));
    push(
        "min_tau",
        DataType::Float64,
        true,
        &tau_unit,
        stat(|e| e.min_tau),
    );
    push(
        "max_tau",
        DataType::Float64,
        true,
        &tau_unit,
        stat(|e| e.max_tau),
    );
    push(
        "peak_abs_tau",
        DataType::Float64,
        true,
        &tau_unit,
        stat(|e| e.peak_abs_tau),
    );
    push(
        "peak_t",
        DataType::Float64,
        true,
        "s",
        stat(|e| e.peak_place.t),
    );
    for (k, (name, unit)) in State::COLUMNS[..6]
        .iter()
        .zip(&State::UNITS[..6])
        .enumerate()
    {
        push(
            &format!("peak_{name}"),
            DataType::Float64,
            true,
            unit,
            floats(rows.iter().map(|r| r.env.actuators[r.i].peak_place.pose[k])),
        );
    }
    push(
        "rms_tau",
        DataType::Float64,
        true,
        &tau_unit,
        floats(rows.iter().map(|r| r.env.rms(r.i))),
    );
    push(
        "peak_abs_qd",
        DataType::Float64,
        true,
        &qd_unit,
        stat(|e| e.peak_abs_qd),
    );
    push(
        "peak_power",
        DataType::Float64,
        true,
        power_unit,
        stat(|e| e.peak_power),
    );
    push("q_min", DataType::Float64, true, &q_unit, stat(|e| e.q_min));
    push("q_max", DataType::Float64, true, &q_unit, stat(|e| e.q_max));
    let leg = |r: &Row| &robot.legs[r.i];
    push(
        "force_limit",
        DataType::Float64,
        true,
        &tau_unit,
        floats(rows.iter().map(|r| leg(r).force_limit.unwrap_or(Real::NAN))),
    );
    push(
        "force_margin",
        DataType::Float64,
        true,
        &tau_unit,
        floats(rows.iter().map(|r| {
            leg(r).force_limit.map_or(Real::NAN, |f| {
                finite_or_nan(f - r.env.actuators[r.i].peak_abs_tau)
            })
        })),
    );
    push(
        "stroke_min",
        DataType::Float64,
        true,
        &q_unit,
        floats(
            rows.iter()
                .map(|r| leg(r).stroke.map_or(Real::NAN, |s| s[0])),
        ),
    );
    push(
        "stroke_max",
        DataType::Float64,
        true,
        &q_unit,
        floats(
            rows.iter()
                .map(|r| leg(r).stroke.map_or(Real::NAN, |s| s[1])),
        ),
    );
    push(
        "stroke_margin",
        DataType::Float64,
        true,
        &q_unit,
        floats(rows.iter().map(|r| {
            let e = &r.env.actuators[r.i];
            leg(r).stroke.map_or(Real::NAN, |[lo, hi]| {
                finite_or_nan((e.q_min - lo).min(hi - e.q_max))
            })
        })),
    );
    Ok(RecordBatch::try_new(
        Arc::new(Schema::new(fields)),
        columns,
    )?)
}
