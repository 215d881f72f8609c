//! Sine and cosine on lanes: Cody-Waite reduction by pi/2 and Cephes'
//! minimax polynomials on [-pi/4, pi/4] (Moshier, *Methods and Programs
//! for Mathematical Functions*, 1989, `sin.c`), within 2 ulp of libm. The
//! pose's three angles are the only trigonometry of the batched kernel.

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
}
