//! `pardyn run --shard K/N` and `--resumable`: a run in checkpointed
//! segments, one shard of a cluster job or the whole run.

use std::path::Path;

use anyhow::Context;

use pardyn::exec::{RunOptions as ExecOptions, RunSummary};
use pardyn::scale::checkpoint::{remove_stale_outputs, run_shard, DEFAULT_SEGMENT_STRIPES};
use pardyn::scale::manifest::Layout;
use pardyn::scale::merge::merge;
use pardyn::scale::shard::Shard;
use pardyn::workload::Workload;

use super::progress_bar;

/// Options of sharded and resumable runs.
#[derive(clap::Args, Debug)]
pub struct ShardArgs {
    /// Compute shard K of N (K from 0 to N-1) into Hive-style part files
    /// (OUT/envelopes/shard=K/...); combine them with `pardyn merge OUT`.
    /// Without it, a Slurm job array's SLURM_ARRAY_TASK_ID/COUNT or a
    /// Kubernetes Indexed Job's JOB_COMPLETION_INDEX (with --shards) name it.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// The number of shards N, for JOB_COMPLETION_INDEX (or to override
    /// SLURM_ARRAY_TASK_COUNT).
    #[arg(long, value_name = "N", conflicts_with = "shard", value_parser = clap::value_parser!(u64).range(1..))]
    shards: Option<u64>,
    /// Run unsharded but in checkpointed segments: after a crash the same
    /// command resumes, keeping the segments whose checksums verify.
    #[arg(long)]
    pub resumable: bool,
    /// Stripes of 65 536 samples per checkpointed segment.
    #[arg(long, default_value_t = DEFAULT_SEGMENT_STRIPES, value_parser = clap::value_parser!(u64).range(1..))]
    segment_stripes: u64,
}

impl ShardArgs {
    /// The shard asked for, on the command line or by a scheduler.
    pub fn resolve(&self) -> anyhow::Result<Option<Shard>> {
        if self.shard.is_some() {
            return Ok(self.shard);
        }
        let shard = Shard::from_env(|k| std::env::var(k).ok(), self.shards)
            .context("cannot tell which shard to run")?;
        if shard.is_none() && self.shards.is_some() {
            anyhow::bail!(
                "--shards N needs JOB_COMPLETION_INDEX or SLURM_ARRAY_TASK_ID to say which \
                 shard this is; give --shard K/N instead"
            );
        }
        Ok(shard)
    }
}

/// Runs one shard (`None`), or (`--resumable`) the whole run as one shard
/// merged into the usual files (what they hold).
pub fn run_in_segments(
    path: &Path,
    workload: &Workload,
    options: &ExecOptions,
    shard: Option<Shard>,
    args: &ShardArgs,
    pool: &rayon::ThreadPool,
    quiet: bool,
) -> anyhow::Result<Option<RunSummary>> {
    let plan = pardyn::plan::Plan::new(workload);
    let shard_given = shard.is_some();
    let shard = shard.unwrap_or_else(Shard::whole);
    let bar = progress_bar(plan.total_samples, quiet);
    let summary = pool
        .install(|| {
            run_shard(workload, options, shard, args.segment_stripes, &|n| {
                bar.inc(n)
            })
        })
        .with_context(|| format!("running {} (shard {shard})", path.display()))?;
    bar.finish_and_clear();
    if summary.reused > 0 {
        eprintln!(
            "resumed: {} of {} segments were complete and verified",
            summary.reused, summary.segments
        );
    }
    let dir = &options.out_dir;
    if shard_given {
        if !quiet {
            eprintln!(
                "shard {shard}: {} segments ({} samples computed now) in {}; \
                 when every shard is done: pardyn merge {}",
                summary.segments,
                summary.computed_samples,
                dir.display(),
                dir.display()
            );
        }
        return Ok(None);
    }
    remove_stale_outputs(dir);
    let merged =
        merge(dir, dir, Some(path)).with_context(|| format!("merging {}", dir.display()))?;
    remove_parts(dir).with_context(|| format!("removing the part files in {}", dir.display()))?;
    Ok(Some(RunSummary {
        plan: merged.plan,
        envelopes: merged.envelopes,
        files: merged.files,
    }))
}

/// Removes the segments of a merged resumable run: its files are now in
/// the merged outputs.
fn remove_parts(dir: &Path) -> std::io::Result<()> {
    let layout = Layout {
        root: dir.to_path_buf(),
    };
    for table in ["envelopes", "workspace", "samples", "capacity"] {
        let shard = dir.join(table).join("shard=0");
        if shard.is_dir() {
            std::fs::remove_dir_all(&shard)?;
            // Only if now empty: anything else there is not ours.
            let _ = std::fs::remove_dir(dir.join(table));
        }
    }
    let manifest = layout.manifest(0);
    if manifest.is_file() {
        std::fs::remove_file(manifest)?;
        let _ = std::fs::remove_dir(layout.manifests());
    }
    Ok(())
}
