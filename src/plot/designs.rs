//! The Pareto front of a design study: each feasible variant's peak force
//! against its worst condition number, the Pareto-optimal ones marked.

use std::path::{Path, PathBuf};

use arrow::array::{Array, BooleanArray, Float64Array};
use arrow::record_batch::RecordBatch;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{colour, text, write_figure, Figure, PlotError};
use crate::math::Real;
use crate::output::typed_column;

struct Front {
    title: String,
    /// (condition, peak force, Pareto-optimal) of each feasible variant.
    points: Vec<(Real, Real, bool)>,
}

impl Figure for Front {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let range = |f: fn(&(Real, Real, bool)) -> Real| {
            let (lo, hi) = self
                .points
                .iter()
                .map(f)
                .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
            let pad = ((hi - lo) * 0.08).max(hi.abs() * 1e-3).max(1e-9);
            (lo - pad)..(hi + pad)
        };
        let mut c = ChartBuilder::on(root)
            .caption(&self.title, text(18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(range(|p| p.0), range(|p| p.1))
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .x_desc("worst condition number of the scaled J_r^-1")
            .y_desc("peak actuator force (N)")
            .label_style(text(13))
            .axis_desc_style(text(14))
            .draw()
            .map_err(|e| e.to_string())?;
        let dominated = colour(7);
        c.draw_series(
            self.points
                .iter()
                .filter(|p| !p.2)
                .map(|p| Circle::new((p.0, p.1), 3, dominated.filled())),
        )
        .map_err(|e| e.to_string())?
        .label("feasible")
        .legend(move |(x, y)| Circle::new((x + 7, y), 3, dominated.filled()));
        let optimal = colour(3);
        c.draw_series(
            self.points
                .iter()
                .filter(|p| p.2)
                .map(|p| Circle::new((p.0, p.1), 5, optimal.filled())),
        )
        .map_err(|e| e.to_string())?
        .label("Pareto-optimal (force, stroke, coverage, condition)")
        .legend(move |(x, y)| Circle::new((x + 7, y), 5, optimal.filled()));
        c.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(text(13))
            .draw()
            .map_err(|e| e.to_string())
    }
}

/// `designs.png` and `.svg` from the ranked rows of `designs.parquet`;
/// nothing when no variant is feasible.
pub fn design_plot(
    dir: &Path,
    name: &str,
    ranked: &RecordBatch,
) -> Result<Vec<PathBuf>, PlotError> {
    let float = |n: &str| typed_column::<Float64Array>(ranked, n);
    let flag = |n: &str| typed_column::<BooleanArray>(ranked, n);
    let (Some(condition), Some(peak), Some(feasible), Some(pareto)) = (
        float("worst_condition"),
        float("peak_force"),
        flag("feasible"),
        flag("pareto"),
    ) else {
        return Ok(Vec::new());
    };
    let points: Vec<(Real, Real, bool)> = (0..ranked.num_rows())
        .filter(|&r| feasible.value(r) && condition.is_valid(r) && peak.is_valid(r))
        .map(|r| (condition.value(r), peak.value(r), pareto.value(r)))
        .collect();
    if points.is_empty() {
        return Ok(Vec::new());
    }
    let front = Front {
        title: format!("{name}: {} feasible variants", points.len()),
        points,
    };
    write_figure(dir, "designs", &front)
}
