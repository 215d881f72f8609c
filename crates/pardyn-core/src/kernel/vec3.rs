//! 3-vectors and 3x3 matrices of lanes: `W` vectors side by side, one
//! lane each (parry's `SimdAabb` pattern).

use crate::lanes::Lanes;

/// A 3-vector per lane.
#[derive(Clone, Copy, Debug)]
pub struct V3<L> {
    pub x: L,
    pub y: L,
    pub z: L,
}

impl<L: Lanes> V3<L> {
    #[inline(always)]
    pub fn new(x: L, y: L, z: L) -> Self {
        Self { x, y, z }
    }

    /// The same constant vector in every lane.
    #[inline(always)]
    pub fn splat(v: &[f64; 3]) -> Self {
        Self::new(L::splat(v[0]), L::splat(v[1]), L::splat(v[2]))
    }

    #[inline(always)]
    pub fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }

    #[inline(always)]
    pub fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }

    #[inline(always)]
    pub fn scale(self, s: L) -> Self {
        Self::new(self.x * s, self.y * s, self.z * s)
    }

    /// `self * s + o`.
    #[inline(always)]
    pub fn scale_add(self, s: L, o: Self) -> Self {
        Self::new(
            self.x.mul_add(s, o.x),
            self.y.mul_add(s, o.y),
            self.z.mul_add(s, o.z),
        )
    }

    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        self.x.mul_add(o.x, self.y.mul_add(o.y, self.z * o.z))
    }

    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        Self::new(
            self.y.mul_add(o.z, -(self.z * o.y)),
            self.z.mul_add(o.x, -(self.x * o.z)),
            self.x.mul_add(o.y, -(self.y * o.x)),
        )
    }
}

/// A constant 3x3 matrix (row-major) applied to lanes.
#[inline(always)]
pub fn mat_mul<L: Lanes>(m: &[f64; 9], v: V3<L>) -> V3<L> {
    let row = |r: usize| {
        L::splat(m[3 * r]).mul_add(
            v.x,
            L::splat(m[3 * r + 1]).mul_add(v.y, L::splat(m[3 * r + 2]) * v.z),
        )
    };
    V3::new(row(0), row(1), row(2))
}

/// A constant inertia (row-major) applied to lanes, with three products
/// instead of nine where it is diagonal (as most leg bodies are in their
/// own frame; the zeros would add exactly nothing).
#[inline(always)]
pub fn inertia_mul<L: Lanes>(m: &[f64; 9], diagonal: bool, v: V3<L>) -> V3<L> {
    if diagonal {
        V3::new(
            v.x * L::splat(m[0]),
            v.y * L::splat(m[4]),
            v.z * L::splat(m[8]),
        )
    } else {
        mat_mul(m, v)
    }
}

/// True if the off-diagonal entries of the row-major `m` are zero.
pub fn is_diagonal(m: &[f64; 9]) -> bool {
    [1, 2, 3, 5, 6, 7].iter().all(|k| m[*k] == 0.0)
}

/// A rotation per lane, by columns.
#[derive(Clone, Copy, Debug)]
pub struct Rot<L> {
    pub c: [V3<L>; 3],
}

impl<L: Lanes> Rot<L> {
    /// `R v`.
    #[inline(always)]
    pub fn apply(&self, v: V3<L>) -> V3<L> {
        self.c[0].scale_add(v.x, self.c[1].scale_add(v.y, self.c[2].scale(v.z)))
    }

    /// `R v + o`, fused.
    #[inline(always)]
    pub fn apply_add(&self, v: V3<L>, o: V3<L>) -> V3<L> {
        self.c[0].scale_add(v.x, self.c[1].scale_add(v.y, self.c[2].scale_add(v.z, o)))
    }

    /// `R^T v`.
    #[inline(always)]
    pub fn apply_transpose(&self, v: V3<L>) -> V3<L> {
        V3::new(self.c[0].dot(v), self.c[1].dot(v), self.c[2].dot(v))
    }

    /// `R v` for a constant `v`.
    #[inline(always)]
    pub fn apply_const(&self, v: &[f64; 3]) -> V3<L> {
        self.apply(V3::splat(v))
    }
}
