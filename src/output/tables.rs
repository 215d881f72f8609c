//! Per-sample result tables: the contract's output columns,
//! each with its unit in field metadata, beside the input's own columns.

use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array, StringArray};
use arrow::buffer::{BooleanBuffer, NullBuffer};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::error::ArrowError;
use arrow::record_batch::RecordBatch;
use rayon::prelude::*;

use crate::exec::{DirectColumns, InverseColumns};
use crate::io::{field_with_unit, Provenance};
use crate::math::{Real, LEGS};
use crate::model::{Actuator, Robot};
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

/// Which of `n` rows hold a value (`valid`), as an Arrow validity: `None`
/// when every row does, as Arrow's builders leave it.
pub(super) fn validity(n: usize, valid: impl FnMut(usize) -> bool) -> Option<NullBuffer> {
    Some(NullBuffer::new(BooleanBuffer::collect_bool(n, valid))).filter(|v| v.null_count() > 0)
}

/// `values` as a float column with `validity`, the slots of its nulls
/// zeroed (as Arrow's builders leave them). Built from a bitmap rather
/// than from `Option`s: this runs for every output column of every piece.
pub(super) fn column_with_validity(
    mut values: Vec<Real>,
    validity: Option<NullBuffer>,
) -> ArrayRef {
    if let Some(v) = &validity {
        for (r, x) in values.iter_mut().enumerate() {
            if v.is_null(r) {
                *x = 0.0;
            }
        }
    }
    Arc::new(Float64Array::new(values.into(), validity))
}

/// A float column where NaN means "not computed" and becomes null.
pub fn nullable_column(values: &[Real]) -> ArrayRef {
    nullable(values.to_vec())
}

/// [`nullable_column`] of values already in a vector of their own.
pub(super) fn nullable(values: Vec<Real>) -> ArrayRef {
    let valid = validity(values.len(), |r| !values[r].is_nan());
    column_with_validity(values, valid)
}

/// The validity of the columns whose values exist only where the status
/// is ok (`qd_i`, `tau_i`, accelerations), shared by all of them.
fn ok_rows(status: &[Status]) -> Option<NullBuffer> {
    validity(status.len(), |r| status[r] == Status::Ok)
}

/// A float column whose values exist only where the status is ok; `ok` is
/// [`ok_rows`] of `status`, shared by a table's columns.
fn ok_only_column(values: &[Real], status: &[Status], ok: &Option<NullBuffer>) -> ArrayRef {
    if values.len() == status.len() {
        column_with_validity(values.to_vec(), ok.clone())
    } else {
        let n = values.len().min(status.len());
        column_with_validity(values[..n].to_vec(), ok_rows(&status[..n]))
    }
}

/// The `q_i` column: null where the status has no joint positions
/// ([`Status::has_joint_positions`]) or the value is not finite.
pub fn joint_position_column(values: &[Real], status: &[Status]) -> ArrayRef {
    joint_positions(values[..values.len().min(status.len())].to_vec(), status)
}

/// [`joint_position_column`] of values already in a vector of their own,
/// no longer than `status`.
pub(super) fn joint_positions(values: Vec<Real>, status: &[Status]) -> ArrayRef {
    let valid = validity(values.len(), |r| {
        status[r].has_joint_positions() && values[r].is_finite()
    });
    column_with_validity(values, valid)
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
/// The columns are built in parallel on rayon's current pool.
pub fn inverse_table(
    robot: &Robot,
    input: &RecordBatch,
    results: &InverseColumns,
) -> Result<RecordBatch, OutputError> {
    let status = &results.status;
    let ok = ok_rows(status);
    let legs = robot.legs.len();
    let names = [per_leg("q"), per_leg("qd"), per_leg("tau")];
    let mut fields = Vec::with_capacity(3 * legs + 1);
    for (k, unit) in [
        Actuator::position_unit as fn(Actuator) -> &'static str,
        Actuator::speed_unit,
        Actuator::effort_unit,
    ]
    .into_iter()
    .enumerate()
    {
        for (i, leg) in robot.legs.iter().enumerate() {
            let unit = unit(leg.kind.actuator());
            fields.push(field_with_unit(&names[k][i], DataType::Float64, true, unit));
        }
    }
    fields.push(field_with_unit("status", DataType::Utf8, false, ""));
    let columns: Vec<ArrayRef> = (0..fields.len())
        .into_par_iter()
        .map(|c| match (c / legs, c % legs) {
            (0, i) => joint_position_column(&results.q[i], status),
            (1, i) => ok_only_column(&results.qd[i], status, &ok),
            (2, i) => ok_only_column(&results.tau[i], status, &ok),
            _ => status_column(status),
        })
        .collect();
    append_columns(input, fields.into_iter().zip(columns).collect())
}

/// The input rows (less any acceleration columns, which are the output)
/// followed by `ax .. dwz` and `status`, the columns built in parallel on
/// rayon's current pool.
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
    let status = &results.status;
    let ok = ok_rows(status);
    let mut fields: Vec<Field> = outputs
        .iter()
        .enumerate()
        .map(|(k, name)| field_with_unit(name, DataType::Float64, true, State::UNITS[12 + k]))
        .collect();
    fields.push(field_with_unit("status", DataType::Utf8, false, ""));
    let columns: Vec<ArrayRef> = (0..fields.len())
        .into_par_iter()
        .map(|k| match results.acceleration.get(k) {
            Some(values) => ok_only_column(values, status, &ok),
            None => status_column(status),
        })
        .collect();
    append_columns(&input, fields.into_iter().zip(columns).collect())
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

#[cfg(test)]
mod tests {
    use super::*;
    use arrow::array::Array;

    const STATUS: [Status; 6] = [
        Status::Ok,
        Status::NonFinite,
        Status::Ok,
        Status::Unreachable,
        Status::OutOfStroke,
        Status::Ok,
    ];
    const VALUES: [Real; 6] = [1.5, Real::NAN, -0.0, 7.0, 2.0, Real::INFINITY];

    fn from_options(values: impl Iterator<Item = Option<Real>>) -> ArrayRef {
        Arc::new(values.collect::<Float64Array>())
    }

    /// The columns built from bitmaps equal Arrow's own from `Option`s,
    /// down to the zeros in null slots and no validity when nothing is null.
    #[test]
    fn columns_from_bitmaps_equal_columns_from_options() {
        let q = joint_position_column(&VALUES, &STATUS);
        let expected = from_options(
            VALUES
                .iter()
                .zip(&STATUS)
                .map(|(x, s)| (s.has_joint_positions() && x.is_finite()).then_some(*x)),
        );
        assert_eq!(q.to_data(), expected.to_data());
        assert_eq!(q.null_count(), 3);

        let ok = ok_only_column(&VALUES, &STATUS, &ok_rows(&STATUS));
        let expected = from_options(
            VALUES
                .iter()
                .zip(&STATUS)
                .map(|(x, s)| (*s == Status::Ok).then_some(*x)),
        );
        assert_eq!(ok.to_data(), expected.to_data());
        assert_eq!(ok.null_count(), 3);

        let nullable = nullable_column(&VALUES);
        let expected = from_options(VALUES.iter().map(|x| (!x.is_nan()).then_some(*x)));
        assert_eq!(nullable.to_data(), expected.to_data());
        let raw = nullable.as_any().downcast_ref::<Float64Array>().unwrap();
        assert_eq!(raw.values()[1].to_bits(), 0, "a null slot holds 0");

        let all = nullable_column(&[1.0, 2.0]);
        assert!(all.nulls().is_none());
    }

    /// A status column shorter than the values cuts the column to it.
    #[test]
    fn columns_are_as_long_as_the_statuses() {
        assert_eq!(joint_position_column(&VALUES, &STATUS[..4]).len(), 4);
        assert_eq!(
            ok_only_column(&VALUES, &STATUS[..4], &ok_rows(&STATUS[..4])).len(),
            4
        );
    }
}
