//! A table written as a folder of Parquet part files (`part-000000.parquet`,
//! `part-000001.parquet`, ...), each of at most a given number of rows,
//! which pardyn, pyarrow, polars and DuckDB read back as one table in the
//! parts' order.
//!
//! Why parts: a Parquet writer keeps every column chunk's metadata in memory
//! until it writes the file's footer, about half a byte a row for pardyn's
//! tables (0.5 GB at 10^9 rows). A part's footer is written when the part is
//! full, so memory stays bounded whatever the row count.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use arrow::datatypes::SchemaRef;
use arrow::record_batch::RecordBatch;

use super::error::IoError;
use super::writer::{Provenance, TableOptions, TableWriter};

/// Writes a table as a folder of Parquet parts of at most `part_rows` rows
/// (the codec and row groups of [`TableOptions`], provenance in each part).
///
/// The parts go into a temporary folder next to the output (`.{name}.tmp-
/// {pid}`), which takes the output's name only when every part is
/// complete; a folder already there is replaced then, a file there is an
/// error at [`PartWriter::create`]. Dropping the writer without
/// [`finish`](Self::finish), or any error, removes the temporary folder: a
/// run that fails leaves nothing under the output's name.
#[derive(Debug)]
pub struct PartWriter {
    dir: PathBuf,
    tmp_dir: PathBuf,
    schema: SchemaRef,
    provenance: Provenance,
    options: TableOptions,
    part_rows: usize,
    current: Option<TableWriter>,
    /// Rows in the current part.
    current_rows: usize,
    /// Parts begun so far.
    parts: usize,
    /// The temporary folder was moved into place (or removed).
    done: bool,
}

impl PartWriter {
    /// Opens a writer for the folder `dir`, creating its temporary folder.
    pub fn create(
        dir: &Path,
        schema: SchemaRef,
        provenance: &Provenance,
        options: &TableOptions,
        part_rows: usize,
    ) -> Result<Self, IoError> {
        if dir.exists() && !dir.is_dir() {
            return Err(IoError::Io {
                path: dir.to_path_buf(),
                action: "cannot write the parts",
                error: std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "a file of that name exists; parts need a folder (remove the file or choose another --out)",
                ),
            });
        }
        let tmp_dir = sibling(dir, "tmp")?;
        if tmp_dir.exists() {
            std::fs::remove_dir_all(&tmp_dir).map_err(|error| IoError::Io {
                path: tmp_dir.clone(),
                action: "cannot remove a stale temporary folder",
                error,
            })?;
        }
        std::fs::create_dir(&tmp_dir).map_err(|error| IoError::Io {
            path: dir.to_path_buf(),
            action: "cannot create the folder of parts",
            error,
        })?;
        Ok(Self {
            dir: dir.to_path_buf(),
            tmp_dir,
            schema,
            provenance: provenance.clone(),
            options: *options,
            part_rows: part_rows.max(1),
            current: None,
            current_rows: 0,
            parts: 0,
            done: false,
        })
    }

    /// Appends a batch (the schema's columns), starting new parts as the
    /// current one fills. On error the temporary folder is removed and the
    /// writer is spent.
    pub fn write(&mut self, batch: &RecordBatch) -> Result<(), IoError> {
        let result = self.write_inner(batch);
        if result.is_err() {
            self.abort();
        }
        result
    }

    fn write_inner(&mut self, batch: &RecordBatch) -> Result<(), IoError> {
        if self.done {
            return Err(IoError::WriterFailed {
                path: self.dir.clone(),
            });
        }
        let mut offset = 0;
        while offset < batch.num_rows() {
            if self.current_rows == self.part_rows {
                self.finish_part()?;
            }
            let take = (batch.num_rows() - offset).min(self.part_rows - self.current_rows);
            self.part()?.write(&batch.slice(offset, take))?;
            self.current_rows += take;
            offset += take;
        }
        Ok(())
    }

    /// The current part, opened if there is none.
    fn part(&mut self) -> Result<&mut TableWriter, IoError> {
        if self.current.is_none() {
            let path = self.tmp_dir.join(format!("part-{:06}.parquet", self.parts));
            self.current = Some(TableWriter::create_with(
                &path,
                SchemaRef::clone(&self.schema),
                &self.provenance,
                &self.options,
            )?);
            self.parts += 1;
        }
        Ok(self.current.as_mut().expect("opened above"))
    }

    fn finish_part(&mut self) -> Result<(), IoError> {
        if let Some(part) = self.current.take() {
            part.finish()?;
        }
        self.current_rows = 0;
        Ok(())
    }

    /// Completes the last part (a table of no rows is one empty part, so
    /// that its columns are known) and moves the folder into place.
    pub fn finish(mut self) -> Result<(), IoError> {
        let result = self.finish_inner();
        if result.is_err() {
            self.abort();
        }
        result
    }

    fn finish_inner(&mut self) -> Result<(), IoError> {
        if self.done {
            return Err(IoError::WriterFailed {
                path: self.dir.clone(),
            });
        }
        if self.parts == 0 {
            self.part()?;
        }
        self.finish_part()?;
        let moved = |error| IoError::Io {
            path: self.dir.clone(),
            action: "cannot move the finished parts into place",
            error,
        };
        // A folder already there is moved aside first (a folder cannot be
        // renamed over one that has files), then removed.
        let old = self
            .dir
            .is_dir()
            .then(|| sibling(&self.dir, "old"))
            .transpose()?;
        if let Some(old) = &old {
            std::fs::rename(&self.dir, old).map_err(moved)?;
        }
        std::fs::rename(&self.tmp_dir, &self.dir).map_err(moved)?;
        self.done = true;
        if let Some(old) = old {
            std::fs::remove_dir_all(&old).map_err(|error| IoError::Io {
                path: old.clone(),
                action: "cannot remove the previous output (the new one is in place)",
                error,
            })?;
        }
        Ok(())
    }

    fn abort(&mut self) {
        self.current = None;
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp_dir);
            self.done = true;
        }
    }
}

impl Drop for PartWriter {
    fn drop(&mut self) {
        self.abort();
    }
}

/// `.{name}.{what}-{pid}` next to `path`.
fn sibling(path: &Path, what: &str) -> Result<PathBuf, IoError> {
    let name = path.file_name().ok_or_else(|| IoError::Io {
        path: path.to_path_buf(),
        action: "cannot write the parts",
        error: std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the output folder needs a name",
        ),
    })?;
    let mut sibling = OsString::from(".");
    sibling.push(name);
    sibling.push(format!(".{what}-{}", std::process::id()));
    Ok(path.with_file_name(sibling))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::read_numeric;
    use arrow::array::{ArrayRef, Float64Array};
    use arrow::datatypes::{DataType, Field, Schema};
    use pardyn_core::files::NumericLayout;
    use std::sync::Arc;

    fn batch(schema: &SchemaRef, from: usize, rows: usize) -> RecordBatch {
        let values = (from..from + rows)
            .map(|i| i as f64)
            .collect::<Float64Array>();
        RecordBatch::try_new(Arc::clone(schema), vec![Arc::new(values) as ArrayRef]).unwrap()
    }

    fn schema() -> SchemaRef {
        Arc::new(Schema::new(vec![Field::new("x", DataType::Float64, true)]))
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    fn part_writer(dir: &Path, schema: SchemaRef, part_rows: usize) -> Result<PartWriter, IoError> {
        PartWriter::create(
            dir,
            schema,
            &Provenance::new(),
            &TableOptions::default(),
            part_rows,
        )
    }

    fn x_column(dir: &Path) -> Vec<f64> {
        let layout = NumericLayout::new(&["x"], &["m"], 1, "a test table");
        read_numeric(dir, &layout).unwrap().columns.remove(0)
    }

    #[test]
    fn rows_split_into_parts_and_read_back_in_order() {
        let scratch = tempfile::tempdir().unwrap();
        let out = scratch.path().join("table");
        let schema = schema();
        let mut writer = part_writer(&out, schema.clone(), 4).unwrap();
        // Batches that straddle the parts' boundaries.
        for (from, rows) in [(0, 3), (3, 6), (9, 1)] {
            writer.write(&batch(&schema, from, rows)).unwrap();
        }
        assert!(!out.exists(), "nothing under the name before finish");
        writer.finish().unwrap();
        assert_eq!(
            names(&out),
            [
                "part-000000.parquet",
                "part-000001.parquet",
                "part-000002.parquet"
            ]
        );
        assert_eq!(
            x_column(&out),
            (0..10).map(|i| i as f64).collect::<Vec<_>>()
        );
        assert_eq!(names(scratch.path()), ["table"], "no temporary left");
    }

    #[test]
    fn no_rows_is_one_empty_part_and_a_folder_there_is_replaced() {
        let scratch = tempfile::tempdir().unwrap();
        let out = scratch.path().join("table");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("part-000007.parquet"), b"old").unwrap();
        let writer = part_writer(&out, schema(), 4).unwrap();
        writer.finish().unwrap();
        assert_eq!(names(&out), ["part-000000.parquet"]);
        assert!(x_column(&out).is_empty());
        assert_eq!(names(scratch.path()), ["table"]);
    }

    #[test]
    fn dropped_writer_leaves_nothing_and_a_file_is_refused() {
        let scratch = tempfile::tempdir().unwrap();
        let out = scratch.path().join("table");
        let schema = schema();
        let mut writer = part_writer(&out, schema.clone(), 2).unwrap();
        writer.write(&batch(&schema, 0, 5)).unwrap();
        drop(writer);
        assert!(names(scratch.path()).is_empty());

        let file = scratch.path().join("file");
        std::fs::write(&file, b"keep").unwrap();
        let err = part_writer(&file, schema, 2).unwrap_err().to_string();
        assert!(err.contains("file") && err.contains("folder"), "{err}");
        assert_eq!(std::fs::read(&file).unwrap(), b"keep");
    }
}
