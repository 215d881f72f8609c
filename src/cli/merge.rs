//! `pardyn merge`: the shards of a run combined into its usual outputs.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use pardyn::exec::RunSummary;
use pardyn::scale::merge::merge;

use super::run::{print_sizing_table, sizing_plots};

/// Arguments of `pardyn merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The --out folder the shards wrote into.
    dir: PathBuf,
    /// Where to write envelopes.parquet (and workspace/samples.parquet) [default: DIR].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// The workload file, if not where the shards found it (it must be the same text).
    #[arg(long)]
    workload: Option<PathBuf>,
    /// Write no plots (as `pardyn run --no-plots`).
    #[arg(long)]
    no_plots: bool,
    /// No summary.
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// `pardyn merge`.
pub fn run(args: MergeArgs) -> anyhow::Result<ExitCode> {
    let out = args.out.unwrap_or_else(|| args.dir.clone());
    let merged = merge(&args.dir, &out, args.workload.as_deref())
        .with_context(|| format!("merging the shards in {}", args.dir.display()))?;
    let workload = merged.workload;
    let shards = merged.shards;
    let summary = RunSummary {
        plan: merged.plan,
        envelopes: merged.envelopes,
        files: merged.files,
    };
    // The plots of an unsharded run (its simulations are not sharded: run
    // them with `pardyn simulate`).
    let plots = if args.no_plots {
        Vec::new()
    } else {
        sizing_plots(&workload, &out, &summary)?
    };
    if !args.quiet {
        print_sizing_table(&workload, &summary);
        eprintln!("merged {shards} shards");
        for f in summary.files.iter().chain(&plots) {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
