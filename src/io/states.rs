//! Reading state files (CSV or Parquet) into a [`StateTable`].

use std::collections::HashMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow::array::{Array, ArrayRef, Float64Array, StringBuilder};
use arrow::compute::{cast, concat_batches};
use arrow::datatypes::{DataType, Field, Schema, SchemaRef};
use arrow::error::ArrowError;
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::{
    ArrowReaderMetadata, ParquetRecordBatchReader, ParquetRecordBatchReaderBuilder,
};
use parquet::arrow::ProjectionMask;
use parquet::errors::ParquetError;
use rayon::prelude::*;

use super::error::IoError;
use super::writer::{field_with_unit, UNIT_KEY};
use super::Format;
use crate::files::NumericLayout;
use crate::state::State;

/// The 18 state columns in contract order.
pub const STATE_COLUMNS: [&str; 18] = State::COLUMNS;

/// The SI unit of each state column, in the order of [`STATE_COLUMNS`].
pub const STATE_UNITS: [&str; 18] = State::UNITS;

/// The name of the optional time column.
pub const TIME_COLUMN: &str = "t";

/// The unit of the time column.
pub const TIME_UNIT: &str = "s";

/// A table file's numeric columns, read into memory.
#[derive(Debug, Clone)]
pub struct NumericTable {
    /// Number of rows.
    pub rows: usize,
    /// The layout's columns in its order, each `rows` long (zeros where an
    /// optional column is absent).
    pub columns: Vec<Vec<f64>>,
    /// `t` if the file has it.
    pub time: Option<Vec<f64>>,
    /// Every input column as Arrow arrays, in file order (see [`StateTable`]).
    pub passthrough: RecordBatch,
    /// Rows with an empty cell or a null in one of the layout's required
    /// columns (read as NaN where the layout allows it, see
    /// [`NumericLayout::missing_as_nan`]); empty if there are none.
    pub missing: Vec<bool>,
}

impl NumericTable {
    /// True if row `row` has a missing value in one of the layout's columns.
    pub fn is_missing(&self, row: usize) -> bool {
        self.missing.get(row).copied().unwrap_or(false)
    }

    /// Takes the first `n` rows (all, if there are fewer) out of `self`.
    pub fn split_to(&mut self, n: usize) -> NumericTable {
        let n = n.min(self.rows);
        let rest = self.rows - n;
        let head = NumericTable {
            rows: n,
            columns: self
                .columns
                .iter_mut()
                .map(|c| {
                    let tail = c.split_off(n.min(c.len()));
                    std::mem::replace(c, tail)
                })
                .collect(),
            time: self.time.as_mut().map(|t| {
                let tail = t.split_off(n.min(t.len()));
                std::mem::replace(t, tail)
            }),
            passthrough: self.passthrough.slice(0, n),
            missing: {
                let tail = self.missing.split_off(n.min(self.missing.len()));
                std::mem::replace(&mut self.missing, tail)
            },
        };
        self.passthrough = self.passthrough.slice(n, rest);
        self.rows = rest;
        head
    }
}

/// Two sources read in step ([`read_aligned_pieces`]): each item is a
/// piece of each with the same rows, whatever pieces the two files come
/// in. A source with fewer rows than the other is an error once it ends.
pub struct AlignedPieces {
    sources: [NumericPieces; 2],
    paths: [PathBuf; 2],
    held: [Option<NumericTable>; 2],
    rows: [u64; 2],
    started: bool,
}

/// `first` and `second` (by the rules of [`read_numeric`], with their own
/// layouts) read in step, pieces of at most `rows` rows.
pub fn read_aligned_pieces(
    first: (&Path, &NumericLayout),
    second: (&Path, &NumericLayout),
    rows: usize,
) -> Result<AlignedPieces, IoError> {
    Ok(AlignedPieces {
        sources: [
            read_numeric_pieces(first.0, first.1, rows)?,
            read_numeric_pieces(second.0, second.1, rows)?,
        ],
        paths: [first.0.to_path_buf(), second.0.to_path_buf()],
        held: [None, None],
        rows: [0, 0],
        started: false,
    })
}

impl AlignedPieces {
    /// The first source's row count, where its footers tell.
    pub fn total_rows(&self) -> Option<u64> {
        self.sources[0].total_rows()
    }

    /// A piece of source `k` with rows left, or `None` once it has none.
    fn fill(&mut self, k: usize) -> Result<bool, IoError> {
        while self.held[k].as_ref().is_none_or(|t| t.rows == 0) {
            match self.sources[k].next() {
                Some(piece) => {
                    let piece = piece?;
                    // Keep an empty first piece: it carries the columns.
                    let keep_empty = !self.started && self.held[k].is_none();
                    self.held[k] = Some(piece);
                    if keep_empty && self.held[k].as_ref().is_some_and(|t| t.rows == 0) {
                        return Ok(true);
                    }
                }
                None => return Ok(false),
            }
        }
        Ok(true)
    }
}

impl Iterator for AlignedPieces {
    type Item = Result<(NumericTable, NumericTable), IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        let step = (|| {
            let more = [self.fill(0)?, self.fill(1)?];
            let left =
                |k: usize, held: &[Option<NumericTable>; 2]| held[k].as_ref().map_or(0, |t| t.rows);
            match more {
                [false, false] => return Ok(None),
                [true, true] => {}
                _ => {
                    let (short, long) = if more[0] { (1, 0) } else { (0, 1) };
                    return Err(IoError::RowMismatch {
                        path: self.paths[short].clone(),
                        rows: self.rows[short],
                        other: self.paths[long].clone(),
                    });
                }
            }
            let n = left(0, &self.held).min(left(1, &self.held));
            if n == 0 && self.started {
                return Ok(None);
            }
            self.started = true;
            let pieces = [0, 1].map(|k| {
                self.rows[k] += n as u64;
                self.held[k].as_mut().map(|t| t.split_to(n))
            });
            match pieces {
                [Some(a), Some(b)] => Ok(Some((a, b))),
                _ => Ok(None),
            }
        })();
        step.transpose()
    }
}

/// Reads a CSV or Parquet file with the numeric columns of `layout`, by the
/// same rules as [`read_states`].
pub fn read_numeric(path: &Path, layout: &NumericLayout) -> Result<NumericTable, IoError> {
    if path.is_dir() {
        return read_dataset(path, layout);
    }
    match Format::of(path) {
        Some(Format::Csv) => read_csv(path, layout),
        Some(Format::Parquet) => read_parquet(path, layout),
        None => Err(IoError::UnknownStateFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// A folder of Parquet part files (flat, or Hive-partitioned as `--shard`
/// writes) read as one table: every `.parquet` file below it, names that
/// start with `.` or `_` skipped (as pyarrow and Spark do), in natural path
/// order (runs of digits compared as numbers, so `shard=2` comes before
/// `shard=10`). Every part must have the same columns.
fn read_dataset(dir: &Path, layout: &NumericLayout) -> Result<NumericTable, IoError> {
    // The pieces check every part's columns against the first's.
    let mut pieces = read_numeric_pieces(dir, layout, PIECE_ROWS)?;
    let mut whole = pieces.next().ok_or_else(|| IoError::Dataset {
        path: dir.to_path_buf(),
        detail: "no .parquet file in this folder or below it".into(),
    })??;
    let schema = whole.passthrough.schema();
    let mut batches = vec![whole.passthrough.clone()];
    for piece in pieces {
        let piece = piece?;
        if !(whole.missing.is_empty() && piece.missing.is_empty()) {
            let mut more = piece.missing;
            more.resize(piece.rows, false);
            whole.missing.resize(whole.rows, false);
            whole.missing.extend(more);
        }
        whole.rows += piece.rows;
        for (c, more) in whole.columns.iter_mut().zip(piece.columns) {
            c.extend(more);
        }
        if let (Some(t), Some(more)) = (whole.time.as_mut(), piece.time) {
            t.extend(more);
        }
        batches.push(piece.passthrough);
    }
    whole.passthrough = concat_batches(&schema, &batches).map_err(arrow_error(dir))?;
    Ok(whole)
}

/// Every `.parquet` file below `dir` (names that start with `.` or `_`
/// skipped), in natural path order.
fn dataset_parts(dir: &Path) -> Result<Vec<PathBuf>, IoError> {
    fn parts_under(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), IoError> {
        let entries = std::fs::read_dir(dir).map_err(io_error(dir, "cannot read the folder"))?;
        for entry in entries {
            let path = entry
                .map_err(io_error(dir, "cannot read the folder"))?
                .path();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            if name.is_none_or(|n| n.starts_with('.') || n.starts_with('_')) {
                continue;
            }
            if path.is_dir() {
                parts_under(&path, out)?;
            } else if Format::of(&path) == Some(Format::Parquet) {
                out.push(path);
            }
        }
        Ok(())
    }
    let mut parts = Vec::new();
    parts_under(dir, &mut parts)?;
    parts.sort_by(|a, b| natural_order(&a.to_string_lossy(), &b.to_string_lossy()));
    Ok(parts)
}

/// Orders paths as people read them: runs of digits compare as numbers.
fn natural_order(a: &str, b: &str) -> std::cmp::Ordering {
    fn runs(s: &str) -> Vec<(bool, &str)> {
        let mut out = Vec::new();
        let mut start = 0;
        let bytes = s.as_bytes();
        for i in 1..=bytes.len() {
            if i == bytes.len() || bytes[i].is_ascii_digit() != bytes[start].is_ascii_digit() {
                out.push((bytes[start].is_ascii_digit(), &s[start..i]));
                start = i;
            }
        }
        out
    }
    fn key((digits, run): (bool, &str)) -> (u8, usize, &str, usize) {
        if digits {
            let trimmed = run.trim_start_matches('0');
            (0, trimmed.len(), trimmed, run.len())
        } else {
            (1, 0, run, 0)
        }
    }
    runs(a)
        .into_iter()
        .map(key)
        .cmp(runs(b).into_iter().map(key))
}

/// A state file read into memory.
#[derive(Debug, Clone)]
pub struct StateTable {
    /// Number of rows.
    pub rows: usize,
    /// The 18 state columns (contract order), each `rows` long. NaN/inf are
    /// kept as they are (the engine gives those samples status `non_finite`).
    pub columns: [Vec<f64>; 18],
    /// `t` if the file has it.
    pub time: Option<Vec<f64>>,
    /// Every input column (including the state ones and t) as Arrow arrays,
    /// in file order, to pass through into outputs.
    ///
    /// From CSV, the state columns and `t` are `Float64` and every other
    /// column is `Utf8`, holding the cell text as it appears in the file.
    /// From Parquet, every column keeps its type and field metadata. Either
    /// way the state columns and `t` carry their unit under the field
    /// metadata key [`UNIT_KEY`] (unless a Parquet field already has one);
    /// schema-level metadata of the input is not carried.
    pub passthrough: RecordBatch,
    /// Rows with a missing state value (see [`NumericTable::missing`]).
    pub missing: Vec<bool>,
}

impl StateTable {
    /// The values of the state column `name` (one of [`STATE_COLUMNS`]), or
    /// `None` if `name` is not a state column.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        STATE_COLUMNS
            .iter()
            .position(|c| *c == name)
            .map(|k| self.columns[k].as_slice())
    }
}

/// Reads a CSV (header row required, comma separated, `nan`, `NaN`, `inf`,
/// `-inf`, `infinity` accepted case-insensitively as non-finite numbers;
/// surrounding whitespace trimmed) or Parquet state file (state columns may
/// be any float or integer type; nulls in a state column are an error naming
/// the row and column) chosen by extension (.csv / .parquet,
/// case-insensitive). Unknown extension: error. Empty file / no header:
/// error. Zero data rows is allowed (rows = 0).
///
/// Columns may come in any order; columns other than the state columns and
/// `t` are only passed through. `t`, when present, must be numeric like the
/// state columns. Column names must be unique (CSV header names are trimmed).
pub fn read_states(path: &Path) -> Result<StateTable, IoError> {
    read_states_with(path, &NumericLayout::states())
}

/// Reads a state file whose layout may leave some state columns optional
/// (see [`NumericLayout::motion_states`]); absent ones are zeros.
pub fn read_states_with(path: &Path, layout: &NumericLayout) -> Result<StateTable, IoError> {
    read_numeric(path, layout).map(StateTable::from)
}

impl From<NumericTable> for StateTable {
    /// A table read with [`NumericLayout::states`] (or a layout of the
    /// same 18 columns).
    fn from(table: NumericTable) -> Self {
        let mut columns = table.columns.into_iter();
        StateTable {
            rows: table.rows,
            columns: std::array::from_fn(|_| columns.next().unwrap_or_default()),
            time: table.time,
            passthrough: table.passthrough,
            missing: table.missing,
        }
    }
}

/// What a column of a state file is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    /// Column `k` of the layout.
    State(usize),
    /// The time column.
    Time,
    /// Any other column (passed through only).
    Other,
}

/// Assigns each column its role; checks for duplicate and missing columns.
fn assign_roles<S: AsRef<str>>(
    path: &Path,
    names: &[S],
    layout: &NumericLayout,
) -> Result<Vec<Role>, IoError> {
    let mut seen: HashMap<&str, usize> = HashMap::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        let name = name.as_ref();
        if let Some(first) = seen.insert(name, i) {
            return Err(IoError::DuplicateColumn {
                path: path.to_path_buf(),
                column: name.to_string(),
                first: first + 1,
                second: i + 1,
            });
        }
    }
    if let Some(missing) = layout.names[..layout.required]
        .iter()
        .find(|c| !seen.contains_key(c.as_str()))
    {
        return Err(IoError::MissingColumn {
            path: path.to_path_buf(),
            column: missing.clone(),
            what: layout.what,
            needs: layout.names[..layout.required].join(" "),
        });
    }
    Ok(names
        .iter()
        .map(|name| {
            let name = name.as_ref();
            if name == TIME_COLUMN {
                Role::Time
            } else {
                layout
                    .names
                    .iter()
                    .position(|c| c == name)
                    .map_or(Role::Other, Role::State)
            }
        })
        .collect())
}

/// The field of a numeric column read from CSV, with its unit.
fn numeric_field(name: &str, role: Role, layout: &NumericLayout) -> Field {
    let unit = match role {
        Role::State(k) => layout.units[k].as_str(),
        _ => TIME_UNIT,
    };
    field_with_unit(name, DataType::Float64, false, unit)
}

fn io_error<'a>(
    path: &'a Path,
    action: &'static str,
) -> impl FnOnce(std::io::Error) -> IoError + 'a {
    move |error| IoError::Io {
        path: path.to_path_buf(),
        action,
        error,
    }
}

fn arrow_error(path: &Path) -> impl FnOnce(ArrowError) -> IoError + '_ {
    move |error| IoError::Arrow {
        path: path.to_path_buf(),
        error,
    }
}

fn parquet_error(path: &Path) -> impl FnOnce(ParquetError) -> IoError + '_ {
    move |error| IoError::Parquet {
        path: path.to_path_buf(),
        error,
    }
}

/// Parses one numeric CSV cell: trimmed, Rust float syntax, which includes
/// `nan`, `inf`, `infinity` (any case, optionally signed).
fn parse_number(cell: &[u8]) -> Result<f64, String> {
    match std::str::from_utf8(cell) {
        Ok(text) => {
            let text = text.trim();
            text.parse::<f64>().map_err(|_| text.to_string())
        }
        Err(_) => Err(String::from_utf8_lossy(cell).trim().to_string()),
    }
}

/// Where a column's values go while reading CSV.
enum Sink {
    State(usize),
    Time,
    Text(StringBuilder),
}

fn read_csv(path: &Path, layout: &NumericLayout) -> Result<NumericTable, IoError> {
    CsvPieces::open(path, layout)?
        .next_piece(usize::MAX)?
        .ok_or_else(|| IoError::Empty {
            path: path.to_path_buf(),
        })
}

/// An open CSV state file: its header read, its rows read a piece at a
/// time.
struct CsvPieces {
    path: PathBuf,
    layout: NumericLayout,
    reader: csv::Reader<File>,
    record: csv::ByteRecord,
    names: Vec<String>,
    roles: Vec<Role>,
    sinks: Vec<Sink>,
    /// Data rows read so far.
    row: u64,
    yielded: bool,
    done: bool,
}

impl CsvPieces {
    fn open(path: &Path, layout: &NumericLayout) -> Result<Self, IoError> {
        let file = File::open(path).map_err(io_error(path, "cannot open"))?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(file);
        let mut record = csv::ByteRecord::new();
        let csv_error = |error| IoError::Csv {
            path: path.to_path_buf(),
            error,
        };
        if !reader.read_byte_record(&mut record).map_err(csv_error)? {
            return Err(IoError::Empty {
                path: path.to_path_buf(),
            });
        }
        let header_line = record.position().map_or(1, |p| p.line());
        let mut names = Vec::with_capacity(record.len());
        for (i, field) in record.iter().enumerate() {
            let name = std::str::from_utf8(field).map_err(|_| IoError::HeaderNotUtf8 {
                path: path.to_path_buf(),
                index: i + 1,
                line: header_line,
            })?;
            names.push(name.trim().to_string());
        }
        let roles = assign_roles(path, &names, layout)?;
        let sinks = roles
            .iter()
            .map(|role| match *role {
                Role::State(k) => Sink::State(k),
                Role::Time => Sink::Time,
                Role::Other => Sink::Text(StringBuilder::new()),
            })
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            layout: layout.clone(),
            reader,
            record,
            names,
            roles,
            sinks,
            row: 0,
            yielded: false,
            done: false,
        })
    }

    /// The next piece of at most `max_rows` rows; `None` once every row was
    /// given (the first piece is given even if it has no rows).
    fn next_piece(&mut self, max_rows: usize) -> Result<Option<NumericTable>, IoError> {
        if self.done {
            return Ok(None);
        }
        let path = self.path.clone();
        let csv_error = |error| IoError::Csv {
            path: path.clone(),
            error,
        };
        let ncols = self.names.len();
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); self.layout.names.len()];
        let mut time: Vec<f64> = Vec::new();
        let mut missing: Vec<bool> = Vec::new();
        let mut rows = 0;
        while rows < max_rows {
            if !self
                .reader
                .read_byte_record(&mut self.record)
                .map_err(csv_error)?
            {
                self.done = true;
                break;
            }
            self.row += 1;
            rows += 1;
            let (row, record) = (self.row, &self.record);
            let line = record.position().map_or(0, |p| p.line());
            if record.len() != ncols {
                return Err(IoError::RaggedRow {
                    path: path.clone(),
                    row,
                    line,
                    fields: record.len(),
                    expected: ncols,
                });
            }
            for ((cell, sink), name) in record.iter().zip(self.sinks.iter_mut()).zip(&self.names) {
                let target = match sink {
                    Sink::State(k) => &mut columns[*k],
                    Sink::Time => &mut time,
                    Sink::Text(builder) => {
                        let text = std::str::from_utf8(cell).map_err(|_| IoError::InvalidUtf8 {
                            path: path.clone(),
                            row,
                            line,
                            column: name.clone(),
                        })?;
                        // Utf8 offsets are i32: refuse, rather than overflow, a huge column.
                        if builder.values_slice().len() + text.len() > i32::MAX as usize {
                            return Err(IoError::TooLarge {
                                path: path.clone(),
                                column: name.clone(),
                            });
                        }
                        builder.append_value(text);
                        continue;
                    }
                };
                let value = match parse_number(cell) {
                    Err(empty) if empty.is_empty() && self.layout.missing_as_nan => {
                        if matches!(sink, Sink::State(k) if *k < self.layout.required) {
                            missing.resize(rows, false);
                            missing[rows - 1] = true;
                        }
                        Ok(f64::NAN)
                    }
                    other => other,
                }
                .map_err(|value| IoError::NotANumber {
                    path: path.clone(),
                    row,
                    line,
                    column: name.clone(),
                    value,
                })?;
                target.push(value);
            }
        }
        if rows == 0 && self.yielded {
            return Ok(None);
        }
        self.yielded = true;
        if !missing.is_empty() {
            missing.resize(rows, false);
        }
        self.piece(columns, time, rows, missing).map(Some)
    }

    /// The rows just read as a table (the text columns' builders emptied).
    fn piece(
        &mut self,
        mut columns: Vec<Vec<f64>>,
        time: Vec<f64>,
        rows: usize,
        missing: Vec<bool>,
    ) -> Result<NumericTable, IoError> {
        let ncols = self.names.len();
        let mut fields = Vec::with_capacity(ncols);
        let mut arrays: Vec<ArrayRef> = Vec::with_capacity(ncols);
        for ((sink, name), role) in self.sinks.iter_mut().zip(&self.names).zip(&self.roles) {
            let array: ArrayRef = match sink {
                Sink::State(k) => Arc::new(Float64Array::from(columns[*k].clone())),
                Sink::Time => Arc::new(Float64Array::from(time.clone())),
                Sink::Text(builder) => Arc::new(builder.finish()),
            };
            fields.push(match sink {
                Sink::Text(_) => Field::new(name.as_str(), DataType::Utf8, false),
                _ => numeric_field(name, *role, &self.layout),
            });
            arrays.push(array);
        }
        let passthrough = RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)
            .map_err(arrow_error(&self.path))?;
        // Optional columns the file lacks are zeros.
        for column in &mut columns {
            if column.len() != rows {
                *column = vec![0.0; rows];
            }
        }
        let has_time = self.roles.contains(&Role::Time);
        Ok(NumericTable {
            rows,
            columns,
            time: has_time.then_some(time),
            passthrough,
            missing,
        })
    }
}

/// Whether a Parquet/Arrow column type is accepted for a state column or `t`.
fn is_numeric(data_type: &DataType) -> bool {
    matches!(
        data_type,
        DataType::Int8
            | DataType::Int16
            | DataType::Int32
            | DataType::Int64
            | DataType::UInt8
            | DataType::UInt16
            | DataType::UInt32
            | DataType::UInt64
            | DataType::Float16
            | DataType::Float32
            | DataType::Float64
    )
}

/// Converts a numeric column to `f64` values; nulls are an error.
fn to_f64(
    path: &Path,
    name: &str,
    array: &ArrayRef,
    missing_as_nan: bool,
    first_row: u64,
) -> Result<Vec<f64>, IoError> {
    if array.null_count() > 0 && !missing_as_nan {
        let first_null = (0..array.len())
            .find(|&i| array.is_null(i))
            .unwrap_or_default();
        return Err(IoError::NullValue {
            path: path.to_path_buf(),
            row: first_row + first_null as u64 + 1,
            column: name.to_string(),
        });
    }
    let converted = cast(array, &DataType::Float64).map_err(arrow_error(path))?;
    let values = converted
        .as_any()
        .downcast_ref::<Float64Array>()
        .ok_or_else(|| IoError::Arrow {
            path: path.to_path_buf(),
            error: ArrowError::CastError(format!("column `{name}` did not convert to Float64")),
        })?;
    Ok(values.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// Runs `decode`, which decodes a Parquet file: a panic inside the parquet
/// crate (it has panicked on damaged files, e.g. "Decoder for dict should
/// have been set") becomes an error naming the file, and its message is not
/// printed.
fn decoding<T>(path: &Path, decode: impl FnOnce() -> Result<T, IoError>) -> Result<T, IoError> {
    thread_local! {
        static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    }
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(std::cell::Cell::get) {
                previous(info);
            }
        }));
    });
    let was = QUIET.with(|q| q.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(decode));
    QUIET.with(|q| q.set(was));
    result.unwrap_or_else(|payload| {
        let detail = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "the decoder failed".into());
        Err(IoError::Damaged {
            path: path.to_path_buf(),
            detail,
        })
    })
}

fn read_parquet(path: &Path, layout: &NumericLayout) -> Result<NumericTable, IoError> {
    let file = File::open(path).map_err(io_error(path, "cannot open"))?;
    let len = file
        .metadata()
        .map_err(io_error(path, "cannot read"))?
        .len();
    if len == 0 {
        return Err(IoError::Empty {
            path: path.to_path_buf(),
        });
    }
    let (schema, roles, batch) = decoding(path, || {
        let (schema, roles, reader) = open_parquet(path, file, layout)?;
        let batches = reader
            .collect::<Result<Vec<RecordBatch>, ArrowError>>()
            .map_err(arrow_error(path))?;
        let batch = concat_batches(&schema, &batches).map_err(arrow_error(path))?;
        Ok((schema, roles, batch))
    })?;
    parquet_piece(path, &schema, &roles, layout, &batch, 0)
}

/// Opens a Parquet state file's reader after checking its columns' roles
/// and types.
fn open_parquet(
    path: &Path,
    file: File,
    layout: &NumericLayout,
) -> Result<(SchemaRef, Vec<Role>, ParquetRecordBatchReader), IoError> {
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(parquet_error(path))?;
    let (schema, roles) = checked_columns(path, builder.schema(), layout)?;
    let reader = builder.build().map_err(parquet_error(path))?;
    Ok((schema, roles, reader))
}

/// A Parquet state file's schema and its columns' roles, checked.
fn checked_columns(
    path: &Path,
    schema: &SchemaRef,
    layout: &NumericLayout,
) -> Result<(SchemaRef, Vec<Role>), IoError> {
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    let roles = assign_roles(path, &names, layout)?;
    for (field, role) in schema.fields().iter().zip(&roles) {
        if *role != Role::Other && !is_numeric(field.data_type()) {
            return Err(IoError::UnsupportedStateType {
                path: path.to_path_buf(),
                column: field.name().clone(),
                data_type: field.data_type().clone(),
            });
        }
    }
    Ok((Arc::clone(schema), roles))
}

/// Opens a Parquet state file as one reader per column (batches of
/// `batch_rows` rows), each on a handle of its own, so that the columns
/// decode in parallel; its footer is read once.
fn open_parquet_columns(
    path: &Path,
    file: File,
    layout: &NumericLayout,
    batch_rows: usize,
) -> Result<(SchemaRef, Vec<Role>, Vec<ParquetRecordBatchReader>), IoError> {
    let metadata =
        ArrowReaderMetadata::load(&file, Default::default()).map_err(parquet_error(path))?;
    let (schema, roles) = checked_columns(path, metadata.schema(), layout)?;
    let readers = (0..schema.fields().len())
        .map(|c| {
            let file = if c == 0 {
                file.try_clone()
            } else {
                File::open(path)
            }
            .map_err(io_error(path, "cannot open"))?;
            let columns = ProjectionMask::roots(metadata.parquet_schema(), [c]);
            ParquetRecordBatchReaderBuilder::new_with_metadata(file, metadata.clone())
                .with_projection(columns)
                .with_batch_size(batch_rows.max(1))
                .build()
                .map_err(parquet_error(path))
        })
        .collect::<Result<_, _>>()?;
    Ok((schema, roles, readers))
}

/// One batch of a Parquet state file as a [`NumericTable`]; `first_row` is
/// the batch's first row in the file (0-based), for errors.
fn parquet_piece(
    path: &Path,
    schema: &SchemaRef,
    roles: &[Role],
    layout: &NumericLayout,
    batch: &RecordBatch,
    first_row: u64,
) -> Result<NumericTable, IoError> {
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); layout.names.len()];
    let mut time = None;
    let mut missing: Vec<bool> = Vec::new();
    let mut fields = Vec::with_capacity(schema.fields().len());
    // The state columns and `t` as doubles, in parallel (on the current
    // rayon pool); an error is then taken in column order.
    let converted: Vec<Result<Vec<f64>, IoError>> = (0..roles.len())
        .into_par_iter()
        .map(|c| {
            let nan_allowed = matches!(roles[c], Role::State(_)) && layout.missing_as_nan;
            match roles[c] {
                Role::State(_) | Role::Time => to_f64(
                    path,
                    schema.field(c).name(),
                    batch.column(c),
                    nan_allowed,
                    first_row,
                ),
                Role::Other => Ok(Vec::new()),
            }
        })
        .collect();
    for (((field, role), array), values) in schema
        .fields()
        .iter()
        .zip(roles)
        .zip(batch.columns())
        .zip(converted)
    {
        let unit = match *role {
            Role::State(k) => {
                if layout.missing_as_nan && k < layout.required && array.null_count() > 0 {
                    missing.resize(array.len(), false);
                    for (r, m) in missing.iter_mut().enumerate() {
                        *m |= array.is_null(r);
                    }
                }
                columns[k] = values?;
                Some(layout.units[k].as_str())
            }
            Role::Time => {
                time = Some(values?);
                Some(TIME_UNIT)
            }
            Role::Other => None,
        };
        let mut field = field.as_ref().clone();
        if let Some(unit) = unit {
            if !field.metadata().contains_key(UNIT_KEY) {
                let mut metadata = field.metadata().clone();
                metadata.insert(UNIT_KEY, unit);
                field.set_metadata(metadata);
            }
        }
        fields.push(field);
    }
    let passthrough = RecordBatch::try_new(Arc::new(Schema::new(fields)), batch.columns().to_vec())
        .map_err(arrow_error(path))?;
    let rows = batch.num_rows();
    for column in &mut columns {
        if column.len() != rows {
            *column = vec![0.0; rows];
        }
    }
    Ok(NumericTable {
        rows,
        columns,
        time,
        passthrough,
        missing,
    })
}

/// Rows per piece when a state file is read piece by piece.
pub const PIECE_ROWS: usize = 65_536;

/// A state file read piece by piece ([`read_numeric_pieces`]): each item
/// is a [`NumericTable`] of consecutive rows, in file order, so that a
/// command's memory is bounded by a piece whatever the file's size.
/// Parquet files give record batches of at most the piece size, a folder's
/// parts one after another (every part's columns checked against the
/// first's), CSV files the piece size of rows at a time. Every source gives
/// at least one piece (an empty one for zero rows), so that its columns are
/// known.
pub struct NumericPieces {
    layout: NumericLayout,
    rows: usize,
    total: Option<u64>,
    csv: Option<CsvPieces>,
    parts: std::vec::IntoIter<PathBuf>,
    current: Option<ParquetPieces>,
    /// The first piece's columns, and the part it came from.
    first: Option<(SchemaRef, PathBuf)>,
}

/// An open Parquet file's remaining batches, a reader per column.
struct ParquetPieces {
    path: PathBuf,
    schema: SchemaRef,
    roles: Vec<Role>,
    readers: Vec<ParquetRecordBatchReader>,
    next_row: u64,
    yielded: bool,
}

impl ParquetPieces {
    /// The next batch, its columns decoded in parallel (on the current
    /// rayon pool); `None` at the end. An error is the first column's.
    fn next_batch(&mut self) -> Result<Option<RecordBatch>, IoError> {
        let path = &self.path;
        let columns = self
            .readers
            .par_iter_mut()
            .map(|reader| {
                decoding(path, || {
                    reader.next().transpose().map_err(arrow_error(path))
                })
            })
            .collect::<Vec<_>>()
            .into_iter()
            .collect::<Result<Vec<_>, _>>()?;
        if columns.iter().all(Option::is_none) {
            return Ok(None);
        }
        let arrays = columns
            .into_iter()
            .map(|column| column.map(|batch| Arc::clone(batch.column(0))))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| IoError::Damaged {
                path: path.clone(),
                detail: "its columns have different numbers of rows".into(),
            })?;
        RecordBatch::try_new(Arc::clone(&self.schema), arrays)
            .map(Some)
            .map_err(arrow_error(path))
    }
}

/// Opens `path` (a CSV or Parquet file, or a folder of Parquet parts, by
/// the rules of [`read_numeric`]) to be read in pieces of at most `rows`
/// rows.
pub fn read_numeric_pieces(
    path: &Path,
    layout: &NumericLayout,
    rows: usize,
) -> Result<NumericPieces, IoError> {
    let mut pieces = NumericPieces {
        layout: layout.clone(),
        rows: rows.max(1),
        total: None,
        csv: None,
        parts: Vec::new().into_iter(),
        current: None,
        first: None,
    };
    let parts = if path.is_dir() {
        let parts = dataset_parts(path)?;
        if parts.is_empty() {
            return Err(IoError::Dataset {
                path: path.to_path_buf(),
                detail: "no .parquet file in this folder or below it".into(),
            });
        }
        parts
    } else {
        match Format::of(path) {
            Some(Format::Parquet) => vec![path.to_path_buf()],
            Some(Format::Csv) => {
                pieces.csv = Some(CsvPieces::open(path, layout)?);
                return Ok(pieces);
            }
            None => {
                return Err(IoError::UnknownStateFormat {
                    path: path.to_path_buf(),
                })
            }
        }
    };
    let mut total = 0;
    for part in &parts {
        total += parquet_rows(part)?;
    }
    pieces.total = Some(total);
    pieces.parts = parts.into_iter();
    Ok(pieces)
}

/// The number of rows a Parquet file's footer declares.
fn parquet_rows(path: &Path) -> Result<u64, IoError> {
    let file = File::open(path).map_err(io_error(path, "cannot open"))?;
    if file
        .metadata()
        .map_err(io_error(path, "cannot read"))?
        .len()
        == 0
    {
        return Err(IoError::Empty {
            path: path.to_path_buf(),
        });
    }
    decoding(path, || {
        let builder =
            ParquetRecordBatchReaderBuilder::try_new(file).map_err(parquet_error(path))?;
        Ok(builder.metadata().file_metadata().num_rows().max(0) as u64)
    })
}

impl NumericPieces {
    /// The number of rows of the whole source, where its footers tell
    /// (Parquet; not CSV).
    pub fn total_rows(&self) -> Option<u64> {
        self.total
    }

    fn open_next_part(&mut self) -> Option<Result<(), IoError>> {
        let path = self.parts.next()?;
        let opened = File::open(&path)
            .map_err(io_error(&path, "cannot open"))
            .and_then(|file| {
                decoding(&path, || {
                    open_parquet_columns(&path, file, &self.layout, self.rows)
                })
            });
        Some(opened.map(|(schema, roles, readers)| {
            self.current = Some(ParquetPieces {
                path,
                schema,
                roles,
                readers,
                next_row: 0,
                yielded: false,
            });
        }))
    }

    /// The next piece of the current part, `None` when it has no more.
    fn next_of_part(&mut self) -> Option<Result<NumericTable, IoError>> {
        let part = self.current.as_mut()?;
        let batch = part.next_batch();
        let batch = match batch {
            Ok(Some(batch)) => batch,
            Ok(None) if part.yielded => return None,
            Ok(None) => RecordBatch::new_empty(Arc::clone(&part.schema)),
            Err(e) => return Some(Err(e)),
        };
        part.yielded = true;
        let first_row = part.next_row;
        part.next_row += batch.num_rows() as u64;
        let piece = parquet_piece(
            &part.path,
            &part.schema,
            &part.roles,
            &self.layout,
            &batch,
            first_row,
        );
        Some(piece.and_then(|mut piece| {
            match &self.first {
                None => self.first = Some((piece.passthrough.schema(), part.path.clone())),
                Some((schema, first)) => {
                    if !same_columns(schema, &piece.passthrough.schema()) {
                        return Err(IoError::Dataset {
                            path: part.path.clone(),
                            detail: format!(
                                "its columns differ from those of {}, the dataset's first part",
                                first.display()
                            ),
                        });
                    }
                    piece.passthrough = RecordBatch::try_new(
                        Arc::clone(schema),
                        piece.passthrough.columns().to_vec(),
                    )
                    .map_err(arrow_error(&part.path))?;
                }
            }
            Ok(piece)
        }))
    }
}

impl Iterator for NumericPieces {
    type Item = Result<NumericTable, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        if let Some(csv) = &mut self.csv {
            let piece = csv.next_piece(self.rows).transpose();
            if matches!(piece, Some(Err(_)) | None) {
                self.csv = None;
            }
            return piece;
        }
        loop {
            if let Some(piece) = self.next_of_part() {
                if piece.is_err() {
                    self.current = None;
                    self.parts = Vec::new().into_iter();
                }
                return Some(piece);
            }
            self.current = None;
            if let Err(e) = self.open_next_part()? {
                self.parts = Vec::new().into_iter();
                return Some(Err(e));
            }
        }
    }
}

/// True if two passthrough schemas have the same column names and types
/// (the passthrough holds every input column, `t` included, so equal names
/// and types mean equal layouts).
fn same_columns(a: &Schema, b: &Schema) -> bool {
    a.fields().len() == b.fields().len()
        && a.fields()
            .iter()
            .zip(b.fields())
            .all(|(x, y)| x.name() == y.name() && x.data_type() == y.data_type())
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow::array::{Float32Array, Int64Array, StringArray, UInt8Array};
    use parquet::arrow::ArrowWriter;
    use std::path::PathBuf;

    const HEADER: &str = "x,y,z,roll,pitch,yaw,vx,vy,vz,wx,wy,wz,ax,ay,az,dwx,dwy,dwz";

    fn write_file(dir: &tempfile::TempDir, name: &str, contents: &[u8]) -> PathBuf {
        let path = dir.path().join(name);
        std::fs::write(&path, contents).expect("write test file");
        path
    }

    /// A row of 18 numbers `base + k` in contract order.
    fn row(base: f64) -> String {
        (0..18)
            .map(|k| format!("{}", base + k as f64))
            .collect::<Vec<_>>()
            .join(",")
    }

    fn err_string(result: Result<StateTable, IoError>) -> String {
        match result {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn csv_extra_columns_and_shuffled_order() {
        let dir = tempfile::tempdir().unwrap();
        // State columns reversed, `t` and two extra columns interleaved.
        let mut names: Vec<&str> = STATE_COLUMNS.to_vec();
        names.reverse();
        names.insert(3, "label");
        names.insert(0, "t");
        names.push("note");
        let header = names.join(" , ");
        let mut text = format!("{header}\n");
        for r in 0..3 {
            let cells: Vec<String> = names
                .iter()
                .map(|n| match *n {
                    "t" => format!("{}", 0.5 * r as f64),
                    "label" => format!(" lab{r}"),
                    "note" => format!("\"a, \"\"quoted\"\" {r}\""),
                    state => {
                        let k = STATE_COLUMNS.iter().position(|c| *c == state).unwrap();
                        format!(" {} ", 100.0 * r as f64 + k as f64)
                    }
                })
                .collect();
            text.push_str(&cells.join(","));
            text.push('\n');
        }
        let path = write_file(&dir, "states.csv", text.as_bytes());
        let table = read_states(&path).unwrap();
        assert_eq!(table.rows, 3);
        for (k, column) in table.columns.iter().enumerate() {
            let expected: Vec<f64> = (0..3).map(|r| 100.0 * r as f64 + k as f64).collect();
            assert_eq!(column, &expected, "column {}", STATE_COLUMNS[k]);
        }
        assert_eq!(table.column("vy"), Some(&[7.0, 107.0, 207.0][..]));
        assert_eq!(table.column("nope"), None);
        assert_eq!(table.time, Some(vec![0.0, 0.5, 1.0]));

        let schema = table.passthrough.schema();
        let got: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        assert_eq!(got, names);
        assert_eq!(table.passthrough.num_rows(), 3);
        let label = schema.field_with_name("label").unwrap();
        assert_eq!(label.data_type(), &DataType::Utf8);
        let labels = table
            .passthrough
            .column_by_name("label")
            .unwrap()
            .as_any()
            .downcast_ref::<StringArray>()
            .unwrap();
        // Passed-through text is kept as it appears (not trimmed).
        assert_eq!(labels.value(2), " lab2");
        let notes = table
            .passthrough
            .column_by_name("note")
            .unwrap()
            .as_any()
            .downcast_ref::<StringArray>()
            .unwrap();
        assert_eq!(notes.value(1), "a, \"quoted\" 1");
        let vy = schema.field_with_name("vy").unwrap();
        assert_eq!(vy.data_type(), &DataType::Float64);
        assert_eq!(vy.metadata().get(UNIT_KEY).map(String::as_str), Some("m/s"));
        let t = schema.field_with_name("t").unwrap();
        assert_eq!(t.metadata().get(UNIT_KEY).map(String::as_str), Some("s"));
        let vy_values = table
            .passthrough
            .column_by_name("vy")
            .unwrap()
            .as_any()
            .downcast_ref::<Float64Array>()
            .unwrap();
        assert_eq!(vy_values.values().to_vec(), vec![7.0, 107.0, 207.0]);
    }

    #[test]
    fn csv_non_finite_tokens() {
        let dir = tempfile::tempdir().unwrap();
        let tokens = [
            "nan",
            "NaN",
            "NAN",
            "inf",
            "-inf",
            "Inf",
            "infinity",
            "-Infinity",
            "INFINITY",
            "+inf",
            " nan ",
            "\t-inf",
            "1.5",
            "-2e-3",
            "1E300",
            ".5",
            "3",
            "0",
        ];
        let text = format!("{HEADER}\n{}\n", tokens.join(","));
        let path = write_file(&dir, "states.CSV", text.as_bytes());
        let table = read_states(&path).unwrap();
        assert_eq!(table.rows, 1);
        assert!(table.time.is_none());
        let values: Vec<f64> = table.columns.iter().map(|c| c[0]).collect();
        for v in &values[0..3] {
            assert!(v.is_nan());
        }
        assert_eq!(values[3], f64::INFINITY);
        assert_eq!(values[4], f64::NEG_INFINITY);
        assert_eq!(values[5], f64::INFINITY);
        assert_eq!(values[6], f64::INFINITY);
        assert_eq!(values[7], f64::NEG_INFINITY);
        assert_eq!(values[8], f64::INFINITY);
        assert_eq!(values[9], f64::INFINITY);
        assert!(values[10].is_nan());
        assert_eq!(values[11], f64::NEG_INFINITY);
        assert_eq!(&values[12..], &[1.5, -2e-3, 1e300, 0.5, 3.0, 0.0]);
    }

    #[test]
    fn csv_zero_rows_bom_crlf_and_blank_lines() {
        let dir = tempfile::tempdir().unwrap();
        let path = write_file(&dir, "empty_rows.csv", format!("{HEADER},t\n").as_bytes());
        let table = read_states(&path).unwrap();
        assert_eq!(table.rows, 0);
        assert!(table.columns.iter().all(Vec::is_empty));
        assert_eq!(table.time, Some(vec![]));
        assert_eq!(table.passthrough.num_rows(), 0);
        assert_eq!(table.passthrough.num_columns(), 19);

        let text = format!("\u{feff}{HEADER}\r\n{}\r\n\r\n{}\r\n", row(0.0), row(10.0));
        let path = write_file(&dir, "bom.csv", text.as_bytes());
        let table = read_states(&path).unwrap();
        assert_eq!(table.rows, 2);
        assert_eq!(table.columns[0], vec![0.0, 10.0]);
        assert_eq!(table.columns[17], vec![17.0, 27.0]);
    }

    #[test]
    fn csv_not_a_number_names_file_row_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let mut cells: Vec<String> = (0..18).map(|k| k.to_string()).collect();
        cells[7] = "abc".to_string();
        let mut text = format!("{HEADER}\n");
        for r in 0..6 {
            text.push_str(&row(r as f64));
            text.push('\n');
        }
        text.push_str(&cells.join(","));
        text.push('\n');
        let path = write_file(&dir, "states.csv", text.as_bytes());
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with("states.csv: row 7, column `vy`: `abc` is not a number (line 8)"),
            "{msg}"
        );
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");

        // Empty cell.
        cells[7] = "2".to_string();
        cells[0] = "  ".to_string();
        let text = format!("{HEADER}\n{}\n", cells.join(","));
        let path = write_file(&dir, "empty_cell.csv", text.as_bytes());
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with(
                "empty_cell.csv: row 1, column `x`: an empty cell is not a number (line 2)"
            ),
            "{msg}"
        );

        // `t` must be a number too.
        let text = format!("t,{HEADER}\nnoon,{}\n", row(0.0));
        let path = write_file(&dir, "time.csv", text.as_bytes());
        let msg = err_string(read_states(&path));
        assert!(
            msg.contains("row 1, column `t`: `noon` is not a number"),
            "{msg}"
        );

        // A quoted multi-line record: the line is where the record starts.
        let text = format!("{HEADER},note\n{},\"a\nb\"\n{},x\n", row(0.0), row(1.0));
        let text = text.replacen(",18,", ",oops,", 1);
        let path = write_file(&dir, "multiline.csv", text.as_bytes());
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with("row 2, column `dwz`: `oops` is not a number (line 4)"),
            "{msg}"
        );
    }

    #[test]
    fn csv_missing_column_message() {
        let dir = tempfile::tempdir().unwrap();
        let header = HEADER.replace(",dwz", ",extra");
        let path = write_file(&dir, "states.csv", format!("{header}\n").as_bytes());
        let msg = err_string(read_states(&path));
        assert_eq!(
            msg,
            format!(
                "{}: missing column `dwz` (a state file needs x y z roll pitch yaw vx vy vz wx wy wz ax ay az dwx dwy dwz)",
                path.display()
            )
        );
    }

    #[test]
    fn csv_ragged_row_message() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = format!("{HEADER},t\n");
        for r in 0..2 {
            text.push_str(&format!("{},0\n", row(r as f64)));
        }
        // Third row: 17 fields instead of 19.
        let short: Vec<String> = (0..17).map(|k| k.to_string()).collect();
        text.push_str(&short.join(","));
        text.push('\n');
        let path = write_file(&dir, "states.csv", text.as_bytes());
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with("states.csv: row 3 has 17 fields, the header has 19 (line 4)"),
            "{msg}"
        );
    }

    #[test]
    fn csv_other_errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();

        let path = write_file(&dir, "empty.csv", b"");
        let msg = err_string(read_states(&path));
        assert!(
            msg.starts_with(&format!("{}: the file is empty", path.display())),
            "{msg}"
        );
        let path = write_file(&dir, "blank.csv", b"\n\n");
        assert!(matches!(read_states(&path), Err(IoError::Empty { .. })));

        let path = write_file(&dir, "dup.csv", format!("{HEADER},x\n").as_bytes());
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with("dup.csv: column `x` appears more than once (columns 1 and 19)"),
            "{msg}"
        );

        let mut bytes = format!("{HEADER},label\n{},", row(0.0)).into_bytes();
        bytes.extend_from_slice(b"caf\xe9\n");
        let path = write_file(&dir, "latin1.csv", &bytes);
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with(
                "latin1.csv: row 1, column `label`: the cell is not valid UTF-8 (line 2)"
            ),
            "{msg}"
        );

        let mut bytes = format!("{HEADER},").into_bytes();
        bytes.extend_from_slice(b"\xff\n");
        let path = write_file(&dir, "badheader.csv", &bytes);
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with("badheader.csv: header field 19 is not valid UTF-8 (line 1)"),
            "{msg}"
        );

        let path = dir.path().join("absent.csv");
        let msg = err_string(read_states(&path));
        assert!(
            msg.starts_with(&format!("{}: cannot open: ", path.display())),
            "{msg}"
        );

        let path = write_file(&dir, "states.txt", HEADER.as_bytes());
        let msg = err_string(read_states(&path));
        assert_eq!(
            msg,
            format!(
                "{}: unknown state file format (use .csv or .parquet)",
                path.display()
            )
        );
    }

    /// A folder of part files reads as one table in natural order
    /// (`part=2` before `part=10`), hidden and `_` files skipped; parts with
    /// other columns, and a folder without parts, are errors.
    #[test]
    fn a_dataset_folder_reads_as_one_table_in_natural_order() {
        let dir = tempfile::tempdir().expect("tempdir");
        let data = dir.path().join("states");
        for (part, rows) in [("part=10", 3), ("part=2", 2), ("part=1", 1)] {
            std::fs::create_dir_all(data.join(part)).expect("mkdir");
            write_parquet_states(&data.join(part).join("a.parquet"), rows, None);
        }
        std::fs::write(data.join("_SUCCESS"), b"").expect("write");
        std::fs::write(data.join(".part.parquet.tmp-1"), b"junk").expect("write");
        std::fs::create_dir_all(data.join("_pardyn")).expect("mkdir");
        std::fs::write(data.join("_pardyn").join("x.parquet"), b"junk").expect("write");
        let table = read_states(&data).expect("the dataset");
        assert_eq!(table.rows, 6);
        let x: Vec<f64> = table.column("x").expect("x").to_vec();
        // `x` is `10 r - 5` in each part: parts 1, 2, 10 in that order.
        assert_eq!(x, [-5.0, -5.0, 5.0, -5.0, 5.0, 15.0]);
        assert_eq!(table.passthrough.num_rows(), 6);

        let other = data.join("part=3");
        std::fs::create_dir_all(&other).expect("mkdir");
        let csv = tempfile::tempdir().expect("tempdir");
        let states = write_file(
            &csv,
            "s.csv",
            format!("{HEADER}\n{}\n", ["0"; 18].join(",")).as_bytes(),
        );
        let table = read_states(&states).expect("csv");
        crate::io::write_batch(
            &other.join("b.parquet"),
            &table.passthrough,
            &Default::default(),
        )
        .expect("write");
        let msg = err_string(read_states(&data));
        assert!(
            msg.contains("part=3") && msg.contains("columns differ"),
            "{msg}"
        );

        let empty = dir.path().join("empty");
        std::fs::create_dir_all(empty.join("k=1")).expect("mkdir");
        let msg = err_string(read_states(&empty));
        assert!(msg.contains("no .parquet file"), "{msg}");
    }

    #[test]
    fn natural_order_compares_digit_runs_as_numbers() {
        let mut v = vec!["s=10/a", "s=2/a", "s=1/b", "s=1/a", "t", "s=02/a"];
        v.sort_by(|a, b| natural_order(a, b));
        assert_eq!(v, ["s=1/a", "s=1/b", "s=2/a", "s=02/a", "s=10/a", "t"]);
    }

    /// Damaged Parquet files (bytes overwritten at random places) are an
    /// error or a table, never a panic: two of these 4,000 make the parquet
    /// crate panic ("column start and length should not be negative"),
    /// which is caught and reported as damage.
    #[test]
    fn damaged_parquet_files_are_errors_not_panics() {
        let dir = tempfile::tempdir().expect("tempdir");
        let good = dir.path().join("good.parquet");
        write_parquet_states(&good, 300, None);
        let bytes = std::fs::read(&good).expect("read");
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let (mut refused, mut damaged) = (0, 0);
        for k in 0..4000 {
            let mut b = bytes.clone();
            for _ in 0..1 + next() % 8 {
                let at = (next() % b.len() as u64) as usize;
                b[at] = next() as u8;
            }
            let path = dir.path().join(format!("damaged-{k}.parquet"));
            std::fs::write(&path, &b).expect("write");
            match read_states(&path) {
                Ok(_) => {}
                Err(IoError::Damaged { .. }) => damaged += 1,
                Err(e) => {
                    assert!(e.to_string().contains("damaged-"), "{e}");
                    refused += 1;
                }
            }
        }
        assert!(refused > 1000, "{refused} refused");
        assert!(
            damaged > 0,
            "no decoder panic caught: the test lost its case"
        );
    }

    /// Writes a Parquet state file: `x` as Int64, `roll` as Float32, `vz` as
    /// UInt8, `t` and the other state columns as Float64, plus a string column.
    fn write_parquet_states(path: &Path, rows: usize, null_row_in_pitch: Option<usize>) {
        let mut fields = Vec::new();
        let mut arrays: Vec<ArrayRef> = Vec::new();
        fields.push(Field::new("name", DataType::Utf8, true));
        arrays.push(Arc::new(StringArray::from_iter_values(
            (0..rows).map(|r| format!("s{r}")),
        )));
        for (k, name) in STATE_COLUMNS.iter().enumerate().rev() {
            let values = (0..rows).map(move |r| (10 * r + k) as f64);
            let array: ArrayRef = match *name {
                "x" => Arc::new(Int64Array::from_iter_values(values.map(|v| v as i64 - 5))),
                "roll" => Arc::new(Float32Array::from_iter_values(
                    values.map(|v| v as f32 + 0.25),
                )),
                "vz" => Arc::new(UInt8Array::from_iter_values(values.map(|v| v as u8))),
                "pitch" => Arc::new(Float64Array::from_iter(
                    values
                        .enumerate()
                        .map(|(r, v)| (Some(r) != null_row_in_pitch).then_some(v)),
                )),
                _ => Arc::new(Float64Array::from_iter_values(values)),
            };
            fields.push(Field::new(*name, array.data_type().clone(), true));
            arrays.push(array);
            if k == 9 {
                fields.push(Field::new("t", DataType::Float64, false));
                arrays.push(Arc::new(Float64Array::from_iter_values(
                    (0..rows).map(|r| r as f64 * 0.01),
                )));
            }
        }
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::try_new(Arc::clone(&schema), arrays).unwrap();
        let file = File::create(path).unwrap();
        let mut writer = ArrowWriter::try_new(file, schema, None).unwrap();
        writer.write(&batch).unwrap();
        writer.close().unwrap();
    }

    #[test]
    fn parquet_state_file_with_integer_and_f32_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("states.PARQUET");
        write_parquet_states(&path, 5, None);
        let table = read_states(&path).unwrap();
        assert_eq!(table.rows, 5);
        assert_eq!(table.columns[0], vec![-5.0, 5.0, 15.0, 25.0, 35.0]); // x, Int64
        assert_eq!(table.columns[3], vec![3.25, 13.25, 23.25, 33.25, 43.25]); // roll, Float32
        assert_eq!(table.columns[8], vec![8.0, 18.0, 28.0, 38.0, 48.0]); // vz, UInt8
        assert_eq!(table.columns[17], vec![17.0, 27.0, 37.0, 47.0, 57.0]);
        assert_eq!(table.time, Some(vec![0.0, 0.01, 0.02, 0.03, 0.04]));

        // Passthrough keeps file order, original types, and gains units.
        let schema = table.passthrough.schema();
        let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        assert_eq!(names[0], "name");
        assert_eq!(names[1], "dwz");
        assert_eq!(names.len(), 20);
        assert_eq!(names[names.len() - 1], "x");
        assert_eq!(
            schema.field_with_name("x").unwrap().data_type(),
            &DataType::Int64
        );
        assert_eq!(
            schema.field_with_name("roll").unwrap().data_type(),
            &DataType::Float32
        );
        let roll = schema.field_with_name("roll").unwrap();
        assert_eq!(
            roll.metadata().get(UNIT_KEY).map(String::as_str),
            Some("rad")
        );
        assert!(schema
            .field_with_name("name")
            .unwrap()
            .metadata()
            .is_empty());
        assert_eq!(table.passthrough.num_rows(), 5);
    }

    #[test]
    fn parquet_many_batches_and_zero_rows() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.parquet");
        // More rows than the reader's default batch size (1024).
        write_parquet_states(&path, 2500, None);
        let table = read_states(&path).unwrap();
        assert_eq!(table.rows, 2500);
        assert_eq!(table.columns[1][2499], (10 * 2499 + 1) as f64);
        assert_eq!(table.passthrough.num_rows(), 2500);

        let path = dir.path().join("none.parquet");
        write_parquet_states(&path, 0, None);
        let table = read_states(&path).unwrap();
        assert_eq!(table.rows, 0);
        assert_eq!(table.passthrough.num_columns(), 20);
    }

    #[test]
    fn parquet_errors_name_file_row_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nulls.parquet");
        write_parquet_states(&path, 6, Some(3));
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with("nulls.parquet: row 4, column `pitch`: null value (state columns and `t` must not have nulls)"),
            "{msg}"
        );

        // A string state column.
        let mut fields: Vec<Field> = STATE_COLUMNS
            .iter()
            .map(|n| Field::new(*n, DataType::Float64, false))
            .collect();
        fields[6] = Field::new("vx", DataType::Utf8, false);
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::new_empty(Arc::clone(&schema));
        let path = dir.path().join("strings.parquet");
        let mut writer = ArrowWriter::try_new(File::create(&path).unwrap(), schema, None).unwrap();
        writer.write(&batch).unwrap();
        writer.close().unwrap();
        let msg = err_string(read_states(&path));
        assert!(
            msg.ends_with("strings.parquet: column `vx` has type Utf8; state columns and `t` must have a float or integer type"),
            "{msg}"
        );

        // A missing column.
        let fields: Vec<Field> = STATE_COLUMNS[1..]
            .iter()
            .map(|n| Field::new(*n, DataType::Float64, false))
            .collect();
        let schema = Arc::new(Schema::new(fields));
        let path = dir.path().join("missing.parquet");
        let writer = ArrowWriter::try_new(File::create(&path).unwrap(), schema, None).unwrap();
        writer.close().unwrap();
        let msg = err_string(read_states(&path));
        assert!(msg.ends_with("missing.parquet: missing column `x` (a state file needs x y z roll pitch yaw vx vy vz wx wy wz ax ay az dwx dwy dwz)"), "{msg}");

        // Not a Parquet file, and an empty one.
        let path = write_file(&dir, "garbage.parquet", HEADER.as_bytes());
        let msg = err_string(read_states(&path));
        assert!(msg.starts_with(&format!("{}: ", path.display())), "{msg}");
        let path = write_file(&dir, "empty.parquet", b"");
        assert!(matches!(read_states(&path), Err(IoError::Empty { .. })));
    }
}
