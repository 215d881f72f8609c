//! LU factorisation `P A = L U` of a 6x6 matrix per lane, with threshold
//! partial pivoting: a column keeps its diagonal pivot unless another
//! row's entry is more than [`PIVOT_THRESHOLD`] times larger, and then
//! takes the largest (as `math::invert6` does always). Multipliers stay
//! below the threshold, so the factorisation is as stable as partial
//! pivoting up to that factor (Golub & Van Loan, *Matrix Computations*,
//! 4th ed., 3.4.6). The kernel orders the rows once per robot so that the
//! diagonal is the partial-pivoting choice at `home`: swaps, done with
//! masks lane by lane, then happen only far from home. Each column is its
//! own instantiation, so every loop has constant bounds and unrolls.
//!
//! The columns are eliminated left-looking (Golub & Van Loan 3.2.9, the
//! "gaxpy" form): column `K`, as yet untouched, takes the updates of the
//! `K` columns before it, in their order, in registers, and is stored
//! once, its multipliers read from memory by the next columns. The
//! right-looking form stored every entry of the trailing matrix at every
//! step (some 100 stores a batch of lanes against 36; 6 % faster for the
//! kernel on a Zen 3). Each entry sees the same fused operations in the
//! same order in both, so the factors are the same bit for bit; at the
//! first column where a lane must swap rows, the columns after it are
//! brought to the same point and the elimination goes on right-looking,
//! where the swaps are done.
//!
//! From the factors: the solve with `A^T` that projects the platform
//! wrench (eq. 16), the exact 1-norm of the (scaled) inverse, and a cheap
//! upper bound on it that spares the inverse where the condition number is
//! far from its limit.

// Indices mirror the elimination's algebra (row r, column c).
#![allow(clippy::needless_range_loop)]

use crate::lanes::Lanes;

/// Rows of lanes.
pub type Mat6<L> = [[L; 6]; 6];

/// A row replaces the diagonal pivot when its entry is this many times
/// larger.
pub const PIVOT_THRESHOLD: f64 = 2.0;

/// `(1 + PIVOT_THRESHOLD)^5`: the 1-norm of `L^{-1}` is at most this (see
/// [`Lu::inverse_norm_bound`]).
const LOWER_INVERSE_BOUND: f64 = {
    let t = 1.0 + PIVOT_THRESHOLD;
    t * t * t * t * t
};

/// `P A = L U` per lane: `U` on and above the diagonal of `a`, the
/// multipliers of the unit lower `L` below it. Factorises in place, so
/// that the matrix is not copied.
pub struct Lu<'a, L: Lanes> {
    a: &'a mut Mat6<L>,
    /// `1 / U_kk`.
    inv_pivot: [L; 6],
    /// `row[k]`: the row (as a number) that step `k` exchanged with row
    /// `k`, per lane; meaningful where `swapped[k]`.
    row: [L; 6],
    swapped: [bool; 6],
    /// Some lane has swapped rows: the elimination is right-looking from
    /// that column on.
    pivoting: bool,
    /// Lanes where a pivot was zero or not finite, or its reciprocal
    /// overflowed (their factors are meaningless).
    pub singular: L::Mask,
}

impl<'a, L: Lanes> Lu<'a, L> {
    /// Factorises `a` per lane.
    #[inline(always)]
    pub fn new(a: &'a mut Mat6<L>) -> Self {
        let zero = L::splat(0.0);
        let no = zero.lt(zero);
        let mut lu = Self {
            a,
            inv_pivot: [zero; 6],
            row: [zero; 6],
            swapped: [false; 6],
            pivoting: false,
            singular: no,
        };
        lu.column::<0>();
        lu.column::<1>();
        lu.column::<2>();
        lu.column::<3>();
        lu.column::<4>();
        lu.column::<5>();
        // `p (1 / p)` is 1 within rounding where the pivot `p` is finite
        // and not zero, NaN where it is zero, infinite or NaN, infinite
        // where `1 / p` overflows (a subnormal pivot, whose condition number
        // fails the limit anyway): one test for the six.
        let mut unit = zero;
        for k in 0..6 {
            unit = lu.a[k][k].mul_add(lu.inv_pivot[k], unit);
        }
        lu.singular = L::not(unit.le(L::splat(7.0)));
        lu
    }

    /// Column `K` of the factors, left-looking while no lane swaps rows.
    #[inline(always)]
    fn column<const K: usize>(&mut self) {
        if self.pivoting {
            self.step::<K>();
            return;
        }
        let a = &mut *self.a;
        let mut column = column_at_step::<L, K>(a, K);
        if L::bits(swap_lanes::<L, K>(&column)) != 0 {
            // The columns after `K` brought to step `K` as the
            // right-looking form has them, which then goes on.
            for r in 0..6 {
                a[r][K] = column[r];
            }
            for c in K + 1..6 {
                let column = column_at_step::<L, K>(a, c);
                for r in 0..6 {
                    a[r][c] = column[r];
                }
            }
            self.pivoting = true;
            self.step::<K>();
            return;
        }
        let inv_p = L::splat(1.0) / column[K];
        self.inv_pivot[K] = inv_p;
        for r in K + 1..6 {
            column[r] = column[r] * inv_p;
        }
        for r in 0..6 {
            a[r][K] = column[r];
        }
    }

    /// Right-looking elimination below the diagonal of column `K`, rows
    /// swapped where a lane needs it, on factors brought to step `K`.
    #[inline(always)]
    fn step<const K: usize>(&mut self) {
        let a = &mut *self.a;
        let swap = swap_lanes::<L, K>(&std::array::from_fn(|r| a[r][K]));
        if L::bits(swap) != 0 {
            let chosen = pivot::<L, K>(a, swap);
            let mut row = L::splat(K as f64);
            for r in K + 1..6 {
                row = L::select(chosen[r], L::splat(r as f64), row);
            }
            self.row[K] = row;
            self.swapped[K] = true;
        }
        let inv_p = L::splat(1.0) / a[K][K];
        self.inv_pivot[K] = inv_p;
        let pivot_row = a[K];
        for r in K + 1..6 {
            let m = a[r][K] * inv_p;
            a[r][K] = m;
            for c in K + 1..6 {
                a[r][c] = (-m).mul_add(pivot_row[c], a[r][c]);
            }
        }
    }

    /// `x` with `A^T x = w`: `A^T = U^T L^T P`, so `U^T y = w` forward,
    /// `L^T z = y` backward, and `x = P^T z` (the swaps undone in reverse).
    #[inline(always)]
    pub fn solve_transposed(&self, w: [L; 6]) -> [L; 6] {
        let a = &*self.a;
        let mut x = w;
        for c in 0..6 {
            let mut s = x[c];
            for r in 0..c {
                s = (-a[r][c]).mul_add(x[r], s);
            }
            x[c] = s * self.inv_pivot[c];
        }
        for r in (0..6).rev() {
            let mut s = x[r];
            for c in r + 1..6 {
                s = (-a[c][r]).mul_add(x[c], s);
            }
            x[r] = s;
        }
        for k in (0..6).rev() {
            if self.swapped[k] {
                for r in k + 1..6 {
                    let chosen = self.row[k].eq(L::splat(r as f64));
                    let (xk, xr) = (x[k], x[r]);
                    x[k] = L::select(chosen, xr, xk);
                    x[r] = L::select(chosen, xk, xr);
                }
            }
        }
        x
    }

    /// `|| D^{-1} A^{-1} ||_1` with `D^{-1} = diag(1, 1, 1, rho, rho, rho)`:
    /// the largest column sum of `|A^{-1}|`, its last three rows weighted by
    /// `rho`. The columns of `A^{-1} = U^{-1} L^{-1} P` are those of
    /// `U^{-1} L^{-1}` in another order, so each is a forward substitution
    /// with `L` from a unit vector and a backward one with `U`.
    #[inline(always)]
    pub fn inverse_norm(&self, rho: L) -> L {
        let a = &*self.a;
        let zero = L::splat(0.0);
        let mut norm = zero;
        for j in 0..6 {
            let mut x = [zero; 6];
            x[j] = L::splat(1.0);
            for r in j + 1..6 {
                let mut s = -a[r][j];
                for c in j + 1..r {
                    s = (-a[r][c]).mul_add(x[c], s);
                }
                x[r] = s;
            }
            for r in (0..6).rev() {
                let mut s = x[r];
                for c in r + 1..6 {
                    s = (-a[r][c]).mul_add(x[c], s);
                }
                x[r] = s * self.inv_pivot[r];
            }
            let mut column = zero;
            for (r, v) in x.iter().enumerate() {
                column = if r < 3 {
                    column + v.abs()
                } else {
                    v.abs().mul_add(rho, column)
                };
            }
            norm = max(norm, column);
        }
        norm
    }

    /// An upper bound on [`Lu::inverse_norm`], from one triangular solve
    /// per factor instead of six: `D^{-1} A^{-1} = (U D)^{-1} L^{-1} P`, and
    /// for a triangular `T`, `|T^{-1}| <= M(T)^{-1}` entry by entry, with
    /// `M(T)` its comparison matrix (`|t_ii|` on the diagonal, `-|t_ij|`
    /// off it), whose inverse is non-negative; hence `||T^{-1}||_1 <=
    /// ||M(T)^{-T} e||_inf` with `e` all ones (Higham, *Accuracy and
    /// Stability of Numerical Algorithms*, 2nd ed., 8.3). For `L` that
    /// bound is a constant: its multipliers are at most [`PIVOT_THRESHOLD`]
    /// `= t` in magnitude, so `M(L)^{-1}` is at most, entry by entry, the
    /// inverse of the unit lower matrix with `-t` below its diagonal (both
    /// are M-matrices), whose 1-norm is `(1 + t)^5`; a larger bound, but one
    /// that costs nothing, and the condition numbers met are orders of
    /// magnitude below what it needs to clear. Not finite where a pivot is
    /// zero or its reciprocal overflows (the first non-finite entry of the
    /// factors, for finite rows).
    #[inline(always)]
    pub fn inverse_norm_bound(&self, rho: L) -> L {
        let a = &*self.a;
        let one = L::splat(1.0);
        // M(U D)^T y = e, lower triangular: y_c = (1 / d_c + sum_{r<c}
        // |u_rc| y_r) / |u_cc|, with 1 / d_c = 1 or rho.
        let mut y = [one; 6];
        let mut upper = L::splat(0.0);
        for c in 0..6 {
            let mut s = if c < 3 { one } else { rho };
            for r in 0..c {
                s = a[r][c].abs().mul_add(y[r], s);
            }
            y[c] = s * self.inv_pivot[c].abs();
            upper = max(upper, y[c]);
        }
        upper * L::splat(LOWER_INVERSE_BOUND)
    }
}

/// Column `c` of `a` as step `K` of the elimination finds it, where the
/// columns before `K` hold the factors and column `c` is untouched: entry
/// `(r, c)` takes the updates of steps `k < min(r, K)`, in their order,
/// with `U`'s entries `(k, c)` of the rows above it, final by then.
#[inline(always)]
fn column_at_step<L: Lanes, const K: usize>(a: &Mat6<L>, c: usize) -> [L; 6] {
    let mut column: [L; 6] = std::array::from_fn(|r| a[r][c]);
    for r in 1..6 {
        let mut s = column[r];
        for k in 0..r.min(K) {
            s = (-a[r][k]).mul_add(column[k], s);
        }
        column[r] = s;
    }
    column
}

/// The lanes where an entry of `column` below row `K` beats the diagonal
/// by more than [`PIVOT_THRESHOLD`], so that step `K` swaps rows.
#[inline(always)]
fn swap_lanes<L: Lanes, const K: usize>(column: &[L; 6]) -> L::Mask {
    let limit = column[K].abs() * L::splat(PIVOT_THRESHOLD);
    let zero = L::splat(0.0);
    let mut swap = zero.lt(zero);
    for v in &column[K + 1..] {
        swap = L::or(swap, v.abs().gt(limit));
    }
    swap
}

/// The larger of `a` and `b`, `a` if `b` is NaN.
#[inline(always)]
pub fn max<L: Lanes>(a: L, b: L) -> L {
    a.larger(b)
}

/// Partial pivoting on column `K` in the lanes of `swap`: the first row
/// of largest magnitude moves to the diagonal, whole rows (multipliers
/// included) where every lane agrees, lane by lane with masks otherwise.
/// Returns, per row `r > K`, the lanes that exchanged rows `K` and `r`.
#[inline(always)]
fn pivot<L: Lanes, const K: usize>(a: &mut Mat6<L>, swap: L::Mask) -> [L::Mask; 6] {
    let zero = L::splat(0.0);
    let no = zero.lt(zero);
    // gt[r]: row r beats every row above it (from K) in this column.
    let mut best = a[K][K].abs();
    let mut gt = [no; 6];
    for r in K + 1..6 {
        let v = a[r][K].abs();
        gt[r] = v.gt(best);
        best = L::select(gt[r], v, best);
    }
    // The pivot is the last row that beat its predecessors.
    let all = (1u32 << L::WIDTH) - 1;
    let mut taken = no;
    let mut chosen = [no; 6];
    let mut uniform = None;
    for r in (K + 1..6).rev() {
        chosen[r] = L::and(L::and(gt[r], L::not(taken)), swap);
        taken = L::or(taken, gt[r]);
        if L::bits(chosen[r]) == all {
            uniform = Some(r);
        }
    }
    if let Some(p) = uniform {
        // Constant indices only, so that the matrix can stay in registers.
        for r in K + 1..6 {
            if r == p {
                a.swap(K, r);
            }
        }
        return chosen;
    }
    let old = a[K];
    for r in K + 1..6 {
        for c in 0..6 {
            a[K][c] = L::select(chosen[r], a[r][c], a[K][c]);
            a[r][c] = L::select(chosen[r], old[c], a[r][c]);
        }
    }
    chosen
}

/// The row order in which partial pivoting takes its pivots from `m`:
/// `order[j]` is the row that ends up `j`-th.
pub fn partial_pivoting_order(m: &[[f64; 6]; 6]) -> [usize; 6] {
    let mut a = *m;
    let mut order = [0, 1, 2, 3, 4, 5];
    for col in 0..6 {
        let mut p = col;
        for r in col + 1..6 {
            if a[r][col].abs() > a[p][col].abs() {
                p = r;
            }
        }
        a.swap(col, p);
        order.swap(col, p);
        if a[col][col] == 0.0 {
            continue;
        }
        for r in col + 1..6 {
            let f = a[r][col] / a[col][col];
            for c in col..6 {
                a[r][c] -= f * a[col][c];
            }
        }
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Mat6 as M6, Vec6};

    fn test_matrix() -> M6 {
        M6::from_fn(|r, c| {
            ((r * 7 + c * 3) % 11) as f64 - 4.0 + if r == (c + 2) % 6 { 9.0 } else { 0.0 }
        })
    }

    fn rows(m: &M6) -> Mat6<f64> {
        std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
    }

    /// `|| D^{-1} m^{-1} ||_1` from nalgebra's inverse.
    fn reference_norm(m: &M6, rho: f64) -> f64 {
        let inv = m.try_inverse().expect("invertible");
        (0..6)
            .map(|c| {
                (0..6)
                    .map(|r| inv[(r, c)].abs() * if r < 3 { 1.0 } else { rho })
                    .sum()
            })
            .fold(0.0, f64::max)
    }

    /// Against nalgebra's LU, on a matrix whose natural pivots are off the
    /// diagonal (so that the threshold rule swaps), and in the order
    /// partial pivoting picks (so that it does not): the transposed solve,
    /// the inverse's norm, and the bound above it.
    #[test]
    fn lu_matches_nalgebra_in_any_row_order() {
        let m = test_matrix();
        let order = partial_pivoting_order(&rows(&m));
        assert_ne!(order, [0, 1, 2, 3, 4, 5]);
        let w = [1.5, -2.0, 0.25, 3.0, -0.5, 1.0];
        let rho = 0.4;
        for permuted in [false, true] {
            let a: Mat6<f64> = if permuted {
                std::array::from_fn(|j| rows(&m)[order[j]])
            } else {
                rows(&m)
            };
            let am = M6::from_fn(|r, c| a[r][c]);
            let expected = am.transpose().lu().solve(&Vec6::from(w)).expect("solve");
            let mut factors = a;
            let lu = Lu::new(&mut factors);
            assert!(!lu.singular);
            assert_eq!(lu.swapped.iter().any(|s| *s), !permuted);
            let x = lu.solve_transposed(w);
            for k in 0..6 {
                assert!((x[k] - expected[k]).abs() < 1e-14 * expected.amax());
            }
            let norm = reference_norm(&am, rho);
            assert!((lu.inverse_norm(rho) - norm).abs() < 1e-14 * norm);
            let bound = lu.inverse_norm_bound(rho);
            assert!(bound >= norm && bound.is_finite(), "{bound} vs {norm}");
        }
    }

    #[test]
    fn lu_flags_a_zero_pivot() {
        let mut a = rows(&test_matrix());
        a[4] = a[1].map(|x| 2.0 * x);
        let lu = Lu::new(&mut a);
        assert!(lu.singular || lu.inverse_norm(1.0) > 1e12);
        let mut z = [[0.0; 6]; 6];
        let z = Lu::new(&mut z);
        assert!(z.singular);
        assert!(!z.inverse_norm_bound(1.0).is_finite());
    }

    /// The right-looking elimination with the threshold rule, written
    /// plainly: every step updates the whole trailing matrix, and a
    /// column whose diagonal some entry below beats by the threshold
    /// takes the first of its largest entries as pivot, rows swapped
    /// whole. Returns the factors and whether any step swapped.
    fn right_looking(mut a: Mat6<f64>) -> (Mat6<f64>, bool) {
        let mut swapped = false;
        for k in 0..6 {
            let limit = a[k][k].abs() * PIVOT_THRESHOLD;
            if (k + 1..6).any(|r| a[r][k].abs() > limit) {
                let mut p = k;
                for r in k + 1..6 {
                    if a[r][k].abs() > a[p][k].abs() {
                        p = r;
                    }
                }
                a.swap(k, p);
                swapped = true;
            }
            let inv_p = 1.0 / a[k][k];
            for r in k + 1..6 {
                let m = a[r][k] * inv_p;
                a[r][k] = m;
                for c in k + 1..6 {
                    a[r][c] = Lanes::mul_add(-m, a[k][c], a[r][c]);
                }
            }
        }
        (a, swapped)
    }

    /// The left-looking factors are the right-looking ones bit for bit,
    /// whichever column first needs a swap (none, the first, a later
    /// one): the partial-pivoting order of the test matrix with one pair
    /// of its rows exchanged in turn.
    #[test]
    fn left_looking_factors_are_right_looking_bit_for_bit() {
        let m = rows(&test_matrix());
        let order = partial_pivoting_order(&m);
        let mut first_swaps = std::collections::BTreeSet::new();
        for i in 0..6 {
            for j in i..6 {
                let mut o = order;
                o.swap(i, j);
                let a: Mat6<f64> = std::array::from_fn(|r| m[o[r]]);
                let (expected, swapped) = right_looking(a);
                let mut factors = a;
                let lu = Lu::new(&mut factors);
                assert_eq!(*lu.a, expected, "rows {o:?}");
                assert_eq!(lu.swapped.iter().any(|s| *s), swapped);
                first_swaps.insert(lu.swapped.iter().position(|s| *s));
            }
        }
        // Exchanges that need no swap, one at the first column, and one
        // at a later column were all met.
        assert!(first_swaps.contains(&None) && first_swaps.contains(&Some(0)));
        assert!(first_swaps.iter().any(|k| matches!(k, Some(k) if *k > 0)));
    }
}
