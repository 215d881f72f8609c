//! `designs.parquet`: one row per variant of a design study, its
//! parameters, figures, verdict, and (once every variant is known) its
//! Pareto flag and rank. A shard writes the rows of its variants without
//! the last two; [`rank_designs`] adds them to the rows of every variant,
//! whether they come from memory or from the shards' files, so a merged
//! study is the unsharded one bit for bit.

use std::sync::Arc;

use arrow::array::{
    Array, ArrayRef, BooleanArray, Float64Array, StringArray, UInt32Array, UInt64Array,
};
use arrow::compute::concat_batches;
use arrow::datatypes::{DataType, Schema, SchemaRef};
use arrow::record_batch::RecordBatch;

use super::tables::{nullable_column, OutputError};
use crate::design::{pareto_optimal, DriveFit, FamilyKind, Figures, Study, Verdict};
use crate::exec::design::VariantResult;
use crate::io::{field_with_unit, sha256_hex, Provenance};
use crate::math::Real;
use crate::model::Actuator;

/// The figure columns after the parameters and the verdict, with their
/// units for drives of kind `a`.
fn figures(a: Actuator) -> [(&'static str, &'static str); 13] {
    let (effort, speed, position) = (a.effort_unit(), a.speed_unit(), a.position_unit());
    [
        ("coverage", "1"),
        ("peak_force", effort),
        ("rms_force", effort),
        ("peak_speed", speed),
        ("peak_power", "W"),
        ("stroke_used", position),
        ("stroke_margin", position),
        ("force_margin", effort),
        ("worst_condition", "1"),
        ("min_payload_capacity", "kg"),
        ("min_linear_accel_capacity", "m/s^2"),
        ("drive_mass", "kg"),
        ("drive_utilisation", "1"),
    ]
}

/// The schema of a shard's rows for a family of `kind` (no `pareto`, no
/// `rank`).
pub fn designs_schema(kind: FamilyKind) -> SchemaRef {
    let mut fields = vec![field_with_unit("variant", DataType::UInt32, false, "")];
    for (name, unit) in kind.parameters().iter().zip(kind.units()) {
        fields.push(field_with_unit(name, DataType::Float64, false, unit));
    }
    fields.push(field_with_unit("feasible", DataType::Boolean, false, ""));
    fields.push(field_with_unit("reason", DataType::Utf8, true, ""));
    fields.push(field_with_unit("samples", DataType::UInt64, true, ""));
    fields.push(field_with_unit(
        "samples_covered",
        DataType::UInt64,
        true,
        "",
    ));
    for (name, unit) in figures(kind.actuator()) {
        fields.push(field_with_unit(name, DataType::Float64, true, unit));
    }
    fields.push(field_with_unit("drive", DataType::Utf8, true, ""));
    Arc::new(Schema::new(fields))
}

/// The rows of `results`, in their order.
pub fn designs_batch(
    kind: FamilyKind,
    results: &[VariantResult],
) -> Result<RecordBatch, OutputError> {
    let mut columns: Vec<ArrayRef> = vec![Arc::new(UInt32Array::from_iter_values(
        results.iter().map(|r| r.variant as u32),
    ))];
    for k in 0..kind.parameters().len() {
        columns.push(Arc::new(Float64Array::from_iter_values(
            results.iter().map(|r| r.values[k]),
        )));
    }
    columns.push(Arc::new(
        results
            .iter()
            .map(|r| Some(r.verdict == Verdict::Feasible))
            .collect::<BooleanArray>(),
    ));
    columns.push(Arc::new(
        results
            .iter()
            .map(|r| match &r.verdict {
                Verdict::Feasible => None,
                Verdict::Infeasible(why) => Some(why.as_str()),
            })
            .collect::<StringArray>(),
    ));
    let count = |f: fn(&Figures) -> u64| -> ArrayRef {
        Arc::new(
            results
                .iter()
                .map(|r| r.figures.as_ref().map(f))
                .collect::<UInt64Array>(),
        )
    };
    columns.push(count(|f| f.totals.samples));
    columns.push(count(|f| f.totals.covered));
    let figure = |f: &dyn Fn(&Figures) -> Option<Real>| -> ArrayRef {
        let v: Vec<Real> = results
            .iter()
            .map(|r| r.figures.as_ref().and_then(f).unwrap_or(Real::NAN))
            .collect();
        nullable_column(&v)
    };
    columns.push(figure(&|f| Some(f.coverage())));
    columns.push(figure(&|f| Some(f.peak_force)));
    columns.push(figure(&|f| f.rms_force));
    columns.push(figure(&|f| Some(f.peak_speed)));
    columns.push(figure(&|f| Some(f.peak_power)));
    columns.push(figure(&|f| Some(f.stroke_used)));
    columns.push(figure(&|f| f.stroke_margin));
    columns.push(figure(&|f| f.force_margin));
    columns.push(figure(&|f| Some(f.totals.worst_condition)));
    columns.push(figure(&|f| f.totals.min_payload_capacity));
    columns.push(figure(&|f| f.totals.min_linear_capacity));
    columns.push(figure(&|f| drive(f).map(|d| d.mass)));
    columns.push(figure(&|f| drive(f).map(|d| d.utilisation)));
    columns.push(Arc::new(
        results
            .iter()
            .map(|r| r.figures.as_ref().and_then(drive).map(|d| d.name.as_str()))
            .collect::<StringArray>(),
    ));
    Ok(RecordBatch::try_new(designs_schema(kind), columns)?)
}

/// Every variant's rows (in variant order, from one batch or many) with
/// `pareto` (no feasible variant is better in peak force, stroke used,
/// coverage and worst condition at once) and `rank` (1 = best feasible:
/// lightest common drive where a catalogue is given, then smallest peak
/// force, then smallest worst condition, then variant number; null for
/// infeasible variants).
pub fn rank_designs(kind: FamilyKind, batches: &[RecordBatch]) -> Result<RecordBatch, OutputError> {
    let schema = designs_schema(kind);
    let all = concat_batches(&schema, batches)?;
    let f64s = |name: &str| -> Vec<Real> {
        let a = typed_column::<Float64Array>(&all, name);
        (0..all.num_rows())
            .map(|r| {
                a.filter(|a| a.is_valid(r))
                    .map_or(Real::NAN, |a| a.value(r))
            })
            .collect()
    };
    let feasible: Vec<bool> = typed_column::<BooleanArray>(&all, "feasible")
        .map(|a| (0..a.len()).map(|r| a.value(r)).collect())
        .unwrap_or_default();
    let (peak, stroke, coverage, condition, drive_mass) = (
        f64s("peak_force"),
        f64s("stroke_used"),
        f64s("coverage"),
        f64s("worst_condition"),
        f64s("drive_mass"),
    );
    let objectives: Vec<Option<Vec<Real>>> = (0..all.num_rows())
        .map(|r| feasible[r].then(|| vec![peak[r], stroke[r], 1.0 - coverage[r], condition[r]]))
        .collect();
    let pareto = pareto_optimal(&objectives);
    let mut order: Vec<usize> = (0..all.num_rows()).filter(|&r| feasible[r]).collect();
    let key = |r: usize| {
        [
            if drive_mass[r].is_nan() {
                0.0
            } else {
                drive_mass[r]
            },
            peak[r],
            condition[r],
        ]
    };
    order.sort_by(|&a, &b| {
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
            .then(a.cmp(&b))
    });
    let mut rank = vec![None; all.num_rows()];
    for (k, &r) in order.iter().enumerate() {
        rank[r] = Some(k as u32 + 1);
    }
    let mut fields: Vec<_> = schema.fields().iter().map(|f| f.as_ref().clone()).collect();
    fields.push(field_with_unit("pareto", DataType::Boolean, false, ""));
    fields.push(field_with_unit("rank", DataType::UInt32, true, ""));
    let mut columns = all.columns().to_vec();
    columns.push(Arc::new(
        pareto.into_iter().map(Some).collect::<BooleanArray>(),
    ));
    columns.push(Arc::new(rank.into_iter().collect::<UInt32Array>()));
    Ok(RecordBatch::try_new(
        Arc::new(Schema::new(fields)),
        columns,
    )?)
}

fn drive(f: &Figures) -> Option<&DriveFit> {
    f.drive.as_ref().and_then(|d| d.as_ref().ok())
}

/// Column `name` of `batch` as array type `T`, if it has one of that type.
pub fn typed_column<'a, T: 'static>(batch: &'a RecordBatch, name: &str) -> Option<&'a T> {
    batch
        .column_by_name(name)
        .and_then(|c| c.as_any().downcast_ref::<T>())
}

/// The study's provenance: version, workload and family files.
pub fn design_provenance(study: &Study) -> Provenance {
    Provenance::new()
        .with("pardyn.version", env!("CARGO_PKG_VERSION"))
        .with("pardyn.command", "design")
        .with("pardyn.workload", study.name.clone())
        .with("pardyn.workload_file", study.path.display().to_string())
        .with("pardyn.workload_sha256", sha256_hex(study.text.as_bytes()))
        .with("pardyn.workload_toml", study.text.clone())
        .with("pardyn.family", study.family.name.clone())
        .with(
            "pardyn.family_file",
            study.family.path.display().to_string(),
        )
        .with(
            "pardyn.family_sha256",
            sha256_hex(study.family.text.as_bytes()),
        )
        .with("pardyn.family_toml", study.family.text.clone())
        .with("pardyn.variants", study.variants.len().to_string())
}
