//! Writing result tables to CSV or Parquet, atomically and with provenance.

use std::collections::HashMap;
use std::ffi::OsString;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow::array::{new_empty_array, ArrayRef};
use arrow::compute::concat;
use arrow::datatypes::{DataType, Field, SchemaRef};
use arrow::record_batch::RecordBatch;
use arrow::util::display::{ArrayFormatter, FormatOptions};
use parquet::arrow::arrow_writer::{
    compute_leaves, ArrowColumnChunk, ArrowColumnWriter, ArrowRowGroupWriterFactory,
};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::ColumnPath;
use rayon::prelude::*;
use sha2::{Digest, Sha256};

use super::error::IoError;
use super::Format;

/// The field-metadata key under which a column's unit is stored.
pub const UNIT_KEY: &str = "unit";

/// The provenance key whose value becomes part of Parquet's `created_by`.
const VERSION_KEY: &str = "pardyn.version";

/// Zstandard level of Parquet output: level 1 compresses pardyn's tables
/// (columns of doubles) within 0.1 % of level 3, in about 60 % of its time
/// (`docs/performance.md`, "The default codec").
const ZSTD_LEVEL: i32 = 1;

/// Most rows in one Parquet row group.
const MAX_ROW_GROUP_ROWS: usize = 131_072;

/// Key-value provenance and units written into files.
///
/// Typical keys: `pardyn.version`, `pardyn.robot` (the robot's name),
/// `pardyn.robot_sha256` (hex SHA-256 of the robot file, see
/// [`sha256_hex`]). Entries are written in order, duplicates included.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Provenance {
    /// The entries, in the order they are written.
    pub entries: Vec<(String, String)>,
}

impl Provenance {
    /// An empty provenance.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends an entry.
    pub fn push(&mut self, key: impl Into<String>, value: impl Into<String>) -> &mut Self {
        self.entries.push((key.into(), value.into()));
        self
    }

    /// Returns `self` with an entry appended.
    pub fn with(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.push(key, value);
        self
    }

    /// The value of the first entry with `key`, if any.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// SHA-256 hex of bytes (for robot file content hashes).
///
/// Lower-case, 64 hex digits.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use std::fmt::Write as _;
    let digest = Sha256::digest(bytes);
    let mut hex = String::with_capacity(2 * digest.len());
    for byte in digest {
        // Writing to a String cannot fail.
        let _ = write!(hex, "{byte:02x}");
    }
    hex
}

/// Builds an Arrow field with its unit in field metadata under key "unit"
/// (e.g. "N", "m/s", "" for none).
pub fn field_with_unit(name: &str, data_type: DataType, nullable: bool, unit: &str) -> Field {
    Field::new(name, data_type, nullable)
        .with_metadata(HashMap::from([(UNIT_KEY.to_string(), unit.to_string())]))
}

/// Writes `batch` to `path` in one go with a [`TableWriter`] (format by
/// extension, atomic, with provenance).
pub fn write_batch(
    path: &Path,
    batch: &RecordBatch,
    provenance: &Provenance,
) -> Result<(), IoError> {
    let mut writer = TableWriter::create(path, batch.schema(), provenance)?;
    writer.write(batch)?;
    writer.finish()
}

/// The open output.
enum Sink {
    Csv {
        writer: Box<csv::Writer<File>>,
        record: csv::ByteRecord,
        cell: String,
    },
    Parquet(Box<ParquetSink>),
}

/// A Parquet column chunk's compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Codec {
    /// Zstandard at a level from 1 to 22.
    Zstd(i32),
    /// LZ4 without framing (`LZ4_RAW`, what pyarrow and polars write).
    Lz4,
    /// Snappy, the default of pyarrow, pandas and DuckDB.
    Snappy,
    /// None.
    None,
}

impl std::str::FromStr for Codec {
    type Err = String;

    /// `zstd`, `zstd:LEVEL` (1 to 22), `lz4`, `snappy` or `none`.
    fn from_str(text: &str) -> Result<Self, String> {
        let expected = "expected zstd, zstd:LEVEL (1 to 22), lz4, snappy or none";
        match text.to_ascii_lowercase().as_str() {
            "zstd" => Ok(Codec::Zstd(ZSTD_LEVEL)),
            "lz4" => Ok(Codec::Lz4),
            "snappy" => Ok(Codec::Snappy),
            "none" | "uncompressed" => Ok(Codec::None),
            other => match other.strip_prefix("zstd:").map(str::parse::<i32>) {
                Some(Ok(level)) if (1..=22).contains(&level) => Ok(Codec::Zstd(level)),
                _ => Err(format!("`{text}`: {expected}")),
            },
        }
    }
}

/// How a [`TableWriter`] encodes Parquet.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TableOptions {
    /// Compression of every column chunk.
    pub codec: Codec,
    /// Rows per row group (at least 1).
    pub row_group_rows: usize,
}

impl Default for TableOptions {
    /// zstd level 1, row groups of 131,072 rows.
    fn default() -> Self {
        Self {
            codec: Codec::Zstd(ZSTD_LEVEL),
            row_group_rows: MAX_ROW_GROUP_ROWS,
        }
    }
}

/// Rows handed to a column's encoder in runs of this many, counted from the
/// file's first row (and cut where a row group ends): the encoder cuts
/// pages where a run ends, so the file's bytes depend on its rows alone, not
/// on how the caller batched them (a merge of shards writes the bytes of the
/// unsharded run), nor on threads.
const ENCODER_RUN_ROWS: usize = 8192;

/// Columns a row group encodes at once, per thread: enough to keep the
/// threads busy between windows, few enough that the window's encoded
/// chunks (about a megabyte each) stay small beside the row group's rows.
const COLUMNS_PER_THREAD: usize = 4;

/// A Parquet file written a row group at a time, the row group's column
/// chunks encoded and compressed in parallel (on rayon's current pool), then
/// appended in column order: the bytes are those of one thread.
struct ParquetSink {
    file: SerializedFileWriter<File>,
    /// Makes each row group's column writers (with the embedded Arrow
    /// schema's types).
    columns: ArrowRowGroupWriterFactory,
    schema: SchemaRef,
    /// For each Parquet leaf column, the Arrow field it belongs to.
    leaf_field: Vec<usize>,
    row_group_rows: usize,
    /// The current row group's rows so far, fewer than `row_group_rows`.
    pending: Vec<RecordBatch>,
    pending_rows: usize,
    /// Rows of the file in the row groups already written.
    written_rows: usize,
}

impl ParquetSink {
    fn new(
        writer: ArrowWriter<File>,
        schema: SchemaRef,
        row_group_rows: usize,
    ) -> Result<Self, ParquetError> {
        let (file, columns) = writer.into_serialized_writer()?;
        let descr = file.schema_descr();
        let leaf_field = (0..descr.num_columns())
            .map(|leaf| descr.get_column_root_idx(leaf))
            .collect();
        Ok(Self {
            file,
            columns,
            schema,
            leaf_field,
            row_group_rows: row_group_rows.max(1),
            pending: Vec::new(),
            pending_rows: 0,
            written_rows: 0,
        })
    }

    fn write(&mut self, batch: &RecordBatch) -> Result<(), ParquetError> {
        let mut offset = 0;
        while offset < batch.num_rows() {
            let take = (batch.num_rows() - offset).min(self.row_group_rows - self.pending_rows);
            self.pending.push(batch.slice(offset, take));
            self.pending_rows += take;
            offset += take;
            if self.pending_rows == self.row_group_rows {
                self.flush()?;
            }
        }
        Ok(())
    }

    /// Writes the pending rows as one row group: its columns encoded a
    /// window at a time (a few per thread, in parallel) while this thread
    /// appends the window before, in column order. What the row group holds
    /// at once is then its rows, which each column gives back as soon as it
    /// is encoded, and two windows' encoded chunks, not every chunk of the
    /// row group; and no thread waits for the appending.
    fn flush(&mut self) -> Result<(), ParquetError> {
        if self.pending_rows == 0 {
            return Ok(());
        }
        let writers = self
            .columns
            .create_column_writers(self.file.flushed_row_groups().len())?;
        let fields = self.schema.fields();
        // Each field's leaf writers (one, for a flat column) and arrays.
        let mut per_field: Vec<(Vec<ArrowColumnWriter>, Vec<ArrayRef>)> = (0..fields.len())
            .map(|_| (Vec::new(), Vec::with_capacity(self.pending.len())))
            .collect();
        for (writer, &field) in writers.into_iter().zip(&self.leaf_field) {
            per_field[field].0.push(writer);
        }
        for batch in self.pending.drain(..) {
            let (_, arrays, _) = batch.into_parts();
            for (field, array) in per_field.iter_mut().zip(arrays) {
                field.1.push(array);
            }
        }
        let first_row = self.written_rows;
        let window = COLUMNS_PER_THREAD * rayon::current_num_threads();
        let mut row_group = self.file.next_row_group()?;
        let mut columns = per_field.into_iter().enumerate();
        let mut encoded: Vec<ArrowColumnChunk> = Vec::new();
        loop {
            let next: Vec<_> = columns.by_ref().take(window).collect();
            if next.is_empty() && encoded.is_empty() {
                break;
            }
            let mut next_encoded = Ok(Vec::new());
            let mut appended = Ok(());
            rayon::in_place_scope(|scope| {
                scope.spawn(|_| {
                    next_encoded = next
                        .into_par_iter()
                        .map(|(c, (writers, arrays))| {
                            encode_column(&fields[c], arrays, first_row, writers)
                        })
                        .collect::<Result<Vec<_>, ParquetError>>();
                });
                appended = encoded
                    .drain(..)
                    .try_for_each(|chunk| chunk.append_to_row_group(&mut row_group));
            });
            appended?;
            encoded = next_encoded?.into_iter().flatten().collect();
        }
        row_group.close()?;
        self.written_rows += self.pending_rows;
        self.pending_rows = 0;
        Ok(())
    }

    fn into_inner(mut self) -> Result<File, ParquetError> {
        self.flush()?;
        self.file.into_inner()
    }
}

/// A column of a row group (its `arrays`, the row group starting at the
/// file's row `first_row`) through its leaf writers, in encoder runs; each
/// array is dropped once encoded. A run is a slice of one array, but for a
/// run across arrays (pieces not a multiple of a run long), which is joined
/// first: the row group is never copied whole.
fn encode_column(
    field: &Field,
    arrays: Vec<ArrayRef>,
    first_row: usize,
    mut writers: Vec<ArrowColumnWriter>,
) -> Result<Vec<ArrowColumnChunk>, ParquetError> {
    // The file's row after the last one taken, and the slices taken of the
    // run it is in.
    let mut row = first_row;
    let mut run: Vec<ArrayRef> = Vec::new();
    for array in arrays {
        let mut offset = 0;
        while offset < array.len() {
            let run_left = ENCODER_RUN_ROWS - row % ENCODER_RUN_ROWS;
            let take = run_left.min(array.len() - offset);
            run.push(array.slice(offset, take));
            offset += take;
            row += take;
            if take == run_left {
                encode_run(field, &mut run, &mut writers)?;
            }
        }
    }
    if !run.is_empty() {
        encode_run(field, &mut run, &mut writers)?;
    }
    writers.into_iter().map(ArrowColumnWriter::close).collect()
}

/// One encoder run of a column (its slices, emptied; joined if more than
/// one) through its leaf writers.
fn encode_run(
    field: &Field,
    slices: &mut Vec<ArrayRef>,
    writers: &mut [ArrowColumnWriter],
) -> Result<(), ParquetError> {
    let run = match slices.as_slice() {
        [one] => Arc::clone(one),
        _ => concat(&slices.iter().map(|a| a.as_ref()).collect::<Vec<_>>())?,
    };
    slices.clear();
    let leaves = compute_leaves(field, &run)?;
    for (writer, leaf) in writers.iter_mut().zip(&leaves) {
        writer.write(leaf)?;
    }
    Ok(())
}

/// Writes one RecordBatch (or several, streamed) to CSV or Parquet chosen by
/// the extension of `path`.
///
/// Writes to a temporary file in the same directory (named like
/// `.{file_name}.tmp-{pid}`) and renames it to `path` only when complete; on
/// any error the temporary is removed and nothing is left under `path` (an
/// existing file at `path` is left untouched until the rename succeeds).
///
/// Parquet: the codec and row groups of [`TableOptions`] (zstd level 1 and
/// 131,072 rows by default), each row group's column chunks encoded and
/// compressed in parallel on rayon's current pool (the bytes do not depend
/// on it), the Arrow schema embedded (so field metadata like units
/// round-trips), provenance entries as file key-value metadata, `created_by`
/// = `"pardyn <version>"` where version is given in provenance under
/// "pardyn.version" if present (plain "pardyn" otherwise).
///
/// CSV: header row, nulls as empty cells, floats in their shortest
/// round-trip form (`0.1`, `1.0`, `1e300`, `NaN`, `inf`, `-inf`), other
/// types as Arrow displays them; provenance is not written (CSV has no
/// metadata).
///
/// Dropping a `TableWriter` without [`finish`](Self::finish) removes the
/// temporary file. After an error from [`write`](Self::write) the writer is
/// spent: the temporary is already removed and further calls fail with
/// [`IoError::WriterFailed`]. Two writers for the same `path` in one process
/// at the same time would share the temporary file: don't.
pub struct TableWriter {
    path: PathBuf,
    tmp_path: PathBuf,
    schema: SchemaRef,
    sink: Option<Sink>,
    /// The temporary has been renamed into place (or removed): nothing to clean up.
    done: bool,
}

impl std::fmt::Debug for TableWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TableWriter")
            .field("path", &self.path)
            .field("tmp_path", &self.tmp_path)
            .field(
                "format",
                &match self.sink {
                    Some(Sink::Csv { .. }) => "csv",
                    Some(Sink::Parquet(_)) => "parquet",
                    None => "closed",
                },
            )
            .finish()
    }
}

/// The options every CSV cell is formatted with.
fn csv_format_options() -> FormatOptions<'static> {
    FormatOptions::new().with_null("").with_display_error(false)
}

impl TableWriter {
    /// Opens a writer for `path` (format by extension, `.csv` or `.parquet`,
    /// case-insensitive) with the given schema, creating the temporary file
    /// next to `path`. For CSV the header row is written at once; for
    /// Parquet the provenance goes into the file's key-value metadata.
    pub fn create(
        path: &Path,
        schema: SchemaRef,
        provenance: &Provenance,
    ) -> Result<Self, IoError> {
        Self::create_with(path, schema, provenance, &TableOptions::default())
    }

    /// [`TableWriter::create`] with the Parquet encoding of `options` (CSV
    /// ignores them).
    pub fn create_with(
        path: &Path,
        schema: SchemaRef,
        provenance: &Provenance,
        options: &TableOptions,
    ) -> Result<Self, IoError> {
        let format = Format::of(path).ok_or_else(|| IoError::UnknownOutputFormat {
            path: path.to_path_buf(),
        })?;
        let file_name = path
            .file_name()
            .ok_or_else(|| IoError::UnknownOutputFormat {
                path: path.to_path_buf(),
            })?;
        let mut tmp_name = OsString::from(".");
        tmp_name.push(file_name);
        tmp_name.push(format!(".tmp-{}", std::process::id()));
        let tmp_path = path.with_file_name(tmp_name);

        if format == Format::Csv {
            // Refuse types that cannot be shown as text before touching the disk.
            let options = csv_format_options();
            for field in schema.fields() {
                let empty = new_empty_array(field.data_type());
                if ArrayFormatter::try_new(empty.as_ref(), &options).is_err() {
                    return Err(IoError::UnsupportedCsvType {
                        path: path.to_path_buf(),
                        column: field.name().clone(),
                        data_type: field.data_type().clone(),
                    });
                }
            }
        }

        let file = File::create(&tmp_path).map_err(|error| IoError::Io {
            path: path.to_path_buf(),
            action: "cannot create a temporary file next to it",
            error,
        })?;
        // From here on, dropping `writer` (also on an early return) removes the temporary.
        let mut writer = TableWriter {
            path: path.to_path_buf(),
            tmp_path,
            schema: SchemaRef::clone(&schema),
            sink: None,
            done: false,
        };
        let sink = match format {
            Format::Csv => {
                let mut csv_writer = csv::Writer::from_writer(file);
                let header: csv::ByteRecord = schema
                    .fields()
                    .iter()
                    .map(|f| f.name().as_bytes())
                    .collect();
                csv_writer
                    .write_byte_record(&header)
                    .map_err(|error| writer.csv_error(error))?;
                Sink::Csv {
                    writer: Box::new(csv_writer),
                    record: csv::ByteRecord::new(),
                    cell: String::new(),
                }
            }
            Format::Parquet => {
                let compression = match options.codec {
                    Codec::Zstd(level) => Compression::ZSTD(
                        ZstdLevel::try_new(level).map_err(|e| writer.parquet_error(e))?,
                    ),
                    Codec::Lz4 => Compression::LZ4_RAW,
                    Codec::Snappy => Compression::SNAPPY,
                    Codec::None => Compression::UNCOMPRESSED,
                };
                let created_by = match provenance.get(VERSION_KEY) {
                    Some(version) => format!("pardyn {version}"),
                    None => "pardyn".to_string(),
                };
                let key_values: Vec<KeyValue> = provenance
                    .entries
                    .iter()
                    .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                    .collect();
                // Dictionaries pay for text (statuses, names), not for
                // floats, which rarely repeat and cost a hash insert each.
                let mut builder = WriterProperties::builder();
                for field in schema.fields() {
                    if matches!(field.data_type(), DataType::Float64 | DataType::Float32) {
                        builder = builder.set_column_dictionary_enabled(
                            ColumnPath::from(field.name().as_str()),
                            false,
                        );
                    }
                }
                // The writer holds every page's index entries until the
                // footer, so their number sets how a long output's memory
                // grows: statistics per column chunk (what readers prune
                // row groups with), not per page, and pages bounded by
                // their size (1 MiB) instead of 20,000 rows. 10^8 rows of
                // `pardyn inverse`: peak RSS 317 MiB before, 284 MiB after.
                let props = builder
                    .set_compression(compression)
                    .set_statistics_enabled(EnabledStatistics::Chunk)
                    .set_data_page_row_count_limit(usize::MAX)
                    .set_created_by(created_by)
                    .set_key_value_metadata((!key_values.is_empty()).then_some(key_values))
                    .build();
                // Provenance also goes into the embedded Arrow schema, where
                // pyarrow's `schema.metadata` looks for it.
                let schema = Arc::new(
                    schema.as_ref().clone().with_metadata(
                        provenance
                            .entries
                            .iter()
                            .cloned()
                            .collect::<HashMap<_, _>>(),
                    ),
                );
                let arrow_writer = ArrowWriter::try_new(file, schema, Some(props))
                    .map_err(|e| writer.parquet_error(e))?;
                Sink::Parquet(Box::new(
                    ParquetSink::new(
                        arrow_writer,
                        SchemaRef::clone(&writer.schema),
                        options.row_group_rows,
                    )
                    .map_err(|e| writer.parquet_error(e))?,
                ))
            }
        };
        writer.sink = Some(sink);
        Ok(writer)
    }

    /// The final output path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The schema every batch must have.
    pub fn schema(&self) -> &SchemaRef {
        &self.schema
    }

    /// Appends a batch. Its columns must match the writer's schema in
    /// number, names and types (metadata may differ). On error the
    /// temporary file is removed and the writer is spent.
    pub fn write(&mut self, batch: &RecordBatch) -> Result<(), IoError> {
        let result = self.write_inner(batch);
        if result.is_err() {
            self.abort();
        }
        result
    }

    /// Flushes, closes and renames into place.
    ///
    /// The data is synced to disk before the rename, so `path` holds either
    /// its old content or the complete new file.
    pub fn finish(mut self) -> Result<(), IoError> {
        let sink = self.sink.take().ok_or_else(|| IoError::WriterFailed {
            path: self.path.clone(),
        })?;
        // On any error below, `self` is dropped and removes the temporary.
        let file = match sink {
            Sink::Csv { writer, .. } => writer.into_inner().map_err(|e| IoError::Io {
                path: self.path.clone(),
                action: "cannot write",
                error: e.into_error(),
            })?,
            Sink::Parquet(writer) => writer.into_inner().map_err(|e| self.parquet_error(e))?,
        };
        file.sync_all().map_err(|error| IoError::Io {
            path: self.path.clone(),
            action: "cannot write",
            error,
        })?;
        drop(file);
        std::fs::rename(&self.tmp_path, &self.path).map_err(|error| IoError::Io {
            path: self.path.clone(),
            action: "cannot move the finished file into place",
            error,
        })?;
        self.done = true;
        Ok(())
    }

    fn write_inner(&mut self, batch: &RecordBatch) -> Result<(), IoError> {
        self.check_schema(batch)?;
        let path = &self.path;
        match self.sink.as_mut() {
            None => Err(IoError::WriterFailed { path: path.clone() }),
            Some(Sink::Parquet(writer)) => writer.write(batch).map_err(|error| IoError::Parquet {
                path: path.clone(),
                error,
            }),
            Some(Sink::Csv {
                writer,
                record,
                cell,
            }) => {
                let arrow_error = |error| IoError::Arrow {
                    path: path.clone(),
                    error,
                };
                let options = csv_format_options();
                let formatters = batch
                    .columns()
                    .iter()
                    .map(|array| ArrayFormatter::try_new(array.as_ref(), &options))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(arrow_error)?;
                for row in 0..batch.num_rows() {
                    record.clear();
                    for formatter in &formatters {
                        cell.clear();
                        formatter.value(row).write(cell).map_err(arrow_error)?;
                        record.push_field(cell.as_bytes());
                    }
                    writer
                        .write_byte_record(record)
                        .map_err(|error| IoError::Csv {
                            path: path.clone(),
                            error,
                        })?;
                }
                Ok(())
            }
        }
    }

    /// Checks that `batch` has the writer's column names and types.
    fn check_schema(&self, batch: &RecordBatch) -> Result<(), IoError> {
        let expected = self.schema.fields();
        let batch_schema = batch.schema();
        let got = batch_schema.fields();
        let mismatch = |detail: String| IoError::SchemaMismatch {
            path: self.path.clone(),
            detail,
        };
        if got.len() != expected.len() {
            return Err(mismatch(format!(
                "it has {} columns, the output has {}",
                got.len(),
                expected.len()
            )));
        }
        for (i, (g, e)) in got.iter().zip(expected.iter()).enumerate() {
            if g.name() != e.name() || g.data_type() != e.data_type() {
                return Err(mismatch(format!(
                    "column {} is `{}` ({}), the output expects `{}` ({})",
                    i + 1,
                    g.name(),
                    g.data_type(),
                    e.name(),
                    e.data_type()
                )));
            }
        }
        Ok(())
    }

    /// Closes and removes the temporary file; the writer is spent.
    fn abort(&mut self) {
        self.sink = None;
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp_path);
            self.done = true;
        }
    }

    fn csv_error(&self, error: csv::Error) -> IoError {
        IoError::Csv {
            path: self.path.clone(),
            error,
        }
    }

    fn parquet_error(&self, error: parquet::errors::ParquetError) -> IoError {
        IoError::Parquet {
            path: self.path.clone(),
            error,
        }
    }
}

impl Drop for TableWriter {
    fn drop(&mut self) {
        self.abort();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{read_states, STATE_COLUMNS};
    use arrow::array::{
        Array, ArrayRef, BooleanArray, Float32Array, Float64Array, Int32Array, StringArray,
    };
    use arrow::compute::concat_batches;
    use arrow::datatypes::Schema;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    use std::sync::Arc;

    fn dir_entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    fn sample_schema() -> SchemaRef {
        Arc::new(Schema::new(vec![
            field_with_unit("tau_1", DataType::Float64, true, "N"),
            field_with_unit("q_1", DataType::Float32, false, "m"),
            field_with_unit("n", DataType::Int32, false, ""),
            Field::new("status", DataType::Utf8, false),
            Field::new("flag", DataType::Boolean, true),
        ]))
    }

    fn sample_batch(schema: &SchemaRef, offset: i32) -> RecordBatch {
        let columns: Vec<ArrayRef> = vec![
            Arc::new(Float64Array::from(vec![
                Some(0.1),
                None,
                Some(1.0 / 3.0),
                Some(1e300),
                Some(-0.0),
                Some(f64::NAN),
                Some(f64::NEG_INFINITY),
                Some(5e-324),
            ])),
            Arc::new(Float32Array::from(vec![
                0.1f32,
                1.0 / 3.0,
                2.5,
                f32::MAX,
                f32::MIN_POSITIVE,
                -1.0,
                f32::INFINITY,
                0.0,
            ])),
            Arc::new(Int32Array::from_iter_values(offset..offset + 8)),
            Arc::new(StringArray::from(vec![
                "ok",
                "non_finite",
                "a,b",
                "say \"hi\"",
                "",
                "x",
                "y",
                "z",
            ])),
            Arc::new(BooleanArray::from(vec![
                Some(true),
                Some(false),
                None,
                Some(true),
                None,
                None,
                None,
                Some(false),
            ])),
        ];
        RecordBatch::try_new(Arc::clone(schema), columns).unwrap()
    }

    fn provenance() -> Provenance {
        Provenance::new()
            .with("pardyn.version", "0.1.0")
            .with("pardyn.robot", "example-hexapod")
            .with("pardyn.robot_sha256", sha256_hex(b"robot file"))
    }

    #[test]
    fn sha256_known_vectors() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn provenance_helpers() {
        let mut p = Provenance::new();
        p.push("a", "1").push("b", "2").push("a", "3");
        assert_eq!(p.get("a"), Some("1"));
        assert_eq!(p.get("b"), Some("2"));
        assert_eq!(p.get("c"), None);
        assert_eq!(p.entries.len(), 3);
    }

    #[test]
    fn field_unit_metadata() {
        let f = field_with_unit("v", DataType::Float64, false, "m/s");
        assert_eq!(f.name(), "v");
        assert_eq!(f.data_type(), &DataType::Float64);
        assert!(!f.is_nullable());
        assert_eq!(f.metadata().get(UNIT_KEY).map(String::as_str), Some("m/s"));
        let f = field_with_unit("n", DataType::Int32, true, "");
        assert_eq!(f.metadata().get(UNIT_KEY).map(String::as_str), Some(""));
    }

    /// The same rows written in batches that cut encoder runs anywhere
    /// (and row groups that do too) give the bytes of one batch: a run
    /// across batches is joined before it is encoded.
    #[test]
    fn parquet_bytes_do_not_depend_on_batching() {
        let dir = tempfile::tempdir().unwrap();
        let schema = sample_schema();
        // Row groups past a data page's megabyte, so that where a column
        // writer is handed its rows decides where its pages end.
        let rows = 40 * ENCODER_RUN_ROWS + 40;
        let one = concat_batches(
            &schema,
            &(0..rows / 8)
                .map(|k| sample_batch(&schema, 8 * k as i32))
                .collect::<Vec<_>>(),
        )
        .unwrap();
        let options = TableOptions {
            row_group_rows: 30 * ENCODER_RUN_ROWS + 1000,
            ..TableOptions::default()
        };
        let write = |name: &str, batch_rows: usize| {
            let path = dir.path().join(name);
            let mut writer =
                TableWriter::create_with(&path, Arc::clone(&schema), &provenance(), &options)
                    .unwrap();
            for start in (0..one.num_rows()).step_by(batch_rows) {
                let rows = batch_rows.min(one.num_rows() - start);
                writer.write(&one.slice(start, rows)).unwrap();
            }
            writer.finish().unwrap();
            std::fs::read(path).unwrap()
        };
        let whole = write("whole.parquet", rows);
        for batch_rows in [7777, ENCODER_RUN_ROWS + 1] {
            let cut = write("cut.parquet", batch_rows);
            assert!(whole == cut, "batches of {batch_rows} rows: other bytes");
        }
    }

    #[test]
    fn parquet_round_trip_keeps_units_and_provenance() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.parquet");
        let schema = sample_schema();
        let mut writer = TableWriter::create(&path, Arc::clone(&schema), &provenance()).unwrap();
        assert_eq!(writer.path(), path.as_path());
        writer.write(&sample_batch(&schema, 0)).unwrap();
        writer.write(&sample_batch(&schema, 8)).unwrap();
        // Nothing at the final path until finish.
        assert!(!path.exists());
        writer.finish().unwrap();
        assert_eq!(dir_entries(dir.path()), vec!["out.parquet".to_string()]);

        let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(&path).unwrap()).unwrap();
        let meta = builder.metadata().file_metadata();
        assert_eq!(meta.created_by(), Some("pardyn 0.1.0"));
        let kv: HashMap<&str, Option<&str>> = meta
            .key_value_metadata()
            .unwrap()
            .iter()
            .map(|kv| (kv.key.as_str(), kv.value.as_deref()))
            .collect();
        for (k, v) in &provenance().entries {
            assert_eq!(kv.get(k.as_str()), Some(&Some(v.as_str())), "{k}");
        }
        let rg = builder.metadata().row_group(0);
        assert!(matches!(rg.column(0).compression(), Compression::ZSTD(_)));

        let read_schema = Arc::clone(builder.schema());
        let unit = |name: &str| {
            read_schema
                .field_with_name(name)
                .unwrap()
                .metadata()
                .get(UNIT_KEY)
                .cloned()
        };
        assert_eq!(unit("tau_1").as_deref(), Some("N"));
        assert_eq!(unit("q_1").as_deref(), Some("m"));
        assert_eq!(unit("n").as_deref(), Some(""));
        assert_eq!(unit("status"), None);

        let batches: Vec<RecordBatch> = builder.build().unwrap().map(|b| b.unwrap()).collect();
        let total: usize = batches.iter().map(RecordBatch::num_rows).sum();
        assert_eq!(total, 16);
        let first = &batches[0];
        let tau = first
            .column(0)
            .as_any()
            .downcast_ref::<Float64Array>()
            .unwrap();
        assert!(tau.is_null(1));
        assert_eq!(tau.value(2).to_bits(), (1.0f64 / 3.0).to_bits());
        assert!(tau.value(5).is_nan());
    }

    #[test]
    fn parquet_created_by_without_version_and_row_groups() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("many.parquet");
        let schema = Arc::new(Schema::new(vec![Field::new("i", DataType::Int32, false)]));
        let rows = MAX_ROW_GROUP_ROWS as i32 + 10;
        let batch = RecordBatch::try_new(
            Arc::clone(&schema),
            vec![Arc::new(Int32Array::from_iter_values(0..rows)) as ArrayRef],
        )
        .unwrap();
        write_batch(&path, &batch, &Provenance::new()).unwrap();
        let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(&path).unwrap()).unwrap();
        let meta = builder.metadata();
        assert_eq!(meta.file_metadata().created_by(), Some("pardyn"));
        assert_eq!(meta.num_row_groups(), 2);
        assert_eq!(meta.row_group(0).num_rows(), MAX_ROW_GROUP_ROWS as i64);
        assert_eq!(meta.row_group(1).num_rows(), 10);
    }

    #[test]
    fn csv_output_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        let schema = sample_schema();
        write_batch(&path, &sample_batch(&schema, 0), &provenance()).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "tau_1,q_1,n,status,flag");
        assert_eq!(lines[1], "0.1,0.1,0,ok,true");
        assert_eq!(lines[2], ",0.33333334,1,non_finite,false");
        assert_eq!(lines[3], "0.3333333333333333,2.5,2,\"a,b\",");
        assert_eq!(lines[4], "1e300,3.4028235e38,3,\"say \"\"hi\"\"\",true");
        assert_eq!(lines[5], "-0.0,1.1754944e-38,4,,");
        assert_eq!(lines[6], "NaN,-1.0,5,x,");
        assert_eq!(lines[7], "-inf,inf,6,y,");
        assert_eq!(lines[8], "5e-324,0.0,7,z,false");
        assert_eq!(lines.len(), 9);
        assert!(text.ends_with('\n'));
    }

    #[test]
    fn csv_state_round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("states.csv");
        let mut fields: Vec<Field> = STATE_COLUMNS
            .iter()
            .map(|n| Field::new(*n, DataType::Float64, false))
            .collect();
        fields.push(Field::new("t", DataType::Float64, false));
        let schema = Arc::new(Schema::new(fields));
        let specials = [
            0.1,
            1.0 / 3.0,
            -2.0f64.sqrt(),
            1e-310,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            123_456_789.123_456_79,
            -0.0,
        ];
        let columns: Vec<ArrayRef> = (0..19)
            .map(|k| {
                Arc::new(Float64Array::from_iter_values(
                    specials.iter().map(|v| v * (k as f64 + 1.0).sqrt()),
                )) as ArrayRef
            })
            .collect();
        let batch = RecordBatch::try_new(Arc::clone(&schema), columns.clone()).unwrap();
        write_batch(&path, &batch, &Provenance::new()).unwrap();
        let table = read_states(&path).unwrap();
        assert_eq!(table.rows, specials.len());
        for (k, column) in table.columns.iter().enumerate() {
            let expected = columns[k].as_any().downcast_ref::<Float64Array>().unwrap();
            for (got, want) in column.iter().zip(expected.values()) {
                assert_eq!(got.to_bits(), want.to_bits(), "column {k}");
            }
        }
        assert_eq!(table.time.map(|t| t.len()), Some(specials.len()));
    }

    #[test]
    fn dropped_writer_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["out.csv", "out.parquet"] {
            let path = dir.path().join(name);
            let schema = sample_schema();
            let mut writer =
                TableWriter::create(&path, Arc::clone(&schema), &provenance()).unwrap();
            writer.write(&sample_batch(&schema, 0)).unwrap();
            let tmp = dir
                .path()
                .join(format!(".{name}.tmp-{}", std::process::id()));
            assert!(tmp.exists(), "temporary {}", tmp.display());
            drop(writer);
            assert!(!path.exists());
            assert!(!tmp.exists());
        }
        assert!(dir_entries(dir.path()).is_empty());
    }

    #[test]
    fn existing_file_untouched_until_finish() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, "old\n").unwrap();
        let schema = sample_schema();
        let mut writer = TableWriter::create(&path, Arc::clone(&schema), &provenance()).unwrap();
        writer.write(&sample_batch(&schema, 0)).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");
        drop(writer);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");

        let mut writer = TableWriter::create(&path, Arc::clone(&schema), &provenance()).unwrap();
        writer.write(&sample_batch(&schema, 0)).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");
        writer.finish().unwrap();
        assert!(std::fs::read_to_string(&path)
            .unwrap()
            .starts_with("tau_1,q_1,n,status,flag\n"));
        assert_eq!(dir_entries(dir.path()), vec!["out.csv".to_string()]);
    }

    #[test]
    fn mismatched_batch_spends_the_writer() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["out.csv", "out.parquet"] {
            let path = dir.path().join(name);
            let schema = sample_schema();
            let mut writer =
                TableWriter::create(&path, Arc::clone(&schema), &provenance()).unwrap();
            let other = Arc::new(Schema::new(vec![Field::new("z", DataType::Int32, false)]));
            let batch = RecordBatch::try_new(
                Arc::clone(&other),
                vec![Arc::new(Int32Array::from(vec![1])) as ArrayRef],
            )
            .unwrap();
            let msg = writer.write(&batch).unwrap_err().to_string();
            assert_eq!(
                msg,
                format!(
                    "{}: batch does not match the output schema: it has 1 columns, the output has 5",
                    path.display()
                )
            );
            // The temporary is gone already; the writer is spent.
            assert!(dir_entries(dir.path()).is_empty());
            let err = writer.write(&sample_batch(&schema, 0)).unwrap_err();
            assert!(matches!(err, IoError::WriterFailed { .. }), "{err}");
            let err = writer.finish().unwrap_err();
            assert!(matches!(err, IoError::WriterFailed { .. }), "{err}");
            assert!(!path.exists());
        }
        // Same names, different type.
        let path = dir.path().join("typed.csv");
        let schema = Arc::new(Schema::new(vec![Field::new("a", DataType::Int32, false)]));
        let mut writer = TableWriter::create(&path, schema, &Provenance::new()).unwrap();
        let other = Arc::new(Schema::new(vec![Field::new("a", DataType::Utf8, false)]));
        let batch = RecordBatch::try_new(
            other,
            vec![Arc::new(StringArray::from(vec!["1"])) as ArrayRef],
        )
        .unwrap();
        let msg = writer.write(&batch).unwrap_err().to_string();
        assert!(
            msg.ends_with("column 1 is `a` (Utf8), the output expects `a` (Int32)"),
            "{msg}"
        );
    }

    #[test]
    fn batch_field_metadata_may_differ() {
        let dir = tempfile::tempdir().unwrap();
        let schema = sample_schema();
        let plain = Arc::new(Schema::new(
            schema
                .fields()
                .iter()
                .map(|f| f.as_ref().clone().with_metadata(HashMap::new()))
                .collect::<Vec<_>>(),
        ));
        let batch = sample_batch(&schema, 0);
        let batch = RecordBatch::try_new(plain, batch.columns().to_vec()).unwrap();
        for name in ["out.csv", "out.parquet"] {
            let path = dir.path().join(name);
            let mut writer =
                TableWriter::create(&path, Arc::clone(&schema), &provenance()).unwrap();
            writer.write(&batch).unwrap();
            writer.finish().unwrap();
        }
        let path = dir.path().join("out.parquet");
        let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(&path).unwrap()).unwrap();
        let tau = builder.schema().field_with_name("tau_1").unwrap().clone();
        assert_eq!(tau.metadata().get(UNIT_KEY).map(String::as_str), Some("N"));
        let rows: usize = builder
            .build()
            .unwrap()
            .map(|b| b.unwrap().num_rows())
            .sum();
        assert_eq!(rows, 8);
    }

    #[test]
    fn missing_directory_names_the_path() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["out.csv", "out.parquet"] {
            let path = dir.path().join("no").join("such").join(name);
            let err = TableWriter::create(&path, sample_schema(), &provenance()).unwrap_err();
            assert!(matches!(err, IoError::Io { .. }), "{err:?}");
            let msg = err.to_string();
            assert!(
                msg.starts_with(&format!("{}: cannot create", path.display())),
                "{msg}"
            );
        }
        assert!(dir_entries(dir.path()).is_empty());
    }

    #[test]
    fn unknown_output_format() {
        let err =
            TableWriter::create(Path::new("out.txt"), sample_schema(), &provenance()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "out.txt: unknown output format (use .csv or .parquet)"
        );
        let err =
            TableWriter::create(Path::new("out"), sample_schema(), &provenance()).unwrap_err();
        assert!(matches!(err, IoError::UnknownOutputFormat { .. }));
    }

    #[test]
    fn empty_table_files() {
        let dir = tempfile::tempdir().unwrap();
        let schema = sample_schema();
        let path = dir.path().join("empty.csv");
        TableWriter::create(&path, Arc::clone(&schema), &Provenance::new())
            .unwrap()
            .finish()
            .unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "tau_1,q_1,n,status,flag\n"
        );
        let path = dir.path().join("empty.parquet");
        TableWriter::create(&path, Arc::clone(&schema), &Provenance::new())
            .unwrap()
            .finish()
            .unwrap();
        let builder = ParquetRecordBatchReaderBuilder::try_new(File::open(&path).unwrap()).unwrap();
        assert_eq!(builder.metadata().file_metadata().num_rows(), 0);
        assert_eq!(builder.schema().fields().len(), 5);
    }
}
