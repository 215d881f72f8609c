//! Per-sample result tables: the contract's output columns,
//! each with its unit in field metadata, beside the input's own columns.

use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array, StringArray};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::error::ArrowError;
use arrow::record_batch::RecordBatch;

use crate::exec::{DirectColumns, InverseColumns};
use crate::io::{field_with_unit, Provenance};
use crate::math::{Real, LEGS};
use crate::model::Robot;
use crate::state::{State, Status};

/// Why a result table could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// An input column has the name of an output column.
    #[error("the input has a column `{0}`, which is also an output column; rename it")]
    ColumnClash(String),
    /// Arrow refused the columns (lengths or types).
    #[error("cannot build the output table")]
    Arrow(#[from] ArrowError),
}

/// `name_1 .. name_6`.
pub fn per_leg(name: &str) -> [String; LEGS] {
    std::array::from_fn(|i| format!("{name}_{}", i + 1))
}

/// A float column where NaN means "not computed" and becomes null.
pub fn nullable_column(values: &[Real]) -> ArrayRef {
    Arc::new(
        values
            .iter()
            .map(|x| (!x.is_nan()).then_some(*x))
            .collect::<Float64Array>(),
    )
}

/// A float column whose values exist only where the status is ok.
fn ok_only_column(values: &[Real], status: &[Status]) -> ArrayRef {
    Arc::new(
        values
            .iter()
            .zip(status)
            .map(|(x, s)| (*s == Status::Ok).then_some(*x))
            .collect::<Float64Array>(),
    )
}

/// The `q_i` column: null where the status has no joint positions
/// ([`Status::has_joint_positions`]) or the value is not finite.
pub fn joint_position_column(values: &[Real], status: &[Status]) -> ArrayRef {
    Arc::new(
        values
            .iter()
            .zip(status)
            .map(|(x, s)| (s.has_joint_positions() && x.is_finite()).then_some(*x))
            .collect::<Float64Array>(),
    )
}

/// The status column.
pub fn status_column(status: &[Status]) -> ArrayRef {
    Arc::new(
        status
            .iter()
            .map(|s| Some(s.as_str()))
            .collect::<StringArray>(),
    )
}

/// The input's columns, with `extra` appended; fails if a name repeats.
pub(super) fn append_columns(
    input: &RecordBatch,
    extra: Vec<(Field, ArrayRef)>,
) -> Result<RecordBatch, OutputError> {
    let schema = input.schema();
    let mut fields: Vec<Field> = schema.fields().iter().map(|f| f.as_ref().clone()).collect();
    let mut columns: Vec<ArrayRef> = input.columns().to_vec();
    for (field, column) in extra {
        if fields.iter().any(|f| f.name() == field.name()) {
            return Err(OutputError::ColumnClash(field.name().clone()));
        }
        fields.push(field);
        columns.push(column);
    }
    Ok(RecordBatch::try_new(
        Arc::new(Schema::new(fields)),
        columns,
    )?)
}

/// The input rows followed by `q_i`, `qd_i`, `tau_i` and `status`.
pub fn inverse_table(
    robot: &Robot,
    input: &RecordBatch,
    results: &InverseColumns,
) -> Result<RecordBatch, OutputError> {
    let mut extra = Vec::new();
    let names = [per_leg("q"), per_leg("qd"), per_leg("tau")];
    for (i, leg) in robot.legs.iter().enumerate() {
        let a = leg.kind.actuator();
        extra.push((
            field_with_unit(&names[0][i], DataType::Float64, true, a.position_unit()),
            joint_position_column(&results.q[i], &results.status),
        ));
    }
    for (i, leg) in robot.legs.iter().enumerate() {
        let a = leg.kind.actuator();
        extra.push((
            field_with_unit(&names[1][i], DataType::Float64, true, a.speed_unit()),
            ok_only_column(&results.qd[i], &results.status),
        ));
    }
    for (i, leg) in robot.legs.iter().enumerate() {
        let a = leg.kind.actuator();
        extra.push((
            field_with_unit(&names[2][i], DataType::Float64, true, a.effort_unit()),
            ok_only_column(&results.tau[i], &results.status),
        ));
    }
    extra.push((
        field_with_unit("status", DataType::Utf8, false, ""),
        status_column(&results.status),
    ));
    append_columns(input, extra)
}

/// The input rows (less any acceleration columns, which are the output)
/// followed by `ax .. dwz` and `status`.
pub fn direct_table(
    input: &RecordBatch,
    results: &DirectColumns,
) -> Result<RecordBatch, OutputError> {
    let outputs = &State::COLUMNS[12..];
    let keep: Vec<usize> = input
        .schema()
        .fields()
        .iter()
        .enumerate()
        .filter(|(_, f)| !outputs.contains(&f.name().as_str()))
        .map(|(k, _)| k)
        .collect();
    let input = input.project(&keep)?;
    let mut extra = Vec::new();
    for (k, name) in outputs.iter().enumerate() {
        extra.push((
            field_with_unit(name, DataType::Float64, true, State::UNITS[12 + k]),
            ok_only_column(&results.acceleration[k], &results.status),
        ));
    }
    extra.push((
        field_with_unit("status", DataType::Utf8, false, ""),
        status_column(&results.status),
    ));
    append_columns(&input, extra)
}

/// Provenance every output carries: pardyn's version and the robot (name,
/// file, content hash and the file's full text).
pub fn robot_provenance(robot: &Robot, robot_file: &str, robot_text: &str) -> Provenance {
    Provenance::new()
        .with("pardyn.version", env!("CARGO_PKG_VERSION"))
        .with("pardyn.robot", robot.name.clone())
        .with("pardyn.robot_file", robot_file)
        .with(
            "pardyn.robot_sha256",
            crate::io::sha256_hex(robot_text.as_bytes()),
        )
        .with("pardyn.robot_toml", robot_text)
}
