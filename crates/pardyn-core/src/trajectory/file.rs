//! `kind = "file"`: the states are given, one per row of a state file (CSV
//! or Parquet, the contract's columns, read by the workload's
//! [`DataFiles`](crate::files::DataFiles)).

use crate::files::{DataDir, NumericLayout};
use crate::math::Real;
use crate::model::reader::TableReader;
use crate::model::ModelError;
use crate::state::State;

/// The rows of a state file.
#[derive(Clone, Debug)]
pub(crate) struct FileStates {
    /// One state per row, as given (NaN and infinite values kept).
    pub states: Vec<State>,
    /// The `t` column, if the file has one.
    pub time: Option<Vec<Real>>,
}

impl FileStates {
    /// Reads `path` (relative to the workload's folder) and `rate` (required when the
    /// file has no `t` column, unused otherwise). Returns the states and the
    /// rate: the given one, else the mean rate of the `t` column
    /// `(rows - 1) / (t_last - t_first)` (0 if that is not a positive finite
    /// number).
    pub(crate) fn from_table(
        t: &mut TableReader<'_>,
        dir: &DataDir<'_>,
    ) -> Result<(Self, Real), ModelError> {
        let relative = t.string("path")?;
        let rate = t.optional_number("rate")?;
        if let Some(r) = rate {
            if r <= 0.0 {
                return Err(t.error("rate", format!("must be positive, found {r}")));
            }
        }
        let path = dir.join(relative);
        let table = dir
            .files
            .read_numeric(&path, &NumericLayout::states())
            .map_err(|e| t.error("path", e.to_string()))?;
        let states: Vec<State> = (0..table.rows)
            .map(|row| State::from_array(&std::array::from_fn(|c| table.columns[c][row])))
            .collect();
        if let Some(time) = &table.time {
            if let Some(row) = time.iter().position(|x| !x.is_finite()) {
                return Err(t.error(
                    "path",
                    format!(
                        "{}: row {}: the time `t` is not finite",
                        path.display(),
                        row + 1
                    ),
                ));
            }
            if let Some(row) = time.windows(2).position(|w| w[1] < w[0]) {
                return Err(t.error(
                    "path",
                    format!(
                        "{}: row {}: the time `t` goes back ({} after {})",
                        path.display(),
                        row + 2,
                        time[row + 1],
                        time[row]
                    ),
                ));
            }
        }
        let rate = match (rate, &table.time) {
            (Some(r), _) => r,
            (None, Some(time)) => mean_rate(time),
            (None, None) => {
                return Err(t.error(
                    "rate",
                    format!(
                        "missing; {} has no `t` column, so the sample rate (Hz) is needed",
                        path.display()
                    ),
                ))
            }
        };
        Ok((
            Self {
                states,
                time: table.time,
            },
            rate,
        ))
    }
}

/// `(rows - 1) / (t_last - t_first)`, or 0 if not positive and finite.
fn mean_rate(time: &[Real]) -> Real {
    match (time.first(), time.last()) {
        (Some(a), Some(b)) if time.len() > 1 => {
            let r = (time.len() - 1) as Real / (b - a);
            if r.is_finite() && r > 0.0 {
                r
            } else {
                0.0
            }
        }
        _ => 0.0,
    }
}
