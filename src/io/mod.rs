//! File I/O: reading state files and writing result tables.
//!
//! - [`read_states`] reads a CSV or Parquet state file (see
//!   `docs/robot-format.md`, "State file") into a [`StateTable`]: the 18 state
//!   columns as `f64`, the optional time column `t`, and every input column as
//!   Arrow arrays to pass through into outputs.
//! - [`TableWriter`] writes Arrow record batches to CSV or Parquet, atomically
//!   (a temporary file in the same directory, renamed into place when complete)
//!   and, for Parquet, with units in field metadata and [`Provenance`] in the
//!   file's key-value metadata.
//! - [`PartWriter`] writes them as a folder of Parquet part files of a
//!   bounded number of rows, for tables too long for one file's footer.
//!
//! The format is chosen by the file's extension, `.csv` or `.parquet`
//! (case-insensitive). Every error is an [`IoError`] whose message names the
//! file and, for data errors, the row and the column.

mod error;
mod parts;
mod states;
mod writer;

pub use error::IoError;
pub use pardyn_core::files::NumericLayout;
pub use parts::PartWriter;
pub use states::{
    read_aligned_pieces, read_numeric, read_numeric_pieces, read_states, read_states_with,
    AlignedPieces, NumericPieces, NumericTable, StateTable, PIECE_ROWS, STATE_COLUMNS, STATE_UNITS,
    TIME_COLUMN, TIME_UNIT,
};
pub use writer::{
    field_with_unit, sha256_hex, write_batch, Codec, Provenance, TableOptions, TableWriter,
    UNIT_KEY,
};

use std::path::Path;

use pardyn_core::files::{DataFileError, DataFiles, NumericColumns};

/// The data files of workloads read as CSV or Parquet by [`read_numeric`]:
/// what pardyn hands the core when it parses a workload.
#[derive(Clone, Copy, Debug, Default)]
pub struct TableFiles;

impl DataFiles for TableFiles {
    fn read_numeric(
        &self,
        path: &Path,
        layout: &NumericLayout,
    ) -> Result<NumericColumns, DataFileError> {
        let table = read_numeric(path, layout)?;
        Ok(NumericColumns {
            rows: table.rows,
            columns: table.columns,
            time: table.time,
        })
    }
}

/// True if `path` names a CSV file (by its extension, case-insensitive).
pub fn is_csv(path: &Path) -> bool {
    Format::of(path) == Some(Format::Csv)
}

/// A table file format, chosen by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Csv,
    Parquet,
}

impl Format {
    /// The format named by `path`'s extension (`.csv` / `.parquet`,
    /// case-insensitive), if any.
    fn of(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?;
        if ext.eq_ignore_ascii_case("csv") {
            Some(Format::Csv)
        } else if ext.eq_ignore_ascii_case("parquet") {
            Some(Format::Parquet)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_by_extension_is_case_insensitive() {
        assert_eq!(Format::of(Path::new("a/b.csv")), Some(Format::Csv));
        assert_eq!(Format::of(Path::new("B.CSV")), Some(Format::Csv));
        assert_eq!(Format::of(Path::new("x.Parquet")), Some(Format::Parquet));
        assert_eq!(Format::of(Path::new("x.txt")), None);
        assert_eq!(Format::of(Path::new("csv")), None);
        assert_eq!(Format::of(Path::new("x.csv.gz")), None);
    }
}
