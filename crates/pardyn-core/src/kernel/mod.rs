//! The batched inverse-dynamics kernel: samples in lanes (structure of
//! arrays), the 6-UPS model of `ups` written once over [`Lanes`] and run
//! with the widest unit of this processor ([`Isa::detect`]): eight samples
//! at a time with AVX-512F, four with AVX2 + FMA, one otherwise.
//! [`KernelModel::inverse_payload`] adds, in the same pass, the efforts per
//! unit of the carried body's inertial parameters (`payload`).
//!
//! Every leg kind has its closed form on lanes: UPS legs in `ups`, RUS and
//! PUS legs in `rod_leg`; a robot may mix them. Robots with fewer than six
//! degrees of freedom have no batched form; [`KernelModel::new`] says so and
//! callers use `dynamics::inverse_dynamics_with`.

mod leg;
mod lu;
mod payload;
mod reduce;
mod rod_leg;
mod ups;
mod vec3;

use crate::envelope::{CaseEnvelope, Place};
use crate::kinematics::{
    robot_geometry, JACOBIAN_CONDITION_LIMIT, LEG_JACOBIAN_THRESHOLD, UJOINT_THRESHOLD,
};
use crate::lanes::counting::{count, Counted, OperationCount};
use crate::lanes::{Isa, Lanes};
use crate::math::{Real, Vec3, LEGS};
use crate::model::{LegKind, Robot};
use crate::state::{State, Status};
pub use payload::PayloadColumns;
use reduce::{LaneEnvelope, LaneStatus};
use rod_leg::RodLeg;
use ups::{ups_inverse, LaneResults};

/// One leg's constants: what every kind has, and its kind's.
#[derive(Clone, Copy, Debug)]
struct KernelLeg {
    platform_point: [Real; 3],
    /// `[min, max]`, infinite where unlimited.
    stroke: [Real; 2],
    viscous: Real,
    coulomb: Real,
    /// `max(1, |b_i| / rho)`: what the condition number's scaling makes of
    /// a row's entries at most, per unit of `|L_i|`.
    row_scale: Real,
    kind: KernelLegKind,
}

#[derive(Clone, Copy, Debug)]
enum KernelLegKind {
    Ups(UpsLeg),
    Rod(RodLeg),
}

/// One UPS leg's constants, flattened for broadcasting into lanes.
#[derive(Clone, Copy, Debug)]
struct UpsLeg {
    base: [Real; 3],
    s1: [Real; 3],
    /// `m_c c` and `m_c c^2`: the cylinder's first and second moments of
    /// mass about `A_i` (its centre at `c` from `A_i`).
    cylinder_first: Real,
    cylinder_second: Real,
    rod_mass: Real,
    /// `r`, the rod's centre back from `B_i`, and `m_r r`.
    rod_com: Real,
    rod_first: Real,
    /// Cylinder plus rod about their centres, leg frame, row-major.
    inertia: [Real; 9],
    inertia_diagonal: bool,
}

/// A robot with six degrees of freedom and six legs (UPS, RUS or PUS, in
/// any mix) in the form the batched kernel reads.
#[derive(Clone, Debug)]
pub struct KernelModel {
    /// In the kernel's row order (`order`).
    legs: [KernelLeg; LEGS],
    gravity: [Real; 3],
    mass: Real,
    first_moment: [Real; 3],
    /// Row-major, platform frame, about its origin.
    inertia: [Real; 9],
    inertia_diagonal: bool,
    has_wrench: bool,
    wrench_force: [Real; 3],
    wrench_at: [Real; 3],
    wrench_moment: [Real; 3],
    platform_radius: Real,
    /// For 6-UPS robots, an upper bound on the 1-norm of the scaled
    /// `J_r^{-1}` at any pose: its rows are `[u, R b_i x u]` with `|u| =
    /// 1`, so a column sums to at most 6 over the legs, an angular one to
    /// `sum |b_i| / rho`. A RUS or PUS leg's row `w / (j_a . w)` has no
    /// such bound: the norm is then taken from the rows.
    norm_bound: Option<Real>,
    ujoint_threshold_sq: Real,
    leg_threshold_sq: Real,
    condition_limit: Real,
    /// `order[j]`: the robot's leg that is row `j` of the kernel's
    /// `J_r^{-1}`, in the order partial pivoting takes at `home` (see
    /// `lu`). The kernel computes the legs in this order, so that the
    /// factorisation's indices into its lanes are constants (its matrix
    /// is the legs' rows as they come); the results go back to the
    /// robot's order as they are stored.
    order: [usize; LEGS],
}

/// The legs in the order of the pivots partial pivoting picks at `home`
/// (the robot's order if there is no home or it is not a valid pose).
fn pivot_order(robot: &Robot) -> [usize; LEGS] {
    let order = [0, 1, 2, 3, 4, 5];
    let Some(home) = robot.home else {
        return order;
    };
    let pose = State::at_rest(
        Vec3::new(home[0], home[1], home[2]),
        Vec3::new(home[3], home[4], home[5]),
    );
    if let Ok(g) = robot_geometry(robot, &pose).geometry {
        let rows = std::array::from_fn(|r| std::array::from_fn(|c| g.jacobian_inv[(r, c)]));
        return lu::partial_pivoting_order(&rows);
    }
    order
}

fn array3(v: &crate::math::Vec3) -> [Real; 3] {
    [v.x, v.y, v.z]
}

fn array9(m: &crate::math::Mat3) -> [Real; 9] {
    std::array::from_fn(|k| m[(k / 3, k % 3)])
}

impl KernelModel {
    /// The robot's constants, or `None` if the platform has fewer than six
    /// degrees of freedom or the robot fewer than six legs.
    pub fn new(robot: &Robot) -> Option<Self> {
        // The kernel's lanes carry six legs and `S = E_6`.
        if !robot.dof.is_full() {
            return None;
        }
        let mut legs = Vec::with_capacity(LEGS);
        for leg in &robot.legs {
            let kind = match &leg.kind {
                LegKind::Ups {
                    base,
                    u_axis,
                    cylinder,
                    rod,
                } => {
                    let inertia = array9(&(cylinder.inertia + rod.inertia));
                    KernelLegKind::Ups(UpsLeg {
                        base: array3(base),
                        s1: array3(u_axis),
                        cylinder_first: cylinder.mass * cylinder.com,
                        cylinder_second: cylinder.mass * cylinder.com * cylinder.com,
                        rod_mass: rod.mass,
                        rod_com: rod.com,
                        rod_first: rod.mass * rod.com,
                        inertia,
                        inertia_diagonal: vec3::is_diagonal(&inertia),
                    })
                }
                kind => KernelLegKind::Rod(RodLeg::new(kind, &leg.chain, leg.stroke)?),
            };
            legs.push(KernelLeg {
                platform_point: array3(&leg.platform_point),
                stroke: leg.stroke.unwrap_or([Real::NEG_INFINITY, Real::INFINITY]),
                viscous: leg.viscous,
                coulomb: leg.coulomb,
                row_scale: (leg.platform_point.norm() / robot.platform_radius).max(1.0),
                kind,
            });
        }
        let legs: [KernelLeg; LEGS] = legs.try_into().ok()?;
        let all_ups = legs.iter().all(|l| matches!(l.kind, KernelLegKind::Ups(_)));
        let order = pivot_order(robot);
        let w = &robot.wrench;
        Some(Self {
            legs: order.map(|i| legs[i]),
            gravity: array3(&robot.gravity),
            mass: robot.carried.mass,
            first_moment: array3(&robot.carried.first_moment),
            inertia: array9(&robot.carried.inertia),
            inertia_diagonal: vec3::is_diagonal(&array9(&robot.carried.inertia)),
            has_wrench: w.force.iter().chain(&w.moment).any(|x| *x != 0.0),
            wrench_force: array3(&w.force),
            wrench_at: array3(&w.at),
            wrench_moment: array3(&w.moment),
            platform_radius: robot.platform_radius,
            norm_bound: all_ups.then(|| {
                legs.iter()
                    .map(|l| Vec3::from(l.platform_point).norm() / robot.platform_radius)
                    .sum::<Real>()
                    .max(LEGS as Real)
            }),
            ujoint_threshold_sq: UJOINT_THRESHOLD * UJOINT_THRESHOLD,
            leg_threshold_sq: LEG_JACOBIAN_THRESHOLD * LEG_JACOBIAN_THRESHOLD,
            condition_limit: JACOBIAN_CONDITION_LIMIT,
            order,
        })
    }
}

/// Results of a batch, one entry per sample, reused between batches.
#[derive(Clone, Debug, Default)]
pub struct KernelOutput {
    /// `ok`, or why the sample could not be computed.
    pub status: Vec<Status>,
    /// `q_i` (m); NaN where unknown.
    pub q: [Vec<Real>; LEGS],
    /// `qd_i` (m/s); NaN unless ok.
    pub qd: [Vec<Real>; LEGS],
    /// `tau_i` (N); NaN unless ok.
    pub tau: [Vec<Real>; LEGS],
    /// 1-norm condition number of the scaled `J_r^{-1}`; NaN unless ok.
    /// Empty after a batch with [`Condition::Omitted`].
    pub condition: Vec<Real>,
}

/// Whether a batch computes the condition number column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Condition {
    /// `KernelOutput::condition` holds the exact 1-norm condition number
    /// of every ok sample, from the full inverse of `J_r^{-1}`.
    Exact,
    /// `KernelOutput::condition` is left empty. Statuses (the
    /// `singular_jacobian` limit included), `q`, `qd` and `tau` are those
    /// of [`Condition::Exact`], bit for bit: the limit is decided on a
    /// cheap upper bound of the condition number, and on the exact figure
    /// only in batches where a lane's bound does not clear it.
    Omitted,
}

impl KernelOutput {
    /// Room for `n` samples, so that batches up to that size allocate
    /// nothing.
    pub fn with_capacity(n: usize) -> Self {
        let column = || Vec::with_capacity(n);
        Self {
            status: Vec::with_capacity(n),
            q: std::array::from_fn(|_| column()),
            qd: std::array::from_fn(|_| column()),
            tau: std::array::from_fn(|_| column()),
            condition: column(),
        }
    }

    fn resize(&mut self, n: usize, condition: Condition) {
        self.status.resize(n, Status::Ok);
        for column in self.q.iter_mut().chain(&mut self.qd).chain(&mut self.tau) {
            column.resize(n, 0.0);
        }
        match condition {
            Condition::Exact => self.condition.resize(n, 0.0),
            Condition::Omitted => self.condition.clear(),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.status.len()
    }

    /// True if there are no samples.
    pub fn is_empty(&self) -> bool {
        self.status.is_empty()
    }
}

impl KernelModel {
    /// Inverse dynamics of every sample of `states` (the 18 state columns
    /// in `State::COLUMNS` order, of equal lengths) with the instruction
    /// set `isa`, into `out` (resized to the number of samples). Falls
    /// back to the widest available set if `isa` is not available here.
    /// With the exact condition number: `inverse_with(.., Condition::Exact, ..)`.
    pub fn inverse(&self, isa: Isa, states: [&[Real]; 18], out: &mut KernelOutput) {
        self.inverse_with(isa, states, Condition::Exact, out);
    }

    /// [`KernelModel::inverse`], with the condition number column as asked
    /// (`Condition::Omitted` is the cheaper, for callers that only need
    /// the statuses and efforts).
    pub fn inverse_with(
        &self,
        isa: Isa,
        states: [&[Real]; 18],
        condition: Condition,
        out: &mut KernelOutput,
    ) {
        let n = states.iter().map(|c| c.len()).min().unwrap_or(0);
        out.resize(n, condition);
        let isa = if isa.available() { isa } else { Isa::detect() };
        let exact = condition == Condition::Exact;
        match (isa, exact) {
            // SAFETY: `available` checked the instruction sets these
            // functions are compiled for.
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512, true) => unsafe { inverse_avx512::<true>(self, &states, n, out) },
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512, false) => unsafe { inverse_avx512::<false>(self, &states, n, out) },
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx2, true) => unsafe { inverse_avx2::<true>(self, &states, n, out) },
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx2, false) => unsafe { inverse_avx2::<false>(self, &states, n, out) },
            (_, true) => inverse_lanes::<f64, true>(self, &states, n, out),
            (_, false) => inverse_lanes::<f64, false>(self, &states, n, out),
        }
    }
}

impl KernelModel {
    /// The envelopes of consecutive blocks of `block` samples of `states`
    /// (the last block may be shorter), appended to `out` in order: for
    /// each block, bit for bit what [`CaseEnvelope::add`] gives on its
    /// samples one after the other, with the statuses, `q`, `qd` and `tau`
    /// of [`KernelModel::inverse_with`] (either [`Condition`]), a sample's
    /// place its pose and its time in `time` (NaN without); but with no
    /// output columns (a few lane groups' results are held until they are
    /// reduced). For runs that keep only envelopes.
    pub fn inverse_envelopes(
        &self,
        isa: Isa,
        states: [&[Real]; 18],
        time: Option<&[Real]>,
        block: usize,
        out: &mut Vec<CaseEnvelope>,
    ) {
        let n = states.iter().map(|c| c.len()).min().unwrap_or(0);
        let block = block.max(1);
        let isa = if isa.available() { isa } else { Isa::detect() };
        match isa {
            // SAFETY: `available` checked the instruction sets these
            // functions are compiled for.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { envelopes_avx512(self, &states, n, time, block, out) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { envelopes_avx2(self, &states, n, time, block, out) },
            _ => envelopes_lanes::<f64>(self, &states, n, time, block, out),
        }
    }
}

impl KernelModel {
    /// `A` (row i: actuator i's effort per unit platform acceleration) and
    /// `h` of `Gamma = A dV + h` at the pose and twist of `state` (its
    /// acceleration is not used), from seven lanes of the kernel: `h` at
    /// zero acceleration, column k of `A` at unit acceleration k less `h`
    /// (the model is affine in the acceleration; friction depends on the
    /// twist alone and cancels). `out` is scratch (its first row holds
    /// `q`, `qd` and, as `condition` asks, the condition number of the
    /// pose). Fails with the sample's status.
    pub fn actuator_space_model(
        &self,
        isa: Isa,
        state: &[Real; 18],
        condition: Condition,
        out: &mut KernelOutput,
    ) -> Result<([[Real; 6]; 6], [Real; 6]), Status> {
        let mut columns = [[0.0; 7]; 18];
        for (c, column) in columns.iter_mut().enumerate() {
            *column = [if c < 12 { state[c] } else { 0.0 }; 7];
        }
        for k in 0..6 {
            columns[12 + k][1 + k] = 1.0;
        }
        self.inverse_with(
            isa,
            columns.each_ref().map(|c| c.as_slice()),
            condition,
            out,
        );
        if let Some(s) = out.status.iter().find(|s| **s != Status::Ok) {
            return Err(*s);
        }
        let bias: [Real; 6] = std::array::from_fn(|i| out.tau[i][0]);
        let inertia = std::array::from_fn(|i| std::array::from_fn(|k| out.tau[i][1 + k] - bias[i]));
        Ok((inertia, bias))
    }

    /// What [`KernelModel::inverse`] does for one sample, counted operation
    /// by operation on one lane (`docs/performance.md`). Also returns the
    /// efforts, which equal the kernel's.
    pub fn operation_count(&self, state: &[Real; 18]) -> ([Real; LEGS], OperationCount) {
        self.operation_count_with(state, Condition::Exact)
    }

    /// [`KernelModel::operation_count`] of [`KernelModel::inverse_with`].
    pub fn operation_count_with(
        &self,
        state: &[Real; 18],
        condition: Condition,
    ) -> ([Real; LEGS], OperationCount) {
        let x = state.map(Counted);
        let (r, n) = match condition {
            Condition::Exact => count(|| ups_inverse::<_, true>(self, &x)),
            Condition::Omitted => count(|| ups_inverse::<_, false>(self, &x)),
        };
        let mut tau = [0.0; LEGS];
        for (j, leg) in self.order.iter().enumerate() {
            tau[*leg] = r.tau[j].0;
        }
        (tau, n)
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn inverse_avx512<const EXACT: bool>(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    out: &mut KernelOutput,
) {
    inverse_lanes::<crate::lanes::F64x8, EXACT>(m, states, n, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn inverse_avx2<const EXACT: bool>(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    out: &mut KernelOutput,
) {
    inverse_lanes::<crate::lanes::F64x4, EXACT>(m, states, n, out)
}

/// Runs the kernel over `n` samples, `L::WIDTH` at a time; the tail is
/// padded with copies of its first sample, whose results are dropped.
/// One call site per mode, so that the kernel is inlined once in each.
#[inline(always)]
fn inverse_lanes<L: Lanes, const EXACT: bool>(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    out: &mut KernelOutput,
) {
    let states: [&[Real]; 18] = std::array::from_fn(|c| &states[c][..n]);
    let mut columns = OutputColumns::new(out, &m.order, n);
    let mut start = 0;
    while start < n {
        let len = (n - start).min(L::WIDTH);
        let r = ups_inverse::<L, EXACT>(m, &load_lanes(&states, start, len));
        scatter(&r, &mut columns, start, len);
        start += len;
    }
}

/// A batch's output columns as slices of its `n` samples, `q`, `qd` and
/// `tau` in the kernel's row order (see `KernelModel::order`): the batch loop
/// then indexes only with constants, and stores whole lanes without a
/// vector's header to read and bounds to check per column and lane group.
/// Every column holds `n` rows (`condition` too, unless it is empty).
struct OutputColumns<'a> {
    n: usize,
    status: &'a mut [Status],
    q: [&'a mut [Real]; LEGS],
    qd: [&'a mut [Real]; LEGS],
    tau: [&'a mut [Real]; LEGS],
    /// Empty without the condition number.
    condition: &'a mut [Real],
}

impl<'a> OutputColumns<'a> {
    /// `out`'s columns, resized to `n` samples beforehand.
    ///
    /// Panics if a column is shorter (`in_row_order` and the slices
    /// below check it), so that [`store_rows`] may rely on it.
    fn new(out: &'a mut KernelOutput, order: &[usize; LEGS], n: usize) -> Self {
        let KernelOutput {
            status,
            q,
            qd,
            tau,
            condition,
        } = out;
        let condition_len = condition.len().min(n);
        Self {
            n,
            status: &mut status[..n],
            q: in_row_order(q, order, n),
            qd: in_row_order(qd, order, n),
            tau: in_row_order(tau, order, n),
            condition: &mut condition[..condition_len],
        }
    }
}

/// `columns[order[j]]` as the `j`-th, cut to `n` (panics if one is
/// shorter). `order` is a permutation (`pivot_order`).
fn in_row_order<'a>(
    columns: &'a mut [Vec<Real>; LEGS],
    order: &[usize; LEGS],
    n: usize,
) -> [&'a mut [Real]; LEGS] {
    let mut by_leg = columns.each_mut().map(|c| Some(&mut c[..n]));
    std::array::from_fn(|j| {
        by_leg[order[j]]
            .take()
            .expect("the kernel's row order is a permutation of the legs")
    })
}

/// Rows `start..start + len` of the 18 state columns as lanes, `len` at
/// most `L::WIDTH`; a short tail is padded with copies of its first row.
/// (An array built whole: `map`, `from_fn` and closures are not inlined
/// into the kernel's entry points, and an array filled in place is first
/// zeroed.)
#[inline(always)]
fn load_lanes<L: Lanes>(states: &[&[Real]; 18], start: usize, len: usize) -> [L; 18] {
    let s = states;
    [
        load_column(s[0], start, len),
        load_column(s[1], start, len),
        load_column(s[2], start, len),
        load_column(s[3], start, len),
        load_column(s[4], start, len),
        load_column(s[5], start, len),
        load_column(s[6], start, len),
        load_column(s[7], start, len),
        load_column(s[8], start, len),
        load_column(s[9], start, len),
        load_column(s[10], start, len),
        load_column(s[11], start, len),
        load_column(s[12], start, len),
        load_column(s[13], start, len),
        load_column(s[14], start, len),
        load_column(s[15], start, len),
        load_column(s[16], start, len),
        load_column(s[17], start, len),
    ]
}

/// One column of [`load_lanes`].
#[inline(always)]
fn load_column<L: Lanes>(column: &[Real], start: usize, len: usize) -> L {
    let column = &column[start..start + len];
    if len == L::WIDTH {
        L::load(column)
    } else {
        let mut padded = [0.0; 8];
        for (k, slot) in padded.iter_mut().enumerate() {
            *slot = column[if k < len { k } else { 0 }];
        }
        L::load(&padded)
    }
}

/// [`KernelModel::inverse_envelopes`] on lanes of `L`: each block's samples
/// `L::WIDTH` at a time, reduced as they leave the kernel.
#[inline(always)]
fn envelopes_lanes<L: Lanes>(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    time: Option<&[Real]>,
    block: usize,
    out: &mut Vec<CaseEnvelope>,
) {
    let mut envelope = LaneEnvelope::<L>::new();
    let mut block_start = 0;
    while block_start < n {
        let end = (block_start + block).min(n);
        let mut start = block_start;
        while start < end {
            let len = (end - start).min(L::WIDTH);
            let r = ups_inverse::<L, false>(m, &load_lanes(states, start, len));
            envelope.add(&r, &m.order, start, len);
            start += len;
        }
        out.push(envelope.finish(&m.order, |row| place(states, time, row)));
        block_start = end;
    }
}

/// Where sample `row` is: its pose (the first six state columns) and its
/// time (NaN without `time`).
#[inline(always)]
fn place(states: &[&[Real]; 18], time: Option<&[Real]>, row: usize) -> Place {
    Place {
        t: time.map_or(Real::NAN, |t| t[row]),
        pose: std::array::from_fn(|k| states[k][row]),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn envelopes_avx512(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    time: Option<&[Real]>,
    block: usize,
    out: &mut Vec<CaseEnvelope>,
) {
    envelopes_lanes::<crate::lanes::F64x8>(m, states, n, time, block, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn envelopes_avx2(
    m: &KernelModel,
    states: &[&[Real]; 18],
    n: usize,
    time: Option<&[Real]>,
    block: usize,
    out: &mut Vec<CaseEnvelope>,
) {
    envelopes_lanes::<crate::lanes::F64x4>(m, states, n, time, block, out)
}

/// `x` into rows `start..start + L::WIDTH` of `column`, one of an
/// [`OutputColumns`]' `q`, `qd` and `tau`, where `start + L::WIDTH` is at
/// most its `n`. (The checked slice cost six instructions per column and
/// lane group, some 28 a sample.)
#[inline(always)]
fn store_rows<L: Lanes>(x: L, column: &mut [Real], start: usize) {
    debug_assert!(start + L::WIDTH <= column.len());
    // SAFETY: the column holds `n` rows (`OutputColumns::new`) and the
    // caller checked `start + L::WIDTH <= n`.
    x.store(unsafe { column.get_unchecked_mut(start..start + L::WIDTH) });
}

/// Writes lanes `0..len` of `r` into rows `start..start + len` of `out`:
/// statuses from the masks in reporting order, and NaN in place of the
/// values a status withholds.
#[inline(always)]
fn scatter<L: Lanes>(r: &LaneResults<L>, out: &mut OutputColumns<'_>, start: usize, len: usize) {
    let status = LaneStatus::new(r);
    if len == L::WIDTH && start + L::WIDTH <= out.n && status.all_ok(len) {
        // Every lane computed: stores of whole lanes.
        for j in 0..LEGS {
            store_rows(r.q[j], out.q[j], start);
            store_rows(r.qd[j], out.qd[j], start);
            store_rows(r.tau[j], out.tau[j], start);
        }
        if let Some(condition) = r.condition {
            condition.store(&mut out.condition[start..]);
        }
        out.status[start..start + len].fill(Status::Ok);
        return;
    }
    let mut q = [[0.0; 8]; LEGS];
    let mut qd = [[0.0; 8]; LEGS];
    let mut tau = [[0.0; 8]; LEGS];
    for j in 0..LEGS {
        r.q[j].store(&mut q[j]);
        r.qd[j].store(&mut qd[j]);
        r.tau[j].store(&mut tau[j]);
    }
    let mut condition = [0.0; 8];
    if let Some(c) = r.condition {
        c.store(&mut condition);
    }
    for k in 0..len {
        let row = start + k;
        let (status, by_mask) = status.status(k);
        out.status[row] = status;
        let ok = status == Status::Ok;
        // An overflow of the efforts keeps the pose's leg lengths.
        let keep_q = status != Status::NonFinite || !by_mask;
        for i in 0..LEGS {
            out.q[i][row] = if keep_q { q[i][k] } else { Real::NAN };
            out.qd[i][row] = if ok { qd[i][k] } else { Real::NAN };
            out.tau[i][row] = if ok { tau[i][k] } else { Real::NAN };
        }
        if r.condition.is_some() {
            out.condition[row] = if ok { condition[k] } else { Real::NAN };
        }
    }
}
