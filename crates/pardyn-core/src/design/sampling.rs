//! Points of the unit cube `[0, 1)^d` from which a design study's variants
//! are drawn: a full grid, the Sobol and Halton low-discrepancy sequences,
//! or a seeded Latin hypercube. Sobol and Halton follow scipy's
//! `scipy.stats.qmc` without scrambling (the first point is the origin), so
//! a user can reproduce a study's variants there.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::math::Real;

/// How a study draws its variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// Every combination of each parameter's steps, the first parameter
    /// varying slowest.
    Grid,
    /// Sobol' points (Joe and Kuo's direction numbers), in Gray-code order.
    Sobol,
    /// Halton points in the first primes as bases, radical inverses of 0, 1, ...
    Halton,
    /// One point in each of `n` strata of every axis, strata and positions
    /// from a ChaCha8 generator seeded with `seed`.
    LatinHypercube {
        /// The generator's seed.
        seed: u64,
    },
}

/// The first primes: Halton's bases, one per dimension.
const PRIMES: [u64; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];

/// Most dimensions a Halton study may have.
pub const MAX_HALTON_DIMENSIONS: usize = PRIMES.len();

/// `n` points of `[0, 1)^dims` by `sampling` (not [`Sampling::Grid`], whose
/// points come from each axis's steps), point-major.
pub fn unit_points(sampling: Sampling, dims: usize, n: usize) -> Vec<Vec<Real>> {
    match sampling {
        Sampling::Grid => Vec::new(),
        Sampling::Sobol => {
            let params = sobol::params::JoeKuoD6::minimal();
            sobol::Sobol::<f64>::new(dims, &params).take(n).collect()
        }
        Sampling::Halton => (0..n as u64)
            .map(|i| {
                PRIMES[..dims]
                    .iter()
                    .map(|&b| radical_inverse(i, b))
                    .collect()
            })
            .collect(),
        Sampling::LatinHypercube { seed } => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut points = vec![vec![0.0; dims]; n];
            let mut strata: Vec<usize> = (0..n).collect();
            for d in 0..dims {
                strata.shuffle(&mut rng);
                for (point, &stratum) in points.iter_mut().zip(&strata) {
                    point[d] = (stratum as Real + rng.random::<Real>()) / n as Real;
                }
            }
            points
        }
    }
}

/// Index `i` of the van der Corput sequence in base `b`: its digits
/// mirrored about the radix point.
fn radical_inverse(mut i: u64, b: u64) -> Real {
    let mut x = 0.0;
    let mut scale = 1.0 / b as Real;
    while i > 0 {
        x += (i % b) as Real * scale;
        i /= b;
        scale /= b as Real;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// scipy.stats.qmc.Sobol(d=3, scramble=False).random(8).
    #[test]
    fn sobol_points_are_the_reference_sequence() {
        let expected = [
            [0.0, 0.0, 0.0],
            [0.5, 0.5, 0.5],
            [0.75, 0.25, 0.25],
            [0.25, 0.75, 0.75],
            [0.375, 0.375, 0.625],
            [0.875, 0.875, 0.125],
            [0.625, 0.125, 0.875],
            [0.125, 0.625, 0.375],
        ];
        let points = unit_points(Sampling::Sobol, 3, 8);
        for (p, e) in points.iter().zip(&expected) {
            assert_eq!(p.as_slice(), e.as_slice());
        }
    }

    /// scipy.stats.qmc.Halton(d=3, scramble=False).random(6).
    #[test]
    fn halton_points_are_the_reference_sequence() {
        let expected = [
            [0.0, 0.0, 0.0],
            [1.0 / 2.0, 1.0 / 3.0, 1.0 / 5.0],
            [1.0 / 4.0, 2.0 / 3.0, 2.0 / 5.0],
            [3.0 / 4.0, 1.0 / 9.0, 3.0 / 5.0],
            [1.0 / 8.0, 4.0 / 9.0, 4.0 / 5.0],
            [5.0 / 8.0, 7.0 / 9.0, 1.0 / 25.0],
        ];
        let points = unit_points(Sampling::Halton, 3, 6);
        for (p, e) in points.iter().zip(&expected) {
            for (a, b) in p.iter().zip(e) {
                assert!((a - b).abs() < 1e-15, "{p:?} {e:?}");
            }
        }
    }

    #[test]
    fn a_latin_hypercube_has_one_point_per_stratum_and_is_seeded() {
        let n = 50;
        let points = unit_points(Sampling::LatinHypercube { seed: 7 }, 4, n);
        for d in 0..4 {
            let mut strata: Vec<usize> = points
                .iter()
                .map(|p| (p[d] * n as Real).floor() as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "axis {d}");
        }
        assert_eq!(
            points,
            unit_points(Sampling::LatinHypercube { seed: 7 }, 4, n)
        );
        assert_ne!(
            points,
            unit_points(Sampling::LatinHypercube { seed: 8 }, 4, n)
        );
    }
}
