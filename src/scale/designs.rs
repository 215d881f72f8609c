//! A design study split across shards: variants are the unit. Shard K of
//! N owns the contiguous variants `K V / N .. (K + 1) V / N` and writes
//! them in segments of [`SEGMENT_VARIANTS`], each a Parquet file
//! `OUT/designs/shard=K/variants-FIRST-END.parquet` written under a
//! temporary name and renamed when complete, carrying the study's and the
//! family's SHA-256. A rerun keeps the segments already there (checked to
//! be of the same study) and computes the rest, so a killed shard resumes
//! where it stopped. The merge reads every segment, checks that they
//! cover every variant once, and ranks them as an unsharded run does.

use std::ops::Range;
use std::path::{Path, PathBuf};

use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use crate::design::Study;
use crate::exec::design::{evaluate_variant, VariantResult};
use crate::exec::{RunError, RunOptions};
use crate::files::DataFiles;
use crate::io::{IoError, TableWriter};
use crate::output::{design_provenance, designs_batch, designs_schema, OutputError};
use crate::scale::shard::Shard;

/// Variants per segment file.
pub const SEGMENT_VARIANTS: usize = 16;

/// Why a study's shard or merge failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// Evaluating a variant failed (an output could not be built, or Ctrl-C).
    #[error(transparent)]
    Run(#[from] RunError),
    /// A table could not be built.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A file could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A segment file is unreadable or of another study.
    #[error("{}: {detail}", path.display())]
    Segment {
        /// The segment file.
        path: PathBuf,
        /// What is wrong and what to do.
        detail: String,
    },
    /// Some variants have no segment yet.
    #[error("{}: variants {} are missing: run the shards that own them, then merge again", dir.display(), describe_ranges(missing))]
    Missing {
        /// The study's `designs/` folder.
        dir: PathBuf,
        /// The missing variant ranges.
        missing: Vec<Range<usize>>,
    },
}

fn describe_ranges(ranges: &[Range<usize>]) -> String {
    ranges
        .iter()
        .map(|r| format!("{}..{}", r.start, r.end))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The variants shard `shard` owns among `total`.
pub fn shard_variants(shard: Shard, total: usize) -> Range<usize> {
    let at = |k: u64| (k as u128 * total as u128 / shard.count as u128) as usize;
    at(shard.index)..at(shard.index + 1)
}

/// Evaluates `variants` of `study` in order, calling `progress` after each.
pub fn evaluate_variants(
    study: &Study,
    variants: Range<usize>,
    files: &dyn DataFiles,
    options: &RunOptions,
    progress: &dyn Fn(),
) -> Result<Vec<VariantResult>, RunError> {
    variants
        .map(|v| {
            let r = evaluate_variant(study, v, files, options);
            progress();
            r
        })
        .collect()
}

/// The study's segment folder in `out`.
pub fn designs_dir(out: &Path) -> PathBuf {
    out.join("designs")
}

/// Runs shard `shard` of `study` into `out`, keeping the segments a
/// previous run of it completed. Returns (variants computed now, variants
/// the shard owns).
pub fn run_study_shard(
    study: &Study,
    shard: Shard,
    out: &Path,
    files: &dyn DataFiles,
    options: &RunOptions,
    progress: &dyn Fn(),
) -> Result<(usize, usize), StudyError> {
    let owned = shard_variants(shard, study.variants.len());
    let dir = designs_dir(out).join(format!("shard={}", shard.index));
    std::fs::create_dir_all(&dir).map_err(|error| RunError::OutputDir {
        path: dir.clone(),
        error,
    })?;
    let provenance = design_provenance(study);
    let mut computed = 0;
    for first in owned.clone().step_by(SEGMENT_VARIANTS) {
        let segment = first..(first + SEGMENT_VARIANTS).min(owned.end);
        let path = dir.join(format!(
            "variants-{:07}-{:07}.parquet",
            segment.start, segment.end
        ));
        if path.exists() {
            read_segment(&path, study)?;
            segment.clone().for_each(|_| progress());
            continue;
        }
        let results = evaluate_variants(study, segment.clone(), files, options, progress)?;
        let kind = study.family.kind;
        let batch = designs_batch(kind, &results)?;
        let mut writer = TableWriter::create(&path, designs_schema(kind), &provenance)?;
        writer.write(&batch)?;
        writer.finish()?;
        computed += segment.len();
    }
    Ok((computed, owned.len()))
}

/// Every variant's rows from the segments in `out`, in variant order.
pub fn read_study_segments(study: &Study, out: &Path) -> Result<Vec<RecordBatch>, StudyError> {
    let dir = designs_dir(out);
    let mut segments: Vec<(Range<usize>, PathBuf)> = Vec::new();
    let shards = std::fs::read_dir(&dir).map_err(|e| StudyError::Segment {
        path: dir.clone(),
        detail: format!("cannot list the shards' segments: {e}"),
    })?;
    for shard in shards.flatten() {
        let Ok(files) = std::fs::read_dir(shard.path()) else {
            continue;
        };
        for file in files.flatten() {
            let path = file.path();
            let name = file.file_name().to_string_lossy().to_string();
            if name.starts_with('.') {
                continue;
            }
            let range = name
                .strip_prefix("variants-")
                .and_then(|n| n.strip_suffix(".parquet"))
                .and_then(|n| n.split_once('-'))
                .and_then(|(a, b)| Some(a.parse().ok()?..b.parse().ok()?));
            match range {
                Some(r) => segments.push((r, path)),
                None => {
                    return Err(StudyError::Segment {
                        path,
                        detail: "not a segment file of `pardyn design` (variants-FIRST-END.parquet); remove it".into(),
                    })
                }
            }
        }
    }
    segments.sort_by_key(|(r, _)| (r.start, r.end));
    let mut missing = Vec::new();
    let mut next = 0;
    let mut batches = Vec::new();
    for (range, path) in segments {
        if range.start < next || range.end > study.variants.len() {
            return Err(StudyError::Segment {
                path,
                detail: format!(
                    "variants {}..{} overlap another segment or lie beyond the study's {}: \
                     was the study's variant count changed? remove the stale shards",
                    range.start,
                    range.end,
                    study.variants.len()
                ),
            });
        }
        if range.start > next {
            missing.push(next..range.start);
        }
        let batch = read_segment(&path, study)?;
        if batch.num_rows() != range.len() {
            return Err(StudyError::Segment {
                path,
                detail: format!(
                    "holds {} rows for {} variants",
                    batch.num_rows(),
                    range.len()
                ),
            });
        }
        batches.push(batch);
        next = range.end;
    }
    if next < study.variants.len() {
        missing.push(next..study.variants.len());
    }
    if !missing.is_empty() {
        return Err(StudyError::Missing { dir, missing });
    }
    Ok(batches)
}

/// A segment's rows, after checking it was written for this study.
fn read_segment(path: &Path, study: &Study) -> Result<RecordBatch, StudyError> {
    let segment = |detail: String| StudyError::Segment {
        path: path.to_path_buf(),
        detail,
    };
    let file = std::fs::File::open(path).map_err(|e| segment(format!("cannot open: {e}")))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| segment(format!("not a readable Parquet file: {e}")))?;
    let expected = design_provenance(study);
    let wanted = ["pardyn.workload_sha256", "pardyn.family_sha256"];
    let metadata = builder.metadata().file_metadata().key_value_metadata();
    for key in wanted {
        let found = metadata
            .and_then(|m| m.iter().find(|kv| kv.key == key))
            .and_then(|kv| kv.value.clone());
        if found.as_deref() != expected.get(key) {
            return Err(segment(format!(
                "written by another study or family ({key} differs): remove the `designs/` folder \
                 or choose another --out"
            )));
        }
    }
    let reader = builder
        .build()
        .map_err(|e| segment(format!("not a readable Parquet file: {e}")))?;
    let batches = reader
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| segment(format!("cannot read: {e}")))?;
    arrow::compute::concat_batches(&designs_schema(study.family.kind), &batches)
        .map_err(|e| segment(format!("not a segment of this version of pardyn: {e}")))
}
