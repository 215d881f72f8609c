//! Plots next to the outputs, each as PNG and SVG, drawn with plotters:
//! time series of a simulation (`series`), the envelope bar chart of a
//! sizing run (`bars`), a heatmap slice of a workspace sweep
//! (`heatmap`), slices of its capacity map (`capacity`) and the Pareto
//! front of a design study (`designs`).
//!
//! Text is drawn with the DejaVu Sans font bundled in `assets/fonts/`
//! (registered with plotters' ab_glyph text renderer), so the figures look
//! the same on a machine without system fonts. Every file is drawn under a
//! hidden temporary name and renamed when complete.

mod bars;
mod capacity;
mod designs;
mod heatmap;
mod series;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

pub use bars::envelope_plot;
pub use capacity::{capacity_plots, capacity_slices};
pub use designs::design_plot;
pub use heatmap::{workspace_plots, workspace_slices, HeatmapSlice};
pub use series::{simulation_plots, Chart, Series};

/// Pixel size of every figure.
pub const SIZE: (u32, u32) = (900, 560);

/// The font family every text uses (the bundled font is registered under it).
const FAMILY: &str = "sans-serif";

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// plotters failed to draw.
    #[error("{path}: cannot draw the plot: {message}")]
    Draw {
        /// The plot file.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
    /// The file could not be written or renamed.
    #[error("{path}: cannot write the plot")]
    Io {
        /// The plot file.
        path: PathBuf,
        /// The cause.
        #[source]
        error: std::io::Error,
    },
    /// The data to plot could not be read.
    #[error("{path}: cannot read the data to plot: {message}")]
    Read {
        /// The data file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// Registers the bundled font once.
fn font_ready() -> Result<(), String> {
    static READY: OnceLock<Result<(), String>> = OnceLock::new();
    READY
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
                .map_err(|_| "the bundled font cannot be read".to_string())
        })
        .clone()
}

/// A colour per series: the Tableau 10 palette (distinct, colour-blind aware).
pub fn colour(i: usize) -> RGBColor {
    const PALETTE: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// A text style of the bundled font.
fn text(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// Something drawn on any plotters backend.
pub(crate) trait Figure {
    /// Draws onto `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Draws `figure` into `dir/stem.png` and `dir/stem.svg`, each under a
/// temporary name first. Returns both paths.
pub(crate) fn write_figure(
    dir: &Path,
    stem: &str,
    figure: &impl Figure,
) -> Result<Vec<PathBuf>, PlotError> {
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let draw_error = |path: &Path, message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    font_ready().map_err(|m| draw_error(&png, m))?;
    let pid = std::process::id();
    // The temporary keeps the extension last: the PNG encoder goes by it.
    let png_tmp = dir.join(format!(".{stem}.tmp-{pid}.png"));
    let result = (|| {
        let root = BitMapBackend::new(&png_tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        figure.draw(&root)?;
        root.present().map_err(|e| e.to_string())
    })();
    if let Err(m) = result {
        let _ = std::fs::remove_file(&png_tmp);
        return Err(draw_error(&png, m));
    }
    std::fs::rename(&png_tmp, &png).map_err(|error| PlotError::Io {
        path: png.clone(),
        error,
    })?;
    let mut text_svg = String::new();
    {
        let root = SVGBackend::with_string(&mut text_svg, SIZE).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| draw_error(&svg, e.to_string()))?;
        figure.draw(&root).map_err(|m| draw_error(&svg, m))?;
        root.present()
            .map_err(|e| draw_error(&svg, e.to_string()))?;
    }
    let svg_tmp = dir.join(format!(".{stem}.svg.tmp-{pid}"));
    let io = |error| PlotError::Io {
        path: svg.clone(),
        error,
    };
    std::fs::write(&svg_tmp, text_svg).map_err(io)?;
    std::fs::rename(&svg_tmp, &svg).map_err(io)?;
    Ok(vec![png, svg])
}
