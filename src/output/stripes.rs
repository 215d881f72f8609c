//! The partial envelopes a shard writes (`envelopes/shard=K/part-S.parquet`):
//! one row per stripe, case and actuator, holding the running statistics
//! themselves (infinities of empty stripes included, and the sum of
//! squares rather than the RMS), so that `pardyn merge` replays the
//! reduction of an unsharded run exactly.

use std::sync::Arc;

use arrow::array::{Array, ArrayRef, Float64Array, UInt32Array, UInt64Array, UInt8Array};
use arrow::datatypes::{DataType, Schema, SchemaRef};
use arrow::record_batch::RecordBatch;

use super::run::effort_unit;
use super::tables::OutputError;
use crate::envelope::{ActuatorEnvelope, CaseEnvelope, Place};
use crate::exec::stripes::StripeEnvelope;
use crate::io::field_with_unit;
use crate::math::{Real, LEGS};
use crate::model::Actuator;
use crate::plan::Plan;
use crate::state::{State, Status};
use crate::workload::Workload;

/// The float statistics of a row, in column order, with how to read and
/// set each in an [`ActuatorEnvelope`].
type Stat = (
    &'static str,
    fn(&ActuatorEnvelope) -> Real,
    fn(&mut ActuatorEnvelope, Real),
);

const STATS: [Stat; 15] = [
    ("min_tau", |e| e.min_tau, |e, x| e.min_tau = x),
    ("max_tau", |e| e.max_tau, |e, x| e.max_tau = x),
    (
        "peak_abs_tau",
        |e| e.peak_abs_tau,
        |e, x| e.peak_abs_tau = x,
    ),
    ("peak_t", |e| e.peak_place.t, |e, x| e.peak_place.t = x),
    (
        "peak_x",
        |e| e.peak_place.pose[0],
        |e, x| e.peak_place.pose[0] = x,
    ),
    (
        "peak_y",
        |e| e.peak_place.pose[1],
        |e, x| e.peak_place.pose[1] = x,
    ),
    (
        "peak_z",
        |e| e.peak_place.pose[2],
        |e, x| e.peak_place.pose[2] = x,
    ),
    (
        "peak_roll",
        |e| e.peak_place.pose[3],
        |e, x| e.peak_place.pose[3] = x,
    ),
    (
        "peak_pitch",
        |e| e.peak_place.pose[4],
        |e, x| e.peak_place.pose[4] = x,
    ),
    (
        "peak_yaw",
        |e| e.peak_place.pose[5],
        |e, x| e.peak_place.pose[5] = x,
    ),
    ("sum_sq_tau", |e| e.sum_sq_tau, |e, x| e.sum_sq_tau = x),
    ("peak_abs_qd", |e| e.peak_abs_qd, |e, x| e.peak_abs_qd = x),
    ("peak_power", |e| e.peak_power, |e, x| e.peak_power = x),
    ("q_min", |e| e.q_min, |e, x| e.q_min = x),
    ("q_max", |e| e.q_max, |e, x| e.q_max = x),
];

/// Schema of a stripe table.
pub fn stripe_schema(workload: &Workload) -> SchemaRef {
    let robot = &workload.robot;
    let tau = effort_unit(robot, Actuator::effort_unit);
    let q = effort_unit(robot, Actuator::position_unit);
    let qd = effort_unit(robot, Actuator::speed_unit);
    let tau_sq = if tau.contains(' ') {
        tau.clone()
    } else {
        format!("{tau}^2")
    };
    let mut fields = vec![
        field_with_unit("case_id", DataType::UInt32, false, ""),
        field_with_unit("stripe", DataType::UInt64, false, ""),
        field_with_unit("actuator", DataType::UInt8, false, ""),
    ];
    for status in Status::ALL {
        fields.push(field_with_unit(
            &format!("n_{status}"),
            DataType::UInt64,
            false,
            "",
        ));
    }
    for (name, _, _) in STATS {
        let unit = match name {
            "peak_t" => "s".to_string(),
            "sum_sq_tau" => tau_sq.clone(),
            "peak_abs_qd" => qd.clone(),
            "peak_power" => "W".to_string(),
            "q_min" | "q_max" => q.clone(),
            _ => match name.strip_prefix("peak_") {
                Some(axis) if axis != "abs_tau" => {
                    let k = State::COLUMNS.iter().position(|c| *c == axis);
                    k.map_or("", |k| State::UNITS[k]).to_string()
                }
                _ => tau.clone(),
            },
        };
        fields.push(field_with_unit(name, DataType::Float64, false, &unit));
    }
    Arc::new(Schema::new(fields))
}

/// The rows of `stripes`, in order: per stripe, its cases, their actuators.
pub fn stripe_batch(
    workload: &Workload,
    plan: &Plan,
    stripes: &[StripeEnvelope],
) -> Result<RecordBatch, OutputError> {
    let rows: Vec<(u32, u64, usize, &CaseEnvelope)> = stripes
        .iter()
        .flat_map(|s| {
            let first = plan.jobs[s.job].first_case;
            s.cases.iter().enumerate().flat_map(move |(c, e)| {
                (0..LEGS).map(move |i| ((first + c) as u32, s.stripe, i, e))
            })
        })
        .collect();
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(rows.iter().map(|r| r.0).collect::<UInt32Array>()),
        Arc::new(rows.iter().map(|r| r.1).collect::<UInt64Array>()),
        Arc::new(rows.iter().map(|r| r.2 as u8 + 1).collect::<UInt8Array>()),
    ];
    for k in 0..Status::ALL.len() {
        columns.push(Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| r.3.counts[k]),
        )));
    }
    for (_, get, _) in STATS {
        columns.push(Arc::new(Float64Array::from_iter_values(
            rows.iter().map(|r| get(&r.3.actuators[r.2])),
        )));
    }
    Ok(RecordBatch::try_new(stripe_schema(workload), columns)?)
}

/// One row of a stripe table, read back.
#[derive(Clone, Debug, PartialEq)]
pub struct StripeRow {
    /// Case id.
    pub case: u32,
    /// Stripe within the case's job.
    pub stripe: u64,
    /// Actuator, 0-based.
    pub actuator: usize,
    /// Samples per status.
    pub counts: [u64; 7],
    /// The actuator's statistics.
    pub envelope: ActuatorEnvelope,
}

fn column<'a, T: 'static>(batch: &'a RecordBatch, name: &str) -> Result<&'a T, String> {
    let c = batch
        .column_by_name(name)
        .ok_or_else(|| format!("no column `{name}`"))?;
    if c.null_count() > 0 {
        return Err(format!("column `{name}` has nulls"));
    }
    c.as_any()
        .downcast_ref::<T>()
        .ok_or_else(|| format!("column `{name}` has type {}", c.data_type()))
}

/// Reads the rows of a stripe table; the error says which column is wrong.
pub fn read_stripe_rows(batch: &RecordBatch) -> Result<Vec<StripeRow>, String> {
    let case = column::<UInt32Array>(batch, "case_id")?;
    let stripe = column::<UInt64Array>(batch, "stripe")?;
    let actuator = column::<UInt8Array>(batch, "actuator")?;
    let counts = Status::ALL
        .iter()
        .map(|s| column::<UInt64Array>(batch, &format!("n_{s}")))
        .collect::<Result<Vec<_>, _>>()?;
    let stats = STATS
        .iter()
        .map(|(name, _, _)| column::<Float64Array>(batch, name))
        .collect::<Result<Vec<_>, _>>()?;
    (0..batch.num_rows())
        .map(|r| {
            let a = actuator.value(r) as usize;
            if !(1..=LEGS).contains(&a) {
                return Err(format!("row {}: actuator {a} is not 1 to {LEGS}", r + 1));
            }
            let mut envelope = ActuatorEnvelope {
                peak_place: Place {
                    t: Real::NAN,
                    pose: [Real::NAN; 6],
                },
                ..ActuatorEnvelope::default()
            };
            for ((_, _, set), c) in STATS.iter().zip(&stats) {
                set(&mut envelope, c.value(r));
            }
            Ok(StripeRow {
                case: case.value(r),
                stripe: stripe.value(r),
                actuator: a - 1,
                counts: std::array::from_fn(|k| counts[k].value(r)),
                envelope,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn stripes_survive_a_round_trip_through_a_table() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("workloads/seed-paper.toml");
        let workload = Workload::from_file(&path, &crate::io::TableFiles).expect("workload");
        let plan = Plan::new(&workload);
        let job = &plan.jobs[0];
        let mut e = CaseEnvelope {
            counts: [3, 0, 1, 0, 0, 0, 2],
            ..CaseEnvelope::default()
        };
        e.actuators[2].sum_sq_tau = 0.1 + 0.2;
        e.actuators[4].peak_place.pose[5] = -0.25;
        let stripe = StripeEnvelope {
            job: 0,
            stripe: 7,
            cases: vec![e.clone(); job.cases],
        };
        let batch = stripe_batch(&workload, &plan, std::slice::from_ref(&stripe)).expect("batch");
        let rows = read_stripe_rows(&batch).expect("rows");
        assert_eq!(rows.len(), job.cases * LEGS);
        for row in &rows {
            assert_eq!((row.stripe, row.counts), (7, e.counts));
            let want = &e.actuators[row.actuator];
            assert_eq!(row.envelope.sum_sq_tau.to_bits(), want.sum_sq_tau.to_bits());
            assert_eq!(row.envelope.min_tau, Real::INFINITY);
            assert_eq!(
                row.envelope.peak_place.pose[5].to_bits(),
                want.peak_place.pose[5].to_bits()
            );
        }
    }
}
