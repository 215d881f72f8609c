//! Command-line interface: clap options turned into library calls, with
//! error context, progress bars and terminal summaries. Nothing here
//! computes dynamics.

mod bench;
mod capacity;
mod check;
mod design;
mod drives;
mod export;
mod finish;
mod merge;
mod run;
mod samples;
mod shard;
mod simulate;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use pardyn::Robot;

/// Exit code of a command that failed (bad input, unwritable output).
pub const EXIT_ERROR: u8 = 1;
/// Exit code of a command that wrote its output but could not compute
/// some samples (their rows say why).
pub const EXIT_SOME_SAMPLES_FAILED: u8 = 3;

const AFTER_HELP: &str = "\
Exit codes: 0 success; 1 error (nothing written); 2 bad command line;
3 output written but some samples were not computed (see their `status`).

File formats, frames and output columns: docs/robot-format.md.
Examples:
  pardyn check workloads/robots/seed.toml
  pardyn inverse --robot workloads/robots/seed.toml --states workloads/states/seed-paper.csv --out results/forces.csv
  pardyn simulate workloads/seed-paper.toml --only error-closed-loop
  pardyn capacity --robot workloads/robots/seed.toml --states workloads/states/seed-paper.csv --out results/capacity.csv
  pardyn run workloads/sizing-industrial.toml --drives workloads/drives/example-catalogue.csv --drive-margin 0.2
  pardyn export-mjcf workloads/robots/seed.toml --out results/seed.xml";

/// Inverse and direct dynamics of parallel robots (Gough-Stewart hexapods,
/// 6-RUS, 6-PUS) in bulk, by Khalil's structural decomposition.
#[derive(Parser, Debug)]
#[command(name = "pardyn", version, about, long_about = None, after_help = AFTER_HELP)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options every batch command shares.
#[derive(clap::Args, Debug)]
struct RunOptions {
    /// Worker threads (0: one per core).
    #[arg(long, short = 'j', default_value_t = 0)]
    threads: usize,
    /// Samples per chunk of work (results do not depend on it).
    #[arg(long, default_value_t = pardyn::exec::DEFAULT_CHUNK as u64, value_parser = clap::value_parser!(u64).range(1..))]
    chunk: u64,
    /// No progress bar and no summary on stderr.
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// How a state-file command writes its table.
#[derive(clap::Args, Debug)]
struct OutputOptions {
    /// Parquet compression: zstd (level 1), zstd:LEVEL (1 to 22), lz4,
    /// snappy or none (CSV output ignores it).
    #[arg(long, default_value = "zstd", value_parser = |s: &str| s.parse::<pardyn::io::Codec>())]
    compression: pardyn::io::Codec,
    /// Rows per Parquet row group.
    #[arg(long, default_value_t = 131_072, value_parser = clap::value_parser!(u64).range(1..))]
    row_group_rows: u64,
    /// Write only these output columns, in this order (comma separated,
    /// e.g. `tau_1,tau_2,status`); every row is still computed.
    #[arg(long, value_delimiter = ',')]
    columns: Option<Vec<String>>,
    /// Write the output as a folder of Parquet parts of at most this many
    /// rows each (`part-000000.parquet`, ...; `--out` names the folder),
    /// which pardyn, pyarrow, polars and DuckDB read as one table. One
    /// Parquet file keeps about half a byte a row of metadata in memory
    /// until its footer is written; parts keep memory bounded whatever the
    /// row count (for outputs beyond about 10^8 rows).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    part_rows: Option<u64>,
}

impl OutputOptions {
    fn table_options(&self) -> pardyn::io::TableOptions {
        pardyn::io::TableOptions {
            codec: self.compression,
            row_group_rows: usize::try_from(self.row_group_rows).unwrap_or(usize::MAX),
        }
    }

    /// `--part-rows`, if given.
    fn part_rows(&self) -> anyhow::Result<Option<usize>> {
        self.part_rows
            .map(|rows| {
                usize::try_from(rows).context("--part-rows: too many rows for this machine")
            })
            .transpose()
    }

    /// `batch` with the columns of `--columns`, in its order; an unknown
    /// name is an error listing the columns there are.
    fn select(
        &self,
        batch: arrow::record_batch::RecordBatch,
    ) -> anyhow::Result<arrow::record_batch::RecordBatch> {
        let Some(names) = &self.columns else {
            return Ok(batch);
        };
        let schema = batch.schema();
        let mut indices = Vec::with_capacity(names.len());
        for name in names {
            let name = name.trim();
            let Ok(k) = schema.index_of(name) else {
                let all: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
                anyhow::bail!(
                    "--columns: the output has no column `{name}`; it has {}",
                    all.join(", ")
                );
            };
            indices.push(k);
        }
        Ok(batch.project(&indices)?)
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Validate a robot file and print a summary, with the static actuator
    /// efforts at a pose.
    Check(check::CheckArgs),
    /// Actuator efforts for every state of a state file (inverse dynamics).
    Inverse(samples::InverseArgs),
    /// Platform accelerations from actuator efforts (direct dynamics).
    Direct(samples::DirectArgs),
    /// Payload and acceleration capacity per state, in closed form, from
    /// the drives' force limits.
    Capacity(capacity::CapacityArgs),
    /// Run a sizing study from a workload file: envelopes, workspace maps, samples.
    Run(run::RunArgs),
    /// Integrate the direct model under the force programs of a workload's
    /// `[[simulations]]`: simulation.parquet and plots.
    Simulate(simulate::SimulateArgs),
    /// A design study: a robot family's variants, each on the workload's
    /// duty, ranked by the drives they need (designs.parquet, Pareto front).
    Design(design::DesignArgs),
    /// Write the robot file of one member of a robot family.
    Family(design::FamilyArgs),
    /// Combine the shards of a run (`pardyn run --shard K/N`) into the
    /// files an unsharded run writes, plots, drives and simulations included.
    Merge(merge::MergeArgs),
    /// Throughput in ns per sample: the scalar engine on one thread, the
    /// batched SIMD kernel on one thread and across threads, a workspace
    /// sweep end to end, and 100 payload variants through the payload sweep.
    Bench(bench::BenchArgs),
    /// Write the robot as a MuJoCo model (MJCF XML): legs as chains of
    /// bodies, loops closed by equality constraints, motors on the
    /// actuated joints.
    ExportMjcf(export::ExportMjcfArgs),
}

/// Parses the command line and runs the command.
pub fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        Command::Check(args) => check::run(args),
        Command::Inverse(args) => samples::inverse(args),
        Command::Direct(args) => samples::direct(args),
        Command::Capacity(args) => capacity::run(args),
        Command::Run(args) => run::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Design(args) => design::run(args),
        Command::Family(args) => design::family(args),
        Command::Merge(args) => merge::run(args),
        Command::Bench(args) => bench::run(args),
        Command::ExportMjcf(args) => export::run(args),
    }
}

/// A robot file, read and validated, with its text for provenance.
pub(crate) struct LoadedRobot {
    pub robot: Robot,
    pub path: PathBuf,
    pub text: String,
}

pub(crate) fn load_robot(path: &Path) -> anyhow::Result<LoadedRobot> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the robot file {}", path.display()))?;
    let robot = Robot::from_toml_str(&text, path)?;
    pardyn::kinematics::validate_degrees_of_freedom(&robot, path)?;
    Ok(LoadedRobot {
        robot,
        path: path.to_path_buf(),
        text,
    })
}

/// A rayon pool of `threads` workers (0: one per core).
pub(crate) fn thread_pool(threads: usize) -> anyhow::Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")
}

/// A progress bar over `total` samples with rate and ETA; hidden when
/// stderr is not a terminal or with `--quiet`.
pub(crate) fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} samples ({rate}, ETA {eta})",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .with_key(
        "rate",
        |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
            let _ = write!(w, "{:.2} M samples/s", state.per_sec() / 1e6);
        },
    );
    bar.set_style(style);
    bar
}

/// A progress counter for work of unknown size (a CSV state file), hidden
/// when quiet or when stderr is not a terminal.
pub(crate) fn progress_spinner(quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {human_pos} samples ({per_sec})",
    )
    .unwrap_or_else(|_| ProgressStyle::default_spinner());
    bar.set_style(style);
    bar
}
