//! `pardyn run`: a whole sizing study from one workload file.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Context;

use pardyn::exec::{default_out_dir, RunOptions as ExecOptions};
use pardyn::pipeline::run_workload;
use pardyn::workload::Workload;

use super::finish::{finish, Finish};
use super::shard::{run_in_segments, ShardArgs};
use super::{progress_bar, thread_pool, RunOptions};

/// Arguments of `pardyn run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Workload file (TOML). Without it, lists the shipped workloads.
    workload: Option<PathBuf>,
    /// Output folder [default: results/<workload name>/].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Also write samples.parquet (one row per sample), whatever the workload says.
    #[arg(long)]
    samples: bool,
    /// Write envelopes.parquet only: no workspace.parquet, no samples.parquet,
    /// no plots, no simulations.
    #[arg(long, conflicts_with = "samples")]
    envelopes_only: bool,
    /// Write no plots (PNG and SVG next to the Parquet files).
    #[arg(long)]
    no_plots: bool,
    #[command(flatten)]
    drives: super::drives::DriveArgs,
    #[command(flatten)]
    shard: ShardArgs,
    #[command(flatten)]
    run: RunOptions,
}

const EXPLAIN: &str = "\
pardyn run WORKLOAD.toml evaluates a sizing study: a robot, payload variants,
trajectories and workspace sweeps (see docs/workload-format.md). It writes
into results/<name>/ (or --out):
  envelopes.parquet  per case and actuator: min/max/peak/RMS effort, peak speed
                     and power, stroke used, margins, samples by status
  workspace.parquet  per grid pose of the sweeps: status, condition number and
                     per load case the largest |tau| and its actuator
  capacity.parquet   per grid pose and `capacity` load: payload, acceleration-scale
                     and worst-direction capacity with the limiting actuators
  samples.parquet    per sample (with --samples or [output] samples = true)
  drives.parquet     per actuator, the lightest catalogue drive (one part number
                     for all, or --drive-choice per-actuator; with --drives
                     CATALOGUE.csv or [drives] in the workload)
  envelopes.png/svg, workspace-<sweep>-<load>.png/svg,
  capacity-<sweep>-<load>-payload/-linear.png/svg      plots (unless --no-plots)
  simulation.parquet and plots, when the workload has [[simulations]]
and prints a sizing table (and the drive choices).";

/// `pardyn run`.
pub fn run(args: RunArgs) -> anyhow::Result<ExitCode> {
    let Some(path) = args.workload else {
        println!("{EXPLAIN}\n");
        list_workloads(Path::new("workloads"));
        return Ok(ExitCode::SUCCESS);
    };
    let workload = Workload::from_file(&path, &pardyn::io::TableFiles)?;
    let drives = super::drives::selection(&workload, &args.drives)?;
    let shard = args.shard.resolve()?;
    let out_dir = args.out.unwrap_or_else(|| default_out_dir(&workload));
    let options = ExecOptions {
        out_dir: out_dir.clone(),
        chunk: args.run.chunk as usize,
        samples: !args.envelopes_only && (args.samples || workload.output.samples),
        workspace: !args.envelopes_only && workload.output.workspace,
        simulations: !args.envelopes_only,
        stop: Some(stop_on_ctrl_c()),
    };
    let pool = thread_pool(args.run.threads)?;
    let summary = if shard.is_some() || args.shard.resumable {
        let merged = run_in_segments(
            &path,
            &workload,
            &options,
            shard,
            &args.shard,
            &pool,
            args.run.quiet,
        )?;
        // A shard writes part files only: plots and simulations come with the merge.
        let Some(summary) = merged else {
            return Ok(ExitCode::SUCCESS);
        };
        summary
    } else {
        let plan_samples = pardyn::plan::Plan::new(&workload).total_samples;
        let bar = progress_bar(plan_samples, args.run.quiet);
        let summary = pool
            .install(|| run_workload(&workload, &options, &|n| bar.inc(n)))
            .with_context(|| format!("running {}", path.display()))?;
        bar.finish_and_clear();
        summary
    };
    finish(
        &workload,
        &summary,
        &out_dir,
        &Finish {
            drives: drives.as_ref(),
            plots: !args.no_plots && !args.envelopes_only,
            simulations: options.simulations,
            quiet: args.run.quiet,
        },
        &pool,
    )?;
    Ok(ExitCode::SUCCESS)
}

/// A flag that Ctrl-C sets, so that a run stops between windows and
/// removes its temporary files instead of dying mid-write. A second Ctrl-C
/// is left to the default handler.
pub(crate) fn stop_on_ctrl_c() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    // Without a handler (one is already set) Ctrl-C still ends the run;
    // only the tidy-up is lost, and the outputs keep their temporary names.
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
    stop
}

fn list_workloads(dir: &Path) {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "toml"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    if files.is_empty() {
        println!(
            "No workloads found in {}/ (run from the project folder).",
            dir.display()
        );
        return;
    }
    println!("Shipped workloads (pardyn run FILE; design studies: pardyn design FILE):");
    for f in files {
        let table = std::fs::read_to_string(&f)
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok());
        let about = table
            .as_ref()
            .and_then(|t| t.get("description").and_then(|d| d.as_str()))
            .unwrap_or_default();
        let command = match table.as_ref().is_some_and(|t| t.contains_key("design")) {
            true => "design",
            false => "run",
        };
        println!("  {command:<7} {:<36} {about}", f.display());
    }
}
