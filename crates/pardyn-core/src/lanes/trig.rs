//! Sine and cosine on lanes: Cody-Waite reduction by pi/2 and Cephes'
//! minimax polynomials on [-pi/4, pi/4] (Moshier, *Methods and Programs
//! for Mathematical Functions*, 1989, `sin.c`), within 2 ulp of libm; and
//! `atan2` by Cephes' `atan.c` (reduction to `|x| <= tan(pi/8)` or its
//! neighbourhood, a rational minimax approximation). The pose's three
//! angles and a crank's angle are the only trigonometry of the batched
//! kernel.

use super::Lanes;

/// Beyond this `|x|`, [`sin_cos`] falls back to libm lane by lane: the
/// three-part reduction is exact only while `n pi/2` has few bits.
pub const REDUCTION_RANGE: f64 = 1.0e5;

// pi/2 in three parts, the first two with 33 significant bits so that
// `n * part` is exact for |n| < 2^20 (fdlibm's pio2_1, pio2_2, pio2_2t).
const PIO2_1: f64 = 1.5707963267341256;
const PIO2_2: f64 = 6.077100506303966e-11;
const PIO2_3: f64 = 2.0222662487959506e-21;

const SIN: [f64; 6] = [
    1.5896230157654656e-10,
    -2.5050747762857807e-08,
    2.7557313621385722e-06,
    -0.0001984126982958954,
    0.008333333333322118,
    -0.1666666666666663,
];
const COS: [f64; 6] = [
    -1.1358536521387682e-11,
    2.087570084197473e-09,
    -2.755731417929674e-07,
    2.4801587288851704e-05,
    -0.0013888888888873056,
    0.041666666666666595,
];

#[inline(always)]
fn horner<L: Lanes>(z: L, c: &[f64; 6]) -> L {
    let mut p = L::splat(c[0]);
    for &k in &c[1..] {
        p = p.mul_add(z, L::splat(k));
    }
    p
}

/// `(sin x, cos x)` per lane. NaN or infinite lanes give NaN.
#[inline(always)]
pub fn sin_cos<L: Lanes>(x: L) -> (L, L) {
    let far = L::and(L::not(x.abs().le(L::splat(REDUCTION_RANGE))), x.is_finite());
    if L::bits(far) != 0 {
        return (
            L::from_fn(|k| x.lane(k).sin()),
            L::from_fn(|k| x.lane(k).cos()),
        );
    }
    let n = (x * L::splat(std::f64::consts::FRAC_2_PI)).round();
    let r = (-n).mul_add(L::splat(PIO2_1), x);
    let r = (-n).mul_add(L::splat(PIO2_2), r);
    let r = (-n).mul_add(L::splat(PIO2_3), r);
    let z = r * r;
    let s = (r * z).mul_add(horner(z, &SIN), r);
    let c = (z * z).mul_add(horner(z, &COS), L::splat(-0.5).mul_add(z, L::splat(1.0)));
    // Quadrant j = n mod 4, taken in {-2, ..., 2}.
    let j = L::splat(-4.0).mul_add((n * L::splat(0.25)).round(), n);
    let aj = j.abs();
    let odd = aj.eq(L::splat(1.0));
    let two = aj.eq(L::splat(2.0));
    let sin_negative = L::or(two, j.eq(L::splat(-1.0)));
    let cos_negative = L::or(two, j.eq(L::splat(1.0)));
    let sv = L::select(odd, c, s);
    let cv = L::select(odd, s, c);
    (
        L::select(sin_negative, -sv, sv),
        L::select(cos_negative, -cv, cv),
    )
}

// Cephes `atan.c`: `atan(x) = x + x z P(z) / Q(z)`, `z = x^2`, on the
// reduced argument; `Q` has a leading 1.
const ATAN_P: [f64; 5] = [
    -0.8750608600031904,
    -16.157537187333652,
    -75.00855792314705,
    -122.88666844901361,
    -64.85021904942025,
];
const ATAN_Q: [f64; 5] = [
    24.858464901423062,
    165.02700983169885,
    432.88106049129027,
    485.3903996359137,
    194.5506571482614,
];
/// `tan(3 pi / 8)`.
const TAN_3PI_8: f64 = 2.414_213_562_373_095;
/// The part of pi/2 below `FRAC_PI_2`'s last bit.
const PIO2_LOW: f64 = 6.123233995736766e-17;

/// Largest `|r|` that [`atan_reduced`] takes (Cephes' reduction
/// threshold).
pub const ATAN_REDUCED_RANGE: f64 = 0.66;

/// `atan(r)` per lane for `|r| <= ATAN_REDUCED_RANGE`, by the rational
/// approximation alone (no reduction); beyond that range its error grows.
#[inline(always)]
pub fn atan_reduced<L: Lanes>(r: L) -> L {
    let z = r * r;
    let mut p = L::splat(ATAN_P[0]);
    for &k in &ATAN_P[1..] {
        p = p.mul_add(z, L::splat(k));
    }
    let mut q = z + L::splat(ATAN_Q[0]);
    for &k in &ATAN_Q[1..] {
        q = q.mul_add(z, L::splat(k));
    }
    (r * z).mul_add(p / q, r)
}

/// `atan2(y, x)` per lane, in `(-pi, pi]`, within a few ulp of libm.
/// Lanes where both are zero, or either is NaN, give NaN; infinite lanes
/// are not handled (the kernel's arguments are finite or NaN).
#[inline(always)]
pub fn atan2<L: Lanes>(y: L, x: L) -> L {
    let (ax, ay) = (x.abs(), y.abs());
    // atan(ay / ax) for the first octant pair: beyond tan(3 pi / 8) as
    // pi/2 - atan(ax / ay), beyond 0.66 as pi/4 + atan((ay - ax) / (ay +
    // ax)), so that the reduced argument is at most 0.66 in magnitude.
    let far = L::splat(TAN_3PI_8).mul_add(ax, -ay).lt(L::splat(0.0));
    let mid = L::and(
        L::not(far),
        L::splat(0.66).mul_add(ax, -ay).lt(L::splat(0.0)),
    );
    let num = L::select(far, -ax, L::select(mid, ay - ax, ay));
    let den = L::select(far, ay, L::select(mid, ay + ax, ax));
    let zero = L::splat(0.0);
    let base = L::select(
        far,
        L::splat(std::f64::consts::FRAC_PI_2),
        L::select(mid, L::splat(std::f64::consts::FRAC_PI_4), zero),
    );
    let low = L::select(
        far,
        L::splat(PIO2_LOW),
        L::select(mid, L::splat(0.5 * PIO2_LOW), zero),
    );
    let a = base + atan_reduced(num / den) + low;
    // The other quadrants: `pi - a` left of the y axis (pi in two parts),
    // and the sign of `y`.
    let left = x.lt(zero);
    let a = L::select(
        left,
        (L::splat(std::f64::consts::PI) - a) + L::splat(2.0 * PIO2_LOW),
        a,
    );
    L::select(y.lt(zero), -a, a)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> f64 {
        (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE))
    }

    /// Against libm at angles across every quadrant, near the quadrant
    /// boundaries, and beyond the reduction range (the fallback).
    #[test]
    fn sin_cos_is_within_two_ulp_of_libm_in_absolute_terms() {
        let mut x = -7.0;
        let mut worst: f64 = 0.0;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            // Absolute error in units of eps: relative error is meaningless
            // near the zeros.
            worst = worst.max(ulps(s, x.sin()).min((s - x.sin()).abs() / f64::EPSILON));
            worst = worst.max(ulps(c, x.cos()).min((c - x.cos()).abs() / f64::EPSILON));
        };
        while x < 7.0 {
            check(x);
            x += 0.000_37;
        }
        for k in -8..=8 {
            let b = k as f64 * std::f64::consts::FRAC_PI_4;
            for d in [-1e-9, -1e-15, 0.0, 1e-15, 1e-9] {
                check(b + d);
            }
        }
        for x in [1234.5678, -98765.4321, 3.0e5, -7.7e12] {
            check(x);
        }
        assert!(worst <= 2.0, "worst error {worst} eps");
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(f64::INFINITY);
        assert!(s.is_nan() && c.is_nan());
    }
    /// Against libm over every quadrant, near the octant boundaries of the
    /// reduction, on the axes and at tiny and huge ratios.
    #[test]
    fn atan2_is_within_two_ulp_of_libm() {
        let mut worst: f64 = 0.0;
        let mut check = |y: f64, x: f64| {
            let (a, b) = (atan2(y, x), y.atan2(x));
            worst = worst.max(ulps(a, b));
        };
        let mut t = -std::f64::consts::PI + 1e-9;
        while t < std::f64::consts::PI {
            let (s, c) = t.sin_cos();
            for scale in [1e-3, 1.0, 7.5e2] {
                check(scale * s, scale * c);
            }
            t += 0.000_41;
        }
        for ratio in [0.66, TAN_3PI_8, 1.0, 1e-12, 1e12, 0.4142, 2.5] {
            for d in [-1e-15, 0.0, 1e-15] {
                let r: f64 = ratio * (1.0 + d);
                for (sy, sx) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                    check(sy * r, sx);
                    check(sy, sx * r);
                }
            }
        }
        for (y, x) in [(0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)] {
            check(y, x);
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan());
        assert!(atan2(0.0, 0.0).is_nan());
    }

    /// Over its whole range, without the reduction of `atan2`.
    #[test]
    fn atan_reduced_is_within_two_ulp_of_libm_up_to_its_range() {
        let mut worst: f64 = 0.0;
        let steps = 20_000;
        for i in 0..=steps {
            let r = ATAN_REDUCED_RANGE * (2.0 * i as f64 / steps as f64 - 1.0);
            if r != 0.0 {
                worst = worst.max(ulps(atan_reduced(r), r.atan()));
            }
        }
        for r in [1e-300, 1e-9, 0.414, ATAN_REDUCED_RANGE, -ATAN_REDUCED_RANGE] {
            worst = worst.max(ulps(atan_reduced(r), r.atan()));
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert_eq!(atan_reduced(0.0), 0.0);
    }
}
