//! A plain run, end to end: the workload's plan through the engine
//! ([`crate::exec`]) into the per-sample tables ([`TableSink`]), then
//! `envelopes.parquet` from the reduced stripes. Sharded and resumable
//! runs take the same path segment by segment ([`crate::scale`]); both end
//! in the same finishing step (plots, drives, simulations) at the command.

use crate::exec::capacity::has_capacity_loads;
use crate::exec::stripes::CaseTotals;
use crate::exec::{
    create_out_dir, run_ranges, Progress, RunError, RunOptions, RunSummary, SampleRange,
};
use crate::io::TableWriter;
use crate::output::{self, TableRows, TableSink, Tables};
use crate::plan::Plan;
use crate::workload::Workload;

/// The per-sample tables `options` asks of `workload`.
pub fn tables(workload: &Workload, options: &RunOptions) -> Tables {
    Tables {
        samples: options.samples,
        workspace: options.workspace && !workload.workspaces.is_empty(),
        capacity: options.workspace && has_capacity_loads(workload),
    }
}

/// Runs a workload: computes every chunk of its plan, reduces the
/// envelopes, and writes `samples.parquet` (if asked), `workspace.parquet`
/// (if it has sweeps), `capacity.parquet` (if they have capacity loads)
/// and `envelopes.parquet` into `options.out_dir`, each under a temporary
/// name until complete. Call inside the rayon pool that should do the work.
pub fn run_workload(
    workload: &Workload,
    options: &RunOptions,
    progress: Progress<'_>,
) -> Result<RunSummary, RunError> {
    let plan = Plan::new(workload);
    let dir = &options.out_dir;
    create_out_dir(dir)?;
    let provenance = output::run_provenance(workload);
    let wanted = tables(workload, options);
    let mut sink = TableSink::open(workload, wanted, |name, schema| {
        TableWriter::create(&dir.join(format!("{name}.parquet")), schema, &provenance)
    })?;
    let ranges = SampleRange::whole_plan(&plan);
    let mut totals = CaseTotals::new(&plan);
    run_ranges(
        workload,
        &plan,
        options,
        &ranges,
        &TableRows::new(workload, &plan, wanted),
        &mut sink,
        &mut |stripe| totals.add(&plan, &stripe),
        progress,
    )?;
    let mut files = sink.finish()?;
    let envelopes = totals.envelopes;
    let envelopes_path = dir.join("envelopes.parquet");
    let table = output::envelope_table(workload, &plan, &envelopes)?;
    crate::io::write_batch(&envelopes_path, &table, &provenance)?;
    files.push(envelopes_path);
    Ok(RunSummary {
        plan,
        envelopes,
        files,
    })
}
