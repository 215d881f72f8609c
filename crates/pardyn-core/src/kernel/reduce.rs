//! Envelopes taken from the kernel's lanes, for runs that need no
//! per-sample records: a lane group's results are held (sixteen groups at
//! most, see [`HELD`]) only until they are reduced.
//!
//! The result of a block is, bit for bit, what [`CaseEnvelope::add`] gives
//! on the block's samples one after the other. Each lane keeps the running
//! statistics of its own samples (every `WIDTH`-th), with strict
//! comparisons as `add` makes them, so that a lane's extreme is the first
//! of its samples to reach it; the lanes are combined at the end of the
//! block, ties going to the earlier sample. That matters where equal
//! values can differ: the place of a peak, and the sign of a zero effort
//! (`-0.0 == 0.0`). Joint variables and the magnitudes need no sample
//! index: `q` is never `-0.0` (a UPS leg's is positive on ok samples, a
//! crank angle and a slider's position are made so in `rod_leg`) and
//! `|x|` has no signed zero, so equal
//! values are equal bits. The sums of squares are sequential, in sample
//! order, as in `add`.

use super::ups::{all_finite, LaneResults};
use crate::envelope::{ActuatorEnvelope, CaseEnvelope, Place};
use crate::lanes::Lanes;
use crate::math::{Real, LEGS};
use crate::state::Status;

/// The failure masks of a lane group's results as bits, in reporting
/// order, and the lanes whose efforts and rates are all finite.
pub struct LaneStatus {
    bits: [u32; 6],
    finite: u32,
}

/// The statuses of [`LaneStatus::bits`], in the same order.
const KINDS: [Status; 6] = [
    Status::NonFinite,
    Status::Unreachable,
    Status::OutOfStroke,
    Status::SingularUjoint,
    Status::SingularLeg,
    Status::SingularJacobian,
];

impl LaneStatus {
    #[inline(always)]
    pub fn new<L: Lanes>(r: &LaneResults<L>) -> Self {
        let values = [
            r.tau[0], r.tau[1], r.tau[2], r.tau[3], r.tau[4], r.tau[5], r.qd[0], r.qd[1], r.qd[2],
            r.qd[3], r.qd[4], r.qd[5],
        ];
        let finite = all_finite(&values);
        Self {
            bits: [
                L::bits(r.non_finite),
                L::bits(r.unreachable),
                L::bits(r.out_of_stroke),
                L::bits(r.singular_ujoint),
                L::bits(r.singular_leg),
                L::bits(r.singular_jacobian),
            ],
            finite: L::bits(finite),
        }
    }

    /// True if all `width` lanes are ok.
    #[inline(always)]
    pub fn all_ok(&self, width: usize) -> bool {
        self.bits.iter().all(|b| *b == 0) && self.finite == (1u32 << width) - 1
    }

    /// Lane `k`'s status, and whether a failure mask (rather than an
    /// overflow of its efforts or rates) gave it.
    #[inline(always)]
    pub fn status(&self, k: usize) -> (Status, bool) {
        match KINDS.iter().zip(self.bits).find(|(_, b)| b & (1 << k) != 0) {
            Some((s, _)) => (*s, true),
            None if self.finite & (1 << k) == 0 => (Status::NonFinite, false),
            None => (Status::Ok, false),
        }
    }
}

/// One actuator's statistics, lane by lane; `*_at` the sample (row) where
/// the lane's extreme was first reached, infinite while there is none.
#[derive(Clone, Copy)]
struct LaneActuator<L> {
    min_tau: L,
    min_at: L,
    max_tau: L,
    max_at: L,
    peak: L,
    peak_at: L,
    peak_qd: L,
    power: L,
    q_min: L,
    q_max: L,
    /// In sample order across the lanes.
    sum_sq: Real,
}

impl<L: Lanes> LaneActuator<L> {
    /// No sample yet.
    #[inline(always)]
    fn new() -> Self {
        let inf = L::splat(Real::INFINITY);
        let neg = L::splat(Real::NEG_INFINITY);
        Self {
            min_tau: inf,
            min_at: inf,
            max_tau: neg,
            max_at: inf,
            peak: neg,
            peak_at: inf,
            peak_qd: neg,
            power: neg,
            q_min: inf,
            q_max: neg,
            sum_sq: 0.0,
        }
    }
}

/// Lane groups held before they are reduced: reducing them as they come
/// kept an actuator's ten running vectors in memory, loaded and stored
/// again for every lane group (the kernel leaves no register free), and
/// the stores were the reduction's cost; reduced an actuator at a time
/// from this buffer (in the first level cache), they stay in registers.
const HELD: usize = 16;

/// The lane groups of a block not yet reduced, in the kernel's row
/// order; `tau` is zero in the lanes not ok.
struct Held<L: Lanes> {
    q: [[L; HELD]; LEGS],
    qd: [[L; HELD]; LEGS],
    tau: [[L; HELD]; LEGS],
    ok: [L::Mask; HELD],
    /// Groups held.
    len: usize,
    /// The row of the first held group's first lane (the groups follow
    /// one another, `L::WIDTH` rows apart).
    row: usize,
    /// Whether every lane of every held group is ok.
    all_ok: bool,
}

/// One block's envelope being reduced from lane groups (reused from
/// block to block: [`LaneEnvelope::finish`] starts the next).
pub struct LaneEnvelope<L: Lanes> {
    actuators: [LaneActuator<L>; LEGS],
    counts: [u64; 7],
    held: Held<L>,
}

impl<L: Lanes> LaneEnvelope<L> {
    /// No sample yet.
    #[inline(always)]
    pub fn new() -> Self {
        let zero = L::splat(0.0);
        Self {
            actuators: [LaneActuator::new(); LEGS],
            counts: [0; 7],
            held: Held {
                q: [[zero; HELD]; LEGS],
                qd: [[zero; HELD]; LEGS],
                tau: [[zero; HELD]; LEGS],
                ok: [zero.lt(zero); HELD],
                len: 0,
                row: 0,
                all_ok: true,
            },
        }
    }

    /// Adds lanes `0..len` of `r`, the samples at rows `row..row + len`,
    /// legs in `order` (see `KernelModel::order`); a block's groups come
    /// one after the other, all but its last of `L::WIDTH` lanes.
    #[inline(always)]
    pub fn add(&mut self, r: &LaneResults<L>, order: &[usize; LEGS], row: usize, len: usize) {
        let status = LaneStatus::new(r);
        if len == L::WIDTH && status.all_ok(len) {
            self.counts[Status::Ok as usize] += L::WIDTH as u64;
            self.hold(r, row, None);
        } else {
            let mut ok_bits = 0u32;
            for k in 0..len {
                let (s, _) = status.status(k);
                self.counts[s as usize] += 1;
                if s == Status::Ok {
                    ok_bits |= 1 << k;
                }
            }
            // Held even without an ok lane: the held groups' rows follow
            // one another.
            let ok = L::splat(0.0).lt(L::from_fn(|k| ((ok_bits >> k) & 1) as Real));
            self.hold(r, row, Some(ok));
        }
        if self.held.len == HELD {
            self.reduce_held(order);
        }
    }

    /// Holds `r`'s lanes, `ok` those ok (`None`: every lane), the efforts
    /// of the others as zeros.
    #[inline(always)]
    fn hold(&mut self, r: &LaneResults<L>, row: usize, ok: Option<L::Mask>) {
        let h = &mut self.held;
        if h.len == 0 {
            h.row = row;
        }
        let g = h.len;
        let zero = L::splat(0.0);
        for j in 0..LEGS {
            h.q[j][g] = r.q[j];
            h.qd[j][g] = r.qd[j];
            h.tau[j][g] = match ok {
                None => r.tau[j],
                Some(ok) => L::select(ok, r.tau[j], zero),
            };
        }
        h.ok[g] = ok.unwrap_or(zero.le(zero));
        h.all_ok &= ok.is_none();
        h.len += 1;
    }

    /// Reduces the held groups into the running statistics.
    #[inline(always)]
    fn reduce_held(&mut self, order: &[usize; LEGS]) {
        if self.held.len == 0 {
            return;
        }
        if self.held.all_ok {
            self.reduce::<true>(order);
        } else {
            self.reduce::<false>(order);
        }
        self.held.len = 0;
        self.held.all_ok = true;
    }

    /// The statistics of the held groups' ok lanes (every lane if `ALL`),
    /// an actuator at a time.
    #[inline(always)]
    fn reduce<const ALL: bool>(&mut self, order: &[usize; LEGS]) {
        let h = &self.held;
        let n = h.len;
        let first_row = L::splat(h.row as Real) + L::from_fn(|k| k as Real);
        let step = L::splat(L::WIDTH as Real);
        let (neg, inf) = (Real::NEG_INFINITY, Real::INFINITY);
        for (j, &i) in order.iter().enumerate() {
            let mut a = self.actuators[i];
            let mut row = first_row;
            for g in 0..n {
                let ok = h.ok[g];
                // (Macros, not closures: those would not be inlined into
                // the entry point with its instruction set.)
                macro_rules! only_ok {
                    ($m:expr) => {
                        if ALL {
                            $m
                        } else {
                            L::and(ok, $m)
                        }
                    };
                }
                // A value where the lane is ok, `fill` elsewhere.
                macro_rules! ok_or {
                    ($x:expr, $fill:expr) => {
                        if ALL {
                            $x
                        } else {
                            L::select(ok, $x, L::splat($fill))
                        }
                    };
                }
                let tau = h.tau[j][g];
                let peak = tau.abs();
                let lower = only_ok!(tau.lt(a.min_tau));
                let higher = only_ok!(tau.gt(a.max_tau));
                let peaked = only_ok!(peak.gt(a.peak));
                a.min_tau = L::select(lower, tau, a.min_tau);
                a.min_at = L::select(lower, row, a.min_at);
                a.max_tau = L::select(higher, tau, a.max_tau);
                a.max_at = L::select(higher, row, a.max_at);
                a.peak = L::select(peaked, peak, a.peak);
                a.peak_at = L::select(peaked, row, a.peak_at);
                // Extremes without a place: `larger` and `smaller` (one
                // `vmaxpd` or `vminpd`, the same rule as the strict
                // comparison), the lanes not ok made never larger (smaller)
                // first.
                let qd = h.qd[j][g].abs();
                let q = h.q[j][g];
                a.peak_qd = a.peak_qd.larger(ok_or!(qd, neg));
                a.power = a.power.larger(ok_or!(peak * qd, neg));
                a.q_max = a.q_max.larger(ok_or!(q, neg));
                a.q_min = a.q_min.smaller(ok_or!(q, inf));
                row = row + step;
            }
            self.actuators[i] = a;
        }
        // The sums of squares in sample order, the six actuators' chains
        // side by side. A lane not ok adds its held zero, which leaves a
        // sum (never -0.0) as it was; `tau * tau` is `|tau| * |tau|` bit
        // for bit.
        let mut sums: [Real; LEGS] = std::array::from_fn(|j| self.actuators[order[j]].sum_sq);
        for g in 0..n {
            let squares: [[Real; 8]; LEGS] =
                std::array::from_fn(|j| lanes(h.tau[j][g] * h.tau[j][g]));
            for k in 0..L::WIDTH {
                for (sum, sq) in sums.iter_mut().zip(&squares) {
                    *sum += sq[k];
                }
            }
        }
        for (j, &i) in order.iter().enumerate() {
            self.actuators[i].sum_sq = sums[j];
        }
    }

    /// The block's envelope; `place(row)` is where sample `row` is. Starts
    /// the next block.
    #[inline(always)]
    pub fn finish(
        &mut self,
        order: &[usize; LEGS],
        place: impl Fn(usize) -> Place,
    ) -> CaseEnvelope {
        self.reduce_held(order);
        let mut e = CaseEnvelope {
            counts: self.counts,
            ..CaseEnvelope::default()
        };
        let w = L::WIDTH;
        for (out, a) in e.actuators.iter_mut().zip(&self.actuators) {
            let (min_tau, min_at) = (lanes(a.min_tau), lanes(a.min_at));
            let (max_tau, max_at) = (lanes(a.max_tau), lanes(a.max_at));
            let (peak, peak_at) = (lanes(a.peak), lanes(a.peak_at));
            let (peak_qd, power) = (lanes(a.peak_qd), lanes(a.power));
            let (q_min, q_max) = (lanes(a.q_min), lanes(a.q_max));
            let (peak, at) = first(&peak[..w], &peak_at, greater);
            *out = ActuatorEnvelope {
                min_tau: first(&min_tau[..w], &min_at, less).0,
                max_tau: first(&max_tau[..w], &max_at, greater).0,
                peak_abs_tau: peak,
                // No ok sample: the default's place.
                peak_place: if at.is_finite() {
                    place(at as usize)
                } else {
                    out.peak_place
                },
                sum_sq_tau: a.sum_sq,
                peak_abs_qd: fold(&peak_qd[..w], greater),
                peak_power: fold(&power[..w], greater),
                q_min: fold(&q_min[..w], less),
                q_max: fold(&q_max[..w], greater),
            };
        }
        self.actuators = [LaneActuator::new(); LEGS];
        self.counts = [0; 7];
        e
    }
}

/// The lanes of `x` in an array (a function, not a closure, so that it is
/// inlined into the entry point with its instruction set).
#[inline(always)]
fn lanes<L: Lanes>(x: L) -> [Real; 8] {
    let mut v = [0.0; 8];
    x.store(&mut v);
    v
}

fn less(a: Real, b: Real) -> bool {
    a < b
}

fn greater(a: Real, b: Real) -> bool {
    a > b
}

/// The first sample (smallest row `at`) of the lanes' extremes `values`.
fn first(values: &[Real], at: &[Real; 8], better: fn(Real, Real) -> bool) -> (Real, Real) {
    let mut best = (values[0], at[0]);
    for (k, &v) in values.iter().enumerate().skip(1) {
        if better(v, best.0) || (v == best.0 && at[k] < best.1) {
            best = (v, at[k]);
        }
    }
    best
}

/// The extreme of the lanes' `values`, for those whose equal values are
/// equal bits.
fn fold(values: &[Real], better: fn(Real, Real) -> bool) -> Real {
    values[1..]
        .iter()
        .fold(values[0], |m, &x| if better(x, m) { x } else { m })
}
