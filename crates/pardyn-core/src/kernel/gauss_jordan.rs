//! Inverse of a 6x6 matrix per lane by Gauss-Jordan elimination with
//! threshold partial pivoting: a column keeps its diagonal pivot unless
//! another row's entry is more than [`PIVOT_THRESHOLD`] times larger, and
//! then takes the largest (as `math::invert6` does always). Multipliers stay
//! below the threshold, so the elimination is as stable as partial
//! pivoting up to that factor (Golub & Van Loan, *Matrix Computations*,
//! 4th ed., 3.4.6). The kernel orders the rows once per robot so that the
//! diagonal is the partial-pivoting choice at `home`: swaps, done with
//! masks lane by lane, then happen only far from home. Each column is its
//! own instantiation, so every loop has constant bounds and unrolls.

// Indices mirror the elimination's algebra (row r, column c).
#![allow(clippy::needless_range_loop)]

use crate::lanes::Lanes;

/// Rows of lanes.
pub type Mat6<L> = [[L; 6]; 6];

/// A row replaces the diagonal pivot when its entry is this many times
/// larger.
pub const PIVOT_THRESHOLD: f64 = 2.0;

/// `inv = a^{-1}` per lane (`a` is destroyed); returns a mask of the
/// lanes where a pivot was zero or not finite (their inverse is
/// meaningless).
#[inline(always)]
pub fn invert6<L: Lanes>(a: &mut Mat6<L>, inv: &mut Mat6<L>) -> L::Mask {
    let zero = L::splat(0.0);
    for (r, row) in inv.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = if r == c { L::splat(1.0) } else { zero };
        }
    }
    let mut singular = zero.lt(zero);
    // Until a row swap, the right half of [a | inv] is lower triangular
    // after each step, so its columns beyond COL are still zero.
    let mut triangular = true;
    column::<L, 0>(a, inv, &mut singular, &mut triangular);
    column::<L, 1>(a, inv, &mut singular, &mut triangular);
    column::<L, 2>(a, inv, &mut singular, &mut triangular);
    column::<L, 3>(a, inv, &mut singular, &mut triangular);
    column::<L, 4>(a, inv, &mut singular, &mut triangular);
    column::<L, 5>(a, inv, &mut singular, &mut triangular);
    singular
}

/// One elimination step on column `COL`.
#[inline(always)]
fn column<L: Lanes, const COL: usize>(
    a: &mut Mat6<L>,
    inv: &mut Mat6<L>,
    singular: &mut L::Mask,
    triangular: &mut bool,
) {
    let zero = L::splat(0.0);
    let no = zero.lt(zero);
    let diagonal = a[COL][COL].abs();
    let limit = diagonal * L::splat(PIVOT_THRESHOLD);
    let mut swap = no;
    for row in a.iter().skip(COL + 1) {
        swap = L::or(swap, row[COL].abs().gt(limit));
    }
    if L::bits(swap) != 0 {
        pivot::<L, COL>(a, inv, swap);
        *triangular = false;
    }
    let width = if *triangular { COL + 1 } else { 6 };
    let p = a[COL][COL];
    *singular = L::or(*singular, L::not(L::and(L::not(p.eq(zero)), p.is_finite())));
    let scale = L::splat(1.0) / p;
    for c in COL + 1..6 {
        a[COL][c] = a[COL][c] * scale;
    }
    for c in 0..width {
        inv[COL][c] = inv[COL][c] * scale;
    }
    let (pa, pi) = (a[COL], inv[COL]);
    for r in 0..6 {
        if r != COL {
            let f = -a[r][COL];
            for c in COL + 1..6 {
                a[r][c] = f.mul_add(pa[c], a[r][c]);
            }
            for c in 0..width {
                inv[r][c] = f.mul_add(pi[c], inv[r][c]);
            }
        }
    }
}

/// Partial pivoting on column `COL` in the lanes of `swap`: the first row
/// of largest magnitude moves to the diagonal. Whole rows where every lane
/// agrees, lane by lane with masks otherwise.
#[inline(always)]
fn pivot<L: Lanes, const COL: usize>(a: &mut Mat6<L>, inv: &mut Mat6<L>, swap: L::Mask) {
    let zero = L::splat(0.0);
    let no = zero.lt(zero);
    // gt[r]: row r beats every row above it (from COL) in this column.
    let mut best = a[COL][COL].abs();
    let mut gt = [no; 6];
    for r in COL + 1..6 {
        let v = a[r][COL].abs();
        gt[r] = v.gt(best);
        best = L::select(gt[r], v, best);
    }
    // The pivot is the last row that beat its predecessors.
    let all = (1u32 << L::WIDTH) - 1;
    let mut taken = no;
    let mut chosen = [no; 6];
    let mut uniform = None;
    for r in (COL + 1..6).rev() {
        chosen[r] = L::and(L::and(gt[r], L::not(taken)), swap);
        taken = L::or(taken, gt[r]);
        if L::bits(chosen[r]) == all {
            uniform = Some(r);
        }
    }
    if let Some(p) = uniform {
        a.swap(COL, p);
        inv.swap(COL, p);
        return;
    }
    let (old_a, old_inv) = (a[COL], inv[COL]);
    for r in COL + 1..6 {
        for c in COL..6 {
            a[COL][c] = L::select(chosen[r], a[r][c], a[COL][c]);
            a[r][c] = L::select(chosen[r], old_a[c], a[r][c]);
        }
        for c in 0..6 {
            inv[COL][c] = L::select(chosen[r], inv[r][c], inv[COL][c]);
            inv[r][c] = L::select(chosen[r], old_inv[c], inv[r][c]);
        }
    }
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
    use crate::math::Mat6 as M6;

    fn test_matrix() -> M6 {
        M6::from_fn(|r, c| {
            ((r * 7 + c * 3) % 11) as f64 - 4.0 + if r == (c + 2) % 6 { 9.0 } else { 0.0 }
        })
    }

    fn rows(m: &M6) -> Mat6<f64> {
        std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
    }

    /// Against nalgebra's LU inverse, on a matrix whose natural pivots are
    /// off the diagonal (so that the threshold rule swaps), and in the
    /// order partial pivoting picks (so that it does not).
    #[test]
    fn invert6_matches_nalgebra_in_any_row_order() {
        let m = test_matrix();
        let reference = m.try_inverse().expect("invertible");
        let order = partial_pivoting_order(&rows(&m));
        assert_ne!(order, [0, 1, 2, 3, 4, 5]);
        for permuted in [false, true] {
            let a: Mat6<f64> = if permuted {
                std::array::from_fn(|j| rows(&m)[order[j]])
            } else {
                rows(&m)
            };
            let mut inv = [[0.0; 6]; 6];
            assert!(!invert6(&mut a.clone(), &mut inv));
            for r in 0..6 {
                for c in 0..6 {
                    // Rows of a permuted a are columns of its inverse.
                    let column = if permuted { order[c] } else { c };
                    let expected = reference[(r, column)];
                    assert!((inv[r][c] - expected).abs() < 1e-14 * reference.amax());
                }
            }
        }
    }

    #[test]
    fn invert6_flags_a_zero_pivot() {
        let mut a = rows(&test_matrix());
        a[4] = a[1].map(|x| 2.0 * x);
        let mut inv = [[0.0; 6]; 6];
        let singular = invert6(&mut a, &mut inv);
        assert!(singular || inv.iter().flatten().any(|x| x.abs() > 1e12));
        let mut z = [[0.0; 6]; 6];
        assert!(invert6(&mut z, &mut inv));
    }
}
