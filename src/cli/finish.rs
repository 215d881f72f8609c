//! The finishing step of every run, plain, resumable or merged from
//! shards: from the reduced envelopes (and the tables already written) to
//! the plots, the sizing table, the drive choice and the simulations, so
//! that each way of running writes the same files.

use std::path::{Path, PathBuf};

use pardyn::exec::RunSummary;
use pardyn::plan::Source;
use pardyn::workload::{DriveSelection, Workload};

/// What the finishing step does besides the sizing table.
pub(crate) struct Finish<'a> {
    /// Choose drives into `drives.parquet`.
    pub drives: Option<&'a DriveSelection>,
    /// Draw the plots.
    pub plots: bool,
    /// Run the workload's simulations.
    pub simulations: bool,
    /// Print nothing but errors.
    pub quiet: bool,
}

/// Finishes a run whose tables `summary` lists, in `out_dir`.
pub(crate) fn finish(
    workload: &Workload,
    summary: &RunSummary,
    out_dir: &Path,
    what: &Finish<'_>,
    pool: &rayon::ThreadPool,
) -> anyhow::Result<()> {
    let plots = if what.plots {
        sizing_plots(workload, out_dir, summary)?
    } else {
        Vec::new()
    };
    if !what.quiet {
        print_sizing_table(workload, summary);
    }
    let mut files = summary.files.clone();
    files.extend(plots);
    if let Some(drives) = what.drives {
        files.push(super::drives::choose(
            workload, summary, drives, out_dir, what.quiet,
        )?);
    }
    if !what.quiet {
        for f in &files {
            eprintln!("wrote {}", f.display());
        }
    }
    if what.simulations && !workload.simulations.is_empty() {
        let all: Vec<_> = workload.simulations.iter().collect();
        pool.install(|| {
            super::simulate::run_simulations(workload, &all, out_dir, "run", what.plots, what.quiet)
        })?;
    }
    Ok(())
}

/// The envelope bar chart and, when workspace.parquet (capacity.parquet)
/// was written, a heatmap slice per sweep and load case (and capacity).
fn sizing_plots(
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

/// Per actuator, over every case: the peak effort and where, the largest
/// RMS, peak speed and power, and the smallest force margin.
fn print_sizing_table(workload: &Workload, summary: &RunSummary) {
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
