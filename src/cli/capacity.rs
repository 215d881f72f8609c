//! `pardyn capacity`: per state, how much payload and acceleration the
//! drives' force limits allow, in closed form.

use std::path::PathBuf;
use std::process::ExitCode;

use pardyn::dynamics::capacity::CapacityModel;
use pardyn::exec::capacity::capacity_of_states;
use pardyn::math::Real;
use pardyn::output;

use super::samples::{provenance, report, stream_states};
use super::{load_robot, thread_pool, OutputOptions, RunOptions};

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
    #[command(flatten)]
    output: OutputOptions,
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
    let model = CapacityModel::new(&loaded.robot);
    let pool = thread_pool(args.run.threads)?;
    let prov = provenance(&loaded, "capacity", &[("states_file", &args.states)]);
    // The smallest of each capacity over every row, for the summary.
    let mut least: [Option<Real>; 4] = [None; 4];
    let counts = stream_states(
        &args.states,
        &args.out,
        &prov,
        &args.output,
        args.run.quiet,
        &pool,
        |table, states, progress| {
            let samples = pool
                .install(|| capacity_of_states(&model, states, args.run.chunk as usize, progress));
            for s in &samples {
                let values = [
                    s.payload.value(),
                    s.accel_scale.value(),
                    s.linear.capacity.value(),
                    s.angular.capacity.value(),
                ];
                for (m, v) in least.iter_mut().zip(values) {
                    if let Some(v) = v {
                        *m = Some(m.map_or(v, |m| m.min(v)));
                    }
                }
            }
            let batch = output::capacity_table(&table.passthrough, &samples)?;
            Ok((batch, samples.iter().map(|s| s.status).collect()))
        },
    )?;
    let exit = report(&args.out, &counts, args.run.quiet);
    if !args.run.quiet {
        let what = [
            ("payload capacity", "kg"),
            ("acceleration scale", ""),
            ("worst-direction linear acceleration", "m/s^2"),
            ("worst-direction angular acceleration", "rad/s^2"),
        ];
        for ((what, unit), value) in what.iter().zip(least) {
            if let Some(v) = value {
                eprintln!("  smallest {what}: {v:.6} {unit}");
            }
        }
    }
    Ok(exit)
}
