//! `pardyn simulate`: the `[[simulations]]` of a workload (the direct model
//! integrated under a force program), written to `simulation.parquet` with
//! plots. `pardyn run` calls [`run_simulations`] too.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use rayon::prelude::*;

use pardyn::exec::default_out_dir;
use pardyn::io::TableWriter;
use pardyn::output::{simulation_batch, simulation_provenance, simulation_schema};
use pardyn::simulate::{compared_state, deviation, Outcome, Record, SimulationSpec};
use pardyn::workload::Workload;

use super::{thread_pool, EXIT_SOME_SAMPLES_FAILED};

/// Arguments of `pardyn simulate`.
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Workload file (TOML) with `[[simulations]]` tables.
    workload: PathBuf,
    /// Output folder [default: results/<workload name>/].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Run only the simulation with this name (repeatable).
    #[arg(long)]
    only: Vec<String>,
    /// Write no plots.
    #[arg(long)]
    no_plots: bool,
    /// Worker threads (0: one per core); simulations run side by side.
    #[arg(long, short = 'j', default_value_t = 0)]
    threads: usize,
    /// No summary on stderr.
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// `pardyn simulate`.
pub fn run(args: SimulateArgs) -> anyhow::Result<ExitCode> {
    let workload = Workload::from_file(&args.workload, &pardyn::io::TableFiles)?;
    for name in &args.only {
        if !workload.simulations.iter().any(|s| &s.name == name) {
            anyhow::bail!(
                "{}: no [[simulations]] table is named `{name}`",
                args.workload.display()
            );
        }
    }
    let chosen: Vec<&SimulationSpec> = workload
        .simulations
        .iter()
        .filter(|s| args.only.is_empty() || args.only.contains(&s.name))
        .collect();
    if chosen.is_empty() {
        anyhow::bail!(
            "{}: the workload has no [[simulations]] table (see docs/workload-format.md)",
            args.workload.display()
        );
    }
    let out_dir = args.out.unwrap_or_else(|| default_out_dir(&workload));
    let pool = thread_pool(args.threads)?;
    let all_ok = pool.install(|| {
        run_simulations(
            &workload,
            &chosen,
            &out_dir,
            "simulate",
            !args.no_plots,
            args.quiet,
        )
    })?;
    Ok(if all_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(EXIT_SOME_SAMPLES_FAILED)
    })
}

/// Runs `chosen`, writes `simulation.parquet` (and plots) into `out_dir`
/// and prints a summary; true if every simulation reached its end.
pub(crate) fn run_simulations(
    workload: &Workload,
    chosen: &[&SimulationSpec],
    out_dir: &Path,
    command: &str,
    plots: bool,
    quiet: bool,
) -> anyhow::Result<bool> {
    let records: Vec<Record> = chosen
        .par_iter()
        .map(|s| s.run().with_context(|| format!("simulation `{}`", s.name)))
        .collect::<anyhow::Result<_>>()?;
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("cannot create {}", out_dir.display()))?;
    let path = out_dir.join("simulation.parquet");
    let runs: Vec<(&SimulationSpec, &Record)> = chosen.iter().copied().zip(&records).collect();
    let mut writer = TableWriter::create(
        &path,
        simulation_schema(&workload.robot),
        &simulation_provenance(workload, command, &runs),
    )?;
    for (spec, record) in &runs {
        writer.write(&simulation_batch(&spec.plant, &spec.name, record)?)?;
    }
    writer.finish()?;
    let mut files = vec![path];
    if plots {
        for (spec, record) in &runs {
            files.extend(pardyn::plot::simulation_plots(out_dir, spec, record)?);
        }
    }
    if !quiet {
        print_summary(&runs);
        for f in &files {
            eprintln!("wrote {}", f.display());
        }
    }
    Ok(records.iter().all(|r| r.outcome == Outcome::Ok))
}

/// Per simulation: how it ended, where the platform is, how far it drifted.
fn print_summary(runs: &[(&SimulationSpec, &Record)]) {
    println!(
        "{:<28} {:<22} {:>8} {:>26} {:>12} {:>7}",
        "simulation", "outcome", "t (s)", "final x, y, z (m)", "max drift", "steps"
    );
    for (spec, record) in runs {
        let Some(last) = record.rows.last() else {
            continue;
        };
        let p = last.state.position;
        let drift = record
            .rows
            .iter()
            .map(|r| {
                let d = deviation(&r.state, &compared_state(spec, r.t));
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            })
            .fold(0.0, f64::max);
        println!(
            "{:<28} {:<22} {:>8.4} {:>8.5} {:>8.5} {:>8.5} {:>10.3e} m {:>7}",
            spec.name,
            record.outcome.as_str(),
            last.t,
            p.x,
            p.y,
            p.z,
            drift,
            record.stats.steps
        );
    }
}
