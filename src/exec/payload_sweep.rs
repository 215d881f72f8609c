//! Payload sweeps: many payload variants of one motion (a trajectory, or
//! the grid poses of a sweep under one load) evaluated together. Per
//! sample, what does not depend on the payload (geometry, joint rates, the
//! efforts without payload `tau_0`, the 6x10 regressor `J_p^T Y`) is
//! computed once; each variant's efforts are `tau_0 + J_p^T Y pi_v` (see
//! `dynamics::payload_regressor`), reduced into its envelope at once.
//! The shared part of a block of samples is kept, then each variant runs
//! over the block with its statistics in registers; nothing is allocated
//! per sample.

use nalgebra::{DMatrix, SVector};
use rayon::prelude::*;

use crate::dynamics::payload_regressor::{inertial_parameters, wrench_regressor, Regressor};
use crate::dynamics::{actuator_efforts, Workspace};
use crate::envelope::{ActuatorEnvelope, CaseEnvelope, Place};
use crate::exec::REDUCTION_BLOCK;
use crate::kinematics::robot_geometry_into;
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
    /// coordinate s of group g's variants (zero past the last variant).
    /// `width` is the rank, or 10 padded with zeros above 3, so that the
    /// products have a constant length.
    alpha: Vec<[Real; LANES]>,
    width: usize,
    count: usize,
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
        Self {
            bare: robot.with_payload(None),
            basis,
            alpha,
            width,
            count: payloads.len(),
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
/// variants are short arrays, updated lane by lane (vector operations).
const LANES: usize = 4;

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
        }
    }

    /// Adds sample `k` at `state` for every variant: the same statistics as
    /// [`CaseEnvelope::add`] on each variant's own inverse dynamics.
    pub fn add(&mut self, variants: &PayloadVariants, ws: &mut Workspace, k: u64, state: &State) {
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
        let mut q = [Real::NAN; LEGS];
        if let Err(status) = robot_geometry_into(robot, state, &mut ws.geometry, &mut q) {
            return status;
        }
        let (tau0, qd) = actuator_efforts(robot, &ws.geometry, state);
        let y: Regressor = wrench_regressor(&ws.geometry.rotation, state, &robot.gravity);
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

    /// Brings every variant up to date with the block's samples.
    fn flush(&mut self, variants: &PayloadVariants) {
        let (running, block) = (&mut self.running, &self.block);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            unsafe { flush_avx2(running, block, variants) };
            self.block.clear();
            return;
        }
        flush_width(running, block, variants);
        self.block.clear();
    }

    /// Variant `v`'s envelope; `place` gives where sample `k` is.
    pub fn envelope(
        &mut self,
        variants: &PayloadVariants,
        v: usize,
        place: impl Fn(u64) -> Place,
    ) -> CaseEnvelope {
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

/// [`update`] written with AVX2 intrinsics: each [`LANES`]-wide array is
/// one register. The same operations in the same order (`minpd` is
/// `a < b ? a : b` as the selects are; no fused multiply-adds), so the same
/// results as the portable path.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn flush_avx2(running: &mut [Running], block: &[Shared], variants: &PayloadVariants) {
    match variants.width {
        0 => update_avx2::<0>(running, block, &variants.alpha),
        1 => update_avx2::<1>(running, block, &variants.alpha),
        2 => update_avx2::<2>(running, block, &variants.alpha),
        3 => update_avx2::<3>(running, block, &variants.alpha),
        _ => update_avx2::<10>(running, block, &variants.alpha),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn update_avx2<const W: usize>(
    running: &mut [Running],
    block: &[Shared],
    alpha: &[[Real; LANES]],
) {
    use std::arch::x86_64::*;
    let sign = _mm256_set1_pd(-0.0);
    for (g, group) in running.chunks_exact_mut(LEGS).enumerate() {
        let a: [__m256d; W] = std::array::from_fn(|s| _mm256_loadu_pd(alpha[g * W + s].as_ptr()));
        for (i, acc) in group.iter_mut().enumerate() {
            let mut min = _mm256_loadu_pd(acc.min_tau.as_ptr());
            let mut max = _mm256_loadu_pd(acc.max_tau.as_ptr());
            let mut peak = _mm256_loadu_pd(acc.peak_abs_tau.as_ptr());
            let mut at = _mm256_loadu_pd(acc.peak_at.as_ptr());
            let mut sum = _mm256_loadu_pd(acc.sum_sq_tau.as_ptr());
            let mut power = _mm256_loadu_pd(acc.peak_power.as_ptr());
            for sh in block {
                let mut t = _mm256_set1_pd(sh.tau0[i]);
                for (column, a) in sh.rw[..W].iter().zip(&a) {
                    t = _mm256_add_pd(t, _mm256_mul_pd(_mm256_set1_pd(column[i]), *a));
                }
                let abs = _mm256_andnot_pd(sign, t);
                min = _mm256_min_pd(t, min);
                max = _mm256_max_pd(t, max);
                let higher = _mm256_cmp_pd::<_CMP_GT_OQ>(abs, peak);
                peak = _mm256_blendv_pd(peak, abs, higher);
                at = _mm256_blendv_pd(at, _mm256_set1_pd(sh.k), higher);
                sum = _mm256_add_pd(sum, _mm256_mul_pd(abs, abs));
                power = _mm256_max_pd(_mm256_mul_pd(abs, _mm256_set1_pd(sh.aqd[i])), power);
            }
            _mm256_storeu_pd(acc.min_tau.as_mut_ptr(), min);
            _mm256_storeu_pd(acc.max_tau.as_mut_ptr(), max);
            _mm256_storeu_pd(acc.peak_abs_tau.as_mut_ptr(), peak);
            _mm256_storeu_pd(acc.peak_at.as_mut_ptr(), at);
            _mm256_storeu_pd(acc.sum_sq_tau.as_mut_ptr(), sum);
            _mm256_storeu_pd(acc.peak_power.as_mut_ptr(), power);
        }
    }
}

/// [`update`] at the variants' width, a constant so that the products
/// unroll.
fn flush_width(running: &mut [Running], block: &[Shared], variants: &PayloadVariants) {
    match variants.width {
        0 => update::<0>(running, block, &variants.alpha),
        1 => update::<1>(running, block, &variants.alpha),
        2 => update::<2>(running, block, &variants.alpha),
        3 => update::<3>(running, block, &variants.alpha),
        _ => update::<10>(running, block, &variants.alpha),
    }
}

/// Every variant over a block of samples, in sample order: per actuator
/// and group of [`LANES`] variants, the statistics stay in registers over
/// the block and each sample is a few lane-wise operations (selects rather
/// than branches).
fn update<const W: usize>(running: &mut [Running], block: &[Shared], alpha: &[[Real; LANES]]) {
    for (g, group) in running.chunks_exact_mut(LEGS).enumerate() {
        let a: [[Real; LANES]; W] = std::array::from_fn(|s| alpha[g * W + s]);
        for (i, acc) in group.iter_mut().enumerate() {
            let mut r = *acc;
            for sh in block {
                // tau_0 + R W alpha_v = tau_0 + R pi_v.
                let mut t = [sh.tau0[i]; LANES];
                for (column, a) in sh.rw[..W].iter().zip(&a) {
                    let c = column[i];
                    for (t, a) in t.iter_mut().zip(a) {
                        *t += c * a;
                    }
                }
                let aqd = sh.aqd[i];
                for (l, &t) in t.iter().enumerate() {
                    let a = t.abs();
                    r.min_tau[l] = if t < r.min_tau[l] { t } else { r.min_tau[l] };
                    r.max_tau[l] = if t > r.max_tau[l] { t } else { r.max_tau[l] };
                    let higher = a > r.peak_abs_tau[l];
                    r.peak_abs_tau[l] = if higher { a } else { r.peak_abs_tau[l] };
                    r.peak_at[l] = if higher { sh.k } else { r.peak_at[l] };
                    r.sum_sq_tau[l] += a * a;
                    let p = a * aqd;
                    r.peak_power[l] = if p > r.peak_power[l] {
                        p
                    } else {
                        r.peak_power[l]
                    };
                }
            }
            *acc = r;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2 path gives the portable path's results bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_update_equals_the_portable_one_bit_for_bit() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let x = |k: usize| ((k * 7919) % 1000) as Real / 100.0 - 5.0;
        let block: Vec<Shared> = (0..BLOCK)
            .map(|k| Shared {
                k: k as Real,
                tau0: std::array::from_fn(|i| x(k * 6 + i) * 100.0),
                aqd: std::array::from_fn(|i| x(k + i).abs()),
                rw: std::array::from_fn(|s| std::array::from_fn(|i| x(k * 60 + s * 6 + i))),
            })
            .collect();
        let e = VariantEnvelopes::new(9);
        for width in [1, 2, 3, 10] {
            let variants = PayloadVariants {
                bare: industrial(),
                basis: Vec::new(),
                alpha: (0..3 * width)
                    .map(|k| std::array::from_fn(|l| x(k * 4 + l) * 50.0))
                    .collect(),
                width,
                count: 9,
            };
            let (mut a, mut b) = (e.running.clone(), e.running.clone());
            flush_width(&mut a, &block, &variants);
            // SAFETY: AVX2 checked above.
            unsafe { flush_avx2(&mut b, &block, &variants) };
            for (p, q) in a.iter().zip(&b) {
                for (u, v) in [
                    (p.min_tau, q.min_tau),
                    (p.max_tau, q.max_tau),
                    (p.peak_abs_tau, q.peak_abs_tau),
                    (p.peak_at, q.peak_at),
                    (p.sum_sq_tau, q.sum_sq_tau),
                    (p.peak_power, q.peak_power),
                ] {
                    assert_eq!(u.map(Real::to_bits), v.map(Real::to_bits), "width {width}");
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
