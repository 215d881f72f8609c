//! Payload sweeps: many payload variants of one motion (a trajectory, or
//! the grid poses of a sweep under one load) evaluated together. Per
//! sample, what does not depend on the payload (geometry, joint rates, the
//! efforts without payload `tau_0`, the 6x10 regressor `J_p^T Y`) is
//! computed once; each variant's efforts are `tau_0 + J_p^T Y pi_v` (see
//! `dynamics::payload_regressor`), reduced into its envelope at once.
//! For robots with six degrees of freedom the shared part comes from the batched kernel, a block
//! of samples at a time and in one pass (`KernelModel::inverse_payload`):
//! `tau_0` from the robot without payload and, with the same platform
//! motion and factors of `J_r^{-1}`, `J_p^T Y w` for each direction `w`
//! the variants span (eq. 16 is affine in the carried body's parameters);
//! the MDH chains and the regressor give it otherwise.
//! The shared part of a block of samples is kept, then each variant runs
//! over the block with its statistics in registers, written once over
//! [`Lanes`] and run with the unit `PARDYN_ISA` or the processor gives
//! ([`Isa::configured`]); nothing is allocated per sample. Every sample
//! adds to every variant's sum of squares; the extremes, the peak and its
//! place and the peak power take only the samples that can change them
//! for some variant (`candidates`), a few in a hundred once a block or
//! two is in, with the same results bit for bit.

use nalgebra::{DMatrix, SVector};
use rayon::prelude::*;

use crate::dynamics::payload_regressor::{inertial_parameters, wrench_regressor, Regressor};
use crate::dynamics::{actuator_efforts, moves_within_dof, Workspace};
use crate::envelope::{ActuatorEnvelope, CaseEnvelope, Place};
use crate::exec::REDUCTION_BLOCK;
use crate::kernel::{Condition, KernelModel, KernelOutput, PayloadColumns};
use crate::kinematics::robot_geometry_into;
#[cfg(target_arch = "x86_64")]
use crate::lanes::{F64x4, F64x8};
use crate::lanes::{Isa, Lanes};
use crate::math::{Real, LEGS};
use crate::model::{RigidBody, Robot};
use crate::state::{State, Status};

/// A robot and the payload variants to evaluate it with.
///
/// The variants' parameter vectors are expressed in an orthonormal basis
/// `W` (10 x r) of the space they span, `pi_v = W alpha_v`: a payload
/// range of one shape spans one dimension, so each variant then costs one
/// product per actuator instead of ten. Directions whose singular value is
/// below `max(V, 10) eps sigma_max` are rounding noise and are dropped,
/// which moves any `pi_v` by less than that.
#[derive(Clone, Debug)]
pub struct PayloadVariants {
    /// The robot without payload.
    bare: Robot,
    /// `W`'s columns.
    basis: Vec<[Real; 10]>,
    /// `alpha_v` by groups of [`LANES`] variants: entry `g * width + s` holds
    /// coordinate s of group g's variants; past the last variant, the last
    /// variant's (so that the padding lanes stay inside the variants' box,
    /// `bounds`).
    /// `width` is the rank, or 10 padded with zeros above 3, so that the
    /// products have a constant length.
    alpha: Vec<[Real; LANES]>,
    width: usize,
    /// `[lo_s, hi_s]`, the range of coordinate s over `alpha`'s lanes.
    bounds: [[Real; 2]; 10],
    count: usize,
    /// The robot without payload in the kernel's form, for robots with six
    /// degrees of freedom.
    kernel: Option<KernelModel>,
}

impl PayloadVariants {
    /// `robot` (its own payload set aside) with each of `payloads`.
    pub fn new(robot: &Robot, payloads: &[Option<RigidBody>]) -> Self {
        let params: Vec<[Real; 10]> = payloads
            .iter()
            .map(|p| inertial_parameters(p.as_ref()))
            .collect();
        let basis = span(&params);
        let width = if basis.len() <= 3 { basis.len() } else { 10 };
        let lanes = params.len().div_ceil(LANES) * LANES;
        let mut alpha = vec![[0.0; LANES]; width * lanes / LANES];
        for v in 0..lanes {
            let p = &params[v.min(params.len() - 1)];
            for (s, w) in basis.iter().enumerate() {
                alpha[v / LANES * width + s][v % LANES] = w.iter().zip(p).map(|(a, b)| a * b).sum();
            }
        }
        let bare = robot.with_payload(None);
        Self {
            kernel: KernelModel::new(&bare),
            bare,
            basis,
            bounds: alpha_bounds(&alpha, width),
            alpha,
            width,
            count: payloads.len(),
        }
    }

    /// The variants `members` (indices into these, in that order) alone,
    /// in the same basis: each gives the same envelope, bit for bit, as
    /// among all of them (a variant's statistics are its lanes' own; the
    /// other variants only narrow which samples are looked at,
    /// [`candidates`]), at the cost of the members alone.
    pub fn subset(&self, members: &[usize]) -> Self {
        let (width, count) = (self.width, members.len());
        let lanes = count.div_ceil(LANES) * LANES;
        let mut alpha = vec![[0.0; LANES]; width * lanes / LANES];
        for v in 0..lanes {
            let from = members[v.min(count - 1)];
            for s in 0..width {
                alpha[v / LANES * width + s][v % LANES] =
                    self.alpha[from / LANES * width + s][from % LANES];
            }
        }
        Self {
            bare: self.bare.clone(),
            basis: self.basis.clone(),
            bounds: alpha_bounds(&alpha, width),
            alpha,
            width,
            count,
            kernel: self.kernel.clone(),
        }
    }

    /// Number of variants.
    pub fn len(&self) -> usize {
        self.count
    }

    /// True if there are none.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Whether the shared part comes from the batched kernel (the robot
    /// has six degrees of freedom).
    pub fn batched(&self) -> bool {
        self.kernel.is_some()
    }

    /// Dimension of the space the variants' parameters span.
    pub fn rank(&self) -> usize {
        self.basis.len()
    }
}

/// An orthonormal basis of the span of `params` (right singular vectors).
fn span(params: &[[Real; 10]]) -> Vec<[Real; 10]> {
    if params.is_empty() {
        return Vec::new();
    }
    let m = DMatrix::from_fn(params.len(), 10, |v, j| params[v][j]);
    let svd = m.svd(false, true);
    let Some(vt) = svd.v_t else {
        return Vec::new();
    };
    let sigma = svd.singular_values;
    let tol = sigma.max() * params.len().max(10) as Real * Real::EPSILON;
    (0..sigma.len())
        .filter(|&s| sigma[s] > tol)
        .map(|s| std::array::from_fn(|j| vt[(s, j)]))
        .collect()
}

/// What the samples of a block give every variant, by columns (the first
/// `len` entries of each): sample numbers, `tau_0`, `qd` and the columns
/// of `R W` (the first `rank`; zeros beyond), actuator by actuator, so that
/// a pass of the variants over the block reads each as a run of memory.
#[derive(Clone, Debug)]
struct Block {
    len: usize,
    k: [Real; BLOCK],
    tau0: [[Real; BLOCK]; LEGS],
    qd: [[Real; BLOCK]; LEGS],
    /// Entry `[s][i]`: column s of `R W`, actuator i.
    rw: [[[Real; BLOCK]; LEGS]; 10],
}

impl Block {
    fn new() -> Box<Self> {
        Box::new(Self {
            len: 0,
            k: [0.0; BLOCK],
            tau0: [[0.0; BLOCK]; LEGS],
            qd: [[0.0; BLOCK]; LEGS],
            rw: [[[0.0; BLOCK]; LEGS]; 10],
        })
    }

    fn view(&self) -> BlockView<'_> {
        let n = self.len;
        BlockView {
            k: &self.k[..n],
            tau0: self.tau0.each_ref().map(|c| &c[..n]),
            qd: self.qd.each_ref().map(|c| &c[..n]),
            rw: self.rw.each_ref().map(|s| s.each_ref().map(|c| &c[..n])),
        }
    }
}

/// A block's columns as the variants read them, all of one length: a
/// [`Block`]'s, or the kernel's outputs where they are, when every sample
/// of the batch is ok.
struct BlockView<'a> {
    k: &'a [Real],
    tau0: [&'a [Real]; LEGS],
    qd: [&'a [Real]; LEGS],
    rw: [[&'a [Real]; LEGS]; 10],
}

impl BlockView<'_> {
    fn len(&self) -> usize {
        self.k.len()
    }
}

/// Zero columns of `R W` past the rank, for views of the kernel's outputs.
static ZEROS: [Real; BLOCK] = [0.0; BLOCK];

/// Variants side by side: the statistics of one actuator for a group of
/// variants are short arrays, as wide as the widest [`Lanes`] unit and
/// updated a unit's width at a time.
const LANES: usize = 8;

/// One actuator's running statistics for a group of [`LANES`] variants.
#[derive(Clone, Copy, Debug)]
struct Running {
    min_tau: [Real; LANES],
    max_tau: [Real; LANES],
    peak_abs_tau: [Real; LANES],
    /// Sample number where `peak_abs_tau` first occurs; negative: none.
    peak_at: [Real; LANES],
    sum_sq_tau: [Real; LANES],
    peak_power: [Real; LANES],
}

type Vector<const N: usize> = SVector<Real, N>;

/// Samples whose shared part is kept before the variants are updated:
/// each variant's statistics then stay in registers over the block.
const BLOCK: usize = 64;

/// Running envelopes of every variant of a sweep. What does not depend on
/// the payload (status counts, speeds, stroke used) is kept once; the
/// variants are updated a block of samples at a time, each variant over
/// the block in sample order, so every sum is taken in sample order.
#[derive(Clone, Debug)]
pub struct VariantEnvelopes {
    /// Entry `g * LEGS + i`: actuator i of variant group g.
    running: Vec<Running>,
    /// Per entry of `running`: the sums of squares of the blocks ended
    /// ([`VariantEnvelopes::end_block`]), added block after block.
    folded: Vec<[Real; LANES]>,
    references: [References; LEGS],
    shared: SharedPart,
    pending: Pending,
    /// The lanes of the kernel and of the variants' updates, chosen when
    /// the envelopes are made (reading `PARDYN_ISA` allocates).
    isa: Isa,
}

/// What the samples give every variant: the statistics that do not depend
/// on the payload, and the block of shared parts the variants are next
/// updated with.
#[derive(Clone, Debug)]
struct SharedPart {
    counts: [u64; 7],
    peak_abs_qd: [Real; LEGS],
    q_min: [Real; LEGS],
    q_max: [Real; LEGS],
    block: Box<Block>,
    /// The kernel's outputs (robots with six degrees of freedom).
    out: KernelOutput,
    columns: PayloadColumns,
    /// The block is `out` and `columns` as they are (every sample ok), its
    /// sample numbers aside.
    direct: bool,
}

/// Samples waiting for the kernel (robots with six degrees of freedom): state columns and sample
/// numbers of the first `len` slots.
#[derive(Clone, Debug)]
struct Pending {
    states: Box<[[Real; BLOCK]; 18]>,
    numbers: [u64; BLOCK],
    len: usize,
}

impl VariantEnvelopes {
    /// Empty envelopes for `variants` variants.
    pub fn new(variants: usize) -> Self {
        let e = ActuatorEnvelope::default();
        let mut envelopes = Self {
            running: Vec::new(),
            folded: Vec::new(),
            references: [References::default(); LEGS],
            shared: SharedPart {
                counts: [0; 7],
                peak_abs_qd: [e.peak_abs_qd; LEGS],
                q_min: [e.q_min; LEGS],
                q_max: [e.q_max; LEGS],
                block: Block::new(),
                out: KernelOutput::with_capacity(BLOCK),
                columns: PayloadColumns::with_capacity(10, BLOCK),
                direct: false,
            },
            pending: Pending {
                states: Box::new([[0.0; BLOCK]; 18]),
                numbers: [0; BLOCK],
                len: 0,
            },
            isa: Isa::configured(),
        };
        envelopes.reset(variants);
        envelopes
    }

    /// Empties the envelopes, now for `variants` variants, keeping the
    /// buffers: nothing is allocated unless there are more variants than
    /// before. The same as [`VariantEnvelopes::new`].
    pub fn reset(&mut self, variants: usize) {
        let e = ActuatorEnvelope::default();
        let r = Running {
            min_tau: [e.min_tau; LANES],
            max_tau: [e.max_tau; LANES],
            peak_abs_tau: [e.peak_abs_tau; LANES],
            peak_at: [-1.0; LANES],
            sum_sq_tau: [e.sum_sq_tau; LANES],
            peak_power: [e.peak_power; LANES],
        };
        self.running.clear();
        self.running.resize(variants.div_ceil(LANES) * LEGS, r);
        self.folded.clear();
        self.folded.resize(self.running.len(), [0.0; LANES]);
        self.references = [References::default(); LEGS];
        let shared = &mut self.shared;
        shared.counts = [0; 7];
        shared.peak_abs_qd = [e.peak_abs_qd; LEGS];
        shared.q_min = [e.q_min; LEGS];
        shared.q_max = [e.q_max; LEGS];
        shared.block.len = 0;
        shared.direct = false;
        self.pending.len = 0;
    }

    /// Adds sample `k` at `state` for every variant: the same statistics as
    /// [`CaseEnvelope::add`] on each variant's own inverse dynamics.
    pub fn add(&mut self, variants: &PayloadVariants, ws: &mut Workspace, k: u64, state: &State) {
        if let Some(kernel) = &variants.kernel {
            let p = &mut self.pending;
            for (column, x) in p.states.iter_mut().zip(state.to_array()) {
                column[p.len] = x;
            }
            p.numbers[p.len] = k;
            p.len += 1;
            if p.len == BLOCK {
                self.run_pending(variants, kernel);
            }
            return;
        }
        let status = self.shared.sample(variants, ws, k, state);
        self.shared.counts[status as usize] += 1;
        if self.shared.block.len == BLOCK {
            self.flush(variants);
        }
    }

    /// Adds samples `first`, `first + 1`, ... at the rows of `states` (the
    /// 18 state columns in `State::COLUMNS` order, of equal lengths): what
    /// [`VariantEnvelopes::add`] gives row by row, with the kernel reading
    /// whole blocks of the columns where they are (robots with six degrees of freedom).
    pub fn add_columns(
        &mut self,
        variants: &PayloadVariants,
        ws: &mut Workspace,
        first: u64,
        states: [&[Real]; 18],
    ) {
        let n = states.iter().map(|c| c.len()).min().unwrap_or(0);
        let state = |row: usize| State::from_array(&std::array::from_fn(|c| states[c][row]));
        let mut row = 0;
        if let Some(kernel) = &variants.kernel {
            // A block begun by `add` is completed first, in order.
            while self.pending.len > 0 && row < n {
                self.add(variants, ws, first + row as u64, &state(row));
                row += 1;
            }
            while n - row >= BLOCK {
                let columns = states.map(|c| &c[row..row + BLOCK]);
                let start = first + row as u64;
                self.shared
                    .run(variants, kernel, self.isa, columns, |j| start + j as u64);
                self.flush(variants);
                row += BLOCK;
            }
        }
        for row in row..n {
            self.add(variants, ws, first + row as u64, &state(row));
        }
    }

    /// The pending samples through the kernel and into every variant.
    fn run_pending(&mut self, variants: &PayloadVariants, kernel: &KernelModel) {
        let p = &mut self.pending;
        let n = std::mem::take(&mut p.len);
        if n > 0 {
            let columns = p.states.each_ref().map(|c| &c[..n]);
            let numbers = &p.numbers;
            self.shared
                .run(variants, kernel, self.isa, columns, |j| numbers[j]);
        }
        self.flush(variants);
    }

    /// Brings every variant up to date with the block's samples.
    fn flush(&mut self, variants: &PayloadVariants) {
        if self.shared.block.len == 0 {
            self.shared.direct = false;
            return;
        }
        let view = self.shared.view(variants.basis.len());
        flush(
            self.isa,
            &mut self.running,
            &mut self.references,
            &view,
            variants,
        );
        self.shared.block.len = 0;
        self.shared.direct = false;
    }

    /// Ends a block of samples: its sums of squares are added to those of
    /// the blocks before it and begin anew, so that the envelopes' sums
    /// are those of block envelopes merged in order
    /// ([`CaseEnvelope::merge`]), bit for bit, while the extremes run on
    /// (a max is the max of the blocks' maxima whatever the blocks) and
    /// keep narrowing which samples the variants look at.
    pub fn end_block(&mut self, variants: &PayloadVariants) {
        self.complete(variants);
        for (f, r) in self.folded.iter_mut().zip(&mut self.running) {
            for (f, s) in f.iter_mut().zip(&mut r.sum_sq_tau) {
                *f += std::mem::take(s);
            }
        }
    }

    /// Brings every variant up to date with the samples added.
    fn complete(&mut self, variants: &PayloadVariants) {
        match &variants.kernel {
            Some(kernel) => self.run_pending(variants, kernel),
            None => self.flush(variants),
        }
    }

    /// Variant `v`'s envelope; `place` gives where sample `k` is.
    pub fn envelope(
        &mut self,
        variants: &PayloadVariants,
        v: usize,
        place: impl Fn(u64) -> Place,
    ) -> CaseEnvelope {
        self.complete(variants);
        let counts = self.shared.counts;
        let mut e = CaseEnvelope {
            counts,
            ..CaseEnvelope::default()
        };
        if counts[Status::Ok as usize] == 0 {
            return e;
        }
        let (g, l) = (v / LANES, v % LANES);
        for (i, a) in e.actuators.iter_mut().enumerate() {
            let r = &self.running[g * LEGS + i];
            *a = ActuatorEnvelope {
                min_tau: r.min_tau[l],
                max_tau: r.max_tau[l],
                peak_abs_tau: r.peak_abs_tau[l],
                peak_place: if r.peak_at[l] < 0.0 {
                    ActuatorEnvelope::default().peak_place
                } else {
                    place(r.peak_at[l] as u64)
                },
                // No block ended: 0 + the sum, the sum itself.
                sum_sq_tau: self.folded[g * LEGS + i][l] + r.sum_sq_tau[l],
                peak_abs_qd: self.shared.peak_abs_qd[i],
                peak_power: r.peak_power[l],
                q_min: self.shared.q_min[i],
                q_max: self.shared.q_max[i],
            };
        }
        e
    }
}

impl SharedPart {
    /// The block's columns: the kernel's outputs where `direct`, the
    /// block's arrays otherwise.
    fn view(&self, rank: usize) -> BlockView<'_> {
        if !self.direct {
            return self.block.view();
        }
        let n = self.block.len;
        let rw = std::array::from_fn(|s| {
            std::array::from_fn(|i| {
                if s < rank {
                    self.columns.column(s, i)
                } else {
                    &ZEROS[..n]
                }
            })
        });
        BlockView {
            k: &self.block.k[..n],
            tau0: self.out.tau.each_ref().map(|c| &c[..n]),
            qd: self.out.qd.each_ref().map(|c| &c[..n]),
            rw,
        }
    }

    /// Sample `k` on the MDH chains and the regressor, into the block if
    /// it is ok.
    fn sample(
        &mut self,
        variants: &PayloadVariants,
        ws: &mut Workspace,
        k: u64,
        state: &State,
    ) -> Status {
        let robot = &variants.bare;
        if !state.is_finite() {
            return Status::NonFinite;
        }
        if !moves_within_dof(robot, state) {
            return Status::Unreachable;
        }
        let mut q = [Real::NAN; LEGS];
        if let Err(status) = robot_geometry_into(robot, state, &mut ws.geometry, &mut q) {
            return status;
        }
        let (tau0, qd) = actuator_efforts(robot, &ws.geometry, state);
        let mut y: Regressor = wrench_regressor(&ws.geometry.rotation, state, &robot.gravity);
        if !robot.dof.is_full() {
            // J_p^T = J_r^T S^T (eq. 3-5).
            y = robot.dof.reduction() * y;
        }
        // R W with R = J_p^T Y: as J_p^T (Y W) for a low rank (fewer
        // products), as (J_p^T Y) W otherwise.
        let jt = ws.geometry.jacobian.transpose();
        let rank = variants.basis.len();
        let mut rw = [[0.0; LEGS]; 10];
        if rank <= 3 {
            for (column, w) in rw.iter_mut().zip(&variants.basis) {
                *column = (jt * (y * Vector::<10>::from(*w))).into();
            }
        } else {
            let r: Regressor = jt * y;
            for (column, w) in rw.iter_mut().zip(&variants.basis) {
                *column = (r * Vector::<10>::from(*w)).into();
            }
        }
        // Finite tau_0, rates and R W with finite coordinates give finite
        // efforts for every variant (short of overflow).
        if !(tau0
            .iter()
            .chain(&qd)
            .chain(rw.iter().flatten())
            .all(|x| x.is_finite()))
        {
            return Status::NonFinite;
        }
        let b = &mut *self.block;
        let j = b.len;
        b.k[j] = k as Real;
        // `larger` and `smaller`: `CaseEnvelope::add`'s comparisons.
        for i in 0..LEGS {
            let aqd = qd[i].abs();
            self.peak_abs_qd[i] = self.peak_abs_qd[i].larger(aqd);
            self.q_min[i] = self.q_min[i].smaller(q[i]);
            self.q_max[i] = self.q_max[i].larger(q[i]);
            b.tau0[i][j] = tau0[i];
            b.qd[i][j] = qd[i];
            for (column, rw) in b.rw.iter_mut().zip(&rw).take(rank) {
                column[i][j] = rw[i];
            }
        }
        b.len += 1;
        Status::Ok
    }

    /// The samples at the rows of `states` (at most a block, numbered by
    /// `number`) through one pass of the kernel: `tau_0`, rates and
    /// strokes of the robot without payload, and column s of `R W`,
    /// `J_p^T Y w_s`; the ok ones into the (empty) block.
    fn run(
        &mut self,
        variants: &PayloadVariants,
        kernel: &KernelModel,
        isa: Isa,
        states: [&[Real]; 18],
        number: impl Fn(usize) -> u64,
    ) {
        kernel.inverse_payload(
            isa,
            states,
            Condition::Omitted,
            &variants.basis,
            &mut self.out,
            &mut self.columns,
        );
        let (out, rw, b) = (&self.out, &self.columns, &mut *self.block);
        // Every run is followed by a flush, which empties the block.
        debug_assert_eq!(b.len, 0);
        let n = out.len();
        let rank = variants.basis.len();
        let finite = |s: usize, i: usize| rw.column(s, i).iter().all(|x| x.is_finite());
        if out.status.iter().all(|s| *s == Status::Ok)
            && (0..rank).all(|s| (0..LEGS).all(|i| finite(s, i)))
        {
            // Every sample ok (the usual case): the variants read the
            // outputs where they are. The same operations on the
            // statistics, in the same order, as below.
            for (j, k) in b.k[..n].iter_mut().enumerate() {
                *k = number(j) as Real;
            }
            for i in 0..LEGS {
                for qd in &out.qd[i] {
                    self.peak_abs_qd[i] = self.peak_abs_qd[i].larger(qd.abs());
                }
                for q in &out.q[i] {
                    self.q_min[i] = self.q_min[i].smaller(*q);
                    self.q_max[i] = self.q_max[i].larger(*q);
                }
            }
            b.len = n;
            self.direct = true;
            self.counts[Status::Ok as usize] += n as u64;
            return;
        }
        for j in 0..n {
            let mut status = out.status[j];
            if status == Status::Ok
                && !(0..rank).all(|s| (0..LEGS).all(|i| rw.column(s, i)[j].is_finite()))
            {
                status = Status::NonFinite;
            }
            self.counts[status as usize] += 1;
            if status != Status::Ok {
                continue;
            }
            let l = b.len;
            b.k[l] = number(j) as Real;
            for i in 0..LEGS {
                let aqd = out.qd[i][j].abs();
                self.peak_abs_qd[i] = self.peak_abs_qd[i].larger(aqd);
                self.q_min[i] = self.q_min[i].smaller(out.q[i][j]);
                self.q_max[i] = self.q_max[i].larger(out.q[i][j]);
                b.tau0[i][l] = out.tau[i][j];
                b.qd[i][l] = out.qd[i][j];
                for (s, column) in b.rw.iter_mut().enumerate().take(rank) {
                    column[i][l] = rw.column(s, i)[j];
                }
            }
            b.len += 1;
        }
    }
}

/// Every variant's envelope over samples `0..n` of a motion, `motion(k)`
/// giving sample k's place and state: blocks of [`REDUCTION_BLOCK`] samples
/// across rayon's threads, merged in order (so the result does not depend
/// on the threads), one envelope per variant in order.
pub fn payload_variant_envelopes(
    variants: &PayloadVariants,
    n: u64,
    motion: impl Fn(u64) -> (Place, State) + Sync,
) -> Vec<CaseEnvelope> {
    let block = REDUCTION_BLOCK as u64;
    let blocks: Vec<Vec<CaseEnvelope>> = (0..n.div_ceil(block))
        .into_par_iter()
        .map_init(
            || (Workspace::default(), VariantEnvelopes::new(variants.len())),
            |(ws, acc), b| {
                acc.reset(variants.len());
                for k in b * block..((b + 1) * block).min(n) {
                    let (_, state) = motion(k);
                    acc.add(variants, ws, k, &state);
                }
                (0..variants.len())
                    .map(|v| acc.envelope(variants, v, |k| motion(k).0))
                    .collect()
            },
        )
        .collect();
    let mut out = vec![CaseEnvelope::default(); variants.len()];
    for block in &blocks {
        for (e, partial) in out.iter_mut().zip(block) {
            e.merge(partial);
        }
    }
    out
}

/// Every variant over `block` with the lanes of `isa` (the portable `f64`
/// path where the processor lacks it). Every unit does the same operations
/// on the statistics in the same order (no fused multiply-adds), so every
/// unit gives the same bits.
fn flush(
    isa: Isa,
    running: &mut [Running],
    references: &mut [References; LEGS],
    block: &BlockView<'_>,
    variants: &PayloadVariants,
) {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `available` checked the CPU's features.
        Isa::Avx512 if isa.available() => unsafe {
            flush_avx512(running, references, block, variants)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Isa::Avx2 if isa.available() => unsafe { flush_avx2(running, references, block, variants) },
        _ => flush_width::<f64>(running, references, block, variants),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn flush_avx512(
    running: &mut [Running],
    references: &mut [References; LEGS],
    block: &BlockView<'_>,
    variants: &PayloadVariants,
) {
    flush_width::<F64x8>(running, references, block, variants)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn flush_avx2(
    running: &mut [Running],
    references: &mut [References; LEGS],
    block: &BlockView<'_>,
    variants: &PayloadVariants,
) {
    flush_width::<F64x4>(running, references, block, variants)
}

/// [`update`] at the variants' width, a constant so that the products
/// unroll; four vectors of variants side by side where the products are
/// few, two where they are ten (registers).
#[inline(always)]
fn flush_width<L: Lanes>(
    running: &mut [Running],
    references: &mut [References; LEGS],
    block: &BlockView<'_>,
    variants: &PayloadVariants,
) {
    let (r, b, v) = (running, references, block);
    match variants.width {
        0 => update::<L, 0, 4>(r, b, v, variants),
        1 => update::<L, 1, 4>(r, b, v, variants),
        2 => update::<L, 2, 4>(r, b, v, variants),
        3 => update::<L, 3, 4>(r, b, v, variants),
        _ => update::<L, 10, 2>(r, b, v, variants),
    }
}

/// Every variant over a block of samples, in sample order, an actuator at
/// a time and `K` vectors of variants side by side (independent chains of
/// sums, so that the additions' latency does not bound the loop).
///
/// Every sample adds its square to every variant's sum, but once some
/// samples are in, few can move a variant's min, max or peak power: a
/// sample's efforts are affine in `alpha_v`, and one whose efforts stay
/// below an earlier sample's ([`References`]) for every `alpha` in the
/// variants' box, by more than rounding, cannot raise any variant's max;
/// likewise for the min and the power. Only the others ([`candidates`])
/// go through the extremes, the peak |tau| and its place (a new peak is a
/// new max or min) and the peak power, in sample order. Which samples
/// those are changes no result, since the rest would change nothing.
#[inline(always)]
fn update<L: Lanes, const W: usize, const K: usize>(
    running: &mut [Running],
    references: &mut [References; LEGS],
    block: &BlockView<'_>,
    variants: &PayloadVariants,
) {
    if block.len() == 0 {
        return;
    }
    let alpha = &variants.alpha;
    let vectors = running.len() / LEGS * (LANES / L::WIDTH);
    for (i, references) in references.iter_mut().enumerate() {
        let mut list = [0u8; BLOCK];
        let count = candidates::<L, W>(block, i, references, &variants.bounds, &mut list);
        let list = &list[..count];
        let mut u = 0;
        while u + K <= vectors {
            update_vectors::<L, W, K>(running, block, alpha, i, u, list);
            u += K;
        }
        // Two chains for two left over, where one would wait on itself.
        if K > 2 && u + 2 <= vectors {
            update_vectors::<L, W, 2>(running, block, alpha, i, u, list);
            u += 2;
        }
        while u < vectors {
            update_vectors::<L, W, 1>(running, block, alpha, i, u, list);
            u += 1;
        }
        references.renew::<W>(block, i, list, &variants.bounds);
    }
}

/// Actuator `i` of the `K` vectors of variants from vector `first` (lanes
/// `first * L::WIDTH` on) over `block`: every sample's efforts ([`efforts`])
/// into the sums of squares, then the samples of `list` (in sample order)
/// into the min, max, peak |tau| and its place, and the peak power, as
/// [`CaseEnvelope::add`]'s comparisons do (`smaller` and `larger` leave NaN
/// efforts out alike).
#[inline(always)]
fn update_vectors<L: Lanes, const W: usize, const K: usize>(
    running: &mut [Running],
    block: &BlockView<'_>,
    alpha: &[[Real; LANES]],
    i: usize,
    first: usize,
    list: &[u8],
) {
    let zero = L::splat(0.0);
    // Vector c's variant group and its first lane in it.
    let mut place = [(0, 0); K];
    let mut a = [[zero; W]; K];
    let mut sum = [zero; K];
    for c in 0..K {
        let lane = (first + c) * L::WIDTH;
        let (g, o) = (lane / LANES, lane % LANES);
        place[c] = (g, o);
        for s in 0..W {
            a[c][s] = L::load(&alpha[g * W + s][o..]);
        }
        sum[c] = L::load(&running[g * LEGS + i].sum_sq_tau[o..]);
    }
    let n = block.len();
    let tau0 = &block.tau0[i][..n];
    let mut rw = [&tau0[..0]; W];
    for (rw, column) in rw.iter_mut().zip(&block.rw) {
        *rw = &column[i][..n];
    }
    for k in 0..n {
        let t0 = L::splat(tau0[k]);
        let mut column = [zero; W];
        for s in 0..W {
            column[s] = L::splat(rw[s][k]);
        }
        for c in 0..K {
            let t = efforts(t0, &column, &a[c]);
            // t^2 = |t|^2, bit for bit.
            sum[c] = sum[c] + t * t;
        }
    }
    for c in 0..K {
        let (g, o) = place[c];
        let r = &mut running[g * LEGS + i];
        sum[c].store(&mut r.sum_sq_tau[o..]);
        if list.is_empty() {
            continue;
        }
        let mut min = L::load(&r.min_tau[o..]);
        let mut max = L::load(&r.max_tau[o..]);
        let mut peak = L::load(&r.peak_abs_tau[o..]);
        let mut at = L::load(&r.peak_at[o..]);
        let mut power = L::load(&r.peak_power[o..]);
        for &k in list {
            let k = k as usize;
            let mut column = [zero; W];
            for (column, rw) in column.iter_mut().zip(&block.rw) {
                *column = L::splat(rw[i][k]);
            }
            let t = efforts(L::splat(block.tau0[i][k]), &column, &a[c]);
            let abs = t.abs();
            min = min.smaller(t);
            max = max.larger(t);
            let higher = abs.gt(peak);
            peak = L::select(higher, abs, peak);
            at = L::select(higher, L::splat(block.k[k]), at);
            power = power.larger(abs * L::splat(block.qd[i][k].abs()));
        }
        min.store(&mut r.min_tau[o..]);
        max.store(&mut r.max_tau[o..]);
        peak.store(&mut r.peak_abs_tau[o..]);
        at.store(&mut r.peak_at[o..]);
        power.store(&mut r.peak_power[o..]);
    }
}

/// `tau_0 + R W alpha_v = tau_0 + R pi_v`, the products added in order (no
/// fused multiply-adds), so that every unit, and both passes of
/// [`update_vectors`], get the same bits.
#[inline(always)]
fn efforts<L: Lanes, const W: usize>(tau0: L, column: &[L; W], a: &[L; W]) -> L {
    let mut t = tau0;
    for s in 0..W {
        t = t + column[s] * a[s];
    }
    t
}

/// The range `[lo_s, hi_s]` of each coordinate `alpha_s` over every lane of
/// `alpha` (the padding lanes repeat the last variant).
fn alpha_bounds(alpha: &[[Real; LANES]], width: usize) -> [[Real; 2]; 10] {
    let mut bounds = [[0.0; 2]; 10];
    for (s, b) in bounds.iter_mut().enumerate().take(width) {
        let lanes = alpha.iter().skip(s).step_by(width).flatten();
        *b = lanes.fold([Real::INFINITY, Real::NEG_INFINITY], |[lo, hi], a| {
            [lo.min(*a), hi.max(*a)]
        });
    }
    bounds
}

/// A sample's efforts `x_0 + sum_s x_{s+1} alpha_s` as a function of the
/// variant's coordinates (`x_0 = tau_0`, `x_{s+1}` column s of `R W`), or
/// a multiple of them, and `scale`, a bound on the sum of the magnitudes
/// of its terms over the variants' box, for the rounding margins.
#[derive(Clone, Copy, Debug)]
struct Line {
    x: [Real; 11],
    scale: Real,
}

/// Per actuator, earlier samples of the envelopes' running statistics, as
/// [`Line`]s, that bound every variant's: its max is at least `max`'s
/// efforts, its min at most `min`'s, its peak power at least `power`'s
/// (`power` holds `sigma |qd| x`, with a fixed sign `sigma`: `|qd| |tau| >=
/// sigma |qd| tau`), short of rounding. A later sample whose own efforts
/// are below `max`, above `min` and with `|qd| |tau|` below `power`
/// everywhere in the variants' box, by more than the rounding of either,
/// changes none of these statistics for any variant and is left out of
/// them (`candidates`). `None` until the first block is in.
#[derive(Clone, Copy, Debug, Default)]
struct References {
    max: Option<Line>,
    min: Option<Line>,
    power: Option<Line>,
}

/// Relative rounding margin of the comparisons of [`candidates`]: the
/// efforts of a sample lie within `(W + 1) eps scale` of its line, the
/// peak power within `(W + 2) eps |qd| scale`, and the bounds of the
/// differences are computed to `(2W + 3) eps` of the scales: some 1e-14
/// at most for `W = 10`, a hundredth of this.
const MARGIN: Real = 1e-12;

impl References {
    /// The references, updated from the candidates of `list`: for the max,
    /// the one with the highest efforts at the box's centre if above the
    /// current one's, for the min the lowest, for the power the highest
    /// lower bound over the box. (Any choice gives the same statistics; a
    /// high reference leaves more samples out.)
    fn renew<const W: usize>(
        &mut self,
        block: &BlockView<'_>,
        i: usize,
        list: &[u8],
        bounds: &[[Real; 2]; 10],
    ) {
        let centre = |l: &Line| {
            (0..W).fold(l.x[0], |c, s| {
                c + l.x[s + 1] * (0.5 * bounds[s][0] + 0.5 * bounds[s][1])
            })
        };
        let floor = |l: &Line| {
            (0..W).fold(l.x[0], |c, s| {
                c + (l.x[s + 1] * bounds[s][0]).min(l.x[s + 1] * bounds[s][1])
            })
        };
        for &k in list {
            let line = sample_line::<W>(block, i, k as usize, bounds);
            let c = centre(&line);
            if self.max.is_none_or(|m| c > centre(&m)) {
                self.max = Some(line);
            }
            if self.min.is_none_or(|m| c < centre(&m)) {
                self.min = Some(line);
            }
            let q = block.qd[i][k as usize].abs();
            let sigma = if c < 0.0 { -q } else { q };
            let power = Line {
                x: line.x.map(|x| sigma * x),
                scale: q * line.scale,
            };
            let f = floor(&power);
            if self.power.is_none_or(|p| f > floor(&p)) {
                self.power = Some(power);
            }
        }
    }
}

/// Sample `k`'s [`Line`] for actuator `i`.
fn sample_line<const W: usize>(
    block: &BlockView<'_>,
    i: usize,
    k: usize,
    bounds: &[[Real; 2]; 10],
) -> Line {
    let mut x = [0.0; 11];
    x[0] = block.tau0[i][k];
    let mut scale = x[0].abs();
    for s in 0..W {
        x[s + 1] = block.rw[s][i][k];
        scale += x[s + 1].abs() * bounds[s][0].abs().max(bounds[s][1].abs());
    }
    Line { x, scale }
}

/// The samples of `block` that may change actuator i's min, max or peak
/// power for some variant, by number into `list`, and how many: every
/// sample until there are references, then those not bounded by them.
/// With `d` a sample's line less a reference's (both affine in `alpha`),
/// `d_0 + sum_s max(d_s lo_s, d_s hi_s)` is its largest value over the
/// variants' box; a sample is left out where it is, plus the margin, at
/// most zero for all three statistics. `L::WIDTH` samples at a time.
#[inline(always)]
fn candidates<L: Lanes, const W: usize>(
    block: &BlockView<'_>,
    i: usize,
    references: &References,
    bounds: &[[Real; 2]; 10],
    list: &mut [u8; BLOCK],
) -> usize {
    let n = block.len();
    let (Some(high), Some(low), Some(power)) = (references.max, references.min, references.power)
    else {
        for (k, slot) in list.iter_mut().enumerate().take(n) {
            *slot = k as u8;
        }
        return n;
    };
    let zero = L::splat(0.0);
    let (mut lo, mut hi, mut reach) = ([zero; W], [zero; W], [zero; W]);
    for s in 0..W {
        lo[s] = L::splat(bounds[s][0]);
        hi[s] = L::splat(bounds[s][1]);
        reach[s] = L::splat(bounds[s][0].abs().max(bounds[s][1].abs()));
    }
    let bounds = VariantBox { lo, hi };
    let (high, low, power) = (splat_line(&high), splat_line(&low), splat_line(&power));
    let mut count = 0;
    // The rows past `n` of a short last group are masked off below.
    for start in (0..n).step_by(L::WIDTH) {
        let x0 = load_padded::<L>(block.tau0[i], start);
        let q = load_padded::<L>(block.qd[i], start).abs();
        let mut x = [zero; W];
        let mut scale = x0.abs();
        for s in 0..W {
            x[s] = load_padded(block.rw[s][i], start);
            scale = scale + x[s].abs() * reach[s];
        }
        // The lines' differences with the references (`x - high`, `low -
        // x`, `q x - power`, `-q x - power`) and their largest values over
        // the box.
        let (mut d_high, mut d_low, mut d_plus, mut d_minus) =
            ([zero; W], [zero; W], [zero; W], [zero; W]);
        for s in 0..W {
            d_high[s] = x[s] - high.0[s + 1];
            d_low[s] = low.0[s + 1] - x[s];
            let qx = q * x[s];
            d_plus[s] = qx - power.0[s + 1];
            d_minus[s] = -(qx + power.0[s + 1]);
        }
        let qx0 = q * x0;
        let below_high = bounded(largest(&bounds, x0 - high.0[0], &d_high), scale + high.1);
        let above_low = bounded(largest(&bounds, low.0[0] - x0, &d_low), scale + low.1);
        let power_scale = q * scale + power.1;
        let weak = L::and(
            bounded(largest(&bounds, qx0 - power.0[0], &d_plus), power_scale),
            bounded(largest(&bounds, -(qx0 + power.0[0]), &d_minus), power_scale),
        );
        let left_out = L::and(L::and(below_high, above_low), weak);
        let mut maybe = L::bits(L::not(left_out)) & ((1u32 << (n - start).min(L::WIDTH)) - 1);
        while maybe != 0 {
            list[count] = (start + maybe.trailing_zeros() as usize) as u8;
            count += 1;
            maybe &= maybe - 1;
        }
    }
    count
}

/// Rows `start..start + L::WIDTH` of `column`, padded with zeros past its
/// end.
#[inline(always)]
fn load_padded<L: Lanes>(column: &[Real], start: usize) -> L {
    if start + L::WIDTH <= column.len() {
        L::load(&column[start..])
    } else {
        let mut padded = [0.0; 8];
        padded[..column.len() - start].copy_from_slice(&column[start..]);
        L::load(&padded)
    }
}

/// The variants' box, `[lo_s, hi_s]` per coordinate, in lanes.
struct VariantBox<L, const W: usize> {
    lo: [L; W],
    hi: [L; W],
}

/// A [`Line`] in lanes: coefficients and scale.
#[inline(always)]
fn splat_line<L: Lanes>(l: &Line) -> ([L; 11], L) {
    let mut x = [L::splat(0.0); 11];
    for (x, v) in x.iter_mut().zip(&l.x) {
        *x = L::splat(*v);
    }
    (x, L::splat(l.scale))
}

/// The largest value over the box of the affine `d_0 + sum_s d_s alpha_s`:
/// `d_0 + sum_s max(d_s lo_s, d_s hi_s)`.
#[inline(always)]
fn largest<L: Lanes, const W: usize>(bounds: &VariantBox<L, W>, d0: L, d: &[L; W]) -> L {
    let mut top = d0;
    for ((d, lo), hi) in d.iter().zip(&bounds.lo).zip(&bounds.hi) {
        top = top + (*d * *lo).larger(*d * *hi);
    }
    top
}

/// True where `top`, plus the rounding margin of `scale`, is at most zero
/// (false where either is NaN, so that such a sample stays in).
#[inline(always)]
fn bounded<L: Lanes>(top: L, scale: L) -> L::Mask {
    (top + L::splat(MARGIN) * scale).le(L::splat(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocks of made-up shared parts that exercise [`candidates`]: fresh
    /// samples (whose efforts vary more with the sample than with the
    /// variant, as the robot's own against a payload's share), samples
    /// scaled down from earlier ones (bounded by them), the previous
    /// block's highest one rounding above itself (to be kept: it raises
    /// some variants' max by an ulp), and negated ones (ties of |tau| for
    /// the peak); from the middle of the third block on, a larger scale
    /// raises every statistic. The last block is short.
    fn blocks() -> Vec<Box<Block>> {
        let x = |k: usize| ((k * 7919) % 1000) as Real / 100.0 - 5.0;
        let lens = [BLOCK, BLOCK, BLOCK, BLOCK, BLOCK, 5];
        let mut out: Vec<Box<Block>> = Vec::new();
        for (b, len) in lens.into_iter().enumerate() {
            let mut block = Block::new();
            block.len = len;
            for j in 0..len {
                let k = b * BLOCK + j;
                let scale = if k >= 2 * BLOCK + BLOCK / 2 { 3.0 } else { 1.0 };
                block.k[j] = k as Real;
                // (block, sample, factor) to copy, or a fresh sample.
                for i in 0..LEGS {
                    // The previous block's sample of the largest efforts
                    // without payload (a likely reference for the max).
                    let top = |p: &Block| {
                        (0..p.len).max_by(|&u, &v| p.tau0[i][u].total_cmp(&p.tau0[i][v]))
                    };
                    let copy = match j % 4 {
                        1 if b > 0 => Some((b - 1, j, 0.5)),
                        2 if b > 0 => top(&out[b - 1]).map(|t| (b - 1, t, 1.0 + Real::EPSILON)),
                        3 => Some((b, j - 3, -1.0)),
                        _ => None,
                    };
                    let (tau0, aqd, rw): (Real, Real, [Real; 10]) = match copy {
                        Some((cb, cj, f)) => {
                            let from: &Block = if cb == b { &block } else { &out[cb] };
                            (
                                f * from.tau0[i][cj],
                                from.qd[i][cj],
                                std::array::from_fn(|s| f * from.rw[s][i][cj]),
                            )
                        }
                        None => (
                            scale * x(k * 6 + i) * 100.0,
                            x(k + i).abs(),
                            std::array::from_fn(|s| 0.1 * scale * x(k * 60 + s * 6 + i)),
                        ),
                    };
                    block.tau0[i][j] = tau0;
                    block.qd[i][j] = aqd;
                    for (s, v) in rw.into_iter().enumerate() {
                        block.rw[s][i][j] = v;
                    }
                }
            }
            out.push(block);
        }
        out
    }

    fn variants(width: usize, count: usize) -> PayloadVariants {
        let x = |k: usize| ((k * 7919) % 1000) as Real / 100.0 - 5.0;
        let alpha: Vec<[Real; LANES]> = (0..count.div_ceil(LANES) * width)
            .map(|k| std::array::from_fn(|l| x(k * LANES + l) * 50.0 / width.max(1) as Real))
            .collect();
        PayloadVariants {
            bare: industrial(),
            basis: Vec::new(),
            bounds: alpha_bounds(&alpha, width),
            alpha,
            width,
            count,
            kernel: None,
        }
    }

    fn bits(r: &Running) -> [[u64; LANES]; 6] {
        [
            r.min_tau,
            r.max_tau,
            r.peak_abs_tau,
            r.peak_at,
            r.sum_sq_tau,
            r.peak_power,
        ]
        .map(|x| x.map(Real::to_bits))
    }

    /// How many samples of `block` [`candidates`] keeps, over the actuators.
    fn kept(references: &[References; LEGS], block: &BlockView<'_>, v: &PayloadVariants) -> usize {
        let mut list = [0; BLOCK];
        (0..LEGS)
            .map(|i| match v.width {
                0 => candidates::<f64, 0>(block, i, &references[i], &v.bounds, &mut list),
                1 => candidates::<f64, 1>(block, i, &references[i], &v.bounds, &mut list),
                2 => candidates::<f64, 2>(block, i, &references[i], &v.bounds, &mut list),
                3 => candidates::<f64, 3>(block, i, &references[i], &v.bounds, &mut list),
                _ => candidates::<f64, 10>(block, i, &references[i], &v.bounds, &mut list),
            })
            .sum()
    }

    /// The update gives, bit for bit, what [`CaseEnvelope::add`]'s
    /// comparisons give adding each variant's efforts sample by sample
    /// (every sample through every statistic), while [`candidates`] leaves
    /// samples out.
    #[test]
    fn the_update_equals_each_variant_added_sample_by_sample() {
        let blocks = blocks();
        for width in [0, 1, 2, 3, 10] {
            let variants = variants(width, 19);
            let mut running = VariantEnvelopes::new(19).running;
            let mut references = [References::default(); LEGS];
            let mut expected = running.clone();
            let (mut samples, mut through) = (0, 0);
            for block in &blocks {
                samples += LEGS * block.len;
                through += kept(&references, &block.view(), &variants);
                flush(
                    Isa::Scalar,
                    &mut running,
                    &mut references,
                    &block.view(),
                    &variants,
                );
                for (gi, e) in expected.iter_mut().enumerate() {
                    let (g, i) = (gi / LEGS, gi % LEGS);
                    for l in 0..LANES {
                        for j in 0..block.len {
                            let mut t = block.tau0[i][j];
                            for s in 0..width {
                                t += block.rw[s][i][j] * variants.alpha[g * width + s][l];
                            }
                            let abs = t.abs();
                            if t < e.min_tau[l] {
                                e.min_tau[l] = t;
                            }
                            if t > e.max_tau[l] {
                                e.max_tau[l] = t;
                            }
                            if abs > e.peak_abs_tau[l] {
                                e.peak_abs_tau[l] = abs;
                                e.peak_at[l] = block.k[j];
                            }
                            e.sum_sq_tau[l] += abs * abs;
                            if abs * block.qd[i][j].abs() > e.peak_power[l] {
                                e.peak_power[l] = abs * block.qd[i][j].abs();
                            }
                        }
                    }
                }
                for (r, e) in running.iter().zip(&expected) {
                    assert_eq!(bits(r), bits(e), "width {width}");
                }
                // The peaks are set in the first block, and move after the
                // rise.
                let at = expected.iter().flat_map(|e| e.peak_at);
                let last = block.k[block.len - 1];
                assert!(at.clone().all(|k| k >= 0.0), "width {width}");
                if last >= 3.0 * BLOCK as Real {
                    assert!(at.clone().all(|k| k >= 2.5 * BLOCK as Real));
                }
            }
            assert!(
                through < samples && through > LEGS * BLOCK,
                "width {width}: {through} of {samples} samples kept"
            );
        }
    }

    /// Every unit this processor has gives the portable path's results bit
    /// for bit.
    #[test]
    fn every_instruction_set_equals_the_portable_update_bit_for_bit() {
        let blocks = blocks();
        let e = VariantEnvelopes::new(19);
        let isas: Vec<Isa> = [Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|i| i.available())
            .collect();
        for width in [0, 1, 2, 3, 10] {
            let variants = variants(width, 19);
            let mut portable = e.running.clone();
            let mut references = [References::default(); LEGS];
            for block in &blocks {
                flush(
                    Isa::Scalar,
                    &mut portable,
                    &mut references,
                    &block.view(),
                    &variants,
                );
            }
            assert_ne!(
                portable[0].min_tau.map(Real::to_bits),
                e.running[0].min_tau.map(Real::to_bits),
                "the blocks changed nothing"
            );
            for &isa in &isas {
                let mut lanes = e.running.clone();
                let mut references = [References::default(); LEGS];
                for block in &blocks {
                    flush(isa, &mut lanes, &mut references, &block.view(), &variants);
                }
                for (p, q) in portable.iter().zip(&lanes) {
                    assert_eq!(bits(p), bits(q), "{} at width {width}", isa.name());
                }
            }
        }
    }

    fn industrial() -> Robot {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("workloads/robots/industrial.toml");
        Robot::from_file(&path).expect("robot")
    }
}
