//! `pardyn run`: a whole sizing study from one workload file.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::Context;

use pardyn::exec::{default_out_dir, run_workload, RunOptions as ExecOptions, RunSummary};
use pardyn::plan::Source;
use pardyn::workload::Workload;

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
    /// Drive catalogue (CSV, see docs/workload-format.md): choose per
    /// actuator the smallest drive that covers the envelopes, into
    /// drives.parquet (overrides the workload's [drives] catalogue).
    #[arg(long, value_name = "CATALOGUE.csv")]
    drives: Option<PathBuf>,
    /// Margin above every requirement for drive selection, as a fraction
    /// (0.2: 20 %) [default: the workload's, else 0].
    #[arg(long, value_name = "FRACTION", value_parser = parse_margin)]
    drive_margin: Option<f64>,
    #[command(flatten)]
    shard: ShardArgs,
    #[command(flatten)]
    run: RunOptions,
}

/// The envelope bar chart and, when workspace.parquet (capacity.parquet)
/// was written, a heatmap slice per sweep and load case (and capacity).
pub(crate) fn sizing_plots(
    workload: &Workload,
    out_dir: &Path,
    summary: &RunSummary,
) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = pardyn::plot::envelope_plot(out_dir, workload, summary)?;
    let workspace = out_dir.join("workspace.parquet");
    if summary.files.contains(&workspace) {
        files.extend(pardyn::plot::workspace_plots(
            out_dir, workload, &workspace,
        )?);
    }
    let capacity = out_dir.join("capacity.parquet");
    if summary.files.contains(&capacity) {
        files.extend(pardyn::plot::capacity_plots(out_dir, workload, &capacity)?);
    }
    Ok(files)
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
  drives.parquet     per actuator, the smallest catalogue drive (with --drives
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
    let drives = super::drives::selection(&workload, args.drives.as_deref(), args.drive_margin)?;
    let shard = args.shard.resolve()?;
    let out_dir = args.out.unwrap_or_else(|| default_out_dir(&workload));
    let options = ExecOptions {
        out_dir: out_dir.clone(),
        chunk: args.run.chunk as usize,
        samples: !args.envelopes_only && (args.samples || workload.output.samples),
        workspace: !args.envelopes_only && workload.output.workspace,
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
    // --envelopes-only writes envelopes.parquet alone: no plots, no simulations.
    let plots = if args.no_plots || args.envelopes_only {
        Vec::new()
    } else {
        sizing_plots(&workload, &options.out_dir, &summary)?
    };
    if !args.run.quiet {
        print_sizing_table(&workload, &summary);
    }
    let mut files = summary.files.clone();
    files.extend(plots);
    if let Some(drives) = &drives {
        files.push(super::drives::choose(
            &workload,
            &summary,
            drives,
            &out_dir,
            args.run.quiet,
        )?);
    }
    if !args.run.quiet {
        for f in &files {
            eprintln!("wrote {}", f.display());
        }
    }
    if !workload.simulations.is_empty() && !args.envelopes_only {
        let all: Vec<_> = workload.simulations.iter().collect();
        pool.install(|| {
            super::simulate::run_simulations(
                &workload,
                &all,
                &options.out_dir,
                "run",
                !args.no_plots,
                args.run.quiet,
            )
        })?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A margin: a finite fraction, not negative.
fn parse_margin(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!(
            "expected a fraction >= 0 (0.2 for 20 %), found `{text}`"
        )),
    }
}

/// A flag that Ctrl-C sets, so that a run stops between windows and
/// removes its temporary files instead of dying mid-write. A second Ctrl-C
/// is left to the default handler.
fn stop_on_ctrl_c() -> Arc<AtomicBool> {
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
    println!("Shipped workloads (pardyn run FILE):");
    for f in files {
        let about = std::fs::read_to_string(&f)
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .and_then(|t| {
                t.get("description")
                    .and_then(|d| d.as_str())
                    .map(str::to_string)
            })
            .unwrap_or_default();
        println!("  {:<36} {}", f.display(), about);
    }
}

/// Per actuator, over every case: the peak effort and where, the largest
/// RMS, peak speed and power, and the smallest force margin.
pub(crate) fn print_sizing_table(workload: &Workload, summary: &RunSummary) {
    let robot = &workload.robot;
    let case_name = |c: usize| {
        let case = &summary.plan.cases[c];
        let payload = &workload.payloads[case.payload].name;
        match (case.source, case.load) {
            (Source::Trajectory(t), _) => format!("{payload} / {}", workload.trajectories[t].name),
            (Source::Workspace(w), Some(l)) => format!(
                "{payload} / {} / {}",
                workload.workspaces[w].name, workload.workspaces[w].loads[l].name
            ),
            (Source::Workspace(w), None) => format!("{payload} / {}", workload.workspaces[w].name),
        }
    };
    println!(
        "{:<4} {:>12} {:>12} {:>12} {:>12} {:>12}  worst case",
        "act", "peak |tau|", "RMS (traj)", "peak |qd|", "peak power", "margin"
    );
    let mut worst: Option<(f64, usize, usize)> = None;
    for (i, leg) in robot.legs.iter().enumerate() {
        let a = leg.kind.actuator();
        let mut peak: Option<(f64, usize)> = None;
        let (mut rms, mut qd, mut power) = (f64::NAN, f64::NAN, f64::NAN);
        for (c, env) in summary.envelopes.iter().enumerate() {
            if env.ok() == 0 {
                continue;
            }
            let e = &env.actuators[i];
            if peak.is_none_or(|(p, _)| e.peak_abs_tau > p) {
                peak = Some((e.peak_abs_tau, c));
            }
            // An RMS over time means something for a trajectory, not over grid poses.
            if matches!(summary.plan.cases[c].source, Source::Trajectory(_)) {
                rms = rms.max(env.rms(i));
            }
            qd = qd.max(e.peak_abs_qd);
            power = power.max(e.peak_power);
        }
        let Some((p, c)) = peak else {
            println!("{:<4} no sample computed", i + 1);
            continue;
        };
        if worst.is_none_or(|(w, _, _)| p > w) {
            worst = Some((p, i, c));
        }
        let margin = leg
            .force_limit
            .map_or("-".to_string(), |f| format!("{:.4}", f - p));
        let rms = if rms.is_nan() {
            "-".to_string()
        } else {
            format!("{rms:.4}")
        };
        println!(
            "{:<4} {:>10.4} {:<1} {:>10} {:<1} {:>9.4} {:<2} {:>10.4} W {:>12}  {}",
            i + 1,
            p,
            a.effort_unit(),
            rms,
            a.effort_unit(),
            qd,
            a.speed_unit(),
            power,
            margin,
            case_name(c)
        );
    }
    if let Some((p, i, c)) = worst {
        let e = &summary.envelopes[c].actuators[i];
        let when = if e.peak_place.t.is_nan() {
            format!("pose {:?}", e.peak_place.pose)
        } else {
            format!("t = {} s", e.peak_place.t)
        };
        println!(
            "worst: actuator {} needs {:.4} {} in `{}` at {}",
            i + 1,
            p,
            robot.legs[i].kind.actuator().effort_unit(),
            case_name(c),
            when
        );
    }
    let failed: u64 = summary.envelopes.iter().map(|e| e.samples() - e.ok()).sum();
    if failed > 0 {
        println!("{failed} samples not computed (their reasons are counted in envelopes.parquet)");
    }
}
