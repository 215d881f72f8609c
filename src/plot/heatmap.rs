//! A heatmap slice of a workspace sweep: the largest `|tau|` of one load
//! case over the two grid axes with the most steps, the other axes held at
//! their middle value, read back from `workspace.parquet`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use arrow::array::{Array, Float64Array, StringArray, UInt64Array};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ProjectionMask;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{text, write_figure, Figure, PlotError};
use crate::math::Real;
use crate::workload::{Workload, WorkspaceSweep};

pub(super) const AXES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];
pub(super) const UNITS: [&str; 6] = ["m", "m", "m", "rad", "rad", "rad"];

/// One slice of a sweep, ready to draw.
#[derive(Clone, Debug)]
pub struct HeatmapSlice {
    /// Caption.
    pub title: String,
    /// Axis index (0..6) along the plot's x and y.
    pub axes: [usize; 2],
    /// Grid values along each.
    pub values: [Vec<Real>; 2],
    /// `cells[j * nx + i]`: the value at `(values[0][i], values[1][j])`;
    /// `None` where the pose or load was not computed.
    pub cells: Vec<Option<Real>>,
    /// What the cells are (the colour bar's caption, before the unit).
    pub quantity: String,
    /// Unit of the cell values.
    pub unit: String,
}

/// One heatmap to draw: a sweep, a load case, the two axes and which
/// `pose_index` falls in which cell `(i, j)`.
struct Wanted {
    sweep: usize,
    load: usize,
    axes: [usize; 2],
    cells: HashMap<u64, (usize, usize)>,
}

/// The two axes with the most steps (more than one each), in axis order.
pub(super) fn slice_axes(sweep: &WorkspaceSweep) -> Option<[usize; 2]> {
    let mut order: Vec<usize> = (0..6).filter(|&k| sweep.axes[k].steps > 1).collect();
    order.sort_by_key(|&k| std::cmp::Reverse(sweep.axes[k].steps));
    let mut two = [*order.first()?, *order.get(1)?];
    two.sort();
    Some(two)
}

/// `pose_index` of grid indices `idx` (`x` slowest, `yaw` fastest).
pub(super) fn pose_index(sweep: &WorkspaceSweep, idx: &[usize; 6]) -> u64 {
    (0..6).fold(0, |acc, k| acc * sweep.axes[k].steps as u64 + idx[k] as u64)
}

fn viridis(s: Real) -> RGBColor {
    const ANCHORS: [(Real, Real, Real); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = s.clamp(0.0, 1.0) * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as Real;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    let mix = |p: Real, q: Real| (p + f * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Figure for HeatmapSlice {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (w, _) = root.dim_in_pixel();
        let (main, bar) = root.split_horizontally(w.saturating_sub(130));
        let (lo, hi) = self
            .cells
            .iter()
            .flatten()
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(l, h), v| {
                (l.min(*v), h.max(*v))
            });
        let (lo, hi) = if lo <= hi {
            (lo, hi.max(lo + 1e-12))
        } else {
            (0.0, 1.0)
        };
        let half = |v: &[Real]| {
            if v.len() > 1 {
                0.5 * (v[1] - v[0])
            } else {
                0.5
            }
        };
        let [vx, vy] = &self.values;
        let (hx, hy) = (half(vx), half(vy));
        let mut c = ChartBuilder::on(&main)
            .caption(&self.title, text(17))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (vx[0] - hx)..(vx[vx.len() - 1] + hx),
                (vy[0] - hy)..(vy[vy.len() - 1] + hy),
            )
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .disable_mesh()
            .x_desc(format!("{} ({})", AXES[self.axes[0]], UNITS[self.axes[0]]))
            .y_desc(format!("{} ({})", AXES[self.axes[1]], UNITS[self.axes[1]]))
            .label_style(text(13))
            .axis_desc_style(text(14))
            .draw()
            .map_err(|e| e.to_string())?;
        let nx = vx.len();
        c.draw_series(self.cells.iter().enumerate().map(|(k, v)| {
            let (x, y) = (vx[k % nx], vy[k / nx]);
            let fill = match v {
                Some(v) => viridis((v - lo) / (hi - lo)).filled(),
                None => RGBColor(200, 200, 200).filled(),
            };
            Rectangle::new([(x - hx, y - hy), (x + hx, y + hy)], fill)
        }))
        .map_err(|e| e.to_string())?;
        // The colour bar, with the unit; grey marks poses not computed.
        let mut b = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(50)
            .margin_right(10)
            .y_label_area_size(70)
            .caption(format!("{} ({})", self.quantity, self.unit), text(13))
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(|e| e.to_string())?;
        b.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(text(12))
            .draw()
            .map_err(|e| e.to_string())?;
        let steps = 64;
        b.draw_series((0..steps).map(|k| {
            let (a, z) = (k as Real / steps as Real, (k + 1) as Real / steps as Real);
            Rectangle::new(
                [(0.0, lo + a * (hi - lo)), (1.0, lo + z * (hi - lo))],
                viridis(0.5 * (a + z)).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
        Ok(())
    }
}

fn read_error(path: &Path, message: impl ToString) -> PlotError {
    PlotError::Read {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

/// `workspace-<sweep>-<load>.png` and `.svg` for every sweep with two
/// varying axes and every load case, for the first payload variant, from
/// `workspace` (a `workspace.parquet` of this workload).
pub fn workspace_plots(
    dir: &Path,
    workload: &Workload,
    workspace: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    for (stem, slice) in workspace_slices(workload, workspace)? {
        files.extend(write_figure(dir, &stem, &slice)?);
    }
    Ok(files)
}

/// The slices [`workspace_plots`] draws, each with its file stem.
pub fn workspace_slices(
    workload: &Workload,
    workspace: &Path,
) -> Result<Vec<(String, HeatmapSlice)>, PlotError> {
    let payload = &workload.payloads[0].name;
    let unit = workload.robot.legs[0].kind.actuator().effort_unit();
    // (sweep, load) -> pose_index -> value.
    let mut wanted: Vec<Wanted> = Vec::new();
    for (w, sweep) in workload.workspaces.iter().enumerate() {
        let Some(axes) = slice_axes(sweep) else {
            continue;
        };
        let mut index: [usize; 6] = std::array::from_fn(|k| sweep.axes[k].steps / 2);
        let mut cells = HashMap::new();
        for j in 0..sweep.axes[axes[1]].steps {
            for i in 0..sweep.axes[axes[0]].steps {
                index[axes[0]] = i;
                index[axes[1]] = j;
                cells.insert(pose_index(sweep, &index), (i, j));
            }
        }
        for l in 0..sweep.loads.len() {
            wanted.push(Wanted {
                sweep: w,
                load: l,
                axes,
                cells: cells.clone(),
            });
        }
    }
    if wanted.is_empty() {
        return Ok(Vec::new());
    }
    let file = std::fs::File::open(workspace).map_err(|e| read_error(workspace, e))?;
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| read_error(workspace, e))?;
    let schema = builder.schema().clone();
    let mut names = vec![
        "payload".to_string(),
        "workspace".into(),
        "pose_index".into(),
    ];
    for x in &wanted {
        names.push(format!(
            "{}_max_abs_tau",
            workload.workspaces[x.sweep].loads[x.load].name
        ));
    }
    let leaves: Vec<usize> = names
        .iter()
        .map(|n| schema.index_of(n).map_err(|e| read_error(workspace, e)))
        .collect::<Result<_, _>>()?;
    let mask = ProjectionMask::roots(builder.parquet_schema(), leaves);
    let reader = builder
        .with_projection(mask)
        .build()
        .map_err(|e| read_error(workspace, e))?;
    let mut slices: Vec<Vec<Option<Real>>> = wanted
        .iter()
        .map(|x| {
            let s = &workload.workspaces[x.sweep];
            vec![None; s.axes[x.axes[0]].steps * s.axes[x.axes[1]].steps]
        })
        .collect();
    for batch in reader {
        let batch = batch.map_err(|e| read_error(workspace, e))?;
        let column = |name: &str| {
            batch
                .column_by_name(name)
                .ok_or_else(|| read_error(workspace, format!("no column `{name}`")))
        };
        let strings = |name: &str| {
            column(name)?
                .as_any()
                .downcast_ref::<StringArray>()
                .cloned()
                .ok_or_else(|| read_error(workspace, format!("`{name}` is not text")))
        };
        let payloads = strings("payload")?;
        let sweeps = strings("workspace")?;
        let index = column("pose_index")?
            .as_any()
            .downcast_ref::<UInt64Array>()
            .cloned()
            .ok_or_else(|| read_error(workspace, "`pose_index` is not an unsigned integer"))?;
        for (s, x) in wanted.iter().enumerate() {
            let (axes, cells) = (&x.axes, &x.cells);
            let sweep = &workload.workspaces[x.sweep];
            let name = format!("{}_max_abs_tau", sweep.loads[x.load].name);
            let values = column(&name)?
                .as_any()
                .downcast_ref::<Float64Array>()
                .cloned()
                .ok_or_else(|| read_error(workspace, format!("`{name}` is not a float")))?;
            let nx = sweep.axes[axes[0]].steps;
            for r in 0..batch.num_rows() {
                if payloads.value(r) != payload || sweeps.value(r) != sweep.name {
                    continue;
                }
                if let Some((i, j)) = cells.get(&index.value(r)) {
                    slices[s][j * nx + i] = (!values.is_null(r)).then(|| values.value(r));
                }
            }
        }
    }
    let mut slices_out = Vec::new();
    for (x, cells) in wanted.iter().zip(slices) {
        let (l, axes) = (&x.load, &x.axes);
        let sweep = &workload.workspaces[x.sweep];
        let held: Vec<String> = (0..6)
            .filter(|k| !axes.contains(k) && sweep.axes[*k].steps > 1)
            .map(|k| {
                format!(
                    "{} = {:.4} {}",
                    AXES[k],
                    sweep.axes[k].value(sweep.axes[k].steps / 2),
                    UNITS[k]
                )
            })
            .collect();
        let held = if held.is_empty() {
            String::new()
        } else {
            format!(", {}", held.join(", "))
        };
        let load = &sweep.loads[*l].name;
        let slice = HeatmapSlice {
            title: format!("{} / {load}: max |tau| over actuators{held}", sweep.name),
            axes: *axes,
            values: [0, 1].map(|a| {
                let axis = &sweep.axes[axes[a]];
                (0..axis.steps).map(|k| axis.value(k)).collect()
            }),
            cells,
            quantity: "max |tau|".to_string(),
            unit: unit.to_string(),
        };
        slices_out.push((format!("workspace-{}-{load}", sweep.name), slice));
    }
    Ok(slices_out)
}
