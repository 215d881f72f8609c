//! Drive selection after `pardyn run`: the choice per actuator on the
//! terminal and in `drives.parquet`.

use std::path::{Path, PathBuf};

use anyhow::Context;

use pardyn::drives::{select, Catalogue, Choice};
use pardyn::exec::RunSummary;
use pardyn::io;
use pardyn::output;
use pardyn::sizing::requirements;
use pardyn::workload::{DriveSelection, Workload};

/// The catalogue and margin to use: the command line's over the workload's.
pub fn selection(
    workload: &Workload,
    catalogue: Option<&Path>,
    margin: Option<f64>,
) -> anyhow::Result<Option<DriveSelection>> {
    let from_workload = workload.drives.clone();
    let catalogue = match catalogue {
        Some(path) => Some(Catalogue::from_file(path)?),
        None => from_workload.as_ref().map(|d| d.catalogue.clone()),
    };
    let Some(catalogue) = catalogue else {
        if margin.is_some() {
            anyhow::bail!(
                "--drive-margin needs a catalogue: --drives FILE.csv or [drives] in the workload"
            );
        }
        return Ok(None);
    };
    let margin = margin.or(from_workload.map(|d| d.margin)).unwrap_or(0.0);
    Ok(Some(DriveSelection { catalogue, margin }))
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
    let needs = requirements(&summary.plan, &summary.envelopes);
    let choices: [Choice; 6] =
        std::array::from_fn(|i| select(&drives.catalogue, needs[i].as_ref(), drives.margin));
    if !quiet {
        println!(
            "drives from {} (margin {} %):",
            drives.catalogue.path.display(),
            drives.margin * 100.0
        );
        println!(
            "{:<4} {:<24} {:<17} {:>6}",
            "act", "drive", "binding", "use"
        );
        for (i, c) in choices.iter().enumerate() {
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
    );
    let path = out_dir.join("drives.parquet");
    io::write_batch(&path, &table, &provenance)
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}
