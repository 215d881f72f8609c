//! Pareto optimality over objectives to be minimised.

use crate::math::Real;

/// `a` dominates `b`: no worse in every objective and better in one.
pub fn dominates(a: &[Real], b: &[Real]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
}

/// Per point, whether no other candidate dominates it; `None` marks a
/// point that is not a candidate (an infeasible variant): never optimal,
/// and it dominates nothing. Points with equal objectives are all optimal.
pub fn pareto_optimal(points: &[Option<Vec<Real>>]) -> Vec<bool> {
    let mut order: Vec<usize> = (0..points.len()).filter(|&i| points[i].is_some()).collect();
    // Sorted by the first objective (then the others), a point can only be
    // dominated by one before it, and only by one already on the front.
    order.sort_by(|&i, &j| {
        let (a, b) = (points[i].as_deref(), points[j].as_deref());
        a.partial_cmp(&b).unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut optimal = vec![false; points.len()];
    let mut front: Vec<usize> = Vec::new();
    for &i in &order {
        let Some(p) = points[i].as_deref() else {
            continue;
        };
        let dominated = front
            .iter()
            .any(|&f| points[f].as_deref().is_some_and(|q| dominates(q, p)));
        if !dominated {
            optimal[i] = true;
            front.push(i);
        }
    }
    optimal
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn brute_force(points: &[Option<Vec<Real>>]) -> Vec<bool> {
        points
            .iter()
            .map(|p| {
                p.as_ref()
                    .is_some_and(|p| !points.iter().flatten().any(|q| dominates(q, p)))
            })
            .collect()
    }

    #[test]
    fn the_front_equals_a_brute_force_check() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for round in 0..200 {
            let n = rng.random_range(1..60);
            let dims = rng.random_range(1..5);
            // Few distinct values, so that ties and equal points occur.
            let points: Vec<Option<Vec<Real>>> = (0..n)
                .map(|_| {
                    (rng.random::<Real>() > 0.15)
                        .then(|| (0..dims).map(|_| rng.random_range(0..6) as Real).collect())
                })
                .collect();
            assert_eq!(
                pareto_optimal(&points),
                brute_force(&points),
                "round {round}"
            );
        }
    }

    #[test]
    fn a_hand_worked_front() {
        let p = |v: &[Real]| Some(v.to_vec());
        let points = vec![
            p(&[1.0, 5.0]),
            p(&[2.0, 2.0]),
            p(&[3.0, 3.0]), // dominated by [2, 2]
            p(&[5.0, 1.0]),
            None,           // infeasible
            p(&[2.0, 2.0]), // equal to a front point: also optimal
            p(&[1.0, 6.0]), // dominated by [1, 5]
        ];
        assert_eq!(
            pareto_optimal(&points),
            vec![true, true, false, true, false, true, false]
        );
    }
}
