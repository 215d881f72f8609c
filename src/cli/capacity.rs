//! `pardyn capacity`: per state, how much payload and acceleration the
//! drives' force limits allow, in closed form.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use pardyn::dynamics::capacity::CapacityModel;
use pardyn::exec::capacity::capacity_of_states;
use pardyn::exec::{status_counts, StateColumns};
use pardyn::io::{self, Provenance};
use pardyn::math::Real;
use pardyn::output;
use pardyn::state::Status;

use super::{load_robot, progress_bar, thread_pool, RunOptions, EXIT_SOME_SAMPLES_FAILED};

/// Arguments of `pardyn capacity`.
#[derive(clap::Args, Debug)]
pub struct CapacityArgs {
    /// Robot file (TOML). Its legs' `force_limit` are the limits; its
    /// `[payload]` is the shape whose mass the payload capacity scales.
    #[arg(long, short)]
    robot: PathBuf,
    /// State file (.csv or .parquet, or a folder of Parquet part files) with
    /// the 18 state columns (the
    /// acceleration is the direction the acceleration scale follows).
    #[arg(long, short)]
    states: PathBuf,
    /// Output file (.csv or .parquet): the input's columns, then
    /// payload_capacity .. worst_dir_angular_status and status.
    #[arg(long, short)]
    out: PathBuf,
    #[command(flatten)]
    run: RunOptions,
}

/// `pardyn capacity`.
pub fn run(args: CapacityArgs) -> anyhow::Result<ExitCode> {
    let loaded = load_robot(&args.robot)?;
    if loaded.robot.legs.iter().all(|l| l.force_limit.is_none()) {
        anyhow::bail!(
            "{}: `legs[].force_limit`: no leg has one, so no capacity is bounded; \
             give the drives' limits",
            args.robot.display()
        );
    }
    let table = io::read_states(&args.states)?;
    let states = StateColumns::new(table.columns.each_ref().map(Vec::as_slice))
        .context("state columns of unequal length")?;
    let model = CapacityModel::new(&loaded.robot);
    let pool = thread_pool(args.run.threads)?;
    let bar = progress_bar(states.len() as u64, args.run.quiet);
    let samples = pool
        .install(|| capacity_of_states(&model, states, args.run.chunk as usize, &|n| bar.inc(n)));
    bar.finish_and_clear();
    let batch = output::capacity_table(&table.passthrough, &samples)
        .with_context(|| format!("{}", args.states.display()))?;
    let mut prov: Provenance = output::robot_provenance(
        &loaded.robot,
        &loaded.path.display().to_string(),
        &loaded.text,
    );
    prov.push("pardyn.command", "capacity");
    prov.push("pardyn.states_file", args.states.display().to_string());
    io::write_batch(&args.out, &batch, &prov)?;
    let status: Vec<Status> = samples.iter().map(|s| s.status).collect();
    let counts = status_counts(&status);
    if !args.run.quiet {
        eprintln!(
            "wrote {} rows to {}: {} ok",
            status.len(),
            args.out.display(),
            counts[Status::Ok as usize]
        );
        for (s, n) in Status::ALL.iter().zip(counts).skip(1) {
            if n > 0 {
                eprintln!("  {n} {s}");
            }
        }
        let least = |get: fn(&pardyn::dynamics::CapacitySample) -> Option<Real>| {
            samples
                .iter()
                .filter_map(get)
                .fold(None, |m: Option<Real>, x| Some(m.map_or(x, |m| m.min(x))))
        };
        for (what, unit, value) in [
            ("payload capacity", "kg", least(|s| s.payload.value())),
            ("acceleration scale", "", least(|s| s.accel_scale.value())),
            (
                "worst-direction linear acceleration",
                "m/s^2",
                least(|s| s.linear.capacity.value()),
            ),
            (
                "worst-direction angular acceleration",
                "rad/s^2",
                least(|s| s.angular.capacity.value()),
            ),
        ] {
            if let Some(v) = value {
                eprintln!("  smallest {what}: {v:.6} {unit}");
            }
        }
    }
    if counts[Status::Ok as usize] < status.len() as u64 {
        Ok(ExitCode::from(EXIT_SOME_SAMPLES_FAILED))
    } else {
        Ok(ExitCode::SUCCESS)
    }
}
