//! The error type of the I/O layer.

use std::path::PathBuf;

use arrow::datatypes::DataType;
use arrow::error::ArrowError;
use parquet::errors::ParquetError;

/// An error reading a state file or writing a table.
///
/// Every variant's message starts with the file's path; data errors also name
/// the 1-based data row (for CSV also the 1-based line the record starts on)
/// and the column. The messages are self-contained: the underlying error's
/// message is part of it, so the underlying error is kept in a field, not
/// repeated as [`std::error::Error::source`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IoError {
    /// An operating-system I/O error on `path`.
    #[error("{}: {action}: {error}", path.display())]
    Io {
        /// The file concerned (for writes, the final output path).
        path: PathBuf,
        /// What was being done, e.g. "cannot open".
        action: &'static str,
        /// The underlying error.
        error: std::io::Error,
    },

    /// A state file whose extension is neither `.csv` nor `.parquet`.
    #[error("{}: unknown state file format (use .csv or .parquet)", path.display())]
    UnknownStateFormat {
        /// The file concerned.
        path: PathBuf,
    },

    /// An output path whose extension is neither `.csv` nor `.parquet`.
    #[error("{}: unknown output format (use .csv or .parquet)", path.display())]
    UnknownOutputFormat {
        /// The file concerned.
        path: PathBuf,
    },

    /// An empty state file: no header row (CSV) or no bytes at all (Parquet).
    #[error(
        "{}: the file is empty (a state file needs a header row naming its columns)",
        path.display()
    )]
    Empty {
        /// The file concerned.
        path: PathBuf,
    },

    /// A state column missing from a state file.
    #[error(
        "{}: missing column `{column}` ({what} needs {needs})",
        path.display()
    )]
    MissingColumn {
        /// The file concerned.
        path: PathBuf,
        /// The first missing state column, in contract order.
        column: String,
        /// What kind of file it is.
        what: &'static str,
        /// The columns it needs.
        needs: String,
    },

    /// Two columns of a state file with the same name.
    #[error(
        "{}: column `{column}` appears more than once (columns {first} and {second})",
        path.display()
    )]
    DuplicateColumn {
        /// The file concerned.
        path: PathBuf,
        /// The repeated name.
        column: String,
        /// 1-based position of its first occurrence.
        first: usize,
        /// 1-based position of its second occurrence.
        second: usize,
    },

    /// A CSV cell of a numeric column (a state column or `t`) that is not a number.
    #[error(
        "{}: row {row}, column `{column}`: {} is not a number (line {line})",
        path.display(),
        describe_cell(value)
    )]
    NotANumber {
        /// The file concerned.
        path: PathBuf,
        /// 1-based data row (the header is not counted).
        row: u64,
        /// 1-based line of the file on which the record starts.
        line: u64,
        /// The column's name.
        column: String,
        /// The cell's text (trimmed).
        value: String,
    },

    /// A CSV record with a different number of fields than the header.
    #[error(
        "{}: row {row} has {fields} fields, the header has {expected} (line {line})",
        path.display()
    )]
    RaggedRow {
        /// The file concerned.
        path: PathBuf,
        /// 1-based data row (the header is not counted).
        row: u64,
        /// 1-based line of the file on which the record starts.
        line: u64,
        /// Number of fields in the record.
        fields: usize,
        /// Number of fields in the header.
        expected: usize,
    },

    /// A CSV cell that is not valid UTF-8.
    #[error(
        "{}: row {row}, column `{column}`: the cell is not valid UTF-8 (line {line})",
        path.display()
    )]
    InvalidUtf8 {
        /// The file concerned.
        path: PathBuf,
        /// 1-based data row (the header is not counted).
        row: u64,
        /// 1-based line of the file on which the record starts.
        line: u64,
        /// The column's name.
        column: String,
    },

    /// A CSV header field that is not valid UTF-8.
    #[error(
        "{}: header field {index} is not valid UTF-8 (line {line})",
        path.display()
    )]
    HeaderNotUtf8 {
        /// The file concerned.
        path: PathBuf,
        /// 1-based position of the field in the header.
        index: usize,
        /// 1-based line of the header.
        line: u64,
    },

    /// A CSV text column too large to pass through (more than 2 GiB of text).
    #[error(
        "{}: column `{column}` holds more than 2 GiB of text, too much to pass through",
        path.display()
    )]
    TooLarge {
        /// The file concerned.
        path: PathBuf,
        /// The column's name.
        column: String,
    },

    /// A null value in a Parquet state column (or `t`).
    #[error(
        "{}: row {row}, column `{column}`: null value (state columns and `t` must not have nulls)",
        path.display()
    )]
    NullValue {
        /// The file concerned.
        path: PathBuf,
        /// 1-based data row.
        row: u64,
        /// The column's name.
        column: String,
    },

    /// A Parquet state column (or `t`) whose type is not a float or integer type.
    #[error(
        "{}: column `{column}` has type {data_type}; state columns and `t` must have a float or integer type",
        path.display()
    )]
    UnsupportedStateType {
        /// The file concerned.
        path: PathBuf,
        /// The column's name.
        column: String,
        /// Its Arrow type.
        data_type: DataType,
    },

    /// An output column whose type cannot be written as CSV text.
    #[error(
        "{}: column `{column}` has type {data_type}, which cannot be written to CSV",
        path.display()
    )]
    UnsupportedCsvType {
        /// The file concerned.
        path: PathBuf,
        /// The column's name.
        column: String,
        /// Its Arrow type.
        data_type: DataType,
    },

    /// A batch given to a [`TableWriter`](super::TableWriter) that does not
    /// match the schema it was created with.
    #[error("{}: batch does not match the output schema: {detail}", path.display())]
    SchemaMismatch {
        /// The output file.
        path: PathBuf,
        /// What differs.
        detail: String,
    },

    /// A [`TableWriter`](super::TableWriter) used after one of its calls failed.
    #[error(
        "{}: an earlier error stopped this writer; the file was not written",
        path.display()
    )]
    WriterFailed {
        /// The output file.
        path: PathBuf,
    },

    /// An error from the CSV library.
    #[error("{}: {error}", path.display())]
    Csv {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        error: csv::Error,
    },

    /// Two files that must be row-aligned (states and efforts) of different
    /// lengths.
    #[error(
        "{}: it ends after {rows} rows but {} has more: the two files must be row-aligned",
        path.display(),
        other.display()
    )]
    RowMismatch {
        /// The shorter file.
        path: PathBuf,
        /// Its rows.
        rows: u64,
        /// The longer file.
        other: PathBuf,
    },

    /// A folder given as a dataset that cannot be read as one table.
    #[error("{}: {detail}", path.display())]
    Dataset {
        /// The folder, or the part file concerned.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },

    /// A Parquet file so damaged that its decoder gave up.
    #[error("{}: the Parquet file is damaged and cannot be decoded ({detail})", path.display())]
    Damaged {
        /// The file concerned.
        path: PathBuf,
        /// What the decoder said.
        detail: String,
    },

    /// An error from the Parquet library.
    #[error("{}: {error}", path.display())]
    Parquet {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        error: ParquetError,
    },

    /// An error from the Arrow library.
    #[error("{}: {error}", path.display())]
    Arrow {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        error: ArrowError,
    },
}

/// How a bad cell is shown in a message: quoted, shortened when long.
fn describe_cell(value: &str) -> String {
    const MAX_CHARS: usize = 40;
    if value.is_empty() {
        return "an empty cell".to_string();
    }
    let mut shown: String = value.chars().take(MAX_CHARS).collect();
    if shown.len() < value.len() {
        shown.push_str("...");
    }
    format!("`{shown}`")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_description() {
        assert_eq!(describe_cell("abc"), "`abc`");
        assert_eq!(describe_cell(""), "an empty cell");
        let long = "x".repeat(100);
        assert_eq!(describe_cell(&long), format!("`{}...`", "x".repeat(40)));
    }

    #[test]
    fn errors_are_send_sync_and_small() {
        fn assert_send_sync<T: Send + Sync + 'static>() {}
        assert_send_sync::<IoError>();
        assert!(std::mem::size_of::<IoError>() <= 128);
    }
}
