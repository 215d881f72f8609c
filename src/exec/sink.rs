//! Where the rows of computed chunks go. The engine knows no output
//! format: a [`RowBuilder`] turns each chunk's results into rows on the
//! worker threads (in parallel), and a [`ChunkSink`] takes them in sample
//! order, one chunk after the other. pardyn's Parquet tables
//! ([`crate::output::TableRows`], [`crate::output::TableSink`]) serve plain
//! runs and the segments of sharded and resumable runs alike.

use super::ChunkResult;

/// Why rows could not be built or written; its message names the file.
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// Builds a chunk's rows, on any worker thread.
pub trait RowBuilder: Sync {
    /// A chunk's rows, as the sink takes them.
    type Rows: Send;

    /// Whether the engine is to compute the capacity of sweep poses
    /// ([`ChunkResult::capacity`]).
    fn wants_capacity(&self) -> bool;

    /// Whether the rows read each sample's records in [`ChunkResult`]
    /// (times, states, statuses, demands, condition numbers). Without
    /// them the engine takes the envelopes of kernel-computed chunks
    /// straight from the kernel's lanes and leaves the records empty.
    fn wants_records(&self) -> bool {
        true
    }

    /// Whether the rows read the grid poses' condition numbers
    /// ([`ChunkResult::condition`]); without them the kernel skips the
    /// exact figure (statuses are the same).
    fn wants_condition(&self) -> bool {
        true
    }

    /// The rows of one chunk; `None` when it has none to write.
    fn rows(&self, result: &ChunkResult) -> Result<Option<Self::Rows>, SinkError>;
}

/// Takes the chunks' rows in sample order, one chunk after the other
/// (while the workers compute the next window of chunks).
pub trait ChunkSink: Send {
    /// What it takes.
    type Rows: Send;

    /// Writes one chunk's rows.
    fn write(&mut self, rows: Self::Rows) -> Result<(), SinkError>;
}

/// No rows: a run that writes envelopes only.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoRows;

impl RowBuilder for NoRows {
    type Rows = ();

    fn wants_capacity(&self) -> bool {
        false
    }

    fn wants_records(&self) -> bool {
        false
    }

    fn wants_condition(&self) -> bool {
        false
    }

    fn rows(&self, _: &ChunkResult) -> Result<Option<()>, SinkError> {
        Ok(None)
    }
}

impl ChunkSink for NoRows {
    type Rows = ();

    fn write(&mut self, _: ()) -> Result<(), SinkError> {
        Ok(())
    }
}
