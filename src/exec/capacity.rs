//! Capacity of many states: the rows of a state table through
//! [`CapacityModel::evaluate`] in chunks across rayon's threads, gathered in
//! row order (`pardyn capacity`), and the grid poses of a sweep under its
//! `capacity` load cases (`pardyn run`, `capacity.parquet`).

use rayon::prelude::*;

use crate::dynamics::capacity::{CapacityModel, CapacitySample};
use crate::dynamics::Workspace;
use crate::exec::{load_state, Progress, StateColumns};
use crate::plan::{Chunk, Plan, Source};
use crate::state::State;
use crate::workload::{LoadCase, LoadKind, Workload, WorkspaceSweep};

/// The capacities of every state of `states`, in order.
pub fn capacity_of_states(
    model: &CapacityModel,
    states: StateColumns<'_>,
    chunk: usize,
    progress: Progress<'_>,
) -> Vec<CapacitySample> {
    let chunk = chunk.max(1);
    let parts: Vec<Vec<CapacitySample>> = (0..states.len().div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let rows = c * chunk..((c + 1) * chunk).min(states.len());
            let mut ws = Workspace::default();
            let part = rows
                .clone()
                .map(|row| model.evaluate(&mut ws, &states.state(row)))
                .collect();
            progress(rows.len() as u64);
            part
        })
        .collect();
    parts.into_iter().flatten().collect()
}

/// The capacities of one chunk of a workspace job: per grid pose and per
/// `capacity` load case of its sweep (in the sweep's order), pose-major.
/// `models` holds one [`CapacityModel`] per payload variant.
pub fn sweep_capacity(
    workload: &Workload,
    plan: &Plan,
    chunk: Chunk,
    models: &[CapacityModel],
    ws: &mut Workspace,
) -> Vec<CapacitySample> {
    let job = &plan.jobs[chunk.job];
    let Source::Workspace(w) = job.source else {
        return Vec::new();
    };
    let sweep = &workload.workspaces[w];
    let model = &models[job.payload];
    let loads: Vec<&LoadKind> = capacity_loads(sweep).map(|(_, l)| &l.kind).collect();
    let mut out = Vec::with_capacity(chunk.len * loads.len());
    let mut cursor = sweep.cursor(chunk.start);
    for _ in 0..chunk.len {
        let pose = State::from_array(&cursor.state_columns());
        cursor.advance();
        for kind in &loads {
            out.push(model.evaluate(ws, &load_state(&pose, kind)));
        }
    }
    out
}

/// The `capacity` load cases of a sweep, with their indices.
pub fn capacity_loads(sweep: &WorkspaceSweep) -> impl Iterator<Item = (usize, &LoadCase)> {
    sweep
        .loads
        .iter()
        .enumerate()
        .filter(|(_, l)| matches!(l.kind, LoadKind::Capacity { .. }))
}

/// True if any sweep of the workload has a `capacity` load case.
pub fn has_capacity_loads(workload: &Workload) -> bool {
    workload
        .workspaces
        .iter()
        .any(|w| capacity_loads(w).next().is_some())
}
