//! The run engine: a workload's plan computed chunk by chunk across
//! rayon's threads, reduced and handed to a sink in sample order a window
//! of chunks at a time, each window while the next computes, so that
//! memory stays flat however many samples there are and results are
//! identical whatever the threads and chunk size.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::dynamics::{
    actuator_efforts, actuator_space_model, efforts_over_accelerations, inverse_dynamics_with,
    CapacityModel, CapacitySample, RobotDynamics, Workspace,
};
use crate::envelope::{CaseEnvelope, Demand, Place};
use crate::exec::capacity::sweep_capacity;
use crate::exec::payload_sweep::{PayloadVariants, VariantEnvelopes};
use crate::exec::sink::{ChunkSink, RowBuilder, SinkError};
use crate::exec::stripes::{StripeEnvelope, StripeReducer, STRIPE_SAMPLES};
use crate::kinematics::robot_geometry_into;

use crate::kernel::KernelModel;
use crate::math::{Real, Vec3, LEGS};
use crate::model::Robot;
use crate::plan::{Chunk, Plan, Source};
use crate::state::{State, Status};
use crate::workload::{LoadCase, LoadKind, Workload};
use rayon::prelude::*;

use super::{BatchScratch, Progress};
use crate::kernel::Condition;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// Building or writing an output failed.
    #[error(transparent)]
    Output(SinkError),
    /// The run was asked to stop (Ctrl-C) before it finished; nothing was
    /// left under a final name.
    #[error("interrupted: no output was written (partial files were removed)")]
    Interrupted,
    /// The output folder could not be made.
    #[error("{}: cannot create the output folder: {error}", path.display())]
    OutputDir {
        /// The folder.
        path: PathBuf,
        /// What the system said.
        error: std::io::Error,
    },
}

/// What a chunk of samples gave, before reduction. Its per-sample records
/// (`time` to `demand`) are empty where the row builder wants none
/// ([`RowBuilder::wants_records`]) and the kernel computed every case:
/// the envelopes then come from the kernel's lanes.
#[derive(Debug)]
pub struct ChunkResult {
    /// Which samples.
    pub chunk: Chunk,
    /// Time of each sample (NaN for grid poses).
    pub time: Vec<Real>,
    /// Each sample's state (for grid poses: the pose at rest).
    pub states: Vec<[Real; 18]>,
    /// Jacobian condition number per sample, NaN where not computed (and
    /// for every sample unless the row builder wants them).
    pub condition: Vec<Real>,
    /// Status per sample and case of the job, sample-major.
    pub status: Vec<Status>,
    /// Demands per sample and case of the job, sample-major.
    pub demand: Vec<[Demand; LEGS]>,
    /// Partial envelopes of the chunk's blocks of [`REDUCTION_BLOCK`]
    /// samples, in order, one per case of the job in each; for a payload
    /// variant's piece, one entry for the whole piece (within a stripe,
    /// what its blocks merged give, bit for bit).
    pub blocks: Vec<Vec<CaseEnvelope>>,
    /// Per grid pose and `capacity` load of a sweep chunk, pose-major,
    /// when the sink wants them.
    pub capacity: Option<Vec<CapacitySample>>,
}

/// What a run computed: the plan and one envelope per case.
#[derive(Debug)]
pub struct RunSummary {
    /// The plan that was run.
    pub plan: Plan,
    /// Per case, in case order.
    pub envelopes: Vec<CaseEnvelope>,
    /// Files written, in the order written.
    pub files: Vec<PathBuf>,
}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder.
    pub out_dir: PathBuf,
    /// Samples per chunk.
    pub chunk: usize,
    /// Write `samples.parquet` (the workload's `output.samples` or the CLI's).
    pub samples: bool,
    /// Write `workspace.parquet` (and `capacity.parquet`) when the workload
    /// has sweeps (and capacity loads).
    pub workspace: bool,
    /// The run's finishing step runs the workload's simulations. The engine
    /// computes none; shard manifests record it, so that a merge finishes as
    /// the unsharded run would.
    pub simulations: bool,
    /// Checked between windows of chunks: once set, the run stops with
    /// [`RunError::Interrupted`] and removes its temporary files.
    pub stop: Option<Arc<AtomicBool>>,
}

fn demand_from(
    q: &[Real; LEGS],
    qd: &[Real; LEGS],
    lo: &[Real; LEGS],
    hi: &[Real; LEGS],
) -> [Demand; LEGS] {
    std::array::from_fn(|i| Demand {
        q: q[i],
        qd: qd[i],
        tau_lo: lo[i],
        tau_hi: hi[i],
    })
}

/// The state a load case puts on a grid pose (worst-case loads: the twist
/// only).
pub fn load_state(pose: &State, kind: &LoadKind) -> State {
    let m = load_motion(kind);
    let v = |k: usize| Vec3::new(m[k], m[k + 1], m[k + 2]);
    let mut s = *pose;
    (s.velocity, s.angular_velocity) = (v(0), v(3));
    (s.acceleration, s.angular_acceleration) = (v(6), v(9));
    s
}

/// The 12 twist and acceleration columns (`vx` .. `dwz`) a load case puts
/// on every grid pose.
pub fn load_motion(kind: &LoadKind) -> [Real; 12] {
    let mut m = [0.0; 12];
    match kind {
        LoadKind::Static => {}
        LoadKind::Motion {
            twist,
            acceleration,
        }
        | LoadKind::Capacity {
            twist,
            acceleration,
        } => {
            m[..6].copy_from_slice(twist);
            m[6..].copy_from_slice(acceleration);
        }
        LoadKind::WorstAcceleration { twist, .. } => m[..6].copy_from_slice(twist),
    }
    m
}

/// Per-thread buffers of the workers.
#[derive(Default)]
struct Scratch {
    ws: Workspace,
    batch: BatchScratch,
    /// A block's running envelopes of payload variants.
    variants: Option<VariantEnvelopes>,
}

/// Row `row` of the batch's results as demands.
fn batch_demand(batch: &BatchScratch, row: usize) -> [Demand; LEGS] {
    let o = &batch.out;
    std::array::from_fn(|i| Demand {
        q: o.q[i][row],
        qd: o.qd[i][row],
        tau_lo: o.tau[i][row],
        tau_hi: o.tau[i][row],
    })
}

/// What the row builder reads of a chunk's results
/// ([`RowBuilder::wants_records`], [`RowBuilder::wants_condition`]).
#[derive(Clone, Copy, Debug)]
struct Needs {
    records: bool,
    condition: bool,
}

/// Whether case `c` of a job with sweep loads `loads` (none for a
/// trajectory) goes through the batched kernel: every load but worst-case
/// accelerations, where the robot has a kernel.
fn batched_case(kernel: Option<&KernelModel>, loads: Option<&[LoadCase]>, c: usize) -> bool {
    kernel.is_some() && kernel_load(loads, c)
}

/// Whether the kernel computes case `c`'s load (every load but worst-case
/// accelerations; a trajectory's motion too).
fn kernel_load(loads: Option<&[LoadCase]>, c: usize) -> bool {
    !matches!(
        loads.map(|l| &l[c].kind),
        Some(LoadKind::WorstAcceleration { .. })
    )
}

/// Computes one chunk: its samples (trajectory samples or grid poses) are
/// made once, then each case is evaluated through the batched kernel
/// where the robot has one (6-UPS) and the load allows it (every load but
/// worst-case accelerations), through the scalar engine otherwise; and
/// reduced into the envelopes of its blocks.
fn compute_chunk(
    workload: &Workload,
    dynamics: &[RobotDynamics],
    plan: &Plan,
    chunk: Chunk,
    needs: Needs,
    scratch: &mut Scratch,
) -> ChunkResult {
    let job = &plan.jobs[chunk.job];
    let dynamics = &dynamics[job.payload];
    let kernel = dynamics.kernel();
    let loads = match job.source {
        Source::Trajectory(_) => None,
        Source::Workspace(i) => Some(workload.workspaces[i].loads.as_slice()),
    };
    if let Some(model) = kernel {
        if !needs.records && (0..job.cases).all(|c| batched_case(kernel, loads, c)) {
            return chunk_envelopes(workload, model, plan, chunk, &mut scratch.batch);
        }
    }
    let mut r = chunk_records(workload, dynamics, plan, chunk, needs, scratch);
    r.blocks = block_envelopes(plan, &r);
    r
}

/// Samples `start..start + n` of `source` into the batch's columns: a
/// trajectory's states, with their times; a sweep's grid poses, with its
/// loads (whose twist and acceleration each case fills in).
fn gather_samples<'w>(
    workload: &'w Workload,
    source: Source,
    start: u64,
    n: usize,
    batch: &mut BatchScratch,
) -> (Vec<Real>, Option<&'w Vec<LoadCase>>) {
    batch.resize(n);
    match source {
        Source::Trajectory(i) => {
            let trajectory = &workload.trajectories[i];
            let mut time = Vec::with_capacity(n);
            for (row, k) in (start..start + n as u64).enumerate() {
                let (t, state) = trajectory.sample(k as usize);
                time.push(t);
                batch.set(row, &state);
            }
            (time, None)
        }
        Source::Workspace(i) => {
            let sweep = &workload.workspaces[i];
            batch.set_poses(sweep, start, n);
            (Vec::new(), Some(&sweep.loads))
        }
    }
}

/// A chunk whose every case the kernel computes, without records: the
/// samples go straight into the kernel's columns and each case's block
/// envelopes come from its lanes ([`KernelModel::inverse_envelopes`]), equal
/// to [`block_envelopes`] of the records bit for bit.
fn chunk_envelopes(
    workload: &Workload,
    model: &KernelModel,
    plan: &Plan,
    chunk: Chunk,
    batch: &mut BatchScratch,
) -> ChunkResult {
    let job = &plan.jobs[chunk.job];
    let n = chunk.len;
    let (time, loads) = gather_samples(workload, job.source, chunk.start, n, batch);
    let mut cases: Vec<Vec<CaseEnvelope>> = Vec::with_capacity(job.cases);
    for c in 0..job.cases {
        if let Some(loads) = loads {
            for (j, &x) in load_motion(&loads[c].kind).iter().enumerate() {
                batch.fill_column(6 + j, x);
            }
        }
        let mut blocks = Vec::with_capacity(n.div_ceil(REDUCTION_BLOCK));
        let times = loads.is_none().then_some(time.as_slice());
        batch.envelopes(model, times, REDUCTION_BLOCK, &mut blocks);
        cases.push(blocks);
    }
    let blocks = (0..n.div_ceil(REDUCTION_BLOCK))
        .map(|b| cases.iter().map(|blocks| blocks[b].clone()).collect())
        .collect();
    ChunkResult {
        chunk,
        time: Vec::new(),
        states: Vec::new(),
        condition: Vec::new(),
        status: Vec::new(),
        demand: Vec::new(),
        blocks,
        capacity: None,
    }
}

/// Payload variants of one source computed together: the jobs `jobs` (in
/// plan order) differ only in their payload, and `variants` holds those
/// payloads, in the same order, in the basis of every payload of the
/// workload (so that a job's envelopes do not depend on which jobs share
/// its group: a shard cut between them changes nothing).
struct VariantGroup {
    jobs: Vec<usize>,
    variants: PayloadVariants,
}

/// The jobs a worker computes at once over samples `start..start + len`:
/// one job, through [`compute_chunk`], or a group of payload variants,
/// through [`variant_chunk`].
#[derive(Clone, Copy)]
struct Work<'a> {
    jobs: &'a [usize],
    variants: Option<&'a PayloadVariants>,
    start: u64,
    len: usize,
}

/// Most payload variants computed together: the shared part is computed
/// once a group, and a piece's results (an envelope per variant and case)
/// stay small.
const VARIANT_GROUP: usize = 256;

/// Sample ranges of `ranges`, each with the jobs computed with it: the
/// ranges of the payload variants of one source over the same samples
/// grouped (at most [`VARIANT_GROUP`] a group) where `all` is given (the
/// run keeps no records and the robot has a kernel) and every case of the
/// source goes through the kernel; alone otherwise. In order of their
/// first job.
fn group_ranges(
    workload: &Workload,
    plan: &Plan,
    ranges: &[SampleRange],
    all: Option<&PayloadVariants>,
) -> Vec<(SampleRange, Option<VariantGroup>)> {
    // In order of their first job: a range alone (`None`), or a group's
    // range and its jobs.
    let mut out: Vec<(SampleRange, Option<Vec<usize>>)> = Vec::new();
    for r in ranges {
        let job = &plan.jobs[r.job];
        let loads = match job.source {
            Source::Trajectory(_) => None,
            Source::Workspace(i) => Some(workload.workspaces[i].loads.as_slice()),
        };
        if all.is_none() || !(0..job.cases).all(|c| kernel_load(loads, c)) {
            out.push((*r, None));
            continue;
        }
        let joins = |(g, jobs): &(SampleRange, Option<Vec<usize>>)| {
            jobs.as_ref().is_some_and(|jobs| jobs.len() < VARIANT_GROUP)
                && plan.jobs[g.job].source == job.source
                && (g.start, g.end) == (r.start, r.end)
        };
        match out.iter_mut().find(|entry| joins(entry)) {
            Some((_, Some(jobs))) => jobs.push(r.job),
            _ => out.push((*r, Some(vec![r.job]))),
        }
    }
    out.into_iter()
        .map(|(range, jobs)| {
            let group = jobs.zip(all).map(|(jobs, all)| {
                let payloads: Vec<usize> = jobs.iter().map(|&j| plan.jobs[j].payload).collect();
                VariantGroup {
                    variants: all.subset(&payloads),
                    jobs,
                }
            });
            (range, group)
        })
        .collect()
}

/// The same samples of every job of a variant group, at most a stripe:
/// the samples are made once, and per case the payload sweep gives every
/// variant's envelope over them (`tau_0 + J_p^T Y pi_v`,
/// `exec::payload_sweep`), equal to each job's own through the kernel to
/// rounding (within 1e-12 of the peak), its statuses, rates and strokes
/// the same. Each job's result is one envelope for the whole piece, which is
/// what its blocks' envelopes merged in order make bit for bit (the sums
/// of squares are taken block by block, [`VariantEnvelopes::end_block`]):
/// the extremes run over the piece, so that few samples need the
/// variants' comparisons.
fn variant_chunk(
    workload: &Workload,
    plan: &Plan,
    work: Work<'_>,
    variants: &PayloadVariants,
    scratch: &mut Scratch,
) -> Vec<ChunkResult> {
    let first = &plan.jobs[work.jobs[0]];
    let n = work.len;
    let Scratch { ws, batch, .. } = scratch;
    let (time, loads) = gather_samples(workload, first.source, work.start, n, batch);
    let mut results: Vec<ChunkResult> = work
        .jobs
        .iter()
        .map(|&job| ChunkResult {
            chunk: Chunk {
                job,
                start: work.start,
                len: n,
            },
            time: Vec::new(),
            states: Vec::new(),
            condition: Vec::new(),
            status: Vec::new(),
            demand: Vec::new(),
            blocks: vec![Vec::with_capacity(first.cases)],
            capacity: None,
        })
        .collect();
    let acc = scratch
        .variants
        .get_or_insert_with(|| VariantEnvelopes::new(variants.len()));
    for c in 0..first.cases {
        if let Some(loads) = loads {
            for (j, &x) in load_motion(&loads[c].kind).iter().enumerate() {
                batch.fill_column(6 + j, x);
            }
        }
        let columns = batch.columns();
        acc.reset(variants.len());
        for rows in (0..n).step_by(REDUCTION_BLOCK) {
            let rows = rows..(rows + REDUCTION_BLOCK).min(n);
            let k0 = work.start + rows.start as u64;
            acc.add_columns(variants, ws, k0, columns.map(|x| &x[rows.clone()]));
            acc.end_block(variants);
        }
        let place = |k: u64| {
            let row = (k - work.start) as usize;
            Place {
                t: time.get(row).copied().unwrap_or(Real::NAN),
                pose: std::array::from_fn(|j| columns[j][row]),
            }
        };
        for (v, r) in results.iter_mut().enumerate() {
            r.blocks[0].push(acc.envelope(variants, v, place));
        }
    }
    results
}

/// A chunk with every sample's records, for the row builder.
fn chunk_records(
    workload: &Workload,
    dynamics: &RobotDynamics,
    plan: &Plan,
    chunk: Chunk,
    needs: Needs,
    scratch: &mut Scratch,
) -> ChunkResult {
    let job = &plan.jobs[chunk.job];
    let robot = dynamics.robot();
    let kernel = dynamics.kernel();
    let Scratch { ws, batch, .. } = scratch;
    let n = chunk.len;
    let cases = job.cases;
    let mut r = ChunkResult {
        chunk,
        time: Vec::with_capacity(n),
        states: Vec::with_capacity(n),
        condition: vec![Real::NAN; n],
        status: vec![Status::Ok; n * cases],
        demand: vec![[Demand::default(); LEGS]; n * cases],
        blocks: Vec::new(),
        capacity: None,
    };
    let samples = chunk.start..chunk.start + n as u64;
    // A trajectory's one case is its own motion; a sweep's are its loads.
    let loads = match job.source {
        Source::Trajectory(i) => {
            let trajectory = &workload.trajectories[i];
            for k in samples {
                let (t, state) = trajectory.sample(k as usize);
                r.time.push(t);
                r.states.push(state.to_array());
            }
            None
        }
        Source::Workspace(i) => {
            let sweep = &workload.workspaces[i];
            let mut cursor = sweep.cursor(chunk.start);
            for _ in samples {
                r.time.push(Real::NAN);
                r.states.push(cursor.state_columns());
                cursor.advance();
            }
            Some(&sweep.loads)
        }
    };
    let kind = |c: usize| loads.map(|l| &l[c].kind);
    let batched = |c: usize| batched_case(kernel, loads.map(Vec::as_slice), c);
    // Not wanted counts as known: nothing computes it.
    let mut condition_known = !needs.condition;
    if let Some(model) = kernel {
        batch.resize(n);
        // The poses are the same for every load; a load's twist and
        // acceleration are the same at every pose (`load_state`).
        batch.set_columns(&r.states, 0..6);
        for c in (0..cases).filter(|&c| batched(c)) {
            match kind(c) {
                None => batch.set_columns(&r.states, 6..18),
                Some(k) => {
                    let motion = load_motion(k);
                    for (j, &x) in motion.iter().enumerate() {
                        batch.fill_column(6 + j, x);
                    }
                }
            }
            // Only sweeps write the condition number, once per pose.
            let wanted = loads.is_some() && !condition_known;
            batch.run(
                model,
                if wanted {
                    Condition::Exact
                } else {
                    Condition::Omitted
                },
            );
            for s in 0..n {
                r.status[s * cases + c] = batch.out.status[s];
                r.demand[s * cases + c] = batch_demand(batch, s);
            }
            if wanted {
                r.condition.copy_from_slice(&batch.out.condition[..n]);
                condition_known = true;
            }
        }
    }
    if (0..cases).all(batched) {
        return r;
    }
    for (s, x) in r.states.iter().enumerate() {
        let state = State::from_array(x);
        let Some(loads) = loads else {
            // A trajectory on a robot without a kernel.
            let out = inverse_dynamics_with(robot, ws, &state);
            if out.status == Status::Ok {
                r.condition[s] = ws.geometry.condition;
            }
            r.status[s] = out.status;
            r.demand[s] = demand_from(&out.q, &out.qd, &out.tau, &out.tau);
            continue;
        };
        if kernel.is_some() {
            // What the kernel left: worst-case accelerations, from its
            // actuator-space model.
            for c in (0..cases).filter(|&c| !batched(c)) {
                let kind = &loads[c].kind;
                let LoadKind::WorstAcceleration {
                    linear, angular, ..
                } = kind
                else {
                    continue;
                };
                let k = s * cases + c;
                let asked = if condition_known {
                    Condition::Omitted
                } else {
                    Condition::Exact
                };
                let condition;
                (r.status[k], r.demand[k], condition) = worst_case_load(
                    dynamics,
                    ws,
                    &load_state(&state, kind),
                    (*linear, *angular),
                    asked,
                );
                if !condition_known {
                    r.condition[s] = condition;
                }
            }
            continue;
        }
        let mut q = [Real::NAN; LEGS];
        let geometry = robot_geometry_into(robot, &state, &mut ws.geometry, &mut q);
        if !condition_known {
            r.condition[s] = match geometry {
                Ok(()) => ws.geometry.condition,
                Err(_) => Real::NAN,
            };
        }
        for c in (0..cases).filter(|&c| !batched(c)) {
            let k = s * cases + c;
            (r.status[k], r.demand[k]) = match geometry {
                Ok(()) => evaluate_load(robot, ws, &state, &q, &loads[c].kind),
                Err(status) => {
                    let nan = [Real::NAN; LEGS];
                    (status, demand_from(&q, &nan, &nan, &nan))
                }
            };
        }
    }
    r
}

/// A worst-case-acceleration load at the pose and twist of `s`, from the
/// actuator-space model of `dynamics`. Also returns the pose's condition
/// number as `condition` asks (NaN where the load has no efforts).
fn worst_case_load(
    dynamics: &RobotDynamics,
    ws: &mut Workspace,
    s: &State,
    (linear, angular): (Real, Real),
    condition: Condition,
) -> (Status, [Demand; LEGS], Real) {
    let nan = [Real::NAN; LEGS];
    match dynamics.worst_case_efforts(ws, s, linear, angular, condition) {
        Ok((lo, hi, m)) if lo.iter().chain(&hi).all(|x| x.is_finite()) => {
            (Status::Ok, demand_from(&m.q, &m.qd, &lo, &hi), m.condition)
        }
        Ok((_, _, m)) => (
            Status::NonFinite,
            demand_from(&m.q, &nan, &nan, &nan),
            Real::NAN,
        ),
        Err(u) => (u.status, demand_from(&u.q, &nan, &nan, &nan), Real::NAN),
    }
}

/// One load case at a grid pose whose geometry is in `ws`.
fn evaluate_load(
    robot: &Robot,
    ws: &Workspace,
    pose: &State,
    q: &[Real; LEGS],
    kind: &LoadKind,
) -> (Status, [Demand; LEGS]) {
    let s = load_state(pose, kind);
    let (lo, hi, qd) = match kind {
        LoadKind::WorstAcceleration {
            linear, angular, ..
        } => {
            let (inertia, bias) = actuator_space_model(robot, &ws.geometry, &s);
            let (lo, hi) = efforts_over_accelerations(&inertia, &bias, *linear, *angular);
            (lo, hi, ws.geometry.joint_rates(robot, &s))
        }
        LoadKind::Static | LoadKind::Motion { .. } | LoadKind::Capacity { .. } => {
            let (tau, qd) = actuator_efforts(robot, &ws.geometry, &s);
            (tau, tau, qd)
        }
    };
    if lo.iter().chain(&hi).chain(&qd).all(|x| x.is_finite()) {
        (Status::Ok, demand_from(q, &qd, &lo, &hi))
    } else {
        let nan = [Real::NAN; LEGS];
        (Status::NonFinite, demand_from(q, &nan, &nan, &nan))
    }
}

/// Creates an output folder (and its parents).
pub fn create_out_dir(dir: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|error| RunError::OutputDir {
        path: dir.to_path_buf(),
        error,
    })
}

/// Consecutive samples `start..end` of one job of a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleRange {
    /// Job index.
    pub job: usize,
    /// First sample; a multiple of [`REDUCTION_BLOCK`].
    pub start: u64,
    /// One past the last sample.
    pub end: u64,
}

impl SampleRange {
    /// Every sample of every job of `plan`, in job order.
    pub fn whole_plan(plan: &Plan) -> Vec<SampleRange> {
        plan.jobs
            .iter()
            .enumerate()
            .map(|(job, j)| SampleRange {
                job,
                start: 0,
                end: j.samples,
            })
            .collect()
    }
}

thread_local! {
    /// Each thread's chunk buffers, kept from chunk to chunk and run to run:
    /// `map_init` would build them anew for every piece of work rayon
    /// splits off, and sizing them (zeroed) cost 66 instructions a pose of
    /// an envelope-only sweep's 1,200.
    static THREAD_SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Computes the samples of `ranges` (in order) chunk by chunk, hands their
/// rows (from `rows`, built on the workers) to `sink` in sample order and
/// every stripe of envelopes to `on_stripe` as soon as its last block is
/// in, each job's in stripe order (the jobs of a source's payload
/// variants, computed together, interleave). Ranges must start on a block
/// boundary, so that blocks, and so sums, are those of the whole run.
#[allow(clippy::too_many_arguments)]
pub fn run_ranges<B: RowBuilder, S: ChunkSink<Rows = B::Rows>>(
    workload: &Workload,
    plan: &Plan,
    options: &RunOptions,
    ranges: &[SampleRange],
    rows: &B,
    sink: &mut S,
    on_stripe: &mut (dyn FnMut(StripeEnvelope) + Send),
    progress: Progress<'_>,
) -> Result<(), RunError> {
    let robots: Vec<Robot> = workload
        .payloads
        .iter()
        .map(|p| workload.robot.with_payload(p.body))
        .collect();
    let dynamics: Vec<RobotDynamics> = robots.iter().map(RobotDynamics::new).collect();
    let capacity_wanted = rows.wants_capacity();
    let needs = Needs {
        // Capacity rows read the chunk's poses.
        records: rows.wants_records() || capacity_wanted,
        condition: rows.wants_condition(),
    };
    let capacity_models: Vec<CapacityModel> = if capacity_wanted {
        robots.iter().map(CapacityModel::new).collect()
    } else {
        Vec::new()
    };
    // Payload variants of a source go through the payload sweep together
    // where the run keeps no records (and so wants no condition numbers).
    let all_variants = (workload.payloads.len() > 1 && !needs.records && !needs.condition)
        .then(|| {
            let payloads: Vec<_> = workload.payloads.iter().map(|p| p.body).collect();
            PayloadVariants::new(&workload.robot, &payloads)
        })
        .filter(PayloadVariants::batched);
    let groups = group_ranges(workload, plan, ranges, all_variants.as_ref());
    let window = rayon::current_num_threads().max(1) * 16;
    // Whole blocks per chunk: the sums then depend on the block size
    // alone, never on the chunk size or the threads.
    let chunk = options.chunk.max(1).div_ceil(REDUCTION_BLOCK) * REDUCTION_BLOCK;
    let mut works = groups.iter().flat_map(|(r, group)| {
        let (jobs, variants) = match group {
            Some(g) => (g.jobs.as_slice(), Some(&g.variants)),
            None => (std::slice::from_ref(&r.job), None),
        };
        // A group's pieces end at the stripes' ends.
        let grouped = variants.is_some();
        let piece = move |start: u64| match grouped {
            true => (start / STRIPE_SAMPLES + 1) * STRIPE_SAMPLES,
            false => start + chunk as u64,
        };
        std::iter::successors(Some(r.start), move |&s| {
            Some(piece(s)).filter(|&e| e < r.end)
        })
        .filter(move |&s| s < r.end)
        .map(move |start| Work {
            jobs,
            variants,
            start,
            len: (piece(start).min(r.end) - start) as usize,
        })
    });
    let capacity_models = &capacity_models;
    let evaluate = |scratch: &mut Scratch, work: Work<'_>| {
        let results = match work.variants {
            Some(variants) => variant_chunk(workload, plan, work, variants, scratch),
            None => {
                let chunk = Chunk {
                    job: work.jobs[0],
                    start: work.start,
                    len: work.len,
                };
                let mut r = compute_chunk(workload, &dynamics, plan, chunk, needs, scratch);
                if capacity_wanted && matches!(plan.jobs[chunk.job].source, Source::Workspace(_)) {
                    r.capacity = Some(sweep_capacity(
                        workload,
                        plan,
                        chunk,
                        capacity_models,
                        &mut scratch.ws,
                    ));
                }
                vec![r]
            }
        };
        progress((work.len * work.jobs.len()) as u64);
        results
            .into_iter()
            .map(|r| {
                let chunk_rows = rows.rows(&r)?;
                Ok((r, chunk_rows))
            })
            .collect::<Result<Vec<_>, SinkError>>()
    };
    let compute = |batch: Vec<Work<'_>>| -> Result<Vec<Computed<B::Rows>>, SinkError> {
        let done: Vec<Vec<Computed<B::Rows>>> = batch
            .into_par_iter()
            .map(|work| {
                THREAD_SCRATCH.with(|cell| match cell.try_borrow_mut() {
                    Ok(mut scratch) => evaluate(&mut scratch, work),
                    // This thread is already inside a chunk (rayon ran
                    // another one while it waited): buffers of its own.
                    Err(_) => evaluate(&mut Scratch::default(), work),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(done.into_iter().flatten().collect())
    };
    // Each window is consumed (its rows written, their column chunks
    // encoded) while the next computes, both on the caller's pool: one
    // pool for all the work, so that `--threads` counts every thread.
    let mut consumer = Consumer::new(plan);
    let mut previous: Option<Vec<Computed<B::Rows>>> = None;
    loop {
        if stopped(options) {
            // What was computed is kept (a checkpointed run's segments).
            if let Some(results) = previous.take() {
                consumer.window(results, sink, on_stripe)?;
            }
            return Err(RunError::Interrupted);
        }
        let batch: Vec<Work<'_>> = works.by_ref().take(window).collect();
        let (computed, consumed) = rayon::join(
            || (!batch.is_empty()).then(|| compute(batch)),
            || match previous.take() {
                Some(results) => consumer.window(results, sink, on_stripe),
                None => Ok(()),
            },
        );
        consumed?;
        match computed {
            Some(results) => previous = Some(results.map_err(RunError::Output)?),
            None => break,
        }
    }
    consumer.finish(on_stripe);
    Ok(())
}

/// A chunk's results and the rows built from them.
type Computed<R> = (ChunkResult, Option<R>);

/// Reduces windows of computed chunks in order, a window at a time:
/// blocks into stripes (to `on_stripe`), rows into the sink.
struct Consumer {
    reducer: StripeReducer,
}

impl Consumer {
    fn new(plan: &Plan) -> Self {
        Self {
            reducer: StripeReducer::new(plan),
        }
    }

    /// The next window's blocks into stripes, its rows into `sink`.
    fn window<S: ChunkSink>(
        &mut self,
        results: Vec<Computed<S::Rows>>,
        sink: &mut S,
        on_stripe: &mut (dyn FnMut(StripeEnvelope) + Send),
    ) -> Result<(), RunError> {
        for (result, chunk_rows) in results {
            let chunk = result.chunk;
            let chunk_end = chunk.start + chunk.len as u64;
            for (b, block) in result.blocks.iter().enumerate() {
                let start = chunk.start + (b * REDUCTION_BLOCK) as u64;
                // The last entry reaches the chunk's end (a variant piece's
                // one entry is the whole piece).
                let end = if b + 1 == result.blocks.len() {
                    chunk_end
                } else {
                    start + REDUCTION_BLOCK as u64
                };
                if let Some(stripe) = self.reducer.add_block(chunk.job, start, end, block) {
                    on_stripe(stripe);
                }
            }
            if let Some(r) = chunk_rows {
                sink.write(r).map_err(RunError::Output)?;
            }
        }
        Ok(())
    }

    /// The stripes still open, in order.
    fn finish(self, on_stripe: &mut (dyn FnMut(StripeEnvelope) + Send)) {
        for stripe in self.reducer.finish() {
            on_stripe(stripe);
        }
    }
}

fn stopped(options: &RunOptions) -> bool {
    options
        .stop
        .as_ref()
        .is_some_and(|s| s.load(Ordering::Relaxed))
}

/// Samples per reduction block: envelopes are reduced sample by sample
/// within a block (by the workers) and block by block in order (by the
/// consumer). Chunks hold whole blocks.
pub const REDUCTION_BLOCK: usize = 256;

/// The envelopes of each block of a chunk, one per case of its job.
fn block_envelopes(plan: &Plan, result: &ChunkResult) -> Vec<Vec<CaseEnvelope>> {
    let job = &plan.jobs[result.chunk.job];
    let n = result.time.len();
    (0..n)
        .step_by(REDUCTION_BLOCK)
        .map(|start| {
            let mut block = vec![CaseEnvelope::default(); job.cases];
            for s in start..(start + REDUCTION_BLOCK).min(n) {
                let mut pose = [0.0; 6];
                pose.copy_from_slice(&result.states[s][..6]);
                let place = Place {
                    t: result.time[s],
                    pose,
                };
                for (c, e) in block.iter_mut().enumerate() {
                    let k = s * job.cases + c;
                    e.add(result.status[k], &result.demand[k], &place);
                }
            }
            block
        })
        .collect()
}

/// The default output folder of a workload: `results/<name>/`.
pub fn default_out_dir(workload: &Workload) -> PathBuf {
    Path::new("results").join(&workload.name)
}
