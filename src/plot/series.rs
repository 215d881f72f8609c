//! Line charts against time: a simulation's forces per actuator, platform
//! coordinates, and drift from its reference.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{colour, text, write_figure, Figure, PlotError};
use crate::math::Real;
use crate::simulate::{compared_state, deviation, Outcome, Record, SimulationSpec};

/// One named line.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// `(x, y)` points; non-finite ones are left out.
    pub points: Vec<(Real, Real)>,
}

/// One panel: title, axis labels with units, lines with a legend.
#[derive(Clone, Debug)]
pub struct Chart {
    /// Caption.
    pub title: String,
    /// x axis label, with unit.
    pub x_label: String,
    /// y axis label, with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Smallest y span drawn, in the y axis' unit.
    pub min_span: Real,
}

/// Panels stacked top to bottom.
struct Panels(Vec<Chart>);

/// `[lo, hi]` of the finite values, padded by 5 %, and at least
/// `min_span` wide (so that rounding noise on a flat line is not blown up).
fn range(values: impl Iterator<Item = Real>, min_span: Real) -> (Real, Real) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = (1.1 * (hi - lo)).max(min_span).max(1e-300);
    let middle = 0.5 * (lo + hi);
    (middle - 0.5 * span, middle + 0.5 * span)
}

fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
) -> Result<(), String> {
    let points = || chart.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = range(points().map(|p| p.0), 0.0);
    let (y0, y1) = range(points().map(|p| p.1), chart.min_span);
    let mut c = ChartBuilder::on(area)
        .caption(&chart.title, text(18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style(text(13))
        .axis_desc_style(text(14))
        .light_line_style(WHITE)
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, s) in chart.series.iter().enumerate() {
        let style = colour(i).stroke_width(2);
        c.draw_series(LineSeries::new(
            s.points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite()),
            style,
        ))
        .map_err(|e| e.to_string())?
        .label(s.name.as_str())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(text(13))
        .draw()
        .map_err(|e| e.to_string())
}

impl Figure for Panels {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let areas = root.split_evenly((self.0.len(), 1));
        for (area, chart) in areas.iter().zip(&self.0) {
            draw_chart(area, chart)?;
        }
        Ok(())
    }
}

/// Writes `dir/stem.png` and `.svg` with `charts` stacked.
pub fn write_charts(dir: &Path, stem: &str, charts: Vec<Chart>) -> Result<Vec<PathBuf>, PlotError> {
    write_figure(dir, stem, &Panels(charts))
}

fn lines(record: &Record, names: &[&str], value: impl Fn(usize, usize) -> Real) -> Vec<Series> {
    names
        .iter()
        .enumerate()
        .map(|(k, name)| Series {
            name: name.to_string(),
            points: (0..record.rows.len())
                .map(|r| (record.rows[r].t, value(r, k)))
                .collect(),
        })
        .collect()
}

/// `simulation-<name>-forces`, `-coordinates` and `-drift` (from the
/// reference trajectory, or else from the start pose at rest), PNG and SVG.
pub fn simulation_plots(
    dir: &Path,
    spec: &SimulationSpec,
    record: &Record,
) -> Result<Vec<PathBuf>, PlotError> {
    let name = &spec.name;
    let stopped = match record.outcome {
        Outcome::Ok => String::new(),
        o => {
            let t = record.rows.last().map_or(0.0, |r| r.t);
            format!(" (stopped at t = {t:.4} s: {o})")
        }
    };
    let rows = &record.rows;
    let effort = spec.plant.legs[0].kind.actuator().effort_unit();
    let tau_names: Vec<String> = (1..=spec.plant.legs.len())
        .map(|i| format!("tau_{i}"))
        .collect();
    let tau_names: Vec<&str> = tau_names.iter().map(String::as_str).collect();
    let t_label = "t (s)".to_string();
    let mut files = write_charts(
        dir,
        &format!("simulation-{name}-forces"),
        vec![Chart {
            title: format!("{name}: actuator efforts{stopped}"),
            x_label: t_label.clone(),
            y_label: format!("tau ({effort})"),
            min_span: 1e-3,
            series: lines(record, &tau_names, |r, k| rows[r].tau[k]),
        }],
    )?;
    files.extend(write_charts(
        dir,
        &format!("simulation-{name}-coordinates"),
        vec![
            Chart {
                title: format!("{name}: platform position{stopped}"),
                x_label: t_label.clone(),
                y_label: "position (m)".into(),
                min_span: 1e-3,
                series: lines(record, &["x", "y", "z"], |r, k| rows[r].state.position[k]),
            },
            Chart {
                title: format!("{name}: platform orientation"),
                x_label: t_label.clone(),
                y_label: "angle (rad)".into(),
                min_span: 1e-3,
                series: lines(record, &["roll", "pitch", "yaw"], |r, k| {
                    rows[r].state.orientation[k]
                }),
            },
        ],
    )?);
    let against = match &spec.reference {
        Some(r) => format!("from trajectory `{}`", r.name),
        None => "from the start pose".to_string(),
    };
    let drift: Vec<[Real; 6]> = rows
        .iter()
        .map(|r| deviation(&r.state, &compared_state(spec, r.t)))
        .collect();
    files.extend(write_charts(
        dir,
        &format!("simulation-{name}-drift"),
        vec![
            Chart {
                title: format!("{name}: position drift {against}{stopped}"),
                x_label: t_label.clone(),
                y_label: "drift (mm)".into(),
                min_span: 0.0,
                series: lines(record, &["dx", "dy", "dz"], |r, k| 1e3 * drift[r][k]),
            },
            Chart {
                title: format!("{name}: orientation drift (rotation vector)"),
                x_label: t_label.clone(),
                y_label: "drift (mrad)".into(),
                min_span: 0.0,
                series: lines(record, &["rx", "ry", "rz"], |r, k| 1e3 * drift[r][3 + k]),
            },
            Chart {
                title: format!("{name}: size of the drift, decades"),
                x_label: t_label,
                y_label: "log10 |drift|".into(),
                min_span: 1.0,
                series: lines(record, &["|dp| (m)", "|dr| (rad)"], |r, k| {
                    let d = &drift[r][3 * k..3 * k + 3];
                    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().log10()
                }),
            },
        ],
    )?);
    Ok(files)
}
