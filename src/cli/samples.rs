//! `pardyn inverse` and `pardyn direct`: one state file in, one result
//! table out, row for row.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;

use pardyn::exec::{self, status_counts, StateColumns};
use pardyn::io::{self, NumericLayout, Provenance};
use pardyn::output::{self, per_leg};
use pardyn::state::Status;

use super::{load_robot, progress_bar, thread_pool, RunOptions, EXIT_SOME_SAMPLES_FAILED};

/// Arguments of `pardyn inverse`.
#[derive(clap::Args, Debug)]
pub struct InverseArgs {
    /// Robot file (TOML).
    #[arg(long, short)]
    robot: PathBuf,
    /// State file (.csv or .parquet, any Parquet codec; or a folder of Parquet
    /// part files, read in natural order) with columns x y z roll pitch yaw
    /// vx vy vz wx wy wz ax ay az dwx dwy dwz (any order; other columns are
    /// copied).
    #[arg(long, short)]
    states: PathBuf,
    /// Output file (.csv or .parquet): the input's columns, then q_i, qd_i,
    /// tau_i and status.
    #[arg(long, short)]
    out: PathBuf,
    #[command(flatten)]
    run: RunOptions,
}

/// Arguments of `pardyn direct`.
#[derive(clap::Args, Debug)]
pub struct DirectArgs {
    /// Robot file (TOML).
    #[arg(long, short)]
    robot: PathBuf,
    /// State file (.csv or .parquet, or a folder of Parquet part files) with
    /// pose and twist columns x y z roll pitch yaw vx vy vz wx wy wz
    /// (acceleration columns, if any, are replaced).
    #[arg(long, short)]
    states: PathBuf,
    /// Effort file (.csv or .parquet) with columns tau_1 .. tau_6, row-aligned
    /// with the states (it may be the output of `pardyn inverse`; empty
    /// efforts give the row status non_finite).
    #[arg(long, short)]
    tau: PathBuf,
    /// Output file (.csv or .parquet): the states' columns, then ax ay az dwx
    /// dwy dwz and status.
    #[arg(long, short)]
    out: PathBuf,
    #[command(flatten)]
    run: RunOptions,
}

/// Provenance of a sample command.
fn provenance(loaded: &super::LoadedRobot, command: &str, inputs: &[(&str, &Path)]) -> Provenance {
    let mut p = output::robot_provenance(
        &loaded.robot,
        &loaded.path.display().to_string(),
        &loaded.text,
    );
    p.push("pardyn.command", command);
    for (key, path) in inputs {
        p.push(format!("pardyn.{key}"), path.display().to_string());
    }
    p
}

/// Prints what became of the samples; the exit code says whether all were
/// computed.
fn report(out: &Path, status: &[Status], quiet: bool) -> ExitCode {
    let counts = status_counts(status);
    let failed = status.len() as u64 - counts[Status::Ok as usize];
    if !quiet {
        eprintln!(
            "wrote {} rows to {}: {} ok",
            status.len(),
            out.display(),
            counts[Status::Ok as usize]
        );
        for (s, n) in Status::ALL.iter().zip(counts).skip(1) {
            if n > 0 {
                eprintln!("  {n} {s}");
            }
        }
    }
    if failed > 0 {
        ExitCode::from(EXIT_SOME_SAMPLES_FAILED)
    } else {
        ExitCode::SUCCESS
    }
}

/// `pardyn inverse`.
pub fn inverse(args: InverseArgs) -> anyhow::Result<ExitCode> {
    let loaded = load_robot(&args.robot)?;
    let table = io::read_states(&args.states)?;
    let states = StateColumns::new(table.columns.each_ref().map(Vec::as_slice))
        .context("state columns of unequal length")?;
    let pool = thread_pool(args.run.threads)?;
    let bar = progress_bar(states.len() as u64, args.run.quiet);
    let results = pool.install(|| {
        exec::inverse_columns(&loaded.robot, states, args.run.chunk as usize, &|n| {
            bar.inc(n)
        })
    });
    bar.finish_and_clear();
    let batch = output::inverse_table(&loaded.robot, &table.passthrough, &results)
        .with_context(|| format!("{}", args.states.display()))?;
    let prov = provenance(&loaded, "inverse", &[("states_file", &args.states)]);
    io::write_batch(&args.out, &batch, &prov)?;
    Ok(report(&args.out, &results.status, args.run.quiet))
}

/// `pardyn direct`.
pub fn direct(args: DirectArgs) -> anyhow::Result<ExitCode> {
    let loaded = load_robot(&args.robot)?;
    let table = io::read_states_with(&args.states, &NumericLayout::motion_states())?;
    let names = per_leg("tau");
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let units: Vec<&str> = loaded
        .robot
        .legs
        .iter()
        .map(|l| l.kind.actuator().effort_unit())
        .collect();
    let efforts = io::read_numeric(
        &args.tau,
        &NumericLayout::new(&names, &units, names.len(), "an effort file").missing_as_nan(),
    )?;
    if efforts.rows != table.rows {
        anyhow::bail!(
            "{} has {} rows but {} has {}: the effort file must be row-aligned with the states",
            args.tau.display(),
            efforts.rows,
            args.states.display(),
            table.rows
        );
    }
    let states = StateColumns::new(table.columns.each_ref().map(Vec::as_slice))
        .context("state columns of unequal length")?;
    let tau: [&[f64]; 6] = std::array::from_fn(|i| efforts.columns[i].as_slice());
    let pool = thread_pool(args.run.threads)?;
    let bar = progress_bar(states.len() as u64, args.run.quiet);
    let results = pool.install(|| {
        exec::direct_columns(&loaded.robot, states, tau, args.run.chunk as usize, &|n| {
            bar.inc(n)
        })
    });
    bar.finish_and_clear();
    let batch = output::direct_table(&table.passthrough, &results)
        .with_context(|| format!("{}", args.states.display()))?;
    let prov = provenance(
        &loaded,
        "direct",
        &[("states_file", &args.states), ("tau_file", &args.tau)],
    );
    io::write_batch(&args.out, &batch, &prov)?;
    Ok(report(&args.out, &results.status, args.run.quiet))
}
