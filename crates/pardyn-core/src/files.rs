//! The data files a workload names: the state file of a `kind = "file"`
//! trajectory and the force file of a simulation. They are tables (CSV or
//! Parquet), and the core links no table reader: whoever parses a workload
//! hands it a [`DataFiles`] that reads them. pardyn's own reads CSV and
//! Parquet; an embedding that needs neither passes [`NoDataFiles`].

use std::path::{Path, PathBuf};

use crate::math::Real;
use crate::state::State;

/// Which numeric columns a table file must, or may, have.
#[derive(Debug, Clone)]
pub struct NumericLayout {
    /// Column names.
    pub names: Vec<String>,
    /// Unit of each column, written to field metadata of passed-through columns.
    pub units: Vec<String>,
    /// The first `required` names must be present; the others default to 0.
    pub required: usize,
    /// What such a file is, for messages ("a state file").
    pub what: &'static str,
    /// Read empty cells and nulls of the layout's columns as NaN (an
    /// effort file written by `pardyn inverse` has null efforts where a
    /// sample failed) instead of refusing them.
    pub missing_as_nan: bool,
}

impl NumericLayout {
    /// The contract's state file: all 18 state columns.
    pub fn states() -> Self {
        Self::new(&State::COLUMNS, &State::UNITS, 18, "a state file")
    }

    /// A state file for direct dynamics: pose and twist required, the
    /// acceleration columns (which are then outputs) optional.
    pub fn motion_states() -> Self {
        Self::new(
            &State::COLUMNS,
            &State::UNITS,
            12,
            "a state file for direct dynamics",
        )
    }

    /// A layout of the given columns.
    pub fn new(names: &[&str], units: &[&str], required: usize, what: &'static str) -> Self {
        Self {
            names: names.iter().map(|s| s.to_string()).collect(),
            units: units.iter().map(|s| s.to_string()).collect(),
            required,
            what,
            missing_as_nan: false,
        }
    }

    /// The same layout with empty cells and nulls read as NaN.
    pub fn missing_as_nan(mut self) -> Self {
        self.missing_as_nan = true;
        self
    }
}

/// A table file's numeric columns, read into memory.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericColumns {
    /// Number of rows.
    pub rows: usize,
    /// The layout's columns in its order, each `rows` long (zeros where an
    /// optional column is absent).
    pub columns: Vec<Vec<Real>>,
    /// The time column `t`, if the file has one.
    pub time: Option<Vec<Real>>,
}

/// Why a data file could not be read; its message names the file.
pub type DataFileError = Box<dyn std::error::Error + Send + Sync>;

/// Reads the numeric columns of a table file.
pub trait DataFiles {
    /// The columns of `layout` (and `t`) of the file at `path`.
    fn read_numeric(
        &self,
        path: &Path,
        layout: &NumericLayout,
    ) -> Result<NumericColumns, DataFileError>;
}

/// A [`DataFiles`] that reads nothing: for embeddings whose workloads name
/// no data file.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoDataFiles;

impl DataFiles for NoDataFiles {
    fn read_numeric(
        &self,
        path: &Path,
        _: &NumericLayout,
    ) -> Result<NumericColumns, DataFileError> {
        Err(format!(
            "{}: this program reads no data files (the core was given `NoDataFiles`)",
            path.display()
        )
        .into())
    }
}

/// Where a workload's relative data-file paths point, and what reads them.
#[derive(Clone, Copy)]
pub struct DataDir<'a> {
    /// The workload file's folder.
    pub base: &'a Path,
    /// The reader.
    pub files: &'a dyn DataFiles,
}

impl DataDir<'_> {
    /// `relative` resolved against the workload's folder.
    pub fn join(&self, relative: &str) -> PathBuf {
        self.base.join(relative)
    }
}

/// A plain CSV reader for the core's own tests (pardyn's reader, with
/// Parquet and every rule of the contract, lives in the `pardyn` crate).
#[cfg(test)]
pub(crate) struct CsvFiles;

#[cfg(test)]
impl DataFiles for CsvFiles {
    fn read_numeric(
        &self,
        path: &Path,
        layout: &NumericLayout,
    ) -> Result<NumericColumns, DataFileError> {
        let named = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
        let mut reader = csv::Reader::from_path(path).map_err(|e| named(&e))?;
        let header: Vec<String> = reader.headers()?.iter().map(str::to_string).collect();
        let index = |name: &str| header.iter().position(|h| h == name);
        let at: Vec<Option<usize>> = layout.names.iter().map(|n| index(n)).collect();
        let t = index("t");
        let (mut columns, mut time) = (vec![Vec::new(); at.len()], Vec::new());
        for record in reader.records() {
            let record = record?;
            let value = |i: usize| record[i].trim().parse::<Real>();
            for (column, i) in columns.iter_mut().zip(&at) {
                column.push(match i {
                    Some(i) => value(*i)?,
                    None => 0.0,
                });
            }
            if let Some(i) = t {
                time.push(value(i)?);
            }
        }
        Ok(NumericColumns {
            rows: columns[0].len(),
            columns,
            time: t.map(|_| time),
        })
    }
}
