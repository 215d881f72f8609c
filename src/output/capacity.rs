//! Capacity columns: what `pardyn capacity` appends to each state row and
//! what `capacity.parquet` holds per grid pose. Values are null where the
//! capacity is infeasible, unbounded or not computed; a status column per
//! quantity says which.

use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array, StringArray, UInt64Array, UInt8Array};
use arrow::datatypes::{DataType, Field, Schema, SchemaRef};

use arrow::record_batch::RecordBatch;

use super::tables::{append_columns, nullable_column, status_column, OutputError};
use crate::dynamics::capacity::{BallCapacity, Capacity, CapacitySample};
use crate::io::field_with_unit;
use crate::math::Real;
use crate::plan::{Chunk, Plan, Source};
use crate::state::{State, Status};
use crate::workload::Workload;

/// The capacity columns of `samples`, in output order, with their fields.
pub fn capacity_columns(samples: &[CapacitySample]) -> Vec<(Field, ArrayRef)> {
    let mut out = Vec::new();
    let ok = |s: &CapacitySample| s.status == Status::Ok;
    let mut scalar =
        |prefix: &str, actuator: &str, unit: &str, get: fn(&CapacitySample) -> Capacity| {
            push_capacity(&mut out, samples, prefix, actuator, unit, get);
        };
    scalar("payload_capacity", "payload_limiting_actuator", "kg", |s| {
        s.payload
    });
    scalar("accel_scale_capacity", "accel_limiting_actuator", "", |s| {
        s.accel_scale
    });
    for (name, unit, get) in [
        (
            "worst_dir_linear",
            "m/s^2",
            (|s: &CapacitySample| s.linear) as fn(&CapacitySample) -> BallCapacity,
        ),
        ("worst_dir_angular", "rad/s^2", |s: &CapacitySample| {
            s.angular
        }),
    ] {
        let values: Vec<Real> = samples
            .iter()
            .map(|s| {
                get(s)
                    .capacity
                    .value()
                    .filter(|_| ok(s))
                    .unwrap_or(Real::NAN)
            })
            .collect();
        out.push((
            field_with_unit(&format!("{name}_accel"), DataType::Float64, true, unit),
            nullable_column(&values),
        ));
        out.push((
            field_with_unit(&format!("{name}_actuator"), DataType::UInt8, true, ""),
            actuator_column(samples, |s| get(s).capacity),
        ));
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let values: Vec<Real> = samples
                .iter()
                .map(|s| {
                    get(s)
                        .direction
                        .filter(|_| ok(s))
                        .map_or(Real::NAN, |d| d[k])
                })
                .collect();
            out.push((
                field_with_unit(&format!("{name}_{axis}"), DataType::Float64, true, ""),
                nullable_column(&values),
            ));
        }
        out.push((
            field_with_unit(&format!("{name}_status"), DataType::Utf8, true, ""),
            status_of(samples, |s| get(s).capacity),
        ));
    }
    out
}

fn push_capacity(
    out: &mut Vec<(Field, ArrayRef)>,
    samples: &[CapacitySample],
    name: &str,
    actuator: &str,
    unit: &str,
    get: fn(&CapacitySample) -> Capacity,
) {
    let values: Vec<Real> = samples
        .iter()
        .map(|s| {
            get(s)
                .value()
                .filter(|_| s.status == Status::Ok)
                .unwrap_or(Real::NAN)
        })
        .collect();
    out.push((
        field_with_unit(name, DataType::Float64, true, unit),
        nullable_column(&values),
    ));
    out.push((
        field_with_unit(actuator, DataType::UInt8, true, ""),
        actuator_column(samples, get),
    ));
    let status = name.replace("_capacity", "_status");
    out.push((
        field_with_unit(&status, DataType::Utf8, true, ""),
        status_of(samples, get),
    ));
}

/// Actuator numbers from 1, as in `tau_1`; null where there is none.
fn actuator_column(
    samples: &[CapacitySample],
    get: impl Fn(&CapacitySample) -> Capacity,
) -> ArrayRef {
    Arc::new(UInt8Array::from(
        samples
            .iter()
            .map(|s| {
                get(s)
                    .actuator()
                    .filter(|_| s.status == Status::Ok)
                    .map(|i| i as u8 + 1)
            })
            .collect::<Vec<_>>(),
    ))
}

/// `ok`, `infeasible`, `unbounded` or `no_payload`; null where the state
/// itself was not computed (its `status` says why).
fn status_of(samples: &[CapacitySample], get: impl Fn(&CapacitySample) -> Capacity) -> ArrayRef {
    Arc::new(StringArray::from(
        samples
            .iter()
            .map(|s| (s.status == Status::Ok).then(|| get(s).as_str()))
            .collect::<Vec<_>>(),
    ))
}

/// The input rows followed by the capacity columns and `status` (of the
/// state: `ok` or why it could not be computed).
pub fn capacity_table(
    input: &RecordBatch,
    samples: &[CapacitySample],
) -> Result<RecordBatch, OutputError> {
    let mut extra = capacity_columns(samples);
    let status: Vec<Status> = samples.iter().map(|s| s.status).collect();
    extra.push((
        field_with_unit("status", DataType::Utf8, false, ""),
        status_column(&status),
    ));
    append_columns(input, extra)
}

/// Schema of `capacity.parquet`: one row per payload, grid pose and
/// `capacity` load case.
pub fn capacity_map_schema() -> SchemaRef {
    let mut fields = vec![
        field_with_unit("payload", DataType::Utf8, false, ""),
        field_with_unit("workspace", DataType::Utf8, false, ""),
        field_with_unit("load", DataType::Utf8, false, ""),
        field_with_unit("pose_index", DataType::UInt64, false, ""),
    ];
    for (name, unit) in State::COLUMNS[..6].iter().zip(&State::UNITS[..6]) {
        fields.push(field_with_unit(name, DataType::Float64, false, unit));
    }
    fields.extend(capacity_columns(&[]).into_iter().map(|(f, _)| f));
    fields.push(field_with_unit("status", DataType::Utf8, false, ""));
    Arc::new(Schema::new(fields))
}

/// The rows of `capacity.parquet` for one workspace chunk, from the
/// capacities [`crate::exec::capacity::sweep_capacity`] gave (pose-major).
pub fn capacity_map_batch(
    workload: &Workload,
    plan: &Plan,
    chunk: Chunk,
    samples: &[CapacitySample],
) -> Result<RecordBatch, OutputError> {
    let job = &plan.jobs[chunk.job];
    let Source::Workspace(w) = job.source else {
        return Ok(RecordBatch::new_empty(capacity_map_schema()));
    };
    let sweep = &workload.workspaces[w];
    let loads: Vec<&str> = crate::exec::capacity::capacity_loads(sweep)
        .map(|(_, l)| l.name.as_str())
        .collect();
    let n = chunk.len * loads.len();
    let payload = &workload.payloads[job.payload].name;
    let mut poses: Vec<[Real; 6]> = Vec::with_capacity(n);
    let mut index = Vec::with_capacity(n);
    let mut cursor = sweep.cursor(chunk.start);
    for s in 0..chunk.len as u64 {
        for _ in &loads {
            poses.push(*cursor.pose());
            index.push(chunk.start + s);
        }
        cursor.advance();
    }
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(std::iter::repeat_n(
            payload, n,
        ))),
        Arc::new(StringArray::from_iter_values(std::iter::repeat_n(
            &sweep.name,
            n,
        ))),
        Arc::new(StringArray::from_iter_values(
            (0..n).map(|k| loads[k % loads.len()]),
        )),
        Arc::new(UInt64Array::from(index)),
    ];
    for k in 0..6 {
        columns.push(Arc::new(Float64Array::from_iter_values(
            poses.iter().map(|p| p[k]),
        )));
    }
    columns.extend(capacity_columns(samples).into_iter().map(|(_, c)| c));
    let status: Vec<Status> = samples.iter().map(|s| s.status).collect();
    columns.push(status_column(&status));
    Ok(RecordBatch::try_new(capacity_map_schema(), columns)?)
}
