//! `simulation.parquet`: one row per output time of every simulation of a
//! workload, and the stop row of a simulation that stopped early.

use std::sync::Arc;

use arrow::array::{ArrayRef, Float64Array, StringArray};
use arrow::datatypes::{DataType, Schema, SchemaRef};
use arrow::record_batch::RecordBatch;

use super::run::run_provenance;
use super::tables::{nullable_column, OutputError};
use crate::io::{field_with_unit, Provenance};
use crate::math::Real;
use crate::model::Robot;
use crate::simulate::{Record, SimulationSpec};
use crate::state::State;
use crate::workload::Workload;

/// Schema of `simulation.parquet`.
pub fn simulation_schema(robot: &Robot) -> SchemaRef {
    let mut fields = vec![
        field_with_unit("simulation", DataType::Utf8, false, ""),
        field_with_unit("t", DataType::Float64, false, "s"),
    ];
    for (name, unit) in State::COLUMNS.iter().zip(State::UNITS) {
        fields.push(field_with_unit(name, DataType::Float64, true, unit));
    }
    fields.extend(super::run::joint_fields(robot));
    fields.push(field_with_unit("status", DataType::Utf8, false, ""));
    Arc::new(Schema::new(fields))
}

/// The rows of one simulation (NaN cells, "not computed", become null).
pub fn simulation_batch(
    robot: &Robot,
    name: &str,
    record: &Record,
) -> Result<RecordBatch, OutputError> {
    let rows = &record.rows;
    let column = |f: &dyn Fn(&crate::simulate::Row) -> Real| {
        let v: Vec<Real> = rows.iter().map(f).collect();
        nullable_column(&v)
    };
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(rows.iter().map(|_| name))),
        Arc::new(Float64Array::from_iter_values(rows.iter().map(|r| r.t))),
    ];
    let states: Vec<[Real; 18]> = rows.iter().map(|r| r.state.to_array()).collect();
    for k in 0..18 {
        let v: Vec<Real> = states.iter().map(|s| s[k]).collect();
        columns.push(nullable_column(&v));
    }
    let actuators = robot.legs.len();
    for i in 0..actuators {
        columns.push(column(&|r| r.q[i]));
    }
    for i in 0..actuators {
        columns.push(column(&|r| r.qd[i]));
    }
    for i in 0..actuators {
        columns.push(column(&|r| r.tau[i]));
    }
    columns.push(Arc::new(StringArray::from_iter_values(
        rows.iter().map(|r| r.outcome.as_str()),
    )));
    Ok(RecordBatch::try_new(simulation_schema(robot), columns)?)
}

/// Provenance of `simulation.parquet`: the run's, with the command that
/// wrote it (`run` or `simulate`) and per simulation its integrator,
/// outcome and work done.
pub fn simulation_provenance(
    workload: &Workload,
    command: &str,
    runs: &[(&SimulationSpec, &Record)],
) -> Provenance {
    let mut p = run_provenance(workload);
    for (key, value) in &mut p.entries {
        if key == "pardyn.command" {
            *value = command.to_string();
        }
    }
    let summary: Vec<String> = runs
        .iter()
        .map(|(spec, record)| {
            format!(
                "{}: forces {}, {}, {}, {} steps, {} rejected, {} evaluations",
                spec.name,
                spec.kind.as_str(),
                spec.method_summary(),
                record.outcome,
                record.stats.steps,
                record.stats.rejected,
                record.stats.evaluations
            )
        })
        .collect();
    p.push("pardyn.simulations", summary.join("\n"));
    p
}
