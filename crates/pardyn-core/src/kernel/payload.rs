//! The carried body's regressor columns from the kernel's own lanes.
//!
//! Eq. (16) is affine in the carried body's ten inertial parameters `pi`
//! (in the order of `dynamics::payload_regressor::inertial_parameters`:
//! `m`, `m c`, `I` about the platform origin, platform axes): adding `w`
//! to them adds `J_p^T Y w` to the efforts, where `Y w` is the
//! Newton-Euler wrench of eq. (6) of a body with parameters `w` at the
//! platform's motion. Friction and the legs' `h_actuated` do not depend on
//! `pi` and have no part in it.
//!
//! [`KernelModel::inverse_payload`] computes these columns in the same pass
//! as the robot's own inverse: the platform's motion and the factors of
//! `J_r^{-1}` are the sample's, so each direction `w` costs one wrench
//! ([`payload_wrench`]) and one solve (`Lu::solve_transposed`), where a
//! second run of the kernel on the robot carrying `w` would cost the
//! whole kernel again, and its difference with the first would lose the
//! digits the two efforts share.

use super::lu::Lu;
use super::ups::{ups_inverse_with, CarriedMotion, WithFactors};
use super::{load_lanes, scatter, Condition, KernelModel, KernelOutput, OutputColumns};
use crate::lanes::{Isa, Lanes};
use crate::math::{Real, LEGS};
use crate::state::Status;

/// Eq. (6)'s wrench `Y w` of a body with inertial parameters `w` (order of
/// `inertial_parameters`) at `motion`, force then moment about the
/// platform origin, base axes: the platform's formula
/// (`CarriedMotion::wrench`) with `w`'s parameters.
#[inline(always)]
pub fn payload_wrench<L: Lanes>(motion: &CarriedMotion<'_, L>, w: &[Real; 10]) -> [L; 6] {
    let inertia = [w[4], w[5], w[6], w[5], w[7], w[8], w[6], w[8], w[9]];
    let (force, moment) = motion.wrench(w[0], &[w[1], w[2], w[3]], &inertia, false);
    [force.x, force.y, force.z, moment.x, moment.y, moment.z]
}

/// `J_p^T Y w_s` per direction `w_s` and sample, reused between batches.
#[derive(Clone, Debug, Default)]
pub struct PayloadColumns {
    n: usize,
    /// Entry `(s * LEGS + i) * n + j`: actuator i along direction s at
    /// sample j; NaN unless the sample is ok.
    values: Vec<Real>,
}

impl PayloadColumns {
    /// Room for `directions` directions of `n` samples, so that batches up
    /// to that size allocate nothing.
    pub fn with_capacity(directions: usize, n: usize) -> Self {
        Self {
            n: 0,
            values: Vec::with_capacity(directions * LEGS * n),
        }
    }

    /// Actuator `i`'s efforts per unit of direction `s`, one per sample.
    #[inline]
    pub fn column(&self, s: usize, i: usize) -> &[Real] {
        &self.values[(s * LEGS + i) * self.n..][..self.n]
    }

    fn resize(&mut self, directions: usize, n: usize) {
        self.n = n;
        self.values.resize(directions * LEGS * n, 0.0);
    }
}

/// One lane group's columns, stored as `ups_inverse_with` solves them.
struct Store<'a> {
    directions: &'a [[Real; 10]],
    order: &'a [usize; LEGS],
    columns: &'a mut PayloadColumns,
    start: usize,
    len: usize,
}

impl<L: Lanes> WithFactors<L> for Store<'_> {
    #[inline(always)]
    fn with_factors(&mut self, motion: &CarriedMotion<'_, L>, lu: &Lu<'_, L>) {
        let n = self.columns.n;
        for (s, w) in self.directions.iter().enumerate() {
            // Row j of the solve is the kernel's leg `order[j]`.
            let x = lu.solve_transposed(payload_wrench(motion, w));
            for (j, x) in x.iter().enumerate() {
                let at = (s * LEGS + self.order[j]) * n + self.start;
                let column = &mut self.columns.values[at..at + self.len];
                if self.len == L::WIDTH {
                    x.store(column);
                } else {
                    let mut lanes = [0.0; 8];
                    x.store(&mut lanes);
                    column.copy_from_slice(&lanes[..self.len]);
                }
            }
        }
    }
}

impl KernelModel {
    /// [`KernelModel::inverse_with`] into `out`, and in the same pass, for
    /// each of `directions` (ten inertial parameters of the carried body,
    /// in the order of `inertial_parameters`), the efforts per unit of it,
    /// `J_p^T Y w` (eq. 16, see the module's header), into `columns`
    /// (resized; NaN where a sample is not ok). The robot's own efforts
    /// are bit for bit those of `inverse_with`.
    pub fn inverse_payload(
        &self,
        isa: Isa,
        states: [&[Real]; 18],
        condition: Condition,
        directions: &[[Real; 10]],
        out: &mut KernelOutput,
        columns: &mut PayloadColumns,
    ) {
        let n = states.iter().map(|c| c.len()).min().unwrap_or(0);
        out.resize(n, condition);
        columns.resize(directions.len(), n);
        let isa = if isa.available() { isa } else { Isa::detect() };
        let exact = condition == Condition::Exact;
        let (s, d, o, c) = (&states, directions, out, columns);
        match (isa, exact) {
            // SAFETY: `available` checked the instruction sets these
            // functions are compiled for.
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512, true) => unsafe { payload_avx512::<true>(self, s, n, d, o, c) },
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512, false) => unsafe { payload_avx512::<false>(self, s, n, d, o, c) },
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx2, true) => unsafe { payload_avx2::<true>(self, s, n, d, o, c) },
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx2, false) => unsafe { payload_avx2::<false>(self, s, n, d, o, c) },
            (_, true) => payload_lanes::<f64, true>(self, s, n, d, o, c),
            (_, false) => payload_lanes::<f64, false>(self, s, n, d, o, c),
        }
        for (j, status) in o.status.iter().enumerate() {
            if *status != Status::Ok {
                for column in c.values.chunks_exact_mut(n) {
                    column[j] = Real::NAN;
                }
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn payload_avx512<const EXACT: bool>(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    directions: &[[Real; 10]],
    out: &mut KernelOutput,
    columns: &mut PayloadColumns,
) {
    payload_lanes::<crate::lanes::F64x8, EXACT>(m, states, n, directions, out, columns)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn payload_avx2<const EXACT: bool>(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    directions: &[[Real; 10]],
    out: &mut KernelOutput,
    columns: &mut PayloadColumns,
) {
    payload_lanes::<crate::lanes::F64x4, EXACT>(m, states, n, directions, out, columns)
}

/// `inverse_lanes` with the columns of [`Store`]: the tail padded alike.
#[inline(always)]
fn payload_lanes<L: Lanes, const EXACT: bool>(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    directions: &[[Real; 10]],
    out: &mut KernelOutput,
    columns: &mut PayloadColumns,
) {
    let states: [&[Real]; 18] = std::array::from_fn(|c| &states[c][..n]);
    let mut rows = OutputColumns::new(out, &m.order, n);
    let mut start = 0;
    while start < n {
        let len = (n - start).min(L::WIDTH);
        let mut store = Store {
            directions,
            order: &m.order,
            columns,
            start,
            len,
        };
        let r = ups_inverse_with::<L, EXACT, _>(m, &load_lanes(&states, start, len), &mut store);
        scatter(&r, &mut rows, start, len);
        start += len;
    }
}
