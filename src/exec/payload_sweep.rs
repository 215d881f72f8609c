//! Payload sweeps: many payload variants of one motion (a trajectory, or
//! the grid poses of a sweep under one load) evaluated together. Per
//! sample, what does not depend on the payload (geometry, joint rates, the
//! efforts without payload `tau_0`, the 6x10 regressor `J_p^T Y`) is
//! computed once; each variant's efforts are `tau_0 + J_p^T Y pi_v` (see
//! `dynamics::payload_regressor`), reduced into its envelope at once.
//! For 6-UPS robots the shared part comes from the batched kernel, a block
//! of samples at a time: `tau_0` from the robot without payload, and
//! `J_p^T Y w` for each direction `w` the variants span from the same
//! robot carrying `w` (eq. 16 is affine in the carried body's parameters,
//! so the difference of the two efforts is `J_p^T Y w` exactly, short of
//! rounding); the MDH chains and the regressor give it otherwise.
//! The shared part of a block of samples is kept, then each variant runs
//! over the block with its statistics in registers, written once over
//! [`Lanes`] and run with the unit `PARDYN_ISA` or the processor gives
//! ([`Isa::configured`]); nothing is allocated per sample.

use nalgebra::{DMatrix, SVector};
use rayon::prelude::*;

use crate::dynamics::payload_regressor::{inertial_parameters, wrench_regressor, Regressor};
use crate::dynamics::{actuator_efforts, moves_within_dof, Workspace};
use crate::envelope::{ActuatorEnvelope, CaseEnvelope, Place};
use crate::exec::REDUCTION_BLOCK;
use crate::kernel::{Condition, KernelModel, KernelOutput};
use crate::kinematics::robot_geometry_into;
#[cfg(target_arch = "x86_64")]
use crate::lanes::{F64x4, F64x8};
use crate::lanes::{Isa, Lanes};
use crate::math::{Mat3, Real, Vec3, LEGS};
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
    /// coordinate s of group g's variants (zero past the last variant).
    /// `width` is the rank, or 10 padded with zeros above 3, so that the
    /// products have a constant length.
    alpha: Vec<[Real; LANES]>,
    width: usize,
    count: usize,
    /// The kernel's forms, for 6-UPS robots.
    kernels: Option<PayloadKernels>,
}

/// The robot without payload and, per basis direction `w_s`, the robot
/// carrying `c_s w_s` in the kernel's form; `c_s` is the variants' largest
/// coordinate along `w_s`, so that the two robots' efforts differ by as
/// much as a real payload's and the difference keeps its digits.
#[derive(Clone, Debug)]
struct PayloadKernels {
    bare: KernelModel,
    loaded: Vec<(KernelModel, Real)>,
    isa: Isa,
}

impl PayloadKernels {
    fn new(
        bare: &Robot,
        basis: &[[Real; 10]],
        alpha: &[[Real; LANES]],
        width: usize,
    ) -> Option<Self> {
        let kernel = KernelModel::new(bare)?;
        let mut loaded = Vec::with_capacity(basis.len());
        for (s, w) in basis.iter().enumerate() {
            let c = alpha
                .iter()
                .skip(s)
                .step_by(width.max(1))
                .flatten()
                .fold(0.0, |m: Real, a| m.max(a.abs()));
            let c = if c > 0.0 && c.is_finite() { c } else { 1.0 };
            let mut robot = bare.clone();
            let p = w.map(|x| x * c);
            let carried = &mut robot.carried;
            carried.mass += p[0];
            carried.first_moment += Vec3::new(p[1], p[2], p[3]);
            carried.inertia += Mat3::new(p[4], p[5], p[6], p[5], p[7], p[8], p[6], p[8], p[9]);
            loaded.push((KernelModel::new(&robot)?, c));
        }
        Some(Self {
            bare: kernel,
            loaded,
            isa: Isa::configured(),
        })
    }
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
        let mut alpha = vec![[0.0; LANES]; width * params.len().div_ceil(LANES)];
        for (v, p) in params.iter().enumerate() {
            for (s, w) in basis.iter().enumerate() {
                alpha[v / LANES * width + s][v % LANES] = w.iter().zip(p).map(|(a, b)| a * b).sum();
            }
        }
        let bare = robot.with_payload(None);
        let kernels = PayloadKernels::new(&bare, &basis, &alpha, width);
        Self {
            bare,
            basis,
            alpha,
            width,
            count: payloads.len(),
            kernels,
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

/// What a sample gives every variant: `tau_0`, `|qd|` and `R W`.
#[derive(Clone, Copy, Debug)]
struct Shared {
    k: Real,
    tau0: [Real; LEGS],
    aqd: [Real; LEGS],
    /// Column s of `R W` (the first `rank` are used).
    rw: [[Real; LEGS]; 10],
}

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
const BLOCK: usize = 32;

/// Running envelopes of every variant of a sweep. What does not depend on
/// the payload (status counts, speeds, stroke used) is kept once; the
/// variants are updated a block of samples at a time, each variant over
/// the block in sample order, so every sum is taken in sample order.
#[derive(Clone, Debug)]
pub struct VariantEnvelopes {
    /// Entry `g * LEGS + i`: actuator i of variant group g.
    running: Vec<Running>,
    counts: [u64; 7],
    peak_abs_qd: [Real; LEGS],
    q_min: [Real; LEGS],
    q_max: [Real; LEGS],
    block: Vec<Shared>,
    /// The lanes the variants are updated with, chosen when the envelopes
    /// are made (reading `PARDYN_ISA` allocates).
    isa: Isa,
    /// Samples waiting for the kernel (6-UPS robots): state columns and
    /// sample numbers of the first `pending` slots.
    states: Box<[[Real; BLOCK]; 18]>,
    numbers: [u64; BLOCK],
    pending: usize,
    bare: KernelOutput,
    loaded: KernelOutput,
}

impl VariantEnvelopes {
    /// Empty envelopes for `variants` variants.
    pub fn new(variants: usize) -> Self {
        let e = ActuatorEnvelope::default();
        let r = Running {
            min_tau: [e.min_tau; LANES],
            max_tau: [e.max_tau; LANES],
            peak_abs_tau: [e.peak_abs_tau; LANES],
            peak_at: [-1.0; LANES],
            sum_sq_tau: [e.sum_sq_tau; LANES],
            peak_power: [e.peak_power; LANES],
        };
        Self {
            running: vec![r; variants.div_ceil(LANES) * LEGS],
            counts: [0; 7],
            peak_abs_qd: [e.peak_abs_qd; LEGS],
            q_min: [e.q_min; LEGS],
            q_max: [e.q_max; LEGS],
            block: Vec::with_capacity(BLOCK),
            isa: Isa::configured(),
            states: Box::new([[0.0; BLOCK]; 18]),
            numbers: [0; BLOCK],
            pending: 0,
            bare: KernelOutput::with_capacity(BLOCK),
            loaded: KernelOutput::with_capacity(BLOCK),
        }
    }

    /// Adds sample `k` at `state` for every variant: the same statistics as
    /// [`CaseEnvelope::add`] on each variant's own inverse dynamics.
    pub fn add(&mut self, variants: &PayloadVariants, ws: &mut Workspace, k: u64, state: &State) {
        if let Some(kernels) = &variants.kernels {
            for (column, x) in self.states.iter_mut().zip(state.to_array()) {
                column[self.pending] = x;
            }
            self.numbers[self.pending] = k;
            self.pending += 1;
            if self.pending == BLOCK {
                self.run_pending(kernels);
                self.flush(variants);
            }
            return;
        }
        let status = self.sample(variants, ws, k, state);
        self.counts[status as usize] += 1;
        if self.block.len() == BLOCK {
            self.flush(variants);
        }
    }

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
        let mut rw = [[0.0; LEGS]; 10];
        if variants.basis.len() <= 3 {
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
        let aqd: [Real; LEGS] = std::array::from_fn(|i| qd[i].abs());
        for i in 0..LEGS {
            self.peak_abs_qd[i] = self.peak_abs_qd[i].max(aqd[i]);
            self.q_min[i] = self.q_min[i].min(q[i]);
            self.q_max[i] = self.q_max[i].max(q[i]);
        }
        self.block.push(Shared {
            k: k as Real,
            tau0,
            aqd,
            rw,
        });
        Status::Ok
    }

    /// The shared part of the pending samples from the kernel: `tau_0`,
    /// rates and strokes from the robot without payload, column s of `R W`
    /// from the robot carrying `c_s w_s`, less `tau_0`, over `c_s`.
    fn run_pending(&mut self, kernels: &PayloadKernels) {
        let n = std::mem::take(&mut self.pending);
        let columns = self.states.each_ref().map(|c| &c[..n]);
        kernels
            .bare
            .inverse_with(kernels.isa, columns, Condition::Omitted, &mut self.bare);
        let bare = &self.bare;
        let mut rw = [[[0.0; LEGS]; 10]; BLOCK];
        for (s, (model, c)) in kernels.loaded.iter().enumerate() {
            model.inverse_with(kernels.isa, columns, Condition::Omitted, &mut self.loaded);
            let loaded = &self.loaded;
            for (j, rw) in rw.iter_mut().take(n).enumerate() {
                rw[s] = std::array::from_fn(|i| (loaded.tau[i][j] - bare.tau[i][j]) / c);
            }
        }
        for (j, rw) in rw.iter().take(n).enumerate() {
            let mut status = bare.status[j];
            if status == Status::Ok && !rw.iter().flatten().all(|x| x.is_finite()) {
                status = Status::NonFinite;
            }
            self.counts[status as usize] += 1;
            if status != Status::Ok {
                continue;
            }
            let aqd: [Real; LEGS] = std::array::from_fn(|i| bare.qd[i][j].abs());
            for (i, a) in aqd.iter().enumerate() {
                self.peak_abs_qd[i] = self.peak_abs_qd[i].max(*a);
                self.q_min[i] = self.q_min[i].min(bare.q[i][j]);
                self.q_max[i] = self.q_max[i].max(bare.q[i][j]);
            }
            self.block.push(Shared {
                k: self.numbers[j] as Real,
                tau0: std::array::from_fn(|i| bare.tau[i][j]),
                aqd,
                rw: *rw,
            });
        }
    }

    /// Brings every variant up to date with the block's samples.
    fn flush(&mut self, variants: &PayloadVariants) {
        flush(self.isa, &mut self.running, &self.block, variants);
        self.block.clear();
    }

    /// Variant `v`'s envelope; `place` gives where sample `k` is.
    pub fn envelope(
        &mut self,
        variants: &PayloadVariants,
        v: usize,
        place: impl Fn(u64) -> Place,
    ) -> CaseEnvelope {
        if let Some(kernels) = &variants.kernels {
            self.run_pending(kernels);
        }
        self.flush(variants);
        let mut e = CaseEnvelope {
            counts: self.counts,
            ..CaseEnvelope::default()
        };
        if self.counts[Status::Ok as usize] == 0 {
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
                sum_sq_tau: r.sum_sq_tau[l],
                peak_abs_qd: self.peak_abs_qd[i],
                peak_power: r.peak_power[l],
                q_min: self.q_min[i],
                q_max: self.q_max[i],
            };
        }
        e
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
        .map_init(Workspace::default, |ws, b| {
            let mut acc = VariantEnvelopes::new(variants.len());
            for k in b * block..((b + 1) * block).min(n) {
                let (_, state) = motion(k);
                acc.add(variants, ws, k, &state);
            }
            (0..variants.len())
                .map(|v| acc.envelope(variants, v, |k| motion(k).0))
                .collect()
        })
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
/// in the same order (no fused multiply-adds), so every unit gives the same
/// bits.
fn flush(isa: Isa, running: &mut [Running], block: &[Shared], variants: &PayloadVariants) {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `available` checked the CPU's features.
        Isa::Avx512 if isa.available() => unsafe { flush_avx512(running, block, variants) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Isa::Avx2 if isa.available() => unsafe { flush_avx2(running, block, variants) },
        _ => flush_width::<f64>(running, block, variants),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn flush_avx512(running: &mut [Running], block: &[Shared], variants: &PayloadVariants) {
    flush_width::<F64x8>(running, block, variants)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn flush_avx2(running: &mut [Running], block: &[Shared], variants: &PayloadVariants) {
    flush_width::<F64x4>(running, block, variants)
}

/// [`update`] at the variants' width, a constant so that the products
/// unroll.
#[inline(always)]
fn flush_width<L: Lanes>(running: &mut [Running], block: &[Shared], variants: &PayloadVariants) {
    match variants.width {
        0 => update::<L, 0>(running, block, &variants.alpha),
        1 => update::<L, 1>(running, block, &variants.alpha),
        2 => update::<L, 2>(running, block, &variants.alpha),
        3 => update::<L, 3>(running, block, &variants.alpha),
        _ => update::<L, 10>(running, block, &variants.alpha),
    }
}

/// Every variant over a block of samples, in sample order: per actuator
/// and `L::WIDTH` variants of a group, the statistics stay in registers
/// over the block and each sample is a few lane-wise operations (selects
/// rather than branches).
#[inline(always)]
fn update<L: Lanes, const W: usize>(
    running: &mut [Running],
    block: &[Shared],
    alpha: &[[Real; LANES]],
) {
    for (g, group) in running.chunks_exact_mut(LEGS).enumerate() {
        for o in (0..LANES).step_by(L::WIDTH) {
            let a: [L; W] = std::array::from_fn(|s| L::load(&alpha[g * W + s][o..]));
            for (i, acc) in group.iter_mut().enumerate() {
                let mut min = L::load(&acc.min_tau[o..]);
                let mut max = L::load(&acc.max_tau[o..]);
                let mut peak = L::load(&acc.peak_abs_tau[o..]);
                let mut at = L::load(&acc.peak_at[o..]);
                let mut sum = L::load(&acc.sum_sq_tau[o..]);
                let mut power = L::load(&acc.peak_power[o..]);
                for sh in block {
                    // tau_0 + R W alpha_v = tau_0 + R pi_v.
                    let mut t = L::splat(sh.tau0[i]);
                    for (column, a) in sh.rw[..W].iter().zip(&a) {
                        t = t + L::splat(column[i]) * *a;
                    }
                    let abs = t.abs();
                    min = L::select(t.lt(min), t, min);
                    max = L::select(t.gt(max), t, max);
                    let higher = abs.gt(peak);
                    peak = L::select(higher, abs, peak);
                    at = L::select(higher, L::splat(sh.k), at);
                    sum = sum + abs * abs;
                    let p = abs * L::splat(sh.aqd[i]);
                    power = L::select(p.gt(power), p, power);
                }
                min.store(&mut acc.min_tau[o..]);
                max.store(&mut acc.max_tau[o..]);
                peak.store(&mut acc.peak_abs_tau[o..]);
                at.store(&mut acc.peak_at[o..]);
                sum.store(&mut acc.sum_sq_tau[o..]);
                power.store(&mut acc.peak_power[o..]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every unit this processor has gives the portable path's results bit
    /// for bit.
    #[test]
    fn every_instruction_set_equals_the_portable_update_bit_for_bit() {
        let x = |k: usize| ((k * 7919) % 1000) as Real / 100.0 - 5.0;
        let block: Vec<Shared> = (0..BLOCK)
            .map(|k| Shared {
                k: k as Real,
                tau0: std::array::from_fn(|i| x(k * 6 + i) * 100.0),
                aqd: std::array::from_fn(|i| x(k + i).abs()),
                rw: std::array::from_fn(|s| std::array::from_fn(|i| x(k * 60 + s * 6 + i))),
            })
            .collect();
        let e = VariantEnvelopes::new(19);
        let isas: Vec<Isa> = [Isa::Avx2, Isa::Avx512]
            .into_iter()
            .filter(|i| i.available())
            .collect();
        for width in [1, 2, 3, 10] {
            let variants = PayloadVariants {
                bare: industrial(),
                basis: Vec::new(),
                alpha: (0..3 * width)
                    .map(|k| std::array::from_fn(|l| x(k * LANES + l) * 50.0))
                    .collect(),
                width,
                count: 19,
                kernels: None,
            };
            let mut portable = e.running.clone();
            flush(Isa::Scalar, &mut portable, &block, &variants);
            assert_ne!(
                portable[0].min_tau.map(Real::to_bits),
                e.running[0].min_tau.map(Real::to_bits),
                "the block changed nothing"
            );
            for &isa in &isas {
                let mut lanes = e.running.clone();
                flush(isa, &mut lanes, &block, &variants);
                for (p, q) in portable.iter().zip(&lanes) {
                    for (u, v) in [
                        (p.min_tau, q.min_tau),
                        (p.max_tau, q.max_tau),
                        (p.peak_abs_tau, q.peak_abs_tau),
                        (p.peak_at, q.peak_at),
                        (p.sum_sq_tau, q.sum_sq_tau),
                        (p.peak_power, q.peak_power),
                    ] {
                        assert_eq!(
                            u.map(Real::to_bits),
                            v.map(Real::to_bits),
                            "{} at width {width}",
                            isa.name()
                        );
                    }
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
