//! Running one shard of a workload in checkpointed segments: each segment
//! (a fixed run of stripes) writes its own part files, each renamed into
//! place only when complete, and is then recorded in the shard's manifest
//! with their checksums. A rerun after a crash keeps the segments whose
//! files verify and computes the rest, so a killed run loses at most the
//! segment it was in.

use std::path::PathBuf;

use crate::exec::stripes::StripeEnvelope;
use crate::exec::{create_out_dir, run_ranges, Progress, RunError, RunOptions};
use crate::io::{IoError, Provenance, TableWriter};
use crate::output::{self, OutputError, TableRows, TableSink};
use crate::pipeline::tables;
use crate::plan::Plan;
use crate::scale::manifest::{
    file_sha256, verified, FileRecord, Layout, Manifest, ManifestError, SegmentRecord,
};
use crate::scale::shard::{sample_ranges, Shard};
use crate::workload::Workload;

/// Stripes per segment unless told otherwise: 16 stripes, about a million
/// samples, a few seconds of work per core between checkpoints.
pub const DEFAULT_SEGMENT_STRIPES: u64 = 16;

/// Test support only: the segment (0-based, of the shard) at whose
/// envelope part a write fails as if the disk were full.
pub const FAIL_SEGMENT_VAR: &str = "PARDYN_TEST_DISK_FULL_AT_SEGMENT";

/// Why a shard did not complete.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShardRunError {
    /// The engine stopped.
    #[error(transparent)]
    Run(#[from] RunError),
    /// Writing a part failed.
    #[error(transparent)]
    Io(#[from] IoError),
    /// Building a part table failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The manifest could not be read or written.
    #[error(transparent)]
    Manifest(#[from] ManifestError),
}

/// What a shard run did.
#[derive(Debug)]
pub struct ShardSummary {
    /// Which shard.
    pub shard: Shard,
    /// Segments in the shard.
    pub segments: u64,
    /// Segments found complete and verified, not recomputed.
    pub reused: u64,
    /// Samples computed by this run.
    pub computed_samples: u64,
    /// The manifest.
    pub manifest: PathBuf,
}

/// Runs shard `shard` of `workload` into `options.out_dir`, resuming from
/// its manifest. Call inside the rayon pool that should do the work.
pub fn run_shard(
    workload: &Workload,
    options: &RunOptions,
    shard: Shard,
    segment_stripes: u64,
    progress: Progress<'_>,
) -> Result<ShardSummary, ShardRunError> {
    let plan = Plan::new(workload);
    let layout = Layout {
        root: options.out_dir.clone(),
    };
    create_out_dir(&layout.root)?;
    let stripes = shard.stripes(&plan);
    let segment_stripes = segment_stripes.max(1);
    let segments = (stripes.end - stripes.start).div_ceil(segment_stripes);
    let wanted = tables(workload, options);
    let mut table_names = vec!["envelopes".to_string()];
    if wanted.workspace {
        table_names.push("workspace".into());
    }
    if wanted.samples {
        table_names.push("samples".into());
    }
    if wanted.capacity {
        table_names.push("capacity".into());
    }
    let fresh = Manifest {
        shard: shard.index,
        shards: shard.count,
        stripes: [stripes.start, stripes.end],
        segment_stripes,
        segments,
        tables: table_names,
        simulations: options.simulations,
        ..Manifest::describe(workload)
    };
    let manifest_path = layout.manifest(shard.index);
    let mut manifest = match Manifest::load(&manifest_path)? {
        Some(mut old) if old.same_work(&fresh) => {
            old.done
                .retain(|s| s.segment < segments && verified(&layout, s));
            old.pardyn_version = fresh.pardyn_version.clone();
            old.workload = fresh.workload.clone();
            old
        }
        _ => fresh,
    };
    manifest.save(&manifest_path)?;
    for table in &manifest.tables {
        let dir = layout
            .root
            .join(table)
            .join(format!("shard={}", shard.index));
        remove_temporaries(&dir, |name| {
            name.starts_with('.') && name.contains(".parquet.tmp-")
        });
    }
    let stale_manifest = format!("shard={}.toml.tmp-", shard.index);
    remove_temporaries(&layout.manifests(), |name| {
        name.starts_with(&stale_manifest)
    });
    let reused = manifest.done.len() as u64;
    let fail_at = std::env::var(FAIL_SEGMENT_VAR)
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok());
    let provenance = shard_provenance(workload, shard);
    let mut computed_samples = 0;
    for segment in 0..segments {
        let first = stripes.start + segment * segment_stripes;
        let these = first..(first + segment_stripes).min(stripes.end);
        let ranges = sample_ranges(&plan, these);
        let samples: u64 = ranges.iter().map(|r| r.end - r.start).sum();
        if manifest.done.iter().any(|s| s.segment == segment) {
            progress(samples);
            continue;
        }
        let part = |table: &str| Layout::part(table, shard.index, segment);
        let create = |table: &str, schema| -> Result<TableWriter, ShardRunError> {
            let path = layout.resolve(&part(table));
            if let Some(dir) = path.parent() {
                create_out_dir(dir)?;
            }
            let mut p = provenance.clone();
            p.push("pardyn.segment", segment.to_string());
            Ok(TableWriter::create(&path, schema, &p)?)
        };
        let mut sink = TableSink::open(workload, wanted, create)?;
        let mut done: Vec<StripeEnvelope> = Vec::new();
        run_ranges(
            workload,
            &plan,
            options,
            &ranges,
            &TableRows::new(workload, &plan, wanted),
            &mut sink,
            &mut |stripe| done.push(stripe),
            progress,
        )?;
        // The envelope part last: the segment's other parts are complete
        // once it is in place (and only the manifest makes a segment count).
        sink.finish()?;
        // Run order, which a merge reads back: job by job (payload
        // variants computed together hand their stripes on interleaved).
        done.sort_by_key(|s| (s.job, s.stripe));
        let batch = output::stripe_batch(workload, &plan, &done)?;
        let mut envelopes = create("envelopes", batch.schema())?;
        envelopes.write(&batch)?;
        if fail_at == Some(segment) {
            return Err(injected_disk_full(&envelopes).into());
        }
        envelopes.finish()?;
        let mut files = Vec::new();
        for table in &manifest.tables {
            let path = part(table);
            let sha256 = file_sha256(&layout.resolve(&path)).map_err(|error| IoError::Io {
                path: layout.resolve(&path),
                action: "cannot read back",
                error,
            })?;
            files.push(FileRecord { path, sha256 });
        }
        manifest.done.push(SegmentRecord { segment, files });
        manifest.save(&manifest_path)?;
        computed_samples += samples;
    }
    Ok(ShardSummary {
        shard,
        segments,
        reused,
        computed_samples,
        manifest: manifest_path,
    })
}

/// Removes the temporaries (`.NAME.tmp-PID`) that a killed resumable run
/// left directly in its output folder while it merged and finished: one
/// resumable run owns its folder, so no live writer's file is touched.
pub fn remove_stale_outputs(dir: &std::path::Path) {
    remove_temporaries(dir, |name| name.starts_with('.') && name.contains(".tmp-"));
}

/// Removes what a killed run left under temporary names in one of this
/// shard's folders (`.NAME.tmp-PID` from [`TableWriter`], the manifest's
/// `shard=K.toml.tmp-PID`): no other live run writes there.
fn remove_temporaries(dir: &std::path::Path, temporary: impl Fn(&str) -> bool) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        if temporary(&entry.file_name().to_string_lossy()) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// The error a full disk gives, for the test of that path; the writer is
/// dropped by the caller's return, which removes its temporary.
fn injected_disk_full(writer: &TableWriter) -> IoError {
    IoError::Io {
        path: writer.path().to_path_buf(),
        action: "cannot write",
        error: std::io::Error::new(
            std::io::ErrorKind::StorageFull,
            format!("No space left on device (injected by {FAIL_SEGMENT_VAR})"),
        ),
    }
}

/// Provenance of a shard's part files.
fn shard_provenance(workload: &Workload, shard: Shard) -> Provenance {
    let mut p = output::run_provenance(workload);
    p.push("pardyn.shard", shard.to_string());
    p
}
