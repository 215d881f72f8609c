//! pardyn: inverse and direct dynamics of parallel robots (Gough-Stewart
//! hexapods and their kin) in bulk, by Khalil's structural decomposition.
//!
//! The model lives in the `pardyn-core` crate, re-exported here module by
//! module ([`model`], [`kinematics`], [`dynamics`], [`kernel`], ...), so
//! `pardyn::model::Robot` and `pardyn_core::model::Robot` are one type.
//! This crate adds what runs it in bulk and writes it down:
//!
//! - [`exec`]: the run engine: a plan's chunks across rayon's threads
//!   through the batched kernel (the scalar engine only where it must),
//!   reduced in blocks and stripes, handed to a sink.
//! - [`pipeline`]: a plain run end to end, engine to Parquet tables.
//! - [`scale`]: scale-out: shards, checkpointed segments and their
//!   manifest, the exact merge.
//! - [`io`]: reading state files (CSV, Parquet) and writing tables
//!   atomically with units and provenance.
//! - [`output`]: the run's tables (envelopes, workspace, samples, capacity,
//!   drives, simulations) as Arrow schemas and batches.
//! - [`plot`]: PNG and SVG figures of those tables.
//! - [`export`]: the robot in other programs' model formats (MuJoCo's MJCF).
//!
//! The command line (`src/main.rs`, `src/cli/`) is a thin layer over these.
//! `ARCHITECTURE.md` at the repository's root maps the whole.

pub use pardyn_core::{
    design, drives, dynamics, envelope, files, kernel, kinematics, lanes, math, model, plan,
    simulate, sizing, state, trajectory, workload,
};

pub mod exec;
pub mod export;
pub mod io;
pub mod output;
pub mod pipeline;
pub mod plot;
pub mod scale;

pub use dynamics::{direct_dynamics, inverse_dynamics, DirectSample, InverseSample};
pub use model::{ModelError, Robot};
pub use state::{State, Status};
