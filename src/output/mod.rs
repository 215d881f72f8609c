//! Result tables as Arrow record batches, every column with its unit in
//! field metadata: per-sample tables of `pardyn inverse` and `direct`
//! (`tables`), and the outputs of a workload run (`run`): envelopes,
//! workspace maps and per-sample rows.

mod capacity;
mod designs;
mod drives;
mod run;
mod simulation;
mod sink;
mod stripes;
mod tables;

pub use capacity::{capacity_columns, capacity_map_batch, capacity_map_schema, capacity_table};
pub use designs::{design_provenance, designs_batch, designs_schema, rank_designs, typed_column};
pub use drives::{drives_provenance, drives_table};
pub use run::{envelope_table, run_provenance, samples_batch, samples_schema, WorkspaceColumns};
pub use simulation::{simulation_batch, simulation_provenance, simulation_schema};
pub use sink::{TableRows, TableRowsOf, TableSink, Tables};
pub use stripes::{read_stripe_rows, stripe_batch, stripe_schema, StripeRow};
pub use tables::{
    direct_table, inverse_table, nullable_column, per_leg, robot_provenance, status_column,
    OutputError,
};
