//! Heatmap slices of `capacity.parquet`: per sweep with two varying axes
//! and per `capacity` load case, the payload capacity and the
//! worst-direction linear acceleration capacity over the two axes with the
//! most steps, the other axes at their middle value (as the workspace
//! slices), for the first payload variant.

use std::path::{Path, PathBuf};

use arrow::array::{Array, Float64Array, StringArray, UInt64Array};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use super::heatmap::{pose_index, slice_axes, AXES, UNITS};
use super::{write_figure, HeatmapSlice, PlotError};
use crate::exec::capacity::capacity_loads;
use crate::math::Real;
use crate::workload::Workload;

/// The quantities drawn: column, caption, unit, file suffix.
const QUANTITIES: [(&str, &str, &str, &str); 2] = [
    ("payload_capacity", "payload capacity", "kg", "payload"),
    (
        "worst_dir_linear_accel",
        "worst-direction acceleration",
        "m/s^2",
        "linear",
    ),
];

fn read_error(path: &Path, message: impl ToString) -> PlotError {
    PlotError::Read {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// `capacity-<sweep>-<load>-payload` and `-linear` (PNG and SVG) for
/// every slice with at least one value, from `capacity` (a
/// `capacity.parquet` of this workload).
pub fn capacity_plots(
    dir: &Path,
    workload: &Workload,
    capacity: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    for (stem, slice) in capacity_slices(workload, capacity)? {
        files.extend(write_figure(dir, &stem, &slice)?);
    }
    Ok(files)
}

/// The slices [`capacity_plots`] draws, each with its file stem.
pub fn capacity_slices(
    workload: &Workload,
    capacity: &Path,
) -> Result<Vec<(String, HeatmapSlice)>, PlotError> {
    let file = std::fs::File::open(capacity).map_err(|e| read_error(capacity, e))?;
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .and_then(|b| b.build())
        .map_err(|e| read_error(capacity, e))?;
    let batches: Vec<_> = reader
        .collect::<Result<_, _>>()
        .map_err(|e| read_error(capacity, e))?;
    let payload = &workload.payloads[0].name;
    let mut out = Vec::new();
    for sweep in &workload.workspaces {
        let Some(axes) = slice_axes(sweep) else {
            continue;
        };
        let (nx, ny) = (sweep.axes[axes[0]].steps, sweep.axes[axes[1]].steps);
        let mut index: [usize; 6] = std::array::from_fn(|k| sweep.axes[k].steps / 2);
        let mut cell_of = std::collections::HashMap::new();
        for j in 0..ny {
            for i in 0..nx {
                index[axes[0]] = i;
                index[axes[1]] = j;
                cell_of.insert(pose_index(sweep, &index), j * nx + i);
            }
        }
        let held: Vec<String> = (0..6)
            .filter(|k| !axes.contains(k) && sweep.axes[*k].steps > 1)
            .map(|k| {
                let v = sweep.axes[k].value(sweep.axes[k].steps / 2);
                format!("{} = {v:.4} {}", AXES[k], UNITS[k])
            })
            .collect();
        for (_, load) in capacity_loads(sweep) {
            for (column, caption, unit, suffix) in QUANTITIES {
                let mut cells: Vec<Option<Real>> = vec![None; nx * ny];
                for batch in &batches {
                    let get = |name: &str| {
                        batch
                            .column_by_name(name)
                            .ok_or_else(|| read_error(capacity, format!("no column `{name}`")))
                    };
                    let text = |name: &str| {
                        get(name)?
                            .as_any()
                            .downcast_ref::<StringArray>()
                            .cloned()
                            .ok_or_else(|| read_error(capacity, format!("`{name}` is not text")))
                    };
                    let (payloads, sweeps, loads) =
                        (text("payload")?, text("workspace")?, text("load")?);
                    let index = get("pose_index")?
                        .as_any()
                        .downcast_ref::<UInt64Array>()
                        .cloned()
                        .ok_or_else(|| read_error(capacity, "`pose_index` is not an integer"))?;
                    let values = get(column)?
                        .as_any()
                        .downcast_ref::<Float64Array>()
                        .cloned()
                        .ok_or_else(|| {
                            read_error(capacity, format!("`{column}` is not a float"))
                        })?;
                    for r in 0..batch.num_rows() {
                        if payloads.value(r) != payload
                            || sweeps.value(r) != sweep.name
                            || loads.value(r) != load.name
                        {
                            continue;
                        }
                        if let Some(&c) = cell_of.get(&index.value(r)) {
                            cells[c] = (!values.is_null(r)).then(|| values.value(r));
                        }
                    }
                }
                if cells.iter().all(Option::is_none) {
                    continue;
                }
                let held = if held.is_empty() {
                    String::new()
                } else {
                    format!(", {}", held.join(", "))
                };
                let slice = HeatmapSlice {
                    title: format!("{} / {}: {caption}{held}", sweep.name, load.name),
                    axes,
                    values: [0, 1].map(|a| {
                        let axis = &sweep.axes[axes[a]];
                        (0..axis.steps).map(|k| axis.value(k)).collect()
                    }),
                    cells,
                    quantity: caption.to_string(),
                    unit: unit.to_string(),
                };
                out.push((
                    format!("capacity-{}-{}-{suffix}", sweep.name, load.name),
                    slice,
                ));
            }
        }
    }
    Ok(out)
}
