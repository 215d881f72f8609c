//! `drives.parquet`: per actuator, the drive chosen from a catalogue (or
//! why none fits), what it had to cover and the binding criterion.

use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array, StringArray, UInt8Array};
use arrow::datatypes::{DataType, Schema};
use arrow::record_batch::RecordBatch;

use super::tables::{nullable_column, OutputError};
use crate::drives::{Catalogue, Choice, Criterion, Drive, DriveChoice, Requirement};
use crate::io::{field_with_unit, sha256_hex, Provenance};
use crate::math::{Real, LEGS};
use crate::model::{Actuator, Robot};

/// Adds the catalogue and the margin to a run's provenance.
pub fn drives_provenance(
    mut p: Provenance,
    catalogue: &Catalogue,
    margin: Real,
    choice: DriveChoice,
) -> Provenance {
    p.push(
        "pardyn.drive_catalogue",
        catalogue.path.display().to_string(),
    );
    p.push(
        "pardyn.drive_catalogue_sha256",
        sha256_hex(catalogue.text.as_bytes()),
    );
    p.push("pardyn.drive_margin", margin.to_string());
    p.push("pardyn.drive_choice", choice.as_str());
    p
}

/// One row per actuator.
pub fn drives_table(
    robot: &Robot,
    catalogue: &Catalogue,
    margin: Real,
    needs: &[Option<Requirement>; LEGS],
    choices: &[Choice; LEGS],
) -> Result<RecordBatch, OutputError> {
    let n = robot.legs.len();
    let unit = |i: usize| robot.legs[i].kind.actuator();
    let chosen = |i: usize| match &choices[i] {
        Choice::Fits { drive, .. } => Some(&catalogue.drives[*drive]),
        Choice::NoFit(_) => None,
    };
    let need = |c: Criterion| -> Vec<Real> {
        (0..n)
            .map(|i| needs[i].and_then(|n| n.get(c)).unwrap_or(Real::NAN))
            .collect()
    };
    let rating = |f: fn(&Drive) -> Real| -> Vec<Real> {
        (0..n).map(|i| chosen(i).map_or(Real::NAN, f)).collect()
    };
    let mut fields = Vec::new();
    let mut columns: Vec<ArrayRef> = Vec::new();
    let mut push = |name: &str, dt: DataType, nullable: bool, unit: String, a: ArrayRef| {
        fields.push(field_with_unit(name, dt, nullable, &unit));
        columns.push(a);
    };
    let per = |f: &dyn Fn(usize) -> String| -> Vec<String> { (0..n).map(f).collect() };
    push(
        "actuator",
        DataType::UInt8,
        false,
        String::new(),
        Arc::new(UInt8Array::from_iter_values(1..=n as u8)),
    );
    push(
        "unit",
        DataType::Utf8,
        false,
        String::new(),
        Arc::new(StringArray::from(per(&|i| {
            unit(i).effort_unit().to_string()
        }))),
    );
    push(
        "status",
        DataType::Utf8,
        false,
        String::new(),
        Arc::new(StringArray::from(per(&|i| {
            match choices[i] {
                Choice::Fits { .. } => "ok",
                Choice::NoFit(_) => "no_fit",
            }
            .to_string()
        }))),
    );
    push(
        "drive",
        DataType::Utf8,
        true,
        String::new(),
        Arc::new(StringArray::from(
            (0..n)
                .map(|i| chosen(i).map(|d| d.name.clone()))
                .collect::<Vec<_>>(),
        )),
    );
    let (binding, utilisation): (Vec<Option<&str>>, Vec<Real>) = choices
        .iter()
        .map(|c| match c {
            Choice::Fits {
                binding,
                utilisation,
                ..
            } => (Some(binding.as_str()), *utilisation),
            Choice::NoFit(_) => (None, Real::NAN),
        })
        .unzip();
    push(
        "binding",
        DataType::Utf8,
        true,
        String::new(),
        Arc::new(StringArray::from(binding)),
    );
    push(
        "utilisation",
        DataType::Float64,
        true,
        String::new(),
        nullable_column(&utilisation),
    );
    push(
        "reason",
        DataType::Utf8,
        true,
        String::new(),
        Arc::new(StringArray::from(
            choices
                .iter()
                .map(|c| match c {
                    Choice::NoFit(why) => Some(why.clone()),
                    Choice::Fits { .. } => None,
                })
                .collect::<Vec<_>>(),
        )),
    );
    push(
        "margin",
        DataType::Float64,
        false,
        String::new(),
        Arc::new(Float64Array::from(vec![margin; n])),
    );
    let effort = shared_unit(robot, Actuator::effort_unit);
    let speed = shared_unit(robot, Actuator::speed_unit);
    let position = shared_unit(robot, Actuator::position_unit);
    for (name, c, u) in [
        ("need_peak_abs_tau", Criterion::Peak, &effort),
        ("need_rms_tau", Criterion::Rms, &effort),
        ("need_peak_abs_qd", Criterion::Speed, &speed),
        ("need_stroke", Criterion::Stroke, &position),
    ] {
        push(
            name,
            DataType::Float64,
            true,
            u.clone(),
            nullable_column(&need(c)),
        );
    }
    let kg = "kg".to_string();
    for (name, f, u) in [
        (
            "peak_force",
            (|d: &Drive| d.peak_force) as fn(&Drive) -> Real,
            &effort,
        ),
        ("continuous_force", |d: &Drive| d.continuous_force, &effort),
        ("max_speed", |d: &Drive| d.max_speed, &speed),
        ("stroke", |d: &Drive| d.stroke, &position),
        ("mass", |d: &Drive| d.mass, &kg),
    ] {
        push(
            name,
            DataType::Float64,
            true,
            u.clone(),
            nullable_column(&rating(f)),
        );
    }
    Ok(RecordBatch::try_new(
        Arc::new(Schema::new(fields)),
        columns,
    )?)
}

/// A unit every actuator shares, or a pointer to the `unit` column.
fn shared_unit(robot: &Robot, unit: fn(Actuator) -> &'static str) -> String {
    let first = unit(robot.legs[0].kind.actuator());
    if robot.legs.iter().all(|l| unit(l.kind.actuator()) == first) {
        first.to_string()
    } else {
        "per actuator, see the `unit` column".to_string()
    }
}
