//! The envelope bar chart of a sizing run: per actuator, the peak `|tau|`
//! over every case and the largest RMS over the trajectories, against the
//! force limit.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{colour, text, write_figure, Figure, PlotError};
use crate::exec::RunSummary;
use crate::math::Real;
use crate::plan::Source;
use crate::workload::Workload;

struct Bars {
    title: String,
    unit: String,
    peak: Vec<Real>,
    rms: Vec<Real>,
    limit: Vec<Option<Real>>,
}

impl Figure for Bars {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let top = self
            .peak
            .iter()
            .chain(&self.rms)
            .chain(self.limit.iter().flatten())
            .filter(|x| x.is_finite())
            .fold(0.0, |a: Real, b| a.max(*b))
            .max(1e-12)
            * 1.3;
        let mut c = ChartBuilder::on(root)
            .caption(&self.title, text(18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(80)
            .build_cartesian_2d(0.5..(self.peak.len() as Real + 0.5), 0.0..top)
            .map_err(|e| e.to_string())?;
        c.configure_mesh()
            .disable_x_mesh()
            .x_labels(self.peak.len())
            .x_label_formatter(&|x| format!("{}", x.round() as i64))
            .x_desc("actuator")
            .y_desc(format!("effort ({})", self.unit))
            .label_style(text(13))
            .axis_desc_style(text(14))
            .light_line_style(WHITE)
            .draw()
            .map_err(|e| e.to_string())?;
        let bar = |i: usize, k: Real, v: Real| {
            let x = i as Real + 1.0;
            Rectangle::new(
                [(x - 0.35 + 0.35 * k, 0.0), (x + 0.35 * k, v)],
                colour(k as usize).filled(),
            )
        };
        let finite = |v: &Real| v.is_finite();
        c.draw_series(
            (0..self.peak.len())
                .filter(|i| finite(&self.peak[*i]))
                .map(|i| bar(i, 0.0, self.peak[i])),
        )
        .map_err(|e| e.to_string())?
        .label("peak |tau|, all cases")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour(0).filled()));
        if self.rms.iter().any(finite) {
            c.draw_series(
                (0..self.rms.len())
                    .filter(|i| finite(&self.rms[*i]))
                    .map(|i| bar(i, 1.0, self.rms[i])),
            )
            .map_err(|e| e.to_string())?
            .label("largest RMS, trajectories")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], colour(1).filled()));
        }
        if self.limit.iter().any(Option::is_some) {
            let red = colour(3).stroke_width(3);
            c.draw_series(self.limit.iter().enumerate().filter_map(|(i, l)| {
                l.map(|l| {
                    let x = i as Real + 1.0;
                    PathElement::new(vec![(x - 0.45, l), (x + 0.45, l)], red)
                })
            }))
            .map_err(|e| e.to_string())?
            .label("force_limit")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red));
        }
        c.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font(text(13))
            .draw()
            .map_err(|e| e.to_string())
    }
}

/// `envelopes.png` and `.svg` of a sizing run.
pub fn envelope_plot(
    dir: &Path,
    workload: &Workload,
    summary: &RunSummary,
) -> Result<Vec<PathBuf>, PlotError> {
    let robot = &workload.robot;
    let n = robot.legs.len();
    let mut peak = vec![Real::NAN; n];
    let mut rms = vec![Real::NAN; n];
    for (c, env) in summary.envelopes.iter().enumerate() {
        if env.ok() == 0 {
            continue;
        }
        for i in 0..n {
            peak[i] = peak[i].max(env.actuators[i].peak_abs_tau);
            if matches!(summary.plan.cases[c].source, Source::Trajectory(_)) {
                rms[i] = rms[i].max(env.rms(i));
            }
        }
    }
    let bars = Bars {
        title: format!(
            "{}: actuator envelopes ({} cases)",
            workload.name,
            summary.envelopes.len()
        ),
        unit: robot.legs[0].kind.actuator().effort_unit().to_string(),
        peak,
        rms,
        limit: robot.legs.iter().map(|l| l.force_limit).collect(),
    };
    write_figure(dir, "envelopes", &bars)
}
