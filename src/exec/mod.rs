//! Execution: samples in chunks across rayon's threads, every command
//! through the same per-sample kernels, so that what is tested is what
//! runs. Chunks are reduced in order, so results do not depend on the
//! number of threads or the chunk size.

pub mod capacity;
pub mod design;
pub mod payload_sweep;
mod run;
pub mod sink;
pub mod stripes;

use rayon::prelude::*;

pub use run::{
    create_out_dir, default_out_dir, load_motion, load_state, run_ranges, ChunkResult, RunError,
    RunOptions, RunSummary, SampleRange, REDUCTION_BLOCK,
};

use crate::dynamics::{inverse_dynamics_with, RobotDynamics, Workspace};
use crate::kernel::{Condition, KernelModel, KernelOutput};
use crate::lanes::Isa;
use crate::math::{Real, LEGS};
use crate::model::Robot;
use crate::state::{State, Status};

/// Samples per chunk unless told otherwise: large enough to amortise
/// scheduling, small enough to balance two threads on short inputs.
pub const DEFAULT_CHUNK: usize = 1024;

/// A progress hook: called with the number of samples just finished.
pub type Progress<'a> = &'a (dyn Fn(u64) + Sync);

/// Samples as structure of arrays: the 18 state columns in
/// `State::COLUMNS` order, all of one length.
#[derive(Clone, Copy, Debug)]
pub struct StateColumns<'a> {
    columns: [&'a [Real]; 18],
    len: usize,
}

impl<'a> StateColumns<'a> {
    /// Borrows 18 columns; `None` if their lengths differ.
    pub fn new(columns: [&'a [Real]; 18]) -> Option<Self> {
        let len = columns[0].len();
        columns
            .iter()
            .all(|c| c.len() == len)
            .then_some(Self { columns, len })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The 18 columns.
    pub fn columns(&self) -> [&'a [Real]; 18] {
        self.columns
    }

    /// Sample `row` gathered into a `State`.
    pub fn state(&self, row: usize) -> State {
        State::from_array(&std::array::from_fn(|k| self.columns[k][row]))
    }
}

/// Inverse-dynamics results as columns, one entry per sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InverseColumns {
    /// Status per sample.
    pub status: Vec<Status>,
    /// `q_i` per leg; NaN where unknown.
    pub q: [Vec<Real>; LEGS],
    /// `qd_i` per leg; NaN unless ok.
    pub qd: [Vec<Real>; LEGS],
    /// `tau_i` per leg; NaN unless ok.
    pub tau: [Vec<Real>; LEGS],
}

impl InverseColumns {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.status.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.status.is_empty()
    }
}

/// Direct-dynamics results as columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DirectColumns {
    /// Status per sample.
    pub status: Vec<Status>,
    /// `ax, ay, az, dwx, dwy, dwz`; NaN unless ok.
    pub acceleration: [Vec<Real>; 6],
}

/// How many samples ended with each status, in `Status::ALL` order.
pub fn status_counts(status: &[Status]) -> [u64; 7] {
    let mut counts = [0u64; 7];
    for s in status {
        counts[*s as usize] += 1;
    }
    counts
}

fn chunks(len: usize, chunk: usize) -> impl IndexedParallelIterator<Item = std::ops::Range<usize>> {
    let chunk = chunk.max(1);
    (0..len.div_ceil(chunk))
        .into_par_iter()
        .map(move |c| c * chunk..((c + 1) * chunk).min(len))
}

/// Per-thread buffers of the batched kernel: a chunk's states gathered
/// as columns, and its results. Reused from chunk to chunk.
#[derive(Clone, Debug, Default)]
pub struct BatchScratch {
    columns: [Vec<Real>; 18],
    /// Bit k: column k holds, in its first `filled_rows[k]` rows, the
    /// value of bits `filled_value[k]` that `fill_column` put there and
    /// nothing wrote over since. A sweep's twist and acceleration columns
    /// hold one value a load, and a chunk of one load then need not write
    /// them again (twelve columns a chunk, a tenth of the samples' input,
    /// written and read back for nothing).
    filled: u32,
    filled_value: [u64; 18],
    filled_rows: [usize; 18],
    /// The results of the last [`BatchScratch::run`].
    pub out: KernelOutput,
}

impl BatchScratch {
    /// Room for `n` states (their values are then set by `set`).
    pub fn resize(&mut self, n: usize) {
        for column in &mut self.columns {
            column.resize(n, 0.0);
        }
        // Rows cut off and grown again are zeros.
        for rows in &mut self.filled_rows {
            *rows = (*rows).min(n);
        }
    }

    /// Sets columns `columns` (of the 18 state columns) of the first
    /// `states.len()` rows from `states`, column by column.
    pub fn set_columns(&mut self, states: &[[Real; 18]], columns: std::ops::Range<usize>) {
        for k in columns {
            self.filled &= !(1 << k);
            for (slot, x) in self.columns[k].iter_mut().zip(states) {
                *slot = x[k];
            }
        }
    }

    /// The 18 state columns, as far as the last `resize`.
    pub fn columns(&self) -> [&[Real]; 18] {
        self.columns.each_ref().map(Vec::as_slice)
    }

    /// Sets state column `k` of every row to `value`.
    pub fn fill_column(&mut self, k: usize, value: Real) {
        let len = self.columns[k].len();
        let bits = value.to_bits();
        if self.filled & (1 << k) != 0 && self.filled_value[k] == bits && self.filled_rows[k] >= len
        {
            return;
        }
        self.columns[k].fill(value);
        self.filled |= 1 << k;
        self.filled_value[k] = bits;
        self.filled_rows[k] = len;
    }

    /// Puts the grid poses `start..start + n` of `sweep` (the first six
    /// state columns) in rows `0..n`.
    pub fn set_poses(&mut self, sweep: &crate::workload::WorkspaceSweep, start: u64, n: usize) {
        self.filled &= !0b11_1111;
        let [x, y, z, roll, pitch, yaw, ..] = &mut self.columns;
        sweep.fill_poses(start, n, [x, y, z, roll, pitch, yaw]);
    }

    /// Puts `state` at `row`.
    pub fn set(&mut self, row: usize, state: &State) {
        self.filled = 0;
        for (column, x) in self.columns.iter_mut().zip(state.to_array()) {
            column[row] = x;
        }
    }

    /// The batched kernel on the gathered states, into `self.out`.
    pub fn run(&mut self, model: &KernelModel, condition: Condition) {
        model.inverse_with(
            kernel_isa(),
            self.columns.each_ref().map(Vec::as_slice),
            condition,
            &mut self.out,
        );
    }
}

impl BatchScratch {
    /// The envelopes of the gathered states in blocks of `block` samples,
    /// appended to `out` ([`KernelModel::inverse_envelopes`]).
    pub fn envelopes(
        &self,
        model: &KernelModel,
        time: Option<&[Real]>,
        block: usize,
        out: &mut Vec<crate::envelope::CaseEnvelope>,
    ) {
        model.inverse_envelopes(
            kernel_isa(),
            self.columns.each_ref().map(Vec::as_slice),
            time,
            block,
            out,
        );
    }
}

/// The instruction set of every batched computation
/// ([`Isa::configured`]).
pub fn kernel_isa() -> Isa {
    Isa::configured()
}

/// Inverse dynamics of every sample of `states`, in order: through the
/// batched kernel for 6-UPS robots, sample by sample otherwise.
pub fn inverse_columns(
    robot: &Robot,
    states: StateColumns<'_>,
    chunk: usize,
    progress: Progress<'_>,
) -> InverseColumns {
    let n = states.len();
    let chunk = chunk.max(1);
    let mut out = InverseColumns {
        status: vec![Status::Ok; n],
        q: std::array::from_fn(|_| vec![0.0; n]),
        qd: std::array::from_fn(|_| vec![0.0; n]),
        tau: std::array::from_fn(|_| vec![0.0; n]),
    };
    // Each chunk writes its own rows of the output, in place.
    let mut status = out.status.chunks_mut(chunk);
    let mut q = out.q.each_mut().map(|c| c.chunks_mut(chunk));
    let mut qd = out.qd.each_mut().map(|c| c.chunks_mut(chunk));
    let mut tau = out.tau.each_mut().map(|c| c.chunks_mut(chunk));
    let mut pieces = Vec::with_capacity(n.div_ceil(chunk));
    fn next<'a>(it: &mut std::slice::ChunksMut<'a, Real>) -> &'a mut [Real] {
        it.next().unwrap_or_default()
    }
    for start in (0..n).step_by(chunk) {
        pieces.push(RowsOut {
            start,
            status: status.next().unwrap_or_default(),
            q: q.each_mut().map(next),
            qd: qd.each_mut().map(next),
            tau: tau.each_mut().map(next),
        });
    }
    let model = KernelModel::new(robot);
    pieces.into_par_iter().for_each_init(
        || (KernelOutput::default(), Workspace::default()),
        |(scratch, ws), piece| {
            let rows = piece.start..piece.start + piece.status.len();
            match &model {
                Some(model) => {
                    let columns = states.columns().map(|c| &c[rows.clone()]);
                    // No condition column in `pardyn inverse`'s outputs.
                    model.inverse_with(kernel_isa(), columns, Condition::Omitted, scratch);
                    piece.status.copy_from_slice(&scratch.status);
                    for i in 0..LEGS {
                        piece.q[i].copy_from_slice(&scratch.q[i]);
                        piece.qd[i].copy_from_slice(&scratch.qd[i]);
                        piece.tau[i].copy_from_slice(&scratch.tau[i]);
                    }
                }
                None => {
                    for (k, row) in rows.clone().enumerate() {
                        let s = inverse_dynamics_with(robot, ws, &states.state(row));
                        piece.status[k] = s.status;
                        for i in 0..LEGS {
                            piece.q[i][k] = s.q[i];
                            piece.qd[i][k] = s.qd[i];
                            piece.tau[i][k] = s.tau[i];
                        }
                    }
                }
            }
            progress(rows.len() as u64);
        },
    );
    out
}

/// One chunk's rows of an [`InverseColumns`], to be filled in place.
struct RowsOut<'a> {
    start: usize,
    status: &'a mut [Status],
    q: [&'a mut [Real]; LEGS],
    qd: [&'a mut [Real]; LEGS],
    tau: [&'a mut [Real]; LEGS],
}

/// Direct dynamics of every sample: platform accelerations from the
/// efforts `tau` (one column per actuator, as long as `states`), through
/// the batched kernel's actuator-space model for 6-UPS robots.
pub fn direct_columns(
    robot: &Robot,
    states: StateColumns<'_>,
    tau: [&[Real]; LEGS],
    chunk: usize,
    progress: Progress<'_>,
) -> DirectColumns {
    let dynamics = RobotDynamics::new(robot);
    let parts: Vec<(Vec<Status>, Vec<[Real; 6]>)> = chunks(states.len(), chunk)
        .map(|rows| {
            let mut status = Vec::with_capacity(rows.len());
            let mut acc = Vec::with_capacity(rows.len());
            let mut ws = Workspace::default();
            for row in rows.clone() {
                let t: [Real; LEGS] = std::array::from_fn(|i| tau[i][row]);
                let d = dynamics.direct(&mut ws, &states.state(row), &t);
                status.push(d.status);
                acc.push(d.acceleration);
            }
            progress(rows.len() as u64);
            (status, acc)
        })
        .collect();
    let mut out = DirectColumns::default();
    for (status, acc) in parts {
        out.status.extend(status);
        for a in acc {
            for (column, value) in out.acceleration.iter_mut().zip(a) {
                column.push(value);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A column filled again with the value it holds is whole, however the
    /// rows were cut and grown, or written over, in between.
    #[test]
    fn a_filled_column_is_whole_after_resizes_and_writes() {
        let mut batch = BatchScratch::default();
        let whole =
            |batch: &BatchScratch, k: usize, x: Real| batch.columns()[k].iter().all(|v| *v == x);
        batch.resize(8);
        batch.fill_column(7, 2.5);
        batch.resize(3);
        batch.resize(8);
        batch.fill_column(7, 2.5);
        assert!(whole(&batch, 7, 2.5), "{:?}", batch.columns()[7]);
        batch.set(4, &State::from_array(&[0.0; 18]));
        batch.fill_column(7, 2.5);
        assert!(whole(&batch, 7, 2.5), "{:?}", batch.columns()[7]);
        batch.set_columns(&[[1.0; 18]; 8], 6..18);
        batch.fill_column(7, 2.5);
        assert!(whole(&batch, 7, 2.5), "{:?}", batch.columns()[7]);
        batch.fill_column(7, -0.0);
        assert!(batch.columns()[7]
            .iter()
            .all(|v| v.to_bits() == (-0.0f64).to_bits()));
        batch.fill_column(7, 0.0);
        assert!(batch.columns()[7].iter().all(|v| v.to_bits() == 0));
    }
}
