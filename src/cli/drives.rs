//! Drive selection after `pardyn run`: one part number for every
//! actuator (the default) or one each, on the terminal and in
//! `drives.parquet`.

use std::path::{Path, PathBuf};

use anyhow::Context;

use pardyn::drives::{select_all, Catalogue, Choice, DriveChoice};
use pardyn::exec::RunSummary;
use pardyn::io;
use pardyn::output;
use pardyn::sizing::requirements;
use pardyn::workload::{DriveSelection, Workload};

/// The catalogue and margin to use: the command line's over the workload's.
pub fn selection(workload: &Workload, args: &DriveArgs) -> anyhow::Result<Option<DriveSelection>> {
    let from_workload = workload.drives.clone();
    let catalogue = match &args.drives {
        Some(path) => Some(Catalogue::from_file(path)?),
        None => from_workload.as_ref().map(|d| d.catalogue.clone()),
    };
    let Some(catalogue) = catalogue else {
        if args.drive_margin.is_some() || args.drive_choice.is_some() {
            anyhow::bail!(
                "--drive-margin and --drive-choice need a catalogue: --drives FILE.csv or \
                 [drives] in the workload"
            );
        }
        return Ok(None);
    };
    let margin = args
        .drive_margin
        .or(from_workload.as_ref().map(|d| d.margin))
        .unwrap_or(0.0);
    let choice = args
        .drive_choice
        .map(DriveChoice::from)
        .or(from_workload.map(|d| d.choice))
        .unwrap_or_default();
    Ok(Some(DriveSelection {
        catalogue,
        margin,
        choice,
    }))
}

/// Drive selection on the command line (`pardyn run`, `pardyn merge`).
#[derive(clap::Args, Debug)]
pub struct DriveArgs {
    /// Drive catalogue (CSV, see docs/workload-format.md): choose the
    /// lightest drive that covers the envelopes, into drives.parquet
    /// (overrides the workload's [drives] catalogue; give `pardyn merge`
    /// the one the shards were run with).
    #[arg(long, value_name = "CATALOGUE.csv")]
    pub drives: Option<PathBuf>,
    /// Margin above every requirement for drive selection, as a fraction
    /// (0.2: 20 %) [default: the workload's, else 0].
    #[arg(long, value_name = "FRACTION", value_parser = parse_margin)]
    pub drive_margin: Option<f64>,
    /// `common`: one part number for every actuator (of a drive kind), the
    /// lightest covering them all; `per-actuator`: each its own lightest
    /// [default: the workload's [drives] choice, else common].
    #[arg(long, value_enum)]
    pub drive_choice: Option<ChoiceArg>,
}

/// `--drive-choice`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum ChoiceArg {
    /// One part number for all.
    Common,
    /// Each actuator its own.
    PerActuator,
}

impl From<ChoiceArg> for DriveChoice {
    fn from(c: ChoiceArg) -> Self {
        match c {
            ChoiceArg::Common => DriveChoice::Common,
            ChoiceArg::PerActuator => DriveChoice::PerActuator,
        }
    }
}

/// Chooses the drives, prints them (unless `quiet`) and writes
/// `drives.parquet` into `out_dir`; returns its path.
pub fn choose(
    workload: &Workload,
    summary: &RunSummary,
    drives: &DriveSelection,
    out_dir: &Path,
    quiet: bool,
) -> anyhow::Result<PathBuf> {
    let robot = &workload.robot;
    let needs = requirements(&summary.plan, &summary.envelopes, robot.legs.len());
    // Slots beyond the robot's actuators have no requirement, so whichever
    // group they join takes no part in its choice.
    let groups =
        std::array::from_fn(|i| robot.legs.get(i).map_or(0, |l| l.kind.actuator() as usize));
    let choices = select_all(
        &drives.catalogue,
        &needs,
        drives.margin,
        drives.choice,
        &groups,
    );
    if !quiet {
        println!(
            "drives from {} (margin {} %, {}):",
            drives.catalogue.path.display(),
            drives.margin * 100.0,
            match drives.choice {
                DriveChoice::Common => "one part number for every actuator",
                DriveChoice::PerActuator => "each actuator its own",
            }
        );
        println!(
            "{:<4} {:<24} {:<17} {:>6}",
            "act", "drive", "binding", "use"
        );
        for (i, c) in choices.iter().enumerate().take(robot.legs.len()) {
            match c {
                Choice::Fits {
                    drive,
                    binding,
                    utilisation,
                } => println!(
                    "{:<4} {:<24} {:<17} {:>5.1} %",
                    i + 1,
                    drives.catalogue.drives[*drive].name,
                    binding.as_str(),
                    utilisation * 100.0
                ),
                Choice::NoFit(why) => println!("{:<4} {why}", i + 1),
            }
        }
    }
    let table = output::drives_table(
        &workload.robot,
        &drives.catalogue,
        drives.margin,
        &needs,
        &choices,
    )?;
    let provenance = output::drives_provenance(
        output::run_provenance(workload),
        &drives.catalogue,
        drives.margin,
        drives.choice,
    );
    let path = out_dir.join("drives.parquet");
    io::write_batch(&path, &table, &provenance)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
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
