//! The run's per-sample tables as the engine's sink: `samples`,
//! `workspace` and `capacity` rows built as Arrow batches on the worker
//! threads ([`TableRows`]) and written by [`TableSink`], whether the files
//! are a plain run's outputs or one segment's part files.

use std::path::PathBuf;

use arrow::datatypes::SchemaRef;
use arrow::record_batch::RecordBatch;

use super::{capacity_map_batch, samples_batch, OutputError, WorkspaceColumns};
use crate::exec::sink::{ChunkSink, RowBuilder, SinkError};
use crate::exec::ChunkResult;
use crate::io::{IoError, TableWriter};
use crate::plan::{Plan, Source};
use crate::workload::Workload;

/// Which of the per-sample tables a run writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tables {
    /// `samples`.
    pub samples: bool,
    /// `workspace` (sweep chunks only).
    pub workspace: bool,
    /// `capacity` (sweep chunks with capacity loads only).
    pub capacity: bool,
}

/// One chunk's rows of each table written.
#[derive(Debug, Default)]
pub struct TableRowsOf {
    samples: Option<RecordBatch>,
    workspace: Option<RecordBatch>,
    capacity: Option<RecordBatch>,
}

/// Builds the rows of [`Tables`] from the engine's chunk results.
pub struct TableRows<'a> {
    workload: &'a Workload,
    plan: &'a Plan,
    tables: Tables,
    workspace: WorkspaceColumns,
    /// `samples`' schema, made once.
    samples: SchemaRef,
}

impl<'a> TableRows<'a> {
    /// The rows of `tables` for the chunks of `plan`.
    pub fn new(workload: &'a Workload, plan: &'a Plan, tables: Tables) -> Self {
        Self {
            workload,
            plan,
            tables,
            workspace: WorkspaceColumns::new(workload),
            samples: super::samples_schema(&workload.robot),
        }
    }
}

impl RowBuilder for TableRows<'_> {
    type Rows = TableRowsOf;

    fn wants_capacity(&self) -> bool {
        self.tables.capacity
    }

    fn wants_records(&self) -> bool {
        let t = self.tables;
        t.samples || t.workspace || t.capacity
    }

    // Only `workspace.parquet` writes it.
    fn wants_condition(&self) -> bool {
        self.tables.workspace
    }

    fn rows(&self, r: &ChunkResult) -> Result<Option<TableRowsOf>, SinkError> {
        let sweep = matches!(self.plan.jobs[r.chunk.job].source, Source::Workspace(_));
        let mut rows = TableRowsOf::default();
        if self.tables.samples {
            rows.samples = Some(samples_batch(self.workload, self.plan, r, &self.samples)?);
        }
        if self.tables.workspace && sweep {
            rows.workspace = Some(self.workspace.batch(self.workload, self.plan, r)?);
        }
        if let (true, Some(c)) = (self.tables.capacity, &r.capacity) {
            rows.capacity = Some(capacity_map_batch(self.workload, self.plan, r.chunk, c)?);
        }
        Ok(Some(rows))
    }
}

/// The open writers of [`Tables`].
#[derive(Debug, Default)]
pub struct TableSink {
    /// `samples`, if written.
    pub samples: Option<TableWriter>,
    /// `workspace`, if written.
    pub workspace: Option<TableWriter>,
    /// `capacity`, if written.
    pub capacity: Option<TableWriter>,
}

impl TableSink {
    /// Opens a writer for each table of `tables`: `open(name, schema)` with
    /// the table's name (`samples`, `workspace`, `capacity`) makes it where
    /// it belongs (a run's `NAME.parquet`, a segment's part file).
    pub fn open<E>(
        workload: &Workload,
        tables: Tables,
        mut open: impl FnMut(&str, SchemaRef) -> Result<TableWriter, E>,
    ) -> Result<Self, E> {
        Ok(Self {
            samples: tables
                .samples
                .then(|| open("samples", super::samples_schema(&workload.robot)))
                .transpose()?,
            workspace: tables
                .workspace
                .then(|| open("workspace", WorkspaceColumns::new(workload).schema()))
                .transpose()?,
            capacity: tables
                .capacity
                .then(|| open("capacity", super::capacity_map_schema()))
                .transpose()?,
        })
    }

    /// Closes every table, renaming each into place; their final paths in
    /// the order samples, workspace, capacity.
    pub fn finish(self) -> Result<Vec<PathBuf>, IoError> {
        let mut files = Vec::new();
        for w in [self.samples, self.workspace, self.capacity]
            .into_iter()
            .flatten()
        {
            files.push(w.path().to_path_buf());
            w.finish()?;
        }
        Ok(files)
    }
}

impl ChunkSink for TableSink {
    type Rows = TableRowsOf;

    fn write(&mut self, rows: TableRowsOf) -> Result<(), SinkError> {
        let pairs = [
            (self.samples.as_mut(), rows.samples),
            (self.workspace.as_mut(), rows.workspace),
            (self.capacity.as_mut(), rows.capacity),
        ];
        for (writer, batch) in pairs {
            if let (Some(w), Some(b)) = (writer, batch) {
                w.write(&b)?;
            }
        }
        Ok(())
    }
}

impl From<OutputError> for crate::exec::RunError {
    fn from(e: OutputError) -> Self {
        Self::Output(Box::new(e))
    }
}

impl From<IoError> for crate::exec::RunError {
    fn from(e: IoError) -> Self {
        Self::Output(Box::new(e))
    }
}
