//! `pardyn inverse` and `pardyn direct`: one state file in, one result
//! table out, row for row.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;

use arrow::record_batch::RecordBatch;
use pardyn::exec::{self, StateColumns};

use pardyn::io::{self, NumericLayout, Provenance};
use pardyn::output::{self, per_leg};
use pardyn::state::Status;

use super::{
    load_robot, progress_bar, progress_spinner, thread_pool, OutputOptions, RunOptions,
    EXIT_SOME_SAMPLES_FAILED,
};

/// Arguments of `pardyn inverse`.
#[derive(clap::Args, Debug)]
pub struct InverseArgs {
    /// Robot file (TOML).
    #[arg(long, short)]
    robot: PathBuf,
    /// State file (.csv or .parquet, any Parquet codec; or a folder of Parquet
    /// part files, read in natural order) with columns x y z roll pitch yaw
    /// vx vy vz wx wy wz ax ay az dwx dwy dwz (any order; other columns are
    /// copied; a row with an empty cell or a null there gets the status
    /// missing_input). Read in pieces: memory stays bounded.
    #[arg(long, short)]
    states: PathBuf,
    /// Output file (.csv or .parquet): the input's columns, then q_i, qd_i,
    /// tau_i and status.
    #[arg(long, short)]
    out: PathBuf,
    #[command(flatten)]
    run: RunOptions,
    #[command(flatten)]
    output: OutputOptions,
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
    /// Effort file (.csv or .parquet) with columns tau_1 .. tau_n (one per actuator), row-aligned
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
    #[command(flatten)]
    output: OutputOptions,
}

/// Provenance of a sample command.
pub(crate) fn provenance(
    loaded: &super::LoadedRobot,
    command: &str,
    inputs: &[(&str, &Path)],
) -> Provenance {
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

/// What became of a command's rows: per status in `Status::ALL` order,
/// then the rows with a missing input value (`missing_input`).
pub(crate) type RowCounts = Vec<u64>;

/// The label of [`RowCounts`]' last entry.
const MISSING_INPUT: &str = "missing_input";

/// Prints what became of the rows; the exit code says whether all were
/// computed.
pub(crate) fn report(out: &Path, counts: &RowCounts, quiet: bool) -> ExitCode {
    let rows: u64 = counts.iter().sum();
    let failed = rows - counts[Status::Ok as usize];
    if !quiet {
        eprintln!(
            "wrote {} rows to {}: {} ok",
            rows,
            out.display(),
            counts[Status::Ok as usize]
        );
        let names = Status::ALL
            .iter()
            .map(|s| s.as_str())
            .chain([MISSING_INPUT]);
        for (s, n) in names.zip(counts).skip(1) {
            if *n > 0 {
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

/// What a piece of input became: its output batch, the statuses of its
/// rows, and which rows had a missing state value.
type Computed = (RecordBatch, Vec<Status>, Vec<bool>);

/// What the computing thread hands the writing thread.
enum ToWrite {
    /// The next rows of the output.
    Rows(RecordBatch),
    /// Every row was computed: finish the file and move it into place.
    /// Without this message the writer is dropped, leaving nothing.
    Finish,
}

/// Where a streamed command's rows go: one file, or a folder of parts.
enum OutputWriter {
    File(io::TableWriter),
    Parts(io::PartWriter),
}

impl OutputWriter {
    fn create(
        out: &Path,
        schema: arrow::datatypes::SchemaRef,
        provenance: &Provenance,
        options: &io::TableOptions,
        part_rows: Option<usize>,
    ) -> Result<Self, io::IoError> {
        Ok(match part_rows {
            None => Self::File(io::TableWriter::create_with(
                out, schema, provenance, options,
            )?),
            Some(rows) => Self::Parts(io::PartWriter::create(
                out, schema, provenance, options, rows,
            )?),
        })
    }

    fn write(&mut self, batch: &RecordBatch) -> Result<(), io::IoError> {
        match self {
            Self::File(writer) => writer.write(batch),
            Self::Parts(writer) => writer.write(batch),
        }
    }

    fn finish(self) -> Result<(), io::IoError> {
        match self {
            Self::File(writer) => writer.finish(),
            Self::Parts(writer) => writer.finish(),
        }
    }
}

/// Writes `pieces` of input (`total` rows, where known) through `compute`
/// into `out`, piece by piece: memory is bounded by a few pieces whatever
/// the input's size, rows stay in input order, and nothing is under `out`
/// until every piece is written. Reading, computing and writing overlap:
/// a reading thread has the next piece decoded (its columns in parallel,
/// on `pool`) while this one computes (on `pool`), and the previous piece
/// is encoded by a writing thread (its column chunks on `pool` too), each
/// hand-over a channel of one piece.
/// Errors of `compute` name `input`. Returns what became of the rows.
#[allow(clippy::too_many_arguments)]
fn stream<P: Send>(
    pieces: impl Iterator<Item = Result<P, io::IoError>> + Send,
    total: Option<u64>,
    input: &Path,
    out: &Path,
    provenance: &Provenance,
    output: &OutputOptions,
    quiet: bool,
    pool: &rayon::ThreadPool,
    mut compute: impl FnMut(P, exec::Progress<'_>) -> anyhow::Result<Computed>,
) -> anyhow::Result<RowCounts> {
    let bar = match total {
        Some(total) => progress_bar(total, quiet),
        None => progress_spinner(quiet),
    };
    let table_options = output.table_options();
    let part_rows = output.part_rows()?;
    if part_rows.is_some() && io::is_csv(out) {
        anyhow::bail!(
            "{}: --part-rows writes a folder of Parquet parts; give --out a folder name, not a .csv file",
            out.display()
        );
    }
    let mut counts = vec![0; Status::ALL.len() + 1];
    std::thread::scope(|scope| {
        let (to_compute, read) = std::sync::mpsc::sync_channel(1);
        scope.spawn(move || {
            let mut pieces = pieces;
            // On the pool, where a Parquet piece's columns decode in
            // parallel, and where `--threads` counts the reading too.
            while let Some(piece) = pool.install(|| pieces.next()) {
                // The computing side stopped (an error): stop reading.
                if to_compute.send(piece).is_err() {
                    return;
                }
            }
        });
        let (to_write, computed) = std::sync::mpsc::sync_channel::<ToWrite>(1);
        let writing = scope.spawn(move || -> anyhow::Result<()> {
            let mut writer: Option<OutputWriter> = None;
            for message in computed {
                let batch = match message {
                    ToWrite::Rows(batch) => batch,
                    ToWrite::Finish => {
                        // The last row group is encoded here, on the pool too.
                        if let Some(writer) = writer.take() {
                            pool.install(|| writer.finish())?;
                        }
                        break;
                    }
                };
                let writer = match &mut writer {
                    Some(w) => w,
                    None => writer.insert(OutputWriter::create(
                        out,
                        batch.schema(),
                        provenance,
                        &table_options,
                        part_rows,
                    )?),
                };
                pool.install(|| writer.write(&batch))?;
            }
            Ok(())
        });
        // `Ok(false)`: the writing thread stopped early, its error says why.
        let computing = (|| -> anyhow::Result<bool> {
            for piece in read {
                let (batch, status, missing) = compute(piece?, &|n| bar.inc(n))
                    .with_context(|| format!("{}", input.display()))?;
                let batch = mark_missing(batch, &missing, &status, &mut counts)?;
                if to_write.send(ToWrite::Rows(output.select(batch)?)).is_err() {
                    return Ok(false);
                }
            }
            Ok(to_write.send(ToWrite::Finish).is_ok())
        })();
        drop(to_write);
        let written = writing
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        bar.finish_and_clear();
        computing?;
        written
    })?;
    Ok(counts)
}

/// [`stream`] for a state file ([`io::PIECE_ROWS`] rows a piece):
/// `compute` turns a piece and its state columns into its output batch and
/// statuses.
pub(crate) fn stream_states(
    states_path: &Path,
    out: &Path,
    provenance: &Provenance,
    output: &OutputOptions,
    quiet: bool,
    pool: &rayon::ThreadPool,
    mut compute: impl FnMut(
        &io::StateTable,
        StateColumns<'_>,
        exec::Progress<'_>,
    ) -> anyhow::Result<(RecordBatch, Vec<Status>)>,
) -> anyhow::Result<RowCounts> {
    let layout = NumericLayout::states().missing_as_nan();
    let pieces = io::read_numeric_pieces(states_path, &layout, io::PIECE_ROWS)?;
    let total = pieces.total_rows();
    stream(
        pieces,
        total,
        states_path,
        out,
        provenance,
        output,
        quiet,
        pool,
        |piece, progress| {
            let piece = io::StateTable::from(piece);
            let states = StateColumns::new(piece.columns.each_ref().map(Vec::as_slice))
                .context("state columns of unequal length")?;
            let (batch, status) = compute(&piece, states, progress)?;
            Ok((batch, status, piece.missing))
        },
    )
}

/// Counts the rows of `status` into `counts`, and gives the rows of
/// `missing` (an empty cell or a null in a state column: the engine,
/// given NaN there, computed nothing) the status `missing_input` in the
/// batch's `status` column and in the counts.
fn mark_missing(
    batch: RecordBatch,
    missing: &[bool],
    status: &[Status],
    counts: &mut RowCounts,
) -> anyhow::Result<RecordBatch> {
    let is_missing = |r: usize| missing.get(r).copied().unwrap_or(false);
    for (r, s) in status.iter().enumerate() {
        let k = if is_missing(r) {
            Status::ALL.len()
        } else {
            *s as usize
        };
        counts[k] += 1;
    }
    if !missing.contains(&true) {
        return Ok(batch);
    }
    let schema = batch.schema();
    let k = schema.index_of("status")?;
    let names: arrow::array::StringArray = status
        .iter()
        .enumerate()
        .map(|(r, s)| {
            Some(if is_missing(r) {
                MISSING_INPUT
            } else {
                s.as_str()
            })
        })
        .collect();
    let mut columns = batch.columns().to_vec();
    columns[k] = std::sync::Arc::new(names);
    Ok(RecordBatch::try_new(schema, columns)?)
}

/// `pardyn inverse`.
pub fn inverse(args: InverseArgs) -> anyhow::Result<ExitCode> {
    let loaded = load_robot(&args.robot)?;
    let pool = thread_pool(args.run.threads)?;
    let prov = provenance(&loaded, "inverse", &[("states_file", &args.states)]);
    let counts = stream_states(
        &args.states,
        &args.out,
        &prov,
        &args.output,
        args.run.quiet,
        &pool,
        |table, states, progress| {
            // The output's columns on the pool too: with `--threads 1`, one thread.
            let (results, batch) = pool.install(|| {
                let results =
                    exec::inverse_columns(&loaded.robot, states, args.run.chunk as usize, progress);
                let batch = output::inverse_table(&loaded.robot, &table.passthrough, &results);
                (results, batch)
            });
            Ok((batch?, results.status))
        },
    )?;
    Ok(report(&args.out, &counts, args.run.quiet))
}

/// `pardyn direct`.
pub fn direct(args: DirectArgs) -> anyhow::Result<ExitCode> {
    let loaded = load_robot(&args.robot)?;
    let actuators = loaded.robot.legs.len();
    let names = per_leg("tau");
    let names: Vec<&str> = names[..actuators].iter().map(String::as_str).collect();
    let units: Vec<&str> = loaded
        .robot
        .legs
        .iter()
        .map(|l| l.kind.actuator().effort_unit())
        .collect();
    let effort_layout =
        NumericLayout::new(&names, &units, names.len(), "an effort file").missing_as_nan();
    let pieces = io::read_aligned_pieces(
        (
            &args.states,
            &NumericLayout::motion_states().missing_as_nan(),
        ),
        (&args.tau, &effort_layout),
        io::PIECE_ROWS,
    )?;
    let pool = thread_pool(args.run.threads)?;
    let prov = provenance(
        &loaded,
        "direct",
        &[("states_file", &args.states), ("tau_file", &args.tau)],
    );
    let total = pieces.total_rows();
    let counts = stream(
        pieces,
        total,
        &args.states,
        &args.out,
        &prov,
        &args.output,
        args.run.quiet,
        &pool,
        |(table, efforts), progress| {
            let table = io::StateTable::from(table);
            let states = StateColumns::new(table.columns.each_ref().map(Vec::as_slice))
                .context("state columns of unequal length")?;
            // A robot with fewer than six actuators has no efforts beyond them.
            let none = vec![0.0; states.len()];
            let tau: [&[f64]; 6] = std::array::from_fn(|i| {
                efforts
                    .columns
                    .get(i)
                    .map_or(none.as_slice(), Vec::as_slice)
            });
            let (results, batch) = pool.install(|| {
                let results = exec::direct_columns(
                    &loaded.robot,
                    states,
                    tau,
                    args.run.chunk as usize,
                    progress,
                );
                let batch = output::direct_table(&table.passthrough, &results);
                (results, batch)
            });
            Ok((batch?, results.status, table.missing))
        },
    )?;
    Ok(report(&args.out, &counts, args.run.quiet))
}
