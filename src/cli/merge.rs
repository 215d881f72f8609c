//! `pardyn merge`: the shards of a run combined into its usual outputs,
//! finished as the unsharded run finishes (plots, drives, simulations).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use pardyn::exec::RunSummary;
use pardyn::scale::merge::merge;

use super::finish::{finish, Finish};
use super::thread_pool;

/// Arguments of `pardyn merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The --out folder the shards wrote into.
    dir: PathBuf,
    /// Where to write the merged outputs [default: DIR].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// The workload file, if not where the shards found it (it must be the same text).
    #[arg(long)]
    workload: Option<PathBuf>,
    #[command(flatten)]
    drives: super::drives::DriveArgs,
    /// Write no plots (as `pardyn run --no-plots`).
    #[arg(long)]
    no_plots: bool,
    /// Run none of the workload's simulations (the shards' manifests say
    /// whether the run would have: not after `--envelopes-only`).
    #[arg(long)]
    no_simulations: bool,
    /// Worker threads for the simulations (0: one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    threads: usize,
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
    let drives = super::drives::selection(&workload, &args.drives)?;
    let summary = RunSummary {
        plan: merged.plan,
        envelopes: merged.envelopes,
        files: merged.files,
    };
    if !args.quiet {
        eprintln!("merged {} shards", merged.shards);
    }
    finish(
        &workload,
        &summary,
        &out,
        &Finish {
            drives: drives.as_ref(),
            plots: !args.no_plots,
            simulations: merged.simulations && !args.no_simulations,
            quiet: args.quiet,
        },
        &thread_pool(args.threads)?,
    )?;
    Ok(ExitCode::SUCCESS)
}
